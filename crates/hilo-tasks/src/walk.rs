//! Controller-only runs: a [`hilo_control::controller::LocomotionController`] drives a robot on
//! the [`EnvCore`] (one [`hilo_sim::World`], the same set-up and inner loop as every task) along a
//! velocity command, and the run is measured the way locomotion papers do (speed tracking RMSE,
//! falls, cost of transport).

use crate::core::{CoreConfig, EnvCore};
use crate::error::TaskError;
use hilo_control::controller::{Command, ControllerConfig};
use hilo_control::gait::{GaitParams, GaitPreset};
use hilo_control::stance::StanceSolver;
use hilo_model::spatial::Vec3;
use hilo_model::rpy::quaternion_wxyz_to_rpy;
use hilo_sim::{SensorNoise, SimError, Terrain};
use serde::Serialize;
use thiserror::Error;

/// Why a run could not be made or completed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum WalkError {
    /// Unknown robot or unsupported model.
    #[error("{0}")]
    Setup(String),
    /// A configuration value out of range.
    #[error("invalid walk config field {field}: {reason}")]
    Invalid {
        /// Field at fault.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The simulation diverged or rejected a command.
    #[error("simulation failed at t = {time:.3} s: {error}")]
    Sim {
        /// Simulated time (s).
        time: f64,
        /// The simulator's error.
        error: SimError,
    },
}

/// A horizontal push on the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Push {
    /// Start time (s).
    pub time: f64,
    /// Duration (s).
    pub duration: f64,
    /// Force on the base, world axes (N).
    pub force: [f64; 3],
}

/// One controller run.
#[derive(Debug, Clone, Serialize)]
pub struct WalkConfig {
    /// Built-in robot name (unused when `model` is set).
    pub robot: String,
    /// A model to run instead of the built-in `robot`, e.g. one imported from URDF.
    #[serde(skip)]
    pub model: Option<hilo_model::Model>,
    /// Gait preset.
    #[serde(skip)]
    pub gait: GaitPreset,
    /// Stance force solver.
    #[serde(skip)]
    pub solver: StanceSolver,
    /// Commanded forward speed (m/s, yaw frame).
    pub speed: f64,
    /// Commanded lateral speed (m/s, yaw frame).
    pub lateral: f64,
    /// Commanded yaw rate (rad/s).
    pub yaw_rate: f64,
    /// Commanded base height (m); the robot's standing height − 0.02 m when `None`.
    pub height: Option<f64>,
    /// Time over which the command ramps from zero (s).
    pub ramp: f64,
    /// Run length (s).
    pub seconds: f64,
    /// Start of the measurement window (s); tracking before it is not scored.
    pub settle: f64,
    /// Physics step (s).
    pub sim_dt: f64,
    /// Controller period (s), a multiple of `sim_dt`.
    pub control_dt: f64,
    /// Terrain.
    #[serde(skip)]
    pub terrain: Terrain,
    /// IMU sensor noise on (MIT simulator magnitudes, facts §1.4).
    pub noise: bool,
    /// Controller uses the simulator's true base position/velocity instead of its estimator.
    pub use_truth: bool,
    /// Optional push.
    pub push: Option<Push>,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Controller settings to start from (`None`: [`ControllerConfig::default`]); `gait`,
    /// `solver` and `use_truth` above always override theirs.
    #[serde(skip)]
    pub controller: Option<ControllerConfig>,
    /// Gait parameters replacing the preset's (`None`: `gait.params()`).
    #[serde(skip)]
    pub gait_params: Option<GaitParams>,
    /// Vertical feed-forward acceleration added while at least two feet are in planned stance,
    /// as a multiple of g (hops: ≈ swing / (1 − swing) supports the flight phases); 0 = none.
    pub hop_feedforward: f64,
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            robot: "go1".into(),
            model: None,
            gait: GaitPreset::SlowTrot,
            solver: StanceSolver::Qp,
            speed: 0.5,
            lateral: 0.0,
            yaw_rate: 0.0,
            height: None,
            ramp: 1.0,
            seconds: 10.0,
            settle: 2.0,
            sim_dt: 0.001,
            control_dt: 0.002,
            terrain: Terrain::Flat { height: 0.0 },
            noise: true,
            use_truth: false,
            push: None,
            seed: 1,
            controller: None,
            gait_params: None,
            hop_feedforward: 0.0,
        }
    }
}

