//! Builds a four-legged model (FR, FL, RR, RL) from the right-front leg's numbers by mirroring.

use crate::algo::kinematics::forward_kinematics;
use crate::data::Data;
use crate::model::{Body, Collision, CollisionKind, Frame, FrameKind, Joint, Model, Motor, Shape, TorqueSpeedCurve};
use crate::spatial::{Inertia, Mat3, Se3, Vec3};

/// Per-joint numbers shared by all legs, in joint order (abduction, thigh, calf).
#[derive(Clone, Debug)]
pub struct LegSpec {
    /// Position limits (rad).
    pub limits: [(f64, f64); 3],
    /// Peak torques (N·m).
    pub effort: [f64; 3],
    /// Speed limits (rad/s).
    pub velocity: [f64; 3],
    /// Torque–speed characteristic.
    pub curve: TorqueSpeedCurve,
    /// Gear ratio (1 when unknown).
    pub gear_ratio: f64,
    /// Viscous damping (N·m·s/rad).
    pub damping: [f64; 3],
    /// Dry friction (N·m).
    pub friction: [f64; 3],
    /// Reflected rotor inertia (kg·m²).
    pub armature: [f64; 3],
    /// Nominal standing joint angles (rad).
    pub default_pose: [f64; 3],
}

/// Everything needed to build a Unitree-style quadruped; leg numbers are for the front-right leg
/// (the others are mirrored: left legs in y, rear legs in x; the calf is the same on all legs).
#[derive(Clone, Debug)]
pub struct QuadrupedSpec {
    /// Robot name.
    pub name: String,
    /// Trunk inertia in the trunk frame.
    pub trunk: Inertia,
    /// Trunk collision box, full side lengths (m).
    pub trunk_box: Vec3,
    /// FR hip-abduction joint origin in the trunk frame (x > 0, y < 0).
    pub hip_offset: Vec3,
    /// |lateral offset| of the thigh joint from the abduction joint (m).
    pub l_hip: f64,
    /// Thigh length (m).
    pub l_up: f64,
    /// Calf length to the foot centre (m).
    pub l_low: f64,
    /// FR hip link inertia.
    pub hip: Inertia,
    /// Right thigh inertia (FR and RR).
    pub thigh_right: Inertia,
    /// Calf inertia (all legs).
    pub calf: Inertia,
    /// Foot (sphere) mass (kg) and its inertia about its centre (kg·m², isotropic).
    pub foot_mass: f64,
    /// Isotropic inertia of the foot about its centre (kg·m²).
    pub foot_inertia: f64,
    /// Foot collision sphere radius (m).
    pub foot_radius: f64,
    /// Knee collision sphere radius (m).
    pub knee_radius: f64,
    /// Joint numbers.
    pub leg: LegSpec,
    /// IMU frame in the trunk frame.
    pub imu: Se3,
    /// Camera frame in the trunk frame (x forward, z up when unpitched).
    pub camera: Se3,
}

/// Mirror an inertia through the x-z plane (left ↔ right).
pub fn mirror_y(i: &Inertia) -> Inertia {
    let mut m = *i;
    m.com.y = -m.com.y;
    let s = Mat3::new(1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0);
    m.inertia = m.inertia.component_mul(&s);
    m
}

/// Mirror an inertia through the y-z plane (front ↔ rear).
pub fn mirror_x(i: &Inertia) -> Inertia {
    let mut m = *i;
    m.com.x = -m.com.x;
    let s = Mat3::new(1.0, -1.0, -1.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0);
    m.inertia = m.inertia.component_mul(&s);
    m
}

