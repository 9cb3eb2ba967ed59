//! SAC hyperparameters. Defaults are those of Haarnoja et al. 2018b (Table 1: Adam 3·10⁻⁴,
//! γ 0.99, τ 0.005, batch 256, buffer 10⁶, two hidden layers of 256 ReLU units, one gradient
//! step per environment step, target entropy −dim(A)) with CleanRL's `sac_continuous_action.py`
//! for what the paper leaves open (5000 random warm-up steps, log σ squashed into [−5, 2]).

use crate::nn::Activation;
use serde::{Deserialize, Serialize};

/// Where the next policy observation of a **time-out** transition comes from.
///
/// The [`VecEnv`](crate::env::VecEnv) contract hands back the critic observation of the state an
/// episode ended in (`final_critic_obs`) but not its policy observation; SAC's target needs both
/// (a' ~ π(·|o_T) and Q(s_T, a')). Terminations need neither (their target is the reward).
/// A caller that has the final policy observations (e.g. a task env that keeps Gymnasium's
/// `final_obs`) passes them to [`Sac::store_step`](super::Sac::store_step) or
/// [`SacRunner::with_final_obs`](super::SacRunner::with_final_obs), which overrides this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalObs {
    /// The critic observation is the policy observation (as for [`BatchEnv`](crate::env::BatchEnv)
    /// with the default `Env::critic_obs`): `final_critic_obs` is used for both. Needs
    /// `obs_dim == critic_obs_dim`.
    #[default]
    CriticObs,
    /// Time-out transitions are not stored: nothing wrong is bootstrapped, but one transition per
    /// truncated episode is lost.
    Drop,
}

/// SAC configuration (Haarnoja et al. 2018a, with automatic entropy tuning of 2018b).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SacConfig {
    /// Hidden widths of the actor (default `[256, 256]`).
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of each of the two Q critics (default `[256, 256]`).
    pub critic_hidden: Vec<usize>,
    /// Hidden activation of actor and critics (default ReLU).
    pub activation: Activation,
    /// Adam learning rate of the actor (default 3·10⁻⁴).
    pub actor_lr: f32,
    /// Adam learning rate of the critics (default 3·10⁻⁴).
    pub critic_lr: f32,
    /// Adam learning rate of log α (default 3·10⁻⁴).
    pub alpha_lr: f32,
    /// Discount γ (default 0.99).
    pub gamma: f32,
    /// Polyak factor τ of the target critics, `θ' ← (1 − τ) θ' + τ θ` (default 0.005).
    pub tau: f32,
    /// Transitions per gradient step (default 256).
    pub batch_size: usize,
    /// Replay capacity in transitions, preallocated (default 10⁶; each transition holds
    /// `2·(obs_dim + critic_obs_dim) + act_dim + 2` floats).
    pub buffer_size: usize,
    /// Transitions (summed over environments) collected with uniform random actions in [−1, 1]
    /// before the first gradient step (default 5000; updates also wait for `batch_size`).
    pub warmup_steps: usize,
    /// Gradient steps after each vector step of the environment (default 1: with N environments
    /// that is one update per N transitions).
    pub updates_per_step: usize,
    /// Update the target critics every this many gradient steps (default 1).
    pub target_update_interval: usize,
    /// Learn α by dual gradient descent on `E[−log α · (log π + H̄)]` (default true).
    pub autotune: bool,
    /// α at the start (and throughout when `autotune` is off) (default 1, CleanRL / SB3 "auto").
    pub init_alpha: f32,
    /// Target entropy H̄ (`None`: −act_dim, the paper's heuristic).
    pub target_entropy: Option<f32>,
    /// Vector steps of the environment per runner iteration (one metrics line each; default 1000).
    pub steps_per_iteration: usize,
    /// Next policy observation of time-out transitions when none is given (default `critic_obs`).
    pub final_obs: FinalObs,
}

impl Default for SacConfig {
    fn default() -> Self {
        SacConfig {
            actor_hidden: vec![256, 256],
            critic_hidden: vec![256, 256],
            activation: Activation::Relu,
            actor_lr: 3e-4,
            critic_lr: 3e-4,
            alpha_lr: 3e-4,
            gamma: 0.99,
            tau: 0.005,
            batch_size: 256,
            buffer_size: 1_000_000,
            warmup_steps: 5000,
            updates_per_step: 1,
            target_update_interval: 1,
            autotune: true,
            init_alpha: 1.0,
            target_entropy: None,
            steps_per_iteration: 1000,
            final_obs: FinalObs::CriticObs,
        }
    }
}

impl SacConfig {
    /// Checks every field: learning rates in (0, 1], γ and τ in [0, 1] (τ > 0), α₀ in
    /// (0, 10⁶], a finite target entropy, batch in [1, 10⁶], buffer in [batch, 10⁹], warm-up up to
    /// 10⁹, updates per step up to 1000, target interval and iteration steps in [1, 10⁶], hidden
    /// widths ≥ 1. The error names the field and its value.
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |field: &'static str, v: f64, allowed: &str| Err(crate::Error::Config { field, msg: format!("{v} is outside {allowed}") });
        let counts = [
            ("batch_size", self.batch_size, 1, 1_000_000),
            ("buffer_size", self.buffer_size, self.batch_size.max(1), 1_000_000_000),
            ("warmup_steps", self.warmup_steps, 0, 1_000_000_000),
            ("updates_per_step", self.updates_per_step, 0, 1000),
            ("target_update_interval", self.target_update_interval, 1, 1_000_000),
            ("steps_per_iteration", self.steps_per_iteration, 1, 1_000_000),
        ];
        for (f, v, lo, hi) in counts {
            if !(lo..=hi).contains(&v) {
                return bad(f, v as f64, &format!("[{lo}, {hi}]"));
            }
        }
        let reals = [
            ("actor_lr", self.actor_lr, 0.0, 1.0, false),
            ("critic_lr", self.critic_lr, 0.0, 1.0, false),
            ("alpha_lr", self.alpha_lr, 0.0, 1.0, false),
            ("gamma", self.gamma, 0.0, 1.0, true),
            ("tau", self.tau, 0.0, 1.0, false),
            ("init_alpha", self.init_alpha, 0.0, 1e6, false),
        ];
        for (f, v, lo, hi, closed) in reals {
            let v = v as f64;
            let ok = v.is_finite() && v <= hi && if closed { v >= lo } else { v > lo };
            if !ok {
                return bad(f, v, &format!("{}{lo}, {hi}]", if closed { "[" } else { "(" }));
            }
        }
        if let Some(h) = self.target_entropy.filter(|h| !h.is_finite()) {
            return bad("target_entropy", h as f64, "the finite numbers");
        }
        for (f, hidden) in [("actor_hidden", &self.actor_hidden), ("critic_hidden", &self.critic_hidden)] {
            if let Some(&w) = hidden.iter().find(|&&w| w == 0 || w > 65_536) {
                return bad(f, w as f64, "[1, 65536] (each width)");
            }
        }
        Ok(())
    }

    /// The target entropy for `act_dim` action components: `target_entropy`, or −act_dim.
    pub fn target_entropy_for(&self, act_dim: usize) -> f32 {
        self.target_entropy.unwrap_or(-(act_dim as f32))
    }
}
