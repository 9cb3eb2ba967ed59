//! `hilo eval semantic-skills` and `hilo train semantic-skills`: options from `--set KEY=VALUE`.

use super::eval::{evaluate, text, write_gif, write_plots, EvalConfig};
use super::perception::SpeedModel;
use super::pipeline::{load_safe, run, PipelineConfig, PipelineReport};
use super::selector_search::{search, search_text, SelectorSearchConfig};
use super::sweep::{sweep, sweep_text, SweepConfig};
use crate::config::{decode, layered, parse_set};
use crate::error::TaskError;
use crate::registry::{as_bool, as_number, as_string};
use hilo_sim::TerrainClass;
use std::path::{Path, PathBuf};

/// The committed models (relative to the repository root).
pub const PRETRAINED: &str = "checkpoints/semantic_skills";

fn numbers(key: &str, v: &toml::Value) -> Result<Vec<f64>, TaskError> {
    v.as_array().ok_or_else(|| TaskError::Invalid(format!("{key} must be an array of numbers, got {v}")))?.iter().map(|x| as_number(key, x)).collect()
}

fn classes(key: &str, v: &toml::Value) -> Result<Vec<TerrainClass>, TaskError> {
    let names = TerrainClass::ALL.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ");
    v.as_array()
        .ok_or_else(|| TaskError::Invalid(format!("{key} must be an array of class names ({names}), got {v}")))?
        .iter()
        .map(|x| x.as_str().and_then(TerrainClass::by_name).ok_or_else(|| TaskError::Invalid(format!("{key}: unknown class {x} (one of {names})"))))
        .collect()
}

const EVAL_KEYS: &str = "sweep, gait_of, selector_search, gif, gif_from, gif_seconds, ground_orientation, stance_impedance, speeds, trials, distance, classes, trail, trails, table71, plots, seconds_per_metre, lighting.brightness, lighting.white_balance";

