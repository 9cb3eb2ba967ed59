//! Where the battery energy of a gait goes (issue #19 item 1): an [`EnergyLedger`] splits the
//! eq. 3.20 energy of every joint into Joule heat α τ² and mechanical work τ q̇ (positive and
//! negative apart), for the leg's planned stance and swing separately, and keeps the joint
//! torque's square and the stance normal forces. The env fills it per physics substep when
//! [`super::GaitState::ledger`] is set; `examples/gait_energy.rs` prints it per gait and speed.

use serde::Serialize;

/// Legs × joints (hip, thigh, calf) of a quadruped.
const LEGS: usize = 4;

/// Energy of one joint while its leg is in one phase (planned stance or swing), J.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct JointEnergy {
    /// Battery energy ∫ max(τ q̇ + α τ², 0) dt (eq. 3.20), J.
    pub battery: f64,
    /// Joule heat ∫ α τ² dt, J.
    pub heat: f64,
    /// Positive mechanical work ∫ max(τ q̇, 0) dt, J.
    pub work_pos: f64,
    /// Negative mechanical work ∫ min(τ q̇, 0) dt (≤ 0), J.
    pub work_neg: f64,
    /// ∫ τ² dt, N²·m²·s.
    pub tau_sq: f64,
    /// Time spent in this phase, s.
    pub time: f64,
}

impl JointEnergy {
    fn add(&mut self, tau: f64, qd: f64, alpha: f64, dt: f64) {
        let p = tau * qd;
        self.battery += (p + alpha * tau * tau).max(0.0) * dt;
        self.heat += alpha * tau * tau * dt;
        self.work_pos += p.max(0.0) * dt;
        self.work_neg += p.min(0.0) * dt;
        self.tau_sq += tau * tau * dt;
        self.time += dt;
    }

    /// Sum of two records.
    pub fn plus(&self, o: &JointEnergy) -> JointEnergy {
        JointEnergy {
            battery: self.battery + o.battery,
            heat: self.heat + o.heat,
            work_pos: self.work_pos + o.work_pos,
            work_neg: self.work_neg + o.work_neg,
            tau_sq: self.tau_sq + o.tau_sq,
            time: self.time + o.time,
        }
    }
}

/// The energy of every joint, split by the planned phase of its leg.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EnergyLedger {
    /// `stance[leg][joint]` (legs FR, FL, RR, RL; joints hip, thigh, calf).
    pub stance: [[JointEnergy; 3]; LEGS],
    /// `swing[leg][joint]`.
    pub swing: [[JointEnergy; 3]; LEGS],
    /// Seconds with n legs in planned stance, n = 0 … 4.
    pub stance_count_time: [f64; LEGS + 1],
    /// ∫ Σ f_z² dt over the feet in contact (simulator contact forces), N²·s.
    pub normal_force_sq: f64,
    /// ∫ (smallest / largest normal force of the planned-stance feet) dt over the ticks with
    /// three legs in planned stance and all three in contact, s: 1 × time if the three share
    /// the load evenly, 0 if one of them carries nothing (the body's weight on a diagonal pair,
    /// as statics demands when the CoM stays on the diagonal).
    pub three_leg_min_share: f64,
    /// ∫ base height dt, m·s.
    pub height_time: f64,
    /// Measured time, s.
    pub time: f64,
}

impl EnergyLedger {
    /// Adds one substep of `dt` s: joint torques `tau` and velocities `qd` in the model's order,
    /// `joints[leg]` the joint indices of each leg, `stance[leg]` the planned contacts,
    /// `fz` the feet's normal contact forces (N), `height` the base height (m).
    #[allow(clippy::too_many_arguments)]
    pub fn add(&mut self, tau: &[f64], qd: &[f64], joints: &[[usize; 3]; LEGS], stance: [bool; LEGS], fz: [f64; LEGS], height: f64, alpha: f64, dt: f64) {
        for l in 0..LEGS {
            let rows = if stance[l] { &mut self.stance[l] } else { &mut self.swing[l] };
            for (k, &j) in joints[l].iter().enumerate() {
                rows[k].add(tau[j], qd[j], alpha, dt);
            }
        }
        let n = stance.iter().filter(|&&c| c).count();
        self.stance_count_time[n] += dt;
        if n == 3 {
            let loads = (0..LEGS).filter(|&l| stance[l]).map(|l| fz[l].max(0.0));
            let (lo, hi) = loads.fold((f64::INFINITY, 0.0_f64), |(lo, hi), f| (lo.min(f), hi.max(f)));
            if hi > 0.0 {
                self.three_leg_min_share += lo / hi * dt;
            }
        }
        self.normal_force_sq += fz.iter().map(|f| f * f).sum::<f64>() * dt;
        self.height_time += height * dt;
        self.time += dt;
    }

