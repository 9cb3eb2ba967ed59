//! The batched environment contract ([`VecEnv`]) and toy environments.
//!
//! Shapes follow rsl_rl's `VecEnv`: every buffer is row-major with one row per environment.
//!
//! # Auto-reset
//! After [`VecEnv::step`], an environment `i` whose episode ended (`terminated[i] || truncated[i]`)
//! has already been reset: row `i` of `obs`/`critic_obs` holds the **first observation of the new
//! episode**, while row `i` of `final_critic_obs` holds the critic observation of the state the
//! episode ended in (used to bootstrap time-outs). The rewards, reward terms and metrics of that
//! step belong to the episode that ended. Rows of `final_critic_obs` of environments that did not
//! finish are unspecified.
//!
//! # Terminations and time-outs
//! `terminated` marks a true end (a fall, a goal state: the value after it is 0); `truncated`
//! marks a time-out or other cut (the value after it is bootstrapped, `r += γ V(s_T)`). When both
//! are set the termination wins.

mod batch;
mod cartpole;
mod pendulum;
mod point_mass;

pub use batch::{BatchEnv, Env};
pub use cartpole::CartPole;
pub use pendulum::Pendulum;
pub use point_mass::PointMass;

use crate::checkpoint::TensorMap;
use crate::error::Result;

/// Sizes and names of a [`VecEnv`].
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// Number of environments stepped together.
    pub num_envs: usize,
    /// Length of one policy observation row.
    pub obs_dim: usize,
    /// Length of one critic (privileged) observation row.
    pub critic_obs_dim: usize,
    /// Length of one action row.
    pub act_dim: usize,
    /// Names of the reward terms, in the column order of `StepBuffers::reward_terms`.
    pub reward_terms: Vec<String>,
    /// Names of per-step diagnostics (not rewards), in the column order of `StepBuffers::metrics`.
    pub metrics: Vec<String>,
}

/// Preallocated outputs of [`VecEnv::reset`] and [`VecEnv::step`].
#[derive(Debug, Clone)]
pub struct StepBuffers {
    /// Policy observations, `[num_envs, obs_dim]`.
    pub obs: Vec<f32>,
    /// Critic (privileged) observations, `[num_envs, critic_obs_dim]`.
    pub critic_obs: Vec<f32>,
    /// Critic observation of the last state of episodes that just ended, `[num_envs, critic_obs_dim]`.
    pub final_critic_obs: Vec<f32>,
    /// Total reward of the step (sum of the terms), `[num_envs]`.
    pub reward: Vec<f32>,
    /// Reward per term (already weighted; they sum to `reward`), `[num_envs, n_terms]`.
    pub reward_terms: Vec<f32>,
    /// Episode ended in a terminal state, `[num_envs]`.
    pub terminated: Vec<bool>,
    /// Episode was cut by a time limit, `[num_envs]`.
    pub truncated: Vec<bool>,
    /// Per-step diagnostics, `[num_envs, n_metrics]`.
    pub metrics: Vec<f32>,
}

impl StepBuffers {
    /// Buffers sized for `spec`, zero-filled.
    pub fn new(spec: &EnvSpec) -> Self {
        let n = spec.num_envs;
        StepBuffers {
            obs: vec![0.0; n * spec.obs_dim],
            critic_obs: vec![0.0; n * spec.critic_obs_dim],
            final_critic_obs: vec![0.0; n * spec.critic_obs_dim],
            reward: vec![0.0; n],
            reward_terms: vec![0.0; n * spec.reward_terms.len()],
            terminated: vec![false; n],
            truncated: vec![false; n],
            metrics: vec![0.0; n * spec.metrics.len()],
        }
    }

    /// Zeroes the per-step outputs (reward, terms, metrics, done flags), as a `reset` leaves them.
    pub fn clear_step_outputs(&mut self) {
        self.reward.fill(0.0);
        self.reward_terms.fill(0.0);
        self.metrics.fill(0.0);
        self.terminated.fill(false);
        self.truncated.fill(false);
    }

    /// Whether environment `i` ended its episode in the last step.
    pub fn done(&self, i: usize) -> bool {
        self.terminated[i] || self.truncated[i]
    }
}

/// A batch of environments stepped together. See the module docs for auto-reset semantics.
pub trait VecEnv: Send {
    /// Sizes and names.
    fn spec(&self) -> &EnvSpec;

    /// Resets every environment with streams derived from `seed`; writes `obs` and `critic_obs`
    /// and clears rewards and flags.
    fn reset(&mut self, seed: u64, out: &mut StepBuffers);

    /// Applies `actions` (`[num_envs, act_dim]`), advances one step, auto-resets finished
    /// episodes and fills `out`.
    fn step(&mut self, actions: &[f32], out: &mut StepBuffers);

    /// Switches training-time behaviour (e.g. normaliser updates) on or off.
    fn set_training(&mut self, _training: bool) {}

    /// Tensors of learned environment state (e.g. observation normaliser), for checkpoints.
    fn state_tensors(&self, _prefix: &str, _out: &mut TensorMap) {}

    /// Restores tensors written by [`VecEnv::state_tensors`].
    fn load_state_tensors(&mut self, _prefix: &str, _tensors: &TensorMap) -> Result<()> {
        Ok(())
    }
}

impl<E: VecEnv + ?Sized> VecEnv for Box<E> {
    fn spec(&self) -> &EnvSpec {
        (**self).spec()
    }
    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        (**self).reset(seed, out)
    }
    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        (**self).step(actions, out)
    }
    fn set_training(&mut self, training: bool) {
        (**self).set_training(training)
    }
    fn state_tensors(&self, prefix: &str, out: &mut TensorMap) {
        (**self).state_tensors(prefix, out)
    }
    fn load_state_tensors(&mut self, prefix: &str, tensors: &TensorMap) -> Result<()> {
        (**self).load_state_tensors(prefix, tensors)
    }
}
