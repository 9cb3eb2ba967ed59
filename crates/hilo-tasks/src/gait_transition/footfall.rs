//! Gait classification from measured foot contacts, for policies that plan no gait (the E2E
//! and PMTG baselines) and as a check of what the MPC's planned gait became.
//!
//! From a window of contact rows (one per controller step) it finds each leg's lift-offs, the
//! stepping frequency, each leg's phase relative to FR, the swing ratio (1 − mean duty factor)
//! and the flight fraction, and hands them to [`super::eval::classify`]; a window in which no
//! foot lifts off is a stand, one in which some legs step and others do not is "other" (e.g.
//! the three-legged gait of thesis Fig. 3.7).

use super::eval::{classify, GaitClass};
use serde::Serialize;
use std::f64::consts::TAU;

/// Airborne spells shorter than this many rows are contact chatter, not a swing.
pub const MIN_SWING_ROWS: usize = 3;

/// What a window of measured contacts shows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Footfall {
    /// Gait class ([`GaitClass::Stand`] when no foot lifts off).
    pub pattern: GaitClass,
    /// Fraction of the window each foot (FR, FL, RR, RL) is on the ground.
    pub duty: [f64; 4],
    /// Lift-offs per second per foot.
    pub steps_hz: [f64; 4],
    /// Legs that lifted off at least twice.
    pub stepping_legs: usize,
    /// Stepping frequency, Hz (0 if no leg steps).
    pub frequency_hz: f64,
    /// 1 − mean duty factor.
    pub swing_ratio: f64,
    /// Phase of the contact signals of FL, RR, RL relative to FR's at the stepping frequency,
    /// rad in (−π, π], in the gait generator's convention (0 where no leg steps).
    pub offsets: [f64; 3],
    /// Fraction of rows with no foot on the ground.
    pub flight: f64,
}

/// Lift-off rows of one leg, chatter (airborne spells under [`MIN_SWING_ROWS`]) removed.
fn lift_offs(rows: &[[bool; 4]], leg: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut i = 1;
    while i < rows.len() {
        if rows[i - 1][leg] && !rows[i][leg] {
            let len = rows[i..].iter().take_while(|r| !r[leg]).count();
            if len >= MIN_SWING_ROWS {
                out.push(i);
            }
            i += len;
        } else {
            i += 1;
        }
    }
    out
}

/// Power of the legs' (mean-removed) contact signals at `f` Hz and each leg's complex first
/// Fourier coefficient there.
fn spectrum(rows: &[[bool; 4]], mean: &[f64; 4], legs: &[usize], f: f64, dt: f64) -> (f64, [(f64, f64); 4]) {
    let mut z = [(0.0, 0.0); 4];
    let w = TAU * f * dt;
    for (i, r) in rows.iter().enumerate() {
        let (s, c) = (w * i as f64).sin_cos();
        for &l in legs {
            let x = r[l] as u8 as f64 - mean[l];
            z[l].0 += x * c;
            z[l].1 -= x * s;
        }
    }
    (legs.iter().map(|&l| z[l].0 * z[l].0 + z[l].1 * z[l].1).sum(), z)
}

