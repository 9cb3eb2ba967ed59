//! The on-policy training loop (rsl_rl `OnPolicyRunner`): rollout, NaN check, returns, update,
//! JSONL metrics, checkpoints and resume. It knows nothing of PPO's internals beyond
//! act / process_env_step / compute_returns / update.

mod episodes;
mod log_dir;

pub use episodes::EpisodeTracker;
pub use log_dir::{newest_complete_checkpoint, remove_temp_files, save_numbered, truncate_metrics, MetricsFile, RunDir, RunLock};

use crate::checkpoint::{load_checkpoint, save_checkpoint, TensorMap};
use crate::env::{StepBuffers, VecEnv};
use crate::error::{Error, Result};
use crate::policy::{ActorCriticConfig, PolicyInference};
use crate::ppo::{Ppo, PpoConfig, PpoStats};
use crate::rng::Rng;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runner configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunnerConfig {
    /// Seed of networks, sampling and environment resets.
    pub seed: u64,
    /// Save a checkpoint every this many iterations (0: only at the end).
    pub save_interval: usize,
    /// Folder for `metrics.jsonl` and checkpoints (`None`: nothing is written).
    pub log_dir: Option<PathBuf>,
    /// Show a progress bar (only when stderr is a terminal).
    pub progress: bool,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        RunnerConfig { seed: 1, save_interval: 50, log_dir: None, progress: true }
    }
}

/// Everything a checkpoint's TOML records: the configs that made it and the counters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointMeta {
    /// Iterations completed.
    pub iteration: usize,
    /// Environment steps taken.
    pub total_steps: u64,
    /// Sampling RNG state (hex words).
    pub rng_state: [String; 4],
    /// Network config.
    pub actor_critic: ActorCriticConfig,
    /// PPO config.
    pub ppo: PpoConfig,
    /// Runner config.
    pub runner: RunnerConfig,
    /// The environment's own config (a task's full run config), opaque to hilo-learn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_config: Option<toml::Table>,
}

/// One iteration's metrics (one JSONL line; `reward/<term>` and `metric/<name>` are flattened in).
#[derive(Debug, Clone, Serialize)]
pub struct IterationLog {
    /// Iteration index (1-based after it completes).
    pub iteration: usize,
    /// Environment steps so far.
    pub total_steps: u64,
    /// Environment steps per second over the iteration (collection + learning).
    pub sps: f64,
    /// Seconds spent collecting.
    pub collection_s: f64,
    /// Seconds spent learning.
    pub learn_s: f64,
    /// Mean return of episodes finished this iteration (NaN if none).
    pub mean_return: f64,
    /// Mean length of episodes finished this iteration (NaN if none).
    pub mean_episode_length: f64,
    /// Episodes finished this iteration.
    pub episodes: usize,
    /// PPO diagnostics.
    #[serde(flatten)]
    pub ppo: PpoStats,
    /// Mean per-episode sum of each reward term, keyed `reward/<term>`.
    #[serde(flatten)]
    pub reward_terms: serde_json::Map<String, serde_json::Value>,
}

/// PPO on a [`VecEnv`].
#[derive(Debug)]
pub struct OnPolicyRunner<E> {
    /// The environment.
    pub env: E,
    /// The algorithm.
    pub ppo: Ppo,
    /// Network config (saved with checkpoints).
    pub ac_cfg: ActorCriticConfig,
    /// Runner config.
    pub cfg: RunnerConfig,
    /// Iterations completed.
    pub iteration: usize,
    /// Environment steps taken.
    pub total_steps: u64,
    /// Environment config recorded in every checkpoint ([`CheckpointMeta::env_config`]).
    pub env_config: Option<toml::Table>,
    bufs: StepBuffers,
    actions: Vec<f32>,
    tracker: EpisodeTracker,
    needs_reset: bool,
}

fn rng_to_hex(r: &Rng) -> [String; 4] {
    r.state().map(|w| format!("{w:016x}"))
}

