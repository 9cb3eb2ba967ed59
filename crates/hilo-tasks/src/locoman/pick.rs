//! Single-gripper pick-and-place and carry (thesis chapter 8): pick a 100 g cube from the ground
//! with the right gripper and place it on a 10 cm box, or carry it 2 m in loco-manipulation
//! mode ([`PickGoal`]); success rate over randomised cube poses.
//!
//! Each trial builds a fresh [`LocomanSim`] on flat ground with a fixed box
//! ([`PickConfig::box_size`] at [`PickConfig::box_centre`]) and a cube lying on the ground at the
//! nominal position [`PickConfig::cube_xy`] plus a uniform offset of ±[`PickConfig::position_jitter`]
//! in x and y and a yaw of ±[`PickConfig::yaw_jitter`] (deterministic LCG, [`pick_and_place`]'s
//! seed). The robot settles, switches to single-gripper mode (right), and then runs a scripted
//! sequence whose targets are computed from the **true** object pose of the simulator (the
//! evaluation's "perception"; no camera, no estimator noise) and played through the commander as
//! offsets from the gripper's current target:
//! 1. jaw open (0.5 rad); gripper to a pre-grasp pose [`PickConfig::approach`] back along the jaw
//!    axis from the grasp pose;
//! 2. along the jaw axis onto the cube; jaw closed (target 0 rad, past contact: the grip force is
//!    the jaw servo's torque limit over its lever);
//! 3. lift by [`PickConfig::lift_clearance`], rise to [`PickConfig::carry_height`] while moving
//!    towards the box, over the place point; down until the
//!    cube's lowest corner is [`PickConfig::release_gap`] above the box top (measured in hand);
//! 4. jaw open; retract back along the jaw axis and up; hold.
//!
//! The carry ([`PickGoal::Carry`], [`PickConfig::carry`]; no box) shares steps 1–3 up to the
//! first lift, then switches back to stance with the jaw kept closed (the switcher folds the arm
//! up along the calf in joint space and puts the foot down where it lifted off, so the cube ends
//! ≈ 0.15 m above the ground beside the knee), switches to loco-manipulation (LocoMan's trot, the
//! grippers' orientation held relative to the heading) at [`PickConfig::carry_speed`] until the
//! torso has walked [`PickConfig::carry_distance`] along world x, and stops on four feet. The
//! cube must stay in the gripper at every 0.1 s check.
//!
//! Grasp geometry (see `hilo_model::robots::locoman`): the jaws point along −z of the gripper
//! frame; the fixed pad's face is the plane x = 0 through the grasp centre, the moving jaw swings
//! towards −x and opens 15.6 mm at the pad centre and 23 mm at the tips at 0.5 rad (a V: 8.4 mm
//! at the pad root). A 3–4 cm cube therefore cannot be taken *between* the pads; the cube here
//! is [`PickConfig::cube_side`] = 15 mm, the largest that the open jaws straddle cleanly with the
//! pad tips above the ground (the jaw then closes to ≈ 0.41 rad on it and the gripper stays within
//! ≈ 3 mm of its target). Larger cubes (18–30 mm, `PICK_SIDE` of the example) were also carried
//! to the box in the simulator, but not by this grasp: the pads land on the cube's top edge, the
//! gripper is pushed 5–21 mm off its target and the cube is pinched at an edge or wedged in the
//! jaws' V (the jaw stays at its 0.5 rad limit at 18 mm); box–box edge contacts are only
//! approximated by hilo-sim (corners, face centres, edge midpoints), so those runs are no evidence
//! for such grasps. The jaws are a hilo modelling choice (no CAD of the LocoMan gripper was read),
//! so the limit is the model's, not necessarily the hardware's. The mass stays the 100 g
//! (a density no real material has at 15 mm: this tests the grip force and the arm's load).
//!
//! Reach: the gripper cannot point straight down in single-gripper mode (at the ground the arm's
//! `joint_1` reaches its 1.74 rad limit at ≈ 1.4 rad of jaw depression, and at the carry and
//! release heights of 0.13–0.15 m already at 1.1 rad, with the thigh at its −0.686 rad limit), so
//! the grasp is a side grasp with the jaws pointing forward-down at [`PickConfig::jaw_pitch`] =
//! 0.9 rad below the horizontal, pad faces vertical and parallel to two cube faces (the jaw
//! direction's yaw is the cube's yaw modulo 90° nearest to [`PickConfig::jaw_yaw`]), held
//! through the whole task so the cube stays level. At that pitch the gripper tracks within 1 mm
//! over x 0.40–0.52 m, y −0.20…−0.15 m at 0.13–0.15 m height (y −0.10 m is out of reach), which
//! sets the layout: cube around (0.40, −0.17), box 0.2 × 0.2 × 0.1 m centred at (0.58, −0.17)
//! (its near edge 4–9 cm in front of the cube), place point (0.52, −0.17), 4 cm inside that edge.
//!
//! Success: at the end the cube's centre lies within the box's top face (inset by half the cube
//! side), its height is the box height + half the side within [`PickConfig::rest_tolerance`]
//! (flat on the top), it is at rest, and the robot stood throughout (torso above
//! [`PickConfig::min_torso_height`], tilt below [`PickConfig::max_torso_tilt`], world not
//! diverged).

