//! The evolution-strategy training loop, the counterpart of [`crate::runner::OnPolicyRunner`]:
//! ask/tell generations of CMA-ES or ARS over any [`Objective`], one JSONL line per generation,
//! atomic checkpoints (current policy parameters, observation normaliser, full ES state) and
//! resume that continues the same random streams.

use super::{Ars, ArsConfig, Cmaes, CmaesConfig, EsPolicy, Objective};
use crate::checkpoint::{load_checkpoint, save_checkpoint, take_f32, TensorMap};
use crate::error::{Error, Result};
use crate::runner::{save_numbered, MetricsFile};
use crate::stats::RunningMeanStd;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which evolution strategy, with its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EsAlgo {
    /// CMA-ES (Hansen 2016); maximises the return.
    Cmaes(CmaesConfig),
    /// ARS V2-t (Mania et al. 2018).
    Ars(ArsConfig),
}

/// The live state of the strategy.
#[derive(Debug, Clone)]
pub enum EsState {
    /// CMA-ES.
    Cmaes(Box<Cmaes>),
    /// ARS.
    Ars(Ars),
}

/// Runner settings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EsRunnerConfig {
    /// Checkpoint every this many generations (0: only at the end of each `learn` call).
    pub save_interval: usize,
    /// Folder for `metrics.jsonl` and checkpoints (`None`: nothing is written).
    pub log_dir: Option<PathBuf>,
}

/// One generation's metrics (one JSONL line).
#[derive(Debug, Clone, Serialize)]
pub struct EsIterationLog {
    /// Generations completed.
    pub iteration: usize,
    /// Environment steps so far.
    pub total_steps: u64,
    /// Mean return of the evaluated population.
    pub mean_return: f64,
    /// Best return of the evaluated population.
    pub max_return: f64,
    /// Best population return seen in the run.
    pub best_return: f64,
    /// CMA-ES step size after the generation (`None` for ARS).
    pub sigma: Option<f64>,
    /// Seconds of this generation.
    pub iter_s: f64,
}

/// What an ES checkpoint's TOML records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EsCheckpointMeta {
    /// Generations completed.
    pub iteration: usize,
    /// Environment steps taken.
    pub total_steps: u64,
    /// Best population return seen.
    pub best_return: f64,
    /// Strategy and settings.
    pub algo: EsAlgo,
    /// Policy shape of `es.params`.
    pub policy: EsPolicy,
    /// The environment's own config, opaque to hilo-learn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_config: Option<toml::Table>,
}

/// CMA-ES or ARS on an [`Objective`].
#[derive(Debug)]
pub struct EsRunner<O> {
    /// What is optimised.
    pub objective: O,
    /// Strategy state.
    pub state: EsState,
    /// Policy shape.
    pub policy: EsPolicy,
    /// Settings of the strategy (saved with checkpoints).
    pub algo: EsAlgo,
    /// Runner settings.
    pub cfg: EsRunnerConfig,
    /// Generations completed.
    pub iteration: usize,
    /// Environment steps taken.
    pub total_steps: u64,
    /// Best population return seen.
    pub best_return: f64,
    /// Environment config recorded in checkpoints.
    pub env_config: Option<toml::Table>,
}

impl<O: Objective> EsRunner<O> {
    /// A runner starting from parameters `x0` of `policy` (observation width `obs_dim`).
    pub fn new(objective: O, policy: EsPolicy, x0: &[f32], algo: EsAlgo, cfg: EsRunnerConfig) -> Result<Self> {
        policy.check_size()?;
        if x0.len() != policy.num_params() {
            return Err(Error::Shape { what: "x0".into(), expected: policy.num_params(), got: x0.len() });
        }
        let state = match &algo {
            EsAlgo::Cmaes(c) => {
                if !(c.sigma0 > 0.0 && c.sigma0.is_finite()) {
                    return Err(Error::Config { field: "sigma0", msg: format!("{} must be positive and finite", c.sigma0) });
                }
                EsState::Cmaes(Box::new(Cmaes::new(c.clone(), &x0.iter().map(|&v| v as f64).collect::<Vec<_>>())))
            }
            EsAlgo::Ars(a) => {
                if !(a.noise > 0.0 && a.noise.is_finite() && a.step_size.is_finite()) || a.top_directions == 0 || a.top_directions > a.num_directions {
                    return Err(Error::Config { field: "ars", msg: "noise > 0, finite step size and 1 <= top_directions <= num_directions".into() });
                }
                EsState::Ars(Ars::new(a.clone(), x0.to_vec(), policy.obs_dim()))
            }
        };
        Ok(EsRunner { objective, state, policy, algo, cfg, iteration: 0, total_steps: 0, best_return: f64::NEG_INFINITY, env_config: None })
    }

    /// The current policy parameters (CMA-ES mean or ARS θ).
    pub fn params(&self) -> Vec<f32> {
        match &self.state {
            EsState::Cmaes(c) => c.mean.iter().map(|&v| v as f32).collect(),
            EsState::Ars(a) => a.params.clone(),
        }
    }

