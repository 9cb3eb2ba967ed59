//! Swing-leg control: key points, Raibert landing, smooth interpolation, IK → joint PD targets
//! (facts §2.5, thesis §6.3.3).
//!
//! Everything is planned in the *horizontal frame* H of the base: origin at the base origin,
//! axes yawed with the base but level (z up), so H = R_rp · (base frame) with R = R_yaw R_rp.
//! Per swing the three key points are
//!
//! - lift-off P₀: the foot position (in H) at the moment the leg enters swing;
//! - landing P₂ (re-planned every tick): the hip's nominal foot point (hip origin plus the lateral
//!   hip offset) + clip(v_hip · T_stance / 2) (Raibert, CJ clip x ±0.15, y ±0.08 m), where v_hip
//!   = v + ω × r_hip in H, plus k·(v − v_des) (MIT 0.03; 0 by default) inside the clip, plus an
//!   additive policy residual; z = −(desired base height) +
//!   residual_z, clipped to [−0.35, −0.10] m (CJ);
//! - mid-air P₁: the midpoint in x, y and max(z₀, z₂) + clearance in z.
//!
//! Interpolation (MIT style): x, y follow one smoothstep b(u) = 3u² − 2u³ = u³ + 3u²(1 − u) from
//! P₀ to P₂ over the whole swing; z follows two such cubics, P₀ → P₁ over the first half and
//! P₁ → P₂ over the second, so the foot leaves and lands with zero velocity and the curve is
//! C¹. The target is mapped to the base frame, then to joint angles by the analytic IK
//! (`LegGeometry::inverse_in_base`, knee-backward branch); q̇_des = J⁻¹ ṗ_des.

use crate::NUM_LEGS;
use crate::legs::{LegsState, Quadruped};
use nalgebra::{Matrix3, Vector3};

/// Swing settings. `Default`: CJ/JC (facts §1.3, §2.5).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwingConfig {
    /// Apex height above max(lift-off, landing) z, m (CJ example 0.1).
    pub clearance: f64,
    /// Limits |Δx|, |Δy| of the Raibert term v_hip T_stance / 2, m (CJ ±0.15, ±0.08).
    pub raibert_clip: [f64; 2],
    /// Range of the landing z in H (relative to the base), m (CJ [−0.35, −0.10]).
    pub foot_z_range: [f64; 2],
    /// Joint PD position gain in swing, N·m/rad (CJ/JC 30; FE A1 100).
    pub kp: f64,
    /// Joint PD velocity gain in swing, N·m·s/rad (CJ/JC 1; FE A1 2).
    pub kd: f64,
    /// Raibert velocity-error gain k of the landing term k·(v − v_des), s (FE/CJ 0; MIT cMPC 0.03).
    pub raibert_gain: f64,
}

impl Default for SwingConfig {
    fn default() -> Self {
        SwingConfig { clearance: 0.1, raibert_clip: [0.15, 0.08], foot_z_range: [-0.35, -0.10], kp: 30.0, kd: 1.0, raibert_gain: 0.0 }
    }
}

impl SwingConfig {
    /// Gains and clearance tuned in hilo-sim ([`crate::params::TUNED_SWING_PD`],
    /// [`crate::params::TUNED_SWING_CLEARANCE`]) with CJ geometry.
    pub fn tuned() -> Self {
        let [kp, kd] = crate::params::TUNED_SWING_PD;
        SwingConfig { kp, kd, clearance: crate::params::TUNED_SWING_CLEARANCE, ..Default::default() }
    }

    /// FE's A1 swing gains (facts §1.3: kp 100, kd 2) with CJ geometry.
    pub fn fe_a1() -> Self {
        SwingConfig { kp: 100.0, kd: 2.0, ..Default::default() }
    }
}

/// b(u) = 3u² − 2u³ and its derivative, u clamped to [0, 1].
fn smoothstep(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u))
}

/// One swing curve through lift-off, mid-air and landing key points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingTrajectory {
    /// Lift-off point P₀, m.
    pub start: Vector3<f64>,
    /// Mid-air point P₁ (reached at s = 0.5), m.
    pub mid: Vector3<f64>,
    /// Landing point P₂, m.
    pub end: Vector3<f64>,
}

impl SwingTrajectory {
    /// The curve from `start` to `end` with apex `clearance` above the higher of the two.
    pub fn new(start: Vector3<f64>, end: Vector3<f64>, clearance: f64) -> Self {
        let mid = Vector3::new(0.5 * (start.x + end.x), 0.5 * (start.y + end.y), start.z.max(end.z) + clearance);
        SwingTrajectory { start, mid, end }
    }

    /// Position and derivative d/ds at swing progress s ∈ [0, 1].
    pub fn eval(&self, s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let s = s.clamp(0.0, 1.0);
        let (b, db) = smoothstep(s);
        let mut p = self.start + (self.end - self.start) * b;
        let mut d = (self.end - self.start) * db;
        let (z0, z1, u) = if s < 0.5 { (self.start.z, self.mid.z, 2.0 * s) } else { (self.mid.z, self.end.z, 2.0 * s - 1.0) };
        let (bz, dbz) = smoothstep(u);
        p.z = z0 + (z1 - z0) * bz;
        d.z = (z1 - z0) * dbz * 2.0;
        (p, d)
    }
}

