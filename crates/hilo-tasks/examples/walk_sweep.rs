//! Runs issue 4's closed-loop cases and prints one line each:
//! `cargo run --release -p hilo-tasks --example walk_sweep [seconds]`.

use hilo_control::gait::GaitPreset;
use hilo_control::stance::StanceSolver;
use hilo_tasks::walk::{run_walk, Push, WalkConfig};

fn main() {
    let seconds: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let mut cases: Vec<(String, WalkConfig)> = Vec::new();
    for robot in ["go1", "a1"] {
        for (gait, speed, solver) in [
            (GaitPreset::Walk, 0.3, StanceSolver::Qp),
            (GaitPreset::SlowTrot, 0.5, StanceSolver::Qp),
            (GaitPreset::SlowTrot, 1.0, StanceSolver::Qp),
            (GaitPreset::RapidTrot, 1.5, StanceSolver::Qp),
            (GaitPreset::FlyTrot, 2.0, StanceSolver::Mpc),
            (GaitPreset::FlyTrot, 2.5, StanceSolver::Mpc),
            (GaitPreset::Pronk, 0.0, StanceSolver::Qp),
            (GaitPreset::Bound, 0.0, StanceSolver::Qp),
        ] {
            let secs = if speed == 0.0 { 10.0_f64.min(seconds) } else { seconds };
            cases.push((format!("{robot} {gait:?} {speed}"), WalkConfig { robot: robot.into(), gait, solver, speed, seconds: secs, ramp: 1.0 + speed, ..WalkConfig::default() }));
        }
    }
    cases.push(("go1 trot 1.0 push 50N".into(), WalkConfig { speed: 1.0, seconds, push: Some(Push { time: 5.0, duration: 0.1, force: [0.0, 50.0, 0.0] }), ..WalkConfig::default() }));
    cases.push(("go1 trot yaw 1 rad/s".into(), WalkConfig { speed: 0.0, yaw_rate: 1.0, seconds, ..WalkConfig::default() }));
    println!("{:<28} {:>6} {:>8} {:>8} {:>8} {:>8} {:>7}", "case", "fell", "v_mean", "v_rmse", "w_rmse", "CoT", "wall s");
    for (name, cfg) in cases {
        match run_walk(&cfg, None, |_| {}) {
            Ok(r) => println!("{:<28} {:>6} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>7.2}", name, r.fall_time.map(|t| format!("{t:.1}")).unwrap_or("no".into()), r.mean_speed, r.speed_rmse, r.yaw_rate_rmse, r.cost_of_transport, r.wall_seconds),
            Err(e) => println!("{name:<28} error: {e}"),
        }
    }
}
