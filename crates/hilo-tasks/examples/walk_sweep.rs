//! Runs issue 4's closed-loop cases with the default (tuned) controller and prints a markdown
//! table: `cargo run --release -p hilo-tasks --example walk_sweep [seconds]` (docs/control.md).

use hilo_control::gait::{GaitConvention, GaitParams, GaitPreset};
use hilo_control::controller::ControllerConfig;
use hilo_control::params::{TUNED_BOUND_IN_PLACE, TUNED_BOUND_STANCE_KD, TUNED_PRONK_IN_PLACE};
use hilo_control::stance::StanceSolver;
use hilo_tasks::walk::{run_walk, Push, WalkConfig};

fn main() {
    let seconds: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let mut cases: Vec<(String, WalkConfig)> = Vec::new();
    let (f, sr, off) = TUNED_PRONK_IN_PLACE;
    let pronk = GaitParams { frequency_hz: f, swing_ratio: sr, phase_offsets: off, convention: GaitConvention::StartsInStance };
    let (bf, bsr, boff) = TUNED_BOUND_IN_PLACE;
    let bound = GaitParams { frequency_hz: bf, swing_ratio: bsr, phase_offsets: boff, convention: GaitConvention::StartsInStance };
    let mut bound_ctrl = ControllerConfig::default();
    bound_ctrl.stance.kd = TUNED_BOUND_STANCE_KD;
    for robot in ["go1", "a1"] {
        for (gait, speed, solver) in [
            (GaitPreset::Walk, 0.3, StanceSolver::Qp),
            (GaitPreset::SlowTrot, 0.5, StanceSolver::Qp),
            (GaitPreset::SlowTrot, 1.0, StanceSolver::Qp),
            (GaitPreset::RapidTrot, 1.5, StanceSolver::Qp),
            (GaitPreset::FlyTrot, 2.0, StanceSolver::Mpc),
            (GaitPreset::FlyTrot, 2.5, StanceSolver::Mpc),
        ] {
            let c = WalkConfig { robot: robot.into(), gait, solver, speed, seconds, ramp: 1.0 + speed, ..WalkConfig::default() };
            cases.push((format!("{robot} {gait:?} {speed} ({solver:?})"), c.clone()));
            if matches!(gait, GaitPreset::Walk) || speed > 2.2 {
                let tracking = WalkConfig { controller: Some(ControllerConfig::default().with_speed_tracking()), ..c };
                cases.push((format!("{robot} {gait:?} {speed} ({solver:?}, speed tracking)"), tracking));
            }
        }
        let secs = 10.0_f64.min(seconds);
        cases.push((format!("{robot} Pronk 0 (3 Hz, hop ff)"), WalkConfig { robot: robot.into(), gait: GaitPreset::Pronk, speed: 0.0, seconds: secs, gait_params: Some(pronk), hop_feedforward: sr / (1.0 - sr), ..WalkConfig::default() }));
        cases.push((format!("{robot} Bound 0 (CJ preset, QP)"), WalkConfig { robot: robot.into(), gait: GaitPreset::Bound, speed: 0.0, seconds: secs, ..WalkConfig::default() }));
        cases.push((
            format!("{robot} Bound 0 (3.5 Hz, MPC, stance kd 0)"),
            WalkConfig { robot: robot.into(), gait: GaitPreset::Bound, solver: StanceSolver::Mpc, speed: 0.0, seconds: secs, gait_params: Some(bound), controller: Some(bound_ctrl), ..WalkConfig::default() },
        ));
        for speed in [0.5, 1.0] {
            let wbc = ControllerConfig { use_wbc: true, ..ControllerConfig::default() };
            cases.push((format!("{robot} SlowTrot {speed} (Qp + WBIC)"), WalkConfig { robot: robot.into(), speed, seconds, ramp: 1.0 + speed, controller: Some(wbc), ..WalkConfig::default() }));
        }
        let trot1 = WalkConfig { robot: robot.into(), speed: 1.0, seconds, ramp: 2.0, ..WalkConfig::default() };
        cases.push((format!("{robot} SlowTrot 1 + 50 N push"), WalkConfig { push: Some(Push { time: 5.0, duration: 0.1, force: [0.0, 50.0, 0.0] }), ..trot1.clone() }));
        cases.push((format!("{robot} SlowTrot yaw 1 rad/s"), WalkConfig { robot: robot.into(), speed: 0.0, yaw_rate: 1.0, seconds, ..WalkConfig::default() }));
    }
    println!("| case | seconds | fell at (s) | mean speed (m/s) | speed RMSE (m/s) | mean yaw rate (rad/s) | yaw-rate RMSE (rad/s) | CoT | swing-touch | stance-air | wall (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, cfg) in cases {
        match run_walk(&cfg, None, |_| {}) {
            Ok(r) => println!(
                "| {} | {:.0} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {:.2} | {:.2} | {:.2} |",
                name,
                cfg.seconds,
                r.fall_time.map(|t| format!("**{t:.1}**")).unwrap_or("no".into()),
                r.mean_speed,
                r.speed_rmse,
                r.mean_yaw_rate,
                r.yaw_rate_rmse,
                if r.cost_of_transport.is_finite() { format!("{:.2}", r.cost_of_transport) } else { "-".into() },
                r.swing_contact_fraction,
                r.stance_air_fraction,
                r.wall_seconds
            ),
            Err(e) => println!("| {name} | error: {e} |"),
        }
    }
}
