//! A terrain curriculum in the style of legged_gym's terrain grid: each environment keeps one
//! terrain *type* (its column, drawn by the configured proportions from its index) and moves
//! through difficulty *levels* (rows); the terrain of a (type, level) is one of hilo-sim's
//! analytic terrains centred on the spawn point, so every environment can hold its own without
//! sharing a large heightfield. Promotion and demotion rules live with the task (they depend on
//! what the task measures), the level → terrain map lives here.

use crate::error::TaskError;
use hilo_sim::Terrain;
use serde::{Deserialize, Serialize};

/// Terrain types of the curriculum, in column order.
pub const TERRAIN_TYPES: [&str; 5] = ["flat", "rough", "slope", "stairs_up", "stairs_down"];

/// Curriculum settings (`[task.terrain]`). Difficulty d = level / (levels − 1) ∈ [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainCurriculum {
    /// Off: every environment on flat ground.
    pub enabled: bool,
    /// Difficulty levels (legged_gym 10).
    pub levels: usize,
    /// Highest level a new environment starts at (legged_gym `max_init_terrain_level` 5).
    pub max_init_level: usize,
    /// Share of environments per type, in [`TERRAIN_TYPES`] order (need not sum to 1).
    pub proportions: [f64; 5],
    /// Rough ground: peak-to-peak amplitude at d = 0 and d = 1, m.
    pub rough_amplitude: [f64; 2],
    /// Slope angle at d = 0 and d = 1, rad (the plane rises along +x).
    pub slope: [f64; 2],
    /// Stair rise at d = 0 and d = 1, m.
    pub step_height: [f64; 2],
    /// Stair run, m.
    pub step_depth: f64,
}

impl Default for TerrainCurriculum {
    fn default() -> Self {
        // legged_gym: slopes up to 0.4 rad, stairs 0.05 + 0.18 d, run 0.31 m, rough ±5 cm;
        // here scaled to the Go1 (the rough target is 10 cm stairs and 15° slopes):
        // stairs 0.02 → 0.14 m, slopes 0 → 0.35 rad, rough 1 → 8 cm
        TerrainCurriculum { enabled: false, levels: 10, max_init_level: 3, proportions: [0.1, 0.2, 0.2, 0.3, 0.2], rough_amplitude: [0.01, 0.08], slope: [0.0, 0.35], step_height: [0.02, 0.14], step_depth: 0.3 }
    }
}

/// The column (terrain type) of environment `index` when the types share the index range in
/// `proportions` (need not sum to 1; legged_gym's column assignment): a fixed golden-ratio stride
/// over [0, 1) spreads the types evenly over any number of environments.
pub fn column_by_proportion(index: usize, proportions: &[f64]) -> usize {
    let total: f64 = proportions.iter().sum();
    let u = ((index as f64) * 0.618_033_988_749_895).fract() * total;
    let mut acc = 0.0;
    for (k, p) in proportions.iter().enumerate() {
        acc += p;
        if u < acc {
            return k;
        }
    }
    proportions.len() - 1
}

/// Difficulty d = level / (levels − 1) ∈ [0, 1] of `level` (1 with a single level).
pub fn difficulty(levels: usize, level: usize) -> f64 {
    if levels > 1 { level.min(levels - 1) as f64 / (levels - 1) as f64 } else { 1.0 }
}

/// The distance rule of terrain curricula (legged_gym, JC): the level after an episode at
/// `level` that covered `walked` m — one up above `promote_above`, one down below
/// `demote_below`, a random level once past the top of `levels`; 0 when `enabled` is off.
pub fn distance_rule(enabled: bool, levels: usize, level: usize, walked: f64, promote_above: f64, demote_below: f64, rng: &mut hilo_learn::rng::Rng) -> usize {
    if !enabled {
        0
    } else if walked > promote_above {
        if level + 1 >= levels { rng.below(levels) } else { level + 1 }
    } else if walked < demote_below {
        level.saturating_sub(1)
    } else {
        level
    }
}

