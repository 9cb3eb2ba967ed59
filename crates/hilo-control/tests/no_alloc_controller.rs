//! `LocomotionController::step` allocates nothing once constructed, for every stance solver and
//! estimator: a counting global allocator wraps 500 steps.

use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_control::estimator::EstimatorKind;
use hilo_control::io::RobotState;
use hilo_control::stance::StanceSolver;
use hilo_testkit::allocations;

/// Allocations made by `steps` controller steps (after one warm-up step) with `cfg`, on a
/// standing robot whose joint rate and yaw rate vary so every branch runs.
pub fn step_allocations(cfg: ControllerConfig, steps: usize) -> usize {
    let model = hilo_model::robots::go1();
    let mut c = LocomotionController::new(&model, cfg).unwrap();
    let mut s = RobotState::at_rest(&c.robot.standing_joints, c.robot.gravity);
    let cmd = Command::walk(0.5, 0.0, 0.2, model.standing_height);
    let _ = c.step(&s, &cmd, 0.002);
    let mut acc = 0.0;
    let n = allocations(|| {
        for k in 0..steps {
            s.time = k as f64 * 0.002;
            s.joint_vel[1] = 0.1 * (k as f64 * 0.05).sin();
            s.imu_gyro[2] = 0.2;
            let m = c.step(&s, &cmd, 0.002);
            acc += m.tau_ff[2];
        }
    });
    assert!(acc.is_finite());
    n
}

#[test]
fn controller_step_does_not_allocate() {
    for solver in [StanceSolver::ClosedForm, StanceSolver::Qp, StanceSolver::Mpc] {
        for estimator in [EstimatorKind::Kalman, EstimatorKind::Cheap] {
            let mut cfg = ControllerConfig { estimator, ..Default::default() };
            cfg.stance.solver = solver;
            let n = step_allocations(cfg, 500);
            assert_eq!(n, 0, "{solver:?} + {estimator:?}: {n} allocations in 500 steps");
        }
    }
}
