//! Streaming robot animations: push one configuration per frame, get a GIF with a camera that
//! follows the robot, feet coloured by contact and an optional commanded-velocity arrow.

use crate::canvas::{Canvas, Rgb};
use crate::error::VizError;
use crate::gif_out::GifWriter;
use crate::robot::{draw_robot, draw_velocity_arrow, RobotStyle};
use crate::scene::{Camera, Scene};
use hilo_model::spatial::Vec3;
use hilo_model::{forward_kinematics, Data, Model};
use std::path::Path;

/// Ground under the robot: flat at z = 0 or a height function (m) of (x, y).
pub enum Ground<'a> {
    /// Flat checkerboard at z = 0.
    Flat,
    /// Blocky tiles following a height function; pits drawn down to `floor`.
    Heights {
        /// Height of the terrain (m) at (x, y).
        height: &'a dyn Fn(f64, f64) -> f64,
        /// Lowest height drawn (m).
        floor: f64,
        /// Tile size (m).
        tile: f64,
    },
}

/// Renders a robot frame by frame into an RGB canvas, with a camera that follows it smoothly
/// (the frames of [`RobotGif`], and `render_mode="rgb_array"` of the Python environments).
pub struct RobotView {
    model: Model,
    data: Data,
    scene: Scene,
    style: RobotStyle,
    follow: Option<Vec3>,
    /// Camera distance (m), azimuth and elevation (rad) relative to the robot.
    pub view: (f64, f64, f64),
}

impl RobotView {
    /// A `width` × `height` view of `model` (copied).
    pub fn new(model: &Model, width: usize, height: usize) -> Self {
        let camera = Camera::orbit(Vec3::zeros(), 1.6, -1.9, 0.35);
        RobotView { model: model.clone(), data: Data::new(model), scene: Scene::new(width, height, camera), style: RobotStyle::default(), follow: None, view: (1.6, -1.9, 0.35) }
    }

    /// Renders configuration `q` (model convention) with foot `contacts` and an optional
    /// commanded velocity (world frame, m/s); the image is [`Canvas::pixels`] (RGB, row-major,
    /// top row first).
    pub fn render(&mut self, q: &[f64], contacts: &[bool], command_world: Option<Vec3>, ground: &Ground) -> Result<&Canvas, VizError> {
        if q.len() != self.model.nq() || q.iter().any(|x| !x.is_finite()) {
            return Err(VizError::Invalid(format!("configuration must hold {} finite numbers", self.model.nq())));
        }
        forward_kinematics(&self.model, &mut self.data, q);
        let base = Vec3::new(q[0], q[1], q[2]);
        // the camera follows the base smoothly (low-pass), at a fixed height offset
        let target = match self.follow {
            None => base,
            Some(f) => f + (base - f) * 0.15,
        };
        self.follow = Some(target);
        let (d, az, el) = self.view;
        self.scene.set_camera(Camera::orbit(Vec3::new(target.x, target.y, target.z.max(0.2)), d, az, el));
        match ground {
            Ground::Flat => self.scene.draw_ground(&target, 3.0, 0.25, 0.0),
            Ground::Heights { height, floor, tile } => self.scene.draw_height_tiles(&target, 3.0, *tile, *floor, *height),
        }
        draw_robot(&mut self.scene, &self.model, &self.data, contacts, &self.style);
        if let Some(v) = command_world {
            draw_velocity_arrow(&mut self.scene, &base, &v, Rgb(30, 90, 220));
        }
        Ok(&self.scene.canvas)
    }
}

/// Writes a GIF of a robot, one [`RobotGif::push`] per frame.
pub struct RobotGif {
    frames: RobotView,
    gif: GifWriter,
    /// Camera distance (m), azimuth and elevation (rad) relative to the robot.
    pub view: (f64, f64, f64),
}

impl RobotGif {
    /// Creates `path` for `width` × `height` frames at `fps`.
    pub fn create(path: &Path, model: &Model, width: usize, height: usize, fps: f64) -> Result<Self, VizError> {
        let gif = GifWriter::create(path, width, height, fps)?;
        let frames = RobotView::new(model, width, height);
        Ok(RobotGif { view: frames.view, frames, gif })
    }

    /// Renders configuration `q` (model convention) with foot `contacts` and an optional
    /// commanded velocity (world frame, m/s) and appends the frame.
    pub fn push(&mut self, q: &[f64], contacts: &[bool], command_world: Option<Vec3>, ground: &Ground) -> Result<(), VizError> {
        self.frames.view = self.view;
        let canvas = self.frames.render(q, contacts, command_world, ground)?;
        self.gif.add_frame(canvas)
    }

    /// [`RobotGif::push`] with `overlay` drawn onto the rendered frame before it is appended
    /// (insets: a depth image, a heightmap).
    pub fn push_with(&mut self, q: &[f64], contacts: &[bool], command_world: Option<Vec3>, ground: &Ground, overlay: impl FnOnce(&mut Canvas)) -> Result<(), VizError> {
        self.frames.view = self.view;
        self.frames.render(q, contacts, command_world, ground)?;
        overlay(&mut self.frames.scene.canvas);
        self.gif.add_frame(&self.frames.scene.canvas)
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.gif.frames()
    }

    /// Closes the file; returns the frame count.
    pub fn finish(self) -> Result<usize, VizError> {
        self.gif.finish()
    }
}
