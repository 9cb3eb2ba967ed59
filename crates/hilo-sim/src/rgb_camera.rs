//! A ray-cast RGB camera with per-pixel class labels (the chapter-7 skill policy's input and the
//! segmentation network's ground truth): each ray hits the visible surface of the terrain
//! ([`Terrain::visible_height`]; bounded marching) and the pixel takes the colour of the class
//! there — the class's mean colour modulated by a procedural texture at two scales, with a
//! class-specific pattern, Lambert shading from a fixed sun and haze with distance — and that
//! class's index as its label; rays that miss see sky (label [`SKY`]). Between two segments the
//! drawn class follows a ragged boundary (the blend weight against a noise field), so labels and
//! colours agree. Per-frame colour jitter (brightness, white balance, pixel noise) comes from
//! the caller's generator, like the augmentation of the thesis's pre-training.
//!
//! Defaults: 64 × 48 pixels (the thesis's D435i stream downscaled), 69.4° horizontal field of
//! view, mounted at the A1's front (0.26, 0, 0.06) m pitched 0.35 rad down, far plane 8 m.
//! Nothing allocates after construction.

use crate::material::{value_noise, TerrainClass, NUM_CLASSES};
use crate::terrain::{march, Terrain};
use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Label of sky pixels (one past the terrain classes).
pub const SKY: u8 = NUM_CLASSES as u8;

/// Camera settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RgbCameraConfig {
    /// Pixel rows.
    pub height: usize,
    /// Pixel columns.
    pub width: usize,
    /// Horizontal field of view, degrees (the vertical one follows from the pixel aspect).
    pub fov_horizontal_deg: f64,
    /// Camera position in the base frame, m.
    pub mount: [f64; 3],
    /// Downward pitch of the optical axis, rad.
    pub pitch: f64,
    /// Far plane, m: rays that hit nothing closer see sky.
    pub far: f64,
    /// Ray-march step inside the terrain's height band at the camera, m.
    pub march_step: f64,
    /// Growth of the step with distance along the ray (m per m): about a pixel's footprint.
    pub march_growth: f64,
}

impl Default for RgbCameraConfig {
    fn default() -> Self {
        RgbCameraConfig { height: 48, width: 64, fov_horizontal_deg: 69.4, mount: [0.26, 0.0, 0.06], pitch: 0.35, far: 8.0, march_step: 0.02, march_growth: 0.01 }
    }
}

impl RgbCameraConfig {
    /// Checks the sizes (1 … 1024 pixels a side), field of view (0°, 170°), far plane and step.
    pub fn validate(&self) -> Result<(), crate::SimError> {
        let bad = |field: &str, reason: String| Err(crate::SimError::Config { field: format!("rgb_camera.{field}"), reason });
        if !(1..=1024).contains(&self.height) || !(1..=1024).contains(&self.width) {
            return bad("height/width", format!("{} x {} must be 1 ... 1024 a side", self.height, self.width));
        }
        if !(self.fov_horizontal_deg > 0.0 && self.fov_horizontal_deg < 170.0) {
            return bad("fov_horizontal_deg", format!("{} is outside (0, 170)", self.fov_horizontal_deg));
        }
        if !(self.far > 0.0 && self.far <= 1000.0 && self.march_step > 1e-4 && self.march_step <= 1.0) {
            return bad("far/march_step", format!("far {} must be in (0, 1000] m and march_step {} in (1e-4, 1] m", self.far, self.march_step));
        }
        if !(self.march_growth >= 0.0 && self.march_growth <= 0.1) {
            return bad("march_growth", format!("{} is outside [0, 0.1]", self.march_growth));
        }
        if !(self.pitch.is_finite() && self.pitch.abs() < 1.5) || self.mount.iter().any(|m| !m.is_finite()) {
            return bad("pitch/mount", "must be finite, |pitch| < 1.5 rad".into());
        }
        Ok(())
    }
}

/// Per-frame colour jitter (drawn by [`ColourJitter::sample`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourJitter {
    /// Overall brightness gain.
    pub brightness: f32,
    /// Per-channel gains (white balance).
    pub channel: [f32; 3],
    /// Standard deviation of additive per-pixel noise.
    pub noise: f32,
}

impl ColourJitter {
    /// No jitter.
    pub const NONE: ColourJitter = ColourJitter { brightness: 1.0, channel: [1.0; 3], noise: 0.0 };

