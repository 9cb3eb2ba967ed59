//! The robot commander (thesis §8.3.3): a finite state machine over the operation modes that turns
//! user targets into the WBC's desired state, with *mode switchers* between modes.
//!
//! Every effector (torso, two grippers, four feet) has a target that follows a [`PoseScript`]
//! relative to the pose it had when the script started; a new script starts from the current
//! target, so targets never jump. User commands are scripts ([`Commander::play`]); switchers are
//! sequences of [`Phase`]s queued by [`Commander::switch_to`], each a mode plus scripts for some
//! effectors and joint-space moves of the arms, run one after another.
//!
//! Switchers (the reference replays recorded trajectories; these are designed here):
//! - **stance → single-gripper / single-foot** (thesis: "commanded to zero velocity until all feet
//!   are on the ground, and then moves the torso to the rear opposite the end effector"): the torso
//!   shifts back and to the opposite side so the centre of mass sits inside the other three feet's
//!   triangle, then the manipulating foot lifts while (for a gripper) the arm unfolds in joint
//!   space, then the mode starts with targets at the reached poses.
//! - **single-gripper / single-foot → stance**: the arm folds while the foot goes back down to
//!   where it lifted off, then the torso returns.
//! - **stance ↔ locomotion / loco-manipulation**: walking starts at once (LocoMan's trot);
//!   leaving it commands zero velocity and waits until the trot has all four feet down.
//!
//! - **stance ↔ bimanual** ([`BimanualSwitcher`]): feet squared under the torso, the torso
//!   crouches back and down on four feet until the rear knees touch, then the legs move in joint
//!   space (the calves lie flat at knee and foot, which the WBC's point contacts cannot model
//!   without over-constraining each rear leg): back to a kneeling pose with the centre of mass
//!   over the rear calves, the front legs fold, the rear legs pitch the trunk upright with the hips
//!   ahead of the knees, the front legs and arms reach forward, and bimanual manipulation runs the
//!   WBC on the front legs and arms with the rear legs held. Sitting down replays it backwards to
//!   where it began. Both are planned when they start ([`Expansion`]).

use super::layout::LocomanLayout;
use crate::gait::{GaitConvention, GaitGenerator, GaitParams};
use crate::params;
use crate::swing::SwingTrajectory;
use crate::wbc::{DesiredState, Mode, PoseTarget, Side};
use hilo_model::rpy::rpy_to_matrix;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::{forward_kinematics, Data, Model};
use std::collections::VecDeque;

pub use crate::locoman::script::{Keyframe, PoseScript};

/// An effector whose target a script can drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effector {
    /// The torso (base frame).
    Torso,
    /// A gripper centre.
    Gripper(Side),
    /// A foot, 0..4 (FR, FL, RR, RL).
    Foot(usize),
}

/// One step of a mode switcher.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Mode during the phase.
    pub mode: Mode,
    /// Duration, s.
    pub duration: f64,
    /// Scripts started at the phase's beginning.
    pub scripts: Vec<(Effector, PoseScript)>,
    /// Joint-space arm moves (side, m1–m3 target), interpolated over the phase (smoothstep).
    pub arms: Vec<(usize, [f64; 3])>,
    /// Contacts during the phase (four feet, rear knees).
    pub contacts: [bool; 6],
    /// The torso target at the phase's start becomes the pose an empty torso script returns to
    /// (taken when the phase begins, not when it is queued: a switcher queued while walking
    /// starts from where the walk stopped).
    pub capture_home: bool,
    /// Joint-space moves of the legs (FR, FL, RR, RL), smoothstep over the phase; a held leg
    /// stays held at its last target until a phase hands it back with [`LegMove::Wbc`].
    pub legs: [LegMove; 4],
    /// Remember every leg's joint angles at the phase's start, the targets of [`LegMove::Back`].
    pub capture_legs: bool,
    /// A placeholder that, when it begins, is replaced by the phases of this switcher, planned
    /// from the state at that moment (feet where they stand, the torso's heading).
    pub expand: Option<Expansion>,
}

/// Contacts on the four feet.
const FEET: [bool; 6] = [true, true, true, true, false, false];
/// Contacts on the four feet and both rear knees (kneeling).
const KNEELING: [bool; 6] = [true; 6];
/// Contacts on the rear calves alone (rear feet and knees: sitting upright).
const REAR_CALVES: [bool; 6] = [false, false, true, true, true, true];

impl Phase {
    /// A phase of `mode` over `duration` s with `contacts`, no scripts, no joint-space moves,
    /// every leg on the WBC (fill the rest with struct update syntax).
    pub fn new(mode: Mode, duration: f64, contacts: [bool; 6]) -> Self {
        Phase { mode, duration, scripts: vec![], arms: vec![], contacts, capture_home: false, legs: WBC_LEGS, capture_legs: false, expand: None }
    }
}

