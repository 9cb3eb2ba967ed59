//! Point-mass reach: a 2-D unit mass pushed by a bounded force towards a random target.
//!
//! Force u ∈ [-1, 1]² N, linear damping 0.5 N·s/m, dt 0.05 s (semi-implicit Euler).
//! Observation (target − position, velocity). Reward terms: `distance` −0.1·|target − position|
//! and `effort` −0.01·|u|². Never terminates; time limit 100 steps.
//! A linear policy u = K·obs (a PD controller) solves it.

use super::Env;
use crate::rng::Rng;

/// Point-mass reach.
#[derive(Debug, Clone, Default)]
pub struct PointMass {
    pos: [f64; 2],
    vel: [f64; 2],
    target: [f64; 2],
}

const DT: f64 = 0.05;
const DAMPING: f64 = 0.5;

impl PointMass {
    /// A point mass at the origin with target at the origin (reset randomises both).
    pub fn new() -> Self {
        Self::default()
    }

    fn write_obs(&self, obs: &mut [f32]) {
        for k in 0..2 {
            obs[k] = (self.target[k] - self.pos[k]) as f32;
            obs[2 + k] = self.vel[k] as f32;
        }
    }
}

impl Env for PointMass {
    fn obs_dim(&self) -> usize {
        4
    }
    fn act_dim(&self) -> usize {
        2
    }
    fn reward_terms(&self) -> Vec<String> {
        vec!["distance".into(), "effort".into()]
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-1.0; 2], vec![1.0; 2])
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) {
        for k in 0..2 {
            self.pos[k] = rng.uniform_range(-1.0, 1.0);
            self.target[k] = rng.uniform_range(-1.0, 1.0);
            self.vel[k] = 0.0;
        }
        self.write_obs(obs);
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32], terms: &mut [f32]) -> bool {
        let mut effort = 0.0;
        for k in 0..2 {
            let u = if action[k].is_finite() { (action[k] as f64).clamp(-1.0, 1.0) } else { 0.0 };
            effort += u * u;
            self.vel[k] += (u - DAMPING * self.vel[k]) * DT;
            self.pos[k] += self.vel[k] * DT;
        }
        let e = ((self.target[0] - self.pos[0]).powi(2) + (self.target[1] - self.pos[1]).powi(2)).sqrt();
        terms[0] = -(0.1 * e) as f32;
        terms[1] = -(0.01 * effort) as f32;
        self.write_obs(obs);
        false
    }
}