    /// Brightness range of [`ColourJitter::sample`] (an augmented dataset's lighting).
    pub const BRIGHTNESS: [f64; 2] = [0.75, 1.25];
    /// White-balance range of [`ColourJitter::sample`]: channel gains 1 ± this.
    pub const WHITE_BALANCE: f64 = 0.1;

    /// Brightness U[0.75, 1.25], channel gains U[0.9, 1.1], pixel noise 0.02.
    pub fn sample(rng: &mut SplitMix64) -> Self {
        Self::sample_in(rng, Self::BRIGHTNESS, Self::WHITE_BALANCE)
    }

    /// Brightness uniform in `brightness`, each channel gain uniform in 1 ± `white_balance`,
    /// pixel noise 0.02 (the range of one recording's lighting or of a whole dataset's).
    pub fn sample_in(rng: &mut SplitMix64, brightness: [f64; 2], white_balance: f64) -> Self {
        let g = |r: &mut SplitMix64| r.uniform(1.0 - white_balance, 1.0 + white_balance) as f32;
        ColourJitter { brightness: rng.uniform(brightness[0], brightness[1]) as f32, channel: [g(rng), g(rng), g(rng)], noise: 0.02 }
    }
}

/// The camera, with its ray directions precomputed in the base frame.
#[derive(Debug, Clone)]
pub struct RgbCamera {
    config: RgbCameraConfig,
    rays: Vec<Vec3>,
}

const SKY_COLOUR: [f32; 3] = [0.62, 0.74, 0.90];

#[inline]
fn hash01(seed: u64, i: isize, j: isize) -> f64 {
    let k = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    SplitMix64::new(k).uniform(0.0, 1.0)
}

impl RgbCamera {
    /// A camera; panics on an invalid config (validate user input with
    /// [`RgbCameraConfig::validate`] first).
    pub fn new(config: RgbCameraConfig) -> Self {
        config.validate().expect("valid rgb camera config");
        let (h, w) = (config.height, config.width);
        let th = (config.fov_horizontal_deg.to_radians() / 2.0).tan();
        let tv = th * h as f64 / w as f64;
        let (sp, cp) = config.pitch.sin_cos();
        let (fwd, left, up) = (Vec3::new(cp, 0.0, -sp), Vec3::y(), Vec3::new(sp, 0.0, cp));
        let mut rays = Vec::with_capacity(h * w);
        for r in 0..h {
            let v = tv * (1.0 - 2.0 * (r as f64 + 0.5) / h as f64);
            for c in 0..w {
                let u = th * (1.0 - 2.0 * (c as f64 + 0.5) / w as f64);
                rays.push((fwd + left * u + up * v).normalize());
            }
        }
        RgbCamera { config, rays }
    }

    /// The settings.
    pub fn config(&self) -> &RgbCameraConfig {
        &self.config
    }

    /// Pixels per image.
    pub fn pixels(&self) -> usize {
        self.rays.len()
    }

    /// The ground point seen by pixel `(row, col)` of a base at `position` with `rotation`
    /// (world ← base), if the ray hits within the far plane.
    pub fn ground_point(&self, terrain: &Terrain, position: &Vec3, rotation: &Mat3, row: usize, col: usize) -> Option<Vec3> {
        let origin = position + rotation * Vec3::from(self.config.mount);
        let dir = rotation * self.rays[row * self.config.width + col];
        self.cast(terrain, &origin, &dir).map(|t| origin + dir * t)
    }

    fn cast(&self, terrain: &Terrain, origin: &Vec3, dir: &Vec3) -> Option<f64> {
        match terrain {
            Terrain::Trail(_) => march(origin, dir, self.config.far, self.config.march_step, self.config.march_growth, 1e-4, terrain.height_bounds(), |x, y| terrain.visible_height(x, y)),
            _ => terrain.raycast(origin, dir, self.config.far, self.config.march_step),
        }
    }