/// Switchers planned when they begin rather than when they are queued.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expansion {
    /// Square the feet, then stand up to bimanual.
    StandUp,
    /// Sit down from bimanual.
    SitDown,
}

/// What a switcher phase does with one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegMove {
    /// The WBC drives it (the default).
    Wbc,
    /// Held by the joint PD where it is at the phase's start (or at its held target).
    Keep,
    /// Moved in joint space to these angles (hip, thigh, knee), rad.
    To([f64; 3]),
    /// Moved in joint space back to its angles when a phase with `capture_legs` began.
    Back,
}

/// Every leg on the WBC.
pub const WBC_LEGS: [LegMove; 4] = [LegMove::Wbc; 4];

/// Numbers of the switchers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwitcherConfig {
    /// Torso shift before lifting a front foot: back (m, > 0 moves −x) and sideways away from the
    /// lifted foot (m).
    pub torso_shift: [f64; 2],
    /// Torso height change during one-leg manipulation, m.
    pub torso_drop: f64,
    /// Time of each switcher phase, s.
    pub phase_time: f64,
    /// Foot lift for manipulation (up, forward), m.
    pub foot_lift: [f64; 2],
    /// Arm joint targets (m1, m2, m3) of the unfolded arm, right side; the left mirrors m2/m3.
    pub arm_ready: [f64; 3],
    /// The stand-up and sit-down switchers of bimanual manipulation.
    pub bimanual: BimanualSwitcher,
}

/// Numbers of the bimanual switchers (hilo's design, `--example locoman_sit`; docs/locoman.md):
/// kneel on the rear calves under the WBC, then move the legs in joint space with the calves
/// flat on the ground, the centre of mass inside the rear feet–knees support throughout. Leg
/// angles (hip, thigh, knee), rad, right side (the left mirrors the hip).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BimanualSwitcher {
    /// Torso move (back, down), m, on four feet: the rear knees come down to the ground.
    pub crouch: [f64; 2],
    /// Further torso drop, m, until the knees touch.
    pub knee_drop: f64,
    /// Kneeling pose of the front legs after sitting back (joint space, every foot and both
    /// knees on the ground, the centre of mass over the rear calves; measured from a WBC-driven
    /// sit-back of 0.2 m from a fresh stance, `--example locoman_sit`).
    pub front_kneel: [f64; 3],
    /// Kneeling pose of the rear legs after sitting back (calves flat, hips 3–4 cm behind the
    /// knees).
    pub rear_kneel: [f64; 3],
    /// Front legs folded under the trunk.
    pub front_tuck: [f64; 3],
    /// Rear legs halfway: trunk pitched up ≈ 0.8 rad, hips where they were.
    pub rear_mid: [f64; 3],
    /// Rear legs sitting upright: trunk vertical, hips 0.1 m ahead of the knees (calves flat).
    pub rear_up: [f64; 3],
    /// Front legs reaching forward for manipulation.
    pub front_ready: [f64; 3],
    /// Arm joints (m1, m2, m3) when sitting, right side.
    pub arm_ready: [f64; 3],
    /// Phase times: crouch, knee drop, sit back (joint space), tuck, rear halfway, rear upright,
    /// ready; s.
    pub times: [f64; 7],
}

impl Default for BimanualSwitcher {
    fn default() -> Self {
        BimanualSwitcher {
            crouch: [0.1, 0.06],
            knee_drop: 0.03,
            front_kneel: [0.0, -0.31, -1.31],
            rear_kneel: [0.02, -0.41, -1.14],
            front_tuck: [0.0, 1.5, -2.6],
            rear_mid: [0.0, 0.58, -1.35],
            rear_up: [0.0, 2.06, -2.06],
            front_ready: [0.0, 0.8, -1.6],
            arm_ready: [0.0, 0.0, 0.0],
            times: [2.0, 1.0, 2.5, 1.5, 3.0, 3.0, 1.5],
        }
    }
}

/// Joint-space moves of a right/left leg pair to `q` (right side; the left mirrors the hip).
fn pair(q: [f64; 3]) -> [LegMove; 2] {
    [LegMove::To(q), LegMove::To([-q[0], q[1], q[2]])]
}

impl Default for SwitcherConfig {
    fn default() -> Self {
        SwitcherConfig { torso_shift: [0.05, 0.05], torso_drop: 0.0, phase_time: 1.0, foot_lift: [0.10, 0.14], arm_ready: [0.0, 0.0, 0.0], bimanual: BimanualSwitcher::default() }
    }
}

#[derive(Debug, Clone)]
struct Track {
    p0: Vec3,
    r0: Mat3,
    script: PoseScript,
    t0: f64,
}

