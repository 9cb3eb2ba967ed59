//! Every numeric default of hilo-control, each with the facts.md key it comes from
//! (`/work/shared/reference/facts.md`; source keys FE, CJ, MIT as defined there).

use std::f64::consts::PI;

/// Gravitational acceleration magnitude, m/s². Standard gravity; FE and CJ use 9.8.
pub const GRAVITY: f64 = 9.81;

// ---------------------------------------------------------------------------------------------
// CAJun closed-form clipped GRF (facts §2.3, CJ:src/controllers/qp_torque_optimizer.py)

/// Acceleration weights Q = diag(lin x, y, z, ang x, y, z) (facts §2.3 "Defaults").
pub const CAJUN_ACC_WEIGHT: [f64; 6] = [1.0, 1.0, 10.0, 10.0, 10.0, 1.0];
/// Force regulariser w_f (facts §2.3 "Defaults").
pub const CAJUN_FORCE_REG: f64 = 1e-4;
/// Friction coefficient μ (facts §2.3 "Defaults").
pub const CAJUN_MU: f64 = 0.7;
/// Normal-force bounds [min, max] of a stance foot, N (facts §2.3 "World-frame clip").
pub const CAJUN_FZ_BOUNDS: [f64; 2] = [10.0, 130.0];

// ---------------------------------------------------------------------------------------------
// Convex MPC, FE (A1, thesis ch. 3) column of facts §2.1

/// Horizon length N (facts §2.1, FE row: 10 × 0.025).
pub const MPC_HORIZON: usize = 10;
/// MPC step dt, s (facts §2.1, FE row).
pub const MPC_DT: f64 = 0.025;
/// State weights over (roll, pitch, yaw, x, y, z, ωx, ωy, ωz, vx, vy, vz, g) (facts §2.1, FE row).
pub const MPC_STATE_WEIGHT: [f64; 13] = [1.0, 1.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.1, 0.1, 0.1, 0.0, 0.0];
/// Force weight α (facts §2.1, FE row).
pub const MPC_FORCE_WEIGHT: f64 = 1e-5;
/// Friction coefficient μ of the MPC (facts §2.1, FE row "0.6 controller").
pub const MPC_MU: f64 = 0.6;
/// Normal-force bounds of a planned stance foot as multiples of m·g (facts §2.1, FE row
/// "fz ∈ [0.1mg, 10mg]").
pub const MPC_FZ_BOUNDS_MG: [f64; 2] = [0.1, 10.0];
/// Largest horizon the MPC workspaces support (a capacity, not a published value).
pub const MPC_MAX_HORIZON: usize = 16;

// ---------------------------------------------------------------------------------------------
// Gait presets (facts §3). Offsets per leg FR, FL, RR, RL in radians.

/// A gait preset: (frequency Hz, swing ratio, phase offsets FR, FL, RR, RL in rad).
pub type GaitNumbers = (f64, f64, [f64; 4]);

