//! The LocoMan low level at 400 Hz: estimator → unified WBC → joint commands.
//!
//! - **Estimation** (Table 8.3): in the modes with fixed contacts the anchored, position-based
//!   estimator ([`AnchoredPoseEstimator`]) gives the full base pose from the IMU and the joints;
//!   in the locomotion modes the base velocity comes from the stance legs and the position is its
//!   integral (velocity-based).
//! - **WBC**: [`UnifiedWbc`] with the mode's task hierarchy.
//! - **Joints**: the legs (Unitree motors, torque mode) get the hybrid command q_des = q + Δq,
//!   q̇_des, τ_ff with the mode's PD gains; the manipulator joints and jaws are position servos
//!   (Dynamixel, 200 Hz): a new position target every [`LocomanConfig::servo_dt`], held between,
//!   no feed-forward torque (the WBC's torque enters as a position offset τ/kp), the servo's own
//!   PD ([`LocomanConfig::arm_kp`]); arm joints that no
//!   task of the mode moves hold [`LocomanController::set_arm_hold`].

use super::layout::LocomanLayout;
use crate::estimator::AnchoredPoseEstimator;
use crate::io::{MotorCommand, RobotState};
use crate::params;
use crate::qp::QpStatus;
use crate::wbc::{DesiredState, Mode, UnifiedWbc, UnifiedWbcConfig};
use hilo_model::{Model, ModelError};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Gains and rates of the LocoMan low level (`Default`: the reference's, [`crate::params`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LocomanConfig {
    /// WBC gains and weights.
    pub wbc: UnifiedWbcConfig,
    /// Leg joint PD (kp, kd) in the stance and manipulation modes.
    pub leg_pd_manipulation: [f64; 2],
    /// Leg joint PD (kp, kd) in the locomotion modes.
    pub leg_pd_locomotion: [f64; 2],
    /// Manipulator servo kp per joint (m1, m2, m3), N·m/rad.
    pub arm_kp: [f64; 3],
    /// Manipulator servo kd per joint, N·m·s/rad.
    pub arm_kd: [f64; 3],
    /// Add the WBC's joint torque to the servo's position target as τ/kp (a position servo takes
    /// no torque; this pre-loads it against gravity and the task accelerations).
    pub servo_torque_offset: bool,
    /// Jaw servo (kp N·m/rad, kd N·m·s/rad); the grip force is set by the servo's torque limit.
    pub jaw_pd: [f64; 2],
    /// Control period, s.
    pub control_dt: f64,
    /// Servo command period, s.
    pub servo_dt: f64,
}

impl Default for LocomanConfig {
    fn default() -> Self {
        LocomanConfig {
            wbc: UnifiedWbcConfig::default(),
            leg_pd_manipulation: params::LOCOMAN_LEG_PD_MANIPULATION,
            leg_pd_locomotion: params::LOCOMAN_LEG_PD_LOCOMOTION,
            arm_kp: params::LOCOMAN_ARM_KP,
            arm_kd: params::LOCOMAN_ARM_KD,
            servo_torque_offset: true,
            jaw_pd: params::LOCOMAN_JAW_PD,
            control_dt: params::LOCOMAN_CONTROL_DT,
            servo_dt: params::LOCOMAN_SERVO_DT,
        }
    }
}

/// The LocoMan low-level controller (module docs).
#[derive(Debug, Clone)]
pub struct LocomanController {
    /// Settings.
    pub config: LocomanConfig,
    model: Model,
    layout: LocomanLayout,
    wbc: UnifiedWbc,
    estimator: AnchoredPoseEstimator,
    mode: Mode,
    q: Vec<f64>,
    v: Vec<f64>,
    cmd: MotorCommand,
    arm_hold: [[f64; 3]; 2],
    leg_hold: [Option<[f64; 3]>; 4],
    jaw_target: [f64; 2],
    servo_clock: f64,
    servo_q: [[f64; 3]; 2],
    status: QpStatus,
}

