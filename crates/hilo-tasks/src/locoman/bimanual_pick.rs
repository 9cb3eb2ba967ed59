//! Bimanual pick (thesis chapter 8): sitting upright on its rear calves, LocoMan takes a 200 g
//! cylinder (a rod lying across two fixed posts in front of its chest) with both grippers at
//! once and lifts it; success rate over randomised rod poses.
//!
//! Each trial: a fresh [`LocomanSim`], the stand-up switcher to bimanual mode, then the rod and
//! its posts are placed relative to where the grippers came to rest (the evaluation's
//! "perception" is the simulator's true poses, as in [`super::pick`]), offset by a uniform
//! ±[`BimanualPickConfig::position_jitter`] in x and z and a yaw of
//! ±[`BimanualPickConfig::yaw_jitter`]. Both grippers keep the orientation the switcher left them
//! in (jaws pointing forward-up, pad normals in the sagittal plane, so the horizontal rod lies
//! across the pads), turned about the vertical by the rod's yaw with
//! [`BimanualPickConfig::align_yaw`], and, per gripper:
//! 1. jaw open; to a pre-grasp point [`BimanualPickConfig::approach`] back along the jaw axis;
//! 2. along the jaw axis until the rod lies between the pads [`BimanualPickConfig::pad_gap`] from
//!    the fixed pad; jaw closed (the grip force is the servo's torque limit);
//! 3. both lift by [`BimanualPickConfig::lift`] and hold.
//!
//! Success: at the end the rod's centre is at least 0.8 × [`BimanualPickConfig::lift`] above
//! where it lay, it lies within both grippers' pads (as in the carry check), it is nearly level
//! (tilt below 0.2 rad), and the robot never fell ([`LocomanSim::tilt_and_fall`]).
//!
//! The rod is 8 mm thick (hilo's jaws open 15.6 mm, [`super::pick`]; a 12 mm rod left 1.8 mm a
//! side and 6 / 20 succeeded) and 0.36 m long: each end passes 2 cm through one gripper (the
//! grippers sit 0.32 m apart); it lies on two posts 4 cm inside the grippers, each with two lips
//! of height [`BimanualPickConfig::cradle`] in front of and behind it. On flat posts a pad that
//! grazes the rod on the way in rolls it off (13 / 20 succeeded; docs/locoman.md).

use super::sim::{LocomanSim, LocomanSimConfig};
use hilo_control::locoman::commander::{Effector, Keyframe, PoseScript};
use hilo_control::wbc::{Mode, Side};
use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::Model;
use hilo_sim::{ObjectSpec, SimError, Terrain};
use nalgebra::UnitQuaternion;
use rayon::prelude::*;
use serde::Serialize;

/// Settings of the bimanual pick (module docs; m, rad, s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BimanualPickConfig {
    /// Rod radius.
    pub radius: f64,
    /// Rod length.
    pub length: f64,
    /// Rod mass, kg.
    pub mass: f64,
    /// Gap between the fixed pad's face and the rod before closing.
    pub pad_gap: f64,
    /// Ready pose of the grasp centres relative to where they rest after the switcher (forward,
    /// up); the rod is placed `approach` ahead of the jaws from there, then jittered.
    pub grasp_offset: [f64; 2],
    /// Uniform offset of the rod, ± in x and z.
    pub position_jitter: f64,
    /// Uniform yaw of the rod, ±.
    pub yaw_jitter: f64,
    /// Pre-grasp distance back along the jaw axis.
    pub approach: f64,
    /// Lift height.
    pub lift: f64,
    /// Jaw open / closed targets, rad.
    pub jaw: [f64; 2],
    /// Times: reach, approach, jaw, lift, hold.
    pub times: [f64; 5],
    /// Height of the lips in front of and behind the rod on each post (0: flat posts, on which
    /// the rod rolls away at the slightest touch).
    pub cradle: f64,
    /// Turn the grippers with the rod's yaw before the approach.
    pub align_yaw: bool,
}