impl Track {
    fn at(p: Vec3, r: Mat3, t: f64) -> Self {
        Track { p0: p, r0: r, script: PoseScript::default(), t0: t }
    }
    fn sample(&self, t: f64) -> PoseTarget {
        self.script.sample(t - self.t0, &self.p0, &self.r0)
    }
    fn start(&mut self, script: PoseScript, t: f64) {
        let now = self.sample(t);
        *self = Track { p0: now.pos, r0: now.rot, script, t0: t };
    }
}

/// The user command of the locomotion modes: planar velocity and yaw rate in the torso's
/// heading frame, and the torso's height, roll and pitch.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WalkCommand {
    /// Forward, lateral velocity (heading frame, m/s) and yaw rate (rad/s).
    pub velocity: [f64; 3],
    /// Torso height above the ground, m (`None`: as when locomotion started).
    pub height: Option<f64>,
    /// Torso roll and pitch, rad.
    pub roll_pitch: [f64; 2],
}

impl Default for WalkCommand {
    fn default() -> Self {
        WalkCommand { velocity: [0.0; 3], height: None, roll_pitch: [0.0; 2] }
    }
}

/// State of the locomotion modes: the trot's clock, the torso's integrated heading and
/// position, the swing curves.
#[derive(Debug, Clone)]
struct Walking {
    gait: GaitGenerator,
    pos: Vec3,
    yaw: f64,
    height: f64,
    ground: f64,
    contacts: [bool; 4],
    swings: [SwingTrajectory; 4],
    feet: [PoseTarget; 4],
    grippers_rel: [Mat3; 2],
    stopping: bool,
    last_t: f64,
}

/// Output of one commander tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommanderOutput {
    /// Mode for the WBC.
    pub mode: Mode,
    /// Desired state for the WBC.
    pub desired: DesiredState,
    /// Arm joint targets for arms no task moves.
    pub arm_hold: [[f64; 3]; 2],
    /// Joint targets of the legs a switcher holds in joint space (`None`: the WBC drives it).
    pub leg_hold: [Option<[f64; 3]>; 4],
    /// True while a switcher runs.
    pub switching: bool,
}

/// The robot commander (module docs).
#[derive(Debug, Clone)]
pub struct Commander {
    /// Switcher numbers.
    pub config: SwitcherConfig,
    model: Model,
    data: Data,
    layout: LocomanLayout,
    mode: Mode,
    contacts: [bool; 6],
    torso: Track,
    grippers: [Track; 2],
    feet: [Track; 4],
    arm: [[f64; 3]; 2],
    arm_from: [[f64; 3]; 2],
    arm_to: [[f64; 3]; 2],
    stowed: [[f64; 3]; 2],
    leg_hold: [Option<[f64; 3]>; 4],
    leg_from: [[f64; 3]; 4],
    leg_to: [[f64; 3]; 4],
    leg_memory: [[f64; 3]; 4],
    queue: VecDeque<Phase>,
    phase: Option<(Phase, f64)>,
    lift_anchor: [Vec3; 4],
    torso_home: (Vec3, Mat3),
    nominal_feet: [Vec3; 4],
    walking: Option<Walking>,
    walk_command: WalkCommand,
}

impl Commander {
    /// A commander for `model` at time `t` with the robot at the estimated configuration `q`
    /// (stance mode, all targets at the current poses, arms at the model's default pose).
    pub fn new(model: &Model, layout: LocomanLayout, config: SwitcherConfig, t: f64, q: &[f64]) -> Self {
        let mut data = Data::new(model);
        forward_kinematics(model, &mut data, q);
        let fr = layout.frames;
        let track = |f: usize| Track::at(data.o_m_f[f].trans, data.o_m_f[f].rot, t);
        let stowed = [0, 1].map(|s| layout.arms[s].map(|j| model.default_joint_pos[j]));
        let arm = [0, 1].map(|s| layout.arms[s].map(|j| q[7 + j]));
        Commander {
            config,
            torso: track(fr.torso),
            grippers: [track(fr.grippers[0]), track(fr.grippers[1])],
            feet: [track(fr.feet[0]), track(fr.feet[1]), track(fr.feet[2]), track(fr.feet[3])],
            lift_anchor: [0, 1, 2, 3].map(|l| data.o_m_f[fr.feet[l]].trans),
            torso_home: (data.o_m_f[fr.torso].trans, data.o_m_f[fr.torso].rot),
            nominal_feet: {
                let mut d = Data::new(model);
                forward_kinematics(model, &mut d, &model.standing_configuration());
                [0, 1, 2, 3].map(|l| d.o_m_f[fr.feet[l]].trans - d.o_m_f[fr.torso].trans)
            },
            walking: None,
            walk_command: WalkCommand::default(),
            model: model.clone(),
            data,
            layout,
            mode: Mode::Stance,
            contacts: [true, true, true, true, false, false],
            arm,
            arm_from: arm,
            arm_to: arm,
            stowed,
            leg_hold: [None; 4],
            leg_from: [[0.0; 3]; 4],
            leg_to: [[0.0; 3]; 4],
            leg_memory: [0, 1, 2, 3].map(|l| layout.legs[l].map(|j| q[7 + j])),
            queue: VecDeque::new(),
            phase: None,
        }
    }

