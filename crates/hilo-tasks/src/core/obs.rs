//! Writing observations: scaled, clipped entries appended in order ([`ObsWriter`]), and
//! legged_gym's height scan around the base ([`HeightScan`]), and the noisy policy copy of a
//! clean observation ([`add_uniform_noise`]: legged_gym adds noise to the scaled observation with
//! one half-width per entry).

use super::EnvCore;
use hilo_learn::rng::Rng;

/// Writes `clean` plus uniform noise of half-width `half_width[k]` on entry k (none where it is
/// 0 or when `enabled` is false), clipped to ±`clip`, into `out` (the policy's observation
/// beside the critic's clean one).
pub fn add_uniform_noise(clean: &[f32], half_width: &[f64], enabled: bool, clip: f64, rng: &mut Rng, out: &mut [f32]) {
    for ((p, c), n) in out.iter_mut().zip(clean).zip(half_width) {
        let e = if enabled && *n > 0.0 { rng.uniform_range(-n, *n) } else { 0.0 };
        *p = (*c as f64 + e).clamp(-clip, clip) as f32;
    }
}

/// Appends scaled, clipped entries to an observation row.
#[derive(Debug)]
pub struct ObsWriter<'a> {
    out: &'a mut [f32],
    k: usize,
    clip: f64,
}

impl<'a> ObsWriter<'a> {
    /// Writes into `out` from its start; values are clipped to ±`clip`.
    pub fn new(out: &'a mut [f32], clip: f64) -> Self {
        ObsWriter { out, k: 0, clip }
    }

    /// Appends `x × scale`.
    pub fn push(&mut self, x: f64, scale: f64) {
        self.out[self.k] = (x * scale).clamp(-self.clip, self.clip) as f32;
        self.k += 1;
    }

    /// Appends every value of `xs` × `scale`.
    pub fn push_all(&mut self, xs: impl IntoIterator<Item = f64>, scale: f64) {
        for x in xs {
            self.push(x, scale);
        }
    }

    /// Entries written.
    pub fn len(&self) -> usize {
        self.k
    }

    /// True if nothing was written.
    pub fn is_empty(&self) -> bool {
        self.k == 0
    }
}

/// Terrain heights on a grid around the base in its yaw frame, as `clip(z_base − offset − h,
/// ±1) × scale` (legged_gym `measured_points` and `height_measurements`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightScan {
    /// Points along x (forward), centred on the base.
    pub nx: usize,
    /// Points along y (left), centred on the base.
    pub ny: usize,
    /// Spacing, m.
    pub step: f64,
    /// Offset subtracted from the base height, m.
    pub offset: f64,
    /// Scale of the values.
    pub scale: f64,
}

impl HeightScan {
    /// legged_gym's rough-terrain scan: x ±0.8 m, y ±0.5 m every 0.1 m (17 × 11), offset 0.5 m,
    /// scale 5.
    pub const LEGGED_GYM: HeightScan = HeightScan { nx: 17, ny: 11, step: 0.1, offset: 0.5, scale: 5.0 };

    /// Shape `[ny, nx]` of the block.
    pub fn shape(&self) -> [usize; 2] {
        [self.ny, self.nx]
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// True for an empty grid.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends the scan (rows along y).
    pub fn write(&self, core: &EnvCore, w: &mut ObsWriter) {
        let z = core.snap.position.z;
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let dx = (ix as f64 - (self.nx / 2) as f64) * self.step;
                let dy = (iy as f64 - (self.ny / 2) as f64) * self.step;
                w.push((z - self.offset - core.height_at_yaw_offset(dx, dy)).clamp(-1.0, 1.0), self.scale);
            }
        }
    }
}