/// `hilo eval semantic-skills [--checkpoint DIR]`: Tables 7.1 and 7.2 and Fig. 7.8 with the
/// model in `checkpoint` (default [`PRETRAINED`]); `--set sweep=true` runs the safe-speed
/// sweep of Fig. 7.8b instead (`speeds`, `trials`, `distance`, `classes`; `gait_of` fixes the
/// gait of one speed for all, the Speed-Only sweep), and
/// `--set selector_search=true` the thesis's search for the selector's boundary gaits, and
/// `--set gif=PATH` a GIF of the Fully-Adaptive policy (`gif_from` m, `gif_seconds` s) with the
/// camera frame, predicted classes and speed map.
pub fn eval(checkpoint: Option<&Path>, sets: &[String], seed: u64) -> Result<(serde_json::Value, String), TaskError> {
    let mut sc = SweepConfig { seed, ..SweepConfig::default() };
    let mut ec = EvalConfig { seed, ..EvalConfig::default() };
    let (mut do_sweep, mut do_search, mut plots) = (false, false, None::<PathBuf>);
    let (mut gif, mut gif_from, mut gif_seconds) = (None::<PathBuf>, 120.0, 20.0);
    for s in sets {
        let (k, v) = parse_set(s)?;
        match k.as_str() {
            "sweep" => do_sweep = as_bool(&k, &v)?,
            "selector_search" => do_search = as_bool(&k, &v)?,
            "gif" => gif = Some(PathBuf::from(as_string(&k, &v)?)),
            "ground_orientation" => {
                sc.walker.ground_orientation = as_bool(&k, &v)?;
                ec.walker.ground_orientation = sc.walker.ground_orientation;
            }
            "stance_impedance" => {
                sc.walker.stance_impedance = as_number(&k, &v)?;
                ec.walker.stance_impedance = sc.walker.stance_impedance;
            }
            "gif_from" => gif_from = as_number(&k, &v)?,
            "gif_seconds" => gif_seconds = as_number(&k, &v)?,
            "speeds" => sc.speeds = numbers(&k, &v)?,
            "trials" => sc.trials = as_number(&k, &v)? as usize,
            "distance" => sc.distance = as_number(&k, &v)?,
            "classes" => sc.classes = classes(&k, &v)?,
            "gait_of" => sc.gait_of = Some(as_number(&k, &v)?),
            "trail" => ec.trail = as_string(&k, &v)?,
            "trails" => ec.other_trails = v.as_array().map(|a| a.iter().filter_map(|x| x.as_str().map(str::to_string)).collect()).unwrap_or_default(),
            "table71" => ec.table71 = as_bool(&k, &v)?,
            "plots" => plots = Some(PathBuf::from(as_string(&k, &v)?)),
            "seconds_per_metre" => ec.seconds_per_metre = as_number(&k, &v)?,
            "lighting.brightness" => {
                let b = numbers(&k, &v)?;
                ec.lighting.brightness = b.as_slice().try_into().map_err(|_| TaskError::Invalid(format!("{k} must be [low, high], got {v}")))?;
            }
            "lighting.white_balance" => ec.lighting.white_balance = as_number(&k, &v)?,
            _ => return Err(TaskError::Invalid(format!("unknown option `{k}` (semantic-skills takes {EVAL_KEYS})"))),
        }
    }
    if do_search {
        let r = search(&SelectorSearchConfig { seed, walker: sc.walker.clone(), ..SelectorSearchConfig::default() })?;
        let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
        return Ok((json, search_text(&r)));
    }
    if do_sweep {
        let r = sweep(&sc)?;
        let text = format!("safe-speed sweep (Fig. 7.8b): {} trials x {:.0} m per cell, {:.0} s\n{}", sc.trials, sc.distance, r.wall_seconds, sweep_text(&r, &sc.speeds));
        let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
        return Ok((json, text));
    }
    ec.lighting.validate("lighting")?;
    if !(ec.seconds_per_metre > 0.0 && ec.seconds_per_metre <= 60.0) {
        return Err(TaskError::Invalid(format!("seconds_per_metre {} is outside (0, 60]", ec.seconds_per_metre)));
    }
    let dir = checkpoint.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from(PRETRAINED));
    let model = SpeedModel::load(&dir.join("speed_model"))?;
    if let Some(path) = gif {
        if !(gif_seconds > 0.0 && gif_seconds <= 120.0) {
            return Err(TaskError::Invalid(format!("gif_seconds {gif_seconds} is outside (0, 120]")));
        }
        let t = super::pipeline::trail(&ec.trail)?;
        let n = write_gif(&model, &t, &ec.walker, &ec.selector, &ec.lighting, gif_from, gif_seconds, seed, &path)?;
        let text = format!("wrote {} ({n} frames, Fully-Adaptive on {} from x = {gif_from} m for {gif_seconds} s)\n", path.display(), ec.trail);
        return Ok((serde_json::json!({ "gif": path, "frames": n }), text));
    }
    let safe_path = dir.join("safe_speeds.toml");
    let safe = load_safe(&std::fs::read_to_string(&safe_path).map_err(|e| TaskError::Invalid(format!("cannot read {}: {e}", safe_path.display())))?, &safe_path)?;
    let r = evaluate(&model, &safe, &ec)?;
    let mut t = text(&r);
    if let Some(d) = plots {
        let files = write_plots(&r, &model, &d)?;
        t += &format!("wrote {}\n", files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, t))
}

/// `hilo train semantic-skills --out DIR [--set KEY=VALUE ...]`: the whole pipeline
/// ([`super::pipeline`]); keys are those of [`PipelineConfig`], dotted
/// (`perception.pretrain_epochs=4`, `demos.minutes=10`, `table=true`).
pub fn train(sets: &[String], out: &Path, log: impl FnMut(&str)) -> Result<PipelineReport, TaskError> {
    let defaults = toml::Table::try_from(PipelineConfig::default()).map_err(|e| TaskError::Invalid(e.to_string()))?;
    let t = layered(&defaults, &[], None, sets)?;
    let cfg: PipelineConfig = decode(t)?;
    run(&cfg, out, log)
}
