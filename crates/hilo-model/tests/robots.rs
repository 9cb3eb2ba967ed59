//! Built-in robot numbers.

use hilo_model::{robots, CollisionKind, FrameKind};

#[test]
fn go1_and_a1_masses_match_their_urdfs() {
    let go1 = robots::go1();
    assert!((go1.total_mass() - 12.031448).abs() < 1e-9, "go1 mass {}", go1.total_mass());
    let a1 = robots::a1();
    assert!((a1.total_mass() - 16.223).abs() < 1e-9, "a1 mass {}", a1.total_mass());
    for m in [&go1, &a1] {
        m.validate().unwrap();
        assert_eq!(m.nj(), 12);
        assert_eq!(m.nq(), 19);
        assert_eq!(m.nv(), 18);
        let names: Vec<_> = m.legs.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["FR", "FL", "RR", "RL"]);
        assert_eq!(m.collisions.iter().filter(|c| c.kind == CollisionKind::Foot).count(), 4);
        assert_eq!(m.collisions.iter().filter(|c| c.kind == CollisionKind::Knee).count(), 4);
        assert_eq!(m.collisions.iter().filter(|c| c.kind == CollisionKind::Trunk).count(), 1);
        assert!(m.frames.iter().any(|f| f.kind == FrameKind::Camera));
        assert!(m.frames.iter().any(|f| f.kind == FrameKind::Imu));
    }
    // leg order FR, FL, RR, RL with joints (abduction, thigh, calf)
    assert_eq!(go1.joints[0].name, "FR_hip_joint");
    assert_eq!(go1.joints[4].name, "FL_thigh_joint");
    assert_eq!(go1.joints[11].name, "RL_calf_joint");
}

#[test]
fn standing_height_follows_from_the_default_pose() {
    // (0, 0.9, -1.8) with equal links puts the foot 2·l·cos(0.9) below the hip; plus the sphere
    let go1 = robots::go1();
    let expect = 2.0 * 0.213 * 0.9f64.cos() + 0.02;
    assert!((go1.standing_height - expect).abs() < 1e-12);
    let a1 = robots::a1();
    assert!((a1.standing_height - (2.0 * 0.2 * 0.9f64.cos() + 0.02)).abs() < 1e-12);
}

#[test]
fn torque_speed_curve() {
    let go1 = robots::go1();
    let m = go1.joints[2].motor;
    assert_eq!(m.torque_bounds(0.0), (-35.55, 35.55));
    let (lo, hi) = m.torque_bounds(10.03);
    assert!((hi - 35.55 * 0.5).abs() < 1e-9 && lo == -35.55);
    assert_eq!(m.torque_bounds(-30.0), (0.0, 35.55));
    assert_eq!(m.clip_torque(100.0, 0.0), 35.55);
    let a1 = robots::a1();
    assert_eq!(a1.joints[0].motor.torque_bounds(15.0), (-33.5, 33.5));
}

#[test]
fn unknown_robot_names_the_choices() {
    let err = robots::by_name("spot").unwrap_err().to_string();
    assert!(err.contains("spot") && err.contains("go1") && err.contains("a1"), "{err}");
}
