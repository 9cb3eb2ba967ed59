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
