//! The non-hierarchical baselines of thesis §3.4.4 (Fig. 3.7): policies that command motor
//! positions directly instead of a gait for the MPC.
//!
//! - [`Architecture::E2e`]: a fully connected policy maps the state to 12 joint-position
//!   targets, `q_stand + E2E_SCALE ⊙ a`.
//! - [`Architecture::Pmtg`]: Policies Modulating Trajectory Generators (Iscen et al. 2018): a
//!   trot trajectory generator (TG) in foot space, whose frequency, stride and lift the policy
//!   sets every policy step, and 12 joint residuals added to the TG's inverse kinematics.
//!
//! Both observe the thesis observation plus IMU (roll, pitch, yaw, gyro) and the 12 measured
//! joint angles (the thesis's "IMU readings and motor angles"); PMTG also sees sin/cos of the
//! TG phase. A joint PD with the reference's A1 gains ([`JOINT_KP`], [`JOINT_KD`]) tracks the
//! targets at the control rate; the reward, episode and fall limits are the hierarchical task's,
//! except that the speed in the reward is the base's along world +x (the command's direction)
//! rather than along its own heading: the MPC holds the heading, these policies do not, and
//! scored in their own yaw frame the first PMTG run turned through more than 90° on the 20 s ramp (2.8 m of
//! progress for 25 m run) at no cost.
//! The velocities in their observation are the simulator's (the baselines have no state
//! estimator; the hierarchical policy sees the MPC's Kalman estimate), which favours them.

use hilo_model::leg_ik::LegGeometry;
use hilo_model::spatial::Vec3;
use hilo_model::Model;
use hilo_sim::MotorCommand as SimCommand;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// What the gait-transition policy commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Architecture {
    /// The thesis's framework: a gait (frequency, swing ratio, offsets) for the convex MPC.
    #[default]
    Hierarchical,
    /// Baseline: joint-position targets straight from the policy, joint PD underneath.
    E2e,
    /// Baseline: a trot trajectory generator modulated by the policy, plus joint residuals.
    Pmtg,
}

impl Architecture {
    /// Name as in the config and the reports.
    pub fn name(self) -> &'static str {
        match self {
            Architecture::Hierarchical => "hierarchical",
            Architecture::E2e => "e2e",
            Architecture::Pmtg => "pmtg",
        }
    }

    /// Whether the policy commands joints (no MPC underneath).
    pub fn is_flat(self) -> bool {
        self != Architecture::Hierarchical
    }

    /// Action width: the gait's 8 ([`super::ACT_DIM`]), E2E's 12 joints, PMTG's 3 TG parameters
    /// + 12 residuals.
    pub fn act_dim(self) -> usize {
        match self {
            Architecture::Hierarchical => super::ACT_DIM,
            Architecture::E2e => 12,
            Architecture::Pmtg => PMTG_ACT_DIM,
        }
    }
}

/// Joint PD stiffness of the A1's position control, N·m/rad (FE src/robots/a1.py).
pub const JOINT_KP: f64 = 100.0;
/// Joint PD damping per leg joint (hip, thigh, calf), N·m·s/rad (FE src/robots/a1.py).
pub const JOINT_KD: [f64; 3] = [1.0, 2.0, 2.0];
/// E2E target range around the standing pose per leg joint (hip, thigh, calf), rad: enough for
/// a walking stride (the thigh swings about ±0.5 rad in the MPC's trot), not for a flip.
pub const E2E_SCALE: [f64; 3] = [0.3, 0.8, 0.6];
/// PMTG residual range per leg joint (hip, thigh, calf), rad.
pub const PMTG_RESIDUAL_SCALE: [f64; 3] = [0.1, 0.25, 0.25];
/// PMTG frequency range, Hz (the gait policy's upper end, [`super::FREQ_RANGE`]).
pub const PMTG_FREQUENCY: (f64, f64) = (0.0, 4.0);
/// PMTG half-stride range (fore-aft foot excursion from the standing foot), m: a trot's foot
/// moves 4 × stride × f, so at 4 Hz 0.12 m allows 1.9 m/s before the residuals. The policy
/// trained with it tops out at 1.7 m/s; one trained with 0.2 m (3.2 m/s) tops out lower, at
/// 1.6 m/s, with twice the speed error (docs/gait_transition.md): the range is not what caps it.
pub const PMTG_STRIDE: (f64, f64) = (0.0, 0.12);
/// PMTG swing-lift range, m.
pub const PMTG_LIFT: (f64, f64) = (0.0, 0.10);
/// TG phase offsets of FR, FL, RR, RL, rad (a trot: the diagonal pairs in antiphase).
pub const PMTG_OFFSETS: [f64; 4] = [0.0, PI, PI, 0.0];
/// PMTG action width: frequency, stride, lift, then 12 residuals (legs FR, FL, RR, RL).
pub const PMTG_ACT_DIM: usize = 15;

