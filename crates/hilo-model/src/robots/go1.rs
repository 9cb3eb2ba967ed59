//! Unitree Go1.
//!
//! Sources: link inertias, geometry, limits, efforts and speeds from the CAJun Go1 URDF
//! (CJ:data/go1/urdf/go1.urdf, facts.md §1.1 "URDF"); damping, dry friction and armature from the
//! MuJoCo Menagerie model (MM:unitree_go1/go1.xml); linear torque–speed derating from
//! CJ:src/robots/motors.py; gear ratio 6.33 from JC:src/robots/motors.py; default pose
//! (0, 0.9, -1.8) from all reference code; camera pose of the perceptive-jumping robot
//! (JC, facts.md §4 ch.6: (0.272, 0.0075, 0.092), pitched down 0.52 rad); IMU from the URDF
//! `imu_joint`. Knee sphere radius 0.02 m is a hilo choice (the URDF has boxes for the calf).

use super::quadruped::{LegSpec, QuadrupedSpec};
use crate::model::{Model, TorqueSpeedCurve};
use crate::spatial::{axis_angle, Inertia, Se3, Vec3};

/// The Go1 specification (front-right leg numbers, mirrored for the others).
pub fn go1_spec() -> QuadrupedSpec {
    QuadrupedSpec {
        name: "go1".into(),
        // CJ URDF trunk
        trunk: Inertia::from_urdf(5.204, Vec3::new(0.0223, 0.002, -0.0005), 0.0168128557, -0.0002296769, -0.0002945293, 0.063009565, -4.18731e-05, 0.0716547275),
        trunk_box: Vec3::new(0.3762, 0.0935, 0.114),
        hip_offset: Vec3::new(0.1881, -0.04675, 0.0),
        l_hip: 0.08,
        l_up: 0.213,
        l_low: 0.213,
        // CJ URDF 1_FR_hip, 1_FR_thigh, 1_FR_calf, 1_FR_foot
        hip: Inertia::from_urdf(0.591, Vec3::new(-0.005657, 0.008752, -0.000102), 0.000334008405, 1.0826066e-05, 1.290732e-06, 0.000619101213, -1.643194e-06, 0.00040057614),
        thigh_right: Inertia::from_urdf(0.92, Vec3::new(-0.003342, 0.018054, -0.033451), 0.004431760472, -5.7496807e-05, -0.000218457134, 0.004485671726, -0.000572001265, 0.000740309489),
        calf: Inertia::from_urdf(0.135862, Vec3::new(0.006197, 0.001408, -0.116695), 0.001088793059, -2.55679e-07, 7.117814e-06, 0.001100428748, 2.077264e-06, 2.4787446e-05),
        foot_mass: 0.06,
        foot_inertia: 9.6e-06,
        foot_radius: 0.02,
        knee_radius: 0.02,
        leg: LegSpec {
            limits: [(-0.863, 0.863), (-0.686, 4.501), (-2.818, -0.888)],
            effort: [23.7, 23.7, 35.55],
            velocity: [30.1, 30.1, 20.06],
            curve: TorqueSpeedCurve::Linear,
            gear_ratio: 6.33,
            damping: [1.0, 2.0, 2.0],
            friction: [0.2, 0.2, 0.2],
            armature: [0.01, 0.01, 0.01],
            default_pose: [0.0, 0.9, -1.8],
        },
        imu: Se3::from_translation(Vec3::new(-0.01592, -0.06659, -0.00617)),
        camera: Se3::new(axis_angle(&Vec3::y(), 0.52), Vec3::new(0.272, 0.0075, 0.092)),
    }
}

/// The built-in Go1 model (12 joints, 12.03 kg as in the CAJun URDF).
pub fn go1() -> Model {
    go1_spec().build()
}
