//! PPO hyperparameters. Defaults are thesis Table 5.1 / CAJun / legged_gym (rsl_rl v1).

use serde::{Deserialize, Serialize};

/// Learning-rate schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LrSchedule {
    /// Constant learning rate.
    Fixed,
    /// rsl_rl's KL-adaptive rate: ÷1.5 when KL > 2·target, ×1.5 when KL < target/2, in [1e-5, 1e-2].
    Adaptive,
}

/// PPO configuration (Schulman et al. 2017, with rsl_rl's implementation details).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Environment steps per environment per iteration (rollout length T).
    pub num_steps_per_env: usize,
    /// Initial learning rate of Adam.
    pub learning_rate: f32,
    /// Learning-rate schedule.
    pub schedule: LrSchedule,
    /// KL target of the adaptive schedule.
    pub desired_kl: f32,
    /// Discount γ.
    pub gamma: f32,
    /// GAE λ.
    pub lambda: f32,
    /// Ratio (and value) clip ε.
    pub clip_param: f32,
    /// Entropy bonus coefficient.
    pub entropy_coef: f32,
    /// Value loss coefficient.
    pub value_loss_coef: f32,
    /// Clip the value loss around rollout values.
    pub use_clipped_value_loss: bool,
    /// Passes over each rollout.
    pub num_learning_epochs: usize,
    /// Minibatches per pass.
    pub num_mini_batches: usize,
    /// Global gradient-norm clip.
    pub max_grad_norm: f32,
    /// Normalise advantages over the rollout (mean 0, std 1).
    pub normalize_advantage: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            num_steps_per_env: 24,
            learning_rate: 1e-3,
            schedule: LrSchedule::Adaptive,
            desired_kl: 0.01,
            gamma: 0.99,
            lambda: 0.95,
            clip_param: 0.2,
            entropy_coef: 0.01,
            value_loss_coef: 1.0,
            use_clipped_value_loss: true,
            num_learning_epochs: 5,
            num_mini_batches: 4,
            max_grad_norm: 1.0,
            normalize_advantage: true,
        }
    }
}
