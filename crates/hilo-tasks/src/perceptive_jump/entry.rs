//! Perceptive jumping in the registry: eval (`grf=qp|closed-form`, `episodes=N`,
//! `predictor=DIR`, `plots=DIR`) and play (`terrain=stairs|stepping_stones|gap|pit`, `level=L`, or
//! `course=staircase`; `predictor=DIR` runs the heightmap predictor in the loop; `depth_png=FILE`
//! saves the last depth frame). Play records the depth image and the true (and predicted)
//! heightmap of every frame as the GIF's inset.

use super::eval::{evaluate, EvalConfig, TypeCompletion};
use super::*;
use crate::registry::{as_number, Recording, RunOptions};
use crate::run::{LoadedPolicy, PolicyRunner};
use crate::task::Task;
use crate::vec_env::Slot;
use hilo_control::stance::StanceSolver;

fn table_row(label: &str, v: &[TypeCompletion]) -> String {
    let cells: Vec<String> = v
        .iter()
        .map(|t| {
            let falls = t.ended_early_per_level.iter().sum::<f64>() / t.ended_early_per_level.len().max(1) as f64;
            format!("{} {:.1} (ended early {:.0} %)", t.terrain, t.completion, 100.0 * falls)
        })
        .collect();
    format!("{label}: {}\n", cells.join(", "))
}

