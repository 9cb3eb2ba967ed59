use super::*;
use crate::estimator::EstimatorKind;
use crate::stance::StanceSolver;
use crate::testutil::Rng;
use crate::testutil::synthetic::{Noise, Scenario};
use hilo_model::robots;

const DT: f64 = 0.002;

/// Open loop on the scripted 1 m/s trot (the controller's gait matches the script's): the
/// controller's own estimate tracks the truth, its contact plan matches the script, commands are
/// finite, stance legs carry the weight and swing legs get IK targets with the swing gains.
#[test]
fn controller_runs_on_synthetic_trot_and_estimates_velocity() {
    for model in [robots::go1(), robots::a1()] {
        for (solver, estimator) in [(StanceSolver::ClosedForm, EstimatorKind::Kalman), (StanceSolver::Qp, EstimatorKind::Cheap), (StanceSolver::Mpc, EstimatorKind::Kalman)] {
            let mut cfg = ControllerConfig { estimator, ..Default::default() };
            cfg.stance.solver = solver;
            let mut c = LocomotionController::new(&model, cfg).unwrap();
            let sc = Scenario::trot(c.robot, 1.0);
            let mut rng = Rng::new(3);
            let cmd = Command::walk(1.0, 0.0, 0.0, model.standing_height);
            let (mut sum, mut n, mut mismatched) = (0.0, 0, 0);
            let mut min_weight_frac = f64::INFINITY;
            for k in 1..=1500 {
                let t = k as f64 * DT;
                let mut s = sc.sensors(t);
                Noise::TYPICAL.apply(&mut s, &mut rng);
                let truth = s.truth.take().unwrap();
                let m = c.step(&s, &cmd, DT);
                assert!(m.is_finite(), "{} {solver:?} t={t}", model.name);
                let info = *c.info();
                for l in 0..4 {
                    if info.contacts[l] != sc.phase(l, t).0 {
                        mismatched += 1;
                    }
                    let j = c.robot.joints[l][1];
                    if info.contacts[l] {
                        assert_eq!(m.q_des[j], s.joint_pos[j]);
                    } else {
                        assert_eq!(m.kp[j], cfg.swing.kp);
                    }
                }
                let fz: f64 = (0..4).map(|l| (info.body.rot * info.stance.forces_base[l]).z).sum();
                min_weight_frac = min_weight_frac.min(fz / (c.robot.mass * c.robot.gravity));
                if t >= 1.0 {
                    sum += (c.estimate().velocity - Vector3::from(truth.linear_velocity_world)).norm_squared();
                    n += 1;
                }
            }
            let rms = (sum / n as f64).sqrt();
            println!("{} {solver:?} + {estimator:?}: estimate RMS |v error| {rms:.4} m/s; contact-plan mismatches {mismatched} of 6000; min Σfz / mg {min_weight_frac:.3}", model.name);
            assert!(rms < 0.05, "{rms}");
            assert!(mismatched <= 8, "{mismatched}");
            assert!(min_weight_frac > 0.3, "{min_weight_frac}");
        }
    }
}

#[test]
fn standing_still_commands_hold_posture() {
    let model = robots::go1();
    let mut c = LocomotionController::new(&model, ControllerConfig { gait: crate::gait::GaitPreset::SlowTrot.params(), ..Default::default() }).unwrap();
    let s = RobotState::at_rest(&c.robot.standing_joints, c.robot.gravity);
    let cmd = Command::walk(0.0, 0.0, 0.0, model.standing_height);
    let m = c.step(&s, &cmd, DT);
    assert!(m.is_finite());
    // the first trot step: half the legs swing with IK targets near the standing posture
    let info = c.info();
    for l in 0..4 {
        if !info.contacts[l] {
            for k in 0..3 {
                let j = c.robot.joints[l][k];
                assert!((m.q_des[j] - s.joint_pos[j]).abs() < 0.2, "leg {l} joint {k}: {} vs {}", m.q_des[j], s.joint_pos[j]);
            }
        }
    }
}

/// With `use_wbc` at rest in a stand (all feet planned in stance), the WBC's reference forces
/// are the stance forces and its torques stay close to the stance torques plus the leg gravity,
/// the floating-base rows of the dynamics hold, and the command is finite.
#[test]
fn wbc_option_standing_matches_the_stance_torques() {
    use crate::gait::GaitPreset;
    let model = hilo_model::robots::go1();
    let mut cfg = ControllerConfig { use_wbc: true, use_truth: true, ..Default::default() };
    cfg.gait = GaitPreset::Pronk.params();
    cfg.gait.swing_ratio = 0.01;
    let mut c = LocomotionController::new(&model, cfg).unwrap();
    let mut s = RobotState::at_rest(&c.robot.standing_joints, c.robot.gravity);
    s.truth = Some(crate::io::BaseTruth { position_world: [0.0, 0.0, model.standing_height], linear_velocity_world: [0.0; 3] });
    let cmd = Command::walk(0.0, 0.0, 0.0, model.standing_height);
    let mut cfg_ref = cfg;
    cfg_ref.use_wbc = false;
    let mut c_ref = LocomotionController::new(&model, cfg_ref).unwrap();
    let m = c.step(&s, &cmd, 0.002);
    let m_ref = c_ref.step(&s, &cmd, 0.002);
    assert!(m.is_finite());
    assert!(c.info().contacts.iter().all(|&x| x), "all feet should be in stance");
    let w = c.wbc();
    assert_eq!(w.status(), crate::qp::QpStatus::Solved);
    assert!(w.tau()[..6].iter().all(|x| x.abs() < 1e-8));
    let total: f64 = w.forces().iter().map(|f| f.z).sum();
    assert!((total - c.robot.mass * c.robot.gravity).abs() < 0.1 * c.robot.mass * c.robot.gravity, "support {total}");
    for j in 0..12 {
        assert!((m.tau_ff[j] - m_ref.tau_ff[j]).abs() < 3.0, "joint {j}: wbc {} vs stance {}", m.tau_ff[j], m_ref.tau_ff[j]);
    }
}

