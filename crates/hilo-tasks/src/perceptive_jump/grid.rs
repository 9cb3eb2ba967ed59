//! The terrain grid of perceptive jumping (thesis Table 6.3, JC src/envs/terrain.py and
//! configs/bound_together.py, facts §4 "Ch.6"): four sub-terrain types (columns) in the
//! reference's proportions, each at `levels` difficulties (rows), and the distance rule that
//! moves an environment between rows.
//!
//! The reference lays 10 × 10 sub-terrains of 10 m into one triangle mesh and spawns each robot
//! at its sub-terrain's centre; here each environment holds the analytic hilo-sim terrain of its
//! (type, level) centred on the origin (piecewise flat, exact edges and faces), which is the same
//! geometry around the robot without a large shared mesh:
//! - **stairs**: square stairs climbing out of a 3.5 m platform (JC's pyramid with negative
//!   step height: the robot starts at the bottom), rise 0.05 + 0.25 d, run U[0.23, 0.37] m per
//!   sub-terrain; a share of the stair environments descends instead (the issue asks for both);
//! - **stepping stones**: 0.5 m stones with gaps 0.6 d over a 0.4 m deep void, after a 5 m
//!   platform;
//! - **gap**: a 0.4 m deep trench 0.01 + 1.0 d wide at the edge of a 3.5 m platform;
//! - **pit**: the robot starts at the bottom of a 0.7 d deep pit of 3.5 m and must jump out
//!   (hilo's `step_up` at the platform edge, the same geometry ahead of the robot).
//!
//! d = level / (levels − 1), so the top row is the table's maximum (JC uses level / levels).

use crate::core::curriculum::{column_by_proportion, difficulty, distance_rule};
use crate::error::TaskError;
use hilo_learn::rng::Rng;
use hilo_sim::Terrain;
use serde::{Deserialize, Serialize};

/// Sub-terrain types in column order.
pub const TYPES: [&str; 4] = ["stairs", "stepping_stones", "gap", "pit"];

/// Grid settings (`[task.terrain]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainGrid {
    /// Off: flat ground everywhere (CAJun's setting).
    pub enabled: bool,
    /// Difficulty levels (JC 10).
    pub levels: usize,
    /// New environments start at a level in [0, max_init_level] (JC: 0).
    pub max_init_level: usize,
    /// Share of environments per type, in [`TYPES`] order (JC 0.4, 0.4, 0.1, 0.1).
    pub proportions: [f64; 4],
    /// Stair rise at d = 0 and d = 1, m (JC 0.05 → 0.3).
    pub stair_height: [f64; 2],
    /// Range of the stair run, drawn per episode, m (JC U[0.23, 0.37]).
    pub stair_run: [f64; 2],
    /// Share of stair episodes that descend (JC 0: up only).
    pub stairs_down_share: f64,
    /// Side of a stepping stone, m (JC 0.5).
    pub stone_size: f64,
    /// Gap between stones at d = 0 and d = 1, m (JC 0 → 0.6).
    pub stone_gap: [f64; 2],
    /// Gap width at d = 0 and d = 1, m (JC 0.01 → 1.01).
    pub gap_width: [f64; 2],
    /// Pit depth at d = 0 and d = 1, m (JC 0 → 0.7).
    pub pit_depth: [f64; 2],
    /// Depth of the void under stones and gaps, m (JC 0.4).
    pub void_depth: f64,
    /// Side of the start platform of stairs, gaps and pits, m (JC 3.5); stones use 5 m.
    pub platform: f64,
    /// Spawn jitter: the start is drawn in ±this around the centre in x and y, m (JC 1.25).
    pub spawn_jitter: f64,
    /// Up a level after travelling more than this (horizontal + climbed), m (JC 4.5).
    pub promote_above: f64,
    /// Down a level after less than this, m (JC 2.5).
    pub demote_below: f64,
}

impl Default for TerrainGrid {
    fn default() -> Self {
        TerrainGrid {
            enabled: true,
            levels: 10,
            max_init_level: 0,
            proportions: [0.4, 0.4, 0.1, 0.1],
            stair_height: [0.05, 0.3],
            stair_run: [0.23, 0.37],
            stairs_down_share: 0.25,
            stone_size: 0.5,
            stone_gap: [0.0, 0.6],
            gap_width: [0.01, 1.01],
            pit_depth: [0.0, 0.7],
            void_depth: 0.4,
            platform: 3.5,
            spawn_jitter: 1.25,
            promote_above: 4.5,
            demote_below: 2.5,
        }
    }
}

