//! Action rescaling from the policy's [-1, 1] box to the environment's bounds, with a measure
//! of how far the policy asked outside the box.

use crate::checkpoint::TensorMap;
use crate::env::{EnvSpec, StepBuffers, VecEnv};
use crate::error::Result;

/// Maps each action component a ∈ [-1, 1] affinely onto [lo, hi] (clipping outside) and
/// appends the metric `action_oob` = Σⱼ max(|aⱼ| − 1, 0) per environment.
#[derive(Debug)]
pub struct RescaleAction<E> {
    inner: E,
    lo: Vec<f32>,
    hi: Vec<f32>,
    buf: Vec<f32>,
    oob: Vec<f32>,
    spec: EnvSpec,
}

impl<E: VecEnv> RescaleAction<E> {
    /// Wraps `inner` with per-component bounds `lo`, `hi` (each of length act_dim).
    pub fn new(inner: E, lo: Vec<f32>, hi: Vec<f32>) -> Self {
        let mut spec = inner.spec().clone();
        assert_eq!(lo.len(), spec.act_dim, "lo: one bound per action component");
        assert_eq!(hi.len(), spec.act_dim, "hi: one bound per action component");
        spec.metrics.push("action_oob".into());
        let buf = vec![0.0; spec.num_envs * spec.act_dim];
        RescaleAction { inner, lo, hi, buf, oob: vec![0.0; spec.num_envs], spec }
    }
}

impl<E: VecEnv> VecEnv for RescaleAction<E> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }
    fn reset(&mut self, seed: u64, out: &mut StepBuffers) {
        self.inner.reset(seed, out);
    }
    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) {
        let ad = self.spec.act_dim;
        let nm = self.spec.metrics.len();
        for i in 0..self.spec.num_envs {
            let mut oob = 0.0;
            for j in 0..ad {
                let a = actions[i * ad + j];
                let a = if a.is_finite() { a } else { 0.0 };
                oob += (a.abs() - 1.0).max(0.0);
                let c = a.clamp(-1.0, 1.0);
                self.buf[i * ad + j] = self.lo[j] + 0.5 * (c + 1.0) * (self.hi[j] - self.lo[j]);
            }
            self.oob[i] = oob;
        }
        self.inner.step(&self.buf, out);
        // The inner env wrote its nm - 1 metric columns densely at the front; spread them into
        // rows of nm (last row first, so no source is overwritten before it is read).
        let ni = nm - 1;
        for i in (0..self.spec.num_envs).rev() {
            for k in (0..ni).rev() {
                out.metrics[i * nm + k] = out.metrics[i * ni + k];
            }
            out.metrics[i * nm + ni] = self.oob[i];
        }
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
