//! Leg kinematics of a quadruped read off a `hilo_model::Model`, evaluated per tick from a
//! [`RobotState`]: foot positions, foot Jacobians and foot velocities relative to the base, all in
//! the base frame; plus the single-rigid-body parameters the stance controllers need.

use crate::NUM_LEGS;
use crate::io::{Joints, MAX_JOINTS, RobotState};
use crate::mpc::SrbModel;
use hilo_model::{Data, IkError, LegGeometry, Model, centroidal};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Per-robot constants of the controllers (built once from a model; `Copy`, no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadruped {
    /// Analytic geometry of each leg (FR, FL, RR, RL).
    pub legs: [LegGeometry; NUM_LEGS],
    /// Indices into the joint arrays of (abduction, thigh, calf) for each leg.
    pub joints: [[usize; 3]; NUM_LEGS],
    /// Number of joints of the model (legs first or not: `joints` maps the legs).
    pub nj: usize,
    /// Joint lower limits, rad (joint order).
    pub lower: Joints,
    /// Joint upper limits, rad (joint order).
    pub upper: Joints,
    /// Joint torque limits, N·m (joint order).
    pub effort: Joints,
    /// Total mass, kg.
    pub mass: f64,
    /// Centre of mass in the base frame at the standing configuration, m.
    pub com_base: Vector3<f64>,
    /// Inertia of the whole robot about its CoM in base axes at the standing configuration, kg·m².
    pub inertia_base: Matrix3<f64>,
    /// Nominal standing base height, m.
    pub standing_height: f64,
    /// Nominal standing joint angles, rad.
    pub standing_joints: Joints,
    /// Gravity magnitude, m/s².
    pub gravity: f64,
    /// Radius of the foot spheres, m (0 if the model has none); the foot frame is the sphere
    /// centre, the ground contact point is `foot_radius` below it.
    pub foot_radius: f64,
}

/// Errors building a [`Quadruped`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QuadrupedError {
    /// The model does not have 4 legs, or more joints than the controller types hold.
    #[error("controller needs 4 legs and at most 24 joints, model `{name}` has {legs} legs and {joints} joints")]
    Shape {
        /// Model name.
        name: String,
        /// Number of legs.
        legs: usize,
        /// Number of joints.
        joints: usize,
    },
    /// A leg does not have the analytic 3-DoF layout.
    #[error(transparent)]
    Leg(#[from] IkError),
}

impl Quadruped {
    /// Constants of `model` (Go1, A1, or any model with the same leg layout).
    pub fn from_model(model: &Model) -> Result<Self, QuadrupedError> {
        if model.legs.len() != NUM_LEGS || model.nj() > MAX_JOINTS {
            return Err(QuadrupedError::Shape { name: model.name.clone(), legs: model.legs.len(), joints: model.nj() });
        }
        let mut legs = [LegGeometry::from_model(model, 0)?; NUM_LEGS];
        for (l, g) in legs.iter_mut().enumerate() {
            *g = LegGeometry::from_model(model, l)?;
        }
        let mut q = model.standing_configuration();
        q[0..3].copy_from_slice(&[0.0, 0.0, 0.0]);
        let mut data = Data::new(model);
        let c = centroidal(model, &mut data, &q, &vec![0.0; model.nv()]);
        Ok(Quadruped {
            legs,
            joints: std::array::from_fn(|l| model.legs[l].joints),
            nj: model.nj(),
            lower: Joints::from_slice(&model.joints.iter().map(|j| j.lower).collect::<Vec<_>>()),
            upper: Joints::from_slice(&model.joints.iter().map(|j| j.upper).collect::<Vec<_>>()),
            effort: Joints::from_slice(&model.joints.iter().map(|j| j.motor.effort).collect::<Vec<_>>()),
            mass: c.mass,
            com_base: c.com,
            inertia_base: c.inertia,
            standing_height: model.standing_height,
            standing_joints: Joints::from_slice(&model.default_joint_pos),
            gravity: model.gravity.norm(),
            foot_radius: model
                .collisions
                .iter()
                .find_map(|c| match (c.kind, c.shape) {
                    (hilo_model::model::CollisionKind::Foot, hilo_model::model::Shape::Sphere { radius }) => Some(radius),
                    _ => None,
                })
                .unwrap_or(0.0),
        })
    }

    /// Single-rigid-body model for the MPC (whole-robot mass and inertia at standing).
    pub fn srb(&self) -> SrbModel {
        SrbModel { mass: self.mass, inertia_body: self.inertia_base, gravity: self.gravity }
    }

    /// The three joint values of leg `l` from a joint array.
    pub fn leg_values(&self, l: usize, a: &[f64]) -> [f64; 3] {
        self.joints[l].map(|j| a[j])
    }

    /// Foot positions of the standing configuration in the base frame, m.
    pub fn standing_feet(&self) -> [Vector3<f64>; NUM_LEGS] {
        std::array::from_fn(|l| self.legs[l].foot_position_in_base(self.leg_values(l, &self.standing_joints)))
    }
}

/// Leg kinematics at one tick (base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegsState {
    /// Orientation R_WB of the base (from the IMU quaternion).
    pub rot: Matrix3<f64>,
    /// Base angular velocity in the base frame, rad/s (gyro).
    pub omega: Vector3<f64>,
    /// Joint angles per leg, rad.
    pub q: [[f64; 3]; NUM_LEGS],
    /// Joint velocities per leg, rad/s.
    pub qd: [[f64; 3]; NUM_LEGS],
    /// Foot positions relative to the base origin, base frame, m.
    pub feet: [Vector3<f64>; NUM_LEGS],
    /// Foot Jacobians ∂(foot position in base)/∂(q_leg), base frame.
    pub jac: [Matrix3<f64>; NUM_LEGS],
    /// Foot velocities relative to the base due to the joints, J q̇, base frame, m/s.
    pub feet_vel: [Vector3<f64>; NUM_LEGS],
}

impl LegsState {
    /// Evaluate from sensor readings (the quaternion is normalised).
    pub fn new(robot: &Quadruped, s: &RobotState) -> Self {
        let [w, x, y, z] = s.imu_quaternion;
        let rot = *UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).to_rotation_matrix().matrix();
        let q: [[f64; 3]; NUM_LEGS] = std::array::from_fn(|l| robot.leg_values(l, &s.joint_pos));
        let qd: [[f64; 3]; NUM_LEGS] = std::array::from_fn(|l| robot.leg_values(l, &s.joint_vel));
        let feet = std::array::from_fn(|l| robot.legs[l].foot_position_in_base(q[l]));
        let jac: [Matrix3<f64>; NUM_LEGS] = std::array::from_fn(|l| robot.legs[l].jacobian(q[l]));
        let feet_vel = std::array::from_fn(|l| jac[l] * Vector3::from(qd[l]));
        LegsState { rot, omega: Vector3::from(s.imu_gyro), q, qd, feet, jac, feet_vel }
    }

    /// World-axes velocity of the base origin implied by foot `l` being at rest in the world:
    /// −R (J q̇ + ω × r), m/s.
    pub fn base_velocity_from_foot(&self, l: usize) -> Vector3<f64> {
        -(self.rot * (self.feet_vel[l] + self.omega.cross(&self.feet[l])))
    }
}
