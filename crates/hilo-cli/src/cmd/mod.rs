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
pub mod walk;

use anyhow::{Context, Result};
use hilo_model::{robots, Model};

/// A built-in robot by name, with the list of choices on error.
pub fn robot(name: &str) -> Result<Model> {
    robots::by_name(name).with_context(|| "choose a robot with --robot (see `hilo list`)")
}
