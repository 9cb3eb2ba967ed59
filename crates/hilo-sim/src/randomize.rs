//! Domain-randomisation hooks: a concrete [`Randomization`] applied to a world, and ranges
//! ([`RandomizationRanges`]) to sample one from a seed.

use hilo_model::config::SplitMix64;
use serde::{Deserialize, Serialize};

/// Perturbations applied to one world (all neutral by default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Randomization {
    /// Extra point mass at the (shifted) base centre of mass (kg).
    pub payload_mass: f64,
    /// Shift of the base centre of mass, base frame (m).
    pub com_shift: [f64; 3],
    /// Multiplies [`crate::SimConfig::friction`].
    pub friction_scale: f64,
    /// Motor strength factor per joint (empty = 1 for all); scales torque and its limits.
    pub motor_strength: Vec<f64>,
    /// Command latency (physics steps), ≤ [`crate::SimConfig::max_delay_steps`].
    pub latency_steps: usize,
}

impl Default for Randomization {
    fn default() -> Self {
        Self { payload_mass: 0.0, com_shift: [0.0; 3], friction_scale: 1.0, motor_strength: Vec::new(), latency_steps: 0 }
    }
}

/// Uniform ranges `[lo, hi]` to sample a [`Randomization`] (legged_gym-style defaults are zero
/// width: nothing randomised unless asked).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizationRanges {
    /// Payload mass range (kg).
    pub payload_mass: [f64; 2],
    /// Per-axis CoM shift range (m).
    pub com_shift: [f64; 2],
    /// Friction scale range.
    pub friction_scale: [f64; 2],
    /// Motor strength range (one factor per joint).
    pub motor_strength: [f64; 2],
    /// Latency range (steps, inclusive).
    pub latency_steps: [usize; 2],
}

impl Default for RandomizationRanges {
    fn default() -> Self {
        Self { payload_mass: [0.0; 2], com_shift: [0.0; 2], friction_scale: [1.0; 2], motor_strength: [1.0; 2], latency_steps: [0; 2] }
    }
}

impl RandomizationRanges {
    /// Samples one randomisation for a robot with `nj` joints.
    pub fn sample(&self, nj: usize, rng: &mut SplitMix64) -> Randomization {
        let u = |r: [f64; 2], rng: &mut SplitMix64| if r[1] > r[0] { rng.uniform(r[0], r[1]) } else { r[0] };
        let payload_mass = u(self.payload_mass, rng);
        let com_shift = [u(self.com_shift, rng), u(self.com_shift, rng), u(self.com_shift, rng)];
        let friction_scale = u(self.friction_scale, rng);
        let motor_strength = (0..nj).map(|_| u(self.motor_strength, rng)).collect();
        let [lo, hi] = self.latency_steps;
        let latency_steps = if hi > lo { lo + (rng.next_u64() % (hi - lo + 1) as u64) as usize } else { lo };
        Randomization { payload_mass, com_shift, friction_scale, motor_strength, latency_steps }
    }
}
