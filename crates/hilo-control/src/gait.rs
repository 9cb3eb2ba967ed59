//! Phase-based gait generator (thesis §3.2, Table 3.1; facts §3).
//!
//! One clock phase θ (rad) advances by 2π·f·dt each control step, so changing the stepping
//! frequency f or the swing ratio never makes the clock jump. Leg i has the cycle phase
//! φ_i = (θ + offset_i) mod 2π. Two conventions of the reference code are supported:
//!
//! - [`GaitConvention::StartsInSwing`] (convention A, FE): offsets are relative to FR (FR = 0) and
//!   a leg swings while φ < 2π·swing_ratio, then stands. Presets walk, crawl, slow / rapid / fly
//!   trot and pace use it.
//! - [`GaitConvention::StartsInStance`] (convention B, CJ/JC): a leg stands while
//!   φ < 2π(1 − swing_ratio), then swings, and a leg keeps contact until it first reaches its
//!   stance window (the robot starts standing). Presets pronk and bound use it.
//!
//! Phase offsets may also change every step; with [`GaitGenerator::offset_slew`] finite they move
//! towards the commanded values at a bounded rate (FE applies them at once, the default).

use crate::NUM_LEGS;
use crate::params;
use hilo_model::rpy::wrap_angle;
use std::f64::consts::TAU;

/// Which part of the cycle comes first (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum GaitConvention {
    /// Convention A (FE): swing in [0, 2π·swing_ratio), then stance.
    StartsInSwing,
    /// Convention B (CJ): stance in [0, 2π(1 − swing_ratio)), then swing; contact until first stance.
    StartsInStance,
}

/// Gait parameters; any of them may change every control step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GaitParams {
    /// Stepping frequency f, Hz (cycles per second), clamped to [`params::GAIT_FREQUENCY_RANGE`].
    pub frequency_hz: f64,
    /// Fraction of the cycle spent in swing, clamped to [`params::GAIT_SWING_RATIO_RANGE`].
    pub swing_ratio: f64,
    /// Phase offset per leg (FR, FL, RR, RL), rad.
    pub phase_offsets: [f64; NUM_LEGS],
    /// Where the cycle starts.
    pub convention: GaitConvention,
}

/// The named gaits of facts §3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum GaitPreset {
    /// Walk, thesis Table 3.1 (A).
    Walk,
    /// Crawl, FE crawl.py (A).
    Crawl,
    /// Slow trot, thesis Table 3.1 (A).
    SlowTrot,
    /// Rapid trot, thesis Table 3.1 (A).
    RapidTrot,
    /// Fly trot, thesis Table 3.1 (A).
    FlyTrot,
    /// Pace, MIT offsets (A).
    Pace,
    /// Pronk, CJ pronk.py (B).
    Pronk,
    /// Bound, CJ bound.py (B).
    Bound,
}

impl GaitPreset {
    /// All presets.
    pub const ALL: [GaitPreset; 8] = [
        GaitPreset::Walk,
        GaitPreset::Crawl,
        GaitPreset::SlowTrot,
        GaitPreset::RapidTrot,
        GaitPreset::FlyTrot,
        GaitPreset::Pace,
        GaitPreset::Pronk,
        GaitPreset::Bound,
    ];

    /// The preset's parameters (numbers and sources in [`crate::params`]).
    pub fn params(self) -> GaitParams {
        use GaitConvention::*;
        let ((f, sr, off), convention) = match self {
            GaitPreset::Walk => (params::GAIT_WALK, StartsInSwing),
            GaitPreset::Crawl => (params::GAIT_CRAWL, StartsInSwing),
            GaitPreset::SlowTrot => (params::GAIT_SLOW_TROT, StartsInSwing),
            GaitPreset::RapidTrot => (params::GAIT_RAPID_TROT, StartsInSwing),
            GaitPreset::FlyTrot => (params::GAIT_FLY_TROT, StartsInSwing),
            GaitPreset::Pace => (params::GAIT_PACE, StartsInSwing),
            GaitPreset::Pronk => (params::GAIT_PRONK, StartsInStance),
            GaitPreset::Bound => (params::GAIT_BOUND, StartsInStance),
        };
        GaitParams { frequency_hz: f, swing_ratio: sr, phase_offsets: off, convention }
    }
}