use super::sim::{LocomanSim, LocomanSimConfig};
use hilo_control::locoman::commander::{Effector, Keyframe, PoseScript, WalkCommand};
use hilo_control::wbc::{Mode, Side};
use hilo_model::rpy::matrix_to_rpy;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::Model;
use hilo_sim::{ContactBody, ObjectId, ObjectSpec, SimError, Terrain};
use nalgebra::{Quaternion, UnitQuaternion};
use rayon::prelude::*;
use serde::Serialize;

/// Settings of the pick-and-place evaluation (module docs; lengths m, angles rad, times s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PickConfig {
    /// Cube side.
    pub cube_side: f64,
    /// Cube mass, kg.
    pub cube_mass: f64,
    /// Cube friction coefficient (pairs use the geometric mean with the other surface's).
    pub cube_friction: f64,
    /// Nominal cube centre (x, y), world.
    pub cube_xy: [f64; 2],
    /// Uniform position offset of the cube, ± in x and y.
    pub position_jitter: f64,
    /// Uniform yaw of the cube, ±.
    pub yaw_jitter: f64,
    /// Box full sides.
    pub box_size: [f64; 3],
    /// Box centre (x, y), world (it stands on the ground).
    pub box_centre: [f64; 2],
    /// Where the cube's centre is to be placed on the box (x, y), world.
    pub place_xy: [f64; 2],
    /// Jaw direction below the horizontal.
    pub jaw_pitch: f64,
    /// Preferred yaw of the jaw direction (the grasp uses the cube axis nearest to it).
    pub jaw_yaw: f64,
    /// Gap between the fixed pad's face and the cube before closing.
    pub pad_gap: f64,
    /// Height of the grasp centre above the ground when grasping.
    pub grasp_height: f64,
    /// Pre-grasp distance back along the jaw axis.
    pub approach: f64,
    /// First lift of the grasp centre, straight up from the grasp.
    pub lift_clearance: f64,
    /// Grasp-centre height while carrying.
    pub carry_height: f64,
    /// Height of the cube's lowest corner above the box top at release.
    pub release_gap: f64,
    /// Jaw angle open / closed target.
    pub jaw_open: f64,
    /// Jaw target when gripping (past contact).
    pub jaw_closed: f64,
    /// Time to reach the pre-grasp pose.
    pub t_reach: f64,
    /// Time of each short move (approach, lift, descend, retract).
    pub t_move: f64,
    /// Time of the first lift.
    pub t_lift: f64,
    /// Time over to the box.
    pub t_carry: f64,
    /// Wait for the jaw to close or open.
    pub t_jaw: f64,
    /// Hold at the end before judging.
    pub t_hold: f64,
    /// Height tolerance of "resting on the box top".
    pub rest_tolerance: f64,
    /// Lowest admissible torso height.
    pub min_torso_height: f64,
    /// Largest admissible torso tilt.
    pub max_torso_tilt: f64,
    /// What happens after the lift: place on the box, or carry in loco-manipulation.
    pub goal: PickGoal,
    /// Carry: distance the torso must walk with the cube held (truth, along world x), m.
    pub carry_distance: f64,
    /// Carry: commanded forward speed of the trot, m/s.
    pub carry_speed: f64,
    /// Carry: most time allowed to walk the distance, s.
    pub carry_timeout: f64,
    /// Carry: smallest jaw angle that counts as closed on the cube, rad (the jaw closes to its
    /// 0 rad target on nothing and stops at ≈ 0.41 rad on the 15 mm cube).
    pub held_jaw_angle: f64,
    /// Simulation settings.
    #[serde(skip)]
    pub sim: LocomanSimConfig,
}

