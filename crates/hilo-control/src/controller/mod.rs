//! [`LocomotionController`]: gait + state estimation + swing + stance, one call per control tick
//! (500 Hz in the references, facts §2.7), no heap allocation per step.
//!
//! A step: advance the gait clock by dt → planned contacts and phases → leg kinematics → stance
//! trust (MIT ramp over the planned stance, optionally zeroed by the contact sensors) → estimator
//! update → body state → stance legs: CoM PD + GRF solve (or MPC over the predicted contact
//! schedule), τ_ff = −Jᵀf, q̇_des from the velocity feedback; swing legs: Raibert key points +
//! residual → curve → IK → joint PD targets. Torques are clipped to the motor limits.

use crate::NUM_LEGS;
use crate::estimator::{BaseEstimate, EstimatorInput, EstimatorKind, GroundPlane, KalmanConfig, LinearKalmanFilter, VelocityFilter, VelocityFilterConfig, stance_trust};
use crate::gait::{GaitGenerator, GaitParams, GaitPreset};
use crate::io::{MotorCommand, RobotState};
use crate::legs::{LegsState, Quadruped, QuadrupedError};
use crate::qp::QpStatus;
use crate::stance::{BodyState, BodyTarget, StanceConfig, StanceController, StanceOutput};
use crate::swing::{SwingConfig, SwingController, SwingInput, level_rotation};
use crate::wbc::{Task, Wbic, WbicConfig};
use hilo_model::Model;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3, Vector6};

/// Controller settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ControllerConfig {
    /// Starting gait.
    pub gait: GaitParams,
    /// Estimator.
    pub estimator: EstimatorKind,
    /// Kalman filter noise.
    pub kalman: KalmanConfig,
    /// Cheap filter noise.
    pub cheap: VelocityFilterConfig,
    /// Fraction of stance over which trust ramps up and down (MIT 0.2).
    pub trust_ramp: f64,
    /// Zero the trust of a planned-stance foot whose contact sensor says no contact.
    pub use_contact_sensors: bool,
    /// Use `RobotState::truth` (when present) instead of the estimate for position and velocity.
    pub use_truth: bool,
    /// Swing settings.
    pub swing: SwingConfig,
    /// Stance settings (solver, gains, weights, velocity feedback).
    pub stance: StanceConfig,
    /// Run the whole-body controller ([`crate::wbc`]) after the stance solver: the stance forces
    /// become its reference forces, the swing targets its foot tasks, and its q_des, q̇_des, τ
    /// replace the per-leg commands (stance legs keep the stance kp/kd, swing legs the swing ones).
    pub use_wbc: bool,
    /// Whole-body controller settings (used when `use_wbc`).
    pub wbc: WbicConfig,
    /// What the WBIC body tasks track (used when `use_wbc`).
    pub wbc_body: WbcBody,
    /// Gain k_i of the planar velocity integrator, 1/s (0 = off): the stance solvers and the
    /// velocity feedback track v_des + k_i ∫(v_des − v̂) dt (yaw frame), which removes a steady
    /// speed deficit; the swing Raibert terms keep using v_des.
    pub velocity_integral_gain: f64,
    /// Bound of the integrator's correction |k_i ∫(v_des − v̂) dt| per axis, m/s.
    pub velocity_integral_max: f64,
    /// Leg odometry of the estimators uses the rolling contact point of the foot sphere (the
    /// point `foot_radius` below the foot frame, moving with the calf) instead of the sphere
    /// centre. A rolling sphere's centre moves at ω_calf × r ẑ: at a calf pitch rate ≈ v / leg
    /// length the centre-at-rest assumption underestimates the speed by ≈ r / leg length (7 %
    /// for the 2 cm feet of the Go1/A1, measured 7–8 % in hilo-sim).
    pub rolling_foot_odometry: bool,
    /// Lay the base parallel to the ground under the feet (thesis §7.2.4): the commanded roll
    /// and pitch are added to those of [`crate::estimator::GroundPlane`]'s plane through the
    /// feet's last stance positions.
    pub ground_orientation: bool,
    /// Time constant of the ground-plane low-pass, s.
    pub ground_tau: f64,
    /// Stance impedance stiffness, N/m (0 = off; thesis §7.2.4): each stance foot is pulled
    /// towards where it touched down (world, from the estimate) by τ = Jᵀ K (p_td − p), on top
    /// of the stance torques — a small feedback against foot slip.
    pub stance_impedance: f64,
}

