//! `hilo plot DIR`: learning curves from a run's metrics.jsonl as PNG files in DIR/plots.

use anyhow::{bail, Context, Result};
use clap::Args;
use hilo_viz::plot::{LinePlot, Series};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Arguments of `hilo plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Run folder holding metrics.jsonl (as written by `hilo train`).
    dir: PathBuf,
}

/// Writes the plots and lists them.
pub fn run(a: &PlotArgs) -> Result<()> {
    for p in plot_dir(&a.dir)? {
        println!("{}", p.display());
    }
    Ok(())
}

/// Gait diagram and CoM trajectory of a `walk`/`play` run: `contacts[k]` per leg and
/// `com[k] = (t, x, y, z)` sampled every `dt` s. Writes `dir/gait_diagram.png` and
/// `dir/com_trajectory.png`.
pub fn run_plots(dir: &Path, title: &str, dt: f64, contacts: Vec<Vec<bool>>, com: &[(f64, f64, f64, f64)]) -> Result<()> {
    use hilo_viz::gait_diagram::GaitDiagram;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    GaitDiagram { title: title.to_string(), legs: ["FR", "FL", "RR", "RL"].map(String::from).to_vec(), dt, contacts }.save(&dir.join("gait_diagram.png"))?;
    LinePlot::new(&format!("CoM trajectory: {title}"), "time [s]", "m")
        .with(Series::line("x", com.iter().map(|c| (c.0, c.1)).collect()))
        .with(Series::line("y", com.iter().map(|c| (c.0, c.2)).collect()))
        .with(Series::line("z", com.iter().map(|c| (c.0, c.3)).collect()))
        .save(&dir.join("com_trajectory.png"))?;
    eprintln!("wrote {}/gait_diagram.png and com_trajectory.png", dir.display());
    Ok(())
}

/// Reads `dir/metrics.jsonl` and writes return, reward-term, episode-length and throughput plots.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>> {
    let path = dir.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path).with_context(|| format!("no metrics at {} (run `hilo train` with --out {} first)", path.display(), dir.display()))?;
    let rows: Vec<Value> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("{}:{}: not a JSON object", path.display(), i + 1)))
        .collect::<Result<_>>()?;
    if rows.is_empty() {
        bail!("{} is empty", path.display());
    }
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let x = |r: &Value, i: usize| r.get("iteration").and_then(Value::as_f64).unwrap_or(i as f64);
    let series = |key: &str| -> Vec<(f64, f64)> { rows.iter().enumerate().filter_map(|(i, r)| r.get(key).and_then(Value::as_f64).map(|y| (x(r, i), y))).collect() };
    let mut written = Vec::new();
    let mut save = |name: &str, plot: LinePlot| -> Result<()> {
        if plot.series.iter().all(|s| s.points.is_empty()) {
            return Ok(());
        }
        let p = out.join(name);
        plot.save(&p).with_context(|| format!("cannot write {}", p.display()))?;
        written.push(p);
        Ok(())
    };
    save("return.png", LinePlot::new("mean episode return", "iteration", "return").with(Series::line("mean_return", series("mean_return"))))?;
    save("episode_length.png", LinePlot::new("mean episode length", "iteration", "steps").with(Series::line("mean_episode_length", series("mean_episode_length"))))?;
    save("steps_per_second.png", LinePlot::new("throughput", "iteration", "env steps / s").with(Series::line("sps", series("sps"))))?;
    // every reward/<term> key of the first row, one curve each
    let terms: Vec<String> = rows[0].as_object().map(|o| o.keys().filter(|k| k.starts_with("reward/")).cloned().collect()).unwrap_or_default();
    if !terms.is_empty() {
        let mut p = LinePlot::new("reward terms", "iteration", "mean per step");
        for t in &terms {
            p.series.push(Series::line(t.trim_start_matches("reward/"), series(t)));
        }
        save("reward_terms.png", p)?;
    }
    Ok(written)
}
