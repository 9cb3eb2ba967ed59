//! `hilo eval TASK`: evaluates a trained policy with the task's metrics.

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use hilo_tasks::gait_transition::eval::{evaluate, write_plots, EvalConfig};
use std::path::PathBuf;

/// Evaluable tasks.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum EvalTask {
    /// Gait transitions (thesis ch.3): learned policy vs the hand-tuned gaits of Table 3.1.
    GaitTransition,
    /// CAJun jumping (thesis ch.5): 6 x 1 m distance, alternating command, gap and payload sweeps.
    Cajun,
}

/// Arguments of `hilo eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Task.
    task: EvalTask,
    /// Checkpoint folder (with policy.safetensors and policy.toml).
    #[arg(long, default_value = "checkpoints/gait_transition")]
    checkpoint: PathBuf,
    /// Write the algorithm table (thesis Table 3.2) of these checkpoint folders to --table-out
    /// instead (learned policies only).
    #[arg(long, num_args = 1..)]
    table: Vec<PathBuf>,
    /// Markdown file of the algorithm table.
    #[arg(long, default_value = "docs/gait_transition_table.md")]
    table_out: PathBuf,
    /// Folder for cot_vs_speed.png and gait_diagram.png (default: the checkpoint folder's eval/).
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Measured seconds per speed bin.
    #[arg(long, default_value_t = 4.0)]
    measure_seconds: f64,
    /// Print the full report as JSON.
    #[arg(long)]
    json: bool,
    /// cajun: GRF solver in the loop (default: the one the policy was trained with).
    #[arg(long, value_enum)]
    grf: Option<GrfArg>,
    /// cajun: override the run's joint damping/friction scale (e.g. 1 = hilo's Go1 as built,
    /// to test a policy trained with the reference's undamped joints).
    #[arg(long)]
    joint_dissipation: Option<f64>,
}

/// GRF solver choice of `hilo eval cajun --grf`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum GrfArg {
    /// Exact QP with the friction pyramid.
    Qp,
    /// CAJun clipped least squares.
    ClosedForm,
}

/// Runs the evaluation.
pub fn run(a: &EvalArgs) -> Result<()> {
    if let EvalTask::Cajun = a.task {
        let dir = if a.checkpoint.as_path() == std::path::Path::new("checkpoints/gait_transition") { PathBuf::from("checkpoints/cajun/pronk") } else { a.checkpoint.clone() };
        let grf = a.grf.map(|g| match g {
            GrfArg::Qp => hilo_tasks::cajun::GrfSolver::Qp,
            GrfArg::ClosedForm => hilo_tasks::cajun::GrfSolver::ClosedForm,
        });
        return super::eval_cajun::run(&dir, a.plots.as_deref(), grf, a.joint_dissipation, a.json);
    }
    if !(a.measure_seconds > 0.0 && a.measure_seconds <= 60.0) {
        bail!("--measure-seconds {} is outside (0, 60]", a.measure_seconds);
    }
    let ecfg = EvalConfig { measure_seconds: a.measure_seconds, ..EvalConfig::default() };
    if !a.table.is_empty() {
        let rows = hilo_tasks::gait_transition::eval::algorithm_table(&a.table, &ecfg).map_err(anyhow::Error::msg)?;
        let md = hilo_tasks::gait_transition::eval::table_markdown(&rows);
        let text = format!("# Gait-transition algorithm table (thesis Table 3.2)\n\nWritten by `hilo eval gait-transition --table {}`; CoT and s² are means ± std over the speed bins 0.3 … 2.5 m/s (A1, hilo-sim).\n\n{md}", a.table.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" "));
        std::fs::write(&a.table_out, &text).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", a.table_out.display()))?;
        if a.json {
            println!("{}", serde_json::to_string_pretty(&rows)?);
        } else {
            print!("{md}");
        }
        eprintln!("wrote {}", a.table_out.display());
        return Ok(());
    }
    let bar = super::progress::bar(1, "evaluating");
    let r = evaluate(&a.checkpoint, &ecfg, |d, n| {
        bar.set_length(n as u64);
        bar.set_position(d as u64);
    })
    .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    let dir = a.plots.clone().unwrap_or_else(|| std::env::temp_dir().join("hilo-eval-gait-transition"));
    let pngs = write_plots(&r, &dir).map_err(anyhow::Error::msg)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!("{} policy ({}), {} bins, {:.1} s", r.algo, r.robot, r.bins.len(), r.wall_seconds);
        println!("{:>5} | {:>7} {:>7} {:>6} {:>9} {:>5} | {:>7} {:<10} | {}", "v", "CoT", "s^2", "|dv|", "pattern", "fell", "bestCoT", "best gait", "hand CoT (f Hz): walk slow-trot rapid-trot fly-trot");
        for b in &r.bins {
            let l = &b.learned;
            let hand: Vec<String> = b.hand.iter().map(|h| if h.run.fell { "fell".into() } else { format!("{:.2}({})", h.run.cot, h.frequency_hz) }).collect();
            println!("{:>5.1} | {:>7.3} {:>7.4} {:>6.3} {:>9} {:>5} | {:>7.3} {:<10} | {}", b.speed, l.cot, l.speed_error, l.speed_abs_error, l.pattern.name(), l.fell, b.best_hand_cot, b.best_hand_gait, hand.join(" "));
        }
        println!("learned CoT <= best hand-tuned in {:.0} % of bins; falls in {} bins; mean CoT {:.3}, mean s^2 {:.4}", 100.0 * r.fraction_at_most_best, r.learned_falls, r.learned_mean_cot, r.learned_mean_speed_error);
        let sw: Vec<String> = r.ramp.switches.iter().map(|s| format!("{} -> {} at {:.2} m/s", s.from.name(), s.to.name(), s.speed)).collect();
        println!("ramp: return {:.0} ({} steps{}), switches: {}", r.ramp.ret, r.ramp.steps, if r.ramp.fell { ", FELL" } else { "" }, if sw.is_empty() { "none".into() } else { sw.join(", ") });
    }
    eprintln!("wrote {}", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    Ok(())
}
