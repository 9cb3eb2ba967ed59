//! The jump **acceleration controller** of thesis §4.2.3 (versatile jumping, chapter 4): a
//! point-mass model of the body that computes the lift-off velocity of a pronk jump from the
//! desired landing displacement and the swing (flight) time, and the body acceleration that
//! reaches it by the end of the stance; or, when the predicted motion leaves the kinematic box,
//! the acceleration that moves the body to a low preparation pose instead (Fig. 4.2).
//!
//! - Lift-off velocity (thesis): v = (p_x/t_sw, p_y/t_sw, g·t_sw/2, p_yaw/t_sw).
//! - Desired acceleration (thesis): a = (v_lift-off − v)/t, t the stance time left.
//! - Prediction: the point mass under constant a for t gives the lift-off position
//!   x + v t + ½ a t² and, when it first moves down, the lowest point of the path. Both must lie in
//!   the box around the stance feet (horizontal half-widths in the yaw frame, a height range above
//!   the feet), else the preparation PD runs. The thesis checks the lift-off position only; at
//!   touch-down (v_z ≈ −g t_sw/2) the constant-acceleration path returns to the lift-off height
//!   but dips ≈ g t_sw²/8 ≈ 0.3 m in between, deeper than the legs, so the lowest point is
//!   checked too.
//! - Split axes (`split_axes`, default off): the horizontal axes (x, y, yaw) and the vertical
//!   decide push-or-prepare separately, and the preparation pose winds the CoM up behind the feet
//!   against the planned lift-off velocity (`windup`). The leg reach bounds the CoM travel in
//!   stance to the box (±0.15 m): a 1 m jump needs ≈ 1.8 m/s at lift-off, which the vertical push
//!   window (≈ 0.1 s, from the preparation height to the top of the box) allows only at ≈ 18
//!   m/s², more than WBIC and the motors realise (measured: 0.52 m of a 1 m jump);
//!   started from the back of the box the horizontal push has ≈ 0.3 s. Measured on the Go1
//!   with `windup` 0.8: 0.72 m, but the faster landing tips the robot on the next jump.
//! - Planning from the current position (`replan`, default on): the thesis computes p once before
//!   the jump, so the distance covered during the push (≈ v_lift-off·t/2) adds to the flight's and
//!   the robot overshoots (the thesis reports overshoot forward). With `replan`, p is the
//!   remaining displacement to the landing target and the lift-off velocity solves
//!   p = (v + v_l)/2·t + v_l·t_sw, which equals the thesis formula at lift-off (t = 0).
//!
//! Axes: planar quantities in the yaw frame of the current heading (x forward, y left), z up,
//! yaw about world z. The output is what the WBIC interface of §4.2.2 takes from the stance
//! controller: 3 linear accelerations and the yaw acceleration (the roll and pitch set points are
//! the caller's, 0 for the controller alone).

use crate::params;
use hilo_model::rpy::wrap_angle;
use nalgebra::Vector3;

/// Acceleration-controller settings (defaults: [`params`] `JUMP_*`, tuned in hilo-sim on the Go1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelConfig {
    /// Gravity, m/s².
    pub gravity: f64,
    /// Half-widths of the box of feasible CoM positions around the stance-feet centroid, yaw
    /// frame (x, y), m.
    pub box_half_xy: [f64; 2],
    /// Feasible base heights above the stance-feet centroid [min, max], m.
    pub box_z: [f64; 2],
    /// Base height of the preparation pose above the feet, m.
    pub prep_height: f64,
    /// Position gains of the preparation PD, 1/s² (x, y, z).
    pub prep_kp: [f64; 3],
    /// Velocity gains of the preparation PD, 1/s (x, y, z, yaw rate).
    pub prep_kd: [f64; 4],
    /// Symmetric clip of the output accelerations (x, y, z m/s², yaw rad/s²).
    pub accel_max: [f64; 4],
    /// Floor of the stance time left in a = Δv / t, s.
    pub min_time: f64,
    /// Plan from the current position each tick (module doc) instead of the fixed displacement.
    pub replan: bool,
    /// Decide push-or-prepare separately for the horizontal axes (x, y, yaw) and the vertical
    /// (module doc); off: one decision for all, as the thesis describes it.
    pub split_axes: bool,
    /// Wind-up of the preparation pose: its CoM target sits this fraction of the box half-width
    /// behind the feet, against the planned horizontal lift-off velocity (full at
    /// `windup_speed`), so the horizontal push can use the whole box.
    pub windup: f64,
    /// Lift-off speed at which the full wind-up applies, m/s.
    pub windup_speed: f64,
}

