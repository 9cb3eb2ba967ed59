//! Shared test helpers.
#![allow(dead_code, reason = "each test module uses a subset")]

use hilo_model::spatial::Vec3;
use hilo_model::{forward_kinematics, Data, Model};
use hilo_sim::{MotorCommand, SimConfig, Terrain, World};

/// Go1 world on flat ground with a PD hold of the default pose.
pub fn go1_standing(config: SimConfig, kp: f64, kd: f64) -> World {
    let model = hilo_model::robots::go1();
    let mut w = World::new(model.clone(), Terrain::default(), config).unwrap();
    w.set_command(&MotorCommand::pd(&model.default_joint_pos, kp, kd)).unwrap();
    w.reset_standing(model.standing_height).unwrap();
    w
}

/// Lowest foot-sphere bottom (m) of configuration `q` relative to flat ground at 0.
pub fn lowest_foot(model: &Model, q: &[f64]) -> f64 {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    model
        .collisions
        .iter()
        .filter(|c| c.kind == hilo_model::CollisionKind::Foot)
        .map(|c| {
            let p = d.o_m_i[c.body].compose(&c.placement).trans;
            let r = match c.shape {
                hilo_model::Shape::Sphere { radius } => radius,
                _ => 0.0,
            };
            p.z - r
        })
        .fold(f64::INFINITY, f64::min)
}

/// Rotation about y by `angle` as a (w, x, y, z) quaternion.
pub fn quat_y(angle: f64) -> [f64; 4] {
    [(angle / 2.0).cos(), 0.0, (angle / 2.0).sin(), 0.0]
}

/// Horizontal speed of the base (m/s), world.
pub fn planar_speed(w: &World) -> f64 {
    let v = w.sensors().base_linear_velocity_world;
    Vec3::new(v.x, v.y, 0.0).norm()
}

/// Go1 with no damping, no dry friction, and (optionally) zero gravity: a conservative system.
pub fn conservative_go1(gravity: bool) -> Model {
    let mut m = hilo_model::robots::go1();
    for j in m.joints.iter_mut() {
        j.damping = 0.0;
        j.friction = 0.0;
    }
    if !gravity {
        m.gravity = Vec3::zeros();
    }
    m
}

/// Config without contacts nearby and without joint limits.
pub fn free_config(dt: f64) -> SimConfig {
    SimConfig { dt, joint_limits: false, max_kinetic_energy: 1e9, ..Default::default() }
}

/// Far-away ground.
pub fn no_ground() -> Terrain {
    Terrain::Flat { height: -1e4 }
}

/// A single rigid box (the floating base only), `size` full sides (m), `mass` (kg).
pub fn box_model(size: Vec3, mass: f64) -> Model {
    use hilo_model::spatial::{Inertia, Mat3, Se3};
    use hilo_model::{Body, Collision, CollisionKind, Frame, FrameKind, Shape};
    let i = Mat3::from_diagonal(&Vec3::new(
        mass * (size.y * size.y + size.z * size.z) / 12.0,
        mass * (size.x * size.x + size.z * size.z) / 12.0,
        mass * (size.x * size.x + size.y * size.y) / 12.0,
    ));
    Model {
        name: "box".into(),
        bodies: vec![Body { name: "box".into(), parent: 0, placement: Se3::identity(), inertia: Inertia { mass, com: Vec3::zeros(), inertia: i } }],
        joints: vec![],
        frames: vec![Frame { name: "box".into(), body: 0, placement: Se3::identity(), kind: FrameKind::Body }],
        collisions: vec![Collision { name: "box".into(), body: 0, placement: Se3::identity(), shape: Shape::Box { size }, kind: CollisionKind::Other }],
        legs: vec![],
        gravity: Vec3::new(0.0, 0.0, -9.81),
        default_joint_pos: vec![],
        standing_height: size.z / 2.0,
    }
}

/// A single rigid ball (the floating base only) of radius `r` (m) and mass `mass` (kg).
pub fn ball_model(r: f64, mass: f64) -> Model {
    let mut m = box_model(Vec3::new(r, r, r), mass);
    m.bodies[0].inertia.inertia = hilo_model::spatial::Mat3::identity() * (0.4 * mass * r * r);
    m.collisions[0].shape = hilo_model::Shape::Sphere { radius: r };
    m.standing_height = r;
    m
}
