//! `hilo train TASK`: trains a policy and writes metrics.jsonl, checkpoints and plots.
//!
//! Registered tasks go through the generic path ([`super::task::train`]); the pendulum is
//! hilo-learn's toy environment.

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
use std::path::PathBuf;

/// Trainable tasks outside the registry.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Task {
    /// Pendulum swing-up with PPO (toy task; ~1 min on 2 cores).
    Pendulum,
}

/// Arguments of `hilo train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Task to train: a registered task (`hilo list`: velocity-tracking, cajun,
    /// gait-transition) or the toy pendulum.
    task: String,
    /// Run config file (TOML; `hilo config TASK` prints the defaults) — registered tasks.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one config key, e.g. `--set train.num_envs=512 --set task.core.robot=a1` —
    /// registered tasks; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Continue the run in --out from its model_latest checkpoint — registered tasks.
    #[arg(long)]
    resume: bool,
    /// Pendulum: PPO iterations (registered tasks: `--set train.iterations=N`).
    #[arg(long)]
    iterations: Option<usize>,
    /// Pendulum: parallel environments (registered tasks: `--set train.num_envs=N`).
    #[arg(long)]
    envs: Option<usize>,
    /// Pendulum: random seed (registered tasks: `--set train.seed=N`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (metrics.jsonl, checkpoints, plots; default runs/<task>).
    #[arg(short, long)]
    out: Option<PathBuf>,
}

/// Runs the training.
pub fn run(a: &TrainArgs) -> Result<()> {
    if let Ok(entry) = hilo_tasks::registry::find(&a.task) {
        if a.iterations.is_some() || a.envs.is_some() || a.seed != 1 {
            bail!("{}: set train.iterations / train.num_envs / train.seed with --set (see `hilo config {}`)", a.task, a.task);
        }
        return super::task::train(entry, a.config.as_deref(), &a.sets, a.out.as_deref(), a.resume);
    }
    let task = Task::from_str(&a.task, true).map_err(|_| {
        let mut names: Vec<String> = hilo_tasks::registry::tasks().iter().map(|t| t.name().to_string()).collect();
        names.extend(Task::value_variants().iter().filter_map(|t| t.to_possible_value()).map(|v| v.get_name().to_string()));
        anyhow::anyhow!("unknown task `{}` (choose one of: {})", a.task, names.join(", "))
    })?;
    if a.config.is_some() || !a.sets.is_empty() || a.resume {
        bail!("--config, --set and --resume apply to registered tasks; {} has its own flags", a.task);
    }
    if a.iterations == Some(0) || a.envs == Some(0) {
        bail!("--iterations and --envs must be positive (got {} and {})", a.iterations.unwrap_or(0), a.envs.unwrap_or(0));
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}", a.task.replace('-', "_"))));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    match task {
        Task::Pendulum => {
            let (env, ac, ppo) = hilo_learn::presets::pendulum_ppo(a.envs.unwrap_or(128));
            let cfg = RunnerConfig { seed: a.seed, save_interval: 25, log_dir: Some(out.clone()), progress: true };
            let mut runner = OnPolicyRunner::new(env, ac, ppo, cfg)?;
            let before = runner.evaluate(200, 99);
            let t0 = std::time::Instant::now();
            let logs = runner.learn(a.iterations.unwrap_or(100))?;
            let wall = t0.elapsed().as_secs_f64();
            let after = runner.evaluate(200, 99);
            let last = logs.last().context("no iteration ran")?;
            println!("pendulum PPO: {} iterations, {} steps in {:.1} s ({:.0} steps/s)", a.iterations.unwrap_or(100), last.total_steps, wall, last.total_steps as f64 / wall);
            println!("deterministic return (x0.1 reward scale): before {before:.2}, after {after:.2}");
        }
    }
    let pngs = super::plot::plot_dir(&out)?;
    println!("wrote {} and {} plots in {}", out.join("metrics.jsonl").display(), pngs.len(), out.join("plots").display());
    Ok(())
}