impl Default for ControllerConfig {
    /// Slow trot, Kalman filter, swing and stance tuned in hilo-sim ([`SwingConfig::tuned`],
    /// [`StanceConfig::tuned`]: closed-form stance with velocity feedback).
    fn default() -> Self {
        ControllerConfig {
            gait: GaitPreset::SlowTrot.params(),
            estimator: EstimatorKind::Kalman,
            kalman: KalmanConfig::default(),
            cheap: VelocityFilterConfig::default(),
            trust_ramp: 0.2,
            use_contact_sensors: false,
            use_truth: false,
            swing: SwingConfig::tuned(),
            stance: StanceConfig::tuned(),
            use_wbc: false,
            wbc: WbicConfig::default(),
            wbc_body: WbcBody::Track,
            velocity_integral_gain: 0.0,
            velocity_integral_max: 0.3,
            rolling_foot_odometry: false,
            ground_orientation: false,
            ground_tau: 0.2,
            stance_impedance: 0.0,
        }
    }
}

impl ControllerConfig {
    /// This configuration with rolling-foot odometry and the velocity integrator at
    /// [`crate::params::TUNED_VELOCITY_INTEGRAL_GAIN`]: removes the steady speed deficit of the
    /// walk and the fly trot (see the constant for the figures and where it does not help).
    pub fn with_speed_tracking(self) -> Self {
        ControllerConfig { rolling_foot_odometry: true, velocity_integral_gain: crate::params::TUNED_VELOCITY_INTEGRAL_GAIN, ..self }
    }
}

/// The WBIC body tasks of [`LocomotionController`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WbcBody {
    /// MIT: body orientation (roll/pitch command, current yaw, yaw-rate command) and position
    /// (current x, y, commanded height, commanded velocity) with PD gains
    /// ([`crate::params::WBC_GAINS_ORI`], [`crate::params::WBC_GAINS_BODY`]).
    Track,
    /// The interface of thesis §4.2.2 (versatile jumping): the body accelerations are the stance
    /// controller's reference acceleration (its CoM PD, feed-forward and clips: the jump
    /// controller sets the 3 linear and the yaw accelerations through `Command::accel_ff` and
    /// roll and pitch through `Command::roll_pitch`); the desired pose and velocity are the
    /// current ones, so the tasks carry no extra feedback.
    Acceleration,
}

/// High-level command (what a policy or a joystick sets).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Linear velocity (forward, left) in the yaw-aligned frame, m/s.
    pub velocity: [f64; 2],
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Base height above the ground, m.
    pub height: f64,
    /// Body roll and pitch, rad.
    pub roll_pitch: [f64; 2],
    /// Additive swing-landing residual per leg in the horizontal frame, m.
    pub swing_residual: [[f64; 3]; NUM_LEGS],
    /// Feed-forward body acceleration for the one-step stance solvers (yaw frame; lin, ang).
    pub accel_ff: [f64; 6],
    /// Vertical velocity, m/s, and pitch rate, rad/s, that the stance CoM PD and the velocity
    /// feedback track (JC's v_z and ω_y references, eq. 6.2 and 6.8); 0 for walking.
    pub vertical_velocity_pitch_rate: [f64; 2],
}

impl Command {
    /// Walk at (v_x, v_y) m/s and yaw rate ω rad/s at base height `height` m.
    pub fn walk(vx: f64, vy: f64, yaw_rate: f64, height: f64) -> Self {
        Command { velocity: [vx, vy], yaw_rate, height, roll_pitch: [0.0; 2], swing_residual: [[0.0; 3]; NUM_LEGS], accel_ff: [0.0; 6], vertical_velocity_pitch_rate: [0.0; 2] }
    }
}

/// Diagnostics of the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Planned contacts used.
    pub contacts: [bool; NUM_LEGS],
    /// Stance trust per leg.
    pub trust: [f64; NUM_LEGS],
    /// Body state used (estimate or truth).
    pub body: BodyState,
    /// Stance output (forces, torques, solver status).
    pub stance: StanceOutput,
    /// Number of swing targets pulled into reach.
    pub ik_clamped: usize,
}