/// Keys of `[task.terrain]` for `hilo config`.
pub const GRID_DOCS: &[(&str, &str)] = &[
    ("terrain", "terrain grid: 4 types x levels, distance curriculum (thesis Table 6.3)"),
    ("terrain.enabled", "off: flat ground everywhere"),
    ("terrain.levels", "difficulty levels (JC 10); d = level / (levels - 1)"),
    ("terrain.max_init_level", "new environments start at a level in [0, this] (JC 0)"),
    ("terrain.proportions", "share of environments per type: stairs, stepping_stones, gap, pit (JC 0.4, 0.4, 0.1, 0.1)"),
    ("terrain.stair_height", "stair rise at d = 0 and d = 1, m (JC 0.05, 0.3)"),
    ("terrain.stair_run", "range of the stair run, drawn per episode, m (JC 0.23, 0.37)"),
    ("terrain.stairs_down_share", "share of stair episodes that descend (JC 0)"),
    ("terrain.stone_size", "side of a stepping stone, m (JC 0.5)"),
    ("terrain.stone_gap", "gap between stones at d = 0 and d = 1, m (JC 0, 0.6)"),
    ("terrain.gap_width", "gap width at d = 0 and d = 1, m (JC 0.01, 1.01)"),
    ("terrain.pit_depth", "pit depth at d = 0 and d = 1, m (JC 0, 0.7)"),
    ("terrain.void_depth", "depth under stones and gaps, m (JC 0.4)"),
    ("terrain.platform", "side of the start platform of stairs, gaps and pits, m (JC 3.5; stones 5)"),
    ("terrain.spawn_jitter", "start drawn in +-this around the centre, m (JC 1.25)"),
    ("terrain.promote_above", "up a level after travelling more than this, m (JC 4.5)"),
    ("terrain.demote_below", "down a level after less than this, m (JC 2.5)"),
];

fn lerp(r: [f64; 2], d: f64) -> f64 {
    r[0] + (r[1] - r[0]) * d
}

impl TerrainGrid {
    /// Checks the values; errors name the key.
    pub fn validate(&self) -> Result<(), TaskError> {
        let bad = |k: &str, why: String| Err(TaskError::Invalid(format!("task.terrain.{k} {why}")));
        if !(1..=100).contains(&self.levels) {
            return bad("levels", format!("{} is outside [1, 100]", self.levels));
        }
        if self.max_init_level >= self.levels {
            return bad("max_init_level", format!("{} must be below levels {}", self.max_init_level, self.levels));
        }
        if self.proportions.iter().any(|p| !(*p >= 0.0 && p.is_finite())) || self.proportions.iter().sum::<f64>() <= 0.0 {
            return bad("proportions", "must be >= 0 with a positive sum".into());
        }
        let range = |k: &str, r: [f64; 2], lo: f64, hi: f64| if r.iter().all(|x| *x >= lo && *x <= hi) && r[0] <= r[1] { Ok(()) } else { bad(k, format!("{r:?} must be ordered within [{lo}, {hi}] m")) };
        range("stair_height", self.stair_height, 0.0, 0.5)?;
        range("stair_run", self.stair_run, 0.1, 1.0)?;
        range("stone_gap", self.stone_gap, 0.0, 1.5)?;
        range("gap_width", self.gap_width, 0.0, 2.0)?;
        range("pit_depth", self.pit_depth, 0.0, 1.0)?;
        let within = |k: &str, v: f64, lo: f64, hi: f64| if v >= lo && v <= hi { Ok(()) } else { bad(k, format!("{v} is outside [{lo}, {hi}]")) };
        within("stairs_down_share", self.stairs_down_share, 0.0, 1.0)?;
        within("stone_size", self.stone_size, 0.1, 2.0)?;
        within("void_depth", self.void_depth, 0.05, 5.0)?;
        within("platform", self.platform, 1.0, 10.0)?;
        within("spawn_jitter", self.spawn_jitter, 0.0, self.platform / 2.0)?;
        if !(self.demote_below >= 0.0 && self.promote_above > self.demote_below && self.promote_above < 20.0) {
            return bad("promote_above", format!("{} must exceed demote_below {} (both in [0, 20) m)", self.promote_above, self.demote_below));
        }
        Ok(())
    }

    /// Difficulty d ∈ [0, 1] of `level`.
    pub fn difficulty(&self, level: usize) -> f64 {
        difficulty(self.levels, level)
    }

