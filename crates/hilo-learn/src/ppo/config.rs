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

/// The parameter Adam moves for the policy's state-independent standard deviation (rsl_rl's
/// `std_type`). The network stores log σ either way; only the optimiser's space differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StdParam {
    /// Adam on log σ: a step changes σ by a factor (hilo's original behaviour).
    Log,
    /// Adam on σ itself (rsl_rl's default `std_type = "scalar"`): a step changes σ by about
    /// the learning rate, a larger relative change while σ < 1. σ is kept ≥ 1e-6.
    Scalar,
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
    /// Which parameter of the action standard deviation Adam moves (`log` or `scalar`).
    pub std_param: StdParam,
    /// Clip the actor's (with σ) and the critic's gradients to `max_grad_norm` separately, as
    /// rsl_rl 6 does (separate actor and critic modules), instead of their joint norm (rsl_rl
    /// 1.0.2 of legged_gym, one `ActorCritic` module).
    pub clip_per_network: bool,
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
            std_param: StdParam::Log,
            clip_per_network: false,
        }
    }
}

impl PpoConfig {
    /// Checks every field: counts in [1, 10 000] (epochs and minibatches [1, 1000]), the
    /// learning rate in (0, 1], target KL in (0, 10], γ and λ in [0, 1], clip in (0, 10],
    /// loss coefficients in [0, 1000], gradient-norm bound in (0, 1e6] — all finite. The error
    /// names the field and its value.
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |field: &'static str, v: f64, allowed: &str| Err(crate::Error::Config { field, msg: format!("{v} is outside {allowed}") });
        let counts = [("num_steps_per_env", self.num_steps_per_env, 10_000), ("num_learning_epochs", self.num_learning_epochs, 1000), ("num_mini_batches", self.num_mini_batches, 1000)];
        for (f, v, hi) in counts {
            if !(1..=hi).contains(&v) {
                return bad(f, v as f64, &format!("[1, {hi}]"));
            }
        }
        let reals = [
            ("learning_rate", self.learning_rate, 0.0, 1.0, false),
            ("desired_kl", self.desired_kl, 0.0, 10.0, false),
            ("gamma", self.gamma, 0.0, 1.0, true),
            ("lambda", self.lambda, 0.0, 1.0, true),
            ("clip_param", self.clip_param, 0.0, 10.0, false),
            ("entropy_coef", self.entropy_coef, 0.0, 1000.0, true),
            ("value_loss_coef", self.value_loss_coef, 0.0, 1000.0, true),
            ("max_grad_norm", self.max_grad_norm, 0.0, 1e6, false),
        ];
        for (f, v, lo, hi, closed) in reals {
            let v = v as f64;
            let ok = v.is_finite() && v <= hi && if closed { v >= lo } else { v > lo };
            if !ok {
                return bad(f, v, &format!("{}{lo}, {hi}]", if closed { "[" } else { "(" }));
            }
        }
        Ok(())
    }
}