impl Default for PickConfig {
    fn default() -> Self {
        PickConfig {
            cube_side: 0.015,
            cube_mass: 0.1,
            cube_friction: hilo_sim::DEFAULT_OBJECT_FRICTION,
            cube_xy: [0.40, -0.17],
            position_jitter: 0.03,
            yaw_jitter: 0.35,
            box_size: [0.2, 0.2, 0.1],
            box_centre: [0.58, -0.17],
            place_xy: [0.52, -0.17],
            jaw_pitch: 0.9,
            jaw_yaw: 0.0,
            pad_gap: 0.003,
            grasp_height: 0.02,
            approach: 0.05,
            lift_clearance: 0.04,
            carry_height: 0.15,
            release_gap: 0.004,
            jaw_open: 0.5,
            jaw_closed: 0.0,
            t_reach: 2.5,
            t_move: 1.5,
            t_lift: 1.0,
            t_carry: 2.5,
            t_jaw: 0.8,
            t_hold: 1.0,
            rest_tolerance: 0.002,
            min_torso_height: 0.18,
            max_torso_tilt: 0.4,
            goal: PickGoal::Place,
            carry_distance: 2.0,
            carry_speed: 0.3,
            carry_timeout: 20.0,
            held_jaw_angle: 0.2,
            sim: LocomanSimConfig::default(),
        }
    }
}

impl PickConfig {
    /// The carry task: the same pick, then 2 m of walking in loco-manipulation with the cube held
    /// (no box: it would stand in the robot's way).
    pub fn carry() -> Self {
        PickConfig { goal: PickGoal::Carry, ..PickConfig::default() }
    }
}

/// What a pick trial does with the cube once it is lifted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PickGoal {
    /// Carry it over the box and place it on the top (pick-and-place).
    Place,
    /// Fold the arm with the cube held, put the foot down, walk
    /// [`PickConfig::carry_distance`] in loco-manipulation mode, stop; success when the cube is
    /// still in the gripper all the way (overlapping the pads: its centre within the pads' y–z
    /// extent in the grasp frame grown by half a side; the jaw stopped on it at ≥
    /// [`PickConfig::held_jaw_angle`]) and the robot stood
    /// throughout.
    Carry,
}

/// Outcome of one trial.
#[derive(Debug, Clone, Serialize)]
pub struct PickTrial {
    /// Trial index.
    pub index: usize,
    /// Initial cube centre, world, m.
    pub cube_start: [f64; 3],
    /// Initial cube yaw, rad.
    pub cube_start_yaw: f64,
    /// Success (module docs).
    pub success: bool,
    /// Why not (None on success).
    pub failure: Option<String>,
    /// Cube centre at the end, world, m.
    pub cube_final: [f64; 3],
    /// Cube yaw at the end, rad (modulo 90°, in [−45°, 45°)).
    pub cube_final_yaw: f64,
    /// Cube's lowest-corner height after the first lift (0 if the trial ended before), m.
    pub lift_height: f64,
    /// Horizontal distance of the final cube centre from the place point, m.
    pub place_error: f64,
    /// Carry: distance the torso walked along world x with the cube held (truth), m.
    pub walked: f64,
    /// Carry: displacement of the cube in the gripper frame from just after the lift to the
    /// end (or to the failure), m.
    pub hold_shift: f64,
    /// Jaw angle with the cube gripped (before the lift), rad (0 if the trial ended before).
    pub grip_jaw_angle: f64,
    /// Gripper displacement from its target with the cube gripped, m: near zero when the pads
    /// straddle the cube, large when the pads land on the cube's edges and wedge it.
    pub grip_push: f64,
    /// Largest gripper tracking error (truth vs target) during the task, m.
    pub max_tracking_error: f64,
    /// Ticks with the robot touching the box.
    pub robot_box_ticks: usize,
    /// Robot collision geometries that touched the box (model names).
    pub box_touched_by: Vec<String>,
    /// Simulated time of the trial (settle, switch and task), s.
    pub sim_time: f64,
    /// Wall-clock time of the trial, s.
    pub wall_time: f64,
    /// The end of every phase of the task.
    pub phases: Vec<PhaseLog>,
}

/// State at the end of one phase of a trial.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseLog {
    /// Phase name.
    pub name: &'static str,
    /// Simulated time, s.
    pub time: f64,
    /// Gripper target, world, m.
    pub target: [f64; 3],
    /// Gripper true position, world, m.
    pub gripper: [f64; 3],
    /// Cube centre, world, m.
    pub cube: [f64; 3],
    /// Largest gripper tracking error during the phase, m.
    pub max_error: f64,
    /// Arm joints (m1, m2, m3) and jaw, rad.
    pub arm: [f64; 4],
    /// FR leg joints, rad.
    pub leg: [f64; 3],
    /// Ticks of the phase with the robot touching the box.
    pub box_ticks: usize,
}

/// The evaluation's result.
#[derive(Debug, Clone, Serialize)]
pub struct PickReport {
    /// Settings.
    pub config: PickConfig,
    /// Seed of the pose sampler.
    pub seed: u64,
    /// Trials.
    pub trials: Vec<PickTrial>,
    /// Successes.
    pub successes: usize,
    /// Successes / trials.
    pub success_rate: f64,
    /// What the evaluation takes as perception.
    pub perception: &'static str,
}


