//! A ray-cast depth camera on the trunk (the chapter-6 heightmap predictor's input; JC
//! src/agents/heightmap_prediction/configs/lstm_heightmap.py: 48 rows × 16 columns — a tall,
//! narrow strip of the ground ahead, the real D435i's 424 × 240 image cropped by 172 px per side
//! and divided by 5 — with a 59.18° vertical and 21.43° horizontal field of view, mounted at
//! (0.272, 0.0075, 0.092) m in the base frame and pitched 0.52 rad down, far plane 3 m).
//!
//! [`DepthCamera::render`] casts one ray per pixel against the [`Terrain`] (exact on flat,
//! inclined and piecewise-flat ground, [`Terrain::raycast_exact`]) and writes the depth along the
//! optical axis, as Isaac Gym's depth camera reports it, clipped at the far plane; optional
//! Gaussian noise and dropped pixels (read as far) come from the caller's generator.
//! [`DepthHistory`] is a fixed ring of past frames for the image latency the predictor is trained
//! with (JC: 4–6 frames). Nothing here allocates after construction; a batch of environments
//! renders in parallel because each environment owns its camera and buffers.

use crate::terrain::Terrain;
use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Camera settings (defaults: JC's simulated camera).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthCameraConfig {
    /// Pixel rows.
    pub height: usize,
    /// Pixel columns.
    pub width: usize,
    /// Vertical field of view, degrees.
    pub fov_vertical_deg: f64,
    /// Horizontal field of view, degrees.
    pub fov_horizontal_deg: f64,
    /// Camera position in the base frame, m.
    pub mount: [f64; 3],
    /// Downward pitch of the optical axis from the base x axis, rad.
    pub pitch: f64,
    /// Far plane: depths beyond (and rays that hit nothing) read this, m.
    pub far: f64,
    /// Standard deviation of additive Gaussian depth noise, m.
    pub noise_std: f64,
    /// Probability that a pixel is dropped (reads `far`, as a depth hole).
    pub dropout: f64,
}

impl Default for DepthCameraConfig {
    fn default() -> Self {
        DepthCameraConfig { height: 48, width: 16, fov_vertical_deg: 59.18, fov_horizontal_deg: 21.43, mount: [0.272, 0.0075, 0.092], pitch: 0.52, far: 3.0, noise_std: 0.0, dropout: 0.0 }
    }
}

/// A depth camera with its ray directions precomputed (camera frame rotated into the base frame).
#[derive(Debug, Clone)]
pub struct DepthCamera {
    config: DepthCameraConfig,
    /// Unit ray per pixel in the base frame, row-major from the top-left pixel.
    rays: Vec<Vec3>,
    /// cos of each ray's angle to the optical axis (depth = distance × this).
    axial: Vec<f64>,
}

impl DepthCamera {
    /// A camera; panics on a zero-sized image or a field of view outside (0°, 170°) (a
    /// programming error: configs are validated by [`DepthCameraConfig::validate`]).
    pub fn new(config: DepthCameraConfig) -> Self {
        config.validate().expect("valid depth camera config");
        let (h, w) = (config.height, config.width);
        let tv = (config.fov_vertical_deg.to_radians() / 2.0).tan();
        let th = (config.fov_horizontal_deg.to_radians() / 2.0).tan();
        let (sp, cp) = config.pitch.sin_cos();
        // camera axes in the base frame: optical axis forward and pitched down, left, up
        let fwd = Vec3::new(cp, 0.0, -sp);
        let left = Vec3::y();
        let up = Vec3::new(sp, 0.0, cp);
        let mut rays = Vec::with_capacity(h * w);
        let mut axial = Vec::with_capacity(h * w);
        for r in 0..h {
            // pixel centres on the image plane at unit distance
            let v = tv * (1.0 - 2.0 * (r as f64 + 0.5) / h as f64);
            for c in 0..w {
                let u = th * (1.0 - 2.0 * (c as f64 + 0.5) / w as f64);
                let d = fwd + left * u + up * v;
                let n = d.norm();
                rays.push(d / n);
                axial.push(1.0 / n);
            }
        }
        DepthCamera { config, rays, axial }
    }

    /// The settings.
    pub fn config(&self) -> &DepthCameraConfig {
        &self.config
    }

