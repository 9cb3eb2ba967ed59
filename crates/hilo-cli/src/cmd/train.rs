//! `hilo train TASK`: trains a policy and writes metrics.jsonl, checkpoints and plots.
//!
//! Today the tasks are hilo-learn's toy environments (the robot tasks arrive with hilo-tasks).

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
use std::path::PathBuf;

/// Trainable tasks.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Task {
    /// Pendulum swing-up with PPO (toy task; ~1 min on 2 cores).
    Pendulum,
    /// Energy-efficient gait transitions over convex MPC (thesis ch.3; A1 by default).
    GaitTransition,
}

/// Hidden-layer initialisation of `hilo train gait-transition`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum HiddenInitArg {
    /// N(0, 0.01²) hidden weights, zero biases (the reference code's).
    Reference,
    /// U(±1/√fan_in) hidden weights and biases (PyTorch's default).
    FanIn,
}

/// Algorithm of `hilo train gait-transition`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum AlgoArg {
    /// CMA-ES (thesis).
    Cmaes,
    /// Augmented random search.
    Ars,
    /// PPO.
    Ppo,
}

/// Arguments of `hilo train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Task to train: a registered task (`hilo list`; e.g. velocity-tracking) or pendulum,
    /// gait-transition, cajun.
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
    /// Iterations (PPO updates or ES generations; gait-transition default 40).
    #[arg(long)]
    iterations: Option<usize>,
    /// Parallel environments (default 128; cajun: the preset's).
    #[arg(long)]
    envs: Option<usize>,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (metrics.jsonl, checkpoints, plots; default runs/<task>).
    #[arg(short, long)]
    out: Option<PathBuf>,
    /// gait-transition: training algorithm.
    #[arg(long, value_enum, default_value = "cmaes")]
    algo: AlgoArg,
    /// gait-transition: extended observation (IMU, joint angles, gait phases).
    #[arg(long)]
    extended_obs: bool,
    /// gait-transition: robot (a1, go1).
    #[arg(long, default_value = "a1")]
    robot: String,
    /// gait-transition: ES population (CMA-ES λ, ARS 2 × directions) or PPO environments.
    #[arg(long, default_value_t = 16)]
    popsize: usize,
    /// gait-transition: CMA-ES σ0 / ARS noise (default: 0.004 with the fan-in init, 0.03 with the reference init).
    #[arg(long)]
    sigma: Option<f64>,
    /// gait-transition: start from the reference's zero-output policy instead of the trot prior.
    #[arg(long)]
    no_prior: bool,
    /// gait-transition: ES hidden-layer initialisation: fan-in (U(±1/√fan_in), nonlinear tanh
    /// features of the speed; default for cmaes) or reference (N(0, 0.01²), the FE code's;
    /// default for ars).
    #[arg(long, value_enum)]
    hidden_init: Option<HiddenInitArg>,
    /// gait-transition: scale of the robot's joint damping and dry friction (0 = the reference
    /// simulators' URDF joints, the default; 1 = hilo's model as built, MuJoCo Menagerie values).
    #[arg(long, default_value_t = 0.0)]
    joint_dissipation: f64,
}

/// Runs the training.
pub fn run(a: &TrainArgs) -> Result<()> {
    if let Ok(entry) = hilo_tasks::registry::find(&a.task) {
        if a.iterations.is_some() || a.envs.is_some() {
            bail!("{}: set train.iterations / train.num_envs with --set (see `hilo config {}`)", a.task, a.task);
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
        Task::GaitTransition => return train_gait_transition(a, &out),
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

fn train_gait_transition(a: &TrainArgs, out: &std::path::Path) -> Result<()> {
    use hilo_tasks::gait_transition::train::{train, Algo, TrainConfig};
    use hilo_tasks::gait_transition::GaitTransitionConfig;
    let algo = match a.algo {
        AlgoArg::Cmaes => Algo::Cmaes,
        AlgoArg::Ars => Algo::Ars,
        AlgoArg::Ppo => Algo::Ppo,
    };
    let hidden_init = match a.hidden_init {
        Some(HiddenInitArg::Reference) => hilo_tasks::gait_transition::HiddenInit::Reference,
        Some(HiddenInitArg::FanIn) => hilo_tasks::gait_transition::HiddenInit::FanIn,
        None => algo.default_hidden_init(),
    };
    super::robot(&a.robot)?;
    let out = out.to_path_buf();
    let env = GaitTransitionConfig { robot: a.robot.clone(), extended_obs: a.extended_obs, joint_dissipation: a.joint_dissipation, ..GaitTransitionConfig::default() };
    let cfg = TrainConfig { algo, env, iterations: a.iterations.unwrap_or(40), popsize: a.popsize, sigma0: a.sigma.unwrap_or(hidden_init.default_sigma()), seed: a.seed, trot_prior: !a.no_prior, hidden_init, out: out.clone(), ..TrainConfig::default() };
    let bar = super::progress::bar(cfg.iterations as u64, &format!("gait-transition {}", algo.name()));
    let r = train(&cfg, |l| {
        bar.set_position(l.iteration as u64);
        bar.set_message(format!("gait-transition {} return {:.0}", algo.name(), l.mean_return));
        if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            let ev = l.eval.map(|e| format!(" eval {:.0} (alive {:.0} speed {:.0} energy {:.0}, {} steps{})", e.ret, e.terms[0], e.terms[1], e.terms[2], e.steps, if e.fell { ", fell" } else { "" })).unwrap_or_default();
            eprintln!("iter {:>4} {:>7.1} s  mean {:>8.0} max {:>8.0} falls {:.2}{ev}", l.iteration, l.wall_s, l.mean_return, l.max_return, l.fall_rate);
        }
    })
    .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    println!(
        "gait-transition {}: {} iterations in {:.1} s ({:.1} s/iter); best eval return {:.0} (alive {:.0}, speed {:.0}, energy {:.0}; {} of {} steps{})",
        algo.name(),
        cfg.iterations,
        r.wall_seconds,
        r.wall_seconds / cfg.iterations as f64,
        r.best.ret,
        r.best.terms[0],
        r.best.terms[1],
        r.best.terms[2],
        r.best.steps,
        cfg.env.episode_steps,
        if r.best.fell { ", fell" } else { "" }
    );
    let pngs = super::plot::plot_dir(&out)?;
    println!("wrote {}, {} and {} plots in {}", out.join("metrics.jsonl").display(), out.join("policy.safetensors").display(), pngs.len(), out.join("plots").display());
    Ok(())
}