impl Default for BimanualPickConfig {
    fn default() -> Self {
        BimanualPickConfig {
            radius: 0.004,
            length: 0.36,
            mass: 0.2,
            pad_gap: 0.0025,
            grasp_offset: [-0.1, -0.2],
            position_jitter: 0.01,
            yaw_jitter: 0.05,
            approach: 0.05,
            lift: 0.05,
            jaw: [0.5, 0.0],
            times: [2.0, 1.5, 0.8, 1.5, 2.0],
            cradle: 0.003,
            align_yaw: true,
        }
    }
}

/// Outcome of one trial.
#[derive(Debug, Clone, Serialize)]
pub struct BimanualTrial {
    /// Trial index.
    pub index: usize,
    /// Rod offset (x, z, m) and yaw (rad) drawn for this trial.
    pub offset: [f64; 3],
    /// Success (module docs).
    pub success: bool,
    /// Why not (None on success).
    pub failure: Option<String>,
    /// Rod centre where it lay and at the end, world, m.
    pub rod_start: [f64; 3],
    /// Rod centre at the end, world, m.
    pub rod_final: [f64; 3],
    /// Height gained, m.
    pub lifted: f64,
    /// Jaw angles with the rod gripped (right, left), rad.
    pub jaw_angles: [f64; 2],
    /// Simulated time, s.
    pub sim_time: f64,
}

/// The evaluation's result.
#[derive(Debug, Clone, Serialize)]
pub struct BimanualPickReport {
    /// Settings.
    pub config: BimanualPickConfig,
    /// Seed of the pose sampler.
    pub seed: u64,
    /// Trials.
    pub trials: Vec<BimanualTrial>,
    /// Successes / trials.
    pub success_rate: f64,
}

/// Runs `trials` randomised bimanual picks (in parallel; each is deterministic).
pub fn bimanual_pick(model: &Model, cfg: &BimanualPickConfig, trials: usize, seed: u64) -> Result<BimanualPickReport, SimError> {
    let mut rng = super::workspace::Lcg(seed ^ 0x5bd1_e995_1234_5678);
    rng.unit();
    let offsets: Vec<[f64; 3]> = (0..trials).map(|_| [cfg.position_jitter * rng.sym(), cfg.position_jitter * rng.sym(), cfg.yaw_jitter * rng.sym()]).collect();
    let trials: Result<Vec<_>, _> = offsets
        .par_iter()
        .enumerate()
        .map(|(i, o)| match trial(model, cfg, i, *o) {
            // a rod wedged between the pads can tunnel into them: a failed trial, not an error
            Err(SimError::Diverged { reason, .. }) => Ok(BimanualTrial { index: i, offset: *o, success: false, failure: Some(format!("simulation diverged: {reason:?}")), rod_start: [f64::NAN; 3], rod_final: [f64::NAN; 3], lifted: f64::NAN, jaw_angles: [f64::NAN; 2], sim_time: f64::NAN }),
            other => other,
        })
        .collect();
    let trials = trials?;
    let ok = trials.iter().filter(|t| t.success).count();
    Ok(BimanualPickReport { config: *cfg, seed, success_rate: ok as f64 / trials.len().max(1) as f64, trials })
}

struct Run {
    sim: LocomanSim,
    fell: bool,
}

impl Run {
    fn ticks(&mut self, seconds: f64) -> Result<(), SimError> {
        let n = (seconds / self.sim.controller.config.control_dt).round() as usize;
        for _ in 0..n {
            self.sim.tick()?;
            self.fell |= self.sim.tilt_and_fall().1;
        }
        Ok(())
    }
    /// Both grippers to absolute positions in `t` s, turning by `yaw` about world z (0: the
    /// orientation held), then ticks there.
    fn grippers_to(&mut self, goals: [Vec3; 2], t: f64, yaw: f64) -> Result<(), SimError> {
        let t0 = self.sim.time();
        for (s, side) in [Side::Right, Side::Left].into_iter().enumerate() {
            let now = self.sim.commander.target(Effector::Gripper(side), t0);
            let d = goals[s] - now.pos;
            let script = PoseScript { keyframes: vec![Keyframe { t: 0.0, pos: [0.0; 3], rpy: [0.0; 3] }, Keyframe { t, pos: d.into(), rpy: [0.0, 0.0, yaw] }] };
            self.sim.commander.play(Effector::Gripper(side), script, t0);
        }
        self.ticks(t)
    }
}

