//! Single-gripper pick-and-place of thesis chapter 8: a 100 g cube from the ground onto a 10 cm
//! box, success rate over randomised cube poses (`hilo_tasks::locoman::pick`).
//!
//! `cargo run --release -p hilo-tasks --example locoman_pick [TRIALS [SEED]] [--json]`
//! (defaults 20 trials, seed 1). Environment overrides of the settings, for studies:
//! `PICK_CARRY=1` runs the carry task instead (pick, then 2 m of loco-manipulation); `PICK_SIDE`, `PICK_PITCH`, `PICK_GAP`, `PICK_GRASP_H`, `PICK_JITTER`, `PICK_YAW_JITTER`.
//! `PICK_TRACE=N` runs trial N alone and prints its phases; `PICK_REACH=1` prints a reach map of
//! the gripper at the grasp orientation (lists `RX`, `RY`, `RZ`, `RB` = jaw pitch; torso offset
//! `PICK_TORSO="dx,dz,pitch"`).

use hilo_tasks::locoman::pick::{pick_and_place_with, pick_text, pick_trial, PickConfig};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let nums: Vec<u64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let trials = nums.first().copied().unwrap_or(20) as usize;
    let seed = nums.get(1).copied().unwrap_or(1);
    let model = hilo_model::robots::by_name("locoman").expect("built-in LocoMan");
    let mut cfg = if std::env::var("PICK_CARRY").is_ok() { PickConfig::carry() } else { PickConfig::default() };
    let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().unwrap_or_else(|_| panic!("{k} must be a number")));
    if let Some(x) = env("PICK_SIDE") {
        cfg.cube_side = x;
    }
    if let Some(x) = env("PICK_PITCH") {
        cfg.jaw_pitch = x;
    }
    if let Some(x) = env("PICK_GAP") {
        cfg.pad_gap = x;
    }
    if let Some(x) = env("PICK_GRASP_H") {
        cfg.grasp_height = x;
    }
    if let Some(x) = env("PICK_JITTER") {
        cfg.position_jitter = x;
    }
    if let Some(x) = env("PICK_YAW_JITTER") {
        cfg.yaw_jitter = x;
    }
    let t = std::time::Instant::now();
    if env("PICK_REACH").is_some() {
        reach_map(&model, &cfg);
        return;
    }
    if let Some(i) = env("PICK_TRACE") {
        // one trial with its phases
        let r = pick_trial(&model, &cfg, seed, i as usize).expect("trial");
        println!("trial {i}: success {} {:?} walked {:.3} m, cube shift in hand {:.1} mm", r.success, r.failure, r.walked, r.hold_shift * 1e3);
        for p in &r.phases {
            println!("{:>10} t {:5.2} target {:.3?} gripper {:.3?} cube {:.3?} max err {:5.1} mm arm {:.2?} leg {:.2?} box {}", p.name, p.time, p.target, p.gripper, p.cube, p.max_error * 1e3, p.arm, p.leg, p.box_ticks);
        }
        return;
    }
    match pick_and_place_with(&model, &cfg, trials, seed) {
        Ok(r) => {
            print!("{}", pick_text(&r));
            println!("perception: {}; wall {:.1} s", r.perception, t.elapsed().as_secs_f64());
            if json {
                println!("{}", serde_json::to_string_pretty(&r).expect("serialisable report"));
            }
        }
        Err(e) => {
            eprintln!("pick-and-place failed: {e}");
            std::process::exit(1);
        }
    }
}

/// Reach study: final gripper error at grasp-rotation targets (x, y, z, pitch), torso offset
/// from PICK_TORSO="dx,dz,pitch".
fn reach_map(model: &hilo_model::Model, cfg: &PickConfig) {
    use hilo_control::locoman::commander::{Effector, PoseScript};
    use hilo_control::wbc::{Mode, Side};
    use hilo_model::rpy::matrix_to_rpy;
    use hilo_model::spatial::Vec3;
    use hilo_tasks::locoman::pick::grasp_rotation;
    use hilo_tasks::locoman::sim::LocomanSim;
    use rayon::prelude::*;
    let torso: Vec<f64> = std::env::var("PICK_TORSO").map(|s| s.split(',').map(|x| x.parse().unwrap()).collect()).unwrap_or(vec![0.0, 0.0, 0.0]);
    let list = |k: &str, d: &str| -> Vec<f64> { std::env::var(k).unwrap_or(d.into()).split(',').map(|x| x.parse().unwrap()).collect() };
    let (xs, ys, zs, bs) = (list("RX", "0.40,0.44,0.48,0.52"), list("RY", "-0.10,-0.15,-0.20"), list("RZ", "0.13,0.15"), list("RB", "0.9,1.1"));
    let mut pts = vec![];
    for &b in &bs { for &z in &zs { for &y in &ys { for &x in &xs { pts.push([x, y, z, b]); } } } }
    let res: Vec<_> = pts.par_iter().map(|p| {
        let mut sim = LocomanSim::new(model, hilo_sim::Terrain::Flat { height: 0.0 }, cfg.sim).unwrap();
        for _ in 0..200 { sim.tick().unwrap(); }
        sim.commander.switch_to(Mode::SingleGripper { side: Side::Right }).unwrap();
        sim.settle_switch(10.0).unwrap();
        let g = Effector::Gripper(Side::Right);
        let t0 = sim.time();
        let now = sim.commander.target(g, t0);
        let rg = grasp_rotation(0.0, p[3]);
        let rpy = matrix_to_rpy(&(rg * now.rot.transpose()));
        let dp = Vec3::new(p[0], p[1], p[2]) - now.pos;
        sim.commander.play(g, PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([dp.x, dp.y, dp.z], [rpy.x, rpy.y, rpy.z])], 3.0), t0);
        sim.commander.play(Effector::Torso, PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([torso[0], 0.0, torso[1]], [0.0, torso[2], 0.0])], 3.0), t0);
        let mut ok = true;
        for _ in 0..1600 { if sim.tick().is_err() { ok = false; break; } }
        let fr = sim.controller.layout().frames;
        let e = (sim.frame_poses(fr.grippers[0]).truth.0 - Vec3::new(p[0], p[1], p[2])).norm();
        let foot = sim.frame_poses(fr.feet[0]).truth.0;
        (e, ok, foot)
    }).collect();
    for (p, (e, ok, f)) in pts.iter().zip(res) {
        println!("x {:.2} y {:.2} z {:.3} pitch {:.2}: err {:6.1} mm {} foot {:.3?}", p[0], p[1], p[2], p[3], e * 1e3, if ok { "" } else { "DIVERGED" }, f.as_slice());
    }
}