    /// The type (column) of environment `index`.
    pub fn column(&self, index: usize) -> usize {
        column_by_proportion(index, &self.proportions)
    }

    /// The terrain of type `column` at `level`; the stair run and direction are drawn from
    /// `rng` (one draw per episode). Flat when the grid is off.
    pub fn terrain(&self, column: usize, level: usize, rng: &mut Rng) -> Terrain {
        let d = self.difficulty(level);
        if !self.enabled {
            return Terrain::Flat { height: 0.0 };
        }
        let half = self.platform / 2.0;
        match column {
            0 => {
                let run = rng.uniform_range(self.stair_run[0], self.stair_run[1]);
                let rise = lerp(self.stair_height, d);
                let down = rng.uniform() < self.stairs_down_share;
                // rings out to the 10 m sub-terrain less JC's 0.75 m margin, then flat
                let num_steps = ((5.0 - 0.75 - half) / run).ceil().max(1.0) as usize;
                Terrain::PyramidStairs { step_height: if down { -rise } else { rise }, step_depth: run, platform: half, num_steps }
            }
            1 => Terrain::SteppingStones { stone_size: self.stone_size, gap: lerp(self.stone_gap, d), start_x: 2.5, length: 8.0, depth: self.void_depth },
            2 => Terrain::Gap { start_x: half, width: lerp(self.gap_width, d).max(1e-3), depth: self.void_depth },
            _ => Terrain::StepUp { start_x: half, height: lerp(self.pit_depth, d) },
        }
    }

    /// The level after an episode at `level` that travelled `travelled` m (horizontal distance
    /// plus height gained): up above [`TerrainGrid::promote_above`], down below
    /// [`TerrainGrid::demote_below`], a random level once past the top (JC
    /// `_reset_robot_position`).
    pub fn next_level(&self, level: usize, travelled: f64, rng: &mut Rng) -> usize {
        distance_rule(self.enabled, self.levels, level, travelled, self.promote_above, self.demote_below, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The top row reaches Table 6.3's maxima, the bottom row its minima, each type's geometry
    /// is where the robot heads (+x), and the proportions hold over many environments.
    #[test]
    fn rows_span_table_6_3_and_columns_follow_the_proportions() {
        let g = TerrainGrid { stairs_down_share: 0.0, ..TerrainGrid::default() };
        let mut rng = Rng::new(3);
        let top = g.levels - 1;
        match g.terrain(0, top, &mut rng) {
            Terrain::PyramidStairs { step_height, step_depth, platform, .. } => {
                assert!((step_height - 0.3).abs() < 1e-12 && (0.23..=0.37).contains(&step_depth) && platform == 1.75);
            }
            t => panic!("{t:?}"),
        }
        let h0 = g.terrain(3, 0, &mut rng);
        assert_eq!(h0.height(3.0, 0.0), 0.0);
        let h = g.terrain(3, top, &mut rng);
        assert!((h.height(1.76, 0.0) - 0.7).abs() < 1e-12 && h.height(1.74, 0.0) == 0.0);
        let gap = g.terrain(2, top, &mut rng);
        assert_eq!(gap.height(1.76, 0.0), -0.4);
        assert_eq!(gap.height(1.75 + 1.02, 0.0), 0.0);
        let stones = g.terrain(1, top, &mut rng);
        assert_eq!(stones.height(2.5 + 0.25, 0.0), 0.0);
        assert_eq!(stones.height(2.5 + 0.5 + 0.3, 0.0), -0.4);
        let mut count = [0usize; 4];
        for i in 0..10_000 {
            count[g.column(i)] += 1;
        }
        for (k, p) in g.proportions.iter().enumerate() {
            assert!((count[k] as f64 / 1e4 - p).abs() < 0.01, "type {k}: {count:?}");
        }
    }

    #[test]
    fn distance_rule_promotes_demotes_and_randomises_past_the_top() {
        let g = TerrainGrid::default();
        let mut rng = Rng::new(1);
        assert_eq!(g.next_level(3, 4.6, &mut rng), 4);
        assert_eq!(g.next_level(3, 2.4, &mut rng), 2);
        assert_eq!(g.next_level(3, 3.0, &mut rng), 3);
        assert_eq!(g.next_level(0, 0.0, &mut rng), 0);
        let past: Vec<usize> = (0..200).map(|_| g.next_level(9, 5.0, &mut rng)).collect();
        assert!(past.iter().all(|l| *l < 10) && past.iter().any(|l| *l < 5), "{past:?}");
    }
}