impl Default for AccelConfig {
    fn default() -> Self {
        AccelConfig {
            gravity: params::GRAVITY,
            box_half_xy: params::JUMP_BOX_HALF_XY,
            box_z: params::JUMP_BOX_Z,
            prep_height: params::JUMP_PREP_HEIGHT,
            prep_kp: params::JUMP_PREP_KP,
            prep_kd: params::JUMP_PREP_KD,
            accel_max: params::JUMP_ACCEL_MAX,
            min_time: params::JUMP_MIN_TIME,
            replan: true,
            split_axes: false,
            windup: params::JUMP_WINDUP,
            windup_speed: params::JUMP_WINDUP_SPEED,
        }
    }
}

/// What the controller sees at one tick of a stance phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelInput {
    /// Base (CoM) position, world, m.
    pub position: Vector3<f64>,
    /// Base linear velocity, world, m/s.
    pub velocity: Vector3<f64>,
    /// Heading (yaw), rad.
    pub yaw: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Centroid of the stance feet, world, m.
    pub feet_centroid: Vector3<f64>,
    /// Stance time left before lift-off, s.
    pub time_left: f64,
    /// Flight (swing) time of the jump, s.
    pub swing_time: f64,
    /// Landing target: base position x, y (world, m) and heading (rad).
    pub target: [f64; 3],
    /// Fixed jump displacement (x, y in the jump's yaw frame, m; yaw, rad) used when
    /// `replan` is off.
    pub displacement: [f64; 3],
    /// The push of this stance has begun, per axis group [horizontal (x, y, yaw), vertical]
    /// (the caller latches each [`AccelOutput::preparing`] entry turning false): the lift-off
    /// acceleration runs to the end of the stance without the box check. Near lift-off the legs
    /// stretch and the predicted lift-off height creeps above the box; falling back to the
    /// preparation pose there retracts the legs mid-push.
    pub committed: [bool; 2],
}

/// The controller's decision at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelOutput {
    /// Commanded accelerations: x, y (yaw frame), z (m/s²), yaw (rad/s²).
    pub accel: [f64; 4],
    /// Lift-off velocity aimed at: x, y (yaw frame), z (m/s), yaw rate (rad/s).
    pub liftoff_velocity: [f64; 4],
    /// Predicted lift-off position relative to the feet centroid, yaw frame, m.
    pub predicted_liftoff: Vector3<f64>,
    /// The preparation pose was commanded [horizontal, vertical] (the prediction left the box).
    pub preparing: [bool; 2],
}

/// Lift-off velocity (v_x, v_y, v_z, v_yaw) of the thesis for displacement (p_x, p_y, p_yaw)
/// and flight time `t_swing`.
pub fn liftoff_velocity(p: [f64; 3], t_swing: f64, gravity: f64) -> [f64; 4] {
    [p[0] / t_swing, p[1] / t_swing, 0.5 * gravity * t_swing, p[2] / t_swing]
}

/// Point mass from `x` at `v` under constant `a` for `t`: (final position, lowest z on the way).
pub fn predict(x: Vector3<f64>, v: Vector3<f64>, a: Vector3<f64>, t: f64) -> (Vector3<f64>, f64) {
    let end = x + v * t + 0.5 * a * t * t;
    let mut lowest = x.z.min(end.z);
    if v.z < 0.0 && a.z > 0.0 {
        let t_min = -v.z / a.z;
        if t_min < t {
            lowest = lowest.min(x.z + 0.5 * v.z * t_min);
        }
    }
    (end, lowest)
}

/// The acceleration controller (stateless apart from its settings).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelerationController {
    /// Settings.
    pub config: AccelConfig,
}

impl AccelerationController {
    /// A controller with `config`.
    pub fn new(config: AccelConfig) -> Self {
        AccelerationController { config }
    }