fn trial(model: &Model, cfg: &BimanualPickConfig, index: usize, offset: [f64; 3]) -> Result<BimanualTrial, SimError> {
    let mut run = Run { sim: LocomanSim::new(model, Terrain::Flat { height: 0.0 }, LocomanSimConfig::default())?, fell: false };
    run.ticks(0.25)?;
    run.sim.commander.switch_to(Mode::Bimanual).map_err(|e| SimError::Config { field: "bimanual".into(), reason: e })?;
    while run.sim.commander.switching() {
        run.ticks(0.25)?;
    }
    run.ticks(0.5)?;
    let frames = run.sim.controller.layout().frames.grippers;
    // to the ready pose, in free space in front of the chest
    let rest = [0, 1].map(|s| run.sim.frame_poses(frames[s]).truth.0);
    run.grippers_to(rest.map(|p| p + Vec3::new(cfg.grasp_offset[0], 0.0, cfg.grasp_offset[1])), cfg.times[0], 0.0)?;
    run.ticks(0.5)?;
    let g = [0, 1].map(|s| run.sim.frame_poses(frames[s]).truth);
    let jaw_dir = [0, 1].map(|s| -g[s].1.column(2).into_owned());
    // the rod ahead of the jaw tips: its axis where the pads close once each gripper has moved
    // `approach` along its jaw axis; along the line between the grippers, yawed by offset[2]
    let (yaw, jitter) = (offset[2], Vec3::new(offset[0], 0.0, offset[1]));
    let rod_in_gripper = |r: &Mat3| r * Vec3::new(-(cfg.radius + cfg.pad_gap), 0.0, 0.0);
    let ends = [0, 1].map(|s| g[s].0 + jaw_dir[s] * cfg.approach + rod_in_gripper(&g[s].1));
    let mid = (ends[0] + ends[1]) * 0.5 + jitter;
    let axis = Vec3::new(-yaw.sin(), yaw.cos(), 0.0);
    let half = 0.5 * (ends[1] - ends[0]).norm();
    // with `align_yaw` the grippers turn with the rod, so its line stays parallel to the pads
    let turn = if cfg.align_yaw { yaw } else { 0.0 };
    let pads = [0, 1].map(|s| hilo_model::rpy::rpy_to_matrix(&Vec3::new(0.0, 0.0, turn)) * g[s].1);
    let approach_dir = [0, 1].map(|s| -pads[s].column(2).into_owned());
    let grasp = [0, 1].map(|s| {
        let end = mid + axis * if s == 0 { -half } else { half };
        end - rod_in_gripper(&pads[s])
    });
    let rod_centre = mid;
    let q = UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, yaw);
    let rod_spec = ObjectSpec::new(hilo_model::Shape::Cylinder { radius: cfg.radius, length: cfg.length }, cfg.mass).named("rod").with_quaternion([q.w, q.i, q.j, q.k]).at(rod_centre);
    // posts under the rod, inside the grippers; lips (4 mm thick) in front of and behind the rod,
    // turned with it, 0.5 mm clear of it
    let post_h = rod_centre.z - cfg.radius;
    let (across, lip_q) = (Vec3::new(axis.y, -axis.x, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, yaw));
    let lip_thickness = 0.004;
    for s in [-1.0, 1.0] {
        let p = rod_centre + axis * (s * (half - 0.04));
        run.sim.world.add_object(ObjectSpec::fixed_box(Vec3::new(0.03, 0.02, post_h)).named("post").at(Vec3::new(p.x, p.y, 0.5 * post_h)))?;
        for side in [-1.0, 1.0].into_iter().filter(|_| cfg.cradle > 0.0) {
            let c = Vec3::new(p.x, p.y, post_h + 0.5 * cfg.cradle) + across * (side * (cfg.radius + 0.0005 + 0.5 * lip_thickness));
            run.sim.world.add_object(ObjectSpec::fixed_box(Vec3::new(lip_thickness, 0.02, cfg.cradle)).named("lip").with_quaternion([lip_q.w, lip_q.i, lip_q.j, lip_q.k]).at(c))?;
        }
    }
    let rod = run.sim.world.add_object(rod_spec)?;
    run.ticks(0.3)?;
    let start = run.sim.world.object(rod).position;
    for s in 0..2 {
        run.sim.controller.set_jaw(s, cfg.jaw[0]);
    }
    let [t_reach, t_app, t_jaw, t_lift, t_hold] = cfg.times;
    run.ticks(t_jaw)?;
    // pre-grasp: back along the jaw axis from the (jittered) grasp, then onto the rod
    let pre = [0, 1].map(|s| grasp[s] - approach_dir[s] * cfg.approach);
    run.grippers_to(pre, 0.5 * t_reach, turn)?;
    run.grippers_to(grasp, t_app, 0.0)?;
    run.ticks(0.2)?;
    for s in 0..2 {
        run.sim.controller.set_jaw(s, cfg.jaw[1]);
    }
    run.ticks(t_jaw)?;
    let jq = run.sim.world.q();
    let jaw_angles = [0, 1].map(|s| jq[7 + run.sim.controller.layout().jaws[s]]);
    run.grippers_to(grasp.map(|p| p + Vec3::new(0.0, 0.0, cfg.lift)), t_lift, 0.0)?;
    run.ticks(t_hold)?;
    let st = *run.sim.world.object(rod);
    let lifted = st.position.z - start.z;
    let rr = super::pick::quat_rot(st.quaternion);
    let rod_axis = rr.column(2).into_owned();
    let tilt = rod_axis.z.abs().asin();
    let pad = hilo_model::robots::locoman::PAD_SIZE;
    let mut in_jaws = true;
    for s in 0..2 {
        let gp = run.sim.frame_poses(frames[s]).truth;
        // the rod's nearest point to the grasp centre, in the grasp frame
        let c = st.position + rod_axis * rod_axis.dot(&(gp.0 - st.position));
        let local = gp.1.transpose() * (c - gp.0);
        in_jaws &= local.z.abs() <= 0.5 * pad.z + cfg.radius && local.x.abs() <= 0.03;
    }
    let failure = if run.fell {
        Some("robot fell".to_string())
    } else if lifted < 0.8 * cfg.lift {
        Some(format!("rod lifted only {:.1} mm", lifted * 1e3))
    } else if !in_jaws {
        Some("rod not in both grippers".into())
    } else if tilt > 0.2 {
        Some(format!("rod tilted {tilt:.2} rad"))
    } else {
        None
    };
    Ok(BimanualTrial { index, offset, success: failure.is_none(), failure, rod_start: start.into(), rod_final: st.position.into(), lifted, jaw_angles, sim_time: run.sim.time() })
}

