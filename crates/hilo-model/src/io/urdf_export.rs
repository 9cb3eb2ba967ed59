//! URDF export of a [`Model`].

use super::{num, vec3, HILO_NS};
use crate::model::{FrameKind, Model, Shape, TorqueSpeedCurve};
use crate::rpy::matrix_to_rpy;
use crate::spatial::Se3;
use std::fmt::Write;

fn origin(m: &Se3) -> String {
    format!("<origin xyz=\"{}\" rpy=\"{}\"/>", vec3(&m.trans), vec3(&matrix_to_rpy(&m.rot)))
}

fn geometry(s: &Shape) -> String {
    match s {
        Shape::Sphere { radius } => format!("<sphere radius=\"{}\"/>", num(*radius)),
        Shape::Box { size } => format!("<box size=\"{}\"/>", vec3(size)),
        Shape::Cylinder { radius, length } => format!("<cylinder radius=\"{}\" length=\"{}\"/>", num(*radius), num(*length)),
    }
}

/// The model as URDF text. Bodies become links (fixed children already merged), movable joints
/// revolute joints, non-body frames massless links on fixed joints; armature, gear ratio,
/// torque–speed curve, default pose and standing height go into `hilo:` elements.
pub fn to_urdf(model: &Model) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<!-- written by hilo-model {} -->", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "<robot name=\"{}\" xmlns:hilo=\"{HILO_NS}\">", model.name);
    let pose: Vec<String> = model.default_joint_pos.iter().map(|x| num(*x)).collect();
    let _ = writeln!(
        s,
        "  <hilo:defaults standing_height=\"{}\" joint_pos=\"{}\" gravity=\"{}\"/>",
        num(model.standing_height),
        pose.join(" "),
        vec3(&model.gravity)
    );
    for (i, b) in model.bodies.iter().enumerate() {
        let _ = writeln!(s, "  <link name=\"{}\">", b.name);
        let inr = &b.inertia;
        let m = &inr.inertia;
        let _ = writeln!(
            s,
            "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
            vec3(&inr.com),
            num(inr.mass),
            num(m[(0, 0)]),
            num(m[(0, 1)]),
            num(m[(0, 2)]),
            num(m[(1, 1)]),
            num(m[(1, 2)]),
            num(m[(2, 2)])
        );
        for c in model.collisions.iter().filter(|c| c.body == i) {
            let _ = writeln!(s, "    <collision name=\"{}\">\n      {}\n      <geometry>{}</geometry>\n    </collision>", c.name, origin(&c.placement), geometry(&c.shape));
        }
        let _ = writeln!(s, "  </link>");
    }
    // joints and fixed frames in frame order, so an importer walking the tree in document
    // order rebuilds the same body and frame order
    for f in &model.frames {
        if f.kind == FrameKind::Body {
            let i = f.body;
            if i == 0 {
                continue;
            }
            let b = &model.bodies[i];
            let j = &model.joints[i - 1];
            let curve = match j.motor.curve {
                TorqueSpeedCurve::Flat => "flat",
                TorqueSpeedCurve::Linear => "linear",
            };
            let _ = writeln!(
                s,
                "  <joint name=\"{}\" type=\"revolute\">\n    {}\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <axis xyz=\"{}\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n    <dynamics damping=\"{}\" friction=\"{}\"/>\n    <hilo:motor armature=\"{}\" gear_ratio=\"{}\" torque_speed=\"{curve}\"/>\n  </joint>",
                j.name,
                origin(&b.placement),
                model.bodies[b.parent].name,
                b.name,
                vec3(&j.axis),
                num(j.lower),
                num(j.upper),
                num(j.motor.effort),
                num(j.motor.velocity),
                num(j.damping),
                num(j.friction),
                num(j.armature),
                num(j.motor.gear_ratio)
            );
        } else {
            let _ = writeln!(
                s,
                "  <link name=\"{}\"/>\n  <joint name=\"{}_fixed\" type=\"fixed\">\n    {}\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n  </joint>",
                f.name,
                f.name,
                origin(&f.placement),
                model.bodies[f.body].name,
                f.name
            );
        }
    }
    let _ = writeln!(s, "</robot>");
    s
}