/// Trajectory-generator parameters decoded from a PMTG action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TgParams {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Half stride, m.
    pub stride: f64,
    /// Swing lift, m.
    pub lift: f64,
}

fn unit(a: f32) -> f64 {
    if a.is_finite() { (a as f64).clamp(-1.0, 1.0) } else { 0.0 }
}

fn lerp((lo, hi): (f64, f64), x: f64) -> f64 {
    lo + (hi - lo) * 0.5 * (x + 1.0)
}

impl TgParams {
    /// From the first three entries of a PMTG action in [−1, 1] (clipped; NaN read as 0).
    pub fn from_action(a: &[f32]) -> Self {
        TgParams { frequency_hz: lerp(PMTG_FREQUENCY, unit(a[0])), stride: lerp(PMTG_STRIDE, unit(a[1])), lift: lerp(PMTG_LIFT, unit(a[2])) }
    }
}

/// Foot offset (forward x, up z) from the standing foot of the TG at leg phase `phase` (rad):
/// swing in the first half cycle (the foot moves from −stride to +stride along a half sine of
/// height `lift`), stance in the second (back from +stride to −stride on the ground). Continuous
/// in position at both ends.
pub fn tg_foot_offset(phase: f64, p: &TgParams) -> (f64, f64) {
    let s = phase.rem_euclid(TAU) / TAU;
    if s < 0.5 {
        let u = PI * s / 0.5;
        (-p.stride * u.cos(), p.lift * u.sin())
    } else {
        (p.stride * (PI * (s - 0.5) / 0.5).cos(), 0.0)
    }
}

/// Per-environment state of a flat policy: the leg geometry, the standing pose, the TG phase and
/// the joint targets in force. Allocation-free per tick.
#[derive(Debug, Clone)]
pub struct JointDriver {
    arch: Architecture,
    legs: [LegGeometry; 4],
    joints: [[usize; 3]; 4],
    q0: [[f64; 3]; 4],
    foot0: [Vec3; 4],
    phase: f64,
    tg: TgParams,
    targets: [f64; 12],
}

impl JointDriver {
    /// A driver for `model` (a quadruped with the analytic leg layout).
    pub fn new(model: &Model, arch: Architecture) -> Result<Self, crate::error::TaskError> {
        let mut legs = Vec::with_capacity(4);
        for l in 0..4 {
            legs.push(LegGeometry::from_model(model, l).map_err(|e| crate::error::TaskError::Invalid(format!("{} baseline: {e}", arch.name())))?);
        }
        let legs: [LegGeometry; 4] = legs.try_into().expect("four legs");
        let joints: [[usize; 3]; 4] = std::array::from_fn(|l| model.legs[l].joints);
        let q0: [[f64; 3]; 4] = std::array::from_fn(|l| joints[l].map(|j| model.default_joint_pos[j]));
        let foot0 = std::array::from_fn(|l| legs[l].foot_position_in_hip(q0[l]));
        let tg = TgParams::from_action(&[0.0; 3]);
        Ok(JointDriver { arch, legs, joints, q0, foot0, phase: 0.0, tg, targets: [0.0; 12] })
    }

    /// Back to phase 0 (called by the env's reset).
    pub fn reset(&mut self) {
        self.phase = 0.0;
    }

    /// TG phase, rad in [0, 2π).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// TG parameters of the last PMTG tick.
    pub fn tg(&self) -> TgParams {
        self.tg
    }

    /// Whether the TG plans leg `l` in stance now (PMTG; E2E plans nothing and reports stance).
    pub fn planned_stance(&self, l: usize) -> bool {
        self.arch != Architecture::Pmtg || (self.phase + PMTG_OFFSETS[l]).rem_euclid(TAU) >= PI
    }

    /// Joint targets in force, rad (joint order of the model's legs FR, FL, RR, RL).
    pub fn targets(&self) -> &[f64; 12] {
        &self.targets
    }

