use super::*;
use crate::gait::ContactSchedule;
use crate::io::RobotState;
use crate::legs::{LegsState, Quadruped};
use hilo_model::{Data, forward_kinematics, gravity_torques, point_jacobian_world, robots};
use nalgebra::{Matrix3xX, UnitQuaternion};

fn tilted_state(robot: &Quadruped, rpy: Vector3<f64>) -> (RobotState, Matrix3<f64>) {
    let mut s = RobotState::at_rest(robot.standing_joints, robot.gravity);
    let r = hilo_model::rpy::rpy_to_matrix(&rpy);
    let q = UnitQuaternion::from_matrix(&r);
    let v = q.quaternion();
    s.imu_quaternion = [v.w, v.i, v.j, v.k];
    (s, r)
}

fn target(height: f64) -> BodyTarget {
    BodyTarget { velocity: Vector3::zeros(), yaw_rate: 0.0, height, roll_pitch: [0.0; 2], accel_ff: Vector6::zeros() }
}

/// τ = −Jᵀf equals minus the joint rows of Σ J_cᵀ f from hilo-model's world point Jacobians, and
/// a standing solution balances the full-model gravity on the base rows.
#[test]
fn stance_torques_match_model_contact_jacobians_and_balance_gravity() {
    for model in [robots::go1(), robots::a1()] {
        let robot = Quadruped::from_model(&model).unwrap();
        for solver in [StanceSolver::ClosedForm, StanceSolver::Qp] {
            for rpy in [Vector3::zeros(), Vector3::new(0.04, -0.06, 0.9)] {
                let (s, r) = tilted_state(&robot, rpy);
                let legs = LegsState::new(&robot, &s);
                let h = -(r * legs.feet[0]).z;
                let body = BodyState { rot: r, omega: Vector3::zeros(), position: Vector3::new(0.3, -0.2, h), velocity: Vector3::zeros() };
                let mut cfg = StanceConfig { solver, ..Default::default() };
                cfg.gains.kp_ori = [0.0; 3]; // hold the tilt: no orientation correction
                let mut st = StanceController::new(&robot, cfg);
                let out = st.compute(&robot, &legs, &body, &target(h), [true; 4], &ContactSchedule::all_stance(10));
                assert_eq!(out.status, QpStatus::Solved);
                // full model at this pose
                let mut q = vec![0.0; model.nq()];
                q[0..3].copy_from_slice(body.position.as_slice());
                q[3..7].copy_from_slice(&s.imu_quaternion);
                q[7..].copy_from_slice(&s.joint_pos);
                let mut data = Data::new(&model);
                forward_kinematics(&model, &mut data, &q);
                let mut jc = Matrix3xX::zeros(model.nv());
                let mut gen_f = nalgebra::DVector::zeros(model.nv());
                for l in 0..4 {
                    point_jacobian_world(&model, &data, model.legs[l].foot_frame, &mut jc);
                    gen_f += jc.transpose() * (r * out.forces_base[l]);
                }
                for l in 0..4 {
                    for k in 0..3 {
                        let j = 6 + robot.joints[l][k];
                        assert!((out.tau[l][k] + gen_f[j]).abs() < 1e-9, "{} leg {l} joint {k}: {} vs {}", model.name, out.tau[l][k], -gen_f[j]);
                    }
                }
                let g = gravity_torques(&model, &mut data, &q).clone();
                let base_err = (0..6).map(|k| (g[k] - gen_f[k]).abs()).fold(0.0, f64::max);
                let weight = robot.mass * robot.gravity;
                assert!(base_err < 0.01 * weight, "{} {solver:?} base rows off by {base_err}", model.name);
            }
        }
    }
}

#[test]
fn com_pd_signs_and_clips() {
    let g = ComPdGains::default();
    let body = BodyState { rot: Matrix3::identity(), omega: Vector3::zeros(), position: Vector3::new(0.0, 0.0, 0.25), velocity: Vector3::zeros() };
    let a = desired_acceleration(&g, &body, &target(0.27));
    assert!((a[2] - 50.0 * 0.02).abs() < 1e-12);
    let mut t = target(0.25);
    t.velocity = Vector3::new(10.0, 0.0, 0.0);
    assert_eq!(desired_acceleration(&g, &body, &t)[0], 30.0);
    let rolled = BodyState { rot: hilo_model::rpy::rpy_to_matrix(&Vector3::new(0.1, 0.0, 1.3)), ..body };
    let a = desired_acceleration(&g, &rolled, &target(0.25));
    assert!((a[3] + 5.0).abs() < 1e-9, "{}", a[3]);
    assert!(a[4].abs() < 1e-9 && a[5].abs() < 1e-12);
    // the yaw-aligned velocity: moving along world y with yaw 90° is forward
    let turned = BodyState { rot: hilo_model::rpy::yaw_matrix(std::f64::consts::FRAC_PI_2), velocity: Vector3::new(0.0, 0.5, 0.0), ..body };
    let mut t = target(0.25);
    t.velocity = Vector3::new(0.5, 0.0, 0.0);
    let a = desired_acceleration(&g, &turned, &t);
    assert!(a[0].abs() < 1e-12 && a[1].abs() < 1e-12);
}

#[test]
fn velocity_feedback_rates_follow_eq_6_8() {
    let robot = Quadruped::from_model(&robots::go1()).unwrap();
    let (s, _) = tilted_state(&robot, Vector3::new(0.02, 0.05, 0.0));
    let legs = LegsState::new(&robot, &s);
    let v = Vector3::new(0.8, -0.1, 0.05);
    let w = Vector3::new(0.0, 0.1, 0.6);
    for l in 0..4 {
        let qd = feedback_joint_rates(&robot, &legs, l, &v, &w);
        let foot_v = legs.jac[l] * Vector3::from(qd);
        assert!((foot_v - (-v - w.cross(&legs.feet[l]))).norm() < 1e-12);
    }
}

#[test]
fn mpc_stance_pushes_on_stance_feet_only() {
    let robot = Quadruped::from_model(&robots::go1()).unwrap();
    let (s, r) = tilted_state(&robot, Vector3::new(0.0, 0.0, 0.4));
    let legs = LegsState::new(&robot, &s);
    let h = -(r * legs.feet[0]).z;
    let body = BodyState { rot: r, omega: Vector3::zeros(), position: Vector3::new(0.0, 0.0, h), velocity: Vector3::new(0.3, 0.0, 0.0) };
    let mut st = StanceController::new(&robot, StanceConfig { solver: StanceSolver::Mpc, ..Default::default() });
    let contacts = [true, false, false, true];
    let rows: Vec<[bool; 4]> = (0..10).map(|k| if (k / 5) % 2 == 0 { contacts } else { [false, true, true, false] }).collect();
    let out = st.compute(&robot, &legs, &body, &target(h), contacts, &ContactSchedule::from_rows(&rows));
    assert_eq!(out.status, QpStatus::Solved);
    assert!(!out.fallback_used);
    for l in 0..4 {
        let fw = r * out.forces_base[l];
        if contacts[l] {
            assert!(fw.z > 0.1 * robot.mass * robot.gravity - 1e-6, "leg {l}: {fw}");
        } else {
            assert_eq!(out.forces_base[l], Vector3::zeros());
            assert_eq!(out.tau[l], [0.0; 3]);
        }
    }
    let total: f64 = (0..4).map(|l| (r * out.forces_base[l]).z).sum();
    assert!(total > 0.5 * robot.mass * robot.gravity && total < 3.0 * robot.mass * robot.gravity, "{total}");
}
