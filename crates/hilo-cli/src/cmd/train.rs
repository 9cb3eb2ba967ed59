//! `hilo train TASK`: trains a policy and writes metrics.jsonl, checkpoints and plots.
//!
//! Today the tasks are hilo-learn's toy environments (the robot tasks arrive with hilo-tasks).

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use hilo_learn::env::{BatchEnv, Pendulum};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
use hilo_learn::wrappers::{RescaleAction, ScaleReward};
use std::path::PathBuf;

/// Trainable tasks.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Task {
    /// Pendulum swing-up with PPO (toy task; ~1 min on 2 cores).
    Pendulum,
}

/// Arguments of `hilo train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Task to train.
    task: Task,
    /// PPO iterations.
    #[arg(long, default_value_t = 100)]
    iterations: usize,
    /// Parallel environments.
    #[arg(long, default_value_t = 128)]
    envs: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (metrics.jsonl, checkpoints, plots).
    #[arg(short, long, default_value = "runs/pendulum")]
    out: PathBuf,
}

/// Runs the training.
pub fn run(a: &TrainArgs) -> Result<()> {
    if a.iterations == 0 || a.envs == 0 {
        bail!("--iterations and --envs must be positive (got {} and {})", a.iterations, a.envs);
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    match a.task {
        Task::Pendulum => {
            let env = BatchEnv::new(a.envs, 200, |_| Pendulum::new());
            let env = ScaleReward::new(RescaleAction::new(env, vec![-2.0], vec![2.0]), 0.1);
            let ac = ActorCriticConfig { actor_hidden: vec![64, 64], critic_hidden: vec![64, 64], activation: Activation::Elu, init_noise_std: 1.0, actor_output_scale: 0.1 };
            let ppo = PpoConfig { num_steps_per_env: 16, gamma: 0.95, entropy_coef: 0.0, ..PpoConfig::default() };
            let cfg = RunnerConfig { seed: a.seed, save_interval: 25, log_dir: Some(a.out.clone()), progress: true };
            let mut runner = OnPolicyRunner::new(env, ac, ppo, cfg)?;
            let before = runner.evaluate(200, 99);
            let t0 = std::time::Instant::now();
            let logs = runner.learn(a.iterations)?;
            let wall = t0.elapsed().as_secs_f64();
            let after = runner.evaluate(200, 99);
            let last = logs.last().context("no iteration ran")?;
            println!("pendulum PPO: {} iterations, {} steps in {:.1} s ({:.0} steps/s)", a.iterations, last.total_steps, wall, last.total_steps as f64 / wall);
            println!("deterministic return (x0.1 reward scale): before {before:.2}, after {after:.2}");
        }
    }
    let pngs = super::plot::plot_dir(&a.out)?;
    println!("wrote {} and {} plots in {}", a.out.join("metrics.jsonl").display(), pngs.len(), a.out.join("plots").display());
    Ok(())
}
