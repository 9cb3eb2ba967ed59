//! Cart-pole balance with a continuous force (dynamics of Gymnasium `CartPole-v1`, Barto 1983).
//!
//! Force 10·u N with u ∈ [-1, 1]; dt 0.02 s (explicit Euler). Observation (x, ẋ, θ, θ̇).
//! Reward term `alive` +1 per step. Terminates when |x| > 2.4 m or |θ| > 12°; time limit 200–500.

use super::Env;
use crate::rng::Rng;

/// Cart-pole balance.
#[derive(Debug, Clone, Default)]
pub struct CartPole {
    s: [f64; 4],
}

const THETA_LIMIT: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
const X_LIMIT: f64 = 2.4;

impl CartPole {
    /// A cart-pole at rest, upright (reset randomises it).
    pub fn new() -> Self {
        Self::default()
    }

    fn write_obs(&self, obs: &mut [f32]) {
        for k in 0..4 {
            obs[k] = self.s[k] as f32;
        }
    }
}

impl Env for CartPole {
    fn obs_dim(&self) -> usize {
        4
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn reward_terms(&self) -> Vec<String> {
        vec!["alive".into()]
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-1.0], vec![1.0])
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) {
        for v in &mut self.s {
            *v = rng.uniform_range(-0.05, 0.05);
        }
        self.write_obs(obs);
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32], terms: &mut [f32]) -> bool {
        let (gravity, masscart, masspole, length, tau) = (9.8, 1.0, 0.1, 0.5, 0.02);
        let total_mass = masscart + masspole;
        let polemass_length = masspole * length;
        let u = if action[0].is_finite() { (action[0] as f64).clamp(-1.0, 1.0) } else { 0.0 };
        let force = 10.0 * u;
        let [x, x_dot, theta, theta_dot] = self.s;
        let (st, ct) = theta.sin_cos();
        let temp = (force + polemass_length * theta_dot * theta_dot * st) / total_mass;
        let thetaacc =
            (gravity * st - ct * temp) / (length * (4.0 / 3.0 - masspole * ct * ct / total_mass));
        let xacc = temp - polemass_length * thetaacc * ct / total_mass;
        self.s = [x + tau * x_dot, x_dot + tau * xacc, theta + tau * theta_dot, theta_dot + tau * thetaacc];
        terms[0] = 1.0;
        self.write_obs(obs);
        self.s[0].abs() > X_LIMIT || self.s[2].abs() > THETA_LIMIT
    }
}
