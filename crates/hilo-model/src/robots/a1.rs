//! Unitree A1.
//!
//! Sources: link inertias, geometry, limits, efforts (33.5 N·m, flat clip) and speeds (16 rad/s)
//! from the fast_and_efficient A1 URDF and robot class (FE:src/data/a1.urdf, FE:src/robots/a1.py,
//! facts.md §1.2); damping, dry friction and armature as the Menagerie Go1/A1 models
//! (MM:unitree_a1/a1.xml); default pose (0, 0.9, -1.8) (FE). The gear ratio is not in the
//! reference code and is left at 1. Camera at the centre of the trunk's front face and knee
//! radius 0.02 m are hilo choices.

use super::quadruped::{LegSpec, QuadrupedSpec};
use crate::model::{Model, TorqueSpeedCurve};
use crate::spatial::{Inertia, Se3, Vec3};

/// The A1 specification (front-right leg numbers, mirrored for the others).
#[allow(clippy::approx_constant, reason = "limits are the URDF's digits, kept as published")]
pub fn a1_spec() -> QuadrupedSpec {
    QuadrupedSpec {
        name: "a1".into(),
        trunk: Inertia::from_urdf(8.483, Vec3::new(0.012731, 0.002186, 0.000515), 0.01683993, 8.3902e-05, 0.000597679, 0.056579028, 2.5134e-05, 0.064713601),
        trunk_box: Vec3::new(0.267, 0.194, 0.114),
        hip_offset: Vec3::new(0.183, -0.047, 0.0),
        l_hip: 0.08505,
        l_up: 0.2,
        l_low: 0.2,
        hip: Inertia::from_urdf(0.696, Vec3::new(-0.003311, -0.000635, 3.1e-05), 0.000469246, 9.409e-06, -3.42e-07, 0.00080749, 4.66e-07, 0.000552929),
        thigh_right: Inertia::from_urdf(1.013, Vec3::new(-0.003237, 0.022327, -0.027326), 0.005529065, -4.825e-06, 0.000343869, 0.005139339, -2.2448e-05, 0.001367788),
        calf: Inertia::from_urdf(0.166, Vec3::new(0.006435, 0.0, -0.107388), 0.002997972, 0.0, -0.000141163, 0.003014022, 0.0, 3.2426e-05),
        foot_mass: 0.06,
        foot_inertia: 9.6e-06,
        foot_radius: 0.02,
        knee_radius: 0.02,
        leg: LegSpec {
            limits: [(-0.802851455917, 0.802851455917), (-1.0471975512, 4.18879020479), (-2.69653369433, -0.916297857297)],
            effort: [33.5, 33.5, 33.5],
            velocity: [16.0, 16.0, 16.0],
            curve: TorqueSpeedCurve::Flat,
            gear_ratio: 1.0,
            damping: [1.0, 2.0, 2.0],
            friction: [0.2, 0.2, 0.2],
            armature: [0.01, 0.01, 0.01],
            default_pose: [0.0, 0.9, -1.8],
        },
        imu: Se3::identity(),
        camera: Se3::from_translation(Vec3::new(0.1335, 0.0, 0.0)),
    }
}

/// The built-in A1 model (12 joints, 16.22 kg as in the FE URDF without the IMU link).
pub fn a1() -> Model {
    a1_spec().build()
}
