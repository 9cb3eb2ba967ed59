//! # hilo-viz
//!
//! What a roboticist looks at: PNG line plots (learning curves, CoT-vs-speed), gait diagrams,
//! and CPU-rendered animations of a robot as GIF — no GPU, no display, no system fonts.
//!
//! - [`Canvas`]: an RGB raster with a depth buffer, lines, filled triangles and 8×8 bitmap text.
//! - [`plot`]: line plots with axes, ticks and a legend; [`gait_diagram`]: contact timelines.
//! - [`scene`]: a perspective camera and shaded primitives (boxes, capsules, spheres, ground grid,
//!   arrows); [`robot`] draws a [`hilo_model::Model`] at a configuration.
//! - [`gif_out`]: quantises frames to a fixed palette and writes an animated GIF.
//! - `rrd` (feature `rerun`): Rerun recordings of a run.

pub mod animation;
pub mod canvas;
pub mod error;
pub mod gait_diagram;
pub mod gif_out;
pub mod plot;
pub mod robot;
#[cfg(feature = "rerun")]
pub mod rrd;
pub mod scene;

pub use canvas::{Canvas, Rgb};
pub use error::VizError;
