//! Where the energy of the hand-tuned gaits goes (issue #19 item 1): for each controller variant,
//! gait (walk, slow trot) and speed, the CoT of the best frequency (on the reward, as the eval's
//! grid search) and its breakdown: Joule heat vs mechanical work, stance vs swing legs, per joint
//! kind, legs in stance, base height. `cargo run --release -p hilo-tasks --example gait_energy
//! [-- variant ...]` (variants: tuned fe-mpc stance-kd0 no-vfb fe-swing fe-height fe).
use hilo_control::controller::ControllerConfig;
use hilo_control::swing::SwingConfig;
use hilo_tasks::gait_transition::eval::{hand_gaits, run_bin_with, Driver, EvalConfig, RunResult};
use hilo_tasks::gait_transition::{GaitAction, GaitTransitionConfig, GaitTransitionTask};
use rayon::prelude::*;

fn variant(name: &str, cfg: &GaitTransitionConfig) -> (ControllerConfig, Option<f64>, Option<f64>) {
    let mut c = GaitTransitionTask::default_controller(cfg);
    let (mut h, mut ws) = (None, None);
    for part in name.split('+') {
        match part {
            "tuned" => {}
            "fe-mpc" => c.stance.mpc.state_weight = hilo_control::params::MPC_STATE_WEIGHT,
            "stance-kd0" => c.stance.kd = 0.0,
            "no-vfb" => c.stance.velocity_feedback = false,
            "fe-swing" => c.swing = SwingConfig { clearance: 0.1, ..SwingConfig::fe_a1() },
            "swing-kp100" => c.swing.kp = 100.0,
            "clear10" => c.swing.clearance = 0.1,
            "fe-height" => h = Some(0.30),
            "h26" => h = Some(0.26),
            "fe" => {
                c.stance.mpc.state_weight = hilo_control::params::MPC_STATE_WEIGHT;
                c.stance.kd = 0.0;
                c.stance.velocity_feedback = false;
                c.swing = SwingConfig { clearance: 0.1, ..SwingConfig::fe_a1() };
            }
            w if w.starts_with("w=") => {
                let v: Vec<f64> = w[2..].split(',').map(|x| x.parse().unwrap()).collect();
                c.stance.mpc.state_weight.copy_from_slice(&v);
            }
            w if w.starts_with("h=") => h = Some(w[2..].parse().unwrap()),
            w if w.starts_with("skp=") => c.swing.kp = w[4..].parse().unwrap(),
            w if w.starts_with("skd=") => c.swing.kd = w[4..].parse().unwrap(),
            w if w.starts_with("clear=") => c.swing.clearance = w[6..].parse().unwrap(),
            w if w.starts_with("walk-swing=") => ws = Some(w[11..].parse().unwrap()),
            w if w.starts_with("fw=") => c.stance.mpc.force_weight = w[3..].parse().unwrap(),
            other => panic!("unknown variant part {other}"),
        }
    }
    (c, h, ws)
}

fn run(cfg: &GaitTransitionConfig, ctrl: ControllerConfig, height: Option<f64>, g: GaitAction, speed: f64) -> RunResult {
    run_bin_with(cfg, &EvalConfig::default(), Driver::Fixed(g), speed, |t| {
        let h = height.unwrap_or(t.height());
        t.with_controller(ctrl, h)
    })
    .unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let variants = if args.is_empty() { vec!["tuned".to_string(), "fe".to_string()] } else { args };
    let cfg = GaitTransitionConfig::default();
    let speeds: Vec<f64> = std::env::var("SPEEDS").map(|s| s.split(',').map(|x| x.parse().unwrap()).collect()).unwrap_or(vec![0.3, 0.5, 0.7, 0.9, 1.3]);
    let keep = std::env::var("GAITS").unwrap_or("walk,slow-trot".into());
    let gaits: Vec<_> = hand_gaits().into_iter().filter(|(n, _)| keep.split(',').any(|k| k == *n)).collect();
    for vname in &variants {
        let (ctrl, h, ws) = variant(vname, &cfg);
        println!("== variant {vname}");
        println!("{:>10} {:>4} {:>4} | {:>5} | {:>5} {:>5} {:>6} | {:>5} {:>5} | {:>5} {:>5} {:>5} | {:>4} {:>4} {:>4} | {:>5} {:>6} {:>5}", "gait", "v", "f", "CoT", "heat", "W+", "W-", "stnc", "swng", "hip", "thigh", "calf", "n2", "n3", "min3", "h", "rmsFz", "v");
        for (gname, g) in &gaits {
            let mut g = *g;
            if *gname == "walk" {
                g.swing_ratio = ws.unwrap_or(g.swing_ratio);
            }
            let jobs: Vec<(f64, f64)> = speeds.iter().flat_map(|&v| [-1.0, -0.5, 0.0, 0.5, 1.0].map(|df| (v, (g.frequency_hz + df).clamp(1.0, 4.0)))).collect();
            let runs: Vec<(f64, RunResult)> = jobs.par_iter().map(|&(v, f)| (v, run(&cfg, ctrl, h, GaitAction { frequency_hz: f, ..g }, v))).collect();
            for &v in &speeds {
                let best = runs.iter().filter(|(s, r)| *s == v && !r.fell).max_by(|a, b| a.1.reward.total_cmp(&b.1.reward));
                let Some((_, r)) = best else {
                    println!("{gname:>10} {v:>4.1} fell at every frequency");
                    continue;
                };
                let b = r.breakdown;
                println!(
                    "{gname:>10} {v:>4.1} {:>4.1} | {:>5.2} | {:>5.2} {:>5.2} {:>6.2} | {:>5.2} {:>5.2} | {:>5.2} {:>5.2} {:>5.2} | {:>4.2} {:>4.2} {:>4.2} | {:>5.3} {:>6.1} {:>5.3}",
                    r.frequency_hz, r.cot, b.heat, b.work_pos, b.work_neg, b.stance, b.swing, b.joints[0], b.joints[1], b.joints[2],
                    b.legs_in_stance[0], b.legs_in_stance[1], b.three_leg_share, b.height, b.rms_normal_force, r.mean_speed
                );
            }
        }
    }
}
