//! Terrain: a height function `z = h(x, y)` over the world plane, with normals, ray casting and
//! a TOML description per type. Courses start at `start_x` and run along +x; the ground before
//! them is flat at z = 0.
//!
//! Contacts use the signed distance `(p_z − h(x, y)) · n_z` of a point to the local tangent
//! plane, exact for flat ground and inclines; on piecewise-flat terrain (stairs, stones, gaps)
//! the normal is +z, and spheres also collide with the vertical faces and edges next to them.

use crate::error::SimError;
use crate::material::{SurfaceProperties, Trail};
use hilo_model::config::SplitMix64;
use hilo_model::spatial::Vec3;
use serde::{Deserialize, Serialize};

/// A terrain description; `type = "..."` selects the variant in TOML.
///
/// ```
/// let t = hilo_sim::Terrain::from_toml("type = \"stairs\"\nstep_height = 0.1\nstep_depth = 0.3").unwrap();
/// assert_eq!(t.height(-1.0, 0.0), 0.0);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Terrain {
    /// A horizontal plane.
    Flat {
        /// Ground height (m).
        #[serde(default)]
        height: f64,
    },
    /// A plane through the origin rising along +x: `z = tan(angle) · x`.
    Incline {
        /// Slope angle (rad).
        angle: f64,
    },
    /// A regular grid of heights, bilinearly interpolated; clamped at the border.
    Heightfield(Heightfield),
    /// Ascending stairs along +x.
    Stairs {
        /// Rise per step (m).
        step_height: f64,
        /// Run per step (m).
        step_depth: f64,
        /// x of the first riser (m).
        #[serde(default = "default_start")]
        start_x: f64,
        /// Number of steps; the top stays flat after them.
        #[serde(default = "default_steps")]
        num_steps: usize,
    },
    /// Stairs of planks along +x with open gaps between them (thesis Table 6.5's stair 5): step k
    /// (1-based) rises to k · `step_height` over its run except the first `gap` m of the run,
    /// which is open down to the floor (z = 0), the slot between two planks.
    PlankStairs {
        /// Rise per step (m).
        step_height: f64,
        /// Run per step, slot included (m).
        step_depth: f64,
        /// Width of the open slot at the start of each run (m).
        gap: f64,
        /// x of the first riser (m).
        #[serde(default = "default_start")]
        start_x: f64,
        /// Number of steps; the top stays flat after them.
        #[serde(default = "default_steps")]
        num_steps: usize,
    },
    /// Square stairs around the origin (legged_gym's pyramid stairs): a flat platform of
    /// half-width `platform`, then `num_steps` rings of width `step_depth`, each `step_height`
    /// above the previous one (negative: each lower), then flat. Walking out from the centre in
    /// any direction climbs (or descends) the stairs.
    PyramidStairs {
        /// Rise per ring (m); negative for stairs down.
        step_height: f64,
        /// Width of a ring (m).
        step_depth: f64,
        /// Half-width of the central platform (m).
        #[serde(default = "default_platform")]
        platform: f64,
        /// Number of rings.
        #[serde(default = "default_steps")]
        num_steps: usize,
    },
    /// Square stones on a grid separated by gaps over a void.
    SteppingStones {
        /// Side of a stone (m).
        stone_size: f64,
        /// Gap between stones (m).
        gap: f64,
        /// x where the stones begin (m).
        #[serde(default = "default_start")]
        start_x: f64,
        /// x extent of the stone field (m); flat ground after it.
        #[serde(default = "default_length")]
        length: f64,
        /// Depth of the void below the stones (m).
        #[serde(default = "default_void")]
        depth: f64,
    },
    /// A single trench across the path.
    Gap {
        /// x of the near edge (m).
        #[serde(default = "default_start")]
        start_x: f64,
        /// Width along x (m).
        width: f64,
        /// Depth (m).
        #[serde(default = "default_void")]
        depth: f64,
    },
    /// A lowered section one jumps down into and out of.
    Pit {
        /// x of the near edge (m).
        #[serde(default = "default_start")]
        start_x: f64,
        /// Length along x (m).
        length: f64,
        /// Depth (m).
        depth: f64,
    },
    /// A single raised platform from `start_x` on.
    StepUp {
        /// x of the riser (m).
        #[serde(default = "default_start")]
        start_x: f64,
        /// Height (m).
        height: f64,
    },
    /// Random rough ground: value noise on a square grid, bilinear, deterministic in `seed`.
    Rough {
        /// Peak-to-peak amplitude (m); heights in [0, amplitude].
        amplitude: f64,
        /// Grid cell size (m).
        #[serde(default = "default_cell")]
        cell_size: f64,
        /// Seed of the heights.
        #[serde(default)]
        seed: u64,
    },
    /// Segments of terrain classes along +x, each with its material's roughness, friction, drag
    /// layer and sinkage ([`crate::material`]).
    Trail(Trail),
}

