//! Walking and the mode-switch sequence of chapter 8: locomotion → stance → single-gripper
//! manipulation → stance → bimanual manipulation (sitting upright) → stance → locomotion, with
//! the torso and gripper traces, a fall check and an optional GIF.

use super::sim::{LocomanSim, LocomanSimConfig};
use hilo_control::locoman::commander::{Effector, PoseScript, WalkCommand};
use hilo_control::wbc::{Mode, Side};
use hilo_model::rpy::quaternion_wxyz_to_rpy;
use hilo_model::Model;
use hilo_sim::{SimError, Terrain};
use serde::Serialize;
use std::path::Path;

/// One step of the sequence and how it ended.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceStep {
    /// What was commanded.
    pub name: String,
    /// Controller time when it ended, s.
    pub end_time: f64,
    /// Mode the robot was in at the end.
    pub mode: String,
    /// Torso height at the end (truth), m.
    pub torso_height: f64,
    /// Torso pitch at the end (truth; negative: nose up), rad.
    pub torso_pitch: f64,
}

/// The sequence's result.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceReport {
    /// Steps in order.
    pub steps: Vec<SequenceStep>,
    /// True if the robot fell ([`LocomanSim::tilt_and_fall`]) or the world diverged.
    pub fell: bool,
    /// Largest torso roll/pitch magnitude seen outside the bimanual switchers and sitting, rad.
    pub max_tilt: f64,
    /// Bimanual move: mean distance of each gripper (right, left) from its target while both
    /// move, by the kinematics-based estimator (as Table 8.4 measures), m.
    pub bimanual_tracking: [f64; 2],
    /// The same by the simulator's truth (includes the estimator's drift over the switchers), m.
    pub bimanual_tracking_truth: [f64; 2],
    /// Mean forward speed while walking, m/s (truth), per walking step.
    pub walk_speeds: Vec<f64>,
    /// Every 20th tick: (t s, torso z m, torso pitch rad, right gripper x, z m world).
    #[serde(skip)]
    pub trace: Vec<(f64, f64, f64, f64, f64)>,
}

struct Runner {
    sim: LocomanSim,
    gif: Option<hilo_viz::animation::RobotGif>,
    report: SequenceReport,
    gripper: usize,
    ticks: usize,
}

impl Runner {
    fn ticks(&mut self, n: usize) -> Result<(), SimError> {
        for _ in 0..n {
            self.sim.tick()?;
            self.after_tick()?;
        }
        Ok(())
    }
    fn settle(&mut self, max_s: f64) -> Result<(), SimError> {
        let t_end = self.sim.time() + max_s;
        self.ticks(1)?;
        while self.sim.commander.switching() && self.sim.time() < t_end {
            self.ticks(1)?;
        }
        Ok(())
    }
    fn after_tick(&mut self) -> Result<(), SimError> {
        self.ticks += 1;
        let q = self.sim.world.q();
        let rpy = quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
        let (tilt, fell) = self.sim.tilt_and_fall();
        self.report.max_tilt = self.report.max_tilt.max(tilt);
        self.report.fell |= fell;
        if self.ticks.is_multiple_of(20) {
            let g = self.sim.frame_poses(self.gripper).truth.0;
            let q = self.sim.world.q();
            self.report.trace.push((self.sim.time(), q[2], rpy.y, g.x, g.z));
        }
        if let Some(gif) = &mut self.gif {
            // 20 frames per second of simulated time
            if self.ticks.is_multiple_of(20) {
                let contacts = self.sim.world.sensors().foot_contact.clone();
                gif.push(self.sim.world.q(), &contacts[..4], None, &hilo_viz::animation::Ground::Flat).map_err(|e| SimError::Config { field: "gif".into(), reason: e.to_string() })?;
            }
        }
        Ok(())
    }
    fn mark(&mut self, name: &str) {
        let q = self.sim.world.q();
        let rpy = quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
        self.report.steps.push(SequenceStep { name: name.into(), end_time: self.sim.time(), mode: format!("{:?}", self.sim.mode()), torso_height: q[2], torso_pitch: rpy.y });
    }
    fn walk(&mut self, name: &str, vx: f64, seconds: f64) -> Result<(), SimError> {
        self.sim.commander.switch_to(Mode::Locomotion).map_err(|e| SimError::Config { field: "sequence".into(), reason: e })?;
        self.sim.commander.set_walk(WalkCommand { velocity: [vx, 0.0, 0.0], ..WalkCommand::default() });
        let x0 = self.sim.world.q()[0];
        let n = (seconds / self.sim.controller.config.control_dt) as usize;
        self.ticks(n)?;
        self.report.walk_speeds.push((self.sim.world.q()[0] - x0) / seconds);
        self.sim.commander.switch_to(Mode::Stance).map_err(|e| SimError::Config { field: "sequence".into(), reason: e })?;
        self.settle(3.0)?;
        self.ticks(200)?;
        self.mark(name);
        Ok(())
    }
}