impl LocomanController {
    /// A controller for `model` (it must have the LocoMan joints and frames, see
    /// [`LocomanLayout::from_model`]).
    pub fn new(model: &Model, config: LocomanConfig) -> Result<Self, ModelError> {
        let layout = LocomanLayout::from_model(model)?;
        let frames = layout.frames;
        let anchors = [frames.feet[0], frames.feet[1], frames.feet[2], frames.feet[3], frames.knees[0], frames.knees[1]];
        let arm_hold = [0, 1].map(|s| layout.arms[s].map(|j| model.default_joint_pos[j]));
        let jaw_target = [0, 1].map(|s| model.default_joint_pos[layout.jaws[s]]);
        Ok(LocomanController {
            config,
            model: model.clone(),
            wbc: UnifiedWbc::new(model, frames, config.wbc),
            estimator: AnchoredPoseEstimator::new(model, &anchors, &rolling_radii(model, &anchors)),
            layout,
            mode: Mode::Stance,
            q: model.standing_configuration(),
            v: vec![0.0; model.nv()],
            cmd: MotorCommand::zeros(model.nj()),
            arm_hold,
            leg_hold: [None; 4],
            jaw_target,
            servo_clock: f64::INFINITY,
            servo_q: arm_hold,
            status: QpStatus::Solved,
        })
    }

    /// The joint and frame layout.
    pub fn layout(&self) -> &LocomanLayout {
        &self.layout
    }
    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The WBC (tasks, forces, torques of the last tick).
    pub fn wbc(&self) -> &UnifiedWbc {
        &self.wbc
    }
    /// The estimated configuration (nq) of the last tick.
    pub fn q_est(&self) -> &[f64] {
        &self.q
    }
    /// The estimated velocity (nv) of the last tick.
    pub fn v_est(&self) -> &[f64] {
        &self.v
    }
    /// QP status of the last tick.
    pub fn status(&self) -> QpStatus {
        self.status
    }

    /// Starts estimation with the base at `position` (world, m; e.g. the pose where the world
    /// frame is defined) and the orientation of the IMU, with `contacts` (four feet, rear knees)
    /// as the anchors.
    pub fn start(&mut self, state: &RobotState, position: Vector3<f64>, contacts: &[bool; 6]) {
        self.fill_q(state, position);
        self.v.fill(0.0);
        self.estimator.anchor(&self.q, contacts);
        self.servo_clock = f64::INFINITY;
    }

    /// Switches to `mode` and sets which contacts are anchored (a contact that turns on is
    /// anchored where the current estimate puts it).
    pub fn set_mode(&mut self, mode: Mode, contacts: &[bool; 6]) {
        self.mode = mode;
        for (i, &c) in contacts.iter().enumerate() {
            self.estimator.set_anchor(i, c, &self.q);
        }
    }

    /// Joint targets (m1, m2, m3) of the arm `side` (0 right, 1 left) whenever no task of the
    /// mode moves it (stowed pose, or a switcher's interpolation).
    pub fn set_arm_hold(&mut self, side: usize, q: [f64; 3]) {
        self.arm_hold[side] = q;
    }

    /// Joint-space hold of leg `leg` (0..4: FR, FL, RR, RL): `Some(q)` drives its three joints
    /// to `q` by the leg PD alone (no WBC feed-forward), overriding the WBC for that leg; `None`
    /// hands it back. For switchers whose support the WBC's point contacts do not model (a calf
    /// lying on the ground at knee and foot).
    pub fn set_leg_hold(&mut self, leg: usize, q: Option<[f64; 3]>) {
        self.leg_hold[leg] = q;
    }

    /// Jaw position target of gripper `side`, rad (the model's jaw convention).
    pub fn set_jaw(&mut self, side: usize, q: f64) {
        self.jaw_target[side] = q;
    }

    fn fill_q(&mut self, state: &RobotState, position: Vector3<f64>) {
        self.q[..3].copy_from_slice(position.as_slice());
        self.q[3..7].copy_from_slice(&state.imu_quaternion);
        self.q[7..].copy_from_slice(&state.joint_pos);
    }

    /// One control tick: estimate, WBC in the current mode towards `desired`, joint commands.
    pub fn tick(&mut self, state: &RobotState, desired: &DesiredState) -> &MotorCommand {
        if !self.mode.fixed_contacts() {
            // velocity-based: anchors follow the feet that are planned in stance and sensed on the
            // ground (re-anchored at touchdown), so the position is the integral of the stance
            // legs' velocity; a foot planned down but still in the air would drag the estimate
            for (i, &c) in desired.contacts.iter().enumerate() {
                let sensed = i >= 4 || state.foot_contact[i];
                self.estimator.set_anchor(i, c && sensed, &self.q);
            }
        }
        let est = self.estimator.update(state.time, state.imu_quaternion, state.imu_gyro, &state.joint_pos, &state.joint_vel);
        let [w, x, y, z] = state.imu_quaternion;
        let rot: Matrix3<f64> = *UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).to_rotation_matrix().matrix();
        let (p, pd) = match est {
            Some(e) => (e.position, e.velocity_world),
            None => {
                // no anchors (flight): dead reckoning with the last velocity
                let pd = rot * Vector3::new(self.v[0], self.v[1], self.v[2]);
                (Vector3::new(self.q[0], self.q[1], self.q[2]) + pd * self.config.control_dt, pd)
            }
        };
        self.fill_q(state, p);
        let vb = rot.transpose() * pd;
        self.v[..3].copy_from_slice(vb.as_slice());
        self.v[3..6].copy_from_slice(&state.imu_gyro);
        self.v[6..].copy_from_slice(&state.joint_vel);

