//! `hilo play --task TASK --checkpoint DIR`: runs a trained policy and renders it (GIF).

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use hilo_model::spatial::Vec3;
use hilo_tasks::gait_transition::train::load_policy;
use hilo_tasks::gait_transition::{run_episode, GaitTransitionEnv};
use hilo_viz::animation::{Ground, RobotGif};
use std::path::PathBuf;

/// Tasks with a playable policy.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PlayTask {
    /// Learned gait transitions over the convex MPC (thesis ch. 3).
    GaitTransition,
}

/// Arguments of `hilo play`.
#[derive(Args, Debug)]
pub struct PlayArgs {
    /// Task of the policy: a registered task (`hilo list`: velocity-tracking, cajun) or
    /// gait-transition.
    #[arg(long, default_value = "gait-transition")]
    task: String,
    /// Checkpoint folder (or file stem) written by `hilo train` (default: the task's pretrained one).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Registered tasks: a task-specific option, e.g. `--set command=[0.5,0,0.3]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Simulated seconds (at most the task's episode).
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Write an animated GIF (30 fps, 640 × 360).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Write gait-diagram and CoM-trajectory PNGs into this folder.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Write a Rerun recording (needs a build with `--features rerun`).
    #[arg(long)]
    rrd: Option<PathBuf>,
}

/// Runs the policy.
pub fn run(a: &PlayArgs) -> Result<()> {
    if !(a.seconds > 0.0 && a.seconds <= 600.0) {
        bail!("--seconds {} is outside (0, 600]", a.seconds);
    }
    if let Ok(entry) = hilo_tasks::registry::find(&a.task) {
        let o = hilo_tasks::registry::RunOptions { seconds: Some(a.seconds), seed: 7, sets: a.sets.clone() };
        let outputs = super::task::PlayOutputs { gif: a.gif.as_deref(), plots: a.plots.as_deref(), rrd: a.rrd.as_deref() };
        return super::task::play(entry, a.checkpoint.as_deref(), &o, outputs);
    }
    let task = PlayTask::from_str(&a.task, true).map_err(|_| {
        let mut names: Vec<String> = hilo_tasks::registry::tasks().iter().map(|t| t.name().to_string()).collect();
        names.extend(PlayTask::value_variants().iter().filter_map(|t| t.to_possible_value()).map(|v| v.get_name().to_string()));
        anyhow!("unknown task `{}` (choose one of: {})", a.task, names.join(", "))
    })?;
    if !a.sets.is_empty() {
        bail!("--set applies to registered tasks; {} has its own flags", a.task);
    }
    match task {
        PlayTask::GaitTransition => {
            let ckpt = super::task::repo_path(&a.checkpoint.clone().unwrap_or_else(|| PathBuf::from("checkpoints/gait_transition")));
            let p = load_policy(&ckpt).map_err(|e| anyhow!(e)).context("hilo play needs a checkpoint from `hilo train gait-transition` (a pretrained one is in checkpoints/gait_transition)")?;
            let mut env = GaitTransitionEnv::new(p.meta.env.clone()).map_err(|e| anyhow!(e))?;
            let policy_dt = env.cfg.control_dt * env.cfg.policy_every as f64;
            env.cfg.episode_steps = env.cfg.episode_steps.min((a.seconds / policy_dt).round().max(1.0) as usize);
            env.frame_every = Some(1.0 / 30.0);
            let model = env.model().clone();
            let mut gif = match &a.gif {
                Some(path) => Some(RobotGif::create(path, &model, 640, 360, 30.0).with_context(|| format!("cannot create {}", path.display()))?),
                None => None,
            };
            let mut rrd = super::rrd::Recorder::create(a.rrd.as_deref(), &model)?;
            let bar = super::progress::bar(env.cfg.episode_steps as u64, "playing");
            let mut err = None;
            let mut speed = Vec::new();
            let (mut contacts, mut com) = (Vec::new(), Vec::new());
            let (summary, _) = run_episode(&mut env, &p.meta.policy, &p.params, p.norm.as_ref(), 7, |e, g, _| {
                bar.inc(1);
                speed.push((e.time(), e.last.v, g.frequency_hz));
                for (k, f) in e.frames.iter().enumerate() {
                    contacts.push(f.contacts.to_vec());
                    com.push((f.time, f.q[0], f.q[1], f.q[2]));
                    let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy([f.q[3], f.q[4], f.q[5], f.q[6]]).z;
                    let cmd = Vec3::new(yaw.cos() * f.v_des, yaw.sin() * f.v_des, 0.0);
                    // actual velocity: finite difference to the next frame (the policy step's mean at the last)
                    let v = e.frames.get(k + 1).map(|n| Vec3::new(n.q[0] - f.q[0], n.q[1] - f.q[1], 0.0) / (n.time - f.time).max(1e-9)).unwrap_or_else(|| Vec3::new(yaw.cos() * e.last.v, yaw.sin() * e.last.v, 0.0));
                    rrd.log(f.time, &f.q, &f.contacts, &[], cmd, v);
                    if let (Some(w), None) = (gif.as_mut(), &err) {
                        err = w.push(&f.q, &f.contacts, Some(cmd), &Ground::Flat).err();
                    }
                }
            });
            bar.finish_and_clear();
            rrd.finish()?;
            if let Some(e) = err {
                return Err(e).context("writing the GIF");
            }
            if let (Some(w), Some(path)) = (gif, &a.gif) {
                let n = w.finish()?;
                eprintln!("wrote {} ({n} frames)", path.display());
            }
            if let Some(dir) = &a.plots {
                super::plot::run_plots(dir, &format!("{} learned gait transitions", model.name), 1.0 / 30.0, contacts, &com)?;
            }
            let last = speed.last().copied().unwrap_or((0.0, 0.0, 0.0));
            println!(
                "gait-transition policy ({}), {:.1} s: return {:.0}, {}, final speed {:.2} m/s at {:.2} Hz stepping",
                model.name,
                env.time(),
                summary.ret,
                if summary.fell { "FELL" } else { "no fall" },
                last.1,
                last.2
            );
        }
    }
    Ok(())
}