    /// The mode the WBC runs now.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The mode the robot will be in once every queued switcher has run.
    pub fn final_mode(&self) -> Mode {
        self.queue.back().map(|p| p.mode).or(self.phase.as_ref().map(|p| p.0.mode)).unwrap_or(self.mode)
    }

    /// True while a switcher runs (user scripts should wait).
    pub fn switching(&self) -> bool {
        self.phase.is_some() || !self.queue.is_empty()
    }

    /// Starts `script` on `effector` at time `t`, relative to its current target.
    pub fn play(&mut self, effector: Effector, script: PoseScript, t: f64) {
        self.track_mut(effector).start(script, t);
    }

    /// The current target of `effector` at time `t`.
    pub fn target(&self, effector: Effector, t: f64) -> PoseTarget {
        match effector {
            Effector::Torso => self.torso.sample(t),
            Effector::Gripper(s) => self.grippers[s.index()].sample(t),
            Effector::Foot(l) => self.feet[l].sample(t),
        }
    }

    fn track_mut(&mut self, e: Effector) -> &mut Track {
        match e {
            Effector::Torso => &mut self.torso,
            Effector::Gripper(s) => &mut self.grippers[s.index()],
            Effector::Foot(l) => &mut self.feet[l],
        }
    }

    /// Queues the switcher from the current mode (or the last queued one) to `target`. Supported:
    /// stance ↔ single-gripper / single-foot (front legs), stance ↔ locomotion /
    /// loco-manipulation, locomotion ↔ loco-manipulation. Returns an error naming the pair
    /// otherwise.
    pub fn switch_to(&mut self, target: Mode) -> Result<(), String> {
        let from = self.final_mode();
        let c = &self.config;
        let h = c.phase_time;
        let two = |p: ([f64; 3], [f64; 3])| PoseScript::evenly(&[([0.0; 3], [0.0; 3]), p], h);
        let all = FEET;
        match (from, target) {
            (Mode::Stance, Mode::SingleGripper { .. } | Mode::SingleFoot { .. }) if front_leg(target).is_some() => {
                let leg = front_leg(target).unwrap();
                let sy = if leg == 0 { 1.0 } else { -1.0 };
                let mut three = all;
                three[leg] = false;
                self.queue.push_back(Phase { scripts: vec![(Effector::Torso, two(([-c.torso_shift[0], sy * c.torso_shift[1], -c.torso_drop], [0.0; 3])))], capture_home: true, ..Phase::new(Mode::Stance, h, all) });
                let mut arms = vec![];
                if let Mode::SingleGripper { side } = target {
                    arms.push((side.index(), self.arm_ready(side.index())));
                }
                self.queue.push_back(Phase { scripts: vec![(Effector::Foot(leg), two(([c.foot_lift[1], 0.0, c.foot_lift[0]], [0.0; 3])))], arms, ..Phase::new(Mode::SingleFoot { leg }, h, three) });
                if matches!(target, Mode::SingleGripper { .. }) {
                    self.queue.push_back(Phase::new(target, 0.0, three));
                }
                Ok(())
            }
            (Mode::SingleGripper { .. } | Mode::SingleFoot { .. }, Mode::Stance) => {
                let leg = front_leg(from).unwrap();
                let mut three = all;
                three[leg] = false;
                let side = leg;
                // fold the arm and put the foot back where it lifted off
                self.queue.push_back(Phase { scripts: vec![(Effector::Foot(leg), PoseScript::default())], arms: vec![(side, self.stowed[side])], ..Phase::new(Mode::SingleFoot { leg }, h, three) });
                self.queue.push_back(Phase { scripts: vec![(Effector::Torso, PoseScript::default())], ..Phase::new(Mode::Stance, h, all) });
                Ok(())
            }
            (Mode::Stance, Mode::Locomotion | Mode::LocoManipulation) | (Mode::Locomotion, Mode::LocoManipulation) | (Mode::LocoManipulation, Mode::Locomotion) => {
                self.queue.push_back(Phase::new(target, 0.0, all));
                Ok(())
            }
            (Mode::Stance, Mode::Bimanual) | (Mode::Bimanual, Mode::Stance) => {
                // a placeholder in the current mode that expands into the switcher when it
                // begins, then the target mode itself
                let sitting = Phase { legs: [LegMove::Wbc, LegMove::Wbc, LegMove::Keep, LegMove::Keep], ..Phase::new(Mode::Bimanual, 0.0, REAR_CALVES) };
                let standing = Phase::new(Mode::Stance, 0.0, FEET);
                let (now, then, e) = if target == Mode::Bimanual { (standing, sitting, Expansion::StandUp) } else { (sitting, standing, Expansion::SitDown) };
                self.queue.push_back(Phase { expand: Some(e), ..now });
                self.queue.push_back(then);
                Ok(())
            }
            (Mode::Locomotion | Mode::LocoManipulation, Mode::Stance) => {
                // zero velocity, then stance once all four feet are down (thesis §8.3.3)
                self.queue.push_back(Phase::new(Mode::Stance, 0.0, all));
                Ok(())
            }
            _ => Err(format!("no switcher from {from:?} to {target:?}")),
        }
    }

