//! Locomotion skills (thesis §7.2.3): a forward speed and a trotting gait (stepping frequency
//! SF, swing height SH, base height BH), and the speed-based gait selector of Fig. 7.3 that
//! interpolates the gait linearly between the boundary gaits found at 0.5 and 1.5 m/s.

use serde::{Deserialize, Serialize};

/// A skill: forward speed and gait.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Skill {
    /// Forward speed command (m/s, yaw frame).
    pub speed: f64,
    /// Stepping frequency (Hz), trot.
    pub frequency: f64,
    /// Swing foot apex above the lift-off/touch-down height (m).
    pub swing_height: f64,
    /// Commanded base height above the ground (m).
    pub base_height: f64,
}

/// The boundary gaits of the selector and the speeds they belong to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSelector {
    /// Slow boundary: (speed m/s, SF Hz, SH m, BH m).
    pub slow: [f64; 4],
    /// Fast boundary: (speed m/s, SF Hz, SH m, BH m).
    pub fast: [f64; 4],
}

impl GaitSelector {
    /// The thesis's selector for A1 (Fig. 7.3): 0.5 m/s → 2.8 Hz, 0.16 m, 0.29 m; 1.5 m/s →
    /// 3.5 Hz, 0.12 m, 0.27 m.
    pub const THESIS: GaitSelector = GaitSelector { slow: [0.5, 2.8, 0.16, 0.29], fast: [1.5, 3.5, 0.12, 0.27] };

    /// The skill for a speed: the gait interpolated linearly between the boundaries (clamped
    /// outside them); the speed itself is kept.
    pub fn skill(&self, speed: f64) -> Skill {
        let t = ((speed - self.slow[0]) / (self.fast[0] - self.slow[0])).clamp(0.0, 1.0);
        let lerp = |i: usize| self.slow[i] + t * (self.fast[i] - self.slow[i]);
        Skill { speed, frequency: lerp(1), swing_height: lerp(2), base_height: lerp(3) }
    }

    /// The skill for `speed` with the gait of `gait_speed` (the Speed-Only and Gait-Only
    /// ablations of Table 7.1 fix one of the two).
    pub fn skill_with_gait_of(&self, speed: f64, gait_speed: f64) -> Skill {
        Skill { speed, ..self.skill(gait_speed) }
    }
}

impl Default for GaitSelector {
    fn default() -> Self {
        GaitSelector::THESIS
    }
}
