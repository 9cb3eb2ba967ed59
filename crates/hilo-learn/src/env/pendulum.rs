//! Pendulum swing-up (the classic control task; dynamics of Gymnasium `Pendulum-v1`).
//!
//! State θ (0 upright), θ̇; torque u ∈ [-2, 2] N·m; g 10, m 1, l 1, dt 0.05 s, |θ̇| ≤ 8.
//! Observation (cos θ, sin θ, θ̇ / 8). Reward terms: `angle` −θ², `velocity` −0.1 θ̇²,
//! `torque` −0.001 u². Never terminates; use a time limit of 200 steps.

use super::Env;
use crate::rng::Rng;
use std::f64::consts::PI;

/// Pendulum swing-up.
#[derive(Debug, Clone, Default)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
}

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f64 = 2.0;
const DT: f64 = 0.05;

fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// A pendulum at rest hanging down (reset randomises it).
    pub fn new() -> Self {
        Pendulum { theta: PI, theta_dot: 0.0 }
    }

    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.theta.cos() as f32;
        obs[1] = self.theta.sin() as f32;
        obs[2] = (self.theta_dot / MAX_SPEED) as f32;
    }
}

impl Env for Pendulum {
    fn obs_dim(&self) -> usize {
        3
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn reward_terms(&self) -> Vec<String> {
        vec!["angle".into(), "velocity".into(), "torque".into()]
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-MAX_TORQUE as f32], vec![MAX_TORQUE as f32])
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) {
        self.theta = rng.uniform_range(-PI, PI);
        self.theta_dot = rng.uniform_range(-1.0, 1.0);
        self.write_obs(obs);
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32], terms: &mut [f32]) -> bool {
        let u = if action[0].is_finite() { (action[0] as f64).clamp(-MAX_TORQUE, MAX_TORQUE) } else { 0.0 };
        let th = angle_normalize(self.theta);
        terms[0] = -(th * th) as f32;
        terms[1] = -(0.1 * self.theta_dot * self.theta_dot) as f32;
        terms[2] = -(0.001 * u * u) as f32;
        let (g, m, l) = (10.0, 1.0, 1.0);
        let new_dot = (self.theta_dot + (3.0 * g / (2.0 * l) * self.theta.sin() + 3.0 / (m * l * l) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.theta += new_dot * DT;
        self.theta_dot = new_dot;
        self.write_obs(obs);
        false
    }
}
