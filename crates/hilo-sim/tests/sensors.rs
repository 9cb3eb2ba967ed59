//! Sensors: IMU at rest, foot forces, noise statistics, config TOML.
use crate::common::*;
use hilo_sim::{SensorNoise, SimConfig, SimError};

#[test]
fn standing_sensors_read_gravity_and_weight() {
    let mut w = go1_standing(SimConfig::default(), 100.0, 2.0);
    w.step_n(2000).unwrap();
    let s = w.sensors();
    let mg = w.model().total_mass() * 9.81;
    // specific force at rest: −g in base axes (the base is slightly pitched under PD)
    let r = hilo_model::config::base_rotation(w.q());
    let expect = r.transpose() * hilo_model::spatial::Vec3::new(0.0, 0.0, 9.81);
    assert!((s.imu.linear_acceleration - expect).norm() < 1e-6);
    assert!(s.imu.angular_velocity.norm() < 1e-6);
    let total: hilo_model::spatial::Vec3 = s.foot_force.iter().sum();
    assert!((total.z - mg).abs() < 1e-3 * mg && total.xy().norm() < 1e-3 * mg);
    assert!(s.foot_contact.iter().all(|&c| c));
    assert_eq!(s.num_contacts, 4);
}

#[test]
fn noise_has_the_configured_spread() {
    let mut w = go1_standing(SimConfig::default(), 100.0, 2.0);
    w.step_n(500).unwrap();
    w.set_sensor_noise(SensorNoise { gyro: 0.01, joint_pos: 0.002, ..Default::default() });
    w.seed(5);
    let (mut s2, mut j2, n) = (0.0, 0.0, 2000);
    for _ in 0..n {
        w.step().unwrap();
        let s = w.sensors();
        s2 += (s.imu.angular_velocity - s.base_angular_velocity).norm_squared() / 3.0;
        j2 += (s.joint_pos_measured[4] - s.joint_pos[4]).powi(2);
    }
    let (gyro, jp) = ((s2 / n as f64).sqrt(), (j2 / n as f64).sqrt());
    println!("noise: gyro std {gyro:.5} (0.01), joint std {jp:.6} (0.002)");
    assert!((gyro - 0.01).abs() < 0.0005 && (jp - 0.002).abs() < 0.0002);
}

#[test]
fn config_from_toml_with_defaults_and_validation() {
    let c = SimConfig::from_toml("dt = 0.002\niterations = 50").unwrap();
    assert_eq!(c.dt, 0.002);
    assert_eq!(c.iterations, 50);
    assert_eq!(c.erp, SimConfig::default().erp);
    assert!(matches!(SimConfig::from_toml("dtt = 0.002"), Err(SimError::Toml(_))));
    assert!(matches!(SimConfig::from_toml("dt = -1.0"), Err(SimError::Config { .. })));
}

#[test]
fn mit_noise_preset_has_the_documented_values_and_spread() {
    let n0 = SensorNoise::default();
    assert_eq!((n0.gyro, n0.accel, n0.orientation, n0.joint_pos), (0.0, 0.0, 0.0, 0.0));
    let mit = SensorNoise::mit();
    assert_eq!((mit.accel, mit.gyro, mit.orientation), (0.005, 0.005, 0.003));
    assert_eq!((mit.joint_pos, mit.joint_vel, mit.joint_torque), (0.0, 0.0, 0.0));
    let mut w = go1_standing(SimConfig::default(), 100.0, 2.0);
    w.step_n(200).unwrap();
    w.set_sensor_noise(mit);
    w.seed(9);
    let (mut g2, mut q2, n) = (0.0, 0.0, 2000);
    for _ in 0..n {
        w.step().unwrap();
        let s = w.sensors();
        g2 += (s.imu.angular_velocity - s.base_angular_velocity).norm_squared() / 3.0;
        let (a, b) = (s.imu.quaternion, s.base_quaternion);
        let dotq = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]).abs().min(1.0);
        q2 += (2.0 * dotq.acos()).powi(2) / 3.0; // rotation angle² spread over 3 axes
        assert_eq!(s.joint_pos_measured, s.joint_pos);
    }
    let (g, qa) = ((g2 / n as f64).sqrt(), (q2 / n as f64).sqrt());
    println!("mit noise: gyro std {g:.5} (0.005), orientation std {qa:.5} (0.003)");
    assert!((g - 0.005).abs() < 0.0003 && (qa - 0.003).abs() < 0.0003);
}