/// What a run measured.
#[derive(Debug, Clone, Serialize)]
pub struct WalkReport {
    /// Robot.
    pub robot: String,
    /// Gait name.
    pub gait: String,
    /// Stance solver name.
    pub solver: String,
    /// Commanded (forward, lateral) speed (m/s) and yaw rate (rad/s).
    pub command: [f64; 3],
    /// Simulated duration actually run (s).
    pub duration: f64,
    /// Whether the robot fell (base below 0.15 m above the terrain or tilted beyond 60°).
    pub fell: bool,
    /// Time of the fall (s).
    pub fall_time: Option<f64>,
    /// Mean forward speed in the measurement window (m/s, yaw frame).
    pub mean_speed: f64,
    /// RMS of (actual − commanded) planar velocity in the yaw frame over the window (m/s).
    pub speed_rmse: f64,
    /// RMS of (actual − commanded) yaw rate over the window (rad/s).
    pub yaw_rate_rmse: f64,
    /// Mean yaw rate over the window (rad/s).
    pub mean_yaw_rate: f64,
    /// Mechanical cost of transport over the window: ∫Σ max(τ·q̇, 0) dt / (m g d).
    pub cost_of_transport: f64,
    /// Horizontal distance travelled in the window (m).
    pub distance: f64,
    /// Mean base height above the terrain in the window (m).
    pub mean_height: f64,
    /// Fraction of planned-swing leg ticks with the foot touching the ground (window).
    pub swing_contact_fraction: f64,
    /// Fraction of planned-stance leg ticks with the foot off the ground (window).
    pub stance_air_fraction: f64,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
}

/// One rendered-frame sample of a run.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Time (s).
    pub time: f64,
    /// Configuration (model convention).
    pub q: Vec<f64>,
    /// Foot contact flags (simulator truth).
    pub contacts: [bool; 4],
    /// Commanded velocity in the world (m/s).
    pub command_world: Vec3,
    /// Actual base velocity in the world (m/s).
    pub base_velocity_world: Vec3,
    /// Foot contact forces on the robot, world (N), leg order.
    pub foot_forces: [Vec3; 4],
}

/// A simulator failure at `time` as [`WalkError::Sim`], anything else as a set-up error.
fn task_error(e: TaskError, time: f64) -> WalkError {
    match e {
        TaskError::Sim(error) => WalkError::Sim { time, error },
        e => WalkError::Setup(e.to_string()),
    }
}

/// Switches `cfg` to the settings under which hilo's controller pronks and bounds in place (the
/// presets' 1 Hz is for a policy that modulates it; alone it falls): pronk 3 Hz with the hop
/// feed-forward, bound 3.5 Hz with the MPC and no stance velocity servo (docs/control.md).
/// Other gaits are left unchanged. Returns whether anything changed.
pub fn use_tuned_in_place_gait(cfg: &mut WalkConfig) -> bool {
    use hilo_control::gait::{GaitConvention, GaitParams};
    use hilo_control::params::{TUNED_BOUND_IN_PLACE, TUNED_BOUND_STANCE_KD, TUNED_PRONK_IN_PLACE};
    let params = |(f, sr, off): (f64, f64, [f64; 4])| GaitParams { frequency_hz: f, swing_ratio: sr, phase_offsets: off, convention: GaitConvention::StartsInStance };
    match cfg.gait {
        GaitPreset::Pronk => {
            let p = params(TUNED_PRONK_IN_PLACE);
            cfg.hop_feedforward = p.swing_ratio / (1.0 - p.swing_ratio);
            cfg.gait_params = Some(p);
            true
        }
        GaitPreset::Bound => {
            let mut cc = cfg.controller.unwrap_or_default();
            cc.stance.kd = TUNED_BOUND_STANCE_KD;
            cfg.controller = Some(cc);
            cfg.gait_params = Some(params(TUNED_BOUND_IN_PLACE));
            cfg.solver = StanceSolver::Mpc;
            true
        }
        _ => false,
    }
}

/// A gait preset by name (walk, crawl, slow-trot, rapid-trot, fly-trot, pace, pronk, bound).
pub fn gait_by_name(name: &str) -> Option<GaitPreset> {
    let n = name.to_ascii_lowercase().replace('_', "-");
    GaitPreset::ALL.into_iter().find(|g| gait_name(*g) == n)
}

/// The CLI name of a gait preset.
pub fn gait_name(g: GaitPreset) -> &'static str {
    match g {
        GaitPreset::Walk => "walk",
        GaitPreset::Crawl => "crawl",
        GaitPreset::SlowTrot => "slow-trot",
        GaitPreset::RapidTrot => "rapid-trot",
        GaitPreset::FlyTrot => "fly-trot",
        GaitPreset::Pace => "pace",
        GaitPreset::Pronk => "pronk",
        GaitPreset::Bound => "bound",
    }
}

fn solver_name(s: StanceSolver) -> &'static str {
    match s {
        StanceSolver::ClosedForm => "closed-form",
        StanceSolver::Qp => "qp",
        StanceSolver::Mpc => "mpc",
    }
}