/// The composed locomotion controller.
#[derive(Debug, Clone)]
pub struct LocomotionController {
    /// Robot constants.
    pub robot: Quadruped,
    config: ControllerConfig,
    gait: GaitGenerator,
    cheap: VelocityFilter,
    kalman: LinearKalmanFilter,
    swing: SwingController,
    stance: StanceController,
    info: StepInfo,
    initialised: bool,
    wbc: Wbic,
    wbc_q: Vec<f64>,
    wbc_v: Vec<f64>,
    v_int: [f64; 2],
    ground: GroundPlane,
    /// World position of each stance foot at touchdown (None in swing).
    anchors: [Option<Vector3<f64>>; NUM_LEGS],
}

impl LocomotionController {
    /// A controller for `model` (4 legs of the Go1/A1 layout).
    pub fn new(model: &Model, config: ControllerConfig) -> Result<Self, QuadrupedError> {
        let robot = Quadruped::from_model(model)?;
        let p0 = Vector3::new(0.0, 0.0, robot.standing_height);
        let body = BodyState { rot: nalgebra::Matrix3::identity(), omega: Vector3::zeros(), position: p0, velocity: Vector3::zeros() };
        let stance = StanceController::new(&robot, config.stance);
        let out = StanceOutput { forces_base: [Vector3::zeros(); NUM_LEGS], tau: [[0.0; 3]; NUM_LEGS], qd_des: [[0.0; 3]; NUM_LEGS], accel_des: Vector6::zeros(), status: QpStatus::Solved, fallback_used: false, grf_cost: 0.0 };
        Ok(LocomotionController {
            robot,
            config,
            gait: GaitGenerator::new(config.gait),
            cheap: VelocityFilter::new(VelocityFilterConfig { initial_height: robot.standing_height, ..config.cheap }),
            kalman: LinearKalmanFilter::new(config.kalman, p0),
            swing: SwingController::new(config.swing),
            stance,
            info: StepInfo { contacts: [true; NUM_LEGS], trust: [1.0; NUM_LEGS], body, stance: out, ik_clamped: 0 },
            initialised: false,
            wbc: Wbic::new(model, &model.foot_frames(), 2 + NUM_LEGS, config.wbc),
            wbc_q: vec![0.0; model.nq()],
            wbc_v: vec![0.0; model.nv()],
            v_int: [0.0; 2],
            ground: GroundPlane::new(),
            anchors: [None; NUM_LEGS],
        })
    }

    /// Settings in force.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Replaces the settings from the next step on (the stance solver may change; the MPC
    /// horizon and the estimator's noise model stay those the controller was built with). The
    /// gait parameters are applied as by [`LocomotionController::set_gait`].
    pub fn set_config(&mut self, config: ControllerConfig) {
        self.config = config;
        self.stance.config = config.stance;
        self.swing.config = config.swing;
        self.set_gait(config.gait);
    }

    /// The gait generator (phases, planned contacts).
    pub fn gait(&self) -> &GaitGenerator {
        &self.gait
    }

    /// Sets the gait parameters (frequency, swing ratio, offsets) from the next step on, keeping
    /// the gait clock (a policy changes them every policy step).
    pub fn set_gait(&mut self, params: GaitParams) {
        self.config.gait = params;
        self.gait.set_params(params);
    }

    /// Advances only the gait clock by `dt` s (for a baseline that uses the gait schedule
    /// without the controller).
    pub fn advance_gait(&mut self, dt: f64) {
        self.gait.step(dt);
    }

    /// Restart estimation at a base position/velocity (world) and the gait at phase 0.
    pub fn reset(&mut self, position: Vector3<f64>, velocity: Vector3<f64>) {
        self.kalman.reset(position, velocity);
        self.cheap.reset(position, velocity);
        self.gait.reset();
        self.swing = SwingController::new(self.config.swing);
        self.v_int = [0.0; 2];
        self.ground = GroundPlane::new();
        self.anchors = [None; NUM_LEGS];
        self.initialised = true;
    }

    /// Estimate of the active estimator.
    pub fn estimate(&self) -> BaseEstimate {
        match self.config.estimator {
            EstimatorKind::Cheap => self.cheap.estimate(),
            EstimatorKind::Kalman => self.kalman.estimate(),
        }
    }

    /// Diagnostics of the last step.
    pub fn info(&self) -> &StepInfo {
        &self.info
    }