fn default_start() -> f64 {
    1.0
}
fn default_platform() -> f64 {
    1.0
}
fn default_steps() -> usize {
    10
}
fn default_length() -> f64 {
    4.0
}
fn default_void() -> f64 {
    1.0
}
fn default_cell() -> f64 {
    0.1
}

/// Heights on a regular grid (row-major in x: `heights[ix + nx * iy]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Heightfield {
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// Grid spacing (m).
    pub resolution: f64,
    /// World (x, y) of sample (0, 0) (m).
    #[serde(default)]
    pub origin: [f64; 2],
    /// `nx · ny` heights (m).
    pub heights: Vec<f64>,
}

impl Heightfield {
    fn at(&self, ix: isize, iy: isize) -> f64 {
        let ix = ix.clamp(0, self.nx as isize - 1) as usize;
        let iy = iy.clamp(0, self.ny as isize - 1) as usize;
        self.heights[ix + self.nx * iy]
    }

    /// Bilinear height and gradient (dh/dx, dh/dy).
    fn sample(&self, x: f64, y: f64) -> (f64, f64, f64) {
        bilinear((x - self.origin[0]) / self.resolution, (y - self.origin[1]) / self.resolution, self.resolution, |i, j| self.at(i, j))
    }
}

/// Bilinear interpolation in grid units `(u, v)` of a lattice function; returns height and the
/// world gradient (`cell` m per grid unit).
#[inline]
fn bilinear(u: f64, v: f64, cell: f64, f: impl Fn(isize, isize) -> f64) -> (f64, f64, f64) {
    let (iu, iv) = (u.floor(), v.floor());
    let (fu, fv) = (u - iu, v - iv);
    let (i, j) = (iu as isize, iv as isize);
    let (h00, h10, h01, h11) = (f(i, j), f(i + 1, j), f(i, j + 1), f(i + 1, j + 1));
    let h = h00 * (1.0 - fu) * (1.0 - fv) + h10 * fu * (1.0 - fv) + h01 * (1.0 - fu) * fv + h11 * fu * fv;
    let dhu = (h10 - h00) * (1.0 - fv) + (h11 - h01) * fv;
    let dhv = (h01 - h00) * (1.0 - fu) + (h11 - h10) * fu;
    (h, dhu / cell, dhv / cell)
}

/// Deterministic lattice value in [0, 1) for rough terrain.
#[inline]
fn lattice(seed: u64, i: isize, j: isize) -> f64 {
    let k = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    let mut r = SplitMix64::new(k);
    r.uniform(0.0, 1.0)
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain::Flat { height: 0.0 }
    }
}

