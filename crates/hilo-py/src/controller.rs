//! `hilo._hilo.LocomotionController`: hilo-control's gait generator, state estimator, swing
//! and stance control (closed-form GRF, GRF QP or convex MPC, optionally WBIC) driving a
//! [`World`] at the control rate.

use crate::errors;
use crate::model::Model;
use crate::world::World;
use hilo_control::controller::{Command, ControllerConfig};
use hilo_control::io::{BaseTruth, Joints, RobotState};
use hilo_control::stance::StanceSolver;
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// The low-level locomotion controller of hilo for a quadruped model.
#[pyclass(module = "hilo._hilo")]
pub struct LocomotionController {
    inner: Mutex<hilo_control::controller::LocomotionController>,
    sim_cmd: Mutex<hilo_sim::MotorCommand>,
    nj: usize,
    standing_height: f64,
}

impl LocomotionController {
    /// The controller, the GIL released while waiting (see env.rs).
    fn lock_ctrl(&self) -> std::sync::MutexGuard<'_, hilo_control::controller::LocomotionController> {
        Python::attach(|py| self.inner.lock_py_attached(py).unwrap_or_else(|p| p.into_inner()))
    }
}

#[pymethods]
impl LocomotionController {
    /// A controller for `model` with gait preset `gait` (walk, crawl, slow-trot, rapid-trot,
    /// fly-trot, pace, pronk, bound), stance solver `solver` (closed-form, qp, mpc), the
    /// whole-body controller on top when `wbc`, and the simulator's base truth instead of the
    /// estimator when `use_truth`.
    #[new]
    #[pyo3(signature = (model, gait = "slow-trot", solver = "qp", wbc = false, use_truth = false))]
    fn new(model: &Model, gait: &str, solver: &str, wbc: bool, use_truth: bool) -> PyResult<Self> {
        let g = hilo_tasks::walk::gait_by_name(gait).ok_or_else(|| errors::config(format!("unknown gait `{gait}` (walk, crawl, slow-trot, rapid-trot, fly-trot, pace, pronk, bound)")))?;
        let mut cfg = ControllerConfig { gait: g.params(), use_truth, use_wbc: wbc, ..ControllerConfig::default() };
        cfg.stance.solver = solver.parse::<StanceSolver>().map_err(errors::config)?;
        let c = hilo_control::controller::LocomotionController::new(&model.inner, cfg).map_err(errors::controller)?;
        Ok(LocomotionController { inner: Mutex::new(c), sim_cmd: Mutex::new(hilo_sim::MotorCommand::zeros(model.inner.nj())), nj: model.inner.nj(), standing_height: model.inner.standing_height })
    }

    /// Reads `world`'s sensors, computes the motor command for base velocity command (`vx`,
    /// `vy` m/s in the yaw frame, `yaw_rate` rad/s) at base `height` (m; the model's standing
    /// height − 2 cm when `None`) and sets it on `world`; then steps `world` by
    /// `physics_steps` (the control period is `physics_steps × world dt`).
    #[pyo3(signature = (world, vx = 0.0, vy = 0.0, yaw_rate = 0.0, height = None, physics_steps = 2))]
    fn step(&self, py: Python<'_>, world: &World, vx: f64, vy: f64, yaw_rate: f64, height: Option<f64>, physics_steps: usize) -> PyResult<()> {
        if physics_steps == 0 {
            return Err(errors::config("physics_steps must be at least 1"));
        }
        let mut cg = self.lock_ctrl();
        let mut cmdg = Python::attach(|py| self.sim_cmd.lock_py_attached(py).unwrap_or_else(|p| p.into_inner()));
        let mut wg = world.lock();
        let (c, cmd, w) = (&mut *cg, &mut *cmdg, &mut *wg);
        let h = height.unwrap_or(w.model().standing_height - 0.02);
        let dt = w.config().dt * physics_steps as f64;
        py.detach(|| {
            let state = hilo_tasks::bridge::robot_state(w.sensors());
            let out = c.step(&state, &Command::walk(vx, vy, yaw_rate, h), dt);
            hilo_tasks::bridge::sim_command(&out, cmd);
            w.set_command(cmd)?;
            (0..physics_steps).try_for_each(|_| w.step())
        })
        .map_err(errors::sim)
    }

    /// One control step from raw readings, for driving another simulator (e.g. MuJoCo) or a
    /// robot: IMU quaternion (w, x, y, z), gyro (rad/s, body) and accelerometer (m/s², body,
    /// gravity included: +9.81 up at rest), joint positions and velocities (nj), four foot
    /// contact flags, and optionally the base truth (world position and linear velocity, used
    /// only with `use_truth`). Returns the motor command as a dict of nj-arrays `q_des`,
    /// `qd_des`, `kp`, `kd`, `tau_ff` (τ = kp (q_des − q) + kd (qd_des − q̇) + tau_ff).
    #[pyo3(signature = (time, imu_quaternion, imu_gyro, imu_accel, joint_pos, joint_vel, foot_contact, vx = 0.0, vy = 0.0, yaw_rate = 0.0, height = None, dt = 0.002, base_position = None, base_velocity_world = None))]
    fn compute<'py>(
        &self,
        py: Python<'py>,
        time: f64,
        imu_quaternion: [f64; 4],
        imu_gyro: [f64; 3],
        imu_accel: [f64; 3],
        joint_pos: Vec<f64>,
        joint_vel: Vec<f64>,
        foot_contact: [bool; 4],
        vx: f64,
        vy: f64,
        yaw_rate: f64,
        height: Option<f64>,
        dt: f64,
        base_position: Option<[f64; 3]>,
        base_velocity_world: Option<[f64; 3]>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if joint_pos.len() != self.nj || joint_vel.len() != self.nj {
            return Err(errors::config(format!("joint_pos and joint_vel have lengths {} and {}, expected {} (one per joint)", joint_pos.len(), joint_vel.len(), self.nj)));
        }
        if !(dt > 0.0 && dt <= 0.1) {
            return Err(errors::config(format!("dt {dt} is outside (0, 0.1] s")));
        }
        let truth = match (base_position, base_velocity_world) {
            (Some(p), Some(v)) => Some(BaseTruth { position_world: p.into(), linear_velocity_world: v.into() }),
            (None, None) => None,
            _ => return Err(errors::config("give both base_position and base_velocity_world, or neither")),
        };
        let state = RobotState { time, imu_quaternion, imu_gyro, imu_accel, joint_pos: Joints::from_slice(&joint_pos), joint_vel: Joints::from_slice(&joint_vel), foot_contact, truth };
        let h = height.unwrap_or(self.standing_height - 0.02);
        let out = self.lock_ctrl().step(&state, &Command::walk(vx, vy, yaw_rate, h), dt);
        let d = PyDict::new(py);
        for (k, v) in [("q_des", &out.q_des), ("qd_des", &out.qd_des), ("kp", &out.kp), ("kd", &out.kd), ("tau_ff", &out.tau_ff)] {
            d.set_item(k, numpy::PyArray1::from_slice(py, &v[..self.nj]))?;
        }
        Ok(d)
    }

    /// The estimator's base state: position (m, world), linear velocity (m/s, world).
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.lock_ctrl().estimate();
        let d = PyDict::new(py);
        d.set_item("position", [e.position.x, e.position.y, e.position.z])?;
        d.set_item("velocity", [e.velocity.x, e.velocity.y, e.velocity.z])?;
        Ok(d)
    }
}
