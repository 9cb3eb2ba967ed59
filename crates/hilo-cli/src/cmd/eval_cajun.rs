//! `hilo eval cajun`: distance after 6 one-meter jumps, alternating 1.0 / 0.3 m response, gap and
//! payload sweeps of a trained CAJun policy (thesis §5.5), with PNG plots.

use anyhow::Result;
use hilo_tasks::cajun::eval::{evaluate, write_plots, EvalConfig};
use hilo_tasks::cajun::GrfSolver;
use std::path::{Path, PathBuf};

/// Runs the evaluation of the checkpoint folder `dir` (a `hilo train cajun --out` folder).
pub fn run(dir: &Path, plots: Option<&Path>, solver: Option<GrfSolver>, joint_dissipation: Option<f64>, json: bool) -> Result<()> {
    let ec = EvalConfig { solver, joint_dissipation, ..EvalConfig::default() };
    let bar = super::progress::bar(1, "evaluating cajun");
    let r = evaluate(dir, &ec, |d, n| {
        bar.set_length(n as u64);
        bar.set_position(d as u64);
    })
    .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    let out: PathBuf = plots.map(Path::to_path_buf).unwrap_or_else(|| dir.join("eval"));
    let pngs = write_plots(&r, &out).map_err(anyhow::Error::msg)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!("cajun {} ({:?} GRF, joint dissipation {}), checkpoint iteration {} ({} steps), {:.1} s", r.gait, r.solver, r.joint_dissipation, r.iteration, r.total_steps, r.wall_seconds);
        println!("distance after 6 x 1 m jumps: {:.2} m ({} jumps{})", r.distance_6x1m, r.run_6x1m.jumps, r.run_6x1m.ended.map(|e| format!(", ended {e:?}")).unwrap_or_default());
        let alt: Vec<String> = r.alternating.per_jump.iter().map(|j| format!("{:.1}->{:.2} m/{:.2} s", j.command, j.distance, j.air_time)).collect();
        println!("alternating 1.0/0.3 m (command->distance/air time): {}", alt.join(", "));
        let gaps: Vec<String> = r.gaps.iter().map(|g| format!("{:.1}:{:.0}%", g.width, 100.0 * g.crossed_fraction)).collect();
        println!("gaps crossed (share of {} start positions): {} (widest {:.1} m from some start, {:.1} m from all)", r.gaps.first().map_or(0, |g| g.runs.len()), gaps.join(" "), r.widest_gap, r.widest_gap_all_starts);
        let pl: Vec<String> = r.payloads.iter().map(|p| format!("{:.0} kg {:.2} m", p.payload, p.distance)).collect();
        println!("payload sweep (6 x 1 m): {}", pl.join(", "));
    }
    eprintln!("wrote {}", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    Ok(())
}