/// Walk, thesis Table 3.1 (facts §3): 2 Hz, swing 0.3, (0, π, 1.5π, 0.5π). Convention A.
pub const GAIT_WALK: GaitNumbers = (2.0, 0.3, [0.0, PI, 1.5 * PI, 0.5 * PI]);
/// Crawl, FE:src/convex_mpc_controller/gait_configs/crawl.py (facts §3): 1.5 Hz, 0.26,
/// (0, π, π/2, 3π/2). Convention A.
pub const GAIT_CRAWL: GaitNumbers = (1.5, 0.26, [0.0, PI, 0.5 * PI, 1.5 * PI]);
/// Slow trot, thesis Table 3.1 (facts §3): 2 Hz, 0.5, (0, π, π, 0). Convention A.
pub const GAIT_SLOW_TROT: GaitNumbers = (2.0, 0.5, [0.0, PI, PI, 0.0]);
/// Rapid trot, thesis Table 3.1 (facts §3): 4 Hz, 0.5, (0, π, π, 0). Convention A.
pub const GAIT_RAPID_TROT: GaitNumbers = (4.0, 0.5, [0.0, PI, PI, 0.0]);
/// Fly trot, thesis Table 3.1 (facts §3): 4 Hz, 0.6, (0, π, π, 0). Convention A.
pub const GAIT_FLY_TROT: GaitNumbers = (4.0, 0.6, [0.0, PI, PI, 0.0]);
/// Pace: MIT offsets (5, 0, 5, 0)/10 cycles, stance 5/10 (facts §3, cMPC ConvexMPCLocomotion.cpp),
/// i.e. same-side legs together, swing 0.5; frequency 2.5 Hz from the FE generator default
/// (facts §3 "generator default"). Convention A (offsets relative to FR).
pub const GAIT_PACE: GaitNumbers = (2.5, 0.5, [0.0, PI, 0.0, PI]);
/// Pronk, CJ:src/envs/configs/pronk.py (facts §3 convention B): offsets 0, swing 0.5, at the CJ
/// initial frequency 1 Hz. Convention B (stance [0, 0.5), flight [0.5, 1) of the period).
pub const GAIT_PRONK: GaitNumbers = (1.0, 0.5, [0.0, 0.0, 0.0, 0.0]);
/// Bound, CJ:src/envs/configs/bound.py (facts §3 convention B): offsets (0.05, 0.05, −0.40, −0.40)
/// cycles, swing 0.6, at the CJ initial frequency 1 Hz. Convention B: front stance
/// [0.95, 0.35), flight [0.35, 0.40), rear stance [0.40, 0.80), flight [0.80, 0.95).
pub const GAIT_BOUND: GaitNumbers = (1.0, 0.6, [0.1 * PI, 0.1 * PI, -0.8 * PI, -0.8 * PI]);
/// Limits of the stepping frequency, Hz (FE policy range [0.001, 4], facts §3 convention A).
pub const GAIT_FREQUENCY_RANGE: [f64; 2] = [0.001, 4.0];
/// Limits of the swing ratio (FE policy range [0.01, 0.99], facts §3 convention A).
pub const GAIT_SWING_RATIO_RANGE: [f64; 2] = [0.01, 0.99];

// ---------------------------------------------------------------------------------------------
// Whole-body impulse control, MIT WBIC (facts §2.4, MIT:.../Controllers/WBC/WBIC/*)

/// Singular-value threshold of the KinWBC pseudo-inverses (facts §2.4 "SVD pinv threshold 1e-3").
pub const WBC_KIN_PINV_THRESHOLD: f64 = 1e-3;
/// Threshold of the dynamically consistent inverses (JA⁻¹Jᵀ)⁺ (facts §2.4 "threshold 1e-4").
pub const WBC_DYN_PINV_THRESHOLD: f64 = 1e-4;
/// Relaxation weight of the floating-base acceleration δ_fb (facts §2.4 "W_fb 0.1·I₆").
pub const WBC_W_FB: f64 = 0.1;
/// Relaxation weight of the contact forces δ_f (facts §2.4 "W_f I").
pub const WBC_W_F: f64 = 1.0;
/// Friction coefficient of the WBIC QP (facts §2.4 "μ 0.4").
pub const WBC_MU: f64 = 0.4;
/// Normal-force bounds of a contact, N (facts §2.4 "0 ≤ Fz ≤ 1500").
pub const WBC_FZ_BOUNDS: [f64; 2] = [0.0, 1500.0];
/// Task gains (kp 1/s², kd 1/s): body position, body orientation, swing foot (facts §2.4 "Task gains
/// body 100/10, ori 100/10, foot 500/10").
pub const WBC_GAINS_BODY: [f64; 2] = [100.0, 10.0];
/// Orientation task gains (facts §2.4).
pub const WBC_GAINS_ORI: [f64; 2] = [100.0, 10.0];
/// Swing-foot task gains (facts §2.4).
pub const WBC_GAINS_FOOT: [f64; 2] = [500.0, 10.0];
/// Time step of the central difference that gives J̇q̇, s (a numerical choice, not a published value).
pub const WBC_JDOT_EPS: f64 = 1e-6;

// ---------------------------------------------------------------------------------------------
// Tuned in hilo-sim: closed-loop sweep of issue 4 (Go1 and A1, walk 0.3, trot 0.5/1.0/1.5,
// fly trot 2.0/2.5 m/s with the MPC), `cargo run --release -p hilo-tasks --example walk_sweep`;
// the measurements behind each number are in docs/control.md. These are the defaults of
// `ControllerConfig` (via `StanceConfig::tuned`, `SwingConfig::tuned`); the reference values above
// stay the defaults of the individual components.

