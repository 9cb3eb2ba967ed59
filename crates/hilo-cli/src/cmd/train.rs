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
    /// gait-transition, versatile-jumping, perceptive-jumping) or the toy pendulum.
    task: String,
    /// Run config file (TOML; `hilo config TASK` prints the defaults) — registered tasks.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one config key, e.g. `--set train.num_envs=512 --set task.core.robot=a1` —
    /// registered tasks; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Continue the run in --out from its newest complete checkpoint, up to the iterations asked
    /// for in total.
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
    if a.task == "perceptive-predictor" {
        return train_predictor(a);
    }
    if a.task == "semantic-skills" {
        return train_semantic(a);
    }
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
    if a.config.is_some() || !a.sets.is_empty() {
        bail!("--config and --set apply to registered tasks; {} has its own flags", a.task);
    }
    if a.iterations.is_some_and(|n| !(1..=1_000_000).contains(&n)) || a.envs.is_some_and(|n| !(1..=65_536).contains(&n)) {
        bail!("--iterations must be in [1, 1000000] and --envs in [1, 65536] (got {} and {})", a.iterations.map_or("unset".into(), |n| n.to_string()), a.envs.map_or("unset".into(), |n| n.to_string()));
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}", a.task.replace('-', "_"))));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    match task {
        Task::Pendulum => {
            let (env, ac, ppo) = hilo_learn::presets::pendulum_ppo(a.envs.unwrap_or(128));
            let cfg = RunnerConfig { seed: a.seed, save_interval: 25, log_dir: Some(out.clone()), progress: true };
            let run_dir = hilo_learn::runner::RunDir::open(&out, a.resume)?;
            let mut runner = OnPolicyRunner::new(env, ac, ppo, cfg)?;
            let total = a.iterations.unwrap_or(100);
            match &run_dir.resume_from {
                Some((stem, _)) => runner.load(stem)?,
                None if a.resume => eprintln!("--resume: no complete checkpoint in {} yet, starting from iteration 0", out.display()),
                None => {}
            }
            // one metrics line per iteration: drop what a killed run wrote past its checkpoint
            run_dir.truncate_metrics()?;
            let before = runner.evaluate(200, 99);
            let t0 = std::time::Instant::now();
            let logs = runner.learn(total.saturating_sub(runner.iteration))?;
            let wall = t0.elapsed().as_secs_f64();
            let after = runner.evaluate(200, 99);
            let steps = logs.last().map_or(runner.total_steps, |l| l.total_steps);
            println!("pendulum PPO: {} iterations ({} this run), {} steps in {:.1} s ({:.0} steps/s)", runner.iteration, logs.len(), steps, wall, steps as f64 / wall.max(1e-9));
            println!("deterministic return (x0.1 reward scale): before {before:.2}, after {after:.2}");
        }
    }
    let pngs = super::plot::plot_dir(&out)?;
    println!("wrote {} and {} plots in {}", out.join("metrics.jsonl").display(), pngs.len(), out.join("plots").display());
    Ok(())
}

/// `hilo train perceptive-predictor --set teacher=DIR [--set KEY=VALUE ...]`: DAgger for the
/// chapter-6 heightmap predictor (keys of `hilo_tasks::perceptive_jump::predictor::PredictorConfig`).
fn train_predictor(a: &TrainArgs) -> Result<()> {
    use hilo_tasks::perceptive_jump::predictor::{train_predictor, PredictorConfig};
    if a.config.is_some() || a.iterations.is_some() || a.envs.is_some() || a.seed != 1 {
        bail!("perceptive-predictor takes --set KEY=VALUE only (teacher, kind = heights|actions, iterations, envs, episode_steps, grad_steps, batch, lr, weight_decay, camera_every, delay_frames, noise, seed)");
    }
    let cfg = PredictorConfig::from_sets(&a.sets)?;
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs/perceptive_predictor"));
    eprintln!("DAgger for the heightmap predictor: teacher {}, {} iterations x ({} envs x {} steps, {} gradient steps of {} trajectories) -> {}", cfg.teacher, cfg.iterations, cfg.envs, cfg.episode_steps, cfg.grad_steps, cfg.batch, out.display());
    // the heights are in m; the IL student's actions are normalised policy outputs
    let unit = if cfg.kind == hilo_tasks::perceptive_jump::predictor::StudentKind::Heights { " m" } else { "" };
    let log = train_predictor(&cfg, &out, a.resume, |r| eprintln!("dagger {:>3}  loss {:.5}{unit}^2  rollout RMSE {:.4}{unit}  travelled {:.2} m  ({:.0} s)", r.iteration, r.loss, r.rollout_rmse, r.travelled, r.seconds))?;
    let last = log.last().context("no DAgger iteration ran")?;
    println!("perceptive-predictor: {} iterations in {:.0} s; last rollout RMSE {:.4}{unit}; wrote {}/predictor_latest.{{safetensors,toml}} and dagger.jsonl", last.iteration, last.seconds, last.rollout_rmse, out.display());
    Ok(())
}

/// `hilo train semantic-skills [--set KEY=VALUE ...] --out DIR`: the chapter-7 pipeline (sweep,
/// pre-training, demonstrations, fine-tuning; keys of `hilo_tasks::semantic::PipelineConfig`).
fn train_semantic(a: &TrainArgs) -> Result<()> {
    if a.config.is_some() || a.iterations.is_some() || a.envs.is_some() || a.seed != 1 || a.resume {
        bail!("semantic-skills takes --set KEY=VALUE and --out only (e.g. --set perception.pretrain_epochs=4 --set demos.minutes=10 --set table=true)");
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("runs/semantic_skills"));
    let r = hilo_tasks::semantic::entry::train(&a.sets, &out, |line| eprintln!("{line}"))?;
    println!(
        "semantic-skills: sweep {:.0} s; learning {:.0} s (render {:.0} + pre-train {:.0} (pixel accuracy {:.3}) + {} demonstration frames {:.0} + fine-tune {:.0}); validation MSE {:.4} (m/s)^2; wrote {}",
        r.sweep_seconds, r.learning_seconds, r.render_seconds, r.pretrain_seconds, r.pretrain_accuracy, r.demo_frames, r.demo_seconds, r.finetune_seconds, r.validation_loss, out.display()
    );
    for c in &r.table {
        println!("table 7.3 {:?}: {:.4} +- {:.4} (m/s)^2 over {} seeds", c.method, c.mean, c.std, c.losses.len());
    }
    Ok(())
}
