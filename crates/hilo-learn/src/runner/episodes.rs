//! Per-environment episode bookkeeping: return, length and per-term sums of finished episodes.

use crate::env::{EnvSpec, StepBuffers};

/// Accumulates running episodes and collects those that finish.
#[derive(Debug, Clone)]
pub struct EpisodeTracker {
    n_terms: usize,
    n_metrics: usize,
    ret: Vec<f64>,
    len: Vec<u64>,
    terms: Vec<f64>,
    /// Returns of episodes finished since the last `clear`.
    pub finished_returns: Vec<f64>,
    /// Lengths of episodes finished since the last `clear`.
    pub finished_lengths: Vec<u64>,
    /// Per-term sums over finished episodes (summed over episodes).
    pub finished_terms: Vec<f64>,
    /// Per-metric sums over all steps since the last `clear`.
    pub metric_sums: Vec<f64>,
    /// Environment steps since the last `clear`.
    pub steps: u64,
}

impl EpisodeTracker {
    /// A tracker for environments of `spec`.
    pub fn new(spec: &EnvSpec) -> Self {
        let (n, nt, nm) = (spec.num_envs, spec.reward_terms.len(), spec.metrics.len());
        EpisodeTracker {
            n_terms: nt,
            n_metrics: nm,
            ret: vec![0.0; n],
            len: vec![0; n],
            terms: vec![0.0; n * nt],
            finished_returns: Vec::new(),
            finished_lengths: Vec::new(),
            finished_terms: vec![0.0; nt],
            metric_sums: vec![0.0; nm],
            steps: 0,
        }
    }

    /// Records one step of all environments.
    pub fn record(&mut self, out: &StepBuffers) {
        let nt = self.n_terms;
        for i in 0..self.ret.len() {
            self.ret[i] += out.reward[i] as f64;
            self.len[i] += 1;
            for k in 0..nt {
                self.terms[i * nt + k] += out.reward_terms[i * nt + k] as f64;
            }
            if out.done(i) {
                self.finished_returns.push(self.ret[i]);
                self.finished_lengths.push(self.len[i]);
                for k in 0..nt {
                    self.finished_terms[k] += self.terms[i * nt + k];
                    self.terms[i * nt + k] = 0.0;
                }
                self.ret[i] = 0.0;
                self.len[i] = 0;
            }
        }
        for (k, s) in self.metric_sums.iter_mut().enumerate() {
            *s += out.metrics.iter().skip(k).step_by(self.n_metrics).map(|&x| x as f64).sum::<f64>();
        }
        self.steps += self.ret.len() as u64;
    }

    /// Mean return of finished episodes (NaN if none).
    pub fn mean_return(&self) -> f64 {
        self.finished_returns.iter().sum::<f64>() / self.finished_returns.len() as f64
    }

    /// Mean length of finished episodes (NaN if none).
    pub fn mean_length(&self) -> f64 {
        self.finished_lengths.iter().sum::<u64>() as f64 / self.finished_lengths.len() as f64
    }

    /// Forgets finished episodes and metric sums (running episodes continue).
    pub fn clear(&mut self) {
        self.finished_returns.clear();
        self.finished_lengths.clear();
        self.finished_terms.iter_mut().for_each(|x| *x = 0.0);
        self.metric_sums.iter_mut().for_each(|x| *x = 0.0);
        self.steps = 0;
    }
}
