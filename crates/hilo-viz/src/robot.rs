//! Draws a [`Model`] at a configuration: trunk box, links as capsules between joint origins,
//! feet coloured by contact, and an optional commanded-velocity arrow.

use crate::canvas::Rgb;
use crate::scene::Scene;
use hilo_model::{CollisionKind, Data, FrameKind, Model, Shape};
use hilo_model::spatial::Vec3;

/// Colours and sizes of the robot drawing.
#[derive(Clone, Copy, Debug)]
pub struct RobotStyle {
    /// Link capsule radius (m).
    pub link_radius: f64,
    /// Link colour.
    pub link: Rgb,
    /// Trunk colour.
    pub trunk: Rgb,
    /// Foot colour while in contact.
    pub foot_contact: Rgb,
    /// Foot colour in the air.
    pub foot_air: Rgb,
}

impl Default for RobotStyle {
    fn default() -> Self {
        RobotStyle { link_radius: 0.018, link: Rgb(60, 60, 70), trunk: Rgb(230, 140, 40), foot_contact: Rgb(40, 190, 60), foot_air: Rgb(220, 50, 50) }
    }
}

/// Draws the robot whose placements are in `data` (after [`hilo_model::forward_kinematics`]).
/// `contacts[leg]` colours the feet (legs without an entry count as in the air).
pub fn draw_robot(scene: &mut Scene, model: &Model, data: &Data, contacts: &[bool], style: &RobotStyle) {
    for c in &model.collisions {
        if let (CollisionKind::Trunk, Shape::Box { size }) = (c.kind, c.shape) {
            let pose = data.o_m_i[c.body].compose(&c.placement);
            scene.draw_box(&pose, &size, style.trunk);
        }
    }
    for (i, b) in model.bodies.iter().enumerate().skip(1) {
        if b.parent != 0 {
            scene.draw_capsule(&data.o_m_i[b.parent].trans, &data.o_m_i[i].trans, style.link_radius, style.link);
        }
    }
    for (fi, f) in model.frames.iter().enumerate() {
        if f.kind == FrameKind::Foot {
            let a = data.o_m_i[f.body].trans;
            let p = data.o_m_f[fi].trans;
            scene.draw_capsule(&a, &p, style.link_radius, style.link);
            let leg = model.legs.iter().position(|l| l.foot_frame == fi);
            let touching = leg.and_then(|l| contacts.get(l).copied()).unwrap_or(false);
            let r = model
                .collisions
                .iter()
                .find(|c| c.kind == CollisionKind::Foot && c.body == f.body)
                .and_then(|c| if let Shape::Sphere { radius } = c.shape { Some(radius) } else { None })
                .unwrap_or(0.02);
            scene.draw_sphere(&p, r * 1.3, if touching { style.foot_contact } else { style.foot_air });
        }
    }
}

/// Draws a velocity arrow starting just above the base (`v_world` in m/s, drawn 0.5 s long).
pub fn draw_velocity_arrow(scene: &mut Scene, base: &Vec3, v_world: &Vec3, color: Rgb) {
    let from = base + Vec3::new(0.0, 0.0, 0.08);
    scene.draw_arrow(&from, &(from + v_world * 0.5), 0.01, color);
}