        self.wbc.config = self.config.wbc;
        self.status = self.wbc.step(&self.q, &self.v, self.mode, desired);

        let manip = self.mode.fixed_contacts();
        let [kp_leg, kd_leg] = if manip { self.config.leg_pd_manipulation } else { self.config.leg_pd_locomotion };
        let w = self.wbc.wbic();
        let (dq, qd, tau) = (w.delta_q(), w.qd_cmd(), w.joint_torques());
        for leg in 0..4 {
            for (k, &j) in self.layout.legs[leg].iter().enumerate() {
                let jt = &self.model.joints[j];
                if let Some(hold) = self.leg_hold[leg] {
                    self.cmd.q_des[j] = hold[k].clamp(jt.lower, jt.upper);
                    self.cmd.qd_des[j] = 0.0;
                    self.cmd.tau_ff[j] = 0.0;
                } else {
                    self.cmd.q_des[j] = (state.joint_pos[j] + dq[6 + j]).clamp(jt.lower, jt.upper);
                    self.cmd.qd_des[j] = qd[6 + j];
                    self.cmd.tau_ff[j] = tau[j].clamp(-jt.motor.effort, jt.motor.effort);
                }
                self.cmd.kp[j] = kp_leg;
                self.cmd.kd[j] = kd_leg;
            }
        }
        let arm_in_task = match self.mode {
            Mode::SingleGripper { side } => {
                let mut a = [false; 2];
                a[side.index()] = true;
                a
            }
            Mode::Bimanual => [true; 2],
            // orientation only: the arm's three joints serve it
            Mode::LocoManipulation => [true; 2],
            _ => [false; 2],
        };
        let all_legs_held = self.leg_hold.iter().all(|h| h.is_some());
        // servo targets refresh at the servo rate and hold between
        self.servo_clock += self.config.control_dt;
        if self.servo_clock >= self.config.servo_dt - 1e-9 {
            self.servo_clock = 0.0;
            for s in 0..2 {
                for (k, &j) in self.layout.arms[s].iter().enumerate() {
                    let jt = &self.model.joints[j];
                    let mut target = if arm_in_task[s] { state.joint_pos[j] + dq[6 + j] } else { self.arm_hold[s][k] };
                    // with every leg held in joint space the WBC's motion is not what happens, so
                    // its torques are no pre-load for the arms
                    if self.config.servo_torque_offset && !all_legs_held {
                        target += tau[j].clamp(-jt.motor.effort, jt.motor.effort) / self.config.arm_kp[k];
                    }
                    self.servo_q[s][k] = target.clamp(jt.lower, jt.upper);
                }
            }
        }
        for s in 0..2 {
            for (k, &j) in self.layout.arms[s].iter().enumerate() {
                self.cmd.q_des[j] = self.servo_q[s][k];
                self.cmd.qd_des[j] = 0.0;
                self.cmd.tau_ff[j] = 0.0;
                self.cmd.kp[j] = self.config.arm_kp[k];
                self.cmd.kd[j] = self.config.arm_kd[k];
            }
            let j = self.layout.jaws[s];
            self.cmd.q_des[j] = self.jaw_target[s];
            self.cmd.qd_des[j] = 0.0;
            self.cmd.tau_ff[j] = 0.0;
            self.cmd.kp[j] = self.config.jaw_pd[0];
            self.cmd.kd[j] = self.config.jaw_pd[1];
        }
        &self.cmd
    }
}

/// Radius of the collision sphere centred on each anchor frame (0 if none): the rolling radius of
/// the anchored estimator.
fn rolling_radii(model: &Model, frames: &[usize]) -> Vec<f64> {
    frames
        .iter()
        .map(|&f| {
            let fr = &model.frames[f];
            model
                .collisions
                .iter()
                .find_map(|c| match c.shape {
                    hilo_model::Shape::Sphere { radius } if c.body == fr.body && (c.placement.trans - fr.placement.trans).norm() < 1e-9 => Some(radius),
                    _ => None,
                })
                .unwrap_or(0.0)
        })
        .collect()
}