/// CoM PD velocity gains (x, y, z), 1/s. CAJun's 10 leaves a 20–30 % speed deficit in hilo-sim
/// (slow trot 1 m/s: mean 0.75 m/s); 30 gives mean 0.94 m/s; 50 makes the Go1 rapid trot at
/// 1.5 m/s fall.
pub const TUNED_KD_POS: [f64; 3] = [30.0, 30.0, 10.0];
/// CoM PD orientation gains (roll, pitch, yaw), 1/s² (CAJun 50, 50, 0).
pub const TUNED_KP_ORI: [f64; 3] = [200.0, 200.0, 0.0];
/// CoM PD angular-velocity gains, 1/s (CAJun 10); yaw 30 cuts the yaw-rate lag at a 1 rad/s
/// command from 15 % to 10 %.
pub const TUNED_KD_ORI: [f64; 3] = [20.0, 20.0, 30.0];
/// Clip of the angular acceleration, rad/s² (JC uses ±(50, 50, 20), facts §2.3).
pub const TUNED_ANG_MAX: [f64; 3] = [50.0, 50.0, 30.0];
/// Stance joint kd of the velocity feedback q̇_des = J⁻¹(−v_des − ω_des × p), N·m·s/rad (JC 1).
pub const TUNED_STANCE_KD: f64 = 5.0;
/// Swing joint PD gains (kp N·m/rad, kd N·m·s/rad), between CJ (30, 1) and FE A1 (100, 2):
/// with CJ's the 4 Hz swings lag, the feet land late and the rapid/fly trots fall.
pub const TUNED_SWING_PD: [f64; 2] = [60.0, 2.0];
/// Swing apex clearance, m (CJ 0.1; FE fly trot 0.08, LM/LC 0.08, MIT 0.06).
pub const TUNED_SWING_CLEARANCE: f64 = 0.06;
/// MPC state weights (roll, pitch, yaw, x, y, z, ωx, ωy, ωz, vx, vy, vz, g). FE's (z 10, v 0.1)
/// leaves the fly trot 20–35 % slow; z 20 and v_xy 30 track 2.0/2.5 m/s to < 0.12 m/s RMSE.
pub const TUNED_MPC_STATE_WEIGHT: [f64; 13] = [1.0, 1.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0, 0.1, 30.0, 30.0, 0.1, 0.0];
/// Pronk in place without a policy, tuned in hilo-sim: 3 Hz, swing 0.3, all legs together
/// (convention B). CJ's preset (1 Hz, 0.5) is meant to be modulated by its policy: at 1 Hz the
/// 0.5 s "flight" never leaves the ground (feet on the ground in 100 % of planned swing).
/// Use with a vertical feed-forward of swing / (1 − swing)·g during stance (the mean support
/// over the cycle then equals the weight); see `hilo_tasks::walk::WalkConfig::hop_feedforward`.
pub const TUNED_PRONK_IN_PLACE: GaitNumbers = (3.0, 0.3, [0.0, 0.0, 0.0, 0.0]);
/// Bound in place without a policy, tuned in hilo-sim: CJ's bound offsets (0.05, 0.05, −0.40,
/// −0.40) cycles and swing 0.6 (convention B, the contact modes of facts §3), at 3.5 Hz instead of
/// CJ's initial 1 Hz. Use with the convex MPC and stance joint kd 0 ([`TUNED_BOUND_STANCE_KD`]).
/// At 1 Hz each pair stands alone for 0.4 s, long enough for gravity to tip the trunk about the
/// stance pair (both solvers fall at 2.7–4 s); at 3–4 Hz the MPC bounds for 20 s (MIT's cMPC bound
/// is ~3.8 Hz with the same 0.4 duty).
pub const TUNED_BOUND_IN_PLACE: GaitNumbers = (3.5, 0.6, [0.1 * PI, 0.1 * PI, -0.8 * PI, -0.8 * PI]);
/// Stance joint kd for the bound. The velocity feedback q̇_des = J⁻¹(−v_des − ω_des × p) with
/// ω_des = (0, 0, yaw rate) damps the trunk's pitching relative to the stance feet, which a bound
/// needs (CAJun commands a pitch rate for this term): with kd 5 planned-stance feet are off the
/// ground 40–50 % of the time and the RMSE drift is 0.15–0.18 m/s; with 0 they stay down.
pub const TUNED_BOUND_STANCE_KD: f64 = 0.0;
/// Gain of the controller's planar velocity integrator for the walk and the fly trot, 1/s
/// (`ControllerConfig::with_speed_tracking`, together with rolling-foot odometry). Measured
/// (20 s): walk 0.3 RMSE 0.107/0.102 → 0.080/0.080 (Go1/A1), fly trot 2.5 0.116/0.060 →
/// 0.072/0.059. Not a default: slow trot 1.0 gets worse (0.095/0.097 → 0.109/0.124) and the Go1
/// rapid trot 1.5 falls at 4.6 s.
pub const TUNED_VELOCITY_INTEGRAL_GAIN: f64 = 1.0;

