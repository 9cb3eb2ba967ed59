//! The off-policy training loop for [`Sac`]: random warm-up, one vector step, store, updates;
//! JSONL metrics, checkpoints and resume on the same run-folder conventions as
//! [`OnPolicyRunner`](crate::runner::OnPolicyRunner).

use super::{Sac, SacConfig, SacStats};
use crate::checkpoint::{load_checkpoint, save_checkpoint, TensorMap};
use crate::env::{StepBuffers, VecEnv};
use crate::error::{Error, Result};
use crate::rng::Rng;
use crate::runner::{save_numbered, EpisodeTracker, MetricsFile, RunnerConfig};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Reads the policy observation that ended environment `i`'s last episode from the env (valid
/// right after the step that ended it), e.g. `|e: &TaskVecEnv<T>, i| e.slots()[i].final_obs()`.
pub type FinalObsHook<E> = for<'a> fn(&'a E, usize) -> &'a [f32];

/// Everything an SAC checkpoint's TOML records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SacCheckpointMeta {
    /// Iterations completed.
    pub iteration: usize,
    /// Environment transitions taken (summed over environments).
    pub total_steps: u64,
    /// Sampling RNG state (hex words).
    pub rng_state: [String; 4],
    /// SAC config (networks included).
    pub sac: SacConfig,
    /// Runner config.
    pub runner: RunnerConfig,
    /// The environment's own config, opaque to hilo-learn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_config: Option<toml::Table>,
}

/// One iteration's metrics (one JSONL line; `reward/<term>` and `metric/<name>` flattened in).
#[derive(Debug, Clone, Serialize)]
pub struct SacIterationLog {
    /// Iteration index (1-based after it completes).
    pub iteration: usize,
    /// Environment transitions so far.
    pub total_steps: u64,
    /// Transitions per second over the iteration (collection + learning).
    pub sps: f64,
    /// Seconds spent stepping the environment and acting.
    pub collection_s: f64,
    /// Seconds spent in gradient steps.
    pub learn_s: f64,
    /// Mean return of episodes finished this iteration (NaN if none).
    pub mean_return: f64,
    /// Mean length of episodes finished this iteration (NaN if none).
    pub mean_episode_length: f64,
    /// Episodes finished this iteration.
    pub episodes: usize,
    /// Gradient steps this iteration.
    pub updates: u64,
    /// Means of the iteration's gradient steps (zeros when there were none).
    #[serde(flatten)]
    pub sac: SacStats,
    /// Mean per-episode sum of each reward term, keyed `reward/<term>`.
    #[serde(flatten)]
    pub reward_terms: serde_json::Map<String, serde_json::Value>,
}

/// SAC on a [`VecEnv`] whose actions live in [−1, 1]. It draws no progress bar
/// (`RunnerConfig::progress` is not used); `learn_with`'s callback can report progress.
#[derive(Debug)]
pub struct SacRunner<E> {
    /// The environment.
    pub env: E,
    /// The algorithm.
    pub sac: Sac,
    /// Runner config (seed, checkpoints, log folder).
    pub cfg: RunnerConfig,
    /// Iterations completed.
    pub iteration: usize,
    /// Environment transitions taken.
    pub total_steps: u64,
    /// Environment config recorded in every checkpoint.
    pub env_config: Option<toml::Table>,
    bufs: StepBuffers,
    obs: Vec<f32>,
    critic_obs: Vec<f32>,
    actions: Vec<f32>,
    final_obs: Vec<f32>,
    hook: Option<FinalObsHook<E>>,
    tracker: EpisodeTracker,
    needs_reset: bool,
}

impl<E: VecEnv> SacRunner<E> {
    /// A runner with fresh networks seeded by `cfg.seed`.
    ///
    /// # Errors
    /// [`Error::Config`] for an invalid `sac` config.
    pub fn new(env: E, sac: SacConfig, cfg: RunnerConfig) -> Result<Self> {
        let spec = env.spec().clone();
        let sac = Sac::new(&spec, sac, cfg.seed)?;
        let (n, od, cd, ad) = (spec.num_envs, spec.obs_dim, spec.critic_obs_dim, spec.act_dim);
        Ok(SacRunner {
            env,
            sac,
            cfg,
            iteration: 0,
            total_steps: 0,
            env_config: None,
            bufs: StepBuffers::new(&spec),
            obs: vec![0.0; n * od],
            critic_obs: vec![0.0; n * cd],
            actions: vec![0.0; n * ad],
            final_obs: vec![0.0; n * od],
            hook: None,
            tracker: EpisodeTracker::new(&spec),
            needs_reset: true,
        })
    }

