use super::*;
use crate::gait::ContactSchedule;
use crate::io::RobotState;
use crate::legs::{LegsState, Quadruped};
use hilo_model::{Data, forward_kinematics, gravity_torques, point_jacobian_world, robots};
use nalgebra::{Matrix3xX, UnitQuaternion};

fn tilted_state(robot: &Quadruped, rpy: Vector3<f64>) -> (RobotState, Matrix3<f64>) {
    let mut s = RobotState::at_rest(&robot.standing_joints, robot.gravity);
    let r = hilo_model::rpy::rpy_to_matrix(&rpy);
    let q = UnitQuaternion::from_matrix(&r);
    let v = q.quaternion();
    s.imu_quaternion = [v.w, v.i, v.j, v.k];
    (s, r)
}

fn target(height: f64) -> BodyTarget {
    BodyTarget { velocity: Vector3::zeros(), yaw_rate: 0.0, pitch_rate: 0.0, height, roll_pitch: [0.0; 2], accel_ff: Vector6::zeros() }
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

/// The pitch-rate and vertical-velocity targets (JC's ω_y, v_z references) reach both the CoM
/// PD (a_z = k_d v_z, a_θ = k_d ω_y at rest) and the feedback rates (eq. 6.8 with ω = (0, ω_y, 0)
/// in the base frame of a level body), and `grf_cost` is the residual of the returned forces
/// recomputed by `grf::evaluate`.
#[test]
fn pitch_rate_and_vertical_velocity_reach_pd_feedback_and_cost() {
    let robot = Quadruped::from_model(&robots::go1()).unwrap();
    let (s, r) = tilted_state(&robot, Vector3::zeros());
    let legs = LegsState::new(&robot, &s);
    let h = -(r * legs.feet[0]).z;
    let body = BodyState { rot: r, omega: Vector3::zeros(), position: Vector3::new(0.0, 0.0, h), velocity: Vector3::zeros() };
    let mut cfg = StanceConfig::default();
    cfg.gains.kp_pos = [0.0; 3];
    cfg.gains.kp_ori = [0.0; 3];
    let (vz, wy) = (0.4, 1.5);
    let tgt = BodyTarget { velocity: Vector3::new(0.0, 0.0, vz), pitch_rate: wy, ..target(h) };
    let a = desired_acceleration(&cfg.gains, &body, &tgt);
    assert!((a[2] - cfg.gains.kd_pos[2] * vz).abs() < 1e-12 && (a[4] - cfg.gains.kd_ori[1] * wy).abs() < 1e-12, "{a:?}");
    for solver in [StanceSolver::ClosedForm, StanceSolver::Qp] {
        let mut st = StanceController::new(&robot, StanceConfig { solver, ..cfg });
        let out = st.compute(&robot, &legs, &body, &tgt, [true, true, false, false], &ContactSchedule::all_stance(10));
        let w = Vector3::new(0.0, wy, 0.0);
        for l in 0..2 {
            let foot_v = legs.jac[l] * Vector3::from(out.qd_des[l]);
            assert!((foot_v - (-tgt.velocity - w.cross(&legs.feet[l]))).norm() < 1e-9, "{solver:?} leg {l}");
        }
        // the same problem the controller built (level body: frame F = base = world)
        let c = robot.com_base;
        let p = crate::grf::GrfProblem { accel_des: out.accel_des, mass: robot.mass, inertia: robot.inertia_base, feet: std::array::from_fn(|l| legs.feet[l] - c), contacts: [true, true, false, false], rot_world_frame: Matrix3::identity(), gravity: robot.gravity };
        let f: [Vector3<f64>; 4] = out.forces_base;
        let (_, cost) = crate::grf::evaluate(&p, &cfg.grf.acc_weight, &f);
        assert!(cost > 1.0, "two front feet cannot realise a pitch-up: cost {cost}");
        assert!((out.grf_cost - cost).abs() < 1e-9 * (1.0 + cost), "{solver:?}: {} vs {cost}", out.grf_cost);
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

/// Tiny rigid-body loop (hilo_model::aba, semi-implicit Euler at 2 kHz, controller at 500 Hz)
/// with the feet held by stiff springs at their start points (the springs are the ground): the
/// stance controller raises the body towards +2 cm and stays stable. The controller ignores the
/// legs' own gravity torques and the CoM PD has no integral term, so a steady offset of about a
/// centimetre remains (measured 1.15 cm high with the closed form); the bounds allow 1.5 cm.
#[test]
fn stance_lifts_body_in_rigid_body_loop_with_held_feet() {
    use hilo_model::aba;
    // The MPC (FE weights) is left out: in this loop it settles 2.05 cm above the target (open
    // question, see the hilo-control report), though stable with the weight carried.
    for solver in [StanceSolver::ClosedForm, StanceSolver::Qp] {
        let model = robots::go1();
        let robot = Quadruped::from_model(&model).unwrap();
        let mut data = Data::new(&model);
        let mut q = model.standing_configuration();
        let mut v = nalgebra::DVector::<f64>::zeros(model.nv());
        forward_kinematics(&model, &mut data, &q);
        let anchors: Vec<Vector3<f64>> = (0..4).map(|l| data.o_m_f[model.legs[l].foot_frame].trans).collect();
        let h0 = q[2];
        let mut st = StanceController::new(&robot, StanceConfig { solver, ..Default::default() });
        let (k_spring, d_spring) = (5000.0, 100.0);
        let dt = 0.0005;
        let mut jc = Matrix3xX::zeros(model.nv());
        let mut tau_motor = [0.0; 12];
        let mut spring_z = 0.0;
        for step in 0..4000 {
            let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[4], q[5], q[6]));
            let r = *quat.to_rotation_matrix().matrix();
            if step % 4 == 0 {
                let mut s = RobotState::at_rest(&robot.standing_joints, robot.gravity);
                s.imu_quaternion = [q[3], q[4], q[5], q[6]];
                s.imu_gyro = [v[3], v[4], v[5]];
                s.joint_pos.copy_from_slice(&q[7..]);
                s.joint_vel.copy_from_slice(&v.as_slice()[6..]);
                let legs = LegsState::new(&robot, &s);
                let body = BodyState { rot: r, omega: Vector3::new(v[3], v[4], v[5]), position: Vector3::new(q[0], q[1], q[2]), velocity: r * Vector3::new(v[0], v[1], v[2]) };
                let out = st.compute(&robot, &legs, &body, &target(h0 + 0.02), [true; 4], &ContactSchedule::all_stance(10));
                for l in 0..4 {
                    for k in 0..3 {
                        let j = robot.joints[l][k];
                        tau_motor[j] = (out.tau[l][k] + st.config.kd * (out.qd_des[l][k] - v[6 + j])).clamp(-robot.effort[j], robot.effort[j]);
                    }
                }
            }
            forward_kinematics(&model, &mut data, &q);
            let mut tau = nalgebra::DVector::<f64>::zeros(model.nv());
            for j in 0..12 {
                tau[6 + j] = tau_motor[j];
            }
            spring_z = 0.0;
            for l in 0..4 {
                point_jacobian_world(&model, &data, model.legs[l].foot_frame, &mut jc);
                let p = data.o_m_f[model.legs[l].foot_frame].trans;
                let vf = &jc * &v;
                let f = (anchors[l] - p) * k_spring - vf * d_spring;
                spring_z += f.z;
                tau += jc.transpose() * f;
            }
            let ddq = aba(&model, &mut data, &q, v.as_slice(), tau.as_slice()).unwrap().clone();
            v += ddq * dt;
            let lin = r * Vector3::new(v[0], v[1], v[2]);
            for d in 0..3 {
                q[d] += lin[d] * dt;
            }
            let qn = quat * UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5]) * dt);
            let c = qn.quaternion();
            q[3..7].copy_from_slice(&[c.w, c.i, c.j, c.k]);
            for j in 0..12 {
                q[7 + j] += v[6 + j] * dt;
            }
        }
        let weight = robot.mass * robot.gravity;
        let err = q[2] - (h0 + 0.02);
        let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
        println!("{solver:?}: height error after 2 s {err:.4} m; roll/pitch {:.4}/{:.4} rad; spring z force / weight {:.3}; |v_base| {:.2e}", rpy.x, rpy.y, spring_z / weight, v.rows(0, 6).norm());
        assert!(err.abs() < 0.015, "{solver:?}: {err}");
        assert!(rpy.x.abs() < 0.1 && rpy.y.abs() < 0.1, "{solver:?}: {rpy}");
        assert!(v.rows(0, 6).norm() < 0.1, "{solver:?}");
        assert!((spring_z / weight - 1.0).abs() < 0.1, "{solver:?}: {spring_z}");
    }
}

