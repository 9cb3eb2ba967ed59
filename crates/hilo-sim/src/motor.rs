//! Unitree-style hybrid motor command and the command delay line.
//!
//! Per joint the motor produces `τ = s · (kp (q_des − q) + kd (q̇_des − q̇) + τ_ff)`, clipped to
//! `s ·` [`hilo_model::Motor::torque_bounds`]`(q̇)` with `s` the motor-strength factor. When the
//! torque is not clipped, the `kp` and `kd` terms are integrated implicitly (they enter the
//! velocity update's matrix as `dt · s · (kd + dt · kp)` on the diagonal), so stiff gains stay
//! stable at 2 ms.

use crate::error::SimError;

/// One hybrid command for every joint (vectors of length nj, joint order of the model).
#[derive(Clone, Debug, PartialEq)]
pub struct MotorCommand {
    /// Target joint angles (rad).
    pub q_des: Vec<f64>,
    /// Target joint rates (rad/s).
    pub qd_des: Vec<f64>,
    /// Position gains (N·m/rad), ≥ 0.
    pub kp: Vec<f64>,
    /// Velocity gains (N·m·s/rad), ≥ 0.
    pub kd: Vec<f64>,
    /// Feed-forward torques (N·m).
    pub tau_ff: Vec<f64>,
}

impl MotorCommand {
    /// The limp command (all zero) for `nj` joints.
    pub fn zeros(nj: usize) -> Self {
        Self { q_des: vec![0.0; nj], qd_des: vec![0.0; nj], kp: vec![0.0; nj], kd: vec![0.0; nj], tau_ff: vec![0.0; nj] }
    }

    /// Joint PD towards `q_des` with uniform gains.
    pub fn pd(q_des: &[f64], kp: f64, kd: f64) -> Self {
        let nj = q_des.len();
        Self { q_des: q_des.to_vec(), qd_des: vec![0.0; nj], kp: vec![kp; nj], kd: vec![kd; nj], tau_ff: vec![0.0; nj] }
    }

    /// Pure torque command.
    pub fn torque(tau: &[f64]) -> Self {
        let mut c = Self::zeros(tau.len());
        c.tau_ff.copy_from_slice(tau);
        c
    }

    /// Number of joints.
    pub fn nj(&self) -> usize {
        self.q_des.len()
    }

    /// Checks lengths against `nj`, finiteness, and non-negative gains.
    pub fn validate(&self, nj: usize) -> Result<(), SimError> {
        let fields: [(&'static str, &Vec<f64>, bool); 5] =
            [("q_des", &self.q_des, false), ("qd_des", &self.qd_des, false), ("kp", &self.kp, true), ("kd", &self.kd, true), ("tau_ff", &self.tau_ff, false)];
        for (name, v, gain) in fields {
            if v.len() != nj {
                return Err(SimError::Size { what: name, got: v.len(), expected: nj });
            }
            for (j, &x) in v.iter().enumerate() {
                if !x.is_finite() || (gain && x < 0.0) {
                    return Err(SimError::InvalidCommand { field: name, joint: j, value: x });
                }
            }
        }
        Ok(())
    }

    /// Copies `other` into `self` without allocating (same nj).
    pub fn copy_from(&mut self, other: &MotorCommand) {
        self.q_des.copy_from_slice(&other.q_des);
        self.qd_des.copy_from_slice(&other.qd_des);
        self.kp.copy_from_slice(&other.kp);
        self.kd.copy_from_slice(&other.kd);
        self.tau_ff.copy_from_slice(&other.tau_ff);
    }
}

/// Ring of the last commands, so that a step can apply the one sent `delay` steps ago.
#[derive(Clone, Debug)]
pub(crate) struct CommandDelay {
    ring: Vec<MotorCommand>,
    /// Slot of the newest command.
    head: usize,
}

impl CommandDelay {
    pub(crate) fn new(nj: usize, max_delay: usize) -> Self {
        Self { ring: vec![MotorCommand::zeros(nj); max_delay + 1], head: 0 }
    }

    /// Fills every slot with `c` (reset).
    pub(crate) fn fill(&mut self, c: &MotorCommand) {
        for slot in self.ring.iter_mut() {
            slot.copy_from(c);
        }
    }

    /// Records `c` as the newest command.
    pub(crate) fn push(&mut self, c: &MotorCommand) {
        self.head = (self.head + 1) % self.ring.len();
        self.ring[self.head].copy_from(c);
    }

    /// The command sent `delay` steps before the newest (clamped to the ring length).
    pub(crate) fn delayed(&self, delay: usize) -> &MotorCommand {
        let n = self.ring.len();
        let d = delay.min(n - 1);
        &self.ring[(self.head + n - d) % n]
    }
}