impl Terrain {
    /// Parses a TOML table (`type = "flat" | "incline" | "heightfield" | "stairs" | "plank_stairs" |
    /// "stepping_stones" | "gap" | "pit" | "step_up" | "rough"`), then validates it.
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        let t: Self = toml::from_str(text).map_err(|e| SimError::Toml(e.to_string()))?;
        t.validate()?;
        Ok(t)
    }

    /// Checks every field: finite, inside a physical range (lengths of at least 1 mm, heights
    /// and depths within 10 m, at most 100 000 steps, `start_x` within ±10 km), and a heightfield's `nx · ny` without overflow and equal
    /// to its number of heights. The error names the field, the value and what is allowed.
    pub fn validate(&self) -> Result<(), SimError> {
        fn check(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), SimError> {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(SimError::Config { field: format!("terrain.{field}"), reason: format!("{v} is outside [{lo}, {hi}]") })
            }
        }
        const LEN: (f64, f64) = (1e-3, 1e4);
        const H: f64 = 10.0;
        let steps = |n: usize| check("num_steps", n as f64, 1.0, 1e5);
        match self {
            Terrain::Flat { height } => check("height", *height, -1e6, 1e6),
            Terrain::Incline { angle } => check("angle", *angle, -1.5, 1.5),
            Terrain::Heightfield(h) => {
                let n = h.nx.checked_mul(h.ny).filter(|&n| n > 0 && n <= 100_000_000);
                if n != Some(h.heights.len()) {
                    return Err(SimError::Config { field: "terrain.heights".into(), reason: format!("has {} values; nx * ny = {} * {} must be in [1, 1e8] and equal to it", h.heights.len(), h.nx, h.ny) });
                }
                check("resolution", h.resolution, LEN.0, LEN.1)?;
                check("origin[0]", h.origin[0], -1e6, 1e6)?;
                check("origin[1]", h.origin[1], -1e6, 1e6)?;
                match h.heights.iter().position(|z| !(z.is_finite() && z.abs() <= 1e3)) {
                    Some(i) => Err(SimError::Config { field: format!("terrain.heights[{i}]"), reason: format!("{} is not a finite height within ±1000 m", h.heights[i]) }),
                    None => Ok(()),
                }
            }
            Terrain::Stairs { step_height, step_depth, start_x, num_steps } => {
                check("step_height", *step_height, -1.0, 1.0)?;
                check("step_depth", *step_depth, LEN.0, LEN.1)?;
                check("start_x", *start_x, -1e4, 1e4)?;
                steps(*num_steps)
            }
            Terrain::PlankStairs { step_height, step_depth, gap, start_x, num_steps } => {
                check("step_height", *step_height, 0.0, 1.0)?;
                check("step_depth", *step_depth, LEN.0, LEN.1)?;
                check("gap", *gap, 0.0, *step_depth * 0.9)?;
                check("start_x", *start_x, -1e4, 1e4)?;
                steps(*num_steps)
            }
            Terrain::PyramidStairs { step_height, step_depth, platform, num_steps } => {
                check("step_height", *step_height, -1.0, 1.0)?;
                check("step_depth", *step_depth, LEN.0, LEN.1)?;
                check("platform", *platform, 0.0, 1e4)?;
                steps(*num_steps)
            }
            Terrain::SteppingStones { stone_size, gap, start_x, length, depth } => {
                check("stone_size", *stone_size, LEN.0, LEN.1)?;
                check("gap", *gap, 0.0, LEN.1)?;
                check("start_x", *start_x, -1e4, 1e4)?;
                check("length", *length, LEN.0, 1e5)?;
                check("depth", *depth, 0.0, H)
            }
            Terrain::Gap { start_x, width, depth } => {
                check("start_x", *start_x, -1e4, 1e4)?;
                check("width", *width, LEN.0, LEN.1)?;
                check("depth", *depth, 0.0, H)
            }
            Terrain::Pit { start_x, length, depth } => {
                check("start_x", *start_x, -1e4, 1e4)?;
                check("length", *length, LEN.0, LEN.1)?;
                check("depth", *depth, 0.0, H)
            }
            Terrain::StepUp { start_x, height } => {
                check("start_x", *start_x, -1e4, 1e4)?;
                check("height", *height, -H, H)
            }
            Terrain::Rough { amplitude, cell_size, .. } => {
                check("amplitude", *amplitude, 0.0, H)?;
                check("cell_size", *cell_size, LEN.0, LEN.1)
            }
            Terrain::Trail(t) => t.validate(),
        }
    }

    /// True for piecewise-flat terrains with vertical faces (stairs, stones, gap, pit, step-up):
    /// spheres then also test the faces and edges around them ([`crate::contact`]).
    pub fn has_steps(&self) -> bool {
        matches!(self, Terrain::Stairs { .. } | Terrain::PlankStairs { .. } | Terrain::PyramidStairs { .. } | Terrain::SteppingStones { .. } | Terrain::Gap { .. } | Terrain::Pit { .. } | Terrain::StepUp { .. })
    }

    /// Ground height at world (x, y) (m).
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.height_gradient(x, y).0
    }

    /// Ground height (m) and its gradient (dh/dx, dh/dy) at world (x, y).
    pub fn height_gradient(&self, x: f64, y: f64) -> (f64, f64, f64) {
        match self {
            Terrain::Flat { height } => (*height, 0.0, 0.0),
            Terrain::Incline { angle } => {
                let s = angle.tan();
                (s * x, s, 0.0)
            }
            Terrain::Heightfield(h) => h.sample(x, y),
            Terrain::Stairs { step_height, step_depth, start_x, num_steps } => {
                if x < *start_x {
                    return (0.0, 0.0, 0.0);
                }
                let k = (((x - start_x) / step_depth).floor() as usize).saturating_add(1).min(*num_steps);
                (k as f64 * step_height, 0.0, 0.0)
            }
            Terrain::PlankStairs { step_height, step_depth, gap, start_x, num_steps } => {
                if x < *start_x {
                    return (0.0, 0.0, 0.0);
                }
                let u = (x - start_x) / step_depth;
                let k = (u.floor() as usize).saturating_add(1);
                if k > *num_steps {
                    return (*num_steps as f64 * step_height, 0.0, 0.0);
                }
                // the slot at the start of each run is open to the floor
                if (u - u.floor()) * step_depth < *gap { (0.0, 0.0, 0.0) } else { (k as f64 * step_height, 0.0, 0.0) }
            }
            Terrain::PyramidStairs { step_height, step_depth, platform, num_steps } => {
                let r = x.abs().max(y.abs()) - platform;
                if r < 0.0 {
                    return (0.0, 0.0, 0.0);
                }
                // saturating: `min_distance` probes faces at an infinite reach
                let k = ((r / step_depth).floor() as usize).saturating_add(1).min(*num_steps);
                (k as f64 * step_height, 0.0, 0.0)
            }
            Terrain::SteppingStones { stone_size, gap, start_x, length, depth } => {
                let dx = x - start_x;
                if dx < 0.0 || dx > *length {
                    return (0.0, 0.0, 0.0);
                }
                let pitch = stone_size + gap;
                // stones centred on y = 0 rows; the first stone starts at start_x
                let ux = dx.rem_euclid(pitch);
                let uy = (y + stone_size / 2.0).rem_euclid(pitch);
                if ux <= *stone_size && uy <= *stone_size { (0.0, 0.0, 0.0) } else { (-depth, 0.0, 0.0) }
            }
            Terrain::Gap { start_x, width, depth } => {
                if x >= *start_x && x < start_x + width { (-depth, 0.0, 0.0) } else { (0.0, 0.0, 0.0) }
            }
            Terrain::Pit { start_x, length, depth } => {
                if x >= *start_x && x < start_x + length { (-depth, 0.0, 0.0) } else { (0.0, 0.0, 0.0) }
            }
            Terrain::StepUp { start_x, height } => {
                if x >= *start_x { (*height, 0.0, 0.0) } else { (0.0, 0.0, 0.0) }
            }
            Terrain::Rough { amplitude, cell_size, seed } => {
                let (h, gx, gy) = bilinear(x / cell_size, y / cell_size, *cell_size, |i, j| lattice(*seed, i, j));
                (h * amplitude, gx * amplitude, gy * amplitude)
            }
            Terrain::Trail(t) => {
                let s = t.sample(x, y);
                (s.height, s.gradient.0, s.gradient.1)
            }
        }
    }

    /// Material properties at world (x, y) where the terrain has materials (trails): friction,
    /// drag layer and sinkage; `None` elsewhere (the simulator's friction applies).
    #[inline]
    pub fn surface_properties(&self, x: f64, _y: f64) -> Option<SurfaceProperties> {
        match self {
            Terrain::Trail(t) => Some(t.properties(x)),
            _ => None,
        }
    }

    /// Bounds (min, max) of the ground height (m) where they are known without a search (rough
    /// ground, trails, including a trail's visible surface): ray casts march only inside them.
    pub fn height_bounds(&self) -> Option<(f64, f64)> {
        match self {
            Terrain::Flat { height } => Some((*height, *height)),
            Terrain::Rough { amplitude, .. } => Some((0.0, *amplitude)),
            Terrain::Trail(t) => Some(t.height_bounds()),
            _ => None,
        }
    }

    /// Ground height (m) and unit upward normal at world (x, y).
    #[inline]
    pub fn height_normal(&self, x: f64, y: f64) -> (f64, Vec3) {
        let (h, gx, gy) = self.height_gradient(x, y);
        (h, Vec3::new(-gx, -gy, 1.0).normalize())
    }

    /// Unit upward normal at world (x, y).
    pub fn normal(&self, x: f64, y: f64) -> Vec3 {
        self.height_normal(x, y).1
    }

    /// Distance along the unit ray `origin + t · dir` to the first ground hit within
    /// `max_distance` (m): exact for flat ground, inclines and the piecewise-flat terrains
    /// ([`Terrain::raycast_exact`]); on heightfields and rough ground found by marching in
    /// `step` (m) increments and bisecting the crossing.
    pub fn raycast(&self, origin: &Vec3, dir: &Vec3, max_distance: f64, step: f64) -> Option<f64> {
        match self.raycast_exact(origin, dir, max_distance) {
            Ok(hit) => hit,
            Err(()) => self.raycast_marching(origin, dir, max_distance, step),
        }
    }

    /// The exact ray cast where the terrain allows one: a plane for flat ground and inclines;
    /// for piecewise-flat terrains a walk over the cells between the lines where the height can
    /// change (risers, ring edges, stone and trench edges), testing each cell's flat top and its
    /// vertical faces. `Err(())` for heightfields, rough ground and trails.
    pub fn raycast_exact(&self, origin: &Vec3, dir: &Vec3, max_distance: f64) -> Result<Option<f64>, ()> {
        let plane = |z0: f64, slope: f64| {
            // p_z(t) = slope · p_x(t) + z0
            let f0 = origin.z - slope * origin.x - z0;
            if f0 <= 0.0 {
                return Some(0.0);
            }
            let df = dir.z - slope * dir.x;
            if df >= 0.0 {
                return None;
            }
            Some(-f0 / df).filter(|t| *t <= max_distance)
        };
        match self {
            Terrain::Flat { height } => Ok(plane(*height, 0.0)),
            Terrain::Incline { angle } => Ok(plane(0.0, angle.tan())),
            Terrain::Heightfield(_) | Terrain::Rough { .. } | Terrain::Trail(_) => Err(()),
            _ => Ok(self.raycast_cells(origin, dir, max_distance)),
        }
    }

    /// Distance along the ray from parameter `t` to the next line where the height of a
    /// piecewise-flat terrain can change (infinite if none).
    fn next_edge(&self, origin: &Vec3, dir: &Vec3, t: f64) -> f64 {
        let (x, y) = (origin.x + dir.x * t, origin.y + dir.y * t);
        let mut best = f64::INFINITY;
        let mut line = |coord: f64, d: f64, at: f64| {
            // a line at `at` along a coordinate moving with rate d
            if d != 0.0 {
                let dt = (at - coord) / d;
                if dt > 1e-12 && dt < best {
                    best = dt;
                }
            }
        };
        // lines a + k·p for k in [k0, k1]: the nearest ones on either side of `coord`
        let family = |line: &mut dyn FnMut(f64, f64, f64), coord: f64, d: f64, a: f64, p: f64, k0: f64, k1: f64| {
            if d == 0.0 || k1 < k0 {
                return;
            }
            let k = ((coord - a) / p).floor();
            for kk in [k - 1.0, k, k + 1.0, k + 2.0] {
                if kk >= k0 && kk <= k1 {
                    line(coord, d, a + kk * p);
                }
            }
            line(coord, d, a + k0 * p);
            line(coord, d, a + k1 * p);
        };
        match self {
            Terrain::Stairs { step_depth, start_x, num_steps, .. } => family(&mut line, x, dir.x, *start_x, *step_depth, 0.0, (*num_steps - 1) as f64),
            Terrain::PlankStairs { step_depth, gap, start_x, num_steps, .. } => {
                let n = *num_steps as f64;
                family(&mut line, x, dir.x, *start_x, *step_depth, 0.0, n);
                family(&mut line, x, dir.x, start_x + gap, *step_depth, 0.0, n - 1.0);
            }
            Terrain::PyramidStairs { step_depth, platform, num_steps, .. } => {
                let n = (*num_steps - 1) as f64;
                family(&mut line, x, dir.x, *platform, *step_depth, 0.0, n);
                family(&mut line, x, dir.x, -*platform, -*step_depth, 0.0, n);
                family(&mut line, y, dir.y, *platform, *step_depth, 0.0, n);
                family(&mut line, y, dir.y, -*platform, -*step_depth, 0.0, n);
            }
            Terrain::SteppingStones { stone_size, gap, start_x, length, .. } => {
                let pitch = stone_size + gap;
                let kmax = (length / pitch).ceil();
                family(&mut line, x, dir.x, *start_x, pitch, 0.0, kmax);
                family(&mut line, x, dir.x, start_x + stone_size, pitch, 0.0, kmax);
                line(x, dir.x, start_x + length);
                family(&mut line, y, dir.y, -stone_size / 2.0, pitch, -1e9, 1e9);
                family(&mut line, y, dir.y, stone_size / 2.0, pitch, -1e9, 1e9);
            }
            Terrain::Gap { start_x, width, .. } => {
                line(x, dir.x, *start_x);
                line(x, dir.x, start_x + width);
            }
            Terrain::Pit { start_x, length, .. } => {
                line(x, dir.x, *start_x);
                line(x, dir.x, start_x + length);
            }
            Terrain::StepUp { start_x, .. } => line(x, dir.x, *start_x),
            _ => {}
        }
        best
    }

    /// The cell walk of [`Terrain::raycast_exact`] for piecewise-flat terrains.
    fn raycast_cells(&self, origin: &Vec3, dir: &Vec3, max_distance: f64) -> Option<f64> {
        let mut t = 0.0;
        // the cell count along any ray of a bounded terrain is small; the cap guards only
        // against a ray grazing along a line forever
        for _ in 0..100_000 {
            let t1 = (t + self.next_edge(origin, dir, t)).min(max_distance);
            let mid = origin + dir * (0.5 * (t + t1));
            let h = self.height(mid.x, mid.y);
            let z = origin.z + dir.z * t;
            if z <= h {
                // below this cell's top where the ray enters it: the face (or the start point)
                return Some(t);
            }
            if dir.z < 0.0 {
                let th = t + (h - z) / dir.z;
                if th <= t1 {
                    return Some(th);
                }
            }
            if t1 >= max_distance {
                return None;
            }
            t = t1;
        }
        None
    }

    /// Ray cast by marching in `step` (m) increments and bisecting the crossing (any terrain;
    /// misses features thinner than `step`). Where [`Terrain::height_bounds`] are known the march
    /// covers only the part of the ray inside them.
    pub fn raycast_marching(&self, origin: &Vec3, dir: &Vec3, max_distance: f64, step: f64) -> Option<f64> {
        march(origin, dir, max_distance, step, 0.0, 0.0, self.height_bounds(), |x, y| self.height(x, y))
    }

    /// The height of the surface a camera sees (m): the ground plus a trail's sinkage (mud).
    #[inline]
    pub fn visible_height(&self, x: f64, y: f64) -> f64 {
        self.height(x, y) + self.surface_properties(x, y).map_or(0.0, |p| p.sinkage)
    }
}

