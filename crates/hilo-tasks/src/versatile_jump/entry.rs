//! Versatile jumping in the registry: eval (`trials=100`, `plots=DIR`, `curves=[RUN, ...]`) and play
//! (`controller_only=true`, `jumps=[[x, y, yaw], ...]`) from `RunOptions`.

use super::eval::{evaluate, learning_curves, plot_curves, write_plots, EvalConfig};
use super::{VersatileJumpConfig, VersatileJumpTask};
use crate::error::TaskError;
use crate::registry::{as_number, Recording, RunOptions};
use crate::run::LoadedPolicy;
use crate::task::Task;
use std::path::PathBuf;
use std::sync::Arc;

fn pct(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

/// `hilo eval versatile-jumping`: Table 4.1, landing errors, jump-turns, omni-directional jumps.
pub fn registry_eval(p: &LoadedPolicy<VersatileJumpConfig>, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError> {
    let mut ec = EvalConfig { seed: o.seed.max(1), ..EvalConfig::default() };
    let (mut plots, mut curves) = (None, Vec::new());
    for (k, v) in o.values("versatile-jumping", &["trials", "plots", "curves"])? {
        match k.as_str() {
            "curves" => {
                // `curves=["a","b"]` parses as an array, the unquoted `curves=[a,b]` as one string
                curves = match (v.as_array(), v.as_str()) {
                    (Some(a), _) => a.iter().filter_map(|x| x.as_str().map(PathBuf::from)).collect(),
                    (None, Some(t)) => t.trim_start_matches('[').trim_end_matches(']').split(',').map(str::trim).filter(|x| !x.is_empty()).map(PathBuf::from).collect(),
                    _ => Vec::new(),
                };
                if curves.is_empty() {
                    return Err(TaskError::Invalid(format!("curves must be a non-empty array of run folders, got {v}")));
                }
            }
            "trials" => {
                let n = as_number(&k, &v)?;
                if !(1.0..=10000.0).contains(&n) {
                    return Err(TaskError::Invalid(format!("trials {n} is outside [1, 10000]")));
                }
                ec.trials = n as usize;
            }
            _ => plots = Some(PathBuf::from(v.as_str().ok_or_else(|| TaskError::Invalid(format!("plots must be a path, got {v}")))?)),
        }
    }
    if !curves.is_empty() {
        let cs = learning_curves(&curves)?;
        let mut text = String::new();
        for c in &cs {
            let last = c.points.last().copied().unwrap_or((0.0, f64::NAN));
            let first = c.points.first().copied().unwrap_or((0.0, f64::NAN));
            text += &format!("{} ({}): {} iterations, {:.0} episodes, mean return {:.1} -> {:.1}\n", c.run, c.mode, c.points.len(), last.0, first.1, last.1);
        }
        if let Some(dir) = plots {
            text += &format!("wrote {}\n", plot_curves(&cs, &dir)?.display());
        }
        let json = serde_json::to_value(&cs).map_err(|e| TaskError::Invalid(e.to_string()))?;
        return Ok((json, text));
    }
    let r = evaluate(p, &ec, |_, _| {})?;
    let mut text = format!("versatile jumping ({:?} mode), checkpoint iteration {}, {} randomised trials, {:.1} s\n", p.config.task.mode, r.iteration, ec.trials, r.wall_seconds);
    text += &format!("{:<10} | {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8} | {:>9} {:>9}\n", "jump", "pol nom", "pol 5", "pol all", "ctl nom", "ctl 5", "ctl all", "err pol m", "err ctl m");
    for row in &r.table {
        text += &format!("{:<10} | {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8} | {:>9.3} {:>9.3}\n", row.jump, pct(row.policy_nominal), pct(row.policy_5), pct(row.policy_all), pct(row.controller_nominal), pct(row.controller_5), pct(row.controller_all), row.policy_landing_error, row.controller_landing_error);
    }
    let land = |t: &super::eval::Trial| t.landings.iter().map(|l| format!("[{:.2} {:.2} {:.0}°]", l.achieved[0], l.achieved[1], l.achieved[2].to_degrees())).collect::<Vec<_>>().join(" ");
    text += &format!("nominal landings (x y yaw), policy: {}{}\n", land(&r.policy_nominal), r.policy_nominal.failed_at.map(|(j, w)| format!(" FAILED at jump {j} ({w})")).unwrap_or_default());
    text += &format!("nominal landings (x y yaw), controller: {}{}\n", land(&r.controller_nominal), r.controller_nominal.failed_at.map(|(j, w)| format!(" FAILED at jump {j} ({w})")).unwrap_or_default());
    let terms = |t: &super::eval::Trial| super::REWARD_TERMS.iter().zip(t.terms).map(|(n, v)| format!("{n} {v:.1}")).collect::<Vec<_>>().join(", ");
    text += &format!("returns: policy {:.1} ({}), controller {:.1} ({})\n", r.policy_nominal.ret, terms(&r.policy_nominal), r.controller_nominal.ret, terms(&r.controller_nominal));
    text += &format!("continuous jump-turn (5 x 90°): {:.0}° per jump, {:.2} rad/s mean |yaw rate| in flight, {} of 5 landed\n", r.turn_per_jump.to_degrees(), r.turn_rate_flight, r.turn_jumps_completed);
    let omni: Vec<String> = r.omni.iter().map(|(d, ok, e)| format!("{d:.0}°:{}{e:.2}", if *ok { "" } else { "FAIL " })).collect();
    text += &format!("omni-directional 0.3 m jumps (direction: landing error m): {}\n", omni.join(" "));
    if let Some(dir) = plots {
        let pngs = write_plots(&r, &p.config.task, &dir)?;
        text += &format!("wrote {}\n", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text))
}

/// `hilo play --task versatile-jumping`: the jump sequence, one frame per policy step; the arrow
/// points at the landing target.
pub fn registry_play(p: &LoadedPolicy<VersatileJumpConfig>, o: &RunOptions) -> Result<Recording, TaskError> {
    let mut cfg = p.config.task.clone();
    let mut zero = false;
    for (k, v) in o.values("versatile-jumping", &["controller_only", "jumps"])? {
        match k.as_str() {
            "controller_only" => zero = v.as_bool().ok_or_else(|| TaskError::Invalid(format!("controller_only must be true or false, got {v}")))?,
            _ => cfg.jumps = v.clone().try_into().map_err(|e| TaskError::Invalid(format!("jumps must be [[x, y, yaw], ...]: {e}")))?,
        }
    }
    let task = Arc::new(VersatileJumpTask::new(cfg)?);
    let steps = o.seconds.map_or(task.max_episode_steps(), |s| (s / task.config().policy_dt()).round().max(1.0) as usize);
    let fps = 1.0 / task.config().policy_dt();
    let frames = crate::run::record(
        task.clone(),
        &p.policy,
        steps,
        o.seed,
        |slot| slot.state.zero_action = zero,
        |slot| {
            let s = slot.core.world().sensors().base_position;
            [slot.state.target[0] - s.x, slot.state.target[1] - s.y, 0.0]
        },
    )?;
    let summary = serde_json::json!({ "frames": frames.len(), "controller_only": zero, "jumps": task.config().jumps.len() });
    Ok(Recording { model: hilo_model::robots::by_name(&task.config().robot)?, fps, frames, summary, terrain: None, insets: Vec::new() })
}