/// The report as a table.
pub fn bimanual_pick_text(r: &BimanualPickReport) -> String {
    let c = &r.config;
    let mut s = format!("Bimanual pick (sitting upright): {:.0} g rod, {:.0} mm × {:.2} m, lifted {:.0} cm with both grippers; {} trials, seed {}\n", c.mass * 1e3, 2e3 * c.radius, c.length, c.lift * 1e2, r.trials.len(), r.seed);
    s += &format!("{:>3} {:>8} {:>8} {:>7} {:>4} {:>9} {:>12} {:>7}  {}\n", "#", "dx mm", "dz mm", "yaw°", "ok", "lift mm", "jaws rad", "sim s", "failure");
    for t in &r.trials {
        s += &format!(
            "{:>3} {:>8.1} {:>8.1} {:>7.1} {:>4} {:>9.1} {:>5.2},{:>5.2} {:>7.1}  {}\n",
            t.index,
            t.offset[0] * 1e3,
            t.offset[1] * 1e3,
            t.offset[2].to_degrees(),
            if t.success { "yes" } else { "no" },
            t.lifted * 1e3,
            t.jaw_angles[0],
            t.jaw_angles[1],
            t.sim_time,
            t.failure.as_deref().unwrap_or("")
        );
    }
    let ok = r.trials.iter().filter(|t| t.success).count();
    s += &format!("success rate {ok}/{} = {:.0} % (target ≥ 90 %)\n", r.trials.len(), r.success_rate * 100.0);
    s
}
