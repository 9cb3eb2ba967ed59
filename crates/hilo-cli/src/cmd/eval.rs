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
}

/// Arguments of `hilo eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Task: a registered task (`hilo list`; e.g. velocity-tracking), gait-transition or cajun.
    task: String,
    /// Checkpoint folder or stem (default: the task's pretrained checkpoint).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Registered tasks: a task-specific option, e.g. `--set episodes=32 --set command=[1.0,0,0]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Registered tasks: simulated seconds per episode (task default when omitted).
    #[arg(long)]
    seconds: Option<f64>,
    /// Registered tasks: seed of the evaluation.
    #[arg(long, default_value_t = 1000)]
    seed: u64,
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
}

/// Runs the evaluation.
pub fn run(a: &EvalArgs) -> Result<()> {
    if let Ok(entry) = hilo_tasks::registry::find(&a.task) {
        let o = hilo_tasks::registry::RunOptions { seconds: a.seconds, seed: a.seed, sets: a.sets.clone() };
        return super::task::eval(entry, a.checkpoint.as_deref(), &o, a.json);
    }
    let _task = EvalTask::from_str(&a.task, true).map_err(|_| {
        let mut names: Vec<String> = hilo_tasks::registry::tasks().iter().map(|t| t.name().to_string()).collect();
        names.extend(EvalTask::value_variants().iter().filter_map(|t| t.to_possible_value()).map(|v| v.get_name().to_string()));
        anyhow::anyhow!("unknown task `{}` (choose one of: {})", a.task, names.join(", "))
    })?;
    if !a.sets.is_empty() || a.seconds.is_some() {
        bail!("--set and --seconds apply to registered tasks; {} has its own flags", a.task);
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
    let checkpoint = a.checkpoint.clone().unwrap_or_else(|| PathBuf::from("checkpoints/gait_transition"));
    let r = evaluate(&checkpoint, &ecfg, |d, n| {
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
