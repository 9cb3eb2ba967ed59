//! # hilo-model
//!
//! What a legged robot *is*, and the pure algorithms over it. A [`Model`] is immutable data (a
//! kinematic tree with a floating base, inertias, limits, motors, frames, collision geometry);
//! a [`Data`] holds everything the algorithms write, allocated once, so that forward kinematics,
//! Jacobians, RNEA, CRBA and ABA never allocate.
//!
//! ```
//! use hilo_model::{robots, Data, aba, rnea};
//! let model = robots::go1();
//! let mut data = Data::new(&model);
//! let q = model.standing_configuration();
//! let v = vec![0.0; model.nv()];
//! let tau = vec![0.0; model.nv()];
//! let ddq = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
//! // with no support the robot falls at g
//! assert!((ddq[2] + 9.81).abs() < 1e-9);
//! let back = rnea(&model, &mut data, &q, &v, ddq.as_slice());
//! assert!(back.amax() < 1e-9);
//! ```
//!
//! Conventions: SI units, world z up, body x forward, quaternions (w, x, y, z), legs FR, FL, RR,
//! RL, joints per leg (abduction, thigh, calf); `v` = (base linear, base angular) in the base
//! frame, then joint rates; 6-D vectors ordered (linear, angular).

pub mod algo;
pub mod config;
pub mod data;
pub mod error;
pub mod io;
pub mod leg_ik;
pub mod model;
pub mod robots;
pub mod rpy;
pub mod spatial;

/// The linear-algebra crate of hilo's public types.
pub use nalgebra;

pub use algo::aba::aba;
pub use algo::centroidal::{center_of_mass, centroidal, Centroidal};
pub use algo::crba::{crba, crba_at_placements};
pub use algo::jacobian::{frame_jacobian, point_jacobian_world};
pub use algo::kinematics::{forward_kinematics, forward_kinematics_bodies, forward_kinematics_velocity, frame_velocity, update_frame_placements, ReferenceFrame};
pub use algo::rnea::{gravity_torques, nonlinear_effects, nonlinear_effects_at_placements, rnea, rnea_at_placements};
pub use data::Data;
pub use error::{IkError, ModelError};
pub use leg_ik::LegGeometry;
pub use model::{leg_from_name, Body, Collision, CollisionKind, Frame, FrameKind, Joint, Leg, Model, Motor, Shape, TorqueSpeedCurve, BASE, LEG_NAMES};
pub use spatial::{Force, Inertia, Motion, Se3};

#[cfg(test)]
pub(crate) use algo::kinematics::joint_rotation as kinematics_joint_rotation_for_tests;