    /// The observation normaliser the current parameters expect (ARS with `normalize_obs`).
    pub fn normalizer(&self) -> Option<&RunningMeanStd> {
        match &self.state {
            EsState::Ars(a) => a.normalizer(),
            EsState::Cmaes(_) => None,
        }
    }

    /// Runs `iterations` more generations; `on_iter` sees each log (also appended to
    /// `<log_dir>/metrics.jsonl`). Stops with an error if a return is not finite.
    pub fn learn_with(&mut self, iterations: usize, mut on_iter: impl FnMut(&EsIterationLog)) -> Result<Vec<EsIterationLog>> {
        let mut jsonl = MetricsFile::open(self.cfg.log_dir.as_deref())?;
        let mut logs = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            let t0 = Instant::now();
            let (stats, sigma) = match &mut self.state {
                EsState::Cmaes(c) => {
                    let s = c.step_policy(&self.objective);
                    (s, Some(c.sigma))
                }
                EsState::Ars(a) => (a.step(&self.objective), None),
            };
            if !(stats.mean_return.is_finite() && stats.max_return.is_finite()) {
                return Err(Error::NonFinite { what: "population return" });
            }
            self.iteration += 1;
            self.total_steps += stats.steps;
            self.best_return = self.best_return.max(stats.max_return);
            let log = EsIterationLog { iteration: self.iteration, total_steps: self.total_steps, mean_return: stats.mean_return, max_return: stats.max_return, best_return: self.best_return, sigma, iter_s: t0.elapsed().as_secs_f64() };
            if let Some(m) = &mut jsonl {
                m.append(&log)?;
            }
            on_iter(&log);
            logs.push(log);
            if self.cfg.save_interval > 0 && self.iteration.is_multiple_of(self.cfg.save_interval) {
                self.save_to_log_dir()?;
            }
        }
        self.save_to_log_dir()?;
        Ok(logs)
    }

    fn save_to_log_dir(&self) -> Result<()> {
        save_numbered(self.cfg.log_dir.as_deref(), self.iteration, |stem| self.save(stem))
    }

    /// Saves `<stem>.safetensors` (`es.params`, the normaliser as `es.obs_mean`/`es.obs_var`
    /// when one is used, and the strategy state under `es.state.`) and `<stem>.toml`.
    pub fn save(&self, stem: &Path) -> Result<()> {
        let mut t = TensorMap::new();
        let p = self.params();
        t.insert("es.params".into(), crate::checkpoint::Tensor::f32(vec![p.len()], p));
        if let Some(n) = self.normalizer() {
            let var: Vec<f64> = (0..n.dim()).map(|k| n.var(k)).collect();
            t.insert("es.obs_mean".into(), crate::checkpoint::Tensor::f64(vec![n.dim()], n.mean.clone()));
            t.insert("es.obs_var".into(), crate::checkpoint::Tensor::f64(vec![n.dim()], var));
        }
        match &self.state {
            EsState::Cmaes(c) => c.to_tensors("es.state.", &mut t),
            EsState::Ars(a) => a.to_tensors("es.state.", &mut t),
        }
        let meta = EsCheckpointMeta { iteration: self.iteration, total_steps: self.total_steps, best_return: self.best_return, algo: self.algo.clone(), policy: self.policy.clone(), env_config: self.env_config.clone() };
        save_checkpoint(stem, &t, &meta)
    }

    /// Restores a checkpoint of [`EsRunner::save`] made with the same strategy settings and
    /// policy shape; the next generation continues the saved random streams.
    pub fn load(&mut self, stem: &Path) -> Result<()> {
        let (t, meta): (TensorMap, EsCheckpointMeta) = load_checkpoint(stem)?;
        if meta.algo != self.algo || meta.policy != self.policy {
            return Err(Error::Checkpoint { path: stem.into(), msg: "strategy settings or policy shape differ from this runner's".into() });
        }
        let r = match &mut self.state {
            EsState::Cmaes(c) => c.load_tensors("es.state.", &t),
            EsState::Ars(a) => a.load_tensors("es.state.", &t),
        };
        r.map_err(|e| Error::Checkpoint { path: stem.into(), msg: e.to_string() })?;
        self.iteration = meta.iteration;
        self.total_steps = meta.total_steps;
        self.best_return = meta.best_return;
        Ok(())
    }
}

/// Reads the policy parameters (and normaliser, if saved) of an ES checkpoint.
pub fn load_es_policy(stem: &Path) -> Result<(EsCheckpointMeta, Vec<f32>, Option<(Vec<f64>, Vec<f64>)>)> {
    let (t, meta): (TensorMap, EsCheckpointMeta) = load_checkpoint(stem)?;
    meta.policy.check_size()?;
    let params = take_f32(&t, "es.params", meta.policy.num_params()).map_err(|e| Error::Checkpoint { path: stem.into(), msg: e.to_string() })?;
    let d = meta.policy.obs_dim();
    let norm = match (t.get("es.obs_mean"), t.get("es.obs_var")) {
        (Some(m), Some(v)) if m.to_f64().len() == d && v.to_f64().len() == d => Some((m.to_f64(), v.to_f64())),
        _ => None,
    };
    Ok((meta, params, norm))
}
