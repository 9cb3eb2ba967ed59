//! Velocity tracking in the registry: the CPU training preset, and eval/play from `RunOptions`.

use super::eval::{self, EvalOptions};
use super::VelocityConfig;
use crate::error::TaskError;
use crate::registry::{as_number, as_numbers, Recording, RunOptions};
use crate::run::{LoadedPolicy, TrainSettings};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;

/// PPO for the 2-core CPU: legged_gym's hyperparameters (rsl_rl v1: clip 0.2, entropy 0.01,
/// 5 epochs × 4 minibatches, adaptive lr 1e-3, γ 0.99, λ 0.95, 24 steps, init std 1.0) with
/// 1024 environments instead of 4096 and [128, 128] ELU networks instead of [512, 256, 128]:
/// measured on the 2-core Xeon, [256, 128, 64] trains at 15k steps/s (update 0.82 s per 24 576
/// steps), [128, 128] at 21.5k (0.46 s); 450 iterations fit the 10-minute budget.
pub fn train_settings() -> TrainSettings {
    let policy = ActorCriticConfig { actor_hidden: vec![128, 128], critic_hidden: vec![128, 128], activation: Activation::Elu, init_noise_std: 1.0, actor_output_scale: 1.0 };
    TrainSettings { iterations: 450, num_envs: 1024, seed: 1, save_interval: 25, ppo: PpoConfig { num_steps_per_env: 24, ..PpoConfig::default() }, policy, init_from: String::new(), ..TrainSettings::default() }
}

/// `hilo eval velocity-tracking`: tracking per command.
pub fn registry_eval(p: &LoadedPolicy<VelocityConfig>, o: &RunOptions) -> Result<(serde_json::Value, String), TaskError> {
    let mut opts = EvalOptions { seed: o.seed, ..EvalOptions::default() };
    if let Some(s) = o.seconds {
        // short runs are scored after a quarter of their length
        opts.seconds = s;
        opts.settle = opts.settle.min(s / 4.0);
    }
    let values = o.values("velocity-tracking", &["episodes", "command", "terrain"])?;
    for (k, v) in &values {
        match k.as_str() {
            "episodes" => opts.episodes = as_number(k, v)? as usize,
            "command" => opts.commands = vec![as_numbers::<3>(k, v)?],
            _ if v.as_str() == Some("rough") => {
                opts.terrains = eval::rough_suite();
                if !values.iter().any(|(k, _)| k == "command") {
                    opts.commands = vec![[1.0, 0.0, 0.0]];
                }
            }
            _ => return Err(TaskError::Invalid(format!("terrain {v}: the suites are flat (default) and rough"))),
        }
    }
    let r = eval::evaluate(p, &opts)?;
    let mut text = format!("velocity tracking, {} ({} iterations, {} steps): {} robots x {:.0} s per command, scored after {:.0} s\n", r.robot, r.iterations, r.total_steps, opts.episodes, opts.seconds, opts.settle);
    text.push_str("  terrain            command (vx, vy, wz)   speed RMSE m/s   yaw-rate RMSE rad/s   mean vx m/s   falls\n");
    for c in &r.commands {
        let first = c.fall_details.first().map(|(i, t, r)| format!("  (first: robot {i}, {r} at {t:.2} s)")).unwrap_or_default();
        text.push_str(&format!("  {:<18} ({:>5.2}, {:>5.2}, {:>5.2})     {:>8.3}          {:>8.3}           {:>7.3}      {}/{}{first}\n", c.terrain, c.command[0], c.command[1], c.command[2], c.speed_rmse, c.yaw_rate_rmse, c.mean_vx, c.falls, c.episodes));
    }
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text))
}

/// `hilo play --task velocity-tracking`: one robot under `command` (default 1 m/s forward).
pub fn registry_play(p: &LoadedPolicy<VelocityConfig>, o: &RunOptions) -> Result<Recording, TaskError> {
    let mut cmd = [1.0, 0.0, 0.0];
    for (k, v) in o.values("velocity-tracking", &["command"])? {
        cmd = as_numbers::<3>(&k, &v)?;
    }
    let seconds = o.seconds.unwrap_or(10.0);
    let frames = eval::play(p, cmd, seconds, o.seed)?;
    let model = hilo_model::robots::by_name(&p.config.task.core.robot)?;
    let summary = serde_json::json!({ "command": cmd, "seconds": frames.len() as f64 * p.config.task.core.policy_dt(), "frames": frames.len() });
    Ok(Recording { model, fps: 1.0 / p.config.task.core.policy_dt(), frames, summary, terrain: None, insets: Vec::new() })
}