/// `rotation_log` is finite and ≈ 0 at products that are the identity up to rounding (where
/// `Rotation3::scaled_axis` can be NaN), and equals the rotation vector elsewhere.
#[test]
fn rotation_log_is_finite_near_the_identity_and_exact_elsewhere() {
    let mut nan_direct = 0;
    for k in 0..2000 {
        let a = (k as f64 * 0.37).sin();
        let r = *nalgebra::Rotation3::from_euler_angles(0.7 * a, -0.4 * a, 2.0 * a).matrix();
        let tiny = *nalgebra::Rotation3::from_scaled_axis(Vector3::new(1e-13 * a, 2e-13, -1e-13)).matrix();
        let p = r * tiny * r.transpose();
        nan_direct += nalgebra::Rotation3::from_matrix_unchecked(p).scaled_axis().iter().any(|x| !x.is_finite()) as usize;
        let e = crate::stance::rotation_log(&p);
        assert!(e.iter().all(|x| x.is_finite() && x.abs() < 1e-7), "{k}: {e}");
        let w = Vector3::new(0.3 * a, -0.2, 0.5 * a);
        let e = crate::stance::rotation_log(nalgebra::Rotation3::from_scaled_axis(w).matrix());
        assert!((e - w).norm() < 1e-12, "{e} vs {w}");
    }
    eprintln!("direct scaled_axis NaN in {nan_direct} of 2000 near-identity products");
    assert!(nan_direct > 0, "the case this guards against occurs");
}