    /// The torso target's heading (yaw only) at time `t`.
    fn heading(&self, t: f64) -> Mat3 {
        let r = self.torso.sample(t).rot;
        rpy_to_matrix(&Vec3::new(0.0, 0.0, r[(1, 0)].atan2(r[(0, 0)])))
    }

    /// A phase of the torso moving by `d` (heading frame `ryaw`, m) over `h` s.
    fn torso_move(mode: Mode, h: f64, contacts: [bool; 6], ryaw: &Mat3, d: [f64; 3]) -> Phase {
        Phase { scripts: vec![(Effector::Torso, PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ((ryaw * Vec3::from(d)).into(), [0.0; 3])], h))], ..Phase::new(mode, h, contacts) }
    }

    /// Stance → bimanual (module docs): crouch and kneel under the WBC, fold the front legs, pitch
    /// up on the rear calves in joint space, reach forward, then the bimanual WBC on the front
    /// legs and arms with the rear legs held.
    fn stand_up_phases(&self, t_now: f64) -> Vec<Phase> {
        let b = self.config.bimanual;
        let t = b.times;
        let ryaw = self.heading(t_now);
        let k = LegMove::Keep;
        let legs = |h: f64, contacts, legs| Phase { legs, ..Phase::new(Mode::Stance, h, contacts) };
        let [ft0, ft1] = pair(b.front_tuck);
        let [rm0, rm1] = pair(b.rear_mid);
        let [ru0, ru1] = pair(b.rear_up);
        let [fr0, fr1] = pair(b.front_ready);
        let [fk0, fk1] = pair(b.front_kneel);
        let [rk0, rk1] = pair(b.rear_kneel);
        let arms = vec![(0, b.arm_ready), (1, [b.arm_ready[0], -b.arm_ready[1], -b.arm_ready[2]])];
        let mut out = self.square_feet_phases(t_now, &ryaw);
        out.extend([
            Phase { capture_home: true, ..Self::torso_move(Mode::Stance, t[0], FEET, &ryaw, [-b.crouch[0], 0.0, -b.crouch[1]]) },
            Self::torso_move(Mode::Stance, t[1], FEET, &ryaw, [0.0, 0.0, -b.knee_drop]),
            Phase { capture_legs: true, ..legs(t[2], KNEELING, [fk0, fk1, rk0, rk1]) },
            legs(t[3], REAR_CALVES, [ft0, ft1, k, k]),
            legs(t[4], REAR_CALVES, [k, k, rm0, rm1]),
            legs(t[5], REAR_CALVES, [k, k, ru0, ru1]),
            Phase { arms, ..legs(t[6], REAR_CALVES, [fr0, fr1, k, k]) },
        ]);
        out
    }

    /// Steps every foot more than 5 mm from its standing position under the torso back there,
    /// one at a time (torso shifted towards the opposite corner first): a trot stops with the
    /// diagonal pairs apart, and kneeling on uneven rear feet rolls the robot over.
    fn square_feet_phases(&self, t_now: f64, ryaw: &Mat3) -> Vec<Phase> {
        let c = &self.config;
        let torso = self.torso.sample(t_now).pos;
        let mut out = vec![];
        for l in [2, 3, 0, 1] {
            let foot = self.feet[l].sample(t_now).pos;
            let n = self.nominal_feet[l];
            let goal = torso + ryaw * Vec3::new(n.x, n.y, 0.0);
            let d = Vec3::new(goal.x - foot.x, goal.y - foot.y, 0.0);
            if d.norm() < 0.005 {
                continue;
            }
            // towards the opposite corner: back for a front foot, forward for a rear one
            let sx = if l < 2 { -c.torso_shift[0] } else { 0.6 * c.torso_shift[0] };
            let sy = if l % 2 == 0 { c.torso_shift[1] } else { -c.torso_shift[1] };
            let mut three = FEET;
            three[l] = false;
            let h = 0.5 * c.phase_time;
            let step = PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([0.5 * d.x, 0.5 * d.y, 0.05], [0.0; 3]), ([d.x, d.y, 0.0], [0.0; 3])], 0.5 * h);
            out.push(Self::torso_move(Mode::Stance, h, FEET, ryaw, [sx, sy, 0.0]));
            out.push(Phase { scripts: vec![(Effector::Foot(l), step)], ..Phase::new(Mode::Stance, h + 0.1, three) });
            out.push(Self::torso_move(Mode::Stance, h, FEET, ryaw, [-sx, -sy, 0.0]));
        }
        out
    }

    /// Bimanual → stance: the stand-up in reverse, ending at the torso pose where it began.
    fn sit_down_phases(&self, t_now: f64) -> Vec<Phase> {
        let b = self.config.bimanual;
        let t = b.times;
        // the torso target still holds the kneeling pose (level), whose yaw is the heading
        let ryaw = self.heading(t_now);
        let (k, back) = (LegMove::Keep, LegMove::Back);
        let legs = |h: f64, contacts, legs| Phase { legs, ..Phase::new(Mode::Stance, h, contacts) };
        let [ft0, ft1] = pair(b.front_tuck);
        let [rm0, rm1] = pair(b.rear_mid);
        let [fk0, fk1] = pair(b.front_kneel);
        let [rk0, rk1] = pair(b.rear_kneel);
        let stowed = vec![(0, self.stowed[0]), (1, self.stowed[1])];
        vec![
            Phase { arms: stowed, ..legs(t[6], REAR_CALVES, [ft0, ft1, k, k]) },
            legs(t[5], REAR_CALVES, [k, k, rm0, rm1]),
            legs(t[4], REAR_CALVES, [k, k, rk0, rk1]),
            legs(t[3], REAR_CALVES, [fk0, fk1, k, k]),
            // back to the pose where the knees first touched, then the WBC on four feet
            legs(t[2], KNEELING, [back; 4]),
            Self::torso_move(Mode::Stance, t[1], FEET, &ryaw, [0.0, 0.0, b.knee_drop]),
            Phase { scripts: vec![(Effector::Torso, PoseScript::default())], ..Phase::new(Mode::Stance, t[0], FEET) },
        ]
    }

    /// The locomotion command (used in the locomotion modes).
    pub fn set_walk(&mut self, command: WalkCommand) {
        self.walk_command = command;
    }

    /// Arm targets of the unfolded arm `side` (0 right, 1 left: m2 and m3 mirrored).
    pub fn arm_ready(&self, side: usize) -> [f64; 3] {
        let a = self.config.arm_ready;
        if side == 0 { a } else { [a[0], -a[1], -a[2]] }
    }

    fn begin_phase(&mut self, mut p: Phase, t: f64, q: &[f64]) {
        if let Some(e) = p.expand.take() {
            let phases = match e {
                Expansion::StandUp => self.stand_up_phases(t),
                Expansion::SitDown => self.sit_down_phases(t),
            };
            for ph in phases.into_iter().rev() {
                self.queue.push_front(ph);
            }
        }
        forward_kinematics(&self.model, &mut self.data, q);
        let fr = self.layout.frames;
        let walking_now = matches!(self.mode, Mode::Locomotion | Mode::LocoManipulation);
        let walking_next = matches!(p.mode, Mode::Locomotion | Mode::LocoManipulation);
        if walking_next && !walking_now {
            let torso = self.torso.sample(t);
            let yaw = torso.rot[(1, 0)].atan2(torso.rot[(0, 0)]);
            let ground = (0..4).map(|l| self.data.o_m_f[fr.feet[l]].trans.z).sum::<f64>() / 4.0;
            let (f, sr, off) = params::LOCOMAN_TROT;
            let feet = [0, 1, 2, 3].map(|l| PoseTarget::at(self.data.o_m_f[fr.feet[l]].trans, Mat3::identity()));
            let ryaw = rpy_to_matrix(&Vec3::new(0.0, 0.0, yaw));
            let grippers_rel = [0, 1].map(|s| ryaw.transpose() * self.data.o_m_f[fr.grippers[s]].rot);
            self.walking = Some(Walking {
                gait: GaitGenerator::new(GaitParams { frequency_hz: f, swing_ratio: sr, phase_offsets: off, convention: GaitConvention::StartsInSwing }),
                pos: torso.pos,
                yaw,
                height: torso.pos.z - ground,
                ground,
                contacts: [true; 4],
                swings: [0, 1, 2, 3].map(|l| SwingTrajectory::new(feet[l].pos, feet[l].pos, 0.0)),
                feet,
                grippers_rel,
                stopping: false,
                last_t: t,
            });
        } else if walking_now && walking_next {
            // loco-manipulation ↔ locomotion: keep walking, re-capture the grippers' orientation
            if let Some(w) = &mut self.walking {
                let ryaw = rpy_to_matrix(&Vec3::new(0.0, 0.0, w.yaw));
                w.grippers_rel = [0, 1].map(|s| ryaw.transpose() * self.data.o_m_f[fr.grippers[s]].rot);
            }
        } else if walking_now && !walking_next {
            // stance at the reached poses
            let tp = self.data.o_m_f[fr.torso];
            self.torso = Track::at(tp.trans, tp.rot, t);
            for l in 0..4 {
                let fp = self.data.o_m_f[fr.feet[l]];
                self.feet[l] = Track::at(fp.trans, fp.rot, t);
                self.lift_anchor[l] = fp.trans;
            }
            self.walking = None;
        }
        if p.capture_home {
            let home = self.torso.sample(f64::INFINITY);
            self.torso_home = (home.pos, home.rot);
        }
        let entering_manipulation = p.mode != self.mode;
        self.mode = p.mode;
        for leg in 0..4 {
            if self.contacts[leg] && !p.contacts[leg] {
                self.lift_anchor[leg] = self.feet[leg].sample(t).pos;
            }
        }
        self.contacts = p.contacts;
        if entering_manipulation {
            // bumpless: a gripper entering a task starts at its measured pose
            let sides: &[usize] = match p.mode {
                Mode::SingleGripper { side } => &[side.index()][..],
                Mode::Bimanual => &[0, 1],
                _ => &[],
            };
            for &s in sides {
                let f = self.layout.frames.grippers[s];
                self.grippers[s] = Track::at(self.data.o_m_f[f].trans, self.data.o_m_f[f].rot, t);
            }
        }
        for (e, s) in p.scripts.drain(..) {
            if s.keyframes.is_empty() {
                // an empty script means "return": back to where a foot lifted off, or to the
                // torso's pose (position and orientation) before the switcher
                let now = self.target(e, t);
                let (goal, rot) = match e {
                    Effector::Foot(l) => (self.lift_anchor[l], now.rot),
                    Effector::Torso => self.torso_home,
                    Effector::Gripper(_) => (now.pos, now.rot),
                };
                let d = goal - now.pos;
                let w = nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(rot * now.rot.transpose())).euler_angles();
                let back = PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([d.x, d.y, d.z], [w.0, w.1, w.2])], p.duration);
                self.track_mut(e).start(back, t);
            } else {
                self.track_mut(e).start(s, t);
            }
        }
        self.arm_from = self.arm;
        self.arm_to = self.arm;
        for &(s, a) in &p.arms {
            self.arm_to[s] = a;
        }
        let joints = |l: usize| self.layout.legs[l].map(|j| q[7 + j]);
        if p.capture_legs {
            self.leg_memory = [0, 1, 2, 3].map(joints);
        }
        for l in 0..4 {
            let now = self.leg_hold[l].unwrap_or_else(|| joints(l));
            let to = match p.legs[l] {
                LegMove::Wbc => {
                    self.leg_hold[l] = None;
                    continue;
                }
                LegMove::Keep => now,
                LegMove::To(a) => a,
                LegMove::Back => self.leg_memory[l],
            };
            self.leg_from[l] = now;
            self.leg_to[l] = to;
            self.leg_hold[l] = Some(now);
        }
        self.phase = Some((p, t));
    }

    /// One tick at time `t` with the estimated configuration `q`.
    pub fn update(&mut self, t: f64, q: &[f64]) -> CommanderOutput {
        // leaving locomotion waits, at zero velocity, until the gait has all four feet down
        let stop_pending = self.walking.is_some() && self.phase.is_none() && self.queue.front().is_some_and(|p| !matches!(p.mode, Mode::Locomotion | Mode::LocoManipulation));
        if stop_pending {
            let w = self.walking.as_mut().unwrap();
            w.stopping = true;
            if !(w.contacts.iter().all(|&c| c) && w.gait.contacts().iter().all(|&c| c)) {
                return self.walk_tick(t, q);
            }
        }
        loop {
            match &self.phase {
                Some((p, t0)) if t - t0 >= p.duration => {
                    self.arm = self.arm_to;
                    self.phase = None;
                }
                Some(_) => break,
                None => match self.queue.pop_front() {
                    Some(p) => self.begin_phase(p, t, q),
                    None => break,
                },
            }
        }
        if let Some((p, t0)) = &self.phase {
            let tau = if p.duration > 0.0 { ((t - t0) / p.duration).clamp(0.0, 1.0) } else { 1.0 };
            let s = tau * tau * (3.0 - 2.0 * tau);
            for side in 0..2 {
                for k in 0..3 {
                    self.arm[side][k] = self.arm_from[side][k] + s * (self.arm_to[side][k] - self.arm_from[side][k]);
                }
            }
            for l in 0..4 {
                if let Some(h) = &mut self.leg_hold[l] {
                    for k in 0..3 {
                        h[k] = self.leg_from[l][k] + s * (self.leg_to[l][k] - self.leg_from[l][k]);
                    }
                }
            }
        }
        if self.walking.is_some() {
            return self.walk_tick(t, q);
        }
        let desired = DesiredState {
            torso: self.torso.sample(t),
            grippers: [self.grippers[0].sample(t), self.grippers[1].sample(t)],
            feet: [0, 1, 2, 3].map(|l| self.feet[l].sample(t)),
            contacts: self.contacts,
        };
        CommanderOutput { mode: self.mode, desired, arm_hold: self.arm, leg_hold: self.leg_hold, switching: self.switching() }
    }
}

