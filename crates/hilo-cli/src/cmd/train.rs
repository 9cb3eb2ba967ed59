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
    /// CAJun continuous jumping, pronk or bound (thesis ch.5; PPO).
    Cajun,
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
    /// Task to train.
    task: Task,
    /// Iterations (PPO updates or ES generations; gait-transition default 40).
    #[arg(long)]
    iterations: Option<usize>,
    /// Parallel environments (default 128; cajun: the preset's).
    #[arg(long)]
    envs: Option<usize>,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (metrics.jsonl, checkpoints, plots).
    #[arg(short, long, default_value = "runs/pendulum")]
    out: PathBuf,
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
    /// cajun: gait (pronk, bound).
    #[arg(long, default_value = "pronk")]
    gait: String,
    /// cajun: preset (cpu, thesis).
    #[arg(long, default_value = "cpu")]
    preset: String,
    /// cajun: exact GRF QP in the loop (CAJun-QP ablation).
    #[arg(long)]
    qp: bool,
    /// cajun: fixed stepping frequency in Hz (no-gait ablation; thesis 1.66).
    #[arg(long)]
    fixed_frequency: Option<f64>,
    /// cajun: no swing residual (no-swing ablation).
    #[arg(long)]
    no_swing_residual: bool,
    /// cajun: the end-to-end baseline (policy outputs stepping frequency and mirrored joint
    /// targets; goal fixed at 1 m; rewards + alive and energy) instead of CAJun.
    #[arg(long)]
    e2e: bool,
    /// cajun, gait-transition: scale of the robot's joint damping and dry friction (0 = the
    /// reference simulators' URDF joints, the default; 1 = hilo's model as built, MuJoCo
    /// Menagerie values).
    #[arg(long, default_value_t = 0.0)]
    joint_dissipation: f64,
}

/// Runs the training.
pub fn run(a: &TrainArgs) -> Result<()> {
    if a.iterations == Some(0) || a.envs == Some(0) {
        bail!("--iterations and --envs must be positive (got {} and {})", a.iterations.unwrap_or(0), a.envs.unwrap_or(0));
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    match a.task {
        Task::GaitTransition => return train_gait_transition(a),
        Task::Cajun => {
            let out = if a.out.as_path() == std::path::Path::new("runs/pendulum") { PathBuf::from(format!("runs/cajun_{}", a.gait)) } else { a.out.clone() };
            let o = super::train_cajun::CajunTrainOptions { gait: &a.gait, preset: &a.preset, iterations: a.iterations, envs: a.envs, seed: a.seed, out: &out, qp: a.qp, fixed_frequency: a.fixed_frequency, no_swing_residual: a.no_swing_residual, joint_dissipation: a.joint_dissipation, e2e: a.e2e };
            return super::train_cajun::run(&o);
        }
        Task::Pendulum => {
            let (env, ac, ppo) = hilo_learn::presets::pendulum_ppo(a.envs.unwrap_or(128));
            let cfg = RunnerConfig { seed: a.seed, save_interval: 25, log_dir: Some(a.out.clone()), progress: true };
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
    let pngs = super::plot::plot_dir(&a.out)?;
    println!("wrote {} and {} plots in {}", a.out.join("metrics.jsonl").display(), pngs.len(), a.out.join("plots").display());
    Ok(())
}

fn train_gait_transition(a: &TrainArgs) -> Result<()> {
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
    let out = if a.out.as_path() == std::path::Path::new("runs/pendulum") { PathBuf::from("runs/gait_transition") } else { a.out.clone() };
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