/// The cube poses (x, y, yaw) of `trials` trials from `seed`.
pub fn sample_poses(cfg: &PickConfig, trials: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = super::workspace::Lcg(seed ^ 0x9e37_79b9_7f4a_7c15);
    rng.unit();
    (0..trials).map(|_| [cfg.cube_xy[0] + cfg.position_jitter * rng.sym(), cfg.cube_xy[1] + cfg.position_jitter * rng.sym(), cfg.yaw_jitter * rng.sym()]).collect()
}

/// Runs `trials` pick-and-place trials with the default [`PickConfig`] (module docs).
pub fn pick_and_place(model: &Model, trials: usize, seed: u64) -> Result<PickReport, SimError> {
    pick_and_place_with(model, &PickConfig::default(), trials, seed)
}

/// [`pick_and_place`] with settings `cfg`; trials run in parallel (each is deterministic).
pub fn pick_and_place_with(model: &Model, cfg: &PickConfig, trials: usize, seed: u64) -> Result<PickReport, SimError> {
    let poses = sample_poses(cfg, trials, seed);
    let results: Result<Vec<PickTrial>, SimError> = poses.par_iter().enumerate().map(|(i, p)| run_trial(model, cfg, i, *p)).collect();
    let trials = results?;
    let successes = trials.iter().filter(|t| t.success).count();
    let success_rate = successes as f64 / trials.len().max(1) as f64;
    Ok(PickReport { config: *cfg, seed, trials, successes, success_rate, perception: "true object pose from the simulator (no camera, no noise)" })
}

/// Trial `index` of the `seed` series alone (the same pose as in [`pick_and_place_with`]).
pub fn pick_trial(model: &Model, cfg: &PickConfig, seed: u64, index: usize) -> Result<PickTrial, SimError> {
    let p = sample_poses(cfg, index + 1, seed)[index];
    run_trial(model, cfg, index, p)
}

/// Rotation (columns x, y, z of the gripper frame) with the jaws (−z) pointing at yaw `psi`,
/// `pitch` below the horizontal, and the pad normal x horizontal, to the left of the jaw direction.
pub fn grasp_rotation(psi: f64, pitch: f64) -> Mat3 {
    let j = Vec3::new(pitch.cos() * psi.cos(), pitch.cos() * psi.sin(), -pitch.sin());
    let z = -j;
    let x = Vec3::new(-psi.sin(), psi.cos(), 0.0);
    Mat3::from_columns(&[x, z.cross(&x), z])
}

/// Yaw of the object rotation `r` modulo 90°, the one nearest to `near`.
pub fn yaw_mod_quarter(r: &Mat3, near: f64) -> f64 {
    let q = std::f64::consts::FRAC_PI_2;
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    near + (yaw - near - q * ((yaw - near) / q).round())
}

/// Grasp-centre position for a cube of side `side` with centre `c`, grasped with rotation `r`
/// (from [`grasp_rotation`]): the cube's near face `gap` from the fixed pad's face (x = 0), the
/// cube centred on the pad width (y = 0), the grasp centre at height `height`.
pub fn grasp_position(c: &Vec3, r: &Mat3, side: f64, gap: f64, height: f64) -> Vec3 {
    let (x, z) = (r.column(0).into_owned(), r.column(2).into_owned());
    c + x * (0.5 * side + gap) + z * ((height - c.z) / z.z)
}

/// Rotation matrix of a (w, x, y, z) quaternion (an object's orientation).
pub(super) fn quat_rot(q: [f64; 4]) -> Mat3 {
    *UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])).to_rotation_matrix().matrix()
}

fn lowest_corner(c: &Vec3, r: &Mat3, side: f64) -> f64 {
    let mut m = f64::INFINITY;
    for k in 0..8 {
        let s = |b: usize| if k & b != 0 { 0.5 * side } else { -0.5 * side };
        m = m.min((c + r * Vec3::new(s(1), s(2), s(4))).z);
    }
    m
}

/// A trial in progress.
struct Trial<'a> {
    cfg: &'a PickConfig,
    sim: LocomanSim,
    cube: ObjectId,
    box_id: Option<ObjectId>,
    gripper_frame: usize,
    torso_frame: usize,
    max_err: f64,
    box_ticks: usize,
    box_touched_by: Vec<usize>,
    track: bool,
    phase_err: f64,
    phases: Vec<PhaseLog>,
}

const GRIPPER: Effector = Effector::Gripper(Side::Right);

