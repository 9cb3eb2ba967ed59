//! MJCF export, so that MuJoCo runs exactly the model hilo runs (same tree, inertias, joint
//! damping, dry friction, armature, limits, collision geometry) for cross-checks.

use super::{num, vec3};
use crate::model::{CollisionKind, Model, Shape};
use crate::spatial::Se3;
use std::fmt::Write;

/// Friction cone of MuJoCo's contact constraints (`<option cone>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MjcfCone {
    /// Elliptic cones: the friction bound hilo's contact solver enforces.
    Elliptic,
    /// Pyramidal cones (MuJoCo's default), a linearised cone.
    Pyramidal,
}

impl MjcfCone {
    /// The MJCF attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            MjcfCone::Elliptic => "elliptic",
            MjcfCone::Pyramidal => "pyramidal",
        }
    }
}

/// Options for [`to_mjcf`].
///
/// The solver defaults are the MuJoCo Menagerie Go1's, not MuJoCo's: with MuJoCo's own
/// (`cone="pyramidal"`, `impratio="1"`) the soft friction constraint lets a standing robot creep
/// down slopes where hilo and the Menagerie Go1 hold it, so the export would disagree with the
/// model it describes; with `cone="elliptic"` and `impratio="100"` MuJoCo and hilo agree.
#[derive(Clone, Debug)]
pub struct MjcfOptions {
    /// Physics time step (s).
    pub timestep: f64,
    /// Add a ground plane named `floor`.
    pub floor: bool,
    /// Coulomb friction coefficient of every contact (sliding).
    pub friction: f64,
    /// Initial base height (m) for the `home` keyframe; the model's standing height when `None`.
    pub spawn_height: Option<f64>,
    /// Friction cone (`<option cone>`); elliptic by default, as the Menagerie Go1.
    pub cone: MjcfCone,
    /// Ratio of frictional to normal constraint impedance (`<option impratio>`, ≥ 1); 100 by
    /// default, as the Menagerie Go1: a high ratio makes friction nearly hard, so feet stick
    /// where hilo's contacts stick (MuJoCo's default 1 lets them slide slowly).
    pub impratio: f64,
}

impl Default for MjcfOptions {
    fn default() -> Self {
        Self { timestep: 0.001, floor: true, friction: 0.8, spawn_height: None, cone: MjcfCone::Elliptic, impratio: 100.0 }
    }
}

impl MjcfOptions {
    /// Checks the options: time step in (0, 0.1] s, friction in [0, 10], spawn height (if set)
    /// in (0, 10] m, impratio finite and ≥ 1 (MuJoCo rejects smaller ratios); the error names
    /// the option and its value.
    pub fn validate(&self) -> Result<(), crate::ModelError> {
        let bad = |field: &str, v: f64, allowed: &str| Err(crate::ModelError::Invalid { field: field.into(), reason: format!("{v} is outside {allowed}") });
        if !(self.timestep > 0.0 && self.timestep <= 0.1) {
            return bad("timestep", self.timestep, "(0, 0.1] s");
        }
        if !(0.0..=10.0).contains(&self.friction) {
            return bad("friction", self.friction, "[0, 10]");
        }
        if let Some(h) = self.spawn_height.filter(|h| !(*h > 0.0 && *h <= 10.0)) {
            return bad("spawn_height", h, "(0, 10] m");
        }
        if !(self.impratio >= 1.0 && self.impratio.is_finite()) {
            return bad("impratio", self.impratio, "[1, ∞) (finite)");
        }
        Ok(())
    }
}