    /// World position of each stance foot at its touchdown, as the stance impedance holds it
    /// (None for swing legs).
    pub fn stance_anchors(&self) -> &[Option<Vector3<f64>>; NUM_LEGS] {
        &self.anchors
    }

    /// The stance controller (MPC access).
    pub fn stance(&self) -> &StanceController {
        &self.stance
    }

    /// The whole-body controller (its last step when `config.use_wbc`).
    pub fn wbc(&self) -> &Wbic {
        &self.wbc
    }

    /// One control tick of `dt` seconds.
    pub fn step(&mut self, s: &RobotState, cmd: &Command, dt: f64) -> MotorCommand {
        let robot = self.robot;
        if !self.initialised {
            let p = s.truth.map(|t| Vector3::from(t.position_world)).unwrap_or(Vector3::new(0.0, 0.0, robot.standing_height));
            let v = s.truth.map(|t| Vector3::from(t.linear_velocity_world)).unwrap_or(Vector3::zeros());
            let (g, cfg) = (self.gait.clone(), self.config);
            self.reset(p, if cfg.use_truth { v } else { Vector3::zeros() });
            self.gait = g;
        }
        // gait
        self.gait.step(dt);
        let gp = *self.gait.params();
        let t_swing = gp.swing_ratio / gp.frequency_hz;
        let t_stance = (1.0 - gp.swing_ratio) / gp.frequency_hz;
        let phases: [_; NUM_LEGS] = std::array::from_fn(|l| self.gait.leg_phase(l));
        let contacts: [bool; NUM_LEGS] = std::array::from_fn(|l| phases[l].contact);
        // kinematics and estimation
        let legs = LegsState::new(&robot, s);
        let trust: [f64; NUM_LEGS] = std::array::from_fn(|l| {
            let t = stance_trust(phases[l].contact, phases[l].progress, self.config.trust_ramp);
            if self.config.use_contact_sensors && !s.foot_contact[l] { 0.0 } else { t }
        });
        let mut input = EstimatorInput::from_legs(&legs, s.imu_accel, trust, robot.gravity, dt);
        if self.config.rolling_foot_odometry && robot.foot_radius > 0.0 {
            // contact point d = −r ẑ_world in the base frame; the calf turns relative to the base
            // at q̇_ab x̂ + (q̇_thigh + q̇_knee) R_x(q_ab) ŷ
            let d = -robot.foot_radius * legs.rot.transpose().column(2).into_owned();
            for l in 0..NUM_LEGS {
                let (q, qd) = (legs.q[l], legs.qd[l]);
                let (sa, ca) = q[0].sin_cos();
                let w_rel = Vector3::new(qd[0], 0.0, 0.0) + (qd[1] + qd[2]) * Vector3::new(0.0, ca, sa);
                input.feet[l] = legs.feet[l] + d;
                input.feet_vel[l] = legs.feet_vel[l] + w_rel.cross(&d);
            }
        }
        match self.config.estimator {
            EstimatorKind::Cheap => self.cheap.update(&input),
            EstimatorKind::Kalman => self.kalman.update(&input),
        }
        let est = self.estimate();
        let (position, velocity) = match (self.config.use_truth, s.truth) {
            (true, Some(t)) => (Vector3::from(t.position_world), Vector3::from(t.linear_velocity_world)),
            _ => (est.position, est.velocity),
        };
        let body = BodyState { rot: legs.rot, omega: legs.omega, position, velocity };
        let yaw = legs.rot[(1, 0)].atan2(legs.rot[(0, 0)]);
        let v_h = hilo_model::rpy::yaw_matrix(yaw).transpose() * velocity;
        // velocity integrator (yaw frame)
        let ki = self.config.velocity_integral_gain;
        if ki > 0.0 {
            let lim = self.config.velocity_integral_max;
            for k in 0..2 {
                self.v_int[k] = (self.v_int[k] + ki * (cmd.velocity[k] - v_h[k]) * dt).clamp(-lim, lim);
            }
        } else {
            self.v_int = [0.0; 2];
        }
        // ground plane through the stance feet (world, from the estimate)
        let feet_world: [Vector3<f64>; NUM_LEGS] = std::array::from_fn(|l| position + legs.rot * legs.feet[l]);
        let mut roll_pitch = cmd.roll_pitch;
        if self.config.ground_orientation {
            self.ground.update(&feet_world, std::array::from_fn(|l| trust[l] > 0.5), dt, self.config.ground_tau);
            let g = self.ground.roll_pitch(yaw);
            roll_pitch = [roll_pitch[0] + g[0], roll_pitch[1] + g[1]];
        }
        for l in 0..NUM_LEGS {
            self.anchors[l] = if contacts[l] { Some(self.anchors[l].unwrap_or(feet_world[l])) } else { None };
        }
        // stance
        let target = BodyTarget {
            velocity: Vector3::new(cmd.velocity[0] + self.v_int[0], cmd.velocity[1] + self.v_int[1], cmd.vertical_velocity_pitch_rate[0]),
            yaw_rate: cmd.yaw_rate,
            pitch_rate: cmd.vertical_velocity_pitch_rate[1],
            height: cmd.height,
            roll_pitch,
            accel_ff: Vector6::from_column_slice(&cmd.accel_ff),
        };
        let schedule = self.gait.predict_contacts(self.stance.mpc().config.horizon, self.stance.mpc().config.dt);
        let out = self.stance.compute(&robot, &legs, &body, &target, contacts, &schedule);
        // swing inputs in the horizontal frame
        let r_level = level_rotation(&legs.rot);
        let w_h = r_level * legs.omega;
        let mut m = MotorCommand::zeros(robot.nj);
        // joints on no leg (arms, grippers) hold the standing pose with the swing gains until a
        // task commands them
        for j in 0..robot.nj {
            m.q_des[j] = robot.standing_joints[j];
            m.kp[j] = self.config.swing.kp;
            m.kd[j] = self.config.swing.kd;
        }
        let mut clamped = 0;
        let mut foot_targets = [(Vector3::zeros(), Vector3::zeros()); NUM_LEGS];
        let sc = self.config.stance;
        let sc_imp = self.config.stance_impedance;
        for l in 0..NUM_LEGS {
            let js = robot.joints[l];
            if contacts[l] {
                self.swing.set_stance(l);
                let kd = if sc.velocity_feedback { sc.kd } else { 0.0 };
                for k in 0..3 {
                    let j = js[k];
                    m.q_des[j] = legs.q[l][k];
                    m.qd_des[j] = out.qd_des[l][k];
                    m.kp[j] = sc.kp;
                    m.kd[j] = kd;
                    m.tau_ff[j] = out.tau[l][k];
                }
                if let (Some(anchor), true) = (self.anchors[l], sc_imp > 0.0) {
                    let err = legs.rot.transpose() * (anchor - position) - legs.feet[l];
                    let tau = legs.jac[l].transpose() * (err * sc_imp);
                    for k in 0..3 {
                        m.tau_ff[js[k]] += tau[k];
                    }
                }
                for k in 0..3 {
                    let j = js[k];
                    m.tau_ff[j] = m.tau_ff[j].clamp(-robot.effort[j], robot.effort[j]);
                }
                // with q̇_des = q̇ when feedback is off, the kd term vanishes anyway
                if !sc.velocity_feedback {
                    for k in 0..3 {
                        m.qd_des[js[k]] = legs.qd[l][k];
                    }
                }
            } else {
                let u = SwingInput {
                    progress: phases[l].progress,
                    swing_duration: t_swing,
                    stance_duration: t_stance,
                    velocity: v_h,
                    omega: w_h,
                    height: cmd.height,
                    residual: Vector3::from(cmd.swing_residual[l]),
                    velocity_des: Vector3::new(cmd.velocity[0], cmd.velocity[1], 0.0),
                };
                let tgt = self.swing.leg_target(&robot, &legs, l, &u);
                clamped += tgt.clamped as usize;
                foot_targets[l] = (tgt.foot, robot.legs[l].jacobian(tgt.q) * Vector3::from(tgt.qd));
                for k in 0..3 {
                    let j = js[k];
                    m.q_des[j] = tgt.q[k];
                    m.qd_des[j] = tgt.qd[k];
                    m.kp[j] = self.config.swing.kp;
                    m.kd[j] = self.config.swing.kd;
                    m.tau_ff[j] = 0.0;
                }
            }
        }
        if self.config.use_wbc {
            self.whole_body(s, cmd, &body, contacts, &out, &foot_targets, &mut m);
        }
        self.info = StepInfo { contacts, trust, body, stance: out, ik_clamped: clamped };
        m
    }