/// Marches the ray `origin + t · dir` against the height function `h` in steps of
/// `step + growth · t` (a step that grows with distance keeps pace with a pixel's footprint)
/// and bisects the first crossing to `tolerance` (at most 40 halvings; 0 = all 40); with
/// `bounds = (lo, hi)` of `h` only the stretch of the ray between the planes z = hi and z = lo
/// is marched (no crossing above hi; one is certain below lo).
#[allow(clippy::too_many_arguments, reason = "the ray, the stepping rule and the height field")]
pub(crate) fn march(origin: &Vec3, dir: &Vec3, max_distance: f64, step: f64, growth: f64, tolerance: f64, bounds: Option<(f64, f64)>, h: impl Fn(f64, f64) -> f64) -> Option<f64> {
    let above = |t: f64| {
        let p = origin + dir * t;
        p.z - h(p.x, p.y)
    };
    if above(0.0) <= 0.0 {
        return Some(0.0);
    }
    let (mut t0, mut t_end) = (0.0, max_distance);
    if let Some((lo, hi)) = bounds {
        if dir.z >= 0.0 && origin.z > hi {
            return None;
        }
        if dir.z < 0.0 {
            t0 = ((origin.z - hi) / -dir.z).max(0.0);
            t_end = t_end.min((origin.z - lo) / -dir.z + step);
        }
    }
    let step = step.max(1e-4);
    while t0 < t_end {
        let t1 = (t0 + step + growth * t0).min(t_end);
        if above(t1) <= 0.0 {
            let (mut lo, mut hi) = (t0, t1);
            for _ in 0..40 {
                if hi - lo <= tolerance {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if above(mid) > 0.0 { lo = mid } else { hi = mid }
            }
            return Some(hi);
        }
        t0 = t1;
    }
    None
}