/// State of one leg at the current instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LegPhase {
    /// Planned contact (stance).
    pub contact: bool,
    /// Progress through the current stance or swing, in [0, 1).
    pub progress: f64,
    /// Cycle phase φ of the leg, rad in [0, 2π).
    pub cycle_phase: f64,
}

/// Capacity of a [`ContactSchedule`].
pub const MAX_SCHEDULE: usize = 64;

/// Planned contacts over a horizon: row k is the plan at t + k·dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSchedule {
    len: usize,
    rows: [[bool; NUM_LEGS]; MAX_SCHEDULE],
}

impl ContactSchedule {
    /// A schedule of `len` rows with every leg in contact (standing).
    pub fn all_stance(len: usize) -> Self {
        ContactSchedule { len: len.min(MAX_SCHEDULE), rows: [[true; NUM_LEGS]; MAX_SCHEDULE] }
    }
    /// A schedule from explicit rows (at most [`MAX_SCHEDULE`]).
    pub fn from_rows(rows: &[[bool; NUM_LEGS]]) -> Self {
        let mut s = ContactSchedule::all_stance(rows.len());
        s.rows[..s.len].copy_from_slice(&rows[..s.len]);
        s
    }
    /// The rows, one per horizon step, legs FR, FL, RR, RL.
    pub fn rows(&self) -> &[[bool; NUM_LEGS]] {
        &self.rows[..self.len]
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True if there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Phase-based gait generator. Allocation-free.
#[derive(Debug, Clone)]
pub struct GaitGenerator {
    target: GaitParams,
    offsets: [f64; NUM_LEGS],
    clock: f64,
    started: [bool; NUM_LEGS],
    /// Largest rate at which a phase offset follows its commanded value, rad/s
    /// (`f64::INFINITY`: applied at once, as in FE).
    pub offset_slew: f64,
}

impl GaitGenerator {
    /// A generator at clock phase 0 with the given parameters.
    pub fn new(p: GaitParams) -> Self {
        let p = sanitize(p);
        let mut g = GaitGenerator { target: p, offsets: p.phase_offsets, clock: 0.0, started: [false; NUM_LEGS], offset_slew: f64::INFINITY };
        g.update_started();
        g
    }

    /// A generator for a preset.
    pub fn from_preset(preset: GaitPreset) -> Self {
        GaitGenerator::new(preset.params())
    }

    /// Back to clock phase 0 with the offsets at their commanded values.
    pub fn reset(&mut self) {
        self.clock = 0.0;
        self.offsets = self.target.phase_offsets;
        self.started = [false; NUM_LEGS];
        self.update_started();
    }

    /// Command new parameters (frequency and swing ratio are clamped to their ranges). The
    /// clock phase is kept, so nothing jumps except what the new swing ratio implies for contacts.
    pub fn set_params(&mut self, p: GaitParams) {
        self.target = sanitize(p);
        if self.offset_slew == f64::INFINITY {
            self.offsets = self.target.phase_offsets;
        }
    }

    /// The commanded parameters.
    pub fn params(&self) -> &GaitParams {
        &self.target
    }

    /// The phase offsets in use now (they lag the commanded ones if `offset_slew` is finite), rad.
    pub fn current_offsets(&self) -> [f64; NUM_LEGS] {
        self.offsets
    }

    /// Clock phase θ, rad in [0, 2π).
    pub fn clock_phase(&self) -> f64 {
        self.clock
    }

    /// Advance by `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        self.clock = (self.clock + TAU * self.target.frequency_hz * dt).rem_euclid(TAU);
        let max = self.offset_slew * dt;
        for i in 0..NUM_LEGS {
            let d = wrap_angle(self.target.phase_offsets[i] - self.offsets[i]);
            self.offsets[i] += d.clamp(-max, max);
        }
        self.update_started();
    }

    /// Phase and planned contact of leg `leg` (0..4 = FR, FL, RR, RL).
    pub fn leg_phase(&self, leg: usize) -> LegPhase {
        let phi = (self.clock + self.offsets[leg]).rem_euclid(TAU);
        let (contact, progress) = classify(phi, self.target.swing_ratio, self.target.convention);
        if !self.started[leg] {
            return LegPhase { contact: true, progress: 0.0, cycle_phase: phi };
        }
        LegPhase { contact, progress, cycle_phase: phi }
    }

    /// Planned contacts of the four legs now.
    pub fn contacts(&self) -> [bool; NUM_LEGS] {
        std::array::from_fn(|i| self.leg_phase(i).contact)
    }

    /// Planned contacts at t + k·dt for k = 0..horizon, assuming the present frequency, swing
    /// ratio and offsets stay constant (row 0 equals [`GaitGenerator::contacts`]).
    pub fn predict_contacts(&self, horizon: usize, dt: f64) -> ContactSchedule {
        let mut s = ContactSchedule::all_stance(horizon);
        let mut started = self.started;
        for k in 0..s.len {
            let theta = self.clock + TAU * self.target.frequency_hz * dt * k as f64;
            for i in 0..NUM_LEGS {
                let phi = (theta + self.offsets[i]).rem_euclid(TAU);
                let (c, _) = classify(phi, self.target.swing_ratio, self.target.convention);
                started[i] |= c;
                s.rows[k][i] = c || !started[i];
            }
        }
        s
    }

    fn update_started(&mut self) {
        for i in 0..NUM_LEGS {
            if self.target.convention == GaitConvention::StartsInSwing {
                self.started[i] = true;
            } else {
                let phi = (self.clock + self.offsets[i]).rem_euclid(TAU);
                self.started[i] |= classify(phi, self.target.swing_ratio, self.target.convention).0;
            }
        }
    }
}

/// (contact, progress in the current mode) of cycle phase φ ∈ [0, 2π).
fn classify(phi: f64, swing_ratio: f64, convention: GaitConvention) -> (bool, f64) {
    let sw = TAU * swing_ratio;
    let st = TAU - sw;
    match convention {
        GaitConvention::StartsInSwing => {
            if phi < sw {
                (false, phi / sw)
            } else {
                (true, (phi - sw) / st)
            }
        }
        GaitConvention::StartsInStance => {
            if phi < st {
                (true, phi / st)
            } else {
                (false, (phi - st) / sw)
            }
        }
    }
}


fn sanitize(mut p: GaitParams) -> GaitParams {
    let [f0, f1] = params::GAIT_FREQUENCY_RANGE;
    let [s0, s1] = params::GAIT_SWING_RATIO_RANGE;
    p.frequency_hz = if p.frequency_hz.is_finite() { p.frequency_hz.clamp(f0, f1) } else { f0 };
    p.swing_ratio = if p.swing_ratio.is_finite() { p.swing_ratio.clamp(s0, s1) } else { 0.5 };
    for o in &mut p.phase_offsets {
        if !o.is_finite() {
            *o = 0.0;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::Rng;

    #[test]
    fn duty_factors_match_swing_ratio() {
        let dt = 0.0005;
        for preset in GaitPreset::ALL {
            let p = preset.params();
            let mut g = GaitGenerator::new(p);
            // skip two cycles (convention B start-up), then count over ten cycles
            let skip = (2.0 / p.frequency_hz / dt).round() as usize;
            let steps = (10.0 / p.frequency_hz / dt).round() as usize;
            for _ in 0..skip {
                g.step(dt);
            }
            let mut stance = [0usize; NUM_LEGS];
            for _ in 0..steps {
                for (i, c) in g.contacts().iter().enumerate() {
                    stance[i] += *c as usize;
                }
                g.step(dt);
            }
            for i in 0..NUM_LEGS {
                let duty = stance[i] as f64 / steps as f64;
                assert!((duty - (1.0 - p.swing_ratio)).abs() < 2e-3, "{preset:?} leg {i}: duty {duty}");
            }
        }
    }

    #[test]
    fn phase_is_continuous_under_parameter_changes() {
        let mut rng = Rng::new(1);
        let dt = 0.002;
        let mut g = GaitGenerator::from_preset(GaitPreset::SlowTrot);
        for _ in 0..5000 {
            let mut p = *g.params();
            p.frequency_hz = rng.range(0.5, 4.0);
            p.swing_ratio = rng.range(0.2, 0.8);
            let before: Vec<f64> = (0..4).map(|i| g.leg_phase(i).cycle_phase).collect();
            g.set_params(p);
            g.step(dt);
            for (i, b) in before.iter().enumerate() {
                let adv = wrap_angle(g.leg_phase(i).cycle_phase - b - TAU * p.frequency_hz * dt);
                assert!(adv.abs() < 1e-12, "leg {i} jumped by {adv}");
            }
        }
        // offsets commanded to jump move at most offset_slew·dt per step
        g.offset_slew = 2.0;
        let mut p = *g.params();
        p.phase_offsets = [0.0, 0.0, 0.0, 0.0];
        g.set_params(p);
        for _ in 0..2000 {
            let before: Vec<f64> = (0..4).map(|i| g.leg_phase(i).cycle_phase).collect();
            g.step(dt);
            for (i, b) in before.iter().enumerate() {
                let adv = wrap_angle(g.leg_phase(i).cycle_phase - b - TAU * p.frequency_hz * dt);
                assert!(adv.abs() <= 2.0 * dt + 1e-12, "leg {i} jumped by {adv}");
            }
        }
        // after 4 s at 2 rad/s the offsets (π at most away) have converged
        assert!(g.current_offsets().iter().all(|o| wrap_angle(*o).abs() < 1e-9));
    }

    #[test]
    fn trot_contact_schedule_by_hand() {
        // slow trot 2 Hz, swing 0.5: after 0.125 s FR is a quarter cycle in (φ = π/2) and swings
        // until φ = π, i.e. for another 0.125 s = 5 MPC steps of 0.025 s
        let mut g = GaitGenerator::from_preset(GaitPreset::SlowTrot);
        for _ in 0..125 {
            g.step(0.001);
        }
        let s = g.predict_contacts(10, 0.025);
        assert_eq!(s.len(), 10);
        assert_eq!(s.rows()[0], g.contacts());
        for k in 0..10 {
            let expect = if k < 5 { [false, true, true, false] } else { [true, false, false, true] };
            assert_eq!(s.rows()[k], expect, "row {k}");
        }
        let lp = g.leg_phase(0);
        assert!((lp.progress - 0.5).abs() < 1e-9 && !lp.contact);
    }

    #[test]
    fn bound_and_pronk_follow_convention_b() {
        // bound at 1 Hz: front stance [0.95, 0.35), rear stance [0.40, 0.80) of the period (facts §3)
        let mut g = GaitGenerator::from_preset(GaitPreset::Bound);
        assert_eq!(g.contacts(), [true; 4], "starts standing");
        let dt = 0.001;
        for _ in 0..1000 {
            g.step(dt);
        }
        let plan = g.predict_contacts(100, 0.01);
        for (k, row) in plan.rows().iter().enumerate() {
            let tt = k as f64 * 0.01 + 1e-9;
            let front = !(0.35 - 1e-6..0.95).contains(&tt);
            let rear = (0.40..0.80 - 1e-6).contains(&tt);
            // skip samples within round-off of a switch time
            if (tt - 0.35).abs() > 1e-6 && (tt - 0.95).abs() > 1e-6 && (tt - 0.40).abs() > 1e-6 && (tt - 0.80).abs() > 1e-6 {
                assert_eq!(row[0], front, "front at t {tt}");
                assert_eq!(row[1], front);
                assert_eq!(row[2], rear, "rear at t {tt}");
                assert_eq!(row[3], rear);
            }
        }
        // pronk: all legs together, stance for the first half cycle
        let g = GaitGenerator::from_preset(GaitPreset::Pronk);
        let plan = g.predict_contacts(10, 0.1);
        for (k, row) in plan.rows().iter().enumerate() {
            assert_eq!(*row, [k < 5; 4], "row {k}");
        }
    }

    #[test]
    fn bad_parameters_are_clamped() {
        let mut p = GaitPreset::SlowTrot.params();
        p.frequency_hz = f64::NAN;
        p.swing_ratio = 3.0;
        let g = GaitGenerator::new(p);
        assert_eq!(g.params().frequency_hz, params::GAIT_FREQUENCY_RANGE[0]);
        assert_eq!(g.params().swing_ratio, params::GAIT_SWING_RATIO_RANGE[1]);
    }
}