fn quat(m: &Se3) -> String {
    let q = m.quaternion();
    let q = q.quaternion();
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

fn geom(shape: &Shape) -> String {
    match shape {
        Shape::Sphere { radius } => format!("type=\"sphere\" size=\"{}\"", num(*radius)),
        Shape::Box { size } => format!("type=\"box\" size=\"{}\"", vec3(&(size * 0.5))),
        Shape::Cylinder { radius, length } => format!("type=\"cylinder\" size=\"{} {}\"", num(*radius), num(length * 0.5)),
    }
}

fn body(model: &Model, i: usize, depth: usize, s: &mut String) {
    let pad = "  ".repeat(depth);
    let b = &model.bodies[i];
    if i == 0 {
        let _ = writeln!(s, "{pad}<body name=\"{}\" pos=\"0 0 {}\">", b.name, num(model.standing_height));
        let _ = writeln!(s, "{pad}  <freejoint name=\"root\"/>");
    } else {
        let _ = writeln!(s, "{pad}<body name=\"{}\" pos=\"{}\" quat=\"{}\">", b.name, vec3(&b.placement.trans), quat(&b.placement));
        let j = &model.joints[i - 1];
        let range = if j.lower.is_finite() && j.upper.is_finite() {
            format!(" limited=\"true\" range=\"{} {}\"", num(j.lower), num(j.upper))
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\"{range} damping=\"{}\" frictionloss=\"{}\" armature=\"{}\"/>",
            j.name,
            vec3(&j.axis),
            num(j.damping),
            num(j.friction),
            num(j.armature)
        );
    }
    let inr = &b.inertia;
    let m = &inr.inertia;
    let _ = writeln!(
        s,
        "{pad}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        vec3(&inr.com),
        num(inr.mass),
        num(m[(0, 0)]),
        num(m[(1, 1)]),
        num(m[(2, 2)]),
        num(m[(0, 1)]),
        num(m[(0, 2)]),
        num(m[(1, 2)])
    );
    for c in model.collisions.iter().filter(|c| c.body == i) {
        let class = if c.kind == CollisionKind::Foot { " priority=\"1\" condim=\"3\"" } else { "" };
        let _ = writeln!(s, "{pad}  <geom name=\"{}\" {} pos=\"{}\" quat=\"{}\"{class}/>", c.name, geom(&c.shape), vec3(&c.placement.trans), quat(&c.placement));
    }
    for f in model.frames.iter().filter(|f| f.body == i && f.kind != crate::model::FrameKind::Body) {
        let _ = writeln!(s, "{pad}  <site name=\"{}\" pos=\"{}\" quat=\"{}\"/>", f.name, vec3(&f.placement.trans), quat(&f.placement));
    }
    for k in (i + 1)..model.bodies.len() {
        if model.bodies[k].parent == i {
            body(model, k, depth + 1, s);
        }
    }
    let _ = writeln!(s, "{pad}</body>");
}

/// The model as MJCF text: one body per hilo body with its exact inertia (`fullinertia`), hinge
/// joints with damping/frictionloss/armature/range, collision geoms, frames as sites, and one
/// torque motor per joint with `ctrlrange` = ±effort (torque-speed derating is hilo's motor
/// model and must be applied by the caller). `<option>` carries the time step, gravity, and the
/// friction cone and impratio of [`MjcfOptions`] (elliptic, 100 unless changed).
pub fn to_mjcf(model: &Model, opts: &MjcfOptions) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<!-- written by hilo-model {} -->", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "<mujoco model=\"{}\">", model.name);
    let _ = writeln!(s, "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>");
    let _ = writeln!(s, "  <option timestep=\"{}\" gravity=\"{}\" cone=\"{}\" impratio=\"{}\"/>", num(opts.timestep), vec3(&model.gravity), opts.cone.as_str(), num(opts.impratio));
    let _ = writeln!(s, "  <default>\n    <geom friction=\"{} 0.005 0.0001\"/>\n  </default>", num(opts.friction));
    let _ = writeln!(s, "  <worldbody>");
    if opts.floor {
        let _ = writeln!(s, "    <geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\"/>");
    }
    body(model, 0, 2, &mut s);
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <actuator>");
    for j in &model.joints {
        let _ = writeln!(s, "    <motor name=\"{}\" joint=\"{}\" ctrlrange=\"{} {}\"/>", j.name.trim_end_matches("_joint"), j.name, num(-j.motor.effort), num(j.motor.effort));
    }
    let _ = writeln!(s, "  </actuator>");
    let h = opts.spawn_height.unwrap_or(model.standing_height);
    let qpos: Vec<String> = [0.0, 0.0, h, 1.0, 0.0, 0.0, 0.0].iter().chain(model.default_joint_pos.iter()).map(|x| num(*x)).collect();
    let _ = writeln!(s, "  <keyframe>\n    <key name=\"home\" qpos=\"{}\"/>\n  </keyframe>", qpos.join(" "));
    let _ = writeln!(s, "</mujoco>");
    s
}