fn lerp(r: [f64; 2], d: f64) -> f64 {
    r[0] + (r[1] - r[0]) * d
}

impl TerrainCurriculum {
    /// Checks the values; errors name the key (`<prefix>.<field>`).
    pub fn validate(&self, prefix: &str) -> Result<(), TaskError> {
        let bad = |k: &str, why: String| Err(TaskError::Invalid(format!("{prefix}.{k} {why}")));
        if !(1..=100).contains(&self.levels) {
            return bad("levels", format!("{} is outside [1, 100]", self.levels));
        }
        if self.max_init_level >= self.levels {
            return bad("max_init_level", format!("{} must be below levels {}", self.max_init_level, self.levels));
        }
        if self.proportions.iter().any(|p| !(*p >= 0.0 && p.is_finite())) || self.proportions.iter().sum::<f64>() <= 0.0 {
            return bad("proportions", "must be >= 0 with a positive sum".into());
        }
        let ok = |r: [f64; 2], lo: f64, hi: f64| r.iter().all(|x| *x >= lo && *x <= hi);
        if !ok(self.rough_amplitude, 0.0, 0.5) || !ok(self.slope, 0.0, 0.7) || !ok(self.step_height, 0.0, 0.4) {
            return bad("rough_amplitude/slope/step_height", "must be within [0, 0.5] m, [0, 0.7] rad, [0, 0.4] m".into());
        }
        if !(self.step_depth >= 0.1 && self.step_depth <= 2.0) {
            return bad("step_depth", format!("{} is outside [0.1, 2] m", self.step_depth));
        }
        Ok(())
    }

    /// The terrain type (column) of environment `index`: the types fill the index range in
    /// proportion, like legged_gym's column assignment.
    pub fn column(&self, index: usize) -> usize {
        column_by_proportion(index, &self.proportions)
    }

    /// The level after an episode at `level` in which the robot walked `walked` m: one up
    /// above `promote_above`, one down below `demote_below`, a random level once past the top
    /// (legged_gym's and the thesis's terrain rule); 0 when the curriculum is off.
    pub fn next_level_by_distance(&self, level: usize, walked: f64, promote_above: f64, demote_below: f64, rng: &mut hilo_learn::rng::Rng) -> usize {
        distance_rule(self.enabled, self.levels, level, walked, promote_above, demote_below, rng)
    }

    /// The terrain of type `column` at `level` (`seed` varies the rough ground).
    pub fn terrain(&self, column: usize, level: usize, seed: u64) -> Terrain {
        if !self.enabled {
            return Terrain::Flat { height: 0.0 };
        }
        let d = difficulty(self.levels, level);
        let h = lerp(self.step_height, d);
        match column {
            1 => Terrain::Rough { amplitude: lerp(self.rough_amplitude, d), cell_size: 0.2, seed },
            2 => Terrain::Incline { angle: lerp(self.slope, d) },
            3 => Terrain::PyramidStairs { step_height: h, step_depth: self.step_depth, platform: 0.6, num_steps: 12 },
            4 => Terrain::PyramidStairs { step_height: -h, step_depth: self.step_depth, platform: 0.6, num_steps: 12 },
            _ => Terrain::Flat { height: 0.0 },
        }
    }
}

/// Docs of the curriculum keys (prefix with the task's key of the table).
pub const CURRICULUM_DOCS: &[(&str, &str)] = &[
    ("enabled", "terrain curriculum on (off: flat ground)"),
    ("levels", "difficulty levels; difficulty d = level / (levels - 1)"),
    ("max_init_level", "highest level a new environment starts at"),
    ("proportions", "share of environments per type: flat, rough, slope, stairs_up, stairs_down"),
    ("rough_amplitude", "rough ground peak-to-peak height at d = 0 and d = 1, m"),
    ("slope", "slope angle at d = 0 and d = 1, rad"),
    ("step_height", "stair rise at d = 0 and d = 1, m"),
    ("step_depth", "stair run, m"),
];
