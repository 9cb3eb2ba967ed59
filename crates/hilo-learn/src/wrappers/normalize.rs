//! Running observation normalisation for both observation groups; statistics are stored in
//! checkpoints and frozen outside training.

use crate::checkpoint::TensorMap;
use crate::env::{EnvSpec, StepBuffers, VecEnv};
use crate::error::Result;
use crate::stats::RunningMeanStd;

/// Normalises `obs`, `critic_obs` and `final_critic_obs` by running statistics of the raw
/// observations, updated on every step and reset while training.
#[derive(Debug)]
pub struct NormalizeObs<E> {
    inner: E,
    /// Statistics of the policy observations.
    pub policy_stats: RunningMeanStd,
    /// Statistics of the critic observations.
    pub critic_stats: RunningMeanStd,
    clip: f32,
    eps: f64,
    training: bool,
}

impl<E: VecEnv> NormalizeObs<E> {
    /// Wraps `inner`; normalised values are clipped to ±`clip` (e.g. 10).
    pub fn new(inner: E, clip: f32) -> Self {
        let s = inner.spec();
        NormalizeObs {
            policy_stats: RunningMeanStd::new(s.obs_dim),
            critic_stats: RunningMeanStd::new(s.critic_obs_dim),
            inner,
            clip,
            eps: 1e-8,
            training: true,
        }
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    fn process(&mut self, out: &mut StepBuffers, include_final: bool) {
        if self.training {
            self.policy_stats.update(&out.obs);
            self.critic_stats.update(&out.critic_obs);
        }
        self.policy_stats.normalize(&mut out.obs, self.clip, self.eps);
        self.critic_stats.normalize(&mut out.critic_obs, self.clip, self.eps);
        if include_final {
            let cd = self.critic_stats.dim();
            for i in 0..out.reward.len() {
                if out.done(i) {
                    self.critic_stats.normalize(&mut out.final_critic_obs[i * cd..(i + 1) * cd], self.clip, self.eps);
                }
            }
        }
    }
}

impl<E: VecEnv> VecEnv for NormalizeObs<E> {
    fn spec(&self) -> &EnvSpec {
        self.inner.spec()
    }
    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        self.inner.reset(seed, out);
        self.process(out, false);
    }
    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        self.inner.step(actions, out);
        self.process(out, true);
    }
    fn set_training(&mut self, training: bool) {
        self.training = training;
        self.inner.set_training(training);
    }
    fn state_tensors(&self, prefix: &str, out: &mut TensorMap) {
        self.policy_stats.to_tensors(&format!("{prefix}obs_norm.policy"), out);
        self.critic_stats.to_tensors(&format!("{prefix}obs_norm.critic"), out);
        self.inner.state_tensors(&format!("{prefix}inner."), out);
    }
    fn load_state_tensors(&mut self, prefix: &str, t: &TensorMap) -> Result<()> {
        self.policy_stats.load_tensors(&format!("{prefix}obs_norm.policy"), t)?;
        self.critic_stats.load_tensors(&format!("{prefix}obs_norm.critic"), t)?;
        self.inner.load_state_tensors(&format!("{prefix}inner."), t)
    }
}