    /// Takes the final policy observation of ended episodes from `hook` (overrides
    /// [`SacConfig::final_obs`](super::SacConfig::final_obs)).
    pub fn with_final_obs(mut self, hook: FinalObsHook<E>) -> Self {
        self.hook = Some(hook);
        self
    }

    /// Runs `iterations` more iterations of `steps_per_iteration` vector steps; returns their
    /// logs (also appended to `<log_dir>/metrics.jsonl`) and saves checkpoints as configured.
    ///
    /// # Errors
    /// [`Error::NonFiniteAt`] on a non-finite action, reward or observation; I/O errors of the
    /// log folder; [`Error::Config`] if time-outs cannot be bootstrapped as configured.
    pub fn learn(&mut self, iterations: usize) -> Result<Vec<SacIterationLog>> {
        self.learn_with(iterations, |_| {})
    }

    /// [`SacRunner::learn`], calling `on_iter` after every iteration.
    pub fn learn_with(&mut self, iterations: usize, mut on_iter: impl FnMut(&SacIterationLog)) -> Result<Vec<SacIterationLog>> {
        let spec = self.env.spec().clone();
        let (n, od, cd, ad) = (spec.num_envs, spec.obs_dim, spec.critic_obs_dim, spec.act_dim);
        if self.hook.is_none() && self.sac.cfg.final_obs == super::FinalObs::CriticObs && od != cd {
            return Err(Error::Config {
                field: "final_obs",
                msg: format!("critic_obs needs obs_dim == critic_obs_dim (got {od} and {cd}): give the runner a final-observation hook or use drop"),
            });
        }
        self.env.set_training(true);
        if self.needs_reset {
            self.env.reset(self.cfg.seed.wrapping_add(self.iteration as u64), &mut self.bufs);
            self.needs_reset = false;
        }
        let mut jsonl = MetricsFile::open(self.cfg.log_dir.as_deref())?;
        let mut logs = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            let t0 = Instant::now();
            let mut learn_s = 0.0;
            let mut stats = SacStats::default();
            let mut updates = 0u64;
            self.tracker.clear();
            for step in 0..self.sac.cfg.steps_per_iteration {
                let at = |what, i: Option<usize>, width: usize| i.map(|i| Error::NonFiniteAt { what, iteration: self.iteration + 1, step, env: i / width.max(1) });
                self.obs.copy_from_slice(&self.bufs.obs);
                self.critic_obs.copy_from_slice(&self.bufs.critic_obs);
                if self.total_steps < self.sac.cfg.warmup_steps as u64 {
                    self.sac.random_actions(&mut self.actions);
                } else {
                    self.sac.act(&self.obs, &mut self.actions);
                }
                if let Some(e) = at("action", self.actions.iter().position(|a| !a.is_finite()), ad) {
                    return Err(e);
                }
                self.env.step(&self.actions, &mut self.bufs);
                if let Some(e) = at("reward", self.bufs.reward.iter().position(|r| !r.is_finite()), 1) {
                    return Err(e);
                }
                if let Some(e) = at("observation", self.bufs.obs.iter().position(|r| !r.is_finite()), od) {
                    return Err(e);
                }
                let final_obs = match self.hook {
                    Some(hook) => {
                        for i in (0..n).filter(|&i| self.bufs.done(i)) {
                            self.final_obs[i * od..(i + 1) * od].copy_from_slice(hook(&self.env, i));
                        }
                        Some(&self.final_obs[..])
                    }
                    None => None,
                };
                self.sac.store_step(&self.obs, &self.critic_obs, &self.actions, &self.bufs, final_obs)?;
                self.tracker.record(&self.bufs);
                self.total_steps += n as u64;
                let ready = self.total_steps >= self.sac.cfg.warmup_steps as u64 && self.sac.replay.len() >= self.sac.cfg.batch_size;
                if ready && self.sac.cfg.updates_per_step > 0 {
                    let tl = Instant::now();
                    let k = self.sac.cfg.updates_per_step;
                    let mut s = self.sac.update_n(k);
                    s.scale(k as f32);
                    stats.add(&s);
                    updates += k as u64;
                    learn_s += tl.elapsed().as_secs_f64();
                }
            }
            if updates > 0 {
                stats.scale(1.0 / updates as f32);
            }
            let total_s = t0.elapsed().as_secs_f64();
            self.iteration += 1;
            let eps = self.tracker.finished_returns.len();
            let mut terms = serde_json::Map::new();
            for (k, name) in spec.reward_terms.iter().enumerate() {
                terms.insert(format!("reward/{name}"), json_f64(self.tracker.finished_terms[k] / eps as f64));
            }
            for (k, name) in spec.metrics.iter().enumerate() {
                terms.insert(format!("metric/{name}"), json_f64(self.tracker.metric_sums[k] / self.tracker.steps as f64));
            }
            let log = SacIterationLog {
                iteration: self.iteration,
                total_steps: self.total_steps,
                sps: self.tracker.steps as f64 / total_s,
                collection_s: total_s - learn_s,
                learn_s,
                mean_return: self.tracker.mean_return(),
                mean_episode_length: self.tracker.mean_length(),
                episodes: eps,
                updates,
                sac: stats,
                reward_terms: terms,
            };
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

    /// Saves `<stem>.safetensors` (networks, targets, log α, optimisers, env state) and
    /// `<stem>.toml` atomically. The replay buffer is not saved.
    pub fn save(&self, stem: &Path) -> Result<()> {
        let mut t = TensorMap::new();
        self.sac.to_tensors("sac.", &mut t);
        self.env.state_tensors("env.", &mut t);
        let meta = SacCheckpointMeta {
            iteration: self.iteration,
            total_steps: self.total_steps,
            rng_state: self.sac.rng.state().map(|w| format!("{w:016x}")),
            sac: self.sac.cfg.clone(),
            runner: self.cfg.clone(),
            env_config: self.env_config.clone(),
        };
        save_checkpoint(stem, &t, &meta)
    }

    /// Restores a checkpoint written by [`SacRunner::save`] into this runner (same network
    /// shapes). Environments restart their episodes; the replay buffer starts empty and
    /// updates resume once it holds a batch (no second random warm-up).
    pub fn load(&mut self, stem: &Path) -> Result<()> {
        let (t, meta): (TensorMap, SacCheckpointMeta) = load_checkpoint(stem)?;
        let c = &self.sac.cfg;
        if (&meta.sac.actor_hidden, &meta.sac.critic_hidden, meta.sac.activation) != (&c.actor_hidden, &c.critic_hidden, c.activation) {
            return Err(Error::Checkpoint { path: stem.into(), msg: "network config differs from this runner's".into() });
        }
        self.sac.load_tensors("sac.", &t).map_err(|e| Error::Checkpoint { path: stem.into(), msg: e.to_string() })?;
        self.env.load_state_tensors("env.", &t).map_err(|e| Error::Checkpoint { path: stem.into(), msg: e.to_string() })?;
        let mut w = [0u64; 4];
        for (k, x) in meta.rng_state.iter().enumerate() {
            w[k] = u64::from_str_radix(x, 16).map_err(|e| Error::Config { field: "rng_state", msg: e.to_string() })?;
        }
        self.sac.rng = Rng::from_state(w);
        self.sac.replay.clear();
        self.iteration = meta.iteration;
        self.total_steps = meta.total_steps;
        self.needs_reset = true;
        Ok(())
    }

    /// Mean return of deterministic (`tanh μ`) episodes over `steps` steps of all environments,
    /// with training-time env behaviour off. NaN if no episode ended.
    pub fn evaluate(&mut self, steps: usize, seed: u64) -> f64 {
        self.env.set_training(false);
        let spec = self.env.spec().clone();
        let mut bufs = StepBuffers::new(&spec);
        let mut tracker = EpisodeTracker::new(&spec);
        let mut actions = vec![0.0; spec.num_envs * spec.act_dim];
        self.env.reset(seed, &mut bufs);
        for _ in 0..steps {
            self.sac.act_deterministic(&bufs.obs, &mut actions);
            self.env.step(&actions, &mut bufs);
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
