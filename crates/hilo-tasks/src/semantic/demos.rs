//! Demonstrations (the thesis's 40 minutes of teleoperation): a simulated operator who knows
//! the terrain ahead commands, at every 3 Hz decision, a speed near the safe maximum of the
//! classes in the ground region ahead (the safe-speed sweep's table less a margin, averaged over
//! the region), with a human's lag (first order) and unsteadiness (a slow random walk); the
//! camera frame of that moment and the commanded speed are one demonstration sample.

use super::perception::PerceptionConfig;
use super::skill::GaitSelector;
use super::walker::{SkillWalker, WalkerConfig};
use crate::error::TaskError;
use hilo_model::config::SplitMix64;
use hilo_sim::{ColourJitter, RgbCamera, Terrain, TerrainClass, Trail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Safe maximum speed per class (m/s), from the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafeSpeeds(pub Vec<(TerrainClass, f64)>);

impl SafeSpeeds {
    /// The safe speed of `class` (0.5 m/s, the slowest skill, when the sweep lacks it).
    pub fn of(&self, class: TerrainClass) -> f64 {
        self.0.iter().find(|(c, _)| *c == class).map_or(0.5, |(_, v)| *v)
    }
}

/// The operator.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OperatorConfig {
    /// Margin below the safe maximum (m/s).
    pub margin: f64,
    /// Time constant of the operator's response (s).
    pub lag: f64,
    /// Standard deviation of the operator's unsteadiness (m/s, stationary).
    pub noise: f64,
    /// Speed range of the skills (m/s).
    pub range: [f64; 2],
}

impl Default for OperatorConfig {
    fn default() -> Self {
        OperatorConfig { margin: 0.2, lag: 0.6, noise: 0.05, range: [0.5, 1.5] }
    }
}

/// The operator's state.
pub struct Operator {
    cfg: OperatorConfig,
    speed: f64,
    wander: f64,
    rng: SplitMix64,
}

/// The speed the region ahead of `x` calls for: the mean over 11 points 0.5–1.5 m ahead of the
/// safe speed of each point's class, less `margin`, clamped to `range`.
pub fn region_target(trail: &Trail, x: f64, safe: &SafeSpeeds, margin: f64, range: [f64; 2]) -> f64 {
    let v: f64 = (0..11).map(|i| safe.of(trail.class_at(x + 0.5 + 0.1 * i as f64))).sum::<f64>() / 11.0;
    (v - margin).clamp(range[0], range[1])
}

impl Operator {
    /// An operator starting at the slowest speed.
    pub fn new(cfg: OperatorConfig, seed: u64) -> Self {
        Operator { speed: cfg.range[0], wander: 0.0, rng: SplitMix64::new(seed), cfg }
    }

    /// The command after `dt` s looking at the trail from base x.
    pub fn command(&mut self, trail: &Trail, x: f64, safe: &SafeSpeeds, dt: f64) -> f64 {
        let target = region_target(trail, x, safe, self.cfg.margin, self.cfg.range);
        let a = 1.0 - (-dt / self.cfg.lag.max(1e-3)).exp();
        self.speed += a * (target - self.speed);
        // Ornstein–Uhlenbeck unsteadiness with a 3 s correlation time
        let rho = (-dt / 3.0f64).exp();
        let g = (-2.0 * self.rng.uniform(1e-12, 1.0).ln()).sqrt() * (std::f64::consts::TAU * self.rng.uniform(0.0, 1.0)).cos();
        self.wander = rho * self.wander + (1.0 - rho * rho).sqrt() * self.cfg.noise * g;
        (self.speed + self.wander).clamp(self.cfg.range[0], self.cfg.range[1])
    }
}

/// The lighting of the robot's camera over one recording or run, drawn once per run (frames
/// add only pixel noise). Default brightness 0.95–1.05 and white balance ±0.02: the robot's
/// camera runs auto exposure and auto white balance (the D435i's default), which leave a
/// residual between sessions; the pre-training images span a whole dataset's lighting
/// instead ([`super::perception::ImageConditions`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SessionLighting {
    /// Brightness gain range.
    pub brightness: [f64; 2],
    /// Each channel's gain is 1 ± up to this.
    pub white_balance: f64,
}

impl Default for SessionLighting {
    fn default() -> Self {
        SessionLighting { brightness: [0.95, 1.05], white_balance: 0.02 }
    }
}

impl SessionLighting {
    /// One run's colour jitter.
    pub fn sample(&self, rng: &mut SplitMix64) -> ColourJitter {
        ColourJitter::sample_in(rng, self.brightness, self.white_balance)
    }

