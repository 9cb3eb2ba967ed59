//! What the controllers read and write: the sensor/state input [`RobotState`] and the hybrid
//! joint command [`MotorCommand`]. Neither depends on a simulator, so the same controller code
//! can drive hilo-sim, another simulator, or hardware.
//!
//! Joint arrays hold one entry per joint in the order of `hilo_model::Model::joints` (for the
//! built-in Go1 and A1: FR, FL, RR, RL × (hip abduction, thigh, calf)); `model.legs[l].joints`
//! maps a leg to its entries.

use crate::NUM_LEGS;

/// Number of actuated joints of a quadruped (4 legs × 3).
pub const NUM_JOINTS: usize = 3 * NUM_LEGS;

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
    /// Joint angles, rad (model joint order).
    pub joint_pos: [f64; NUM_JOINTS],
    /// Joint velocities, rad/s (model joint order).
    pub joint_vel: [f64; NUM_JOINTS],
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
    pub fn at_rest(joint_pos: [f64; NUM_JOINTS], gravity: f64) -> Self {
        RobotState {
            time: 0.0,
            imu_quaternion: [1.0, 0.0, 0.0, 0.0],
            imu_gyro: [0.0; 3],
            imu_accel: [0.0, 0.0, gravity],
            joint_pos,
            joint_vel: [0.0; NUM_JOINTS],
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
    pub q_des: [f64; NUM_JOINTS],
    /// Desired joint velocities, rad/s.
    pub qd_des: [f64; NUM_JOINTS],
    /// Position gains, N·m/rad.
    pub kp: [f64; NUM_JOINTS],
    /// Velocity gains, N·m·s/rad.
    pub kd: [f64; NUM_JOINTS],
    /// Feed-forward torques, N·m.
    pub tau_ff: [f64; NUM_JOINTS],
}

impl Default for MotorCommand {
    /// All zero: no torque.
    fn default() -> Self {
        MotorCommand { q_des: [0.0; NUM_JOINTS], qd_des: [0.0; NUM_JOINTS], kp: [0.0; NUM_JOINTS], kd: [0.0; NUM_JOINTS], tau_ff: [0.0; NUM_JOINTS] }
    }
}

impl MotorCommand {
    /// Joint-PD hold of `q` with gains kp, kd (no feed-forward).
    pub fn hold(q: &[f64; NUM_JOINTS], kp: f64, kd: f64) -> Self {
        MotorCommand { q_des: *q, qd_des: [0.0; NUM_JOINTS], kp: [kp; NUM_JOINTS], kd: [kd; NUM_JOINTS], tau_ff: [0.0; NUM_JOINTS] }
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