/// Runs the sequence (walk 3 s at `speed` → stance → single-gripper, a 6 cm gripper move and
/// back → stance → bimanual, both grippers 5 cm up and apart and back → stance → walk 3 s →
/// stance); `gif` writes a 20 fps GIF of it.
pub fn mode_sequence(model: &Model, speed: f64, gif: Option<&Path>, cfg: LocomanSimConfig) -> Result<SequenceReport, SimError> {
    let sim = LocomanSim::new(model, Terrain::Flat { height: 0.0 }, cfg)?;
    let gripper = sim.controller.layout().frames.grippers[0];
    let gif = match gif {
        Some(p) => Some(hilo_viz::animation::RobotGif::create(p, model, 480, 320, 20.0).map_err(|e| SimError::Config { field: "gif".into(), reason: e.to_string() })?),
        None => None,
    };
    let report = SequenceReport { steps: vec![], fell: false, max_tilt: 0.0, bimanual_tracking: [0.0; 2], bimanual_tracking_truth: [0.0; 2], walk_speeds: vec![], trace: vec![] };
    let mut r = Runner { sim, gif, report, gripper, ticks: 0 };
    let res = (|| -> Result<(), SimError> {
        r.ticks(200)?;
        r.walk("locomotion", speed, 3.0)?;
        let m = Mode::SingleGripper { side: Side::Right };
        r.sim.commander.switch_to(m).map_err(|e| SimError::Config { field: "sequence".into(), reason: e })?;
        r.settle(5.0)?;
        r.mark("single-gripper manipulation");
        let t = r.sim.time();
        r.sim.commander.play(Effector::Gripper(Side::Right), PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([0.03, -0.03, 0.06], [0.0, 0.3, 0.0]), ([0.0; 3], [0.0; 3])], 1.5), t);
        r.ticks(1300)?;
        r.mark("gripper move");
        r.sim.commander.switch_to(Mode::Stance).map_err(|e| SimError::Config { field: "sequence".into(), reason: e })?;
        r.settle(5.0)?;
        r.ticks(200)?;
        r.mark("stance");
        r.sim.commander.switch_to(Mode::Bimanual).map_err(|e| SimError::Config { field: "sequence".into(), reason: e })?;
        r.settle(30.0)?;
        r.ticks(200)?;
        r.mark("bimanual (sitting upright)");
        let t = r.sim.time();
        for (s, dy) in [(Side::Right, -0.03), (Side::Left, 0.03)] {
            r.sim.commander.play(Effector::Gripper(s), PoseScript::evenly(&[([0.0; 3], [0.0; 3]), ([0.0, dy, 0.05], [0.0; 3]), ([0.0; 3], [0.0; 3])], 1.5), t);
        }
        let frames = r.sim.controller.layout().frames.grippers;
        let (mut err, mut err_truth) = ([0.0; 2], [0.0; 2]);
        let n = (3.0 / r.sim.controller.config.control_dt) as usize;
        for _ in 0..n {
            r.ticks(1)?;
            for (s, side) in [Side::Right, Side::Left].into_iter().enumerate() {
                let d = r.sim.commander.target(Effector::Gripper(side), r.sim.time());
                let p = r.sim.frame_poses(frames[s]);
                err[s] += (p.estimate.0 - d.pos).norm() / n as f64;
                err_truth[s] += (p.truth.0 - d.pos).norm() / n as f64;
            }
        }
        r.report.bimanual_tracking = err;
        r.report.bimanual_tracking_truth = err_truth;
        r.ticks(200)?;
        r.mark("bimanual move");
        r.sim.commander.switch_to(Mode::Stance).map_err(|e| SimError::Config { field: "sequence".into(), reason: e })?;
        r.settle(30.0)?;
        r.ticks(200)?;
        r.mark("stance (sat down)");
        r.walk("locomotion again", speed, 3.0)?;
        Ok(())
    })();
    if let Err(e) = res {
        if matches!(e, SimError::Diverged { .. }) {
            r.report.fell = true;
        } else {
            return Err(e);
        }
    }
    if let Some(g) = r.gif.take() {
        g.finish().map_err(|e| SimError::Config { field: "gif".into(), reason: e.to_string() })?;
    }
    Ok(r.report)
}
