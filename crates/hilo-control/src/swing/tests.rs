use super::*;
use crate::io::RobotState;
use crate::legs::{LegsState, Quadruped};
use hilo_model::robots;

fn input(progress: f64, v: Vector3<f64>) -> SwingInput {
    SwingInput { progress, swing_duration: 0.25, stance_duration: 0.25, velocity: v, omega: Vector3::zeros(), height: 0.27, residual: Vector3::zeros(), velocity_des: Vector3::zeros() }
}

#[test]
fn trajectory_passes_key_points_and_is_c1() {
    let t = SwingTrajectory::new(Vector3::new(0.1, -0.13, -0.28), Vector3::new(0.25, -0.12, -0.26), 0.1);
    assert!((t.eval(0.0).0 - t.start).norm() < 1e-15);
    assert!((t.eval(0.5).0 - t.mid).norm() < 1e-15);
    assert!((t.eval(1.0).0 - t.end).norm() < 1e-15);
    assert!((t.mid.z - (-0.26 + 0.1)).abs() < 1e-15);
    // zero velocity at lift-off and landing
    assert!(t.eval(0.0).1.norm() < 1e-15 && t.eval(1.0).1.norm() < 1e-15);
    // derivative = finite difference, and no jumps in position or derivative (C¹)
    let n = 2000;
    let h = 1e-6;
    let (mut max_dp, mut max_dd, mut max_fd): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let s = k as f64 / n as f64;
        let s2 = (k + 1) as f64 / n as f64;
        let (p, d) = t.eval(s);
        let (p2, d2) = t.eval(s2);
        max_dp = max_dp.max((p2 - p).norm());
        max_dd = max_dd.max((d2 - d).norm());
        if s > h && s < 1.0 - h {
            let fd = (t.eval(s + h).0 - t.eval(s - h).0) / (2.0 * h);
            max_fd = max_fd.max((fd - d).norm());
        }
    }
    assert!(max_dp < 1e-3, "{max_dp}");
    assert!(max_dd < 1e-2, "{max_dd}");
    assert!(max_fd < 1e-6, "{max_fd}");
    // apex is the mid point
    let zmax = (0..=n).map(|k| t.eval(k as f64 / n as f64).0.z).fold(f64::MIN, f64::max);
    assert!((zmax - t.mid.z).abs() < 1e-12);
}

#[test]
fn raibert_landing_is_under_the_hip_at_rest_and_clipped_when_fast() {
    let robot = Quadruped::from_model(&robots::go1()).unwrap();
    let sw = SwingController::new(SwingConfig::default());
    let i = Matrix3::identity();
    for l in 0..4 {
        let g = &robot.legs[l];
        let hip = g.hip_offset + Vector3::new(0.0, g.l_hip, 0.0);
        let p = sw.landing(&robot, &i, l, &input(0.0, Vector3::zeros()));
        assert!((p - Vector3::new(hip.x, hip.y, -0.27)).norm() < 1e-12);
        // 0.4 m/s forward, 0.25 s stance: + 0.05 m (unclipped)
        let p = sw.landing(&robot, &i, l, &input(0.0, Vector3::new(0.4, 0.2, 0.0)));
        assert!((p.x - hip.x - 0.05).abs() < 1e-12 && (p.y - hip.y - 0.025).abs() < 1e-12);
        // 3 m/s forward, 1 m/s lateral: clipped to 0.15 / 0.08
        let p = sw.landing(&robot, &i, l, &input(0.0, Vector3::new(3.0, -1.0, 0.0)));
        assert!((p.x - hip.x - 0.15).abs() < 1e-12 && (p.y - hip.y + 0.08).abs() < 1e-12);
        // residual adds; z clipped to the range
        let mut u = input(0.0, Vector3::zeros());
        u.residual = Vector3::new(0.02, -0.01, -0.5);
        let p = sw.landing(&robot, &i, l, &u);
        assert!((p - Vector3::new(hip.x + 0.02, hip.y - 0.01, -0.35)).norm() < 1e-12);
    }
}

#[test]
fn swing_targets_round_trip_through_ik_and_track_the_curve() {
    for model in [robots::go1(), robots::a1()] {
        let robot = Quadruped::from_model(&model).unwrap();
        let mut state = RobotState::at_rest(&robot.standing_joints, robot.gravity);
        // a pitched, rolled, yawed body
        let rot = hilo_model::rpy::rpy_to_matrix(&Vector3::new(0.05, -0.08, 0.7));
        let uq = nalgebra::UnitQuaternion::from_matrix(&rot);
        let qv = uq.quaternion();
        state.imu_quaternion = [qv.w, qv.i, qv.j, qv.k];
        let legs = LegsState::new(&robot, &state);
        let mut sw = SwingController::new(SwingConfig::default());
        let r_level = level_rotation(&legs.rot);
        for l in 0..4 {
            let mut worst: f64 = 0.0;
            let mut worst_v: f64 = 0.0;
            for k in 0..=50 {
                let s = k as f64 / 50.0;
                let u = input(s, Vector3::new(0.5, 0.1, 0.0));
                let tgt = sw.leg_target(&robot, &legs, l, &u);
                assert!(!tgt.clamped);
                let (p_h, d_h) = sw.trajectory(l).eval(s);
                let p_b = r_level.transpose() * p_h;
                // IK round trip: FK of the joint targets is the planned foot point
                let fk = robot.legs[l].foot_position_in_base(tgt.q);
                worst = worst.max((fk - p_b).norm());
                let v_b = r_level.transpose() * d_h / u.swing_duration;
                worst_v = worst_v.max((robot.legs[l].jacobian(tgt.q) * Vector3::from(tgt.qd) - v_b).norm());
            }
            assert!(worst < 1e-9, "{} leg {l}: {worst}", model.name);
            assert!(worst_v < 1e-9, "{} leg {l}: {worst_v}", model.name);
            // the lift-off key point is the foot where the swing began
            assert!((sw.trajectory(l).start - r_level * legs.feet[l]).norm() < 1e-12);
            sw.set_stance(l);
        }
    }
}

#[test]
fn unreachable_targets_are_pulled_into_reach() {
    let robot = Quadruped::from_model(&robots::go1()).unwrap();
    let g = &robot.legs[0];
    let far = g.hip_offset + Vector3::new(0.0, 0.0, -1.0);
    let t = leg_ik(&robot, 0, far, Vector3::zeros(), [0.0, 0.8, -1.6]);
    assert!(t.clamped);
    assert!(t.q.iter().all(|x| x.is_finite()));
    let fk = g.foot_position_in_base(t.q);
    assert!((fk - g.hip_offset).norm() > 0.9 * g.reach().1);
}
