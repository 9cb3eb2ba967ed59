//! `hilo export urdf|mjcf`: write a built-in robot to a file; `hilo export onnx` (in
//! [`super::export_onnx`]): a checkpoint's policy.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use hilo_model::io::{to_mjcf, to_urdf, MjcfOptions};
use std::path::PathBuf;

/// Output format.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Format {
    /// URDF with hilo: extension elements (armature, motor curve, default pose).
    Urdf,
    /// MuJoCo MJCF with a floor, torque motors and a `home` keyframe.
    Mjcf,
    /// A task checkpoint's deterministic policy as an ONNX model (`--checkpoint DIR`).
    Onnx,
}

/// Arguments of `hilo export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Output format.
    format: Format,
    #[command(flatten)]
    robot: super::RobotArgs,
    /// Output file; `-` for standard output.
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
    /// MJCF physics time step (s).
    #[arg(long, default_value_t = 0.001)]
    timestep: f64,
    #[command(flatten)]
    onnx: super::export_onnx::OnnxArgs,
}

/// Writes the file.
pub fn run(a: &ExportArgs) -> Result<()> {
    if let Format::Onnx = a.format {
        return super::export_onnx::run(&a.onnx, &a.output);
    }
    a.onnx.reject(&format!("{:?}", a.format).to_lowercase())?;
    let model = a.robot.model()?;
    let text = match a.format {
        Format::Urdf => to_urdf(&model),
        Format::Mjcf => {
            let o = MjcfOptions { timestep: a.timestep, ..MjcfOptions::default() };
            o.validate().context("--timestep")?;
            to_mjcf(&model, &o)
        }
        Format::Onnx => unreachable!("export onnx returned above"),
    };
    if a.output.as_os_str() == "-" {
        print!("{text}");
    } else {
        std::fs::write(&a.output, text).with_context(|| format!("cannot write {}", a.output.display()))?;
        eprintln!("wrote {} ({:?}, {})", a.output.display(), a.format, model.name);
    }
    Ok(())
}
