//! `hilo train cajun`: PPO for the CAJun centroidal policy (thesis ch.5).

use anyhow::{bail, Result};
use hilo_tasks::cajun::train::{train, Preset, TrainConfig};
use hilo_tasks::cajun::{CajunConfig, Gait, GrfSolver, PolicyKind};
use std::path::Path;

/// Options of `hilo train cajun` (parsed by `train.rs`).
#[derive(Debug, Clone)]
pub struct CajunTrainOptions<'a> {
    /// pronk | bound.
    pub gait: &'a str,
    /// cpu | thesis.
    pub preset: &'a str,
    /// Iterations.
    pub iterations: Option<usize>,
    /// Environments (None: preset).
    pub envs: Option<usize>,
    /// Seed.
    pub seed: u64,
    /// Output folder.
    pub out: &'a Path,
    /// Exact QP in the loop (CAJun-QP ablation).
    pub qp: bool,
    /// Fixed stepping frequency (no-gait ablation), Hz.
    pub fixed_frequency: Option<f64>,
    /// No swing residual (no-swing ablation).
    pub no_swing_residual: bool,
    /// Scale of the joint damping and dry friction ([`CajunConfig::joint_dissipation`]).
    pub joint_dissipation: f64,
    /// End-to-end baseline instead of CAJun.
    pub e2e: bool,
}

/// Runs the training and prints the curve's ends.
pub fn run(o: &CajunTrainOptions) -> Result<()> {
    let Some(gait) = Gait::by_name(o.gait) else { bail!("unknown --gait {:?}: choose pronk or bound", o.gait) };
    let Some(preset) = Preset::by_name(o.preset) else { bail!("unknown --preset {:?}: choose cpu or thesis", o.preset) };
    let mut env = CajunConfig { solver: if o.qp { GrfSolver::Qp } else { GrfSolver::ClosedForm }, fixed_frequency: o.fixed_frequency, no_swing_residual: o.no_swing_residual, joint_dissipation: o.joint_dissipation, ..CajunConfig::for_gait(gait) };
    if o.e2e {
        if o.qp || o.no_swing_residual {
            bail!("--e2e has no leg controller: --qp and --no-swing-residual do not apply");
        }
        // CJ configs/{pronk,bound}_e2e.py: the goal is always 1 m
        env.policy = PolicyKind::EndToEnd;
        env.distance_range = [1.0, 1.0];
    }
    env.validate().map_err(anyhow::Error::msg)?;
    let iterations = o.iterations.unwrap_or(500);
    let cfg = TrainConfig { env, preset, num_envs: o.envs, steps_per_env: None, iterations, seed: o.seed, out: o.out.to_path_buf(), save_interval: 10 };
    let bar = super::progress::bar(iterations as u64, &format!("cajun {}", gait.name()));
    let quiet_bar = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut k = 0;
    let r = train(&cfg, |l| {
        k += 1;
        bar.set_position(k);
        bar.set_message(format!("cajun {} return {:.1}", gait.name(), l.mean_return));
        if quiet_bar {
            eprintln!("iter {:>5} steps {:>10} return {:>8.2} len {:>6.1} sps {:>6.0} (collect {:.2} s, learn {:.2} s)", l.iteration, l.total_steps, l.mean_return, l.mean_episode_length, l.sps, l.collection_s, l.learn_s);
        }
    })
    .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    println!(
        "cajun {} ({:?} preset): {} iterations, {} steps in {:.1} s ({:.0} steps/s; {} steps in total with a resumed run); mean return first {:.2}, last {:.2}",
        gait.name(),
        preset,
        r.iterations,
        r.run_steps,
        r.wall_seconds,
        r.run_steps as f64 / r.wall_seconds.max(1e-9),
        r.total_steps,
        r.first_return,
        r.last_return
    );
    let pngs = super::plot::plot_dir(o.out)?;
    println!("wrote {}, checkpoints model_*.safetensors and {} plots in {}", o.out.join("metrics.jsonl").display(), pngs.len(), o.out.join("plots").display());
    Ok(())
}
