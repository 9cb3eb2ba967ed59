//! Ready-made training setups for the toy environments, shared by the example, the learning
//! tests and `hilo train pendulum`, so the numbers live in one place.

use crate::env::{BatchEnv, Pendulum};
use crate::nn::Activation;
use crate::policy::ActorCriticConfig;
use crate::ppo::PpoConfig;
use crate::wrappers::{RescaleAction, ScaleReward};

/// The pendulum environment stack of [`pendulum_ppo`]: torque rescaled to ±2 N·m, reward × 0.1.
pub type PendulumEnv = ScaleReward<RescaleAction<BatchEnv<Pendulum>>>;

/// PPO on pendulum swing-up with `n_envs` parallel envs of 200 steps: [64, 64] ELU actor and
/// critic, 16 steps per env per update, γ 0.95, no entropy bonus; the rest is Table 5.1.
/// Rewards are scaled by 0.1, so returns are a tenth of the raw pendulum return.
pub fn pendulum_ppo(n_envs: usize) -> (PendulumEnv, ActorCriticConfig, PpoConfig) {
    let env = BatchEnv::new(n_envs, 200, |_| Pendulum::new());
    let env = ScaleReward::new(RescaleAction::new(env, vec![-2.0], vec![2.0]), 0.1);
    let ac = ActorCriticConfig { actor_hidden: vec![64, 64], critic_hidden: vec![64, 64], activation: Activation::Elu, init_noise_std: 1.0, actor_output_scale: 0.1 };
    let ppo = PpoConfig { num_steps_per_env: 16, gamma: 0.95, entropy_coef: 0.0, ..PpoConfig::default() };
    (env, ac, ppo)
}
