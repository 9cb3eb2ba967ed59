//! Terrain materials and trails (the chapter-7 off-road terrains): a [`TerrainClass`] gives the
//! ground of a region a semantic class and the physical properties that decide how fast a robot
//! can walk on it, and a [`Trail`] strings classes together along +x.
//!
//! A [`Material`] is four effects, each a simple, deterministic stand-in for what makes a real
//! surface slow:
//! - **friction**: the Coulomb coefficient of contacts on it (replaces `SimConfig::friction`);
//! - **roughness**: two layers of value noise (amplitude, cell size), zero mean, summed onto the
//!   firm ground: fine grain (gravel, pebbles) and large bumps (rock);
//! - **drag layer**: vegetation or mud of thickness `layer` above the firm ground in which a
//!   collision sphere feels a drag force `−drag · s · |v| v` (N, world), `s ∈ [0, 1]` the immersed
//!   fraction of the layer below the sphere's bottom, `v` the velocity of its centre — grass
//!   catching a swinging foot, mud sucking at it; quadratic in the speed like the drag of
//!   vegetation on a fast limb (so fast swings suffer most);
//! - **sinkage**: the visible surface (what the camera sees) lies `sinkage` above the firm
//!   ground the feet stand on (mud: the foot sinks in until it finds a firm bottom).
//!
//! The values are hilo's own (no public source gives them for a simulator); they were set so
//! that the safe-speed sweep of thesis Fig. 7.8b comes out with the thesis's ordering (see
//! docs/semantic_skills.md for the sweep that checks them). Colours are the means of the class
//! textures the RGB camera draws.
//!
//! Between two segments of a trail the height, the physical properties and the drawn class
//! blend over `transition` metres (a smoothstep), so there is no step in the ground.

use hilo_model::config::SplitMix64;
use serde::{Deserialize, Serialize};

/// Semantic class of a terrain region (the RUGD-style classes of thesis chapter 7; `moss`,
/// `mulch` and `dirt` are held out of demonstrations and pre-training for generalisation tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerrainClass {
    /// Flat, high friction.
    Asphalt,
    /// Fine loose stones: small roughness, lower friction.
    Gravel,
    /// Larger loose stones: roughness at two scales.
    Pebbles,
    /// Large bumps.
    Rock,
    /// Low vegetation dragging on the feet.
    ShallowGrass,
    /// High vegetation dragging on the feet and the lower legs, over uneven ground it hides
    /// (what makes it unsafe at speed: a blind gait steps onto unseen bumps).
    DeepGrass,
    /// Soft ground: the feet sink in, low friction, strong drag.
    Mud,
    /// Held out: a thin soft slippery layer.
    Moss,
    /// Held out: wood chips, small roughness and a soft layer.
    Mulch,
    /// Held out: packed earth, mild roughness.
    Dirt,
}

/// Number of terrain classes; class indices are `0..NUM_CLASSES` in [`TerrainClass::ALL`] order.
pub const NUM_CLASSES: usize = 10;

/// Physical and visual properties of a class (see the module doc for the model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Coulomb friction coefficient of contacts.
    pub friction: f64,
    /// Roughness layers: (peak-to-peak amplitude m, cell size m), zero-mean value noise each.
    pub roughness: [(f64, f64); 2],
    /// Quadratic drag coefficient in the layer (N·s²/m² per collision sphere).
    pub drag: f64,
    /// Thickness of the drag layer above the firm ground (m).
    pub layer: f64,
    /// Height of the visible surface above the firm ground (m).
    pub sinkage: f64,
    /// Mean colour of the texture, linear RGB in [0, 1].
    pub colour: [f32; 3],
    /// Texture contrast: standard deviation of the brightness variation.
    pub contrast: f32,
    /// Texture grain: size of the texture's cells (m).
    pub grain: f64,
}

impl TerrainClass {
    /// Every class, in index order.
    pub const ALL: [TerrainClass; NUM_CLASSES] = [
        TerrainClass::Asphalt,
        TerrainClass::Gravel,
        TerrainClass::Pebbles,
        TerrainClass::Rock,
        TerrainClass::ShallowGrass,
        TerrainClass::DeepGrass,
        TerrainClass::Mud,
        TerrainClass::Moss,
        TerrainClass::Mulch,
        TerrainClass::Dirt,
    ];

