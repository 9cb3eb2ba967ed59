//! PPO training of the CAJun centroidal policy: the thesis preset (Table 5.1) and a CPU preset
//! sized by measurement on the 2-core machine (`docs/cajun.md`).

use crate::error::TaskError;
use super::{CajunConfig, CajunVecEnv};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;
use hilo_learn::runner::{IterationLog, OnPolicyRunner, RunnerConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the file next to the checkpoints that records the environment and preset.
pub const RUN_FILE: &str = "cajun.toml";

/// Training preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Sized for a 2-core CPU (see `docs/cajun.md`).
    Cpu,
    /// Thesis Table 5.1: [512, 256, 128] ELU, 4096 envs × 24 steps, 5 epochs × 4 minibatches.
    Thesis,
}

impl Preset {
    /// By CLI name.
    pub fn by_name(s: &str) -> Option<Preset> {
        match s {
            "cpu" => Some(Preset::Cpu),
            "thesis" => Some(Preset::Thesis),
            _ => None,
        }
    }

    /// (networks, PPO, environments).
    pub fn configs(self) -> (ActorCriticConfig, PpoConfig, usize) {
        match self {
            Preset::Thesis => {
                let ac = ActorCriticConfig { actor_hidden: vec![512, 256, 128], critic_hidden: vec![512, 256, 128], activation: Activation::Elu, init_noise_std: 0.5, actor_output_scale: 1.0 };
                (ac, PpoConfig::default(), 4096)
            }
            Preset::Cpu => {
                // Measured (docs/cajun.md, examples/cajun_bench.rs, 2 threads): the env runs at
                // ≈ 38k policy steps/s; with [512, 256, 128] the update takes 1.6× the collection
                // (13k steps/s overall), with [256, 128, 64] 0.7× (22k steps/s). 1024 envs × 24
                // steps = 24 576 steps per update (a quarter of the thesis batch), 4 minibatches.
                let ac = ActorCriticConfig { actor_hidden: vec![256, 128, 64], critic_hidden: vec![256, 128, 64], activation: Activation::Elu, init_noise_std: 0.5, actor_output_scale: 0.1 };
                (ac, PpoConfig { num_steps_per_env: 24, ..PpoConfig::default() }, 1024)
            }
        }
    }
}

/// What a run records in [`RUN_FILE`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// Preset.
    pub preset: Preset,
    /// Environments.
    pub num_envs: usize,
    /// Environment settings.
    pub env: CajunConfig,
}

/// One training run.
#[derive(Debug, Clone)]
pub struct TrainConfig {
    /// Environment settings.
    pub env: CajunConfig,
    /// Preset.
    pub preset: Preset,
    /// Environments (None: the preset's).
    pub num_envs: Option<usize>,
    /// Steps per environment per update (None: the preset's).
    pub steps_per_env: Option<usize>,
    /// PPO iterations.
    pub iterations: usize,
    /// Seed.
    pub seed: u64,
    /// Output folder.
    pub out: PathBuf,
    /// Checkpoint interval (iterations).
    pub save_interval: usize,
}

/// Result of [`train`].
#[derive(Debug, Clone, Serialize)]
pub struct TrainReport {
    /// Iterations run.
    pub iterations: usize,
    /// Environment (policy) steps.
    pub total_steps: u64,
    /// Environment steps of this call (less than `total_steps` after a resume).
    pub run_steps: u64,
    /// Wall clock, s.
    pub wall_seconds: f64,
    /// Mean return of the first and last iteration with finished episodes.
    pub first_return: f64,
    /// See `first_return`.
    pub last_return: f64,
}

/// Writes [`RUN_FILE`] into `dir`.
pub fn write_run_info(dir: &Path, info: &RunInfo) -> Result<(), TaskError> {
    let text = toml::to_string(info).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    std::fs::write(dir.join(RUN_FILE), text).map_err(|e| format!("cannot write {}: {e}", dir.join(RUN_FILE).display()).into())
}

/// Reads [`RUN_FILE`] from `dir`.
pub fn read_run_info(dir: &Path) -> Result<RunInfo, TaskError> {
    let p = dir.join(RUN_FILE);
    let text = std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e} (is this a `hilo train cajun` folder?)", p.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()).into())
}

/// Trains; `on_iter` sees every iteration's log. Resumes from `<out>/model_latest` if present.
pub fn train(cfg: &TrainConfig, mut on_iter: impl FnMut(&IterationLog)) -> Result<TrainReport, TaskError> {
    let (ac, mut ppo, envs) = cfg.preset.configs();
    let num_envs = cfg.num_envs.unwrap_or(envs);
    if let Some(s) = cfg.steps_per_env {
        ppo.num_steps_per_env = s;
    }
    if cfg.iterations == 0 || num_envs == 0 || ppo.num_steps_per_env == 0 {
        return Err("iterations, envs and steps per env must be positive".into());
    }
    let env = CajunVecEnv::new(&cfg.env, num_envs)?;
    write_run_info(&cfg.out, &RunInfo { preset: cfg.preset, num_envs, env: cfg.env.clone() })?;
    let rc = RunnerConfig { seed: cfg.seed, save_interval: cfg.save_interval, log_dir: Some(cfg.out.clone()), progress: true };
    let mut runner = OnPolicyRunner::new(env, ac, ppo, rc).map_err(|e| e.to_string())?;
    let latest = cfg.out.join("model_latest");
    if latest.with_extension("safetensors").exists() {
        runner.load(&latest).map_err(|e| e.to_string())?;
    }
    let t0 = std::time::Instant::now();
    let steps0 = runner.total_steps;
    let mut first = f64::NAN;
    let mut last = f64::NAN;
    let chunk = cfg.save_interval.max(1);
    let mut done = 0;
    while done < cfg.iterations {
        let n = chunk.min(cfg.iterations - done);
        done += n;
        let logs = runner.learn(n).map_err(|e| e.to_string())?;
        for l in &logs {
            if l.mean_return.is_finite() {
                if first.is_nan() {
                    first = l.mean_return;
                }
                last = l.mean_return;
            }
            on_iter(l);
        }
    }
    Ok(TrainReport { iterations: cfg.iterations, total_steps: runner.total_steps, run_steps: runner.total_steps - steps0, wall_seconds: t0.elapsed().as_secs_f64(), first_return: first, last_return: last })
}
