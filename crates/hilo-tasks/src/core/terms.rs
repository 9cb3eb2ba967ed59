//! Reward-term building blocks shared by the locomotion tasks (legged_gym's definitions): the
//! exponential tracking kernel, sums of squares, soft limits and their violations, and the
//! feet air-time tracker.

use super::contacts::MAX_LEGS;
use hilo_model::Model;

/// `exp(−err² / σ)`.
pub fn exp_kernel(err_sq: f64, sigma: f64) -> f64 {
    (-err_sq / sigma).exp()
}

/// Σ x².
pub fn sum_sq(xs: &[f64]) -> f64 {
    xs.iter().map(|x| x * x).sum()
}

/// Σ (a − b)².
pub fn diff_sq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// Soft joint limits (lower, upper), rad: the middle of each joint's range ± `fraction` × its
/// half range (legged_gym `soft_dof_pos_limit`).
pub fn soft_limits(model: &Model, fraction: f64) -> (Vec<f64>, Vec<f64>) {
    model.joints.iter().map(|j| ((j.lower + j.upper) / 2.0, (j.upper - j.lower) / 2.0)).map(|(m, r)| (m + -r * fraction, m + r * fraction)).unzip()
}

/// Σ of the distances of `q` below `lo` and above `hi`.
pub fn limit_violation(q: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    q.iter().zip(lo.iter().zip(hi)).map(|(q, (l, h))| (l - q).max(0.0) + (q - h).max(0.0)).sum()
}

/// Per-leg air time with legged_gym's contact filter (a contact in this or the previous step),
/// and the air time of each touchdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirTime {
    air: [f64; MAX_LEGS],
    last: [bool; MAX_LEGS],
    touchdown: [f64; MAX_LEGS],
}

impl Default for AirTime {
    fn default() -> Self {
        AirTime { air: [0.0; MAX_LEGS], last: [true; MAX_LEGS], touchdown: [0.0; MAX_LEGS] }
    }
}

impl AirTime {
    /// Advances by `dt` with this step's contact flags.
    pub fn update(&mut self, contacts: &[bool; MAX_LEGS], dt: f64) {
        for l in 0..MAX_LEGS {
            let filt = contacts[l] || self.last[l];
            self.last[l] = contacts[l];
            let first = self.air[l] > 0.0 && filt;
            self.air[l] += dt;
            self.touchdown[l] = if first { self.air[l] } else { 0.0 };
            if filt {
                self.air[l] = 0.0;
            }
        }
    }

    /// Σ over this step's touchdowns of (air time − `target`) (legged_gym `feet_air_time`).
    pub fn touchdown_reward(&self, target: f64) -> f64 {
        self.touchdown.iter().filter(|t| **t > 0.0).map(|t| t - target).sum()
    }
}