    /// Classes seen in pre-training and demonstrations (the others are held out).
    pub const TRAINING: [TerrainClass; 7] = [
        TerrainClass::Asphalt,
        TerrainClass::Gravel,
        TerrainClass::Pebbles,
        TerrainClass::Rock,
        TerrainClass::ShallowGrass,
        TerrainClass::DeepGrass,
        TerrainClass::Mud,
    ];

    /// Index in [`TerrainClass::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The class of an index; `None` past the last.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// Snake-case name (as in TOML).
    pub fn name(self) -> &'static str {
        match self {
            TerrainClass::Asphalt => "asphalt",
            TerrainClass::Gravel => "gravel",
            TerrainClass::Pebbles => "pebbles",
            TerrainClass::Rock => "rock",
            TerrainClass::ShallowGrass => "shallow_grass",
            TerrainClass::DeepGrass => "deep_grass",
            TerrainClass::Mud => "mud",
            TerrainClass::Moss => "moss",
            TerrainClass::Mulch => "mulch",
            TerrainClass::Dirt => "dirt",
        }
    }

    /// The class named `name` (snake case).
    pub fn by_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether the class is held out of training.
    pub fn held_out(self) -> bool {
        !Self::TRAINING.contains(&self)
    }

    /// The built-in material of the class (hilo's values, module doc).
    pub fn material(self) -> Material {
        let m = |friction, roughness, drag, layer, sinkage, colour, contrast, grain| Material { friction, roughness, drag, layer, sinkage, colour, contrast, grain };
        match self {
            TerrainClass::Asphalt => m(0.9, [(0.002, 0.05), (0.0, 1.0)], 0.0, 0.0, 0.0, [0.30, 0.30, 0.32], 0.06, 0.02),
            TerrainClass::Gravel => m(0.3, [(0.05, 0.10), (0.03, 0.035)], 0.0, 0.0, 0.0, [0.55, 0.52, 0.47], 0.22, 0.015),
            TerrainClass::Pebbles => m(0.45, [(0.06, 0.2), (0.025, 0.06)], 0.0, 0.0, 0.0, [0.62, 0.58, 0.50], 0.30, 0.04),
            TerrainClass::Rock => m(0.5, [(0.11, 0.4), (0.03, 0.12)], 0.0, 0.0, 0.0, [0.45, 0.42, 0.40], 0.25, 0.15),
            TerrainClass::ShallowGrass => m(0.55, [(0.025, 0.25), (0.0, 1.0)], 20.0, 0.08, 0.0, [0.30, 0.55, 0.20], 0.15, 0.03),
            TerrainClass::DeepGrass => m(0.5, [(0.09, 0.3), (0.025, 0.08)], 15.0, 0.2, 0.0, [0.22, 0.42, 0.12], 0.20, 0.06),
            TerrainClass::Mud => m(0.2, [(0.02, 0.5), (0.0, 1.0)], 40.0, 0.06, 0.06, [0.35, 0.25, 0.15], 0.10, 0.2),
            TerrainClass::Moss => m(0.4, [(0.015, 0.3), (0.0, 1.0)], 5.0, 0.04, 0.01, [0.35, 0.50, 0.25], 0.12, 0.08),
            TerrainClass::Mulch => m(0.5, [(0.035, 0.12), (0.0, 1.0)], 8.0, 0.06, 0.02, [0.50, 0.33, 0.18], 0.25, 0.02),
            TerrainClass::Dirt => m(0.55, [(0.025, 0.3), (0.01, 0.05)], 0.0, 0.0, 0.0, [0.48, 0.38, 0.28], 0.12, 0.05),
        }
    }
}

/// One stretch of a trail.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrailSegment {
    /// Class of the ground.
    pub class: TerrainClass,
    /// Length along x (m).
    pub length: f64,
}