/// Classifies `rows` (contacts FR, FL, RR, RL every `dt` s). The stepping frequency is the peak
/// of the summed power of the legs' contact signals over 0.25–6 Hz, and each leg's phase the
/// argument of its signal's Fourier coefficient there: unlike lift-off times, neither is thrown
/// off by a foot that scuffs the ground mid-swing.
pub fn analyse(rows: &[[bool; 4]], dt: f64) -> Footfall {
    let n = rows.len().max(1) as f64;
    let secs = n * dt;
    let lifts: [Vec<usize>; 4] = std::array::from_fn(|l| lift_offs(rows, l));
    let duty: [f64; 4] = std::array::from_fn(|l| rows.iter().filter(|r| r[l]).count() as f64 / n);
    let steps_hz = std::array::from_fn(|l| lifts[l].len() as f64 / secs.max(1e-9));
    let stepping: Vec<usize> = (0..4).filter(|&l| lifts[l].len() >= 2).collect();
    let flight = rows.iter().filter(|r| r.iter().all(|c| !c)).count() as f64 / n;
    let swing_ratio = 1.0 - duty.iter().sum::<f64>() / 4.0;
    let (mut frequency_hz, mut offsets) = (0.0, [0.0; 3]);
    if !stepping.is_empty() {
        // coarse grid, then a fine one around its peak
        let peak = |lo: f64, hi: f64, step: f64| {
            let k = ((hi - lo) / step).round() as usize;
            (0..=k).map(|i| lo + step * i as f64).map(|f| (f, spectrum(rows, &duty, &stepping, f, dt).0)).max_by(|a, b| a.1.total_cmp(&b.1)).map_or(lo, |p| p.0)
        };
        let coarse = peak(0.25, 6.0, 0.02);
        frequency_hz = peak((coarse - 0.02).max(0.25), coarse + 0.02, 0.001);
        let all = [0, 1, 2, 3];
        let (_, z) = spectrum(rows, &duty, &all, frequency_hz, dt);
        let arg = |l: usize| z[l].1.atan2(z[l].0);
        for k in 0..3 {
            let d = arg(k + 1) - arg(0);
            offsets[k] = d.sin().atan2(d.cos());
        }
    }
    let pattern = if lifts.iter().all(|v| v.is_empty()) {
        GaitClass::Stand
    } else if stepping.len() < 4 {
        GaitClass::Other
    } else {
        classify(offsets, swing_ratio, flight)
    };
    Footfall { pattern, duty, steps_hz, stepping_legs: stepping.len(), frequency_hz, swing_ratio, offsets, flight }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_control::gait::{GaitGenerator, GaitPreset};

    /// Contact rows of a preset gait as the gait generator plans them.
    fn planned(preset: GaitPreset, seconds: f64, dt: f64) -> Vec<[bool; 4]> {
        let mut g = GaitGenerator::new(preset.params());
        (0..(seconds / dt) as usize)
            .map(|_| {
                g.step(dt);
                std::array::from_fn(|l| g.leg_phase(l).contact)
            })
            .collect()
    }

    #[test]
    fn the_hand_tuned_gaits_are_recognised_from_their_contacts() {
        let dt = 0.002;
        for (preset, class) in [(GaitPreset::Walk, GaitClass::Walk), (GaitPreset::SlowTrot, GaitClass::Trot), (GaitPreset::FlyTrot, GaitClass::FlyTrot)] {
            let f = analyse(&planned(preset, 4.0, dt), dt);
            let p = preset.params();
            assert_eq!(f.pattern, class, "{preset:?}: {f:?}");
            assert!((f.frequency_hz - p.frequency_hz).abs() < 0.02 * p.frequency_hz, "{preset:?} frequency {}", f.frequency_hz);
            assert!((f.swing_ratio - p.swing_ratio).abs() < 0.02, "{preset:?} swing {}", f.swing_ratio);
            assert_eq!(f.stepping_legs, 4);
            for k in 0..3 {
                let d = f.offsets[k] - (p.phase_offsets[k + 1] - p.phase_offsets[0]);
                assert!(d.sin().atan2(d.cos()).abs() < 0.05, "{preset:?} offset {k}: {:?} vs {:?}", f.offsets, p.phase_offsets);
            }
        }
    }

    #[test]
    fn standing_three_legs_and_chatter() {
        let dt = 0.002;
        let stand = vec![[true; 4]; 500];
        assert_eq!(analyse(&stand, dt).pattern, GaitClass::Stand);
        // a foot that flickers off for 2 rows now and then is still standing
        let mut chatter = stand.clone();
        for i in (10..490).step_by(50) {
            chatter[i][2] = false;
            chatter[i + 1][2] = false;
        }
        assert_eq!(analyse(&chatter, dt).pattern, GaitClass::Stand);
        // a trot with RL held on the ground: three legs step
        let mut three = planned(GaitPreset::SlowTrot, 4.0, dt);
        for r in &mut three {
            r[3] = true;
        }
        let f = analyse(&three, dt);
        assert_eq!((f.pattern, f.stepping_legs), (GaitClass::Other, 3));
        assert_eq!(f.duty[3], 1.0);
        assert!((f.duty[0] - 0.5).abs() < 0.02, "{:?}", f.duty);
        // a trot whose FR foot scuffs the ground for 20 ms mid-swing is still a 2 Hz trot
        let clean = planned(GaitPreset::SlowTrot, 4.0, dt);
        let mut scuff = clean.clone();
        for i in 1..clean.len() {
            if clean[i - 1][0] && !clean[i][0] {
                for r in scuff.iter_mut().skip(i + 50).take(10) {
                    r[0] = true;
                }
            }
        }
        let f = analyse(&scuff, dt);
        assert!(f.steps_hz[0] > 1.5 * f.steps_hz[1], "the scuffs add lift-offs to FR: {f:?}");
        assert_eq!(f.pattern, GaitClass::Trot, "{f:?}");
        assert!((f.frequency_hz - 2.0).abs() < 0.05, "{f:?}");
    }
}