// --- Jump acceleration controller (thesis §4.2.3; no public code, values tuned in hilo-sim on
// the Go1, docs/versatile_jumping.md) ---

/// Half-widths of the feasible CoM box around the stance feet (x, y, yaw frame), m.
pub const JUMP_BOX_HALF_XY: [f64; 2] = [0.15, 0.12];
/// Feasible base heights above the stance feet [min, max], m (Go1 thigh/calf 0.213 m: fully
/// stretched ≈ 0.40 m; a lift-off above 0.36 m loses contact before the end of the push).
pub const JUMP_BOX_Z: [f64; 2] = [0.15, 0.36];
/// Base height of the low preparation pose, m.
pub const JUMP_PREP_HEIGHT: f64 = 0.22;
/// Preparation PD position gains (x, y, z), 1/s².
pub const JUMP_PREP_KP: [f64; 3] = [50.0, 50.0, 100.0];
/// Preparation PD velocity gains (x, y, z, yaw), 1/s.
pub const JUMP_PREP_KD: [f64; 4] = [10.0, 10.0, 20.0, 10.0];
/// Acceleration clip (x, y, z m/s², yaw rad/s²).
pub const JUMP_ACCEL_MAX: [f64; 4] = [20.0, 20.0, 30.0, 40.0];
/// Floor of the stance time left in a = Δv / t, s (one 50 Hz policy step).
pub const JUMP_MIN_TIME: f64 = 0.02;
/// Wind-up of the jump preparation pose: fraction of the box half-width behind the feet,
/// against the planned horizontal lift-off velocity (0: the CoM prepares over the feet; 0.8 is
/// the measured setting of the split-axes variant).
pub const JUMP_WINDUP: f64 = 0.0;
/// Lift-off speed at which the full wind-up applies, m/s.
pub const JUMP_WINDUP_SPEED: f64 = 1.5;

// ---------------------------------------------------------------------------------------------
// LocoMan unified whole-body control (facts §2.4 "LM", LM:wbc/whole_body_controller.py,
// LM:config/config.py)