/// Per-tick input of one swing leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingInput {
    /// Progress through the swing, [0, 1].
    pub progress: f64,
    /// Swing duration, s.
    pub swing_duration: f64,
    /// Stance duration, s (Raibert term).
    pub stance_duration: f64,
    /// Base linear velocity in H, m/s.
    pub velocity: Vector3<f64>,
    /// Base angular velocity in H, rad/s.
    pub omega: Vector3<f64>,
    /// Desired base height above the ground, m.
    pub height: f64,
    /// Additive landing residual in H (e.g. from a policy), m.
    pub residual: Vector3<f64>,
    /// Commanded base velocity in H, m/s (used by the term k·(v − v_des) only).
    pub velocity_des: Vector3<f64>,
}

/// Joint targets of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegTarget {
    /// Desired joint angles (abduction, thigh, calf), rad.
    pub q: [f64; 3],
    /// Desired joint velocities, rad/s.
    pub qd: [f64; 3],
    /// Desired foot position in the base frame, m.
    pub foot: Vector3<f64>,
    /// True if the IK target had to be pulled back into reach.
    pub clamped: bool,
}

/// Swing controller state: lift-off points and which legs are in swing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingController {
    /// Settings.
    pub config: SwingConfig,
    liftoff: [Vector3<f64>; NUM_LEGS],
    in_swing: [bool; NUM_LEGS],
    last: [SwingTrajectory; NUM_LEGS],
}

/// Level part R_rp = R_yawᵀ R of an orientation (maps base-frame vectors into H).
pub fn level_rotation(rot: &Matrix3<f64>) -> Matrix3<f64> {
    let yaw = rot[(1, 0)].atan2(rot[(0, 0)]);
    hilo_model::rpy::yaw_matrix(yaw).transpose() * rot
}

impl SwingController {
    /// A controller with no leg in swing.
    pub fn new(config: SwingConfig) -> Self {
        let z = Vector3::zeros();
        SwingController { config, liftoff: [z; NUM_LEGS], in_swing: [false; NUM_LEGS], last: [SwingTrajectory { start: z, mid: z, end: z }; NUM_LEGS] }
    }

    /// Mark leg `l` as in stance (its next swing records a new lift-off point).
    pub fn set_stance(&mut self, l: usize) {
        self.in_swing[l] = false;
    }

    /// The trajectory used at the last [`SwingController::leg_target`] of leg `l` (frame H).
    pub fn trajectory(&self, l: usize) -> &SwingTrajectory {
        &self.last[l]
    }

    /// Raibert landing point of leg `l` in H (see the module documentation).
    pub fn landing(&self, robot: &Quadruped, r_level: &Matrix3<f64>, l: usize, u: &SwingInput) -> Vector3<f64> {
        let g = &robot.legs[l];
        let hip = r_level * (g.hip_offset + Vector3::new(0.0, g.l_hip, 0.0));
        let v_hip = u.velocity + u.omega.cross(&hip);
        let [cx, cy] = self.config.raibert_clip;
        let k = self.config.raibert_gain;
        let dx = (v_hip.x * u.stance_duration / 2.0 + k * (u.velocity.x - u.velocity_des.x)).clamp(-cx, cx);
        let dy = (v_hip.y * u.stance_duration / 2.0 + k * (u.velocity.y - u.velocity_des.y)).clamp(-cy, cy);
        let [z0, z1] = self.config.foot_z_range;
        Vector3::new(hip.x + dx + u.residual.x, hip.y + dy + u.residual.y, (-u.height + u.residual.z).clamp(z0, z1))
    }

    /// Joint targets of swing leg `l` at this tick.
    pub fn leg_target(&mut self, robot: &Quadruped, legs: &LegsState, l: usize, u: &SwingInput) -> LegTarget {
        let r_level = level_rotation(&legs.rot);
        if !self.in_swing[l] {
            self.in_swing[l] = true;
            self.liftoff[l] = r_level * legs.feet[l];
        }
        let end = self.landing(robot, &r_level, l, u);
        let traj = SwingTrajectory::new(self.liftoff[l], end, self.config.clearance);
        self.last[l] = traj;
        let (p_h, dp_h) = traj.eval(u.progress);
        let v_h = if u.swing_duration > 0.0 { dp_h / u.swing_duration } else { Vector3::zeros() };
        let p_b = r_level.transpose() * p_h;
        let v_b = r_level.transpose() * v_h;
        leg_ik(robot, l, p_b, v_b, legs.q[l])
    }
}

/// Joint angles and rates placing foot `l` at `p` (base frame) moving at `v`: IK with the target
/// pulled into 98 % of the reachable shell if needed, joint limits applied; on failure the
/// current angles `q_now` are held.
pub fn leg_ik(robot: &Quadruped, l: usize, p: Vector3<f64>, v: Vector3<f64>, q_now: [f64; 3]) -> LegTarget {
    let g = &robot.legs[l];
    let (rmin, rmax) = g.reach();
    let rel = p - g.hip_offset;
    let d = rel.norm();
    let mut clamped = false;
    let mut target = p;
    if d > 0.98 * rmax || d < 1.02 * rmin {
        clamped = true;
        target = g.hip_offset + rel * (d.clamp(1.02 * rmin, 0.98 * rmax) / d.max(1e-9));
    }
    let q = match g.inverse_in_base(target) {
        Ok(q) => q,
        Err(_) => return LegTarget { q: q_now, qd: [0.0; 3], foot: p, clamped: true },
    };
    let js = robot.joints[l];
    let q: [f64; 3] = std::array::from_fn(|k| q[k].clamp(robot.lower[js[k]], robot.upper[js[k]]));
    let qd = g.joint_velocities(q, v).map(|x| [x.x, x.y, x.z]).unwrap_or([0.0; 3]);
    LegTarget { q, qd, foot: target, clamped }
}

#[cfg(test)]
mod tests;