fn rng_from_hex(s: &[String; 4]) -> Result<Rng> {
    let mut w = [0u64; 4];
    for (k, x) in s.iter().enumerate() {
        w[k] = u64::from_str_radix(x, 16).map_err(|e| Error::Config { field: "rng_state", msg: e.to_string() })?;
    }
    Ok(Rng::from_state(w))
}

impl<E: VecEnv> OnPolicyRunner<E> {
    /// A runner with fresh networks.
    pub fn new(env: E, ac_cfg: ActorCriticConfig, ppo_cfg: PpoConfig, cfg: RunnerConfig) -> Result<Self> {
        let ppo = Ppo::new(env.spec(), &ac_cfg, ppo_cfg, cfg.seed)?;
        let bufs = StepBuffers::new(env.spec());
        let tracker = EpisodeTracker::new(env.spec());
        let actions = vec![0.0; env.spec().num_envs * env.spec().act_dim];
        Ok(OnPolicyRunner { env, ppo, ac_cfg, cfg, iteration: 0, total_steps: 0, env_config: None, bufs, actions, tracker, needs_reset: true })
    }

    /// Runs `iterations` more iterations; returns their logs (also appended to
    /// `<log_dir>/metrics.jsonl`) and saves checkpoints as configured.
    pub fn learn(&mut self, iterations: usize) -> Result<Vec<IterationLog>> {
        self.learn_with(iterations, |_| {})
    }

