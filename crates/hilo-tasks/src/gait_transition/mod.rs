//! Learned energy-efficient gait transitions over convex MPC (thesis chapter 3; facts §4
//! "Ch.3 GaitChangeEnv").
//!
//! A gait policy at 20 Hz chooses stepping frequency, swing ratio and three phase offsets
//! (convention A, facts §3); a [`LocomotionController`] with the convex-MPC stance solver tracks
//! the commanded forward speed at 500 Hz in a hilo-sim [`World`]. The reward is thesis eq. 3.3
//! with the motor power model of eq. 3.17–3.20 ([`power`]).
//!
//! - [`GaitTransitionTask`] is the platform [`crate::task::Task`]: PPO, SAC, CMA-ES and ARS train it
//!   through [`crate::run::train`] (`hilo train gait-transition`), one checkpoint format with
//!   every other task; [`GaitTransitionEnv`] is one environment for evaluation and play.
//! - [`train`] holds the default training settings; [`eval`] compares the learned policy with
//!   the hand-tuned gaits of thesis Table 3.1; [`generalise`] runs the generalisation tests of
//!   thesis Fig. 3.6 (abrupt speed changes, an 8 cm step, grass); [`entry`] is the registry's eval
//!   and play; [`flat`] holds the non-hierarchical baselines of thesis §3.4.4 (E2E, PMTG),
//!   selected by `task.architecture`.
//!
//! Choices (see `docs/gait_transition.md`): the desired speed ramps 0 → 2.5 m/s over 15 s and
//! holds for 5 s (the reference code's profile, not the thesis text's 1 m/s², so that every speed
//! bin gets the same training time); the rewards are accumulated per 2 ms controller step and
//! summed over the 25 steps of a policy step, as the reference does (an episode's best return is
//! 400 · 25 · 3 = 30 000).

mod config;
pub mod energy;
pub mod entry;
mod env;
pub mod eval;
pub mod flat;
pub mod footfall;
pub mod generalise;
pub mod train;

pub use crate::run::HiddenInit;
pub use config::{GaitTransitionConfig, SpeedProfile, A1_MOTOR_R_OVER_K2};
pub use flat::Architecture;
pub use env::{run_episode, EpisodeSummary, GaitState, GaitTransitionEnv, GaitTransitionTask, PlayFrame, StepMetrics};

use hilo_control::gait::{GaitConvention, GaitParams};
use hilo_learn::es::EsPolicy;
use serde::Serialize;
use std::f64::consts::PI;

/// Action width: f, (sin, cos) of the FL, RR, RL offsets, swing ratio.
pub const ACT_DIM: usize = 8;
/// Observation width of the thesis observation [v̄, v̂_x, v̂_y, v̂_z].
pub const OBS_DIM: usize = 4;
/// Observation width of the extended observation (adds roll, pitch, yaw, gyro, 12 joint angles,
/// sin/cos of the four leg phases).
pub const OBS_DIM_EXTENDED: usize = OBS_DIM + 6 + 12 + 8;
/// Names of the reward terms, in the order they are written.
pub const REWARD_TERMS: [&str; 3] = ["alive", "speed", "energy"];
/// Frequency range of the action, Hz (facts §3: FE [0.001, 4]).
pub const FREQ_RANGE: (f64, f64) = (0.001, 4.0);
/// Swing-ratio range of the action (FE [0.01, 0.99]).
pub const SWING_RANGE: (f64, f64) = (0.01, 0.99);
/// Gear ratio of the A1 motors (thesis §3.7.2).
pub const A1_GEAR_RATIO: f64 = 9.1;
/// CMA-ES σ0 / ARS noise for the fan-in initialisation: of the 0.01 and 0.004 tried, 0.004 kept
/// every candidate of the population standing and reached the better return
/// (docs/gait_transition.md; with the reference initialisation FE's 0.03 goes with it).
pub const SIGMA_FAN_IN: f64 = 0.004;
/// CMA-ES σ0 / ARS noise that goes with the reference initialisation (FE train_cmaes.py).
pub const SIGMA_REFERENCE: f64 = 0.03;

/// Heat coefficient α = (r/k²) / N² at the joint side of a motor with gear ratio N (eq. 3.20).
pub fn heat_coefficient(r_over_k2: f64, gear_ratio: f64) -> f64 {
    r_over_k2 / (gear_ratio * gear_ratio)
}

/// Electrical power of one motor, eq. 3.18/3.20: max(τ q̇ + α τ², 0), W (no regenerative braking).
pub fn motor_power(tau: f64, qd: f64, alpha: f64) -> f64 {
    (tau * qd + alpha * tau * tau).max(0.0)
}

/// Battery power of all motors (the sum of per-motor clamped powers, eq. 3.3's numerator), W.
pub fn power(tau: &[f64], qd: &[f64], alpha: f64) -> f64 {
    tau.iter().zip(qd).map(|(&t, &w)| motor_power(t, w, alpha)).sum()
}

/// The three reward terms of eq. 3.3 for one controller step (already signed and weighted):
/// (alive, speed, energy). `v_des`, `v` in m/s, `power` in W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// c.
    pub alive: f64,
    /// w_v.
    pub w_speed: f64,
    /// w_e.
    pub w_energy: f64,
    /// m, kg.
    pub mass: f64,
    /// Floor of v̄ in the denominators, m/s.
    pub min_speed: f64,
}