    /// One control tick of `dt` s under `action`: advances the TG, writes the joint targets
    /// and the PD gains into `cmd` (no feed-forward torque).
    pub fn tick(&mut self, action: &[f32], dt: f64, cmd: &mut SimCommand) {
        if self.arch == Architecture::Pmtg {
            self.tg = TgParams::from_action(action);
            self.phase = (self.phase + TAU * self.tg.frequency_hz * dt).rem_euclid(TAU);
        }
        for l in 0..4 {
            let base = match self.arch {
                Architecture::Pmtg => {
                    let (dx, dz) = tg_foot_offset(self.phase + PMTG_OFFSETS[l], &self.tg);
                    let p = self.foot0[l] + Vec3::new(dx, 0.0, dz);
                    self.legs[l].inverse_in_hip(p).unwrap_or(self.q0[l])
                }
                _ => self.q0[l],
            };
            for k in 0..3 {
                let (a, scale) = match self.arch {
                    Architecture::Pmtg => (unit(action[3 + 3 * l + k]), PMTG_RESIDUAL_SCALE[k]),
                    _ => (unit(action[3 * l + k]), E2E_SCALE[k]),
                };
                let q = base[k] + scale * a;
                let j = self.joints[l][k];
                self.targets[3 * l + k] = q;
                (cmd.q_des[j], cmd.qd_des[j], cmd.kp[j], cmd.kd[j], cmd.tau_ff[j]) = (q, 0.0, JOINT_KP, JOINT_KD[k], 0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tg_foot_path_is_continuous_and_lifts_only_in_swing() {
        let p = TgParams { frequency_hz: 2.0, stride: 0.08, lift: 0.05 };
        let n = 4000;
        let mut prev = tg_foot_offset(0.0, &p);
        assert!((prev.0 + 0.08).abs() < 1e-12 && prev.1.abs() < 1e-12);
        for k in 1..=n {
            let ph = TAU * k as f64 / n as f64;
            let cur = tg_foot_offset(ph, &p);
            assert!((cur.0 - prev.0).abs() < 1e-3 && (cur.1 - prev.1).abs() < 1e-3, "jump at phase {ph}");
            if ph > PI + 1e-9 {
                assert_eq!(cur.1, 0.0);
            }
            prev = cur;
        }
        let apex = tg_foot_offset(PI / 2.0, &p);
        assert!(apex.0.abs() < 1e-12 && (apex.1 - 0.05).abs() < 1e-12);
        // mid-stance the foot is under the hip again, moving backwards
        let mid = tg_foot_offset(1.5 * PI, &p);
        let later = tg_foot_offset(1.5 * PI + 0.01, &p);
        assert!(mid.0.abs() < 1e-12 && later.0 < mid.0);
    }

    #[test]
    fn zero_actions_hold_the_standing_pose_and_tg_feet_follow_the_offsets() {
        let model = hilo_model::robots::by_name("a1").unwrap();
        let mut cmd = SimCommand::zeros(model.nj());
        let mut e2e = JointDriver::new(&model, Architecture::E2e).unwrap();
        e2e.tick(&[0.0; 12], 0.002, &mut cmd);
        for j in 0..12 {
            assert!((cmd.q_des[j] - model.default_joint_pos[j]).abs() < 1e-12);
        }
        // PMTG at zero lift and stride: the IK returns the standing pose
        let mut pm = JointDriver::new(&model, Architecture::Pmtg).unwrap();
        let mut a = [0.0f32; PMTG_ACT_DIM];
        (a[1], a[2]) = (-1.0, -1.0);
        pm.tick(&a, 0.002, &mut cmd);
        for j in 0..12 {
            assert!((cmd.q_des[j] - model.default_joint_pos[j]).abs() < 1e-9, "joint {j}: {} vs {}", cmd.q_des[j], model.default_joint_pos[j]);
        }
        // with stride and lift, forward kinematics of the targets puts each foot where the TG says
        (a[1], a[2]) = (0.0, 0.0);
        pm.tick(&a, 0.05, &mut cmd);
        let tg = pm.tg();
        for l in 0..4 {
            let g = LegGeometry::from_model(&model, l).unwrap();
            let q = model.legs[l].joints.map(|j| cmd.q_des[j]);
            let p = g.foot_position_in_hip(q) - g.foot_position_in_hip(model.legs[l].joints.map(|j| model.default_joint_pos[j]));
            let (dx, dz) = tg_foot_offset(pm.phase() + PMTG_OFFSETS[l], &tg);
            assert!((p.x - dx).abs() < 1e-9 && p.y.abs() < 1e-9 && (p.z - dz).abs() < 1e-9, "leg {l}: {p:?} vs ({dx}, {dz})");
            assert_eq!(pm.planned_stance(l), dz == 0.0 && (pm.phase() + PMTG_OFFSETS[l]).rem_euclid(TAU) >= PI);
        }
        // the diagonal pairs are in antiphase: FR with RL, FL with RR
        assert_eq!(pm.planned_stance(0), pm.planned_stance(3));
        assert_eq!(pm.planned_stance(1), pm.planned_stance(2));
        assert_ne!(pm.planned_stance(0), pm.planned_stance(1));
    }
}