    /// [`OnPolicyRunner::learn`], calling `on_iter` after every iteration (progress output).
    pub fn learn_with(&mut self, iterations: usize, mut on_iter: impl FnMut(&IterationLog)) -> Result<Vec<IterationLog>> {
        let spec = self.env.spec().clone();
        self.env.set_training(true);
        if self.needs_reset {
            self.env.reset(self.cfg.seed.wrapping_add(self.iteration as u64), &mut self.bufs);
            self.needs_reset = false;
        }
        let mut jsonl = MetricsFile::open(self.cfg.log_dir.as_deref())?;
        let bar = if self.cfg.progress && std::io::stderr().is_terminal() {
            ProgressBar::new(iterations as u64)
        } else {
            ProgressBar::with_draw_target(Some(iterations as u64), ProgressDrawTarget::hidden())
        };
        bar.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} it {msg} [{elapsed_precise}<{eta_precise}]").expect("valid template"));
        let mut logs = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            let t0 = Instant::now();
            self.tracker.clear();
            for step in 0..self.ppo.cfg.num_steps_per_env {
                let at = |what, i: Option<usize>, width: usize| i.map(|i| Error::NonFiniteAt { what, iteration: self.iteration + 1, step, env: i / width.max(1) });
                self.ppo.act(&self.bufs.obs, &self.bufs.critic_obs, &mut self.actions);
                let ad = self.env.spec().act_dim;
                if let Some(e) = at("action", self.actions.iter().position(|a| !a.is_finite()), ad) {
                    return Err(e);
                }
                self.env.step(&self.actions, &mut self.bufs);
                if let Some(e) = at("reward", self.bufs.reward.iter().position(|r| !r.is_finite()), 1) {
                    return Err(e);
                }
                let od = self.env.spec().obs_dim;
                if let Some(e) = at("observation", self.bufs.obs.iter().position(|r| !r.is_finite()), od) {
                    return Err(e);
                }
                self.ppo.process_env_step(&self.bufs);
                self.tracker.record(&self.bufs);
            }
            self.ppo.compute_returns(&self.bufs.critic_obs);
            let t1 = Instant::now();
            let stats = self.ppo.update();
            let t2 = Instant::now();
            self.iteration += 1;
            self.total_steps += self.tracker.steps;
            let eps = self.tracker.finished_returns.len();
            let mut terms = serde_json::Map::new();
            for (k, name) in spec.reward_terms.iter().enumerate() {
                terms.insert(format!("reward/{name}"), json_f64(self.tracker.finished_terms[k] / eps as f64));
            }
            for (k, name) in spec.metrics.iter().enumerate() {
                terms.insert(format!("metric/{name}"), json_f64(self.tracker.metric_sums[k] / self.tracker.steps as f64));
            }
            let log = IterationLog {
                iteration: self.iteration,
                total_steps: self.total_steps,
                sps: self.tracker.steps as f64 / (t2 - t0).as_secs_f64(),
                collection_s: (t1 - t0).as_secs_f64(),
                learn_s: (t2 - t1).as_secs_f64(),
                mean_return: self.tracker.mean_return(),
                mean_episode_length: self.tracker.mean_length(),
                episodes: eps,
                ppo: stats,
                reward_terms: terms,
            };
            if let Some(m) = &mut jsonl {
                m.append(&log)?;
            }
            bar.set_message(format!("return {:.2}", log.mean_return));
            bar.inc(1);
            on_iter(&log);
            logs.push(log);
            if self.cfg.save_interval > 0 && self.iteration.is_multiple_of(self.cfg.save_interval) {
                self.save_to_log_dir()?;
            }
        }
        bar.finish_and_clear();
        self.save_to_log_dir()?;
        Ok(logs)
    }

    fn save_to_log_dir(&self) -> Result<()> {
        save_numbered(self.cfg.log_dir.as_deref(), self.iteration, |stem| self.save(stem))
    }

    /// Saves `<stem>.safetensors` (networks, optimiser, env state) and `<stem>.toml` atomically.
    pub fn save(&self, stem: &Path) -> Result<()> {
        let mut t = TensorMap::new();
        self.ppo.to_tensors("ppo.", &mut t);
        self.env.state_tensors("env.", &mut t);
        let meta = CheckpointMeta {
            iteration: self.iteration,
            total_steps: self.total_steps,
            rng_state: rng_to_hex(&self.ppo.rng),
            actor_critic: self.ac_cfg.clone(),
            ppo: self.ppo.cfg.clone(),
            runner: self.cfg.clone(),
            env_config: self.env_config.clone(),
        };
        save_checkpoint(stem, &t, &meta)
    }

    /// Restores a checkpoint written by [`OnPolicyRunner::save`] into this runner (whose
    /// networks must have the same shapes). Environments restart their episodes.
    pub fn load(&mut self, stem: &Path) -> Result<()> {
        let (t, meta): (TensorMap, CheckpointMeta) = load_checkpoint(stem)?;
        if meta.actor_critic != self.ac_cfg {
            return Err(Error::Checkpoint { path: stem.into(), msg: "network config differs from this runner's".into() });
        }
        self.ppo.load_tensors("ppo.", &t).map_err(|e| Error::Checkpoint { path: stem.into(), msg: e.to_string() })?;
        self.env.load_state_tensors("env.", &t).map_err(|e| Error::Checkpoint { path: stem.into(), msg: e.to_string() })?;
        self.ppo.rng = rng_from_hex(&meta.rng_state)?;
        self.iteration = meta.iteration;
        self.total_steps = meta.total_steps;
        self.needs_reset = true;
        Ok(())
    }

    /// Mean return of deterministic (mean-action) episodes over `steps` steps of all
    /// environments, with training-time env behaviour off. Returns NaN if no episode ended.
    pub fn evaluate(&mut self, steps: usize, seed: u64) -> f64 {
        self.env.set_training(false);
        let spec = self.env.spec().clone();
        let mut bufs = StepBuffers::new(&spec);
        let mut tracker = EpisodeTracker::new(&spec);
        let mut inf = PolicyInference::new(&self.ppo.ac, spec.num_envs);
        self.env.reset(seed, &mut bufs);
        for _ in 0..steps {
            let a = inf.act(&self.ppo.ac, &bufs.obs, spec.num_envs).to_vec();
            self.env.step(&a, &mut bufs);
            tracker.record(&bufs);
        }
        self.env.set_training(true);
        self.needs_reset = true;
        tracker.mean_return()
    }
}

fn json_f64(x: f64) -> serde_json::Value {
    serde_json::Number::from_f64(x).map(serde_json::Value::Number).unwrap_or(serde_json::Value::Null)
}
