use super::*;
use crate::legs::{LegsState, Quadruped};
use crate::testutil::Rng;
use crate::testutil::synthetic::{Noise, Scenario};
use hilo_model::{Data, forward_kinematics, robots};
use nalgebra::Vector3;

const DT: f64 = 0.002;

fn trust_of(sc: &Scenario, t: f64, ramp: f64) -> [f64; 4] {
    std::array::from_fn(|l| {
        let (c, p) = sc.phase(l, t);
        stance_trust(c, p, ramp)
    })
}

#[test]
fn synthetic_data_is_kinematically_consistent() {
    for model in [robots::go1(), robots::a1()] {
        let robot = Quadruped::from_model(&model).unwrap();
        let sc = Scenario::trot(robot, 1.0);
        let mut data = Data::new(&model);
        let mut worst_fk: f64 = 0.0;
        let mut worst_v: f64 = 0.0;
        for k in 0..500 {
            let t = 0.0123 + k as f64 * 0.0071;
            let s = sc.sensors(t);
            let tr = s.truth.unwrap();
            let mut q = vec![0.0; model.nq()];
            q[0..3].copy_from_slice(&tr.position_world);
            q[3..7].copy_from_slice(&s.imu_quaternion);
            q[7..].copy_from_slice(&s.joint_pos);
            forward_kinematics(&model, &mut data, &q);
            let legs = LegsState::new(&robot, &s);
            for l in 0..4 {
                let fk = data.o_m_f[model.legs[l].foot_frame].trans;
                worst_fk = worst_fk.max((fk - sc.foot_world(l, t)).norm());
                if sc.phase(l, t).0 {
                    let v = legs.base_velocity_from_foot(l);
                    worst_v = worst_v.max((v - Vector3::from(tr.linear_velocity_world)).norm());
                }
            }
        }
        println!("{}: worst FK foot error {worst_fk:.2e} m, worst stance-leg velocity error {worst_v:.2e} m/s", model.name);
        assert!(worst_fk < 1e-9, "{worst_fk}");
        assert!(worst_v < 1e-5, "{worst_v}");
    }
}

#[test]
fn stance_trust_ramps() {
    assert_eq!(stance_trust(false, 0.5, 0.2), 0.0);
    assert!((stance_trust(true, 0.1, 0.2) - 0.5).abs() < 1e-12);
    assert_eq!(stance_trust(true, 0.5, 0.2), 1.0);
    assert!((stance_trust(true, 0.95, 0.2) - 0.25).abs() < 1e-12);
    assert_eq!(stance_trust(true, 0.3, 0.0), 1.0);
}

/// Runs an estimator over `seconds` of the 1 m/s trot from v = 0; returns (RMS velocity error
/// over t ≥ 1 s, velocity error norm at 0.5 s, final position error).
fn run<F: FnMut(&EstimatorInput) -> BaseEstimate>(model: &hilo_model::Model, speed: f64, noise: Option<Noise>, seconds: f64, ramp: f64, mut est: F) -> (f64, f64, Vector3<f64>) {
    let robot = Quadruped::from_model(model).unwrap();
    let sc = Scenario::trot(robot, speed);
    let mut rng = Rng::new(7);
    let steps = (seconds / DT) as usize;
    let (mut sum, mut n, mut at_half) = (0.0, 0usize, f64::NAN);
    let mut last = Vector3::zeros();
    for k in 1..=steps {
        let t = k as f64 * DT;
        let mut s = sc.sensors(t);
        if let Some(nz) = noise {
            nz.apply(&mut s, &mut rng);
        }
        let legs = LegsState::new(&robot, &s);
        let input = EstimatorInput::from_legs(&legs, s.imu_accel, trust_of(&sc, t, ramp), robot.gravity, DT);
        let e = est(&input);
        let tr = s.truth.unwrap();
        let err = e.velocity - Vector3::from(tr.linear_velocity_world);
        if k == (0.5 / DT) as usize {
            at_half = err.norm();
        }
        if t >= 1.0 {
            sum += err.norm_squared();
            n += 1;
        }
        last = e.position - Vector3::from(tr.position_world);
    }
    ((sum / n as f64).sqrt(), at_half, last)
}

#[test]
fn cheap_filter_tracks_trot_velocity_with_noise() {
    for model in [robots::go1(), robots::a1()] {
        let h = model.standing_height;
        let mut f = VelocityFilter::new(VelocityFilterConfig { initial_height: h, ..Default::default() });
        let (clean, _, _) = run(&model, 1.0, None, 6.0, 0.0, |u| {
            f.update(u);
            f.estimate()
        });
        let mut f = VelocityFilter::new(VelocityFilterConfig { initial_height: h, ..Default::default() });
        let (rms, half, pos) = run(&model, 1.0, Some(Noise::TYPICAL), 6.0, 0.0, |u| {
            f.update(u);
            f.estimate()
        });
        println!("{} cheap filter, trot 1 m/s: RMS |v error| clean {clean:.4} m/s, noisy {rms:.4} m/s; |error| at 0.5 s {half:.4}; height error {:.4} m", model.name, pos.z);
        assert!(clean < 0.02, "{clean}");
        assert!(rms < 0.05, "{rms}");
        assert!(half < 0.1, "{half}");
        assert!(pos.z.abs() < 0.02, "{}", pos.z);
    }
}

