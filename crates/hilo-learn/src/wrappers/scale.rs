//! Constant reward scaling (rewards and every reward term multiplied by the same factor).

use crate::checkpoint::TensorMap;
use crate::env::{EnvSpec, StepBuffers, VecEnv};
use crate::error::Result;

/// Multiplies the reward and each reward term by `scale`.
#[derive(Debug)]
pub struct ScaleReward<E> {
    inner: E,
    scale: f32,
}

impl<E: VecEnv> ScaleReward<E> {
    /// Wraps `inner`.
    pub fn new(inner: E, scale: f32) -> Self {
        ScaleReward { inner, scale }
    }
}

impl<E: VecEnv> VecEnv for ScaleReward<E> {
    fn spec(&self) -> &EnvSpec {
        self.inner.spec()
    }
    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        self.inner.reset(seed, out);
    }
    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        self.inner.step(actions, out);
        out.reward.iter_mut().for_each(|r| *r *= self.scale);
        out.reward_terms.iter_mut().for_each(|r| *r *= self.scale);
    }
    fn set_training(&mut self, training: bool) {
        self.inner.set_training(training);
    }
    fn state_tensors(&self, prefix: &str, out: &mut TensorMap) {
        self.inner.state_tensors(prefix, out);
    }
    fn load_state_tensors(&mut self, prefix: &str, t: &TensorMap) -> Result<()> {
        self.inner.load_state_tensors(prefix, t)
    }
}