    /// One stance tick: the lift-off acceleration, or the preparation PD when the predicted
    /// motion leaves the box.
    pub fn compute(&self, u: &AccelInput) -> AccelOutput {
        let c = &self.config;
        let (s, co) = u.yaw.sin_cos();
        let to_yaw = |w: Vector3<f64>| Vector3::new(co * w.x + s * w.y, -s * w.x + co * w.y, w.z);
        let v = to_yaw(u.velocity);
        let x_rel = to_yaw(u.position - u.feet_centroid);
        let t = u.time_left.max(c.min_time);
        let ts = u.swing_time.max(c.min_time);
        let vl = if c.replan {
            let p = to_yaw(Vector3::new(u.target[0] - u.position.x, u.target[1] - u.position.y, 0.0));
            let p_yaw = wrap_angle(u.target[2] - u.yaw);
            let solve = |p: f64, v: f64| (p - 0.5 * v * t) / (0.5 * t + ts);
            [solve(p.x, v.x), solve(p.y, v.y), 0.5 * c.gravity * ts, solve(p_yaw, u.yaw_rate)]
        } else {
            liftoff_velocity(u.displacement, ts, c.gravity)
        };
        let a_des = Vector3::new((vl[0] - v.x) / t, (vl[1] - v.y) / t, (vl[2] - v.z) / t);
        let a_yaw = (vl[3] - u.yaw_rate) / t;
        let clip = |a: f64, k: usize| a.clamp(-c.accel_max[k], c.accel_max[k]);
        let a_des = Vector3::new(clip(a_des.x, 0), clip(a_des.y, 1), clip(a_des.z, 2));
        let (end, lowest) = predict(x_rel, v, a_des, t);
        let in_h = end.x.abs() <= c.box_half_xy[0] && end.y.abs() <= c.box_half_xy[1];
        let in_v = end.z <= c.box_z[1] && end.z >= c.box_z[0] && lowest >= c.box_z[0];
        let [ch, cv] = u.committed;
        let (push_h, push_v) = if c.split_axes { (ch || in_h, cv || in_v) } else { let p = ch || cv || (in_h && in_v); (p, p) };
        let pd = |k: usize, e: f64, v: f64| clip(c.prep_kp[k] * e - c.prep_kd[k] * v, k);
        let windup = |k: usize| -c.windup * c.box_half_xy[k] * (vl[k] / c.windup_speed.max(1e-6)).clamp(-1.0, 1.0);
        let accel = [
            if push_h { a_des.x } else { pd(0, windup(0) - x_rel.x, v.x) },
            if push_h { a_des.y } else { pd(1, windup(1) - x_rel.y, v.y) },
            if push_v { a_des.z } else { pd(2, c.prep_height - x_rel.z, v.z) },
            if push_h { clip(a_yaw, 3) } else { clip(-c.prep_kd[3] * u.yaw_rate, 3) },
        ];
        AccelOutput { accel, liftoff_velocity: vl, predicted_liftoff: end, preparing: [!push_h, !push_v] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input() -> AccelInput {
        AccelInput {
            position: Vector3::new(0.0, 0.0, 0.22),
            velocity: Vector3::zeros(),
            yaw: 0.0,
            yaw_rate: 0.0,
            feet_centroid: Vector3::new(0.0, 0.0, 0.0),
            time_left: 0.1,
            swing_time: 0.5,
            target: [0.5, 0.0, 0.0],
            displacement: [0.5, 0.0, 0.0],
            committed: [false; 2],
        }
    }

    #[test]
    fn liftoff_velocity_is_the_thesis_formula() {
        let v = liftoff_velocity([1.0, -0.2, std::f64::consts::FRAC_PI_2], 0.5, 9.81);
        assert_eq!(v, [2.0, -0.4, 0.5 * 9.81 * 0.5, std::f64::consts::PI]);
    }

    #[test]
    fn point_mass_prediction_matches_integration() {
        let (x, v, a, t) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(1.0, 0.5, -2.0), Vector3::new(-3.0, 1.0, 9.0), 0.5);
        let (end, lowest) = predict(x, v, a, t);
        let n = 100_000;
        let dt = t / n as f64;
        let (mut p, mut w, mut low) = (x, v, x.z);
        for _ in 0..n {
            p += w * dt + 0.5 * a * dt * dt;
            w += a * dt;
            low = low.min(p.z);
        }
        assert!((end - p).norm() < 1e-9, "{end} vs {p}");
        assert!((lowest - low).abs() < 1e-6, "{lowest} vs {low}");
        // v_z = −2, a_z = 9: lowest at t = 2/9, z = 0.3 − 2²/(2·9)
        assert!((lowest - (0.3 - 4.0 / 18.0)).abs() < 1e-12);
    }

    #[test]
    fn replanned_liftoff_lands_on_the_target_under_the_point_mass_model() {
        let c = AccelerationController::new(AccelConfig { box_half_xy: [10.0; 2], box_z: [-10.0, 10.0], accel_max: [1e9; 4], ..AccelConfig::default() });
        let mut u = input();
        u.time_left = 0.4;
        u.velocity = Vector3::new(0.3, -0.1, -0.5);
        u.target = [0.8, 0.2, 1.0];
        u.yaw_rate = 0.2;
        let out = c.compute(&u);
        assert_eq!(out.preparing, [false; 2]);
        let t = u.time_left;
        let a = Vector3::new(out.accel[0], out.accel[1], out.accel[2]);
        let (end, _) = predict(u.position, u.velocity, a, t);
        let v_end = u.velocity + a * t;
        for k in 0..2 {
            assert!((v_end[k] - out.liftoff_velocity[k]).abs() < 1e-12);
            let land = end[k] + out.liftoff_velocity[k] * u.swing_time;
            assert!((land - u.target[k]).abs() < 1e-12, "axis {k}: {land}");
        }
        assert!((v_end.z - 0.5 * 9.81 * 0.5).abs() < 1e-12);
        let yaw_land = 0.5 * (u.yaw_rate + out.liftoff_velocity[3]) * t + out.liftoff_velocity[3] * u.swing_time;
        assert!((yaw_land - 1.0).abs() < 1e-12);
    }

    #[test]
    fn fixed_displacement_uses_the_thesis_velocity() {
        let c = AccelerationController::new(AccelConfig { replan: false, box_half_xy: [10.0; 2], box_z: [-10.0, 10.0], ..AccelConfig::default() });
        let u = AccelInput { time_left: 0.25, ..input() };
        let out = c.compute(&u);
        assert_eq!(out.liftoff_velocity, liftoff_velocity(u.displacement, 0.5, params::GRAVITY));
        assert!((out.accel[0] - 1.0 / 0.25).abs() < 1e-12);
    }

    #[test]
    fn leaving_the_box_commands_the_preparation_pose() {
        let c = AccelerationController::default();
        // early in stance: the push would carry the base above the box
        let mut u = input();
        u.time_left = 0.45;
        u.position.z = 0.3;
        let out = c.compute(&u);
        assert!(out.preparing[1], "{:?}", out);
        assert!(out.accel[2] < 0.0, "moves down toward the preparation height");
        // ... and with a wind-up the horizontal preparation moves the CoM behind the feet
        // against the jump (accelerates backward)
        let wound = AccelerationController::new(AccelConfig { windup: 0.8, ..AccelConfig::default() }).compute(&u);
        assert!(out.preparing[0] && wound.accel[0] < 0.0, "{:?}", wound);
        // just after touch-down: the path dips below the box although the lift-off point is fine
        let mut u = input();
        u.time_left = 0.5;
        u.velocity.z = -0.5 * 9.81 * 0.5;
        u.target = [0.0, 0.0, 0.0];
        let out = c.compute(&u);
        assert!(out.predicted_liftoff.z >= c.config.box_z[0]);
        assert!(out.preparing[1]);
        assert!(out.accel[2] > 0.0, "brakes the fall");
        // low, at rest, late in stance: push
        let u = AccelInput { time_left: 0.1, ..input() };
        let out = c.compute(&u);
        assert_eq!(out.preparing, [false; 2], "{:?}", out);
        assert!(out.accel[2] > 0.0 && out.accel[0] > 0.0);
        // committed: the push goes on although the base is above the box
        let u = AccelInput { time_left: 0.02, position: Vector3::new(0.0, 0.0, 0.38), committed: [true; 2], ..input() };
        assert_eq!(c.compute(&u).preparing, [false; 2]);
        assert!(c.compute(&AccelInput { committed: [false; 2], ..u }).preparing[1]);
    }

    #[test]
    fn split_axes_push_horizontally_while_the_vertical_still_prepares() {
        // wound up behind the feet, 0.25 s before lift-off: the horizontal push fits the box, the
        // vertical one would overshoot its top
        let mut u = input();
        u.time_left = 0.25;
        u.position = Vector3::new(-0.12, 0.0, 0.22);
        u.target = [0.3, 0.0, 0.0];
        let split = AccelerationController::new(AccelConfig { split_axes: true, windup: 0.8, ..AccelConfig::default() }).compute(&u);
        assert_eq!(split.preparing, [false, true], "{:?}", split);
        assert!(split.accel[0] > 0.0);
        // the thesis's single decision: everything prepares
        let one = AccelerationController::new(AccelConfig { split_axes: false, windup: 0.8, ..AccelConfig::default() }).compute(&u);
        assert_eq!(one.preparing, [true, true]);
        assert_eq!(one.accel[2], split.accel[2]);
    }
}