impl Trial<'_> {
    /// Ticks for `seconds`; Err(reason) when the world diverges or the robot falls.
    fn run(&mut self, seconds: f64) -> Result<(), String> {
        let n = (seconds / self.cfg.sim.control.control_dt).round() as usize;
        for _ in 0..n {
            self.sim.tick().map_err(|e| format!("simulation failed: {e}"))?;
            let tp = self.sim.frame_poses(self.torso_frame).truth;
            let tilt = tp.1[(2, 2)].clamp(-1.0, 1.0).acos();
            if tp.0.z < self.cfg.min_torso_height || tilt > self.cfg.max_torso_tilt {
                return Err(format!("robot fell (torso height {:.3} m, tilt {:.2} rad)", tp.0.z, tilt));
            }
            if self.track {
                let d = self.sim.commander.target(GRIPPER, self.sim.time());
                let p = self.sim.frame_poses(self.gripper_frame).truth;
                self.max_err = self.max_err.max((d.pos - p.0).norm());
                self.phase_err = self.phase_err.max((d.pos - p.0).norm());
            }
            let Some(b) = self.box_id else { continue };
            let mut touched = false;
            for c in self.sim.world.object_contacts().iter().filter(|c| c.involves(b) && c.impulse.z.abs() + c.impulse.x.abs() + c.impulse.y.abs() > 0.0) {
                for side in [c.a, c.b] {
                    if let ContactBody::Robot { collision, .. } = side {
                        touched = true;
                        if !self.box_touched_by.contains(&collision) {
                            self.box_touched_by.push(collision);
                        }
                    }
                }
            }
            self.box_ticks += usize::from(touched);
        }
        Ok(())
    }

    /// Moves the gripper through absolute `(time, position, rotation)` waypoints (times from now),
    /// then ticks until the last one is reached.
    fn gripper_to(&mut self, waypoints: &[(f64, Vec3, Mat3)]) -> Result<(), String> {
        let t0 = self.sim.time();
        let now = self.sim.commander.target(GRIPPER, t0);
        let mut keyframes = vec![Keyframe { t: 0.0, pos: [0.0; 3], rpy: [0.0; 3] }];
        for (t, p, r) in waypoints {
            let dp = p - now.pos;
            let rpy = matrix_to_rpy(&(r * now.rot.transpose()));
            keyframes.push(Keyframe { t: *t, pos: [dp.x, dp.y, dp.z], rpy: [rpy.x, rpy.y, rpy.z] });
        }
        let dur = keyframes.last().map_or(0.0, |k| k.t);
        self.sim.commander.play(GRIPPER, PoseScript { keyframes }, t0);
        self.run(dur)
    }

    fn log(&mut self, name: &'static str) {
        let (t, _) = self.target();
        let g = self.sim.frame_poses(self.gripper_frame).truth.0;
        let q = self.sim.world.q();
        let a = 7 + hilo_model::robots::locoman::ARM_JOINTS;
        let jaw = q[7 + hilo_model::robots::locoman::JAW_JOINTS];
        self.phases.push(PhaseLog { name, time: self.sim.time(), target: t.into(), gripper: g.into(), cube: self.cube_pose().0.into(), max_error: self.phase_err, arm: [q[a], q[a + 1], q[a + 2], jaw], leg: [q[7], q[8], q[9]], box_ticks: self.box_ticks - self.phases.iter().map(|p| p.box_ticks).sum::<usize>() });
        self.phase_err = 0.0;
    }

    fn cube_pose(&self) -> (Vec3, Mat3) {
        let s = self.sim.world.object(self.cube);
        (s.position, quat_rot(s.quaternion))
    }

    fn target(&self) -> (Vec3, Mat3) {
        let d = self.sim.commander.target(GRIPPER, self.sim.time());
        (d.pos, d.rot)
    }
}