    /// Pixels per image.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// True for an image without pixels (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// Renders the depth image (m along the optical axis, row-major, `len()` values) of a
    /// base at `position` with orientation `rotation` (world ← base) into `out`; `noise` draws
    /// the noise and dropouts when they are enabled.
    pub fn render(&self, terrain: &Terrain, position: &Vec3, rotation: &Mat3, noise: Option<&mut SplitMix64>, out: &mut [f32]) {
        let c = &self.config;
        let origin = position + rotation * Vec3::from(c.mount);
        for ((o, ray), axial) in out.iter_mut().zip(&self.rays).zip(&self.axial) {
            let dir = rotation * ray;
            let reach = c.far / axial;
            *o = match terrain.raycast(&origin, &dir, reach, 0.02) {
                Some(t) => (t * axial).min(c.far) as f32,
                None => c.far as f32,
            };
        }
        if let Some(rng) = noise
            && (c.noise_std > 0.0 || c.dropout > 0.0)
        {
            for o in out.iter_mut() {
                if c.dropout > 0.0 && rng.uniform(0.0, 1.0) < c.dropout {
                    *o = c.far as f32;
                } else if c.noise_std > 0.0 {
                    // Box–Muller from two uniforms
                    let (u1, u2) = (rng.uniform(1e-12, 1.0), rng.uniform(0.0, 1.0));
                    let g = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    *o = (*o as f64 + c.noise_std * g).clamp(0.0, c.far) as f32;
                }
            }
        }
    }
}

impl DepthCameraConfig {
    /// Checks the values; the error names the field.
    pub fn validate(&self) -> Result<(), crate::SimError> {
        let bad = |f: &str, why: String| Err(crate::SimError::Config { field: format!("camera.{f}"), reason: why });
        if self.height == 0 || self.width == 0 || self.height * self.width > 1 << 20 {
            return bad("height/width", format!("{} x {} must be positive with at most 2^20 pixels", self.height, self.width));
        }
        for (f, v) in [("fov_vertical_deg", self.fov_vertical_deg), ("fov_horizontal_deg", self.fov_horizontal_deg)] {
            if !(v > 0.0 && v < 170.0) {
                return bad(f, format!("{v} is outside (0, 170) degrees"));
            }
        }
        if !(self.far > 0.0 && self.far <= 100.0) || !(self.noise_std >= 0.0 && self.noise_std < 1.0) || !(0.0..=1.0).contains(&self.dropout) || !self.pitch.is_finite() || !self.mount.iter().all(|x| x.is_finite()) {
            return bad("far/noise_std/dropout/pitch/mount", "far in (0, 100] m, noise_std in [0, 1) m, dropout in [0, 1], finite pitch and mount".into());
        }
        Ok(())
    }
}

/// A fixed ring of the last `capacity` depth frames (image latency: the predictor sees the frame
/// `delay` renders old).
#[derive(Debug, Clone)]
pub struct DepthHistory {
    frames: Vec<f32>,
    pixels: usize,
    capacity: usize,
    newest: usize,
    filled: usize,
}

impl DepthHistory {
    /// A ring of `capacity` frames of `pixels` each.
    pub fn new(pixels: usize, capacity: usize) -> Self {
        let capacity = capacity.max(1);
        DepthHistory { frames: vec![0.0; pixels * capacity], pixels, capacity, newest: capacity - 1, filled: 0 }
    }

    /// Forgets every frame (episode start).
    pub fn clear(&mut self) {
        self.filled = 0;
    }

    /// The slot for the next frame: render into it (it becomes the newest).
    pub fn push_slot(&mut self) -> &mut [f32] {
        self.newest = (self.newest + 1) % self.capacity;
        self.filled = (self.filled + 1).min(self.capacity);
        let p = self.pixels;
        &mut self.frames[self.newest * p..(self.newest + 1) * p]
    }

    /// The frame `delay` renders before the newest (0 = newest), clamped to the oldest stored;
    /// `None` before the first push.
    pub fn delayed(&self, delay: usize) -> Option<&[f32]> {
        if self.filled == 0 {
            return None;
        }
        let d = delay.min(self.filled - 1);
        let k = (self.newest + self.capacity - d) % self.capacity;
        Some(&self.frames[k * self.pixels..(k + 1) * self.pixels])
    }
}