    /// WBIC on top of the stance/swing plan: tasks trunk orientation > trunk position > swing feet
    /// (MIT gains, facts §2.4), reference forces = stance forces in world axes.
    #[allow(clippy::too_many_arguments)]
    fn whole_body(&mut self, s: &RobotState, cmd: &Command, body: &BodyState, contacts: [bool; NUM_LEGS], out: &StanceOutput, foot_targets: &[(Vector3<f64>, Vector3<f64>); NUM_LEGS], m: &mut MotorCommand) {
        use crate::params::{WBC_GAINS_BODY, WBC_GAINS_FOOT, WBC_GAINS_ORI};
        let robot = self.robot;
        self.wbc.config = self.config.wbc;
        let rot = body.rot;
        let [w, x, y, z] = s.imu_quaternion;
        let quat = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let q = &mut self.wbc_q;
        q[..3].copy_from_slice(body.position.as_slice());
        q[3..7].copy_from_slice(&[quat.w, quat.i, quat.j, quat.k]);
        q[7..].copy_from_slice(&s.joint_pos);
        let v = &mut self.wbc_v;
        v[..3].copy_from_slice((rot.transpose() * body.velocity).as_slice());
        v[3..6].copy_from_slice(&s.imu_gyro);
        v[6..].copy_from_slice(&s.joint_vel);
        let yaw = rot[(1, 0)].atan2(rot[(0, 0)]);
        let r_des: Matrix3<f64> = *Rotation3::from_euler_angles(cmd.roll_pitch[0], cmd.roll_pitch[1], yaw).matrix();
        let r_yaw = hilo_model::rpy::yaw_matrix(yaw);
        let feet = self.wbc.model().legs.iter().map(|l| l.foot_frame);
        let mut tasks = [Task::position(0, Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), 0.0, 0.0); 2 + NUM_LEGS];
        match self.config.wbc_body {
            WbcBody::Track => {
                tasks[0] = Task::orientation(0, r_des, Vector3::new(0.0, 0.0, cmd.yaw_rate), Vector3::zeros(), WBC_GAINS_ORI[0], WBC_GAINS_ORI[1]);
                let p_des = Vector3::new(body.position.x, body.position.y, cmd.height);
                tasks[1] = Task::position(0, p_des, r_yaw * Vector3::new(cmd.velocity[0], cmd.velocity[1], 0.0), Vector3::zeros(), WBC_GAINS_BODY[0], WBC_GAINS_BODY[1]);
            }
            WbcBody::Acceleration => {
                // the stance's accel_des: linear in the yaw frame, angular in the level frame
                let a = out.accel_des;
                let omega_world = rot * body.omega;
                tasks[0] = Task::orientation(0, rot, omega_world, r_yaw * Vector3::new(a[3], a[4], a[5]), 0.0, 0.0);
                tasks[1] = Task::position(0, body.position, body.velocity, r_yaw * Vector3::new(a[0], a[1], a[2]), 0.0, 0.0);
            }
        }
        let mut nt = 2;
        for (l, frame) in feet.enumerate() {
            if !contacts[l] {
                let (p_b, v_b) = foot_targets[l];
                tasks[nt] = Task::position(frame, body.position + rot * p_b, body.velocity + rot * v_b, Vector3::zeros(), WBC_GAINS_FOOT[0], WBC_GAINS_FOOT[1]);
                nt += 1;
            }
        }
        let forces: [Vector3<f64>; NUM_LEGS] = std::array::from_fn(|l| if contacts[l] { rot * out.forces_base[l] } else { Vector3::zeros() });
        self.wbc.step(&self.wbc_q, &self.wbc_v, &contacts, &forces, &tasks[..nt]);
        let dq = self.wbc.delta_q();
        let qd = self.wbc.qd_cmd();
        let tau = self.wbc.joint_torques();
        for l in 0..NUM_LEGS {
            for j in robot.joints[l] {
                m.q_des[j] = (s.joint_pos[j] + dq[6 + j]).clamp(robot.lower[j], robot.upper[j]);
                m.qd_des[j] = qd[6 + j];
                m.tau_ff[j] = tau[j].clamp(-robot.effort[j], robot.effort[j]);
            }
        }
    }
}

#[cfg(test)]
mod tests;
