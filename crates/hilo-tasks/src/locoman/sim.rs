//! One LocoMan in hilo-sim: the commander and the low-level controller at 400 Hz over a world
//! stepped at [`LocomanSimConfig::sim_dt`], with the traces the evaluations measure.

use crate::bridge::{robot_state, sim_command};
use hilo_control::locoman::commander::{Commander, CommanderOutput, SwitcherConfig};
use hilo_control::locoman::{LocomanConfig, LocomanController};
use hilo_control::wbc::Mode;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_model::{forward_kinematics, Data, Model};
use hilo_sim::{SimConfig, SimError, Terrain, World};

/// Settings of a LocoMan run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocomanSimConfig {
    /// Physics time step, s (the control period must be a multiple).
    pub sim_dt: f64,
    /// Low-level gains and rates.
    pub control: LocomanConfig,
    /// Switcher numbers.
    pub switcher: SwitcherConfig,
}

impl Default for LocomanSimConfig {
    fn default() -> Self {
        LocomanSimConfig { sim_dt: 0.0005, control: LocomanConfig::default(), switcher: SwitcherConfig::default() }
    }
}

/// A running LocoMan (module docs).
#[derive(Debug)]
pub struct LocomanSim {
    /// The simulated world.
    pub world: World,
    /// The low level.
    pub controller: LocomanController,
    /// The robot commander.
    pub commander: Commander,
    model: Model,
    data: Data,
    data_est: Data,
    substeps: usize,
    time: f64,
    last: Option<CommanderOutput>,
    sim_cmd: hilo_sim::MotorCommand,
}

/// World poses of a frame by the simulator's truth and by the controller's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePoses {
    /// True position, m, and orientation.
    pub truth: (Vec3, Mat3),
    /// Estimated position, m, and orientation.
    pub estimate: (Vec3, Mat3),
}

impl LocomanSim {
    /// `model` standing on `terrain`, the world frame at the initial pose.
    pub fn new(model: &Model, terrain: Terrain, cfg: LocomanSimConfig) -> Result<Self, SimError> {
        let substeps = (cfg.control.control_dt / cfg.sim_dt).round() as usize;
        if substeps == 0 || ((substeps as f64) * cfg.sim_dt - cfg.control.control_dt).abs() > 1e-9 {
            return Err(SimError::Config { field: "sim_dt".into(), reason: format!("{} s does not divide the control period {} s", cfg.sim_dt, cfg.control.control_dt) });
        }
        let world = World::new(model.clone(), terrain, SimConfig { dt: cfg.sim_dt, ..SimConfig::default() })?;
        let mut controller = LocomanController::new(model, cfg.control).map_err(|e| SimError::Config { field: "model".into(), reason: e.to_string() })?;
        let state = robot_state(world.sensors());
        let q0 = world.q().to_vec();
        let contacts = [true, true, true, true, false, false];
        controller.start(&state, Vec3::new(q0[0], q0[1], q0[2]), &contacts);
        let layout = *controller.layout();
        let commander = Commander::new(model, layout, cfg.switcher, 0.0, &q0);
        let sim_cmd = world.command().clone();
        Ok(LocomanSim { world, controller, commander, model: model.clone(), data: Data::new(model), data_est: Data::new(model), substeps, time: 0.0, last: None, sim_cmd })
    }

    /// Controller time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The commander's output of the last tick.
    pub fn last(&self) -> Option<&CommanderOutput> {
        self.last.as_ref()
    }

    /// One 400 Hz tick: commander → controller → `substeps` physics steps.
    pub fn tick(&mut self) -> Result<(), SimError> {
        let out = self.commander.update(self.time, self.controller.q_est());
        if out.mode != self.controller.mode() || self.last.is_some_and(|l| l.desired.contacts != out.desired.contacts) || self.last.is_none() {
            self.controller.set_mode(out.mode, &out.desired.contacts);
        }
        for s in 0..2 {
            self.controller.set_arm_hold(s, out.arm_hold[s]);
        }
        for l in 0..4 {
            self.controller.set_leg_hold(l, out.leg_hold[l]);
        }
        let state = robot_state(self.world.sensors());
        let cmd = *self.controller.tick(&state, &out.desired);
        sim_command(&cmd, &mut self.sim_cmd);
        self.world.set_command(&self.sim_cmd)?;
        for _ in 0..self.substeps {
            self.world.step()?;
        }
        self.time += self.controller.config.control_dt;
        self.last = Some(out);
        Ok(())
    }

    /// Ticks until the commander's switcher is done (at most `max_s` seconds).
    pub fn settle_switch(&mut self, max_s: f64) -> Result<(), SimError> {
        let t_end = self.time + max_s;
        self.tick()?;
        while self.commander.switching() && self.time < t_end {
            self.tick()?;
        }
        Ok(())
    }

    /// True and estimated world pose of `frame` now.
    pub fn frame_poses(&mut self, frame: usize) -> FramePoses {
        forward_kinematics(&self.model, &mut self.data, self.world.q());
        forward_kinematics(&self.model, &mut self.data_est, self.controller.q_est());
        let (a, b) = (&self.data.o_m_f[frame], &self.data_est.o_m_f[frame]);
        FramePoses { truth: (a.trans, a.rot), estimate: (b.trans, b.rot) }
    }

    /// The mode now.
    pub fn mode(&self) -> Mode {
        self.controller.mode()
    }

    /// The torso's tilt (rad) and whether the robot has fallen: torso below 0.15 m, rolled or
    /// pitched beyond 0.6 rad — except that sitting upright for bimanual work (and the switchers
    /// that get there, which hold legs in joint space) pitches it ≈ 1.5 rad on purpose, so there
    /// only roll counts for the tilt and a pitch beyond 1.75 rad is a fall.
    pub fn tilt_and_fall(&self) -> (f64, bool) {
        let q = self.world.q();
        let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([q[3], q[4], q[5], q[6]]);
        let sitting = self.commander.final_mode() == Mode::Bimanual || self.mode() == Mode::Bimanual || self.last.is_some_and(|o| o.leg_hold.iter().any(|h| h.is_some()));
        let tilt = if sitting { rpy.x.abs() } else { rpy.x.abs().max(rpy.y.abs()) };
        (tilt, q[2] < 0.15 || tilt > 0.6 || rpy.y.abs() > 1.75)
    }
}

/// Angle of the rotation between `a` and `b`, rad.
pub fn rotation_error(a: &Mat3, b: &Mat3) -> f64 {
    hilo_control::stance::rotation_log(&(a * b.transpose())).norm()
}