/// Runs `cfg`; `on_frame` is called every `frame_dt` seconds of simulated time (e.g. 1/30 for a
/// GIF; `None` for no frames).
pub fn run_walk(cfg: &WalkConfig, frame_dt: Option<f64>, mut on_frame: impl FnMut(&Frame)) -> Result<WalkReport, WalkError> {
    let bad = |field: &'static str, reason: String| Err(WalkError::Invalid { field, reason });
    if !(cfg.sim_dt > 0.0 && cfg.sim_dt <= 0.005) {
        return bad("sim_dt", format!("{} is outside (0, 0.005] s", cfg.sim_dt));
    }
    let substeps = (cfg.control_dt / cfg.sim_dt).round() as usize;
    if substeps == 0 || ((substeps as f64) * cfg.sim_dt - cfg.control_dt).abs() > 1e-9 {
        return bad("control_dt", format!("{} is not a positive multiple of sim_dt {}", cfg.control_dt, cfg.sim_dt));
    }
    if !(cfg.seconds > 0.0 && cfg.seconds <= 3600.0) {
        return bad("seconds", format!("{} is outside (0, 3600]", cfg.seconds));
    }
    if !(cfg.settle >= 0.0 && cfg.settle < cfg.seconds) {
        return bad("seconds", format!("{} s leaves nothing to measure after the {} s settle window (run longer than it)", cfg.seconds, cfg.settle));
    }
    if !(cfg.ramp >= 0.0 && cfg.ramp <= 3600.0) || cfg.height.is_some_and(|h| !(h > 0.05 && h < 1.0)) {
        return bad("ramp", format!("ramp {} s must be in [0, 3600] and height {:?} in (0.05, 1) m", cfg.ramp, cfg.height));
    }
    for (field, v) in [("speed", cfg.speed), ("lateral", cfg.lateral), ("yaw_rate", cfg.yaw_rate)] {
        if !v.is_finite() || v.abs() > 5.0 {
            return bad(field, format!("{v} is outside [-5, 5]"));
        }
    }
    let mut ccfg = ControllerConfig { gait: cfg.gait_params.unwrap_or_else(|| cfg.gait.params()), use_truth: cfg.use_truth, ..cfg.controller.unwrap_or_default() };
    ccfg.stance.solver = cfg.solver;
    // MIT simulator IMU noise (facts §1.4): 0.005 acc, 0.005 gyro, 0.003 quat; no joint noise
    let sensor_noise = if cfg.noise { SensorNoise { gyro: 0.005, accel: 0.005, orientation: 0.003, ..SensorNoise::default() } } else { SensorNoise::default() };
    // the model as built (joint damping and friction: hilo walk measures the robot, not a reference sim)
    let core_cfg = CoreConfig { robot: cfg.robot.clone(), joint_dissipation: 1.0, sim_dt: cfg.sim_dt, control_every: substeps, policy_every: 1, sensor_noise, controller: true, ..CoreConfig::default() };
    let core = match &cfg.model {
        Some(m) => EnvCore::with_model(&core_cfg, m.clone(), cfg.terrain.clone(), Some(ccfg)),
        None => EnvCore::new(&core_cfg, cfg.terrain.clone(), Some(ccfg)),
    };
    let mut core = core.map_err(|e| task_error(e, 0.0))?;
    // the noise stream is seeded with `seed` itself (as before the env core), so runs keep their numbers
    core.set_noise_seed(Some(cfg.seed));
    core.reset_standing(cfg.seed, [0.0; 3]).map_err(|e| task_error(e, 0.0))?;
    let model = core.model().clone();
    let height = cfg.height.unwrap_or(model.standing_height - 0.02);
    let p0 = core.world().sensors().base_position;
    let mass = model.total_mass();
    let g = -model.gravity.z;
    let steps = (cfg.seconds / cfg.control_dt).round() as usize;
    let t0 = std::time::Instant::now();
    let (mut n, mut se_v, mut se_w, mut sum_vx, mut sum_w, mut energy) = (0usize, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sum_h, mut swing_ticks, mut swing_touch, mut stance_ticks, mut stance_air) = (0.0, 0usize, 0usize, 0usize, 0usize);
    let mut start_xy: Option<(f64, f64)> = None;
    let mut end_xy = (p0.x, p0.y);
    let mut fall_time = None;
    let mut next_frame = 0.0;
    for k in 0..steps {
        let t = k as f64 * cfg.control_dt;
        let ramp = if cfg.ramp > 0.0 { (t / cfg.ramp).min(1.0) } else { 1.0 };
        let (vx, vy, wz) = (cfg.speed * ramp, cfg.lateral * ramp, cfg.yaw_rate * ramp);
        let sensors = core.world().sensors();
        let yaw = quaternion_wxyz_to_rpy(sensors.base_quaternion).z;
        if let Some(dt) = frame_dt.filter(|_| t + 1e-9 >= next_frame) {
            let (s, c) = yaw.sin_cos();
            let cw = Vec3::new(c * vx - s * vy, s * vx + c * vy, 0.0);
            let contacts = [0, 1, 2, 3].map(|l| sensors.foot_contact.get(l).copied().unwrap_or(false));
            let foot_forces = [0, 1, 2, 3].map(|l| sensors.foot_force.get(l).copied().unwrap_or_else(Vec3::zeros));
            on_frame(&Frame { time: t, q: core.world().q().to_vec(), contacts, command_world: cw, base_velocity_world: sensors.base_linear_velocity_world, foot_forces });
            next_frame += dt;
        }
        let mut command = Command::walk(vx, vy, wz, height);
        let ctrl = core.controller().expect("walk runs the controller");
        if cfg.hop_feedforward != 0.0 && (0..4).filter(|&l| ctrl.gait().leg_phase(l).contact).count() >= 2 {
            command.accel_ff[2] = cfg.hop_feedforward * g;
        }
        let pushing = cfg.push.filter(|p| t >= p.time && t < p.time + p.duration);
        let force = pushing.map(|p| Vec3::new(p.force[0], p.force[1], p.force[2])).unwrap_or_else(Vec3::zeros);
        core.world_mut().set_external_wrench(force, Vec3::zeros());
        let scored = t >= cfg.settle;
        core.control_tick_with(&command, |w| {
            if scored {
                let s = w.sensors();
                energy += s.joint_torque.iter().zip(&s.joint_vel).map(|(tau, qd)| (tau * qd).max(0.0)).sum::<f64>() * cfg.sim_dt;
            }
        })
        .map_err(|e| task_error(e, core.world().time()))?;
        let world = core.world();
        let s = world.sensors();
        let r = hilo_model::config::base_rotation(&world.q()[..7]);
        let ground = cfg.terrain.height(s.base_position.x, s.base_position.y);
        if s.base_position.z - ground < 0.15 || r[(2, 2)] < 0.5 {
            fall_time = Some(world.time());
            break;
        }
        if scored {
            let (sy, cy) = yaw.sin_cos();
            let vw = s.base_linear_velocity_world;
            let (fwd, lat) = (cy * vw.x + sy * vw.y, -sy * vw.x + cy * vw.y);
            let w_world = r * s.base_angular_velocity;
            se_v += (fwd - vx).powi(2) + (lat - vy).powi(2);
            se_w += (w_world.z - wz).powi(2);
            sum_vx += fwd;
            sum_w += w_world.z;
            sum_h += s.base_position.z - ground;
            let planned = core.controller().expect("controller").info().contacts;
            for (l, &c) in planned.iter().enumerate() {
                let touch = s.foot_contact.get(l).copied().unwrap_or(false);
                if c {
                    stance_ticks += 1;
                    stance_air += !touch as usize;
                } else {
                    swing_ticks += 1;
                    swing_touch += touch as usize;
                }
            }
            n += 1;
            start_xy.get_or_insert((s.base_position.x, s.base_position.y));
            end_xy = (s.base_position.x, s.base_position.y);
        }
    }
    // no scored tick (the robot fell inside the settle window): NaN (JSON null), not a perfect 0
    let nf = if n == 0 { f64::NAN } else { n as f64 };
    let distance = start_xy.map(|(x, y)| ((end_xy.0 - x).powi(2) + (end_xy.1 - y).powi(2)).sqrt()).unwrap_or(0.0);
    Ok(WalkReport {
        robot: model.name.clone(),
        gait: gait_name(cfg.gait).into(),
        solver: solver_name(cfg.solver).into(),
        command: [cfg.speed, cfg.lateral, cfg.yaw_rate],
        duration: core.world().time(),
        fell: fall_time.is_some(),
        fall_time,
        mean_speed: sum_vx / nf,
        speed_rmse: (se_v / nf).sqrt(),
        yaw_rate_rmse: (se_w / nf).sqrt(),
        mean_yaw_rate: sum_w / nf,
        cost_of_transport: if distance > 0.05 { energy / (mass * g * distance) } else { f64::NAN },
        distance,
        mean_height: sum_h / nf,
        swing_contact_fraction: swing_touch as f64 / if swing_ticks == 0 { f64::NAN } else { swing_ticks as f64 },
        stance_air_fraction: stance_air as f64 / if stance_ticks == 0 { f64::NAN } else { stance_ticks as f64 },
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}
