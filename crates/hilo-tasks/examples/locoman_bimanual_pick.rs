//! Bimanual pick of thesis chapter 8 (`hilo_tasks::locoman::bimanual_pick`):
//! `cargo run --release -p hilo-tasks --example locoman_bimanual_pick [TRIALS [SEED]]`
//! (defaults 20 trials, seed 1); `BI_OFFSET=fwd,up` moves the grasp point from where the
//! grippers rest after the stand-up, `BI_GAP=m` the pad gap before closing,
//! `BI_CRADLE=m` the posts' lips (0: flat),
//! `BI_ALIGN=0|1` turning the grippers with the rod's yaw, `BI_JITTER=m,rad` the randomisation.
use hilo_tasks::locoman::bimanual_pick::{bimanual_pick, bimanual_pick_text, BimanualPickConfig};
fn main() {
    let nums: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let model = hilo_model::robots::by_name("locoman").expect("built-in LocoMan");
    let mut cfg = BimanualPickConfig::default();
    if let Ok(v) = std::env::var("BI_OFFSET") {
        let v: Vec<f64> = v.split(',').map(|x| x.parse().expect("BI_OFFSET=fwd,up")).collect();
        cfg.grasp_offset = [v[0], v[1]];
    }
    if let Ok(v) = std::env::var("BI_JITTER") {
        let v: Vec<f64> = v.split(',').map(|x| x.parse().expect("BI_JITTER=m,rad")).collect();
        (cfg.position_jitter, cfg.yaw_jitter) = (v[0], v[1]);
    }
    if let Ok(v) = std::env::var("BI_CRADLE") {
        cfg.cradle = v.parse().expect("BI_CRADLE=m");
    }
    if let Ok(v) = std::env::var("BI_ALIGN") {
        cfg.align_yaw = v == "1";
    }
    if let Ok(v) = std::env::var("BI_GAP") {
        cfg.pad_gap = v.parse().expect("BI_GAP=m");
    }
    let t = std::time::Instant::now();
    let r = bimanual_pick(&model, &cfg, nums.first().copied().unwrap_or(20) as usize, nums.get(1).copied().unwrap_or(1)).expect("simulation");
    print!("{}", bimanual_pick_text(&r));
    println!("wall {:.1} s", t.elapsed().as_secs_f64());
}