fn run_trial(model: &Model, cfg: &PickConfig, index: usize, pose: [f64; 3]) -> Result<PickTrial, SimError> {
    let wall = std::time::Instant::now();
    let s = cfg.cube_side;
    let mut sim = LocomanSim::new(model, Terrain::Flat { height: 0.0 }, cfg.sim)?;
    let b = cfg.box_size;
    let box_id = match cfg.goal {
        PickGoal::Place => Some(sim.world.add_object(ObjectSpec::fixed_box(Vec3::new(b[0], b[1], b[2])).named("box").at(Vec3::new(cfg.box_centre[0], cfg.box_centre[1], 0.5 * b[2])))?),
        PickGoal::Carry => None,
    };
    let cube_start = Vec3::new(pose[0], pose[1], 0.5 * s);
    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, pose[2]);
    let cube = sim.world.add_object(ObjectSpec::cube(s, cfg.cube_mass).with_friction(cfg.cube_friction).with_quaternion([q.w, q.i, q.j, q.k]).at(cube_start))?;
    let frames = sim.controller.layout().frames;
    let mut tr = Trial { cfg, sim, cube, box_id, gripper_frame: frames.grippers[0], torso_frame: frames.torso, max_err: 0.0, box_ticks: 0, box_touched_by: Vec::new(), track: false, phase_err: 0.0, phases: Vec::new() };
    let mut lift_height = 0.0;
    let (mut grip_jaw_angle, mut grip_push) = (0.0, 0.0);
    let (mut walked, mut hold_shift) = (0.0, 0.0);
    let outcome = (|| -> Result<(), String> {
        tr.run(0.5)?;
        tr.sim.commander.switch_to(Mode::SingleGripper { side: Side::Right }).map_err(|e| format!("switch: {e}"))?;
        tr.sim.settle_switch(10.0).map_err(|e| format!("simulation failed: {e}"))?;
        tr.run(0.5)?;
        tr.log("switch");
        let (c0, _) = tr.cube_pose();
        if (c0 - cube_start).norm() > 0.005 {
            return Err(format!("cube disturbed before the grasp ({:.1} mm)", (c0 - cube_start).norm() * 1e3));
        }
        tr.track = true;
        // 1. open, reach the pre-grasp pose
        tr.sim.controller.set_jaw(0, cfg.jaw_open);
        let (c, rc) = tr.cube_pose();
        let psi = yaw_mod_quarter(&rc, cfg.jaw_yaw);
        let rg = grasp_rotation(psi, cfg.jaw_pitch);
        let g = grasp_position(&c, &rg, s, cfg.pad_gap, cfg.grasp_height);
        let back = rg.column(2).into_owned() * cfg.approach;
        let (p0, _) = tr.target();
        let mid = p0 + (g + back - p0) * 0.5 + Vec3::new(0.0, 0.0, 0.03);
        tr.gripper_to(&[(0.5 * cfg.t_reach, mid, rg), (cfg.t_reach, g + back, rg)])?;
        tr.log("pre-grasp");
        // 2. onto the cube, close
        tr.gripper_to(&[(cfg.t_move, g, rg)])?;
        tr.run(0.2)?;
        tr.sim.controller.set_jaw(0, cfg.jaw_closed);
        tr.run(cfg.t_jaw)?;
        tr.log("grasp");
        grip_jaw_angle = tr.sim.world.q()[7 + hilo_model::robots::locoman::JAW_JOINTS];
        grip_push = (tr.sim.frame_poses(tr.gripper_frame).truth.0 - tr.target().0).norm();
        // 3. lift clear of the ground, straight up
        let up = Vec3::new(g.x, g.y, cfg.grasp_height + cfg.lift_clearance);
        tr.gripper_to(&[(cfg.t_lift, up, rg)])?;
        tr.run(0.3)?;
        tr.log("lift");
        let (c, rc) = tr.cube_pose();
        lift_height = lowest_corner(&c, &rc, s);
        if lift_height < 0.5 * cfg.lift_clearance {
            return Err(format!("grasp failed: cube not lifted (lowest corner {:.1} mm)", lift_height * 1e3));
        }
        let in_hand = |tr: &mut Trial, c: &Vec3| {
            let g = tr.sim.frame_poses(tr.gripper_frame).truth;
            g.1.transpose() * (c - g.0)
        };
        let held = in_hand(&mut tr, &c);
        if cfg.goal == PickGoal::Carry {
            return carry(&mut tr, &held, &mut walked, &mut hold_shift);
        }
        // rising towards the place point (most of the sideways move first: the gripper reaches
        // the carry height only at y ≲ −0.15 m), then over it (the cube's centre above it)
        let (gp, _) = tr.target();
        let over = Vec3::new(gp.x + cfg.place_xy[0] - c.x, gp.y + cfg.place_xy[1] - c.y, cfg.carry_height);
        let rise = Vec3::new(gp.x + 0.3 * (over.x - gp.x), gp.y + 0.8 * (over.y - gp.y), cfg.carry_height);
        tr.gripper_to(&[(0.5 * cfg.t_carry, rise, rg), (cfg.t_carry, over, rg)])?;
        tr.run(0.3)?;
        tr.log("carry");
        let (c, rc) = tr.cube_pose();
        let (gp, _) = tr.target();
        let slip = (in_hand(&mut tr, &c) - held).norm();
        if slip > 0.01 {
            return Err(format!("cube slipped or dropped while carrying ({:.1} mm in the gripper frame)", slip * 1e3));
        }
        let down = gp + Vec3::new(cfg.place_xy[0] - c.x, cfg.place_xy[1] - c.y, cfg.box_size[2] + cfg.release_gap - lowest_corner(&c, &rc, s));
        tr.gripper_to(&[(cfg.t_move, down, rg)])?;
        tr.run(0.3)?;
        tr.log("descend");
        // 4. release, retract, hold
        tr.sim.controller.set_jaw(0, cfg.jaw_open);
        tr.run(cfg.t_jaw)?;
        tr.log("release");
        let (gp, _) = tr.target();
        tr.gripper_to(&[(cfg.t_move, gp + rg.column(2).into_owned() * cfg.approach + Vec3::new(0.0, 0.0, 0.04), rg)])?;
        tr.track = false;
        tr.run(cfg.t_hold)?;
        tr.log("retract");
        Ok(())
    })();
    let st = *tr.sim.world.object(cube);
    let rc = quat_rot(st.quaternion);
    let cube_final_yaw = yaw_mod_quarter(&rc, 0.0);
    let place_error = ((st.position.x - cfg.place_xy[0]).powi(2) + (st.position.y - cfg.place_xy[1]).powi(2)).sqrt();
    let failure = match outcome {
        Err(e) => {
            tr.log("abort");
            Some(e)
        }
        Ok(()) if cfg.goal == PickGoal::Carry => None,
        Ok(()) => {
            let p = st.position;
            let inside = (p.x - cfg.box_centre[0]).abs() <= 0.5 * (b[0] - s) && (p.y - cfg.box_centre[1]).abs() <= 0.5 * (b[1] - s);
            let flat = (p.z - (b[2] + 0.5 * s)).abs() <= cfg.rest_tolerance;
            let still = st.linear_velocity.norm() < 0.02;
            if !inside && p.z < 0.5 * b[2] {
                Some(format!("cube missed the box (on the ground at {:.3}, {:.3})", p.x, p.y))
            } else if !inside {
                Some("cube not within the box top".into())
            } else if !flat {
                Some(format!("cube not resting flat on the box (centre height {:.1} mm)", p.z * 1e3))
            } else if !still {
                Some(format!("cube still moving ({:.3} m/s)", st.linear_velocity.norm()))
            } else {
                None
            }
        }
    };
    Ok(PickTrial {
        index,
        cube_start: cube_start.into(),
        cube_start_yaw: pose[2],
        success: failure.is_none(),
        failure,
        cube_final: st.position.into(),
        cube_final_yaw,
        lift_height,
        grip_jaw_angle,
        grip_push,
        place_error,
        walked,
        hold_shift,
        max_tracking_error: tr.max_err,
        robot_box_ticks: tr.box_ticks,
        box_touched_by: tr.box_touched_by.iter().map(|&c| model.collisions[c].name.clone()).collect(),
        sim_time: tr.sim.time(),
        wall_time: wall.elapsed().as_secs_f64(),
        phases: tr.phases,
    })
}