/// Segments of classes along +x from `start_x` (the first class also extends before it, the
/// last after the end); infinite across y.
///
/// ```
/// let t = hilo_sim::Terrain::from_toml(r#"
/// type = "trail"
/// segments = [{ class = "asphalt", length = 5.0 }, { class = "rock", length = 5.0 }]
/// "#).unwrap();
/// let hilo_sim::Terrain::Trail(trail) = &t else { unreachable!() };
/// assert_eq!(trail.length(), 10.0);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trail {
    /// Segments in order along +x.
    pub segments: Vec<TrailSegment>,
    /// x where the first segment starts (m).
    #[serde(default)]
    pub start_x: f64,
    /// Length of the blend between two segments (m).
    #[serde(default = "default_transition")]
    pub transition: f64,
    /// Seed of the roughness and texture noise.
    #[serde(default)]
    pub seed: u64,
}

fn default_transition() -> f64 {
    0.5
}

/// The ground and its properties at one point of a trail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailSample {
    /// Firm ground height (m).
    pub height: f64,
    /// Gradient of the firm ground (dh/dx, dh/dy).
    pub gradient: (f64, f64),
    /// The class before and after the nearest boundary, and the weight of the second (0 away
    /// from a transition).
    pub mix: (TerrainClass, TerrainClass, f64),
}

/// Blended physical properties at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceProperties {
    /// Friction coefficient.
    pub friction: f64,
    /// Drag coefficient (N·s²/m²).
    pub drag: f64,
    /// Drag layer thickness (m).
    pub layer: f64,
    /// Visible-surface height above the firm ground (m).
    pub sinkage: f64,
}

/// Deterministic lattice value in [−0.5, 0.5) of layer `layer` of class `class`.
#[inline]
fn lattice(seed: u64, class: usize, layer: usize, i: isize, j: isize) -> f64 {
    let k = seed ^ ((class * 2 + layer) as u64 + 1).wrapping_mul(0xD6E8_FEB8_6659_FD93) ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    SplitMix64::new(k).uniform(-0.5, 0.5)
}

/// Smooth value noise (bilinear between lattice values with a smoothstep weight, so the
/// gradient is continuous): value and world gradient.
#[inline]
pub(crate) fn value_noise(x: f64, y: f64, cell: f64, f: impl Fn(isize, isize) -> f64) -> (f64, f64, f64) {
    let (u, v) = (x / cell, y / cell);
    let (iu, iv) = (u.floor(), v.floor());
    let (fu, fv) = (u - iu, v - iv);
    let (su, sv) = (fu * fu * (3.0 - 2.0 * fu), fv * fv * (3.0 - 2.0 * fv));
    let (dsu, dsv) = (6.0 * fu * (1.0 - fu), 6.0 * fv * (1.0 - fv));
    let (i, j) = (iu as isize, iv as isize);
    let (h00, h10, h01, h11) = (f(i, j), f(i + 1, j), f(i, j + 1), f(i + 1, j + 1));
    let h = h00 * (1.0 - su) * (1.0 - sv) + h10 * su * (1.0 - sv) + h01 * (1.0 - su) * sv + h11 * su * sv;
    let dhu = ((h10 - h00) * (1.0 - sv) + (h11 - h01) * sv) * dsu;
    let dhv = ((h01 - h00) * (1.0 - su) + (h11 - h10) * su) * dsv;
    (h, dhu / cell, dhv / cell)
}