    /// Checks 0 < low <= high brightness and white balance in [0, 1); `field` names the key.
    pub fn validate(&self, field: &str) -> Result<(), TaskError> {
        let b = self.brightness;
        if !(b[0] > 0.0 && b[0] <= b[1] && b[1].is_finite()) || !(0.0..1.0).contains(&self.white_balance) {
            return Err(TaskError::Invalid(format!("{field}: brightness {b:?} must be 0 < low <= high and white_balance {} in [0, 1)", self.white_balance)));
        }
        Ok(())
    }
}

/// Recorded demonstrations.
#[derive(Debug, Clone, Default)]
pub struct DemoSet {
    /// Camera frames `[n, 3, H, W]`.
    pub images: Vec<f32>,
    /// Rendered class labels of each frame `[n, H, W]` (to measure the pre-trained network on
    /// the robot's own images).
    pub labels: Vec<u8>,
    /// Commanded speed of each frame (m/s).
    pub speeds: Vec<f32>,
    /// Class under the middle of the ground region of each frame.
    pub classes: Vec<TerrainClass>,
    /// Falls or stalls during the recording.
    pub failures: usize,
    /// Simulated seconds recorded.
    pub seconds: f64,
}

/// Settings of a recording.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemoConfig {
    /// Minutes of walking in all (thesis: 40, 7 239 frames).
    pub minutes: f64,
    /// Trails (one walker each, in parallel).
    pub trails: usize,
    /// The operator.
    pub operator: OperatorConfig,
    /// The camera's lighting, drawn once per trail (a session outdoors).
    pub lighting: SessionLighting,
    /// Seed of the trails and noise.
    pub seed: u64,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig { minutes: 40.0, trails: 8, operator: OperatorConfig::default(), lighting: SessionLighting::default(), seed: 1 }
    }
}

/// Walks `trails` random trails of the training classes under the operator and records a frame
/// and the command at each decision.
pub fn record(cfg: &DemoConfig, trails: &[Trail], safe: &SafeSpeeds, perception: &PerceptionConfig, walker: &WalkerConfig, selector: &GaitSelector) -> Result<DemoSet, TaskError> {
    if trails.is_empty() || cfg.minutes.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(TaskError::Invalid("demonstrations need trails and minutes > 0".into()));
    }
    cfg.lighting.validate("demos.lighting")?;
    let seconds_each = cfg.minutes * 60.0 / trails.len() as f64;
    let parts: Vec<Result<DemoSet, TaskError>> = trails
        .par_iter()
        .enumerate()
        .map(|(k, trail)| {
            let seed = cfg.seed.wrapping_mul(31).wrapping_add(k as u64);
            let cam = RgbCamera::new(perception.camera);
            let px = cam.pixels();
            let mut rng = SplitMix64::new(seed ^ 0xC0FFEE);
            let jitter = cfg.lighting.sample(&mut rng);
            let mut w = SkillWalker::new(walker, trail, 0.0, seed)?;
            let mut op = Operator::new(cfg.operator.clone(), seed);
            let terrain = Terrain::Trail(trail.clone());
            let mut set = DemoSet::default();
            let dt = w.decision_dt();
            let t0 = w.time();
            while w.time() - t0 < seconds_each && w.position().x < trail.end_x() - 3.0 {
                let x = w.position().x;
                let speed = op.command(trail, x, safe, dt);
                let start = set.images.len();
                set.images.resize(start + 3 * px, 0.0);
                let lstart = set.labels.len();
                set.labels.resize(lstart + px, 0);
                cam.render(&terrain, &w.position(), &w.rotation(), &jitter, Some(&mut rng), &mut set.images[start..], &mut set.labels[lstart..]);
                set.speeds.push(speed as f32);
                set.classes.push(trail.class_at(x + 1.0));
                w.set_skill(selector.skill(speed));
                if w.walk(dt, |_| {}).is_some() {
                    set.failures += 1;
                    w.reset_at(x)?;
                }
            }
            set.seconds = w.time() - t0;
            Ok(set)
        })
        .collect();
    let mut all = DemoSet::default();
    for p in parts {
        let p = p?;
        all.images.extend_from_slice(&p.images);
        all.labels.extend_from_slice(&p.labels);
        all.speeds.extend_from_slice(&p.speeds);
        all.classes.extend_from_slice(&p.classes);
        all.failures += p.failures;
        all.seconds += p.seconds;
    }
    Ok(all)
}
