//! What the controllers read and write: the sensor/state input [`RobotState`] and the hybrid
//! joint command [`MotorCommand`]. Neither depends on a simulator, so the same controller code
//! can drive hilo-sim, another simulator, or hardware.
//!
//! Joint arrays hold one entry per joint in the order of `hilo_model::Model::joints` (for the
//! built-in Go1 and A1: FR, FL, RR, RL × (hip abduction, thigh, calf)); `model.legs[l].joints`
//! maps a leg to its entries.

use crate::NUM_LEGS;
use std::ops::{Deref, DerefMut};

/// Most joints the controller types hold: the Go1/A1 have 12, the loco-manipulator 18 plus two
/// gripper jaws; the count itself is taken from the model at run time.
pub const MAX_JOINTS: usize = 24;

/// One value per joint, as many as the model has (≤ [`MAX_JOINTS`]), stored inline so that
/// states and commands stay `Copy` and a control tick allocates nothing. Derefs to `[f64]`.
#[derive(Clone, Copy, PartialEq)]
pub struct Joints {
    len: usize,
    v: [f64; MAX_JOINTS],
}

impl Joints {
    /// `n` zeros. Panics if `n` > [`MAX_JOINTS`] (models are checked when a controller is built).
    pub fn zeros(n: usize) -> Self {
        Self::filled(n, 0.0)
    }

    /// `n` copies of `x`.
    pub fn filled(n: usize, x: f64) -> Self {
        assert!(n <= MAX_JOINTS, "{n} joints: the controller types hold at most {MAX_JOINTS}");
        let mut v = [0.0; MAX_JOINTS];
        v[..n].fill(x);
        Joints { len: n, v }
    }

    /// A copy of `x`.
    pub fn from_slice(x: &[f64]) -> Self {
        let mut j = Self::zeros(x.len());
        j.copy_from_slice(x);
        j
    }
}

impl Deref for Joints {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.v[..self.len]
    }
}

impl DerefMut for Joints {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.v[..self.len]
    }
}

impl<'a> IntoIterator for &'a Joints {
    type Item = &'a f64;
    type IntoIter = std::slice::Iter<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl std::fmt::Debug for Joints {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// Sensor readings at one control tick (what a robot's low-level interface provides).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Time stamp, s (monotonic; only differences are used).
    pub time: f64,
    /// IMU orientation of the base in the world, unit quaternion (w, x, y, z). The IMU is
    /// assumed mounted at the base frame with the base axes.
    pub imu_quaternion: [f64; 4],
    /// Gyroscope: base angular velocity in the base frame, rad/s.
    pub imu_gyro: [f64; 3],
    /// Accelerometer: specific force in the base frame, m/s² (reads (0, 0, +g) when level and
    /// at rest: a_world = R·accel − (0, 0, g)).
    pub imu_accel: [f64; 3],
    /// Joint angles, rad (model joint order, one per model joint).
    pub joint_pos: Joints,
    /// Joint velocities, rad/s (model joint order).
    pub joint_vel: Joints,
    /// Foot contact flags (FR, FL, RR, RL), e.g. from foot force sensors with a threshold.
    pub foot_contact: [bool; NUM_LEGS],
    /// Ground truth of the base, when the source knows it (simulation, tests); controllers
    /// never read it except where a config explicitly asks for truth instead of estimation.
    pub truth: Option<BaseTruth>,
}

/// Ground-truth base state (simulators and tests only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseTruth {
    /// Base-frame origin position in the world, m.
    pub position_world: [f64; 3],
    /// Base-frame origin linear velocity in world axes, m/s.
    pub linear_velocity_world: [f64; 3],
}

impl RobotState {
    /// A level robot at rest with the given joint angles, all feet in contact.
    pub fn at_rest(joint_pos: &[f64], gravity: f64) -> Self {
        RobotState {
            time: 0.0,
            imu_quaternion: [1.0, 0.0, 0.0, 0.0],
            imu_gyro: [0.0; 3],
            imu_accel: [0.0, 0.0, gravity],
            joint_pos: Joints::from_slice(joint_pos),
            joint_vel: Joints::zeros(joint_pos.len()),
            foot_contact: [true; NUM_LEGS],
            truth: None,
        }
    }

    /// True if every number is finite.
    pub fn is_finite(&self) -> bool {
        self.imu_quaternion.iter().chain(&self.imu_gyro).chain(&self.imu_accel).chain(&self.joint_pos).chain(&self.joint_vel).all(|x| x.is_finite())
    }
}

/// Hybrid joint command, per joint (model joint order). The motor (or simulator motor model)
/// applies τ = kp (q_des − q) + kd (q̇_des − q̇) + τ_ff ([`MotorCommand::torque`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCommand {
    /// Desired joint angles, rad.
    pub q_des: Joints,
    /// Desired joint velocities, rad/s.
    pub qd_des: Joints,
    /// Position gains, N·m/rad.
    pub kp: Joints,
    /// Velocity gains, N·m·s/rad.
    pub kd: Joints,
    /// Feed-forward torques, N·m.
    pub tau_ff: Joints,
}

impl MotorCommand {
    /// All zero for `nj` joints: no torque.
    pub fn zeros(nj: usize) -> Self {
        let z = Joints::zeros(nj);
        MotorCommand { q_des: z, qd_des: z, kp: z, kd: z, tau_ff: z }
    }

    /// Joint-PD hold of `q` with gains kp, kd (no feed-forward).
    pub fn hold(q: &[f64], kp: f64, kd: f64) -> Self {
        let n = q.len();
        MotorCommand { q_des: Joints::from_slice(q), qd_des: Joints::zeros(n), kp: Joints::filled(n, kp), kd: Joints::filled(n, kd), tau_ff: Joints::zeros(n) }
    }

    /// Number of joints.
    pub fn nj(&self) -> usize {
        self.q_des.len()
    }

    /// Torque of joint `j` at measured (q, q̇): kp (q_des − q) + kd (q̇_des − q̇) + τ_ff, N·m
    /// (before any motor torque limit).
    pub fn torque(&self, j: usize, q: f64, qd: f64) -> f64 {
        self.kp[j] * (self.q_des[j] - q) + self.kd[j] * (self.qd_des[j] - qd) + self.tau_ff[j]
    }

    /// True if every number is finite.
    pub fn is_finite(&self) -> bool {
        self.q_des.iter().chain(&self.qd_des).chain(&self.kp).chain(&self.kd).chain(&self.tau_ff).all(|x| x.is_finite())
    }
}