impl Trail {
    /// Total length of the segments (m).
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| s.length).sum()
    }

    /// x where the trail ends (m).
    pub fn end_x(&self) -> f64 {
        self.start_x + self.length()
    }

    /// Checks the segments (at least one, lengths in [transition, 10 km]) and the transition
    /// ([0, 10] m); the error names the field.
    pub fn validate(&self) -> Result<(), crate::SimError> {
        let bad = |field: String, reason: String| Err(crate::SimError::Config { field, reason });
        if self.segments.is_empty() {
            return bad("terrain.segments".into(), "needs at least one segment".into());
        }
        if !(self.transition.is_finite() && (0.0..=10.0).contains(&self.transition)) {
            return bad("terrain.transition".into(), format!("{} is outside [0, 10] m", self.transition));
        }
        if !(self.start_x.is_finite() && self.start_x.abs() <= 1e4) {
            return bad("terrain.start_x".into(), format!("{} is outside [-1e4, 1e4]", self.start_x));
        }
        for (i, s) in self.segments.iter().enumerate() {
            if !(s.length.is_finite() && s.length >= self.transition.max(1e-3) && s.length <= 1e4) {
                return bad(format!("terrain.segments[{i}].length"), format!("{} is outside [{}, 1e4] m (at least the transition)", s.length, self.transition.max(1e-3)));
            }
        }
        Ok(())
    }

    /// The segment index at `x` and the blend towards the neighbour: (before, after, weight of
    /// `after`), the two equal away from a boundary.
    fn locate(&self, x: f64) -> (usize, usize, f64, f64) {
        let n = self.segments.len();
        let half = 0.5 * self.transition;
        let mut end = self.start_x;
        for i in 0..n {
            end += self.segments[i].length;
            if x < end || i + 1 == n {
                // blend with the next segment near this segment's end, with the previous near its start
                let start = end - self.segments[i].length;
                if i + 1 < n && half > 0.0 && x > end - half {
                    let (w, dw) = smoothstep((x - (end - half)) / self.transition);
                    return (i, i + 1, w, dw / self.transition);
                }
                if i > 0 && half > 0.0 && x < start + half {
                    let (w, dw) = smoothstep((x - (start - half)) / self.transition);
                    return (i - 1, i, w, dw / self.transition);
                }
                return (i, i, 0.0, 0.0);
            }
        }
        unreachable!("a trail has at least one segment")
    }

    /// Firm ground height of one class at (x, y) and its gradient.
    fn class_height(&self, class: TerrainClass, x: f64, y: f64) -> (f64, f64, f64) {
        let m = class.material();
        let (mut h, mut gx, mut gy) = (0.0, 0.0, 0.0);
        for (layer, &(amp, cell)) in m.roughness.iter().enumerate() {
            if amp > 0.0 {
                let (v, vx, vy) = value_noise(x, y, cell, |i, j| lattice(self.seed, class.index(), layer, i, j));
                h += amp * v;
                gx += amp * vx;
                gy += amp * vy;
            }
        }
        (h, gx, gy)
    }

    /// Height, gradient and class mix at (x, y).
    pub fn sample(&self, x: f64, y: f64) -> TrailSample {
        let (a, b, w, dw) = self.locate(x);
        let (ca, cb) = (self.segments[a].class, self.segments[b].class);
        let (ha, gxa, gya) = self.class_height(ca, x, y);
        if a == b {
            return TrailSample { height: ha, gradient: (gxa, gya), mix: (ca, cb, 0.0) };
        }
        let (hb, gxb, gyb) = self.class_height(cb, x, y);
        let height = (1.0 - w) * ha + w * hb;
        let gradient = ((1.0 - w) * gxa + w * gxb + dw * (hb - ha), (1.0 - w) * gya + w * gyb);
        TrailSample { height, gradient, mix: (ca, cb, w) }
    }

    /// The class at x (the heavier of a blend).
    pub fn class_at(&self, x: f64) -> TerrainClass {
        let (a, b, w, _) = self.locate(x);
        self.segments[if w < 0.5 { a } else { b }].class
    }

    /// Blended friction, drag, layer and sinkage at x.
    pub fn properties(&self, x: f64) -> SurfaceProperties {
        let (a, b, w, _) = self.locate(x);
        let (ma, mb) = (self.segments[a].class.material(), self.segments[b].class.material());
        let lerp = |p: f64, q: f64| (1.0 - w) * p + w * q;
        SurfaceProperties { friction: lerp(ma.friction, mb.friction), drag: lerp(ma.drag, mb.drag), layer: lerp(ma.layer, mb.layer), sinkage: lerp(ma.sinkage, mb.sinkage) }
    }

    /// Bounds (min, max) of the firm ground height and of the visible surface over the whole
    /// trail (m): each roughness layer stays within ±amplitude / 2.
    pub fn height_bounds(&self) -> (f64, f64) {
        let mut amp: f64 = 0.0;
        let mut sink: f64 = 0.0;
        for s in &self.segments {
            let m = s.class.material();
            amp = amp.max(m.roughness.iter().map(|r| r.0).sum::<f64>());
            sink = sink.max(m.sinkage);
        }
        (-0.5 * amp, 0.5 * amp + sink)
    }
}

/// Smoothstep on [0, 1] (clamped) and its derivative.
#[inline]
fn smoothstep(t: f64) -> (f64, f64) {
    let t = t.clamp(0.0, 1.0);
    (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t))
}
