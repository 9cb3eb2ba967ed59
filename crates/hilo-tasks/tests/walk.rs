//! Closed-loop locomotion in hilo-sim: issue 4's acceptance runs (flat ground, default
//! controller settings = the values tuned in hilo-sim, `hilo_control::params::TUNED_*`, IMU noise
//! on, Kalman estimator). Figures in the comments are the release-build measurements of
//! `cargo run --release -p hilo-tasks --example walk_sweep` (docs/control.md); the bounds are the
//! issue's targets unless a comment says the target is not met and gives the achieved figure.

use hilo_control::controller::ControllerConfig;
use hilo_control::gait::GaitPreset;
use hilo_control::stance::StanceSolver;
use hilo_tasks::walk::{run_walk, Push, WalkConfig, WalkReport};

/// Speed RMSE bound after the first 2 s (issue 4), m/s.
const RMSE: f64 = 0.1;

fn run(cfg: &WalkConfig) -> WalkReport {
    let r = run_walk(cfg, None, |_| {}).unwrap();
    eprintln!(
        "{} {} {} v {:?}: fell {:?} mean {:.3} rmse {:.3} w_rmse {:.3} w_mean {:.3} CoT {:.3}",
        r.robot, r.gait, r.solver, r.command, r.fall_time, r.mean_speed, r.speed_rmse, r.yaw_rate_rmse, r.mean_yaw_rate, r.cost_of_transport
    );
    r
}

fn walk(robot: &str, gait: GaitPreset, speed: f64, solver: StanceSolver) -> WalkConfig {
    WalkConfig { robot: robot.into(), gait, solver, speed, seconds: 20.0, ramp: 1.0 + speed, ..WalkConfig::default() }
}

/// The six speed cases of issue 4 for one robot: (gait, speed, solver, RMSE bound).
fn speed_cases(robot: &str) {
    let mut failures = Vec::new();
    for (gait, speed, solver, bound) in [
        // Walk 0.3 m/s with speed tracking (rolling-foot odometry + velocity integrator):
        // 0.080 / 0.080, mean 0.300 / 0.301 (defaults alone: 0.107 / 0.102, mean 0.245 / 0.251)
        (GaitPreset::Walk, 0.3, StanceSolver::Qp, RMSE),
        (GaitPreset::SlowTrot, 0.5, StanceSolver::Qp, RMSE), // 0.046 / 0.043
        (GaitPreset::SlowTrot, 1.0, StanceSolver::Qp, RMSE), // 0.095 / 0.097 (little margin)
        (GaitPreset::RapidTrot, 1.5, StanceSolver::Qp, RMSE), // 0.049 / 0.047
        (GaitPreset::FlyTrot, 2.0, StanceSolver::Mpc, RMSE), // 0.054 / 0.037
        // Fly trot 2.5 m/s with speed tracking: 0.072 / 0.059 (defaults alone: 0.116 / 0.060)
        (GaitPreset::FlyTrot, 2.5, StanceSolver::Mpc, RMSE),
    ] {
        let mut cfg = walk(robot, gait, speed, solver);
        if matches!(gait, GaitPreset::Walk) || speed > 2.2 {
            cfg.controller = Some(ControllerConfig::default().with_speed_tracking());
        }
        let r = run(&cfg);
        if r.fell || r.speed_rmse > bound {
            failures.push(format!("{gait:?} {speed}: fell {:?}, rmse {:.3} > {bound}", r.fall_time, r.speed_rmse));
        }
    }
    assert!(failures.is_empty(), "{robot}: {failures:?}");
}

#[test]
fn go1_walks_and_trots_20_s_tracking_speed() {
    speed_cases("go1");
}

#[test]
fn a1_walks_and_trots_20_s_tracking_speed() {
    speed_cases("a1");
}

#[test]
fn go1_stands_with_the_qp_stance() {
    let cfg = WalkConfig { speed: 0.0, seconds: 3.0, settle: 1.0, gait: GaitPreset::SlowTrot, solver: StanceSolver::Qp, ..WalkConfig::default() };
    assert!(!run(&cfg).fell);
}

#[test]
fn go1_trot_1_m_s_survives_a_50_n_lateral_push() {
    for robot in ["go1", "a1"] {
        let cfg = WalkConfig { push: Some(Push { time: 5.0, duration: 0.1, force: [0.0, 50.0, 0.0] }), ..walk(robot, GaitPreset::SlowTrot, 1.0, StanceSolver::Qp) };
        let r = run(&cfg);
        assert!(!r.fell, "{robot} fell at {:?}", r.fall_time);
        // measured 0.110 (Go1) / 0.106 (A1) including the push transient
        assert!(r.speed_rmse < 0.12, "{robot} rmse {}", r.speed_rmse);
    }
}