/// `hilo eval perceptive-jumping`: Tables 6.4, 6.5, 6.6 and the courses.
pub fn registry_eval(p: &LoadedPolicy<PerceptiveJumpConfig>, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError> {
    let mut ec = EvalConfig { seed: o.seed.max(1), ..EvalConfig::default() };
    let mut plots = None;
    for (k, v) in o.values("perceptive-jumping", &["grf", "episodes", "predictor", "plots"])? {
        match k.as_str() {
            "plots" => plots = Some(std::path::PathBuf::from(v.as_str().unwrap_or_default())),
            "grf" => ec.solver = v.as_str().unwrap_or_default().parse().map_err(TaskError::Invalid)?,
            "predictor" => ec.predictor = Some(std::sync::Arc::new(super::predictor::HeightmapPredictor::load(std::path::Path::new(v.as_str().unwrap_or_default()))?.0)),
            _ => ec.episodes = as_number(&k, &v)?.clamp(1.0, 100.0) as usize,
        }
    }
    if ec.solver == StanceSolver::Mpc {
        return Err(TaskError::Invalid("grf mpc: perceptive jumping runs closed-form or qp".into()));
    }
    let r = evaluate(p, &ec, |s| eprintln!("  {s} done"))?;
    let mut text = format!("perceptive-jumping ({} GRF, heights from {}), checkpoint iteration {} ({} steps), {:.0} s\n", r.solver, r.heights, r.iteration, r.total_steps, r.wall_seconds);
    text += "Table 6.6 curriculum completion (levels passed in a row / levels):\n";
    text += &table_row("  original", &r.original);
    text += &table_row("  CoM shifted 4.6 cm back", &r.shifted);
    text += &format!("Table 6.4: highest single step {:.2} m, widest single gap {:.1} m\n", r.highest_step, r.widest_gap);
    for c in &r.courses {
        text += &format!("{}: {}/{}{}{}\n", c.name, c.traversed, c.total, c.seconds.zip(c.jumps).map(|(s, j)| format!(" in {s:.1} s, {j:.1} jumps")).unwrap_or_default(), c.ended.as_ref().map(|e| format!(", ended {e}")).unwrap_or_default());
    }
    for s in &r.staircases {
        text += &format!("{}: mean completion {:.0} % (thesis, real robot: {:.0} %)\n", s.name, 100.0 * s.mean_completion, 100.0 * s.thesis);
    }
    if !r.height_rmse_by_x.is_empty() {
        let pick: Vec<String> = r.height_rmse_by_x.iter().step_by(5).map(|[x, e]| format!("x {x:+.2}: {:.1} cm", 100.0 * e)).collect();
        text += &format!("height RMSE by distance ahead: {}\n", pick.join(", "));
    }
    if let Some(dir) = plots {
        let pngs = super::eval::write_plots(&r, &dir)?;
        text += &format!("wrote {}\n", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text))
}

/// `hilo play --task perceptive-jumping`: one episode on a grid sub-terrain or the 14-step
/// staircase.
pub fn registry_play(p: &LoadedPolicy<PerceptiveJumpConfig>, o: &RunOptions) -> Result<Recording, TaskError> {
    let (mut column, mut level, mut staircase) = (0usize, 5usize, false);
    let (mut predictor, mut depth_png) = (None, None);
    for (k, v) in o.values("perceptive-jumping", &["terrain", "level", "course", "predictor", "depth_png"])? {
        match k.as_str() {
            "predictor" => predictor = Some(super::predictor::HeightmapPredictor::load(std::path::Path::new(v.as_str().unwrap_or_default()))?.0),
            "depth_png" => depth_png = Some(std::path::PathBuf::from(v.as_str().unwrap_or_default())),
            "terrain" => {
                let name = v.as_str().unwrap_or_default();
                column = grid::TYPES.iter().position(|t| *t == name).ok_or_else(|| TaskError::Invalid(format!("terrain `{name}` is not one of {}", grid::TYPES.join(", "))))?;
            }
            "level" => level = as_number(&k, &v)?.max(0.0) as usize,
            _ => staircase = v.as_str() == Some("staircase"),
        }
    }
    let seconds = o.seconds.unwrap_or(8.0);
    let cfg = PerceptiveJumpConfig { solver: StanceSolver::Qp, pitch_torque: 0.0, height_bias: [0.0; 2], episode_seconds: seconds, max_jumps: 100, ..p.config.task.clone() };
    let level = level.min(cfg.terrain.levels - 1);
    let task = if staircase { PerceptiveJumpTask::with_course(cfg, hilo_sim::Terrain::Stairs { step_height: 0.15, step_depth: 0.33, start_x: 1.0, num_steps: 14 })? } else { PerceptiveJumpTask::new(cfg)? };
    let mut slot = Slot::new(&task, 0, o.seed.max(1))?;
    slot.state.column = column;
    slot.level = level;
    slot.reset_with(&task, o.seed.max(1))?;
    let mut runner = PolicyRunner::new(&p.policy, 1);
    let policy_dt = task.config().control_dt * task.config().policy_every as f64;
    let mut frames = Vec::new();
    // without a predictor the camera still renders (for the inset) and the policy reads the
    // true heights; an untrained network stands in so that the same sensing code runs
    let shown = match &predictor {
        Some(p) => p.clone(),
        None => {
            let cam = hilo_sim::DepthCameraConfig::default();
            let spec = hilo_learn::nn::ConvGruSpec::heightmap((cam.height, cam.width), super::predictor::VECTOR_DIM, NUM_HEIGHTS);
            super::predictor::HeightmapPredictor { kind: super::predictor::StudentKind::Heights, net: hilo_learn::nn::ConvGruRegressor::new(spec, &mut hilo_learn::rng::Rng::new(0)), camera: cam, camera_every: 2, delay_frames: [0, 0] }
        }
    };
    let mut per = super::predictor::Perception::new(&shown, shown.camera, 1);
    per.reset(&mut hilo_learn::rng::Rng::new(1));
    let mut insets = Vec::new();
    let mut obs = vec![0.0f32; OBS_DIM];
    for step in 0..(seconds / policy_dt).round().max(1.0) as usize {
        per.sense(&task, &slot, step);
        let truth = task.heights(&slot.core, &slot.state, false);
        if shown.kind == super::predictor::StudentKind::Actions {
            return Err(TaskError::Invalid("play: predictor= takes a heightmap predictor; the IL student is evaluated with hilo eval".into()));
        }
        let pred = per.predict(&shown);
        match &predictor {
            Some(_) => super::predictor::with_heights(slot.obs(), &pred, &mut obs),
            None => obs.copy_from_slice(slot.obs()),
        }
        let (rows, cols) = (shown.camera.height, shown.camera.width);
        insets.push(crate::registry::FrameInset { image: (rows, cols, per.image().to_vec()), heights_true: truth.to_vec(), heights_pred: if predictor.is_some() { pred.to_vec() } else { Vec::new() } });
        let act = runner.act_checked(&obs, 1, step)?.to_vec();
        slot.step(&task, &act);
        let s = slot.core.world().sensors();
        let c = &s.foot_contact;
        frames.push((slot.core.world().q().to_vec(), [c[0], c[1], c[2], c[3]], [slot.state.goal[0] - s.base_position.x, slot.state.goal[1] - s.base_position.y, 0.0]));
        if slot.end.is_some() {
            break;
        }
    }
    let p_end = slot.core.world().sensors().base_position;
    let summary = serde_json::json!({ "heights": if predictor.is_some() { "predictor" } else { "ground truth" }, "terrain": if staircase { "staircase 14 x (0.15, 0.33) m" } else { grid::TYPES[column] }, "level": level, "seconds": slot.core.world().time(), "jumps": slot.state.jumps, "travelled_m": slot.state.travelled([p_end.x, p_end.y, p_end.z]), "ended": slot.state.end.filter(|e| e.terminal()).map(|e| format!("{e:?}")) });
    if let (Some(path), Some(last)) = (&depth_png, insets.last()) {
        write_depth_png(path, &last.image)?;
    }
    Ok(Recording { model: slot.core.model().clone(), fps: 1.0 / policy_dt, frames, summary, terrain: Some(slot.core.world().terrain().clone()), insets })
}

/// Writes a depth image (values in [0, 1], near = dark) as an 8× upscaled grayscale PNG.
pub fn write_depth_png(path: &std::path::Path, (rows, cols, v): &(usize, usize, Vec<f32>)) -> Result<(), TaskError> {
    let s = 8;
    let mut c = hilo_viz::canvas::Canvas::new(cols * s, rows * s, hilo_viz::canvas::Rgb(0, 0, 0));
    for r in 0..*rows {
        for k in 0..*cols {
            let g = (v[r * cols + k].clamp(0.0, 1.0) * 255.0) as u8;
            c.rect((k * s) as i64, (r * s) as i64, s as i64, s as i64, hilo_viz::canvas::Rgb(g, g, g));
        }
    }
    c.save_png(path).map_err(|e| TaskError::Invalid(format!("{}: {e}", path.display())))
}
