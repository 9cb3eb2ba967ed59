//! Motor model: torque–speed clipping, latency, implicit PD at 2 ms, joint limits, dry friction.
use crate::common::*;
use hilo_sim::{MotorCommand, Randomization, SimConfig, World};

fn floating_go1(dt: f64, limits: bool) -> World {
    let mut m = hilo_model::robots::go1();
    m.gravity = hilo_model::spatial::Vec3::zeros();
    World::new(m, no_ground(), SimConfig { dt, joint_limits: limits, ..Default::default() }).unwrap()
}

#[test]
fn torque_is_clipped_by_the_torque_speed_curve() {
    let mut w = floating_go1(0.001, false);
    let nj = w.model().nj();
    let mut tau = vec![0.0; nj];
    tau[0] = 100.0;
    tau[2] = -100.0;
    w.set_command(&MotorCommand::torque(&tau)).unwrap();
    let mut saw_derating = false;
    for _ in 0..200 {
        let qd = w.v()[6..].to_vec();
        w.step().unwrap();
        for j in [0, 2] {
            let motor = &w.model().joints[j].motor;
            let expect = motor.clip_torque(tau[j], qd[j]);
            assert!((w.sensors().joint_torque[j] - expect).abs() < 1e-12, "joint {j}: {} vs {expect}", w.sensors().joint_torque[j]);
            saw_derating |= expect.abs() < motor.effort - 1.0;
        }
    }
    assert!(saw_derating, "joint never reached the derated region");
}

#[test]
fn command_latency_delays_by_n_steps() {
    let mut w = floating_go1(0.001, false);
    let nj = w.model().nj();
    w.set_randomization(&Randomization { latency_steps: 5, ..Default::default() }).unwrap();
    w.reset_standing(1.0).unwrap();
    w.set_command(&MotorCommand::torque(&vec![1.0; nj])).unwrap();
    for k in 1..=8 {
        w.step().unwrap();
        let t = w.sensors().joint_torque[0];
        if k <= 5 {
            assert_eq!(t, 0.0, "step {k}");
        } else {
            assert!((t - 1.0).abs() < 1e-12, "step {k}: {t}");
        }
    }
}

#[test]
fn stiff_pd_is_stable_at_2ms_thanks_to_implicit_gains() {
    // kd / (armature + link inertia) · dt ≈ 3 > 2: explicit Euler of this damper would diverge
    let mut w = floating_go1(0.002, true);
    let model = w.model().clone();
    let mut target = model.default_joint_pos.clone();
    target.iter_mut().step_by(3).for_each(|q| *q += 0.05);
    w.set_command(&MotorCommand::pd(&target, 400.0, 20.0)).unwrap();
    w.step_n(1000).unwrap();
    let err = (0..model.nj()).map(|j| (w.q()[7 + j] - target[j]).abs()).fold(0.0, f64::max);
    let vmax = w.v()[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
    println!("stiff PD at 2 ms: max joint error {err:.2e} rad, max rate {vmax:.2e} rad/s");
    // residual error: dry friction (0.2 N·m) over kp = 400 ⇒ ≤ 5e-4 rad
    assert!(err < 6e-4 && vmax < 1e-3);
}

#[test]
fn joint_limits_are_constraints() {
    let mut w = floating_go1(0.001, true);
    let nj = w.model().nj();
    let upper = w.model().joints[2].upper;
    let mut tau = vec![0.0; nj];
    tau[2] = 20.0; // FR calf towards its upper limit
    w.set_command(&MotorCommand::torque(&tau)).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..1500 {
        w.step().unwrap();
        worst = worst.max(w.q()[9] - upper);
    }
    println!("joint limit: final q {:.5} (upper {upper}), worst overshoot {:.2e} rad, rate {:.2e}", w.q()[9], worst, w.v()[8]);
    assert!(worst < 2e-3, "overshoot {worst}");
    assert!((w.q()[9] - upper).abs() < 2e-3 && w.v()[8].abs() < 1e-3);
}

#[test]
fn dry_friction_holds_below_its_torque_and_slips_above() {
    for (tau0, moves) in [(0.15, false), (0.5, true)] {
        let mut w = floating_go1(0.001, false);
        let nj = w.model().nj();
        let mut tau = vec![0.0; nj];
        tau[1] = tau0; // below / above the 0.2 N·m friction of the thigh
        w.set_command(&MotorCommand::torque(&tau)).unwrap();
        w.step_n(300).unwrap();
        let moved = (w.q()[8] - w.model().default_joint_pos[1]).abs();
        println!("dry friction, τ {tau0}: moved {moved:.3e} rad");
        assert_eq!(moved > 1e-3, moves);
        if !moves {
            assert!(moved < 1e-9);
        }
    }
}