    /// Total over all joints in stance (`Some(true)`), swing (`Some(false)`) or both (`None`),
    /// for joint kind `joint` (0 hip, 1 thigh, 2 calf) or all (`None`).
    pub fn total(&self, stance: Option<bool>, joint: Option<usize>) -> JointEnergy {
        let mut t = JointEnergy::default();
        for l in 0..LEGS {
            for k in 0..3 {
                if joint.is_some_and(|j| j != k) {
                    continue;
                }
                if stance != Some(false) {
                    t = t.plus(&self.stance[l][k]);
                }
                if stance != Some(true) {
                    t = t.plus(&self.swing[l][k]);
                }
            }
        }
        t
    }
}

/// A CoT split into contributions (each term = energy / (m g d) of that part; the parts of each
/// row sum to the CoT of the battery energy, up to the eq. 3.20 clamp for `heat`/`work`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct CotBreakdown {
    /// Joule heat α τ².
    pub heat: f64,
    /// Positive mechanical work.
    pub work_pos: f64,
    /// Negative mechanical work (≤ 0; the battery does not get it back, eq. 3.18).
    pub work_neg: f64,
    /// Battery energy of the legs in planned stance.
    pub stance: f64,
    /// Battery energy of the legs in planned swing.
    pub swing: f64,
    /// Battery energy of the hip (abduction), thigh and calf joints.
    pub joints: [f64; 3],
    /// Fractions of the time with 2, 3 and 4 legs in planned stance.
    pub legs_in_stance: [f64; 3],
    /// Mean smallest / largest normal force over three-leg stance ([`EnergyLedger::three_leg_min_share`]).
    pub three_leg_share: f64,
    /// RMS of √(Σ f_z²) over the feet, N.
    pub rms_normal_force: f64,
    /// Mean base height, m.
    pub height: f64,
}

impl EnergyLedger {
    /// The contributions to the CoT of a run of weight `mg` (N) over distance `d` (m).
    pub fn cot_breakdown(&self, mg: f64, d: f64) -> CotBreakdown {
        let den = (mg * d).max(1e-12);
        let all = self.total(None, None);
        let t = self.time.max(1e-12);
        CotBreakdown {
            heat: all.heat / den,
            work_pos: all.work_pos / den,
            work_neg: all.work_neg / den,
            stance: self.total(Some(true), None).battery / den,
            swing: self.total(Some(false), None).battery / den,
            joints: std::array::from_fn(|k| self.total(None, Some(k)).battery / den),
            legs_in_stance: std::array::from_fn(|k| self.stance_count_time[k + 2] / t),
            three_leg_share: self.three_leg_min_share / self.stance_count_time[3].max(1e-12),
            rms_normal_force: (self.normal_force_sq / t).sqrt(),
            height: self.height_time / t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ledger_splits_eq_3_20_into_heat_and_work_by_phase() {
        let mut l = EnergyLedger::default();
        let joints = [[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11]];
        let mut tau = [0.0; 12];
        let mut qd = [0.0; 12];
        // FR calf in stance: braking (τ q̇ = −2 W) with heat 0.3 · 4 = 1.2 W -> battery 0
        tau[2] = 2.0;
        qd[2] = -1.0;
        // FL thigh in swing: driving, 1 · 3 = 3 W work, heat 0.3 W -> battery 3.3 W
        tau[4] = 1.0;
        qd[4] = 3.0;
        l.add(&tau, &qd, &joints, [true, false, true, true], [50.0, 0.0, 30.0, 40.0], 0.3, 0.3, 0.5);
        let st = l.total(Some(true), None);
        assert!((st.heat - 0.6).abs() < 1e-12 && (st.work_neg + 1.0).abs() < 1e-12 && st.battery == 0.0);
        let sw = l.total(Some(false), None);
        assert!((sw.battery - 1.65).abs() < 1e-12 && (sw.work_pos - 1.5).abs() < 1e-12 && (sw.heat - 0.15).abs() < 1e-12);
        assert_eq!(l.total(None, Some(1)).battery, sw.battery);
        assert_eq!(l.stance_count_time, [0.0, 0.0, 0.0, 0.5, 0.0]);
        assert!((l.three_leg_min_share - 0.5 * 30.0 / 50.0).abs() < 1e-12);
        assert!((l.normal_force_sq - 0.5 * (2500.0 + 900.0 + 1600.0)).abs() < 1e-9);
        let b = l.cot_breakdown(10.0, 0.5);
        assert!((b.stance + b.swing - 1.65 / 5.0).abs() < 1e-12 && (b.joints[1] - 1.65 / 5.0).abs() < 1e-12);
        assert!((b.three_leg_share - 0.6).abs() < 1e-12 && b.legs_in_stance == [0.0, 1.0, 0.0] && (b.height - 0.3).abs() < 1e-12);
    }
}