impl QuadrupedSpec {
    /// Builds the model; the standing height is derived from the default pose so that the
    /// lowest foot sphere just touches flat ground.
    pub fn build(&self) -> Model {
        let mut bodies = vec![Body { name: "trunk".into(), parent: 0, placement: Se3::identity(), inertia: self.trunk }];
        let mut joints = Vec::new();
        let mut frames = vec![Frame { name: "trunk".into(), body: 0, placement: Se3::identity(), kind: FrameKind::Body }];
        let mut collisions = vec![Collision {
            name: "trunk_box".into(),
            body: 0,
            placement: Se3::identity(),
            shape: Shape::Box { size: self.trunk_box },
            kind: CollisionKind::Trunk,
        }];
        let foot = Inertia { mass: self.foot_mass, com: Vec3::new(0.0, 0.0, -self.l_low), inertia: Mat3::identity() * self.foot_inertia };
        let l = &self.leg;
        for (leg, (front, right)) in ["FR", "FL", "RR", "RL"].iter().zip([(true, true), (true, false), (false, true), (false, false)]) {
            let sx = if front { 1.0 } else { -1.0 };
            let sy = if right { 1.0 } else { -1.0 };
            let mut hip = self.hip;
            if !right {
                hip = mirror_y(&hip);
            }
            if !front {
                hip = mirror_x(&hip);
            }
            let thigh = if right { self.thigh_right } else { mirror_y(&self.thigh_right) };
            let calf = self.calf.add(&foot);
            let hip_pos = Vec3::new(sx * self.hip_offset.x, sy * self.hip_offset.y, self.hip_offset.z);
            let parts = [
                ("hip", 0usize, hip_pos, Vec3::x(), hip),
                ("thigh", bodies.len(), Vec3::new(0.0, -sy * self.l_hip, 0.0), Vec3::y(), thigh),
                ("calf", bodies.len() + 1, Vec3::new(0.0, 0.0, -self.l_up), Vec3::y(), calf),
            ];
            for (k, (part, parent, pos, axis, inertia)) in parts.into_iter().enumerate() {
                let body = bodies.len();
                bodies.push(Body { name: format!("{leg}_{part}"), parent, placement: Se3::from_translation(pos), inertia });
                frames.push(Frame { name: format!("{leg}_{part}"), body, placement: Se3::identity(), kind: FrameKind::Body });
                joints.push(Joint {
                    name: format!("{leg}_{part}_joint"),
                    axis,
                    lower: l.limits[k].0,
                    upper: l.limits[k].1,
                    damping: l.damping[k],
                    friction: l.friction[k],
                    armature: l.armature[k],
                    motor: Motor { effort: l.effort[k], velocity: l.velocity[k], curve: l.curve, gear_ratio: l.gear_ratio },
                });
            }
            let calf_body = bodies.len() - 1;
            frames.push(Frame {
                name: format!("{leg}_foot"),
                body: calf_body,
                placement: Se3::from_translation(Vec3::new(0.0, 0.0, -self.l_low)),
                kind: FrameKind::Foot,
            });
            collisions.push(Collision {
                name: format!("{leg}_foot"),
                body: calf_body,
                placement: Se3::from_translation(Vec3::new(0.0, 0.0, -self.l_low)),
                shape: Shape::Sphere { radius: self.foot_radius },
                kind: CollisionKind::Foot,
            });
            collisions.push(Collision {
                name: format!("{leg}_knee"),
                body: calf_body,
                placement: Se3::identity(),
                shape: Shape::Sphere { radius: self.knee_radius },
                kind: CollisionKind::Knee,
            });
        }
        frames.push(Frame { name: "imu".into(), body: 0, placement: self.imu, kind: FrameKind::Imu });
        frames.push(Frame { name: "camera".into(), body: 0, placement: self.camera, kind: FrameKind::Camera });
        let mut model = Model {
            name: self.name.clone(),
            bodies,
            joints,
            frames,
            collisions,
            legs: Vec::new(),
            gravity: Vec3::new(0.0, 0.0, -9.81),
            default_joint_pos: [l.default_pose; 4].concat(),
            standing_height: 0.0,
        };
        model.infer_legs();
        model.standing_height = derived_standing_height(&model, self.foot_radius);
        model
    }
}

/// Base height at which the lowest foot sphere touches z = 0 in the default pose.
fn derived_standing_height(model: &Model, foot_radius: f64) -> f64 {
    let mut data = Data::new(model);
    let mut q = model.standing_configuration();
    q[2] = 0.0;
    forward_kinematics(model, &mut data, &q);
    let lowest = model.legs.iter().map(|l| data.o_m_f[l.foot_frame].trans.z).fold(f64::INFINITY, f64::min);
    foot_radius - lowest
}
