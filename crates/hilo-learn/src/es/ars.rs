//! Augmented random search, V2-t (Mania, Guy & Recht 2018, Algorithm 2): antithetic
//! perturbations, state normalisation from all visited states, update from the top-b directions
//! scaled by the standard deviation of their returns.

use super::objective::{evaluate_population, Objective};
use crate::checkpoint::{take_f32, take_f64, Tensor, TensorMap};
use crate::rng::Rng;
use crate::stats::RunningMeanStd;
use serde::{Deserialize, Serialize};

/// ARS configuration. Defaults follow the thesis ch.3 ARS run (16 directions, 8 used, step 0.02,
/// noise 0.03).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArsConfig {
    /// Directions N sampled per iteration (2N evaluations).
    pub num_directions: usize,
    /// Best directions b used in the update.
    pub top_directions: usize,
    /// Step size α.
    pub step_size: f32,
    /// Exploration noise ν.
    pub noise: f32,
    /// Normalise observations by running statistics of visited states (V2).
    pub normalize_obs: bool,
    /// Seed of directions and evaluation seeds.
    pub seed: u64,
}

impl Default for ArsConfig {
    fn default() -> Self {
        ArsConfig { num_directions: 16, top_directions: 8, step_size: 0.02, noise: 0.03, normalize_obs: true, seed: 237 }
    }
}

/// Diagnostics of one ARS iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EsStats {
    /// Mean score of the evaluated population.
    pub mean_return: f64,
    /// Best score of the evaluated population.
    pub max_return: f64,
    /// Environment steps used.
    pub steps: u64,
}

/// ARS state.
#[derive(Debug, Clone)]
pub struct Ars {
    /// Configuration.
    pub cfg: ArsConfig,
    /// Current parameters θ.
    pub params: Vec<f32>,
    /// Observation statistics (used when `normalize_obs`).
    pub obs_stats: RunningMeanStd,
    rng: Rng,
    iteration: u64,
}

impl Ars {
    /// ARS from `params` (often zeros) for observations of width `obs_dim`.
    pub fn new(cfg: ArsConfig, params: Vec<f32>, obs_dim: usize) -> Self {
        assert!(cfg.top_directions >= 1 && cfg.top_directions <= cfg.num_directions, "1 ≤ b ≤ N");
        let rng = Rng::new(cfg.seed);
        Ars { cfg, params, obs_stats: RunningMeanStd::new(obs_dim), rng, iteration: 0 }
    }

    /// Observation normaliser to use with the current parameters, if any.
    pub fn normalizer(&self) -> Option<&RunningMeanStd> {
        (self.cfg.normalize_obs && self.obs_stats.count > 1.0).then_some(&self.obs_stats)
    }

    /// Iterations done.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Parameters, observation statistics, RNG and counter as tensors under `prefix`.
    pub fn to_tensors(&self, prefix: &str, out: &mut TensorMap) {
        out.insert(format!("{prefix}params"), Tensor::f32(vec![self.params.len()], self.params.clone()));
        out.insert(format!("{prefix}obs_mean"), Tensor::f64(vec![self.obs_stats.mean.len()], self.obs_stats.mean.clone()));
        out.insert(format!("{prefix}obs_m2"), Tensor::f64(vec![self.obs_stats.m2.len()], self.obs_stats.m2.clone()));
        let rng: Vec<f64> = self.rng.state().iter().flat_map(|w| [(w >> 32) as f64, (w & 0xffff_ffff) as f64]).collect();
        out.insert(format!("{prefix}rng"), Tensor::f64(vec![8], rng));
        out.insert(format!("{prefix}scalars"), Tensor::f64(vec![2], vec![self.obs_stats.count, self.iteration as f64]));
    }

    /// Restores what [`Ars::to_tensors`] wrote into an ARS of the same shapes.
    pub fn load_tensors(&mut self, prefix: &str, t: &TensorMap) -> crate::Result<()> {
        self.params = take_f32(t, &format!("{prefix}params"), self.params.len())?;
        let d = self.obs_stats.mean.len();
        self.obs_stats.mean = take_f64(t, &format!("{prefix}obs_mean"), d)?;
        self.obs_stats.m2 = take_f64(t, &format!("{prefix}obs_m2"), d)?;
        let r = take_f64(t, &format!("{prefix}rng"), 8)?;
        self.rng = Rng::from_state(std::array::from_fn(|k| ((r[2 * k] as u64) << 32) | r[2 * k + 1] as u64));
        let sc = take_f64(t, &format!("{prefix}scalars"), 2)?;
        self.obs_stats.count = sc[0];
        self.iteration = sc[1] as u64;
        Ok(())
    }

    /// One iteration: sample N directions, evaluate θ ± νδ in parallel, update θ.
    pub fn step<O: Objective>(&mut self, obj: &O) -> EsStats {
        let (n, p) = (self.cfg.num_directions, self.params.len());
        let mut deltas = vec![vec![0.0f32; p]; n];
        for d in &mut deltas {
            self.rng.fill_normal_f32(d);
        }
        let mut cands = Vec::with_capacity(2 * n);
        let mut seeds = Vec::with_capacity(2 * n);
        for (k, d) in deltas.iter().enumerate() {
            // Antithetic pair shares one seed, so both see the same episode randomness.
            let seed = self.cfg.seed ^ (self.iteration << 20) ^ k as u64;
            for sign in [1.0f32, -1.0] {
                cands.push(self.params.iter().zip(d).map(|(t, d)| t + sign * self.cfg.noise * d).collect::<Vec<_>>());
                seeds.push(seed);
            }
        }
        let evals = evaluate_population(obj, &cands, &seeds, self.normalizer());
        let r: Vec<(f64, f64)> = (0..n).map(|k| (evals[2 * k].ret, evals[2 * k + 1].ret)).collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| r[b].0.max(r[b].1).total_cmp(&r[a].0.max(r[a].1)));
        let top = &order[..self.cfg.top_directions];
        let used: Vec<f64> = top.iter().flat_map(|&k| [r[k].0, r[k].1]).collect();
        let mean = used.iter().sum::<f64>() / used.len() as f64;
        let std = (used.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / used.len() as f64).sqrt();
        if std > 1e-12 {
            let scale = self.cfg.step_size as f64 / (self.cfg.top_directions as f64 * std);
            for &k in top {
                let c = (scale * (r[k].0 - r[k].1)) as f32;
                for (t, d) in self.params.iter_mut().zip(&deltas[k]) {
                    *t += c * d;
                }
            }
        }
        if self.cfg.normalize_obs {
            for e in &evals {
                self.obs_stats.merge(&e.obs_stats);
            }
        }
        self.iteration += 1;
        let all: Vec<f64> = evals.iter().map(|e| e.ret).collect();
        EsStats {
            mean_return: all.iter().sum::<f64>() / all.len() as f64,
            max_return: all.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            steps: evals.iter().map(|e| e.steps).sum(),
        }
    }
}
