//! `LocomotionController::step` allocates nothing once constructed, for every stance solver and
//! estimator: a counting global allocator wraps 500 steps.
#![allow(unsafe_code, reason = "a counting GlobalAlloc wrapper needs unsafe; it only forwards to System")]

use hilo_control::controller::{Command, ControllerConfig, LocomotionController};
use hilo_control::estimator::EstimatorKind;
use hilo_control::io::RobotState;
use hilo_control::stance::StanceSolver;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn controller_step_does_not_allocate() {
    let model = hilo_model::robots::go1();
    for solver in [StanceSolver::ClosedForm, StanceSolver::Qp, StanceSolver::Mpc] {
        for estimator in [EstimatorKind::Kalman, EstimatorKind::Cheap] {
            let mut cfg = ControllerConfig { estimator, ..Default::default() };
            cfg.stance.solver = solver;
            let mut c = LocomotionController::new(&model, cfg).unwrap();
            let mut s = RobotState::at_rest(c.robot.standing_joints, c.robot.gravity);
            let cmd = Command::walk(0.5, 0.0, 0.2, model.standing_height);
            let _ = c.step(&s, &cmd, 0.002);
            COUNT.with(|n| n.set(0));
            ARMED.with(|a| a.set(true));
            let mut acc = 0.0;
            for k in 0..500 {
                s.time = k as f64 * 0.002;
                s.joint_vel[1] = 0.1 * (k as f64 * 0.05).sin();
                s.imu_gyro[2] = 0.2;
                let m = c.step(&s, &cmd, 0.002);
                acc += m.tau_ff[2];
            }
            ARMED.with(|a| a.set(false));
            let n = COUNT.with(|n| n.get());
            assert!(acc.is_finite());
            assert_eq!(n, 0, "{solver:?} + {estimator:?}: {n} allocations in 500 steps");
        }
    }
}