/// Relaxation weights of the floating-base (torso) acceleration (x, y, z, roll, pitch, yaw)
/// (facts §2.4 LM "W_torso diag(20, 20, 5, 1, 1, 0.2)").
pub const LOCOMAN_W_TORSO: [f64; 6] = [20.0, 20.0, 5.0, 1.0, 1.0, 0.2];
/// Relaxation weight of each contact-force component (facts §2.4 LM "W_foot 1e-5").
pub const LOCOMAN_W_FOOT: f64 = 1e-5;
/// Friction coefficient of the LocoMan WBC QP (facts §2.4 LM "μ 0.6").
pub const LOCOMAN_MU: f64 = 0.6;
/// Task gains kp (1/s²), kd (1/s) of every LocoMan task (facts §2.4 LM "task kp 100, kd 10").
pub const LOCOMAN_TASK_GAINS: [f64; 2] = [100.0, 10.0];
/// Torso kd in the manipulation modes, 1/s (facts §2.4 LM "kd 1 torso in manipulation").
pub const LOCOMAN_TORSO_KD_MANIPULATION: f64 = 1.0;
/// Leg joint PD (kp N·m/rad, kd N·m·s/rad) in the stance and manipulation modes: hilo's, 1.5×
/// LM's default leg gains (locoman.md "default kp (200, 200, 200, …), kd = 0.01·kp"). Measured on
/// Table 8.4 and the square test (docs/locoman.md): LM's "manipulation kp 60 / kd 2" leaves 3.2 mm
/// gripper and 2.5 mm foot MAE; (200, 2) 0.92 / 0.82 mm and a 1.30 mm square (thesis 1.06);
/// (300, 3) 0.91 / 0.64 mm and a 0.97 mm square.
pub const LOCOMAN_LEG_PD_MANIPULATION: [f64; 2] = [300.0, 3.0];
/// Leg joint PD in locomotion. LM uses kp 30 / kd 1 (locoman.md); measured on the LocoMan trot
/// at 0.3 m/s for 4 s (docs/locoman.md): (30, 1) sags 2.2 cm below the commanded height and drifts
/// 14.5 cm sideways, (100, 2) 1.1 cm and 6.4 cm.
pub const LOCOMAN_LEG_PD_LOCOMOTION: [f64; 2] = [100.0, 2.0];
/// Manipulator servo stiffness per joint (m1, m2, m3), N·m/rad: LM's servo position P gains
/// (8, 6, 6)·128 (facts.md ch.8) through the Dynamixel X position loop (e-manual: KPP = gain/128
/// PWM units per encoder pulse; 4096 pulses/rev; PWM limit 885 = stall torque, 1.0 N·m for the
/// XC330-T288 at 12 V): kp = KPP · 4096/2π · 1.0/885. Back-EMF and the loop's own dynamics are
/// left out. (The reference's simulated gains (50, 5, 0.05) of locoman.md are for a simulator
/// without servo friction: with the XL330's 0.0206 N·m dry friction, 0.05 N·m/rad leaves 0.4 rad
/// of deadband on m3.)
pub const LOCOMAN_ARM_KP: [f64; 3] = [8.0 * 4096.0 / std::f64::consts::TAU / 885.0, 6.0 * 4096.0 / std::f64::consts::TAU / 885.0, 6.0 * 4096.0 / std::f64::consts::TAU / 885.0];
/// Manipulator servo damping per joint (m1, m2, m3), N·m·s/rad: LM's D gains (65, 40, 40)·16
/// (KPD = gain/16 PWM units per pulse of error change per 1 ms cycle): kd = KPD · 4096/2π ·
/// 1e-3 · 1.0/885.
pub const LOCOMAN_ARM_KD: [f64; 3] = [65.0 * 4096.0 / std::f64::consts::TAU * 1e-3 / 885.0, 40.0 * 4096.0 / std::f64::consts::TAU * 1e-3 / 885.0, 40.0 * 4096.0 / std::f64::consts::TAU * 1e-3 / 885.0];
/// Jaw servo (kp N·m/rad, kd N·m·s/rad): P gain 6·128, D gain 100·16 (facts.md ch.8), converted
/// as [`LOCOMAN_ARM_KP`] / [`LOCOMAN_ARM_KD`].
pub const LOCOMAN_JAW_PD: [f64; 2] = [6.0 * 4096.0 / std::f64::consts::TAU / 885.0, 100.0 * 4096.0 / std::f64::consts::TAU * 1e-3 / 885.0];
/// Control period of the LocoMan WBC, s (locoman.md "Control loop dt 0.0025 s (400 Hz)").
pub const LOCOMAN_CONTROL_DT: f64 = 0.0025;
/// Servo loop period of the Dynamixel manipulator joints, s (locoman.md "servo loop 200 Hz").
pub const LOCOMAN_SERVO_DT: f64 = 0.005;
/// LocoMan's trot (facts §3 "LocoMan trot", LM:config/config.py): 2 Hz, swing ratio 0.45, offsets
/// (0, π, π, 0) relative to FR. Convention A.
pub const LOCOMAN_TROT: GaitNumbers = (2.0, 0.45, [0.0, PI, PI, 0.0]);
/// LocoMan's swing apex clearance, m (facts §2.5 "LM … 0.08").
pub const LOCOMAN_SWING_CLEARANCE: f64 = 0.08;
/// Clip of LocoMan's Raibert landing offset (x, y), m (facts §2.5 "LM | Raibert | x ±0.15, y ±0.08").
pub const LOCOMAN_RAIBERT_CLIP: [f64; 2] = [0.15, 0.08];
/// Horizontal position gain of the torso while walking, on the integral of the commanded
/// velocity, 1/s² (a hilo addition; the thesis tracks the velocity alone). Measured on the
/// LocoMan trot at 0.3 m/s command (docs/locoman.md): 0 walks at 0.20 m/s; 20 falls within 4 s.
pub const LOCOMAN_WALK_POSITION_GAIN: f64 = 0.0;