    /// Renders the image (`[3, height, width]` channel-major, values in [0, 1]) and the labels
    /// (`[height, width]`, class index or [`SKY`]) of a base at `position` with `rotation`.
    pub fn render(&self, terrain: &Terrain, position: &Vec3, rotation: &Mat3, jitter: &ColourJitter, rng: Option<&mut SplitMix64>, image: &mut [f32], labels: &mut [u8]) {
        let n = self.rays.len();
        assert!(image.len() >= 3 * n && labels.len() >= n, "rgb camera: image needs 3 x {n} values and labels {n}");
        let origin = position + rotation * Vec3::from(self.config.mount);
        let seed = match terrain {
            Terrain::Trail(t) => t.seed,
            _ => 0,
        };
        let sun = Vec3::new(0.35, 0.2, 0.9).normalize();
        let mut rng = rng;
        for (i, ray) in self.rays.iter().enumerate() {
            let dir = rotation * ray;
            let (rgb, label) = match self.cast(terrain, &origin, &dir) {
                None => (SKY_COLOUR, SKY),
                Some(t) => {
                    let p = origin + dir * t;
                    let class = drawn_class(terrain, seed, p.x, p.y);
                    let mut c = texture(class, seed, p.x, p.y);
                    let shade = 0.6 + 0.4 * terrain.normal(p.x, p.y).dot(&sun).max(0.0) as f32;
                    let haze = 1.0 - (-(t as f32) / 30.0).exp();
                    for k in 0..3 {
                        c[k] = (c[k] * shade) * (1.0 - haze) + SKY_COLOUR[k] * haze;
                    }
                    (c, class.index() as u8)
                }
            };
            labels[i] = label;
            for k in 0..3 {
                let mut v = rgb[k] * jitter.brightness * jitter.channel[k];
                if jitter.noise > 0.0
                    && let Some(r) = rng.as_deref_mut()
                {
                    let (u1, u2) = (r.uniform(1e-12, 1.0), r.uniform(0.0, 1.0));
                    v += jitter.noise * ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32;
                }
                image[k * n + i] = v.clamp(0.0, 1.0);
            }
        }
    }
}

/// The class drawn at (x, y): on a trail the segment's, along a ragged boundary inside a
/// transition; asphalt-grey elsewhere.
fn drawn_class(terrain: &Terrain, seed: u64, x: f64, y: f64) -> TerrainClass {
    match terrain {
        Terrain::Trail(t) => {
            let s = t.sample(x, y);
            let (a, b, w) = s.mix;
            if w <= 0.0 {
                return a;
            }
            let (r, _, _) = value_noise(x, y, 0.12, |i, j| hash01(seed ^ 0xB0_0B, i, j));
            if w > r { b } else { a }
        }
        _ => TerrainClass::Asphalt,
    }
}

/// Texture colour of `class` at (x, y): the mean colour times (1 + contrast · noise) at the
/// class's grain and a third of it, plus the class's pattern.
fn texture(class: TerrainClass, seed: u64, x: f64, y: f64) -> [f32; 3] {
    let m = class.material();
    let k = class.index() as u64 * 0x51_7C_C1;
    let (n1, _, _) = value_noise(x, y, m.grain, |i, j| hash01(seed ^ k, i, j) - 0.5);
    let (n2, _, _) = value_noise(x, y, m.grain / 3.0, |i, j| hash01(seed ^ k ^ 0xFEED, i, j) - 0.5);
    let n = (n1 + 0.5 * n2) as f32 * 2.0;
    let mut c = m.colour;
    let gain = 1.0 + m.contrast * n;
    for v in c.iter_mut() {
        *v *= gain;
    }
    match class {
        // blades: streaks of yellow-green along x
        TerrainClass::ShallowGrass | TerrainClass::DeepGrass | TerrainClass::Moss => {
            let (s, _, _) = value_noise(x * 0.3, y * 4.0, m.grain, |i, j| hash01(seed ^ k ^ 0xA5, i, j) - 0.5);
            c[0] += 0.12 * s as f32;
            c[1] += 0.18 * s as f32;
        }
        // wet dark patches
        TerrainClass::Mud => {
            let (s, _, _) = value_noise(x, y, 0.6, |i, j| hash01(seed ^ k ^ 0x5A, i, j));
            let wet = if s > 0.6 { 0.65 } else { 1.0 };
            c.iter_mut().for_each(|v| *v *= wet);
        }
        // individual stones: bright speckles
        TerrainClass::Gravel | TerrainClass::Pebbles => {
            let (s, _, _) = value_noise(x, y, m.grain * 0.5, |i, j| hash01(seed ^ k ^ 0x77, i, j));
            if s > 0.7 {
                c.iter_mut().for_each(|v| *v *= 1.25);
            }
        }
        // lane markings on asphalt every 3 m
        TerrainClass::Asphalt if x.rem_euclid(3.0) < 0.4 && y.abs() > 0.9 && y.abs() < 1.0 => c = [0.85, 0.85, 0.8],
        _ => {}
    }
    c
}