/// The carry after the lift (module docs of [`PickGoal::Carry`]): `held` is the cube's
/// position in the gripper frame after the lift; `walked` and `shift` are filled as it goes.
fn carry(tr: &mut Trial, held: &Vec3, walked: &mut f64, shift: &mut f64) -> Result<(), String> {
    let cfg = tr.cfg;
    let shift_now = |tr: &mut Trial| {
        let g = tr.sim.frame_poses(tr.gripper_frame).truth;
        (g.1.transpose() * (tr.cube_pose().0 - g.0) - held).norm()
    };
    let check = |tr: &mut Trial, shift: &mut f64, when: &str| {
        *shift = shift_now(tr);
        let g = tr.sim.frame_poses(tr.gripper_frame).truth;
        let local = g.1.transpose() * (tr.cube_pose().0 - g.0);
        let jaw = tr.sim.world.q()[7 + hilo_model::robots::locoman::JAW_JOINTS];
        let pad = hilo_model::robots::locoman::PAD_SIZE;
        // the cube overlaps the pads (its centre within the pads' extent grown by half a side)
        let reach = |w: f64| 0.5 * (w + cfg.cube_side);
        if local.y.abs() > reach(pad.y) || local.z.abs() > reach(pad.z) || jaw < cfg.held_jaw_angle {
            Err(format!("cube dropped {when} (centre at y {:.1}, z {:.1} mm in the grasp frame, jaw {jaw:.2} rad)", local.y * 1e3, local.z * 1e3))
        } else {
            Ok(())
        }
    };
    tr.track = false;
    // fold the arm with the jaw closed, foot back down, torso home
    tr.sim.commander.switch_to(Mode::Stance).map_err(|e| format!("switch: {e}"))?;
    while tr.sim.commander.switching() {
        tr.run(0.1)?;
    }
    tr.run(0.3)?;
    tr.log("fold");
    check(tr, shift, "while folding the arm")?;
    tr.sim.commander.switch_to(Mode::LocoManipulation).map_err(|e| format!("switch: {e}"))?;
    tr.sim.commander.set_walk(WalkCommand { velocity: [cfg.carry_speed, 0.0, 0.0], ..WalkCommand::default() });
    let x0 = tr.sim.world.q()[0];
    let t0 = tr.sim.time();
    while *walked < cfg.carry_distance {
        if tr.sim.time() - t0 > cfg.carry_timeout {
            return Err(format!("walked only {:.2} m of {:.2} m in {:.0} s", *walked, cfg.carry_distance, cfg.carry_timeout));
        }
        tr.run(0.1)?;
        *walked = tr.sim.world.q()[0] - x0;
        check(tr, shift, "while walking")?;
    }
    tr.log("walk");
    tr.sim.commander.switch_to(Mode::Stance).map_err(|e| format!("switch: {e}"))?;
    let t1 = tr.sim.time();
    while tr.sim.commander.switching() || tr.sim.mode() != Mode::Stance {
        if tr.sim.time() - t1 > 5.0 {
            return Err("the trot did not stop within 5 s".into());
        }
        tr.run(0.1)?;
    }
    tr.run(cfg.t_hold)?;
    *walked = tr.sim.world.q()[0] - x0;
    tr.log("stop");
    check(tr, shift, "when stopping")
}

