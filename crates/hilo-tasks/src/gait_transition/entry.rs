//! Gait transitions in the registry: eval (`measure_seconds=4`, `hand=false`, `plots=DIR`,
//! `table=[DIR, ...]`, `table_out=FILE`, `generalise=true`, `generalise.trials=N`) and play
//! (`hold_speed=v`) from `RunOptions`. With `table=[...]`, `plots=DIR` writes thesis Fig. 3.7
//! (every checkpoint's ramp speed and measured foot contacts).

use super::eval::{algorithm_table_reports, evaluate, table_markdown, write_plots, write_table_plots, EvalConfig, LoadedPolicy};
use super::generalise::{evaluate_generalisation, report_text, write_generalise_plots, GeneraliseConfig, MAX_TRIALS};
use super::{run_episode, GaitTransitionEnv};
use crate::error::TaskError;
use crate::registry::{as_bool, as_number, Recording, RunOptions};
use std::path::PathBuf;

/// `hilo eval gait-transition`: the learned policy against the hand-tuned gaits per speed bin
/// and on the training ramp; with `table=[...]`, the algorithm table (thesis Table 3.2) of
/// those checkpoints instead; with `generalise=true`, only the generalisation tests of thesis
/// Fig. 3.6 ([`super::generalise`]; `generalise.trials=N` randomised trials per case).
pub fn registry_eval(p: &LoadedPolicy, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError> {
    let mut ecfg = EvalConfig::default();
    let (mut plots, mut table, mut table_out) = (None, Vec::new(), None);
    let (mut generalise, mut gen_trials, mut bin_keys) = (false, None, Vec::new());
    for (k, v) in o.values("gait-transition", &["measure_seconds", "hand", "plots", "table", "table_out", "generalise", "generalise.trials"])? {
        let text = || v.as_str().map(PathBuf::from).ok_or_else(|| TaskError::Invalid(format!("{k} must be a path, got {v}")));
        if !matches!(k.as_str(), "plots" | "generalise" | "generalise.trials") {
            bin_keys.push(k.clone());
        }
        match k.as_str() {
            "measure_seconds" => ecfg.measure_seconds = as_number(&k, &v)?,
            "hand" => ecfg.hand = v.as_bool().ok_or_else(|| TaskError::Invalid(format!("hand must be true or false, got {v}")))?,
            "plots" => plots = Some(text()?),
            "table_out" => table_out = Some(text()?),
            "generalise" => generalise = as_bool(&k, &v)?,
            "generalise.trials" => gen_trials = Some(trial_count(&k, &v)?),
            _ => {
                let dirs = v.as_array().map(|a| a.iter().filter_map(|x| x.as_str().map(PathBuf::from)).collect::<Vec<_>>()).unwrap_or_default();
                if dirs.is_empty() {
                    return Err(TaskError::Invalid(format!("table must be a non-empty array of checkpoint folders, got {v}")));
                }
                table = dirs;
            }
        }
    }
    if generalise || gen_trials.is_some() {
        return generalisation(p, generalise, gen_trials, &bin_keys, plots);
    }
    if !(ecfg.measure_seconds > 0.0 && ecfg.measure_seconds <= 60.0) {
        return Err(TaskError::Invalid(format!("measure_seconds {} is outside (0, 60]", ecfg.measure_seconds)));
    }
    if !table.is_empty() {
        let reports = algorithm_table_reports(&table, &ecfg)?;
        let rows: Vec<_> = reports.iter().map(|(row, _)| row.clone()).collect();
        let md = table_markdown(&rows);
        let mut text = md.clone();
        for (row, r) in &reports {
            let sw: Vec<String> = r.ramp.switches.iter().map(|s| format!("{} -> {} at {:.2} m/s", s.from.name(), s.to.name(), s.speed)).collect();
            let legs = r.bins.iter().filter(|b| !b.learned.fell).map(|b| b.learned.footfall.stepping_legs.to_string()).collect::<Vec<_>>().join(" ");
            text += &format!("{}: ramp {}, switches: {}; measured gait per bin: {}; stepping legs per bin: {}\n", row.label, if r.ramp.fell { "FELL" } else { "no fall" }, if sw.is_empty() { "none".into() } else { sw.join(", ") }, r.bins.iter().map(|b| if b.learned.fell { "fell" } else { b.learned.footfall.pattern.name() }).collect::<Vec<_>>().join(" "), legs);
        }
        if let Some(path) = table_out {
            let names: Vec<String> = table.iter().map(|p| p.display().to_string()).collect();
            let doc = format!("# Gait-transition algorithm table (thesis Table 3.2)\n\nWritten by `hilo eval gait-transition --set table=[{}]`; CoT and s² are means ± std over the speed bins 0.3 … 2.5 m/s (A1, hilo-sim).\n\n{md}", names.join(", "));
            hilo_learn::checkpoint::write_atomic(&path, doc.as_bytes())?;
            text += &format!("wrote {}\n", path.display());
        }
        if let Some(dir) = plots {
            let pngs = write_table_plots(&reports, &dir)?;
            text += &format!("wrote {}\n", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
        }
        let json = serde_json::to_value(&rows).map_err(|e| TaskError::Invalid(e.to_string()))?;
        return Ok((json, text));
    }
    let r = evaluate(p, &ecfg, |_, _| {})?;
    let mut text = format!("{} policy ({}), {} bins, {:.1} s\n", r.label(), r.robot, r.bins.len(), r.wall_seconds);
    text += &format!("{:>5} | {:>7} {:>7} {:>6} {:>9} {:>9} {:>4} {:>5} | {:>7} {:<10} | hand CoT (f Hz): walk slow-trot rapid-trot fly-trot\n", "v", "CoT", "s^2", "|dv|", "pattern", "measured", "legs", "fell", "bestCoT", "best gait");
    for b in &r.bins {
        let l = &b.learned;
        let hand: Vec<String> = b.hand.iter().map(|h| if h.run.fell { "fell".into() } else { format!("{:.2}({})", h.run.cot, h.frequency_hz) }).collect();
        text += &format!("{:>5.1} | {:>7.3} {:>7.4} {:>6.3} {:>9} {:>9} {:>4} {:>5} | {:>7.3} {:<10} | {}\n", b.speed, l.cot, l.speed_error, l.speed_abs_error, l.pattern.name(), l.footfall.pattern.name(), l.footfall.stepping_legs, l.fell, b.best_hand_cot, b.best_hand_gait, hand.join(" "));
    }
    text += "learned gait's CoT by part: v | heat work+ work- | stance swing | hip thigh calf | legs in stance 2/3/4 | 3-leg load share\n";
    for b in r.bins.iter().filter(|b| !b.learned.fell && b.learned.cot.is_finite()) {
        let e = &b.learned.breakdown;
        let [l2, l3, l4] = e.legs_in_stance;
        text += &format!("{:>5.1} | {:.2} {:.2} {:.2} | {:.2} {:.2} | {:.2} {:.2} {:.2} | {:.2}/{:.2}/{:.2} | {:.2}\n", b.speed, e.heat, e.work_pos, e.work_neg, e.stance, e.swing, e.joints[0], e.joints[1], e.joints[2], l2, l3, l4, e.three_leg_share);
    }
    let vs_hand = if ecfg.hand { format!("learned CoT <= best hand-tuned in {:.0} % of bins; ", 100.0 * r.fraction_at_most_best) } else { String::new() };
    text += &format!("{vs_hand}falls in {} bins; mean CoT {:.4}, mean s^2 {:.4}\n", r.learned_falls, r.learned_mean_cot, r.learned_mean_speed_error);
    let sw: Vec<String> = r.ramp.switches.iter().map(|s| format!("{} -> {} at {:.2} m/s", s.from.name(), s.to.name(), s.speed)).collect();
    text += &format!("ramp: return {:.0} ({} steps{}), episode CoT {:.3}, switches: {}\n", r.ramp.ret, r.ramp.steps, if r.ramp.fell { ", FELL" } else { "" }, r.ramp.cot, if sw.is_empty() { "none".into() } else { sw.join(", ") });
    if let Some(dir) = plots {
        let pngs = write_plots(&r, &dir)?;
        text += &format!("wrote {}\n", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text))
}

/// A whole number of randomised trials in [1, [`MAX_TRIALS`]], or an error naming `key`.
fn trial_count(key: &str, v: &toml::Value) -> Result<usize, TaskError> {
    match v.as_integer() {
        Some(n) if (1..=MAX_TRIALS as i64).contains(&n) => Ok(n as usize),
        _ => Err(TaskError::Invalid(format!("{key} must be a whole number of trials in [1, {MAX_TRIALS}], got {v}"))),
    }
}

/// `generalise=true`: the Fig. 3.6 cases only, as a table (and plots into `plots`).
fn generalisation(p: &LoadedPolicy, on: bool, trials: Option<usize>, bin_keys: &[String], plots: Option<PathBuf>) -> Result<(serde_json::Value, String), TaskError> {
    if !on {
        return Err(TaskError::Invalid("generalise.trials needs generalise=true".into()));
    }
    if let Some(k) = bin_keys.first() {
        return Err(TaskError::Invalid(format!("{k} does not apply with generalise=true (it runs only the generalisation cases; plots and generalise.trials do)")));
    }
    let cfg = GeneraliseConfig { randomised_trials: trials.unwrap_or(GeneraliseConfig::default().randomised_trials), record: plots.is_some(), ..GeneraliseConfig::default() };
    let r = evaluate_generalisation(p, &cfg)?;
    let mut text = report_text(&r);
    if let Some(dir) = plots {
        let pngs = write_generalise_plots(&r, &dir)?;
        text += &format!("wrote {}\n", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text))
}

/// `hilo play --task gait-transition`: the training ramp (or a held speed, `hold_speed=v`),
/// frames at 25 fps (the GIF rate).
pub fn registry_play(p: &LoadedPolicy, o: &RunOptions) -> Result<Recording, TaskError> {
    let mut cfg = p.config.task.clone();
    let mut hold = None;
    for (k, v) in o.values("gait-transition", &["hold_speed"])? {
        let x = as_number(&k, &v)?;
        if !(0.0..=5.0).contains(&x) {
            return Err(TaskError::Invalid(format!("hold_speed {x} is outside [0, 5] m/s")));
        }
        hold = Some(x);
    }
    let policy_dt = cfg.control_dt * cfg.policy_every as f64;
    cfg.episode_steps = cfg.episode_steps.min((o.seconds.unwrap_or(20.0) / policy_dt).round().max(1.0) as usize);
    let fps = 25.0;
    let mut env = GaitTransitionEnv::new(cfg)?;
    env.state_mut().hold_speed = hold;
    env.state_mut().frame_every = Some(1.0 / fps);
    let mut frames = Vec::new();
    let mut last = (0.0, None);
    let summary = run_episode(&mut env, &p.policy, o.seed, |e, g| {
        // the commanded stepping frequency: the gait's, PMTG's trajectory generator's; E2E has none
        let f = match (e.cfg().architecture, e.state().flat.as_ref()) {
            (super::Architecture::Hierarchical, _) => Some(g.frequency_hz),
            (super::Architecture::Pmtg, Some(d)) => Some(d.tg().frequency_hz),
            _ => None,
        };
        last = (e.last().v, f);
        for f in &e.state().frames {
            let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy([f.q[3], f.q[4], f.q[5], f.q[6]]).z;
            frames.push((f.q.clone(), f.contacts, [yaw.cos() * f.v_des, yaw.sin() * f.v_des, 0.0]));
        }
    })?;
    let json = serde_json::json!({ "seconds": env.time(), "return": summary.ret, "fell": summary.fell, "final_speed": last.0, "final_frequency_hz": last.1, "energy_j": summary.energy, "distance_m": summary.distance });
    Ok(Recording { model: env.model().clone(), fps, frames, summary: json, terrain: None, insets: Vec::new() })
}