#[test]
fn kalman_filter_tracks_trot_velocity_and_position_with_noise() {
    for model in [robots::go1(), robots::a1()] {
        let p0 = Vector3::new(0.0, 0.0, model.standing_height);
        let mut f = LinearKalmanFilter::new(KalmanConfig::default(), p0);
        let (clean, _, pos_clean) = run(&model, 1.0, None, 6.0, 0.2, |u| {
            f.update(u);
            f.estimate()
        });
        let mut f = LinearKalmanFilter::new(KalmanConfig::default(), p0);
        let (rms, half, pos) = run(&model, 1.0, Some(Noise::TYPICAL), 6.0, 0.2, |u| {
            f.update(u);
            f.estimate()
        });
        println!(
            "{} Kalman filter, trot 1 m/s: RMS |v error| clean {clean:.4} m/s, noisy {rms:.4} m/s; |error| at 0.5 s {half:.4}; position error after 6 s clean {:.4} m, noisy {:.4} m (z {:.4})",
            model.name,
            pos_clean.norm(),
            pos.norm(),
            pos.z
        );
        assert!(clean < 0.02, "{clean}");
        assert!(rms < 0.05, "{rms}");
        assert!(half < 0.1, "{half}");
        assert!(pos.z.abs() < 0.02, "{}", pos.z);
        assert!(pos.norm() < 0.3, "{}", pos.norm());
        assert!(f.covariance().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn estimators_hold_still_at_rest() {
    let model = robots::go1();
    let robot = Quadruped::from_model(&model).unwrap();
    let s = crate::io::RobotState::at_rest(&robot.standing_joints, robot.gravity);
    let legs = LegsState::new(&robot, &s);
    let u = EstimatorInput::from_legs(&legs, s.imu_accel, [1.0; 4], robot.gravity, DT);
    let mut kf = LinearKalmanFilter::new(KalmanConfig::default(), Vector3::new(0.0, 0.0, 0.3));
    let mut cf = VelocityFilter::new(VelocityFilterConfig::default());
    for _ in 0..2000 {
        kf.update(&u);
        cf.update(&u);
    }
    let h = -legs.feet[0].z;
    assert!(kf.estimate().velocity.norm() < 1e-9);
    assert!((kf.estimate().position.z - h).abs() < 1e-6, "{} vs {h}", kf.estimate().position.z);
    assert!(cf.estimate().velocity.norm() < 1e-12);
    assert!((cf.estimate().position.z - h).abs() < 1e-3);
}

#[test]
fn ground_plane_fits_the_feet_and_lays_the_base_on_it() {
    // feet on the plane z = 0.1 + 0.2 x − 0.15 y (plus a point off it: least squares)
    let plane = |x: f64, y: f64| 0.1 + 0.2 * x - 0.15 * y;
    let feet = [(0.2, 0.13), (0.2, -0.13), (-0.2, 0.13), (-0.2, -0.13)].map(|(x, y)| Vector3::new(x, y, plane(x, y)));
    let [a, b, c] = fit_plane(&feet).unwrap();
    assert!((a - 0.1).abs() < 1e-12 && (b - 0.2).abs() < 1e-12 && (c + 0.15).abs() < 1e-12, "{a} {b} {c}");
    assert!(fit_plane(&[Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 1.0, 0.0), Vector3::new(2.0, 2.0, 1.0)]).is_none(), "collinear points have no plane");
    // no estimate until every foot has stood once, then the low-pass converges
    let mut g = GroundPlane::new();
    g.update(&feet, [true, true, true, false], DT, 0.0);
    assert_eq!(g.slope(), [0.0, 0.0]);
    g.update(&feet, [false, false, false, true], DT, 0.0);
    assert!((g.slope()[0] - 0.2).abs() < 1e-12 && (g.slope()[1] + 0.15).abs() < 1e-12);
    // the base's up axis R ẑ with the returned roll/pitch is the plane's normal, at any heading
    let n = Vector3::new(-0.2, 0.15, 1.0).normalize();
    for yaw in [0.0, 0.7, -2.0] {
        let [roll, pitch] = g.roll_pitch(yaw);
        let r = nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw);
        let up = r * Vector3::z();
        assert!((up - n).norm() < 1e-12, "yaw {yaw}: up {up:?} vs normal {n:?}");
    }
    // filtered: one step of dt/tau of the way
    let mut f = GroundPlane::new();
    f.update(&feet, [true; 4], 0.01, 0.1);
    assert!((f.slope()[0] - 0.02).abs() < 1e-12);
}
