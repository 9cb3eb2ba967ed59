//! One module per subcommand.

pub mod bench;
pub mod demo;
pub mod eval;
pub mod export;
pub mod export_onnx;
pub mod list;
pub mod play;
pub mod plot;
pub mod progress;
pub mod rrd;
pub mod train;
pub mod task;
pub mod teleop;
pub mod walk;

use anyhow::{Context, Result};
use hilo_model::{robots, Model};
use std::path::{Path, PathBuf};

/// A built-in robot by name, with the list of choices on error.
pub fn robot(name: &str) -> Result<Model> {
    robots::by_name(name).with_context(|| "choose a robot with --robot (see `hilo list`)")
}

/// A robot imported from a URDF file; the importer's warnings (meshes approximated or left out,
/// feet not made legs) go to stderr, one line each, naming the file.
pub fn robot_from_urdf(path: &Path) -> Result<Model> {
    let imported = hilo_model::io::from_urdf_file(path).with_context(|| format!("cannot import {}", path.display()))?;
    for w in &imported.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(imported.model)
}

/// The robot a command runs on: `--robot NAME` (built-in) or `--urdf FILE`.
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// Built-in robot (go1, a1; see `hilo list`).
    #[arg(long, default_value = "go1")]
    pub robot: String,
    /// Import the robot from this URDF file instead of a built-in one (warnings go to stderr).
    #[arg(long, value_name = "FILE", conflicts_with = "robot")]
    pub urdf: Option<PathBuf>,
}

impl RobotArgs {
    /// The model: imported from `--urdf` if given, else the built-in `--robot`.
    pub fn model(&self) -> Result<Model> {
        match &self.urdf {
            Some(path) => robot_from_urdf(path),
            None => robot(&self.robot),
        }
    }
}