/// The Go1 with two massless 3-joint arms on its trunk (18 joints, like the loco-manipulator):
/// the same controller type runs it, its leg commands equal the 12-joint Go1's on the same
/// readings, and the arm joints hold their standing angles with the swing gains.
#[test]
fn controller_is_sized_from_the_model_eighteen_joints() {
    use hilo_model::{Body, Inertia, Joint, Se3};
    let go1 = robots::go1();
    let mut arm = go1.clone();
    for side in [1.0, -1.0] {
        for k in 0..3 {
            let parent = if k == 0 { 0 } else { arm.bodies.len() - 1 };
            arm.bodies.push(Body { name: format!("arm{side}_{k}"), parent, placement: Se3::from_translation(hilo_model::spatial::Vec3::new(0.1, 0.05 * side, 0.05)), inertia: Inertia { mass: 0.0, com: hilo_model::spatial::Vec3::zeros(), inertia: hilo_model::spatial::Mat3::zeros() } });
            arm.joints.push(Joint { name: format!("arm{side}_{k}_joint"), lower: -1.0, upper: 1.0, ..go1.joints[k].clone() });
            arm.default_joint_pos.push(0.1 * (k as f64 + 1.0) * side);
        }
    }
    arm.validate().unwrap();
    assert_eq!(arm.nj(), 18);
    let cfg = ControllerConfig::default();
    let (mut c12, mut c18) = (LocomotionController::new(&go1, cfg).unwrap(), LocomotionController::new(&arm, cfg).unwrap());
    let sc = Scenario::trot(c12.robot, 0.5);
    let cmd = Command::walk(0.5, 0.0, 0.0, go1.standing_height);
    for k in 1..=300 {
        let s12 = sc.sensors(k as f64 * DT);
        let mut s18 = s12;
        s18.joint_pos = crate::io::Joints::from_slice(&[&s12.joint_pos[..], &arm.default_joint_pos[12..]].concat());
        s18.joint_vel = crate::io::Joints::from_slice(&[&s12.joint_vel[..], &[0.0; 6]].concat());
        let (m12, m18) = (c12.step(&s12, &cmd, DT), c18.step(&s18, &cmd, DT));
        assert_eq!((m12.nj(), m18.nj()), (12, 18));
        assert_eq!(&m18.q_des[..12], &m12.q_des[..], "step {k}");
        assert_eq!(&m18.tau_ff[..12], &m12.tau_ff[..], "step {k}");
        for j in 12..18 {
            assert_eq!((m18.q_des[j], m18.kp[j], m18.kd[j], m18.tau_ff[j]), (arm.default_joint_pos[j], cfg.swing.kp, cfg.swing.kd, 0.0));
        }
    }
    // 25 joints exceed the inline capacity: a typed error, not a panic
    let mut big = arm.clone();
    for k in 0..7 {
        big.bodies.push(Body { name: format!("extra{k}"), ..arm.bodies[13].clone() });
        big.joints.push(arm.joints[12].clone());
        big.default_joint_pos.push(0.0);
    }
    assert!(LocomotionController::new(&big, cfg).is_err());
}

/// Stance impedance: on the scripted trot (feet at rest in the world during stance) the anchors
/// stay under the feet, and the torque it adds is exactly Jᵀ K (Rᵀ(p_td − p) − r) — the same
/// controller without it, fed the same sensors, gives the rest.
#[test]
fn stance_impedance_adds_the_spring_towards_the_touchdown_point() {
    let model = robots::a1();
    let k = 300.0;
    let base = ControllerConfig { use_truth: true, ..Default::default() };
    let mut plain = LocomotionController::new(&model, base).unwrap();
    let mut imp = LocomotionController::new(&model, ControllerConfig { stance_impedance: k, ..base }).unwrap();
    let sc = Scenario::trot(plain.robot, 0.8);
    let cmd = Command::walk(0.8, 0.0, 0.0, model.standing_height);
    let (mut worst_anchor, mut worst_tau, mut checked) = (0.0f64, 0.0f64, 0);
    for n in 1..=600 {
        let t = n as f64 * DT;
        let s = sc.sensors(t);
        let a = plain.step(&s, &cmd, DT);
        let b = imp.step(&s, &cmd, DT);
        let legs = LegsState::new(&imp.robot, &s);
        let p = imp.info().body.position;
        for l in 0..4 {
            let Some(anchor) = imp.stance_anchors()[l] else { continue };
            let err = legs.rot.transpose() * (anchor - p) - legs.feet[l];
            worst_anchor = worst_anchor.max(err.norm());
            let tau = legs.jac[l].transpose() * (err * k);
            for q in 0..3 {
                let j = imp.robot.joints[l][q];
                if a.tau_ff[j].abs() < imp.robot.effort[j] - 1.0 && b.tau_ff[j].abs() < imp.robot.effort[j] - 1.0 {
                    worst_tau = worst_tau.max((b.tau_ff[j] - a.tau_ff[j] - tau[q]).abs());
                    checked += 1;
                }
            }
        }
        assert!(imp.stance_anchors().iter().zip(imp.info().contacts).all(|(a, c)| a.is_some() == c), "anchors only on stance legs");
    }
    assert!(checked > 1000, "{checked}");
    assert!(worst_tau < 1e-9, "impedance torque off by {worst_tau}");
    assert!(worst_anchor < 0.01, "feet at rest drift {worst_anchor} m from their anchors");
}