#[test]
fn trot_follows_a_1_rad_s_yaw_rate_command() {
    for robot in ["go1", "a1"] {
        let cfg = WalkConfig { yaw_rate: 1.0, ..walk(robot, GaitPreset::SlowTrot, 0.0, StanceSolver::Qp) };
        let r = run(&cfg);
        assert!(!r.fell, "{robot} fell at {:?}", r.fall_time);
        // measured mean 0.905 / 0.907 rad/s, yaw-rate RMSE 0.106 / 0.107 rad/s, drift 0.027 m/s
        assert!((r.mean_yaw_rate - 1.0).abs() < 0.12, "{robot} mean yaw rate {}", r.mean_yaw_rate);
        assert!(r.yaw_rate_rmse < 0.15, "{robot} yaw-rate rmse {}", r.yaw_rate_rmse);
        assert!(r.speed_rmse < RMSE, "{robot} drift {}", r.speed_rmse);
    }
}

/// Pronk in place, 10 s, one-step QP: [`hilo_control::params::TUNED_PRONK_IN_PLACE`] (3 Hz,
/// swing 0.3) with the vertical feed-forward swing/(1 − swing)·g in stance.
#[test]
fn pronk_in_place_10_s() {
    use hilo_control::gait::{GaitConvention, GaitParams};
    let (f, sr, off) = hilo_control::params::TUNED_PRONK_IN_PLACE;
    for robot in ["go1", "a1"] {
        let gp = GaitParams { frequency_hz: f, swing_ratio: sr, phase_offsets: off, convention: GaitConvention::StartsInStance };
        let cfg = WalkConfig { seconds: 10.0, gait_params: Some(gp), hop_feedforward: sr / (1.0 - sr), ..walk(robot, GaitPreset::Pronk, 0.0, StanceSolver::Qp) };
        let r = run(&cfg);
        assert!(!r.fell, "{robot} fell at {:?}", r.fall_time);
        // measured: feet touch in 26 % / 25 % of planned-swing ticks (flight in the rest);
        // horizontal drift RMSE 0.071 / 0.060 m/s
        assert!(r.swing_contact_fraction < 0.4, "{robot}: no flight, {}", r.swing_contact_fraction);
        assert!(r.speed_rmse < RMSE, "{robot} drift {}", r.speed_rmse);
    }
}

/// Bound in place, 10 s: [`hilo_control::params::TUNED_BOUND_IN_PLACE`] (CJ's offsets and swing
/// 0.6 at 3.5 Hz) with the convex MPC and stance kd [`hilo_control::params::TUNED_BOUND_STANCE_KD`].
/// CJ's preset at 1 Hz falls at 4.0 s (Go1) / 4.1 s (A1) with the QP and at 2.7 s with the MPC.
#[test]
fn bound_in_place_10_s() {
    use hilo_control::gait::{GaitConvention, GaitParams};
    use hilo_control::params::{TUNED_BOUND_IN_PLACE, TUNED_BOUND_STANCE_KD};
    let (f, sr, off) = TUNED_BOUND_IN_PLACE;
    let gp = GaitParams { frequency_hz: f, swing_ratio: sr, phase_offsets: off, convention: GaitConvention::StartsInStance };
    let mut cc = ControllerConfig::default();
    cc.stance.kd = TUNED_BOUND_STANCE_KD;
    for robot in ["go1", "a1"] {
        let cfg = WalkConfig { seconds: 10.0, gait_params: Some(gp), controller: Some(cc), ..walk(robot, GaitPreset::Bound, 0.0, StanceSolver::Mpc) };
        let r = run(&cfg);
        assert!(!r.fell, "{robot} fell at {:?}", r.fall_time);
        // measured: planned-stance feet off the ground 0 % (Go1) / 11 % (A1) of the time, feet
        // touching in 20 % / 22 % of planned-swing ticks, drift RMSE 0.095 / 0.101 m/s
        assert!(r.stance_air_fraction < 0.25, "{robot}: stance feet in the air {}", r.stance_air_fraction);
        assert!(r.swing_contact_fraction < 0.35, "{robot}: no flight, {}", r.swing_contact_fraction);
        assert!(r.speed_rmse < 0.15, "{robot} drift {}", r.speed_rmse);
    }
}

/// Whole-body controller in closed loop (`use_wbc`: the stance QP forces are WBIC's reference
/// forces, the swing targets its foot tasks), Go1 slow trot 0.5 and 1.0 m/s, 20 s.
#[test]
fn go1_trots_with_the_whole_body_controller() {
    for (speed, bound) in [
        (0.5, RMSE), // measured 0.055 (mean 0.461)
        (1.0, RMSE), // measured 0.099 (mean 0.934): little margin, as without WBIC (0.095)
    ] {
        let cfg = WalkConfig { controller: Some(ControllerConfig { use_wbc: true, ..ControllerConfig::default() }), ..walk("go1", GaitPreset::SlowTrot, speed, StanceSolver::Qp) };
        let r = run(&cfg);
        assert!(!r.fell, "wbc {speed}: fell at {:?}", r.fall_time);
        assert!(r.speed_rmse <= bound, "wbc {speed}: rmse {}", r.speed_rmse);
    }
}