/// The report as a table.
pub fn pick_text(r: &PickReport) -> String {
    let carry = r.config.goal == PickGoal::Carry;
    let what = if carry { format!("carried {:.1} m in loco-manipulation", r.config.carry_distance) } else { format!("onto a {:.0} cm box", r.config.box_size[2] * 1e2) };
    let mut s = format!("{}, right gripper: {} g cube of {:.0} mm from the ground {what}; {} trials, seed {}\n", if carry { "Carry" } else { "Pick-and-place" }, r.config.cube_mass * 1e3, r.config.cube_side * 1e3, r.trials.len(), r.seed);
    s += &format!("{:>3} {:>22} {:>6} {:>4} {:>24} {:>6} {:>7} {:>6} {:>7} {:>8} {:>8} {:>6} {:>6} {:>6}  {}\n", "#", "cube start x,y (m)", "yaw°", "ok", "cube final x,y,z (m)", "yaw°", "lift mm", "jaw", "push mm", if carry { "walked m" } else { "place mm" }, "track mm", "box", "sim s", "wall s", "failure");
    for t in &r.trials {
        s += &format!(
            "{:>3} {:>10.3},{:>10.3} {:>6.1} {:>4} {:>7.3},{:>7.3},{:>8.4} {:>6.1} {:>7.1} {:>6.2} {:>7.1} {:>8.1} {:>8.1} {:>6} {:>6.1} {:>6.1}  {}\n",
            t.index,
            t.cube_start[0],
            t.cube_start[1],
            t.cube_start_yaw.to_degrees(),
            if t.success { "yes" } else { "no" },
            t.cube_final[0],
            t.cube_final[1],
            t.cube_final[2],
            t.cube_final_yaw.to_degrees(),
            t.lift_height * 1e3,
            t.grip_jaw_angle,
            t.grip_push * 1e3,
            if carry { t.walked } else { t.place_error * 1e3 },
            t.max_tracking_error * 1e3,
            t.robot_box_ticks,
            t.sim_time,
            t.wall_time,
            t.failure.as_deref().unwrap_or("")
        );
        if !t.box_touched_by.is_empty() {
            s += &format!("      (robot touched the box with {})\n", t.box_touched_by.join(", "));
        }
    }
    s += &format!("success rate {}/{} = {:.0} % (target ≥ 90 %)\n", r.successes, r.trials.len(), r.success_rate * 100.0);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grasp_geometry_puts_the_cube_between_the_pads() {
        let (s, gap, h) = (0.012, 0.003, 0.02);
        let c = Vec3::new(0.4, -0.15, 0.006);
        for &psi in &[-0.3, 0.0, 0.4] {
            let r = grasp_rotation(psi, 1.1);
            assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12);
            // jaws forward-down, pad normal horizontal
            assert!(r[(2, 2)] > 0.0 && r[(2, 0)].abs() < 1e-12);
            let g = grasp_position(&c, &r, s, gap, h);
            assert!((g.z - h).abs() < 1e-12);
            let local = r.transpose() * (c - g);
            assert!((local.x + 0.5 * s + gap).abs() < 1e-12 && local.y.abs() < 1e-12);
        }
    }

    #[test]
    fn yaw_is_taken_modulo_a_quarter_turn_and_poses_are_deterministic() {
        let r = *UnitQuaternion::from_euler_angles(0.0, 0.0, 1.9).to_rotation_matrix().matrix();
        assert!((yaw_mod_quarter(&r, 0.0) - (1.9 - std::f64::consts::FRAC_PI_2)).abs() < 1e-12);
        let cfg = PickConfig::default();
        let (a, b) = (sample_poses(&cfg, 20, 3), sample_poses(&cfg, 20, 3));
        assert_eq!(a, b);
        assert!(a.iter().all(|p| (p[0] - cfg.cube_xy[0]).abs() <= cfg.position_jitter && p[2].abs() <= cfg.yaw_jitter));
        assert_ne!(a, sample_poses(&cfg, 20, 4));
    }
}
