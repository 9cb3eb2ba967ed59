//! The generic path for registry tasks: `hilo train|eval|play|config TASK [--config FILE]
//! [--set key=value ...]`. Every task in `hilo_tasks::registry` gets the same flags.

use anyhow::{Context, Result};
use hilo_tasks::registry::{self, RunOptions, TaskEntry};
use hilo_viz::animation::{Ground, RobotGif};
use std::path::{Path, PathBuf};

/// `path`, or the same path under the source tree when run from elsewhere (defaults and the
/// registry's pretrained paths are relative to the repository root).
pub fn repo_path(path: &Path) -> PathBuf {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(path);
    if path.exists() || !repo.exists() { path.to_path_buf() } else { repo }
}

/// `hilo config TASK`: the full default run config as commented TOML (or the layered one).
pub fn config(name: &str, file: Option<&Path>, sets: &[String]) -> Result<()> {
    let entry = registry::find(name)?;
    let t = registry::resolve(entry, file, sets)?;
    print!("{}", hilo_tasks::config::commented(&t, &entry.docs(), &format!("hilo config {name}: {}", entry.summary()))?);
    Ok(())
}

/// `hilo train TASK`.
pub fn train(entry: &dyn TaskEntry, file: Option<&Path>, sets: &[String], out: Option<&Path>, resume: bool) -> Result<()> {
    let t = registry::resolve(entry, file, sets)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from(format!("runs/{}", entry.name().replace('-', "_"))));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let iterations = t.get("train").and_then(|x| x.get("iterations")).and_then(|x| x.as_integer()).unwrap_or(0) as u64;
    let bar = super::progress::bar(iterations, entry.name());
    let quiet = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let r = entry.train(t, &out, resume, &mut |l| {
        bar.set_position(l.iteration as u64);
        bar.set_message(format!("{} return {:.2}", entry.name(), l.mean_return));
        if quiet {
            eprintln!("iter {:>5} steps {:>10} return {:>8.3} len {:>6.1} sps {:>6.0} ({:.2} s)", l.iteration, l.total_steps, l.mean_return, l.mean_episode_length, l.sps, l.iter_s);
        }
    })?;
    bar.finish_and_clear();
    println!(
        "{}: {} iterations ({} steps in total); this run {} steps in {:.1} s ({:.0} steps/s); mean return first {:.3}, last {:.3}; {} diverged episodes",
        entry.name(),
        r.iterations,
        r.total_steps,
        r.run_steps,
        r.wall_seconds,
        r.run_steps as f64 / r.wall_seconds.max(1e-9),
        r.first_return,
        r.last_return,
        r.diverged
    );
    let pngs = super::plot::plot_dir(&out)?;
    println!("wrote {}, checkpoints model_*.{{safetensors,toml}} and {} plots in {}", out.join("metrics.jsonl").display(), pngs.len(), out.join("plots").display());
    Ok(())
}

/// The checkpoint to use: the given one, else the task's first pretrained one.
fn checkpoint(entry: &dyn TaskEntry, given: Option<&Path>) -> Result<PathBuf> {
    match given {
        Some(p) => Ok(repo_path(p)),
        None => entry.pretrained().first().map(|p| repo_path(Path::new(p))).with_context(|| format!("{} has no pretrained checkpoint: pass --checkpoint", entry.name())),
    }
}

/// `hilo eval TASK`.
pub fn eval(entry: &dyn TaskEntry, ckpt: Option<&Path>, o: &RunOptions, json: bool) -> Result<()> {
    let ckpt = checkpoint(entry, ckpt)?;
    let (j, text) = entry.eval(&ckpt, o).with_context(|| format!("evaluating {}", ckpt.display()))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        print!("{text}");
    }
    Ok(())
}

/// Where `hilo play` writes what it renders.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlayOutputs<'a> {
    /// Animated GIF (25 fps).
    pub gif: Option<&'a Path>,
    /// Folder for the gait diagram and CoM plots.
    pub plots: Option<&'a Path>,
    /// Rerun recording.
    pub rrd: Option<&'a Path>,
}

/// `hilo play --task TASK`: runs the policy once, renders a GIF, plots and a Rerun recording.
pub fn play(entry: &dyn TaskEntry, ckpt: Option<&Path>, o: &RunOptions, outputs: PlayOutputs) -> Result<()> {
    let ckpt = checkpoint(entry, ckpt)?;
    let rec = entry.play(&ckpt, o).with_context(|| format!("playing {}", ckpt.display()))?;
    let dt = 1.0 / rec.fps;
    let mut rrd = super::rrd::Recorder::create(outputs.rrd, &rec.model)?;
    for (k, (q, c, v)) in rec.frames.iter().enumerate() {
        let vel = rec.frames.get(k + 1).map(|n| hilo_model::spatial::Vec3::new(n.0[0] - q[0], n.0[1] - q[1], n.0[2] - q[2]) / dt).unwrap_or_default();
        rrd.log(k as f64 * dt, q, c, &[], hilo_model::spatial::Vec3::new(v[0], v[1], v[2]), vel);
    }
    rrd.finish()?;
    if let Some(dir) = outputs.plots {
        let contacts = rec.frames.iter().map(|f| f.1.to_vec()).collect();
        let com: Vec<(f64, f64, f64, f64)> = rec.frames.iter().enumerate().map(|(k, f)| (k as f64 * dt, f.0[0], f.0[1], f.0[2])).collect();
        super::plot::run_plots(dir, &format!("{} {}", rec.model.name, entry.name()), dt, contacts, &com)?;
    }
    let gif = outputs.gif;
    if let Some(path) = gif {
        let fps = 25.0;
        let mut w = RobotGif::create(path, &rec.model, 640, 360, fps).with_context(|| format!("cannot create {}", path.display()))?;
        let every = (rec.fps / fps).round().max(1.0) as usize;
        let height = |x: f64, y: f64| rec.terrain.as_ref().map_or(0.0, |t| t.height(x, y));
        let ground = if rec.terrain.is_some() { Ground::Heights { height: &height, floor: -0.6, tile: 0.05 } } else { Ground::Flat };
        for (k, (q, c, v)) in rec.frames.iter().enumerate().step_by(every) {
            let cmd = Some(hilo_model::spatial::Vec3::new(v[0], v[1], v[2]));
            match rec.insets.get(k) {
                // the depth image top left, the heightmap (true black, predicted red) beside it
                Some(inset) => w
                    .push_with(q, c, cmd, &ground, |canvas| {
                        let (rows, cols, img) = &inset.image;
                        canvas.gray_image(8, 8, *rows, *cols, img, 4);
                        let x0 = 8 + *cols as i64 * 4 + 8;
                        canvas.curves(x0, 8, 180, 100, (-0.8, 0.6), &[(&inset.heights_true, hilo_viz::canvas::Rgb(0, 0, 0)), (&inset.heights_pred, hilo_viz::canvas::Rgb(220, 30, 30))]);
                    })
                    .context("writing the GIF")?,
                None => w.push(q, c, cmd, &ground).context("writing the GIF")?,
            }
        }
        let n = w.finish()?;
        eprintln!("wrote {} ({n} frames)", path.display());
    }
    println!("{} ({}): {}", entry.name(), ckpt.display(), rec.summary);
    Ok(())
}