impl RewardWeights {
    /// The unweighted terms (1, s², P / (m g max(v̄, v_min))) with
    /// s = clip((v̄ − v) / max(v̄, v_min), −1, 1).
    pub fn raw(&self, v_des: f64, v: f64, power: f64) -> [f64; 3] {
        let denom = v_des.max(self.min_speed);
        let s = ((v_des - v) / denom).clamp(-1.0, 1.0);
        [1.0, s * s, power / (self.mass * 9.8 * denom)]
    }

    /// The weighted terms (c, −w_v s², −w_e P / (m g max(v̄, v_min))) of [`RewardWeights::raw`]
    /// (evaluated as the pre-platform code did, so evaluation reports stay bit-identical).
    pub fn terms(&self, v_des: f64, v: f64, power: f64) -> [f64; 3] {
        let denom = v_des.max(self.min_speed);
        let s = ((v_des - v) / denom).clamp(-1.0, 1.0);
        [self.alive, -self.w_speed * s * s, -self.w_energy * power / (self.mass * 9.8 * denom)]
    }
}

/// A gait command decoded from a policy action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaitAction {
    /// Stepping frequency, Hz.
    pub frequency_hz: f64,
    /// Swing ratio.
    pub swing_ratio: f64,
    /// Offsets of FL, RR, RL relative to FR, rad in (−π, π].
    pub offsets: [f64; 3],
}

impl GaitAction {
    /// Decodes an 8-dim action in [−1, 1] (clipped; NaN is read as 0): a[0] → f ∈ [0.001, 4] Hz,
    /// (a[1], a[2]), (a[3], a[4]), (a[5], a[6]) → offsets of FL, RR, RL as atan2(sin, cos),
    /// a[7] → swing ratio ∈ [0.01, 0.99] (FE gait_change_env.py).
    pub fn from_action(a: &[f32]) -> Self {
        let c = |i: usize| {
            let x = a[i] as f64;
            if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 }
        };
        let lerp = |(lo, hi): (f64, f64), x: f64| lo + (hi - lo) * 0.5 * (x + 1.0);
        GaitAction {
            frequency_hz: lerp(FREQ_RANGE, c(0)),
            swing_ratio: lerp(SWING_RANGE, c(7)),
            offsets: [c(1).atan2(c(2)), c(3).atan2(c(4)), c(5).atan2(c(6))],
        }
    }

    /// The action (in [−1, 1]) that decodes to these parameters (sin/cos of unit length).
    pub fn to_action(&self) -> [f32; ACT_DIM] {
        let inv = |(lo, hi): (f64, f64), x: f64| (2.0 * (x - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0) as f32;
        let mut a = [0.0f32; ACT_DIM];
        a[0] = inv(FREQ_RANGE, self.frequency_hz);
        for k in 0..3 {
            a[1 + 2 * k] = self.offsets[k].sin() as f32;
            a[2 + 2 * k] = self.offsets[k].cos() as f32;
        }
        a[7] = inv(SWING_RANGE, self.swing_ratio);
        a
    }

    /// Controller gait parameters (convention A, FR offset 0).
    pub fn params(&self) -> GaitParams {
        GaitParams {
            frequency_hz: self.frequency_hz,
            swing_ratio: self.swing_ratio,
            phase_offsets: [0.0, self.offsets[0], self.offsets[1], self.offsets[2]],
            convention: GaitConvention::StartsInSwing,
        }
    }

    /// From a preset's parameters (offsets taken relative to FR).
    pub fn from_params(p: &GaitParams) -> Self {
        let w = |x: f64| (x - p.phase_offsets[0]).sin().atan2((x - p.phase_offsets[0]).cos());
        GaitAction { frequency_hz: p.frequency_hz, swing_ratio: p.swing_ratio, offsets: [w(p.phase_offsets[1]), w(p.phase_offsets[2]), w(p.phase_offsets[3])] }
    }
}

/// The thesis policy: one hidden layer of 256 tanh units, tanh output (actions in [−1, 1]).
pub fn thesis_policy(obs_dim: usize) -> EsPolicy {
    let mut spec = hilo_learn::nn::MlpSpec::new(obs_dim, &[256], ACT_DIM, hilo_learn::nn::Activation::Tanh);
    spec.output = hilo_learn::nn::Activation::Tanh;
    EsPolicy::Mlp(spec)
}

/// Initial parameters of the thesis policy: hidden layer per `init`, output weights 0 and
/// output bias set so that the initial policy commands `prior` (a slow trot by default), the
/// action prior that lets a small ES budget start from a gait that walks. Pass `None` for the
/// reference's all-zero output (f = 2 Hz, swing 0.5, all offsets 0: a pronk).
pub fn initial_params(policy: &EsPolicy, prior: Option<GaitAction>, init: HiddenInit, seed: u64) -> Vec<f32> {
    let prior = prior.map(|g| prior_action(&g));
    crate::run::es_initial_params(policy, init, prior.as_ref().map(|a| &a[..]), seed).expect("the thesis policy has 8 outputs")
}

/// The action a tanh-output policy can start from to command `g`: unit-length sin/cos pairs
/// would saturate tanh, so they are scaled by 0.8; frequency and swing ratio are kept inside
/// ±0.95.
pub fn prior_action(g: &GaitAction) -> [f32; ACT_DIM] {
    let a = g.to_action();
    std::array::from_fn(|k| if (1..7).contains(&k) { 0.8 * a[k] } else { a[k].clamp(-0.95, 0.95) })
}

/// The default action prior: slow trot (2 Hz, swing 0.5, offsets π, π, 0).
pub fn trot_prior() -> GaitAction {
    GaitAction { frequency_hz: 2.0, swing_ratio: 0.5, offsets: [PI, PI, 0.0] }
}

