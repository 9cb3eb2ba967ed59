//! `hilo play --task TASK --checkpoint DIR`: runs a trained policy and renders it (GIF, plots,
//! Rerun recording); `hilo play --task locoman --teleop` drives LocoMan from the keyboard.

use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `hilo play`.
#[derive(Args, Debug)]
pub struct PlayArgs {
    /// Task of the policy: a registered task (`hilo list`: velocity-tracking, cajun,
    /// gait-transition, versatile-jumping, perceptive-jumping), or `locoman` with `--teleop`.
    #[arg(long, default_value = "gait-transition")]
    task: String,
    /// Checkpoint folder (or file stem) written by `hilo train` (default: the task's pretrained one).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// A task-specific option, e.g. `--set command=[0.5,0,0.3]` (velocity-tracking),
    /// `--set hold_speed=1.0` (gait-transition).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Simulated seconds (at most the task's episode; default 20, and 600 for a live --teleop).
    #[arg(long)]
    seconds: Option<f64>,
    /// Keyboard teleoperation (`--task locoman`): keys switch modes, set the walking velocity and
    /// nudge the torso, a gripper or a foot in real time (h prints the keys); `--set keys=FILE`
    /// plays a timed key script instead (`TIME KEY` per line).
    #[arg(long)]
    teleop: bool,
    /// Write an animated GIF (25 fps, 640 × 360).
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
    if a.task == "locoman" || a.teleop {
        if a.task != "locoman" || !a.teleop {
            bail!("--teleop drives LocoMan: use `hilo play --task locoman --teleop` (`hilo eval locoman` runs its scripted evaluations)");
        }
        if a.checkpoint.is_some() || a.rrd.is_some() {
            bail!("--teleop takes no --checkpoint or --rrd (it runs the model-based controller; --gif and --plots work)");
        }
        return super::teleop::run(&super::teleop::TeleopArgs { seconds: a.seconds, sets: &a.sets, gif: a.gif.as_deref(), plots: a.plots.as_deref() });
    }
    let seconds = a.seconds.unwrap_or(20.0);
    if !(seconds > 0.0 && seconds <= 600.0) {
        bail!("--seconds {seconds} is outside (0, 600]");
    }
    let entry = hilo_tasks::registry::find(&a.task)?;
    let o = hilo_tasks::registry::RunOptions { seconds: Some(seconds), seed: 7, sets: a.sets.clone() };
    let outputs = super::task::PlayOutputs { gif: a.gif.as_deref(), plots: a.plots.as_deref(), rrd: a.rrd.as_deref() };
    super::task::play(entry, a.checkpoint.as_deref(), &o, outputs)
}
