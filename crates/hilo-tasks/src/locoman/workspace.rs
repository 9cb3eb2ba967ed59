//! Workspace volumes of Fig. 8.4: "uniformly sampling multiple angles for each joint within its
//! joint limit, recording the joint configurations without self-collision, and plotting the end
//! effector positions (center of the gripper for LocoMan and foot for the original robot)".
//!
//! Here: joint angles drawn uniformly within the limits of the effector's chain (leg joints, plus
//! the manipulator joints for the gripper), the effector position by forward kinematics in the
//! world with the torso at the mode's pose, samples in self-collision dropped (a point of the
//! moving chain — effector, knee, foot, manipulator joints — inside the trunk box grown by
//! [`WorkspaceConfig::clearance`]), and the volume as the number of occupied voxels of edge
//! [`WorkspaceConfig::voxel`] times the voxel volume. Modes:
//! - **single-arm**: the torso standing (base at the standing height, level), one front leg;
//! - **bimanual**: the torso sitting upright (pitched nose-up by [`WorkspaceConfig::sit_pitch`],
//!   rear hips at [`WorkspaceConfig::sit_hip_height`] above where they are when standing), both
//!   front legs (union);
//! - **combined**: the union of the two.
//!
//! Beside the voxel volumes, the volumes of the convex hulls of the same reached points (one
//! sample per occupied voxel, [`super::hull`]): the thesis does not say how it measured, and its
//! figures exceed what a leg's voxels can fill.
//!
//! And an upper bound that holds for any measure of the reach set itself: every point a chain
//! reaches lies within its reach radius (the largest distance of the effector from the chain's
//! first joint, which is fixed to the torso) of that joint, so each mode's reach set lies in the
//! union of the balls of that radius about the modes' first joints, and no volume of the set
//! (voxels as they shrink, convex hull of a single ball, alpha shape) can exceed that union's.

use hilo_model::spatial::Vec3;
use hilo_model::{forward_kinematics, Data, Model, Shape};
use nalgebra::{Rotation3, UnitQuaternion};
use serde::Serialize;
use std::collections::HashMap;

/// How the workspace is sampled and measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorkspaceConfig {
    /// Joint samples per chain.
    pub samples: usize,
    /// Voxel edge, m.
    pub voxel: f64,
    /// Trunk box growth for the self-collision test, m.
    pub clearance: f64,
    /// Torso pitch when sitting upright for bimanual work, rad (negative: nose up).
    pub sit_pitch: f64,
    /// Rear hip joint height when sitting, m.
    pub sit_hip_height: f64,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for WorkspaceConfig {
    fn default() -> Self {
        WorkspaceConfig { samples: 400_000, voxel: 0.03, clearance: 0.01, sit_pitch: -std::f64::consts::FRAC_PI_2, sit_hip_height: 0.21, seed: 1 }
    }
}

/// Volumes of one robot / effector, m³.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorkspaceVolumes {
    /// One front leg's effector, standing.
    pub single_arm: f64,
    /// Both front legs' effectors, sitting upright.
    pub bimanual: f64,
    /// Union of the two.
    pub combined: f64,
    /// Fraction of samples dropped for self-collision.
    pub rejected: f64,
    /// Convex-hull volumes of the same points: single-arm, bimanual (both effectors' points),
    /// combined.
    pub hull: [f64; 3],
    /// Reach radius: the largest distance of the effector from its chain's first joint, m
    /// (sampled, then refined by coordinate ascent within the limits).
    pub reach: f64,
    /// Volumes of the unions of the balls of radius `reach` about the modes' first joints
    /// (single-arm, bimanual, combined), m³: upper bounds on any volume of the reach sets.
    pub bound: [f64; 3],
}