impl Commander {
    /// One tick of the locomotion modes: advance the trot, integrate the torso's heading frame,
    /// plan swing feet (Raibert landing under the hips, clipped), hold the grippers' orientation
    /// relative to the heading. The landing uses the commanded velocity and heading only (no
    /// yaw-rate term and no k·(v − v_cmd) feedback).
    fn walk_tick(&mut self, t: f64, q: &[f64]) -> CommanderOutput {
        forward_kinematics(&self.model, &mut self.data, q);
        let fr = self.layout.frames;
        let nominal = self.nominal_feet;
        let mode = self.mode;
        let w = self.walking.as_mut().expect("walking");
        let dt = (t - w.last_t).max(0.0);
        w.last_t = t;
        let cmd = if w.stopping { WalkCommand { velocity: [0.0; 3], ..self.walk_command } } else { self.walk_command };
        if dt > 0.0 {
            w.gait.step(dt);
        }
        w.yaw += cmd.velocity[2] * dt;
        let ryaw = rpy_to_matrix(&Vec3::new(0.0, 0.0, w.yaw));
        let v_world = ryaw * Vec3::new(cmd.velocity[0], cmd.velocity[1], 0.0);
        w.pos += v_world * dt;
        if let Some(h) = cmd.height {
            w.height = h;
        }
        let torso_est = self.data.o_m_f[fr.torso].trans;
        // x, y integrate the command (the WBC's walk_position_gain decides whether it counts)
        w.pos.z = w.ground + w.height;
        let rot = rpy_to_matrix(&Vec3::new(cmd.roll_pitch[0], cmd.roll_pitch[1], w.yaw));
        let torso = PoseTarget { pos: w.pos, rot, vel: v_world, omega: Vec3::new(0.0, 0.0, cmd.velocity[2]), acc: Vec3::zeros(), alpha: Vec3::zeros() };
        let gp = w.gait.params();
        let period = 1.0 / gp.frequency_hz;
        let (t_sw, t_st) = (gp.swing_ratio * period, (1.0 - gp.swing_ratio) * period);
        let plan = w.gait.contacts();
        for l in 0..4 {
            let ph = w.gait.leg_phase(l);
            if w.stopping && w.contacts[l] {
                // no new swings while stopping
                continue;
            }
            let foot_now = self.data.o_m_f[fr.feet[l]].trans;
            if w.contacts[l] && !plan[l] {
                w.swings[l] = SwingTrajectory::new(foot_now, foot_now, params::LOCOMAN_SWING_CLEARANCE);
            }
            w.contacts[l] = plan[l];
            if !plan[l] {
                let hip = torso_est + ryaw * Vec3::new(nominal[l].x, nominal[l].y, 0.0);
                let r = v_world * (t_st / 2.0);
                let [cx, cy] = params::LOCOMAN_RAIBERT_CLIP;
                let local = ryaw.transpose() * r;
                let r = ryaw * Vec3::new(local.x.clamp(-cx, cx), local.y.clamp(-cy, cy), 0.0);
                let mut end = hip + r + v_world * ((1.0 - ph.progress) * t_sw);
                end.z = w.ground;
                let s = w.swings[l];
                w.swings[l] = SwingTrajectory::new(s.start, end, params::LOCOMAN_SWING_CLEARANCE);
                let (p, dp) = w.swings[l].eval(ph.progress);
                w.feet[l] = PoseTarget { pos: p, rot: Mat3::identity(), vel: dp / t_sw, omega: Vec3::zeros(), acc: Vec3::zeros(), alpha: Vec3::zeros() };
            } else {
                w.feet[l] = PoseTarget::at(foot_now, Mat3::identity());
            }
        }
        let grippers = [0, 1].map(|s| PoseTarget::at(self.data.o_m_f[fr.grippers[s]].trans, ryaw * w.grippers_rel[s]));
        let contacts = [w.contacts[0], w.contacts[1], w.contacts[2], w.contacts[3], false, false];
        self.contacts = contacts;
        let desired = DesiredState { torso, grippers, feet: w.feet, contacts };
        CommanderOutput { mode, desired, arm_hold: self.arm, leg_hold: self.leg_hold, switching: self.switching() }
    }
}

/// The front leg a one-leg manipulation mode lifts.
fn front_leg(m: Mode) -> Option<usize> {
    match m {
        Mode::SingleGripper { side } => Some(side.leg()),
        Mode::SingleFoot { leg } if leg < 2 => Some(leg),
        _ => None,
    }
}
