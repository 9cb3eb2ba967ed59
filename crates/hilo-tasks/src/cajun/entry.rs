//! CAJun in the registry: eval (`grf=qp|closed-form`, `joint_dissipation=x`, `plots=DIR`) and
//! play (`distance=1.0`, `gap=0.5`, `gap_at=1.5`) from `RunOptions`.

use super::eval::{evaluate_policy, write_plots, EvalConfig, LoadedPolicy};
use super::{CajunConfig, CajunEnv, JumpCommand};
use crate::error::TaskError;
use crate::registry::{as_number, Recording, RunOptions};
use hilo_control::stance::StanceSolver;
use hilo_learn::policy::PolicyInference;
use hilo_sim::Terrain;
use std::path::PathBuf;

/// `hilo eval cajun`: 6 × 1 m distance, alternating command, gap and payload sweeps, plots.
pub fn registry_eval(p: &crate::run::LoadedPolicy<CajunConfig>, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError> {
    let p = LoadedPolicy::from_loaded(p.clone())?;
    let mut ec = EvalConfig { seed: o.seed.max(1), ..EvalConfig::default() };
    let mut plots = None;
    for (k, v) in o.values("cajun", &["grf", "joint_dissipation", "plots"])? {
        match k.as_str() {
            "grf" => ec.solver = Some(v.as_str().unwrap_or_default().parse().map_err(TaskError::Invalid)?),
            "joint_dissipation" => ec.joint_dissipation = Some(as_number(&k, &v)?),
            _ => plots = Some(PathBuf::from(v.as_str().unwrap_or_default())),
        }
    }
    if ec.solver == Some(StanceSolver::Mpc) {
        return Err(TaskError::Invalid("grf mpc: CAJun runs closed-form or qp".into()));
    }
    let r = evaluate_policy(&p, &ec, |_, _| {})?;
    let mut text = format!("cajun {} ({} GRF, joint dissipation {}), checkpoint iteration {} ({} steps), {:.1} s\n", r.gait, r.solver.name(), r.joint_dissipation, r.iteration, r.total_steps, r.wall_seconds);
    text += &format!("distance after 6 x 1 m jumps: {:.2} m ({} jumps{})\n", r.distance_6x1m, r.run_6x1m.jumps, r.run_6x1m.ended.map(|e| format!(", ended {e:?}")).unwrap_or_default());
    let alt: Vec<String> = r.alternating.per_jump.iter().map(|j| format!("{:.1}->{:.2} m/{:.2} s", j.command, j.distance, j.air_time)).collect();
    text += &format!("alternating 1.0/0.3 m (command->distance/air time): {}\n", alt.join(", "));
    let gaps: Vec<String> = r.gaps.iter().map(|g| format!("{:.1}:{:.0}%", g.width, 100.0 * g.crossed_fraction)).collect();
    text += &format!("gaps crossed (share of {} start positions): {} (widest {:.1} m from some start, {:.1} m from all)\n", r.gaps.first().map_or(0, |g| g.runs.len()), gaps.join(" "), r.widest_gap, r.widest_gap_all_starts);
    let pl: Vec<String> = r.payloads.iter().map(|p| format!("{:.0} kg {:.2} m", p.payload, p.distance)).collect();
    text += &format!("payload sweep (6 x 1 m): {}\n", pl.join(", "));
    if let Some(dir) = plots {
        let pngs = write_plots(&r, &dir)?;
        text += &format!("wrote {}\n", pngs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text))
}

/// `hilo play --task cajun`: one episode at a fixed distance command, optionally over a gap.
pub fn registry_play(p: &crate::run::LoadedPolicy<CajunConfig>, o: &RunOptions) -> Result<Recording, TaskError> {
    let p = LoadedPolicy::from_loaded(p.clone())?;
    let (mut distance, mut gap, mut gap_at) = (1.0, None, 1.5);
    for (k, v) in o.values("cajun", &["distance", "gap", "gap_at"])? {
        let x = as_number(&k, &v)?;
        match k.as_str() {
            "distance" => distance = x,
            "gap" => gap = Some(x),
            _ => gap_at = x,
        }
    }
    if !(distance > 0.0 && distance < 5.0) {
        return Err(TaskError::Invalid(format!("distance {distance} is outside (0, 5) m")));
    }
    let terrain = match gap {
        Some(w) if !(w > 0.0 && w < 3.0) => return Err(TaskError::Invalid(format!("gap {w} is outside (0, 3) m"))),
        Some(_) if !(gap_at > 0.3 && gap_at < 20.0) => return Err(TaskError::Invalid(format!("gap_at {gap_at} is outside (0.3, 20) m"))),
        Some(w) => Terrain::Gap { start_x: gap_at, width: w, depth: 0.4 },
        None => Terrain::Flat { height: 0.0 },
    };
    let seconds = o.seconds.unwrap_or(5.0);
    let cfg = CajunConfig { distance_schedule: vec![distance], max_jumps: 1000, episode_seconds: seconds, randomization: Default::default(), ..p.config.task.clone() };
    let mut env = CajunEnv::new(cfg, terrain.clone(), 1)?;
    let mut inf = PolicyInference::new(&p.ac, 1);
    let policy_dt = env.cfg.control_dt * env.cfg.policy_every as f64;
    let x0 = env.world().sensors().base_position.x;
    let (mut frames, mut ended, mut last): (Vec<_>, _, Option<JumpCommand>) = (Vec::new(), None, None);
    for _ in 0..(seconds / policy_dt).round().max(1.0) as usize {
        let act = inf.act(&p.ac, env.obs(), 1).to_vec();
        if act.iter().chain(env.obs()).any(|x| !x.is_finite()) {
            return Err(TaskError::Invalid(format!("non-finite action or observation at frame {}", frames.len())));
        }
        let out = *env.step_policy(&act);
        last = env.last_command();
        let s = env.world().sensors();
        let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
        let c: Vec<bool> = s.foot_contact.clone();
        // the arrow is the commanded jump: `distance` ahead along the heading
        frames.push((env.world().q().to_vec(), [c[0], c[1], c[2], c[3]], [yaw.cos() * distance, yaw.sin() * distance, 0.0]));
        if out.end.is_some() {
            ended = out.end;
            break;
        }
    }
    let x = env.world().sensors().base_position.x;
    let summary = serde_json::json!({ "gait": p.config.task.gait.name(), "distance_command": distance, "seconds": env.world().time(), "jumps": env.jumps(), "forward_m": x - x0, "ended": ended.filter(|e| e.terminal()).map(|e| format!("{e:?}")), "last_frequency_hz": last.map(|c| c.frequency) });
    Ok(Recording { model: env.model().clone(), fps: 1.0 / policy_dt, frames, summary, terrain: (gap.is_some()).then_some(terrain), insets: Vec::new() })
}