/// The small deterministic generator of the LocoMan samplers (workspace, pick poses).
pub(crate) struct Lcg(pub(crate) u64);
impl Lcg {
    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [−1, 1).
    pub(crate) fn sym(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
}

/// The chain of joints from the base to `frame`'s body.
fn chain(model: &Model, frame: usize) -> Vec<usize> {
    let mut js = Vec::new();
    let mut b = model.frames[frame].body;
    while b != 0 {
        js.push(b - 1);
        b = model.bodies[b].parent;
    }
    js.reverse();
    js
}

/// The trunk box (half extents) of `model`.
fn trunk_half(model: &Model) -> Vec3 {
    model.collisions.iter().find(|c| c.body == 0).and_then(|c| if let Shape::Box { size } = c.shape { Some(size * 0.5) } else { None }).unwrap_or(Vec3::new(0.19, 0.05, 0.06))
}

/// Voxels reached by `frame`, each with the first sample that reached it.
type Voxels = HashMap<(i64, i64, i64), Vec3>;

/// Samples `frame`'s reach with the base at `base` (nq prefix: position, quaternion w x y z)
/// into `out`; returns the samples kept and dropped for self-collision.
fn sample_voxels(model: &Model, frame: usize, base: &[f64; 7], cfg: &WorkspaceConfig, rng: &mut Lcg, out: &mut Voxels) -> (usize, usize) {
    let js = chain(model, frame);
    let mut data = Data::new(model);
    let mut q = model.standing_configuration();
    q[..7].copy_from_slice(base);
    let half = trunk_half(model) + Vec3::repeat(cfg.clearance);
    // points of the moving chain checked against the trunk: every body origin on the chain
    let bodies: Vec<usize> = js.iter().map(|j| j + 1).skip(2).collect();
    let (mut kept, mut dropped) = (0, 0);
    for _ in 0..cfg.samples {
        for &j in &js {
            let jt = &model.joints[j];
            q[7 + j] = jt.lower + (jt.upper - jt.lower) * rng.unit();
        }
        forward_kinematics(model, &mut data, &q);
        let trunk = data.o_m_i[0];
        let inside = |p: &Vec3| {
            let l = trunk.rot.transpose() * (p - trunk.trans);
            l.x.abs() < half.x && l.y.abs() < half.y && l.z.abs() < half.z
        };
        let p = data.o_m_f[frame].trans;
        if inside(&p) || bodies.iter().any(|&b| inside(&data.o_m_i[b].trans)) {
            dropped += 1;
            continue;
        }
        kept += 1;
        out.entry(((p.x / cfg.voxel).floor() as i64, (p.y / cfg.voxel).floor() as i64, (p.z / cfg.voxel).floor() as i64)).or_insert(p);
    }
    (kept, dropped)
}

/// Distance of `frame` from the origin of the chain's first joint at joint angles `q`.
fn reach_at(model: &Model, data: &mut Data, frame: usize, root: usize, q: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
    (data.o_m_f[frame].trans - data.o_m_i[root].trans).norm()
}

/// The reach radius of `frame` (m): the largest distance from the origin of its chain's first
/// joint over `samples` uniform joint samples, refined from the best one by coordinate ascent
/// with halving steps, clamped to the limits.
pub fn reach_radius(model: &Model, frame: usize, samples: usize, seed: u64) -> f64 {
    let js = chain(model, frame);
    let root = js[0] + 1;
    let mut data = Data::new(model);
    let mut q = model.standing_configuration();
    let mut rng = Lcg(seed);
    let (mut best, mut best_q) = (f64::NEG_INFINITY, q.clone());
    for _ in 0..samples {
        for &j in &js {
            let jt = &model.joints[j];
            q[7 + j] = jt.lower + (jt.upper - jt.lower) * rng.unit();
        }
        let r = reach_at(model, &mut data, frame, root, &q);
        if r > best {
            (best, best_q) = (r, q.clone());
        }
    }
    let mut q = best_q;
    let mut step = 0.1;
    while step > 1e-7 {
        let mut improved = false;
        for &j in &js {
            let jt = &model.joints[j];
            for dir in [1.0, -1.0] {
                let old = q[7 + j];
                q[7 + j] = (old + dir * step).clamp(jt.lower, jt.upper);
                let r = reach_at(model, &mut data, frame, root, &q);
                if r > best {
                    (best, improved) = (r, true);
                } else {
                    q[7 + j] = old;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    best
}

/// Volume of the union of the balls of radius `r` about `centres` (m³), by counting the centres
/// of the cells of edge `h` that lie in a ball.
pub fn ball_union_volume(centres: &[Vec3], r: f64, h: f64) -> f64 {
    let lo = centres.iter().fold(Vec3::repeat(f64::INFINITY), |a, c| a.inf(c)) - Vec3::repeat(r);
    let hi = centres.iter().fold(Vec3::repeat(f64::NEG_INFINITY), |a, c| a.sup(c)) + Vec3::repeat(r);
    let n = ((hi - lo) / h).map(|x| x.ceil() as usize);
    let mut count = 0usize;
    for i in 0..n.x {
        for j in 0..n.y {
            for k in 0..n.z {
                let p = lo + Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * h;
                if centres.iter().any(|c| (p - c).norm_squared() <= r * r) {
                    count += 1;
                }
            }
        }
    }
    count as f64 * h.powi(3)
}

/// World position of the origin of `frame`'s chain's first joint with the base at `base`.
fn chain_root(model: &Model, frame: usize, base: &[f64; 7]) -> Vec3 {
    let mut data = Data::new(model);
    let mut q = model.standing_configuration();
    q[..7].copy_from_slice(base);
    forward_kinematics(model, &mut data, &q);
    data.o_m_i[chain(model, frame)[0] + 1].trans
}

/// Workspace volumes of the effectors `frames[0]` (right/FR) and `frames[1]` (left/FL).
pub fn workspace(model: &Model, frames: [usize; 2], cfg: &WorkspaceConfig) -> WorkspaceVolumes {
    let mut rng = Lcg(cfg.seed);
    let v3 = cfg.voxel.powi(3);
    let standing = [0.0, 0.0, model.standing_height, 1.0, 0.0, 0.0, 0.0];
    let mut single = Voxels::new();
    let (k1, d1) = sample_voxels(model, frames[0], &standing, cfg, &mut rng, &mut single);
    // sitting: rotate about the rear hips' midpoint so that it ends at sit_hip_height
    let rear_hip = {
        let rr = model.legs[2].joints[0] + 1;
        let rl = model.legs[3].joints[0] + 1;
        (model.bodies[rr].placement.trans + model.bodies[rl].placement.trans) * 0.5
    };
    let rot = Rotation3::from_euler_angles(0.0, cfg.sit_pitch, 0.0);
    // the rear hips stay where they are when standing (the robot sits down in place)
    let pos = Vec3::new(rear_hip.x, rear_hip.y, cfg.sit_hip_height) - rot * rear_hip;
    let qu = UnitQuaternion::from_rotation_matrix(&rot);
    let sitting = [pos.x, pos.y, pos.z, qu.w, qu.i, qu.j, qu.k];
    let mut bi = Voxels::new();
    let (k2, d2) = sample_voxels(model, frames[0], &sitting, cfg, &mut rng, &mut bi);
    let (k3, d3) = sample_voxels(model, frames[1], &sitting, cfg, &mut rng, &mut bi);
    let mut combined = single.clone();
    combined.extend(bi.iter().map(|(k, v)| (*k, *v)));
    let hull = [&single, &bi, &combined].map(|v| super::hull::convex_hull_volume(&v.values().copied().collect::<Vec<_>>()));
    let total = (k1 + d1 + k2 + d2 + k3 + d3) as f64;
    let reach = frames.map(|f| reach_radius(model, f, cfg.samples / 4, cfg.seed)).into_iter().fold(0.0, f64::max);
    let (s0, s1, s2) = (chain_root(model, frames[0], &standing), chain_root(model, frames[0], &sitting), chain_root(model, frames[1], &sitting));
    let h = 0.005;
    let bound = [ball_union_volume(&[s0], reach, h), ball_union_volume(&[s1, s2], reach, h), ball_union_volume(&[s0, s1, s2], reach, h)];
    WorkspaceVolumes {
        single_arm: single.len() as f64 * v3,
        bimanual: bi.len() as f64 * v3,
        combined: combined.len() as f64 * v3,
        rejected: (d1 + d2 + d3) as f64 / total,
        hull,
        reach,
        bound,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn go1_foot_reach_radius_matches_the_closed_form() {
        // hip offset 0.08 m across, thigh and calf 0.213 m, knee at least 0.888 rad bent: the foot
        // is farthest from the hip joint with the knee at its limit
        let go1 = hilo_model::robots::go1();
        let r = reach_radius(&go1, go1.frame_id("FR_foot").unwrap(), 20_000, 3);
        let plane = 0.213 * (2.0 + 2.0 * 0.888f64.cos()).sqrt();
        let want = (0.08f64.powi(2) + plane * plane).sqrt();
        assert!((r - want).abs() < 1e-4, "{r} vs {want}");
    }

    #[test]
    fn ball_union_volume_matches_one_ball_and_two_overlapping_balls() {
        let (r, d) = (0.4, 0.1);
        let one = ball_union_volume(&[Vec3::zeros()], r, 0.004);
        assert!((one / (4.0 / 3.0 * PI * r.powi(3)) - 1.0).abs() < 2e-3, "{one}");
        // two balls d apart: twice the ball less the lens π (4r + d)(2r − d)² / 12
        let two = ball_union_volume(&[Vec3::zeros(), Vec3::new(0.0, d, 0.0)], r, 0.004);
        let want = 8.0 / 3.0 * PI * r.powi(3) - PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
        assert!((two / want - 1.0).abs() < 2e-3, "{two} vs {want}");
    }

    #[test]
    fn the_measured_volumes_stay_inside_the_reach_bound() {
        let go1 = hilo_model::robots::go1();
        let cfg = WorkspaceConfig { samples: 40_000, ..WorkspaceConfig::default() };
        let w = workspace(&go1, [go1.frame_id("FR_foot").unwrap(), go1.frame_id("FL_foot").unwrap()], &cfg);
        for k in 0..3 {
            let voxels = [w.single_arm, w.bimanual, w.combined][k];
            assert!(w.hull[k] < w.bound[k] && voxels < w.bound[k] && w.hull[k] > 0.5 * w.bound[k], "{w:?}");
        }
    }
}
