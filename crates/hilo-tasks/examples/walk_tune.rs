//! Tuning helper: runs cases with controller settings overridden from the environment.
//! `HILO_TUNE="kd_pos=10,10,10;swing_kp=30;truth=1" walk_tune go1:slow-trot:1.0:qp a1:fly-trot:2:mpc`
//! Keys: kp_pos, kd_pos, kp_ori, kd_ori, lin_min, lin_max, ang_max (3 values); acc_w (6);
//! fz (min,max); mu; stance_kp, stance_kd, vfb (0/1); swing_kp, swing_kd, clearance, rclip (2),
//! zrange (2); mpc_w (13), mpc_alpha, mpc_mu; est (cheap/kalman); truth (0/1); noise (0/1);
//! freq, swing (gait); seconds; height; push (N, lateral at 5 s); yaw (rad/s); wbc (0/1); roll (rolling-foot odometry 0/1);
//! raibert_k (swing k·(v − v_des)); vel_ki, vel_imax (velocity integrator).

use hilo_control::controller::ControllerConfig;
use hilo_control::estimator::EstimatorKind;
use hilo_control::stance::StanceSolver;
use hilo_tasks::walk::{gait_by_name, run_walk, Push, WalkConfig};

fn vals(v: &str) -> Vec<f64> {
    v.split(',').map(|x| x.trim().parse().unwrap_or_else(|_| panic!("bad number {x}"))).collect()
}

fn main() {
    let tune = std::env::var("HILO_TUNE").unwrap_or_default();
    println!("{:<30} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>8} {:>8}", "case", "fell", "v_mean", "v_rmse", "w_rmse", "w_mean", "CoT", "h", "sw_touch", "st_air");
    for case in std::env::args().skip(1) {
        let p: Vec<&str> = case.split(':').collect();
        let gait = gait_by_name(p[1]).expect("gait");
        let speed: f64 = p[2].parse().unwrap();
        let solver = match p.get(3).copied().unwrap_or("qp") {
            "mpc" => StanceSolver::Mpc,
            "cf" => StanceSolver::ClosedForm,
            _ => StanceSolver::Qp,
        };
        let mut c = ControllerConfig::default();
        let mut w = WalkConfig { robot: p[0].into(), gait, solver, speed, seconds: 20.0, ramp: 1.0 + speed, ..WalkConfig::default() };
        let mut gp = gait.params();
        for kv in tune.split(';').filter(|s| !s.trim().is_empty()) {
            let (k, v) = kv.split_once('=').expect("key=value");
            let x = vals_or(v);
            let g = &mut c.stance.gains;
            match k.trim() {
                "kp_pos" => g.kp_pos.copy_from_slice(&x),
                "kd_pos" => g.kd_pos.copy_from_slice(&x),
                "kp_ori" => g.kp_ori.copy_from_slice(&x),
                "kd_ori" => g.kd_ori.copy_from_slice(&x),
                "lin_min" => g.lin_min.copy_from_slice(&x),
                "lin_max" => g.lin_max.copy_from_slice(&x),
                "ang_max" => g.ang_max.copy_from_slice(&x),
                "acc_w" => c.stance.grf.acc_weight.copy_from_slice(&x),
                "fz" => {
                    c.stance.grf.fz_min = x[0];
                    c.stance.grf.fz_max = x[1];
                }
                "mu" => c.stance.grf.mu = x[0],
                "stance_kp" => c.stance.kp = x[0],
                "stance_kd" => c.stance.kd = x[0],
                "vfb" => c.stance.velocity_feedback = x[0] != 0.0,
                "swing_kp" => c.swing.kp = x[0],
                "swing_kd" => c.swing.kd = x[0],
                "clearance" => c.swing.clearance = x[0],
                "rclip" => c.swing.raibert_clip.copy_from_slice(&x),
                "zrange" => c.swing.foot_z_range.copy_from_slice(&x),
                "mpc_w" => c.stance.mpc.state_weight.copy_from_slice(&x),
                "mpc_alpha" => c.stance.mpc.force_weight = x[0],
                "mpc_mu" => c.stance.mpc.mu = x[0],
                "est" => c.estimator = if v.trim() == "cheap" { EstimatorKind::Cheap } else { EstimatorKind::Kalman },
                "trace" => {}
                "roll" => c.rolling_foot_odometry = x[0] != 0.0,
                "wbc" => c.use_wbc = x[0] != 0.0,
                "raibert_k" => c.swing.raibert_gain = x[0],
                "vel_ki" => c.velocity_integral_gain = x[0],
                "vel_imax" => c.velocity_integral_max = x[0],
                "hop" => w.hop_feedforward = x[0],
                "truth" => w.use_truth = x[0] != 0.0,
                "noise" => w.noise = x[0] != 0.0,
                "freq" => gp.frequency_hz = x[0],
                "swing" => gp.swing_ratio = x[0],
                "seconds" => w.seconds = x[0],
                "height" => w.height = Some(x[0]),
                "push" => w.push = Some(Push { time: 5.0, duration: 0.1, force: [0.0, x[0], 0.0] }),
                "yaw" => w.yaw_rate = x[0],
                other => panic!("unknown key {other}"),
            }
        }
        w.controller = Some(c);
        w.gait_params = Some(gp);
        let trace = tune.contains("trace=1");
        let mut frames: Vec<String> = Vec::new();
        let res = run_walk(&w, Some(0.02), |f| {
            let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([f.q[3], f.q[4], f.q[5], f.q[6]]);
            frames.push(format!("t {:.2} xyz ({:.2} {:.2} {:.3}) rpy ({:.2} {:.2} {:.2}) contacts {:?}", f.time, f.q[0], f.q[1], f.q[2], rpy.x, rpy.y, rpy.z, f.contacts));
        });
        if trace {
            for l in frames.iter().rev().take(40).rev() {
                println!("  {l}");
            }
        }
        match res {
            Ok(r) => println!("{:<30} {:>6} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>6.3} {:>8.3} {:>8.3}", case, r.fall_time.map(|t| format!("{t:.1}")).unwrap_or("no".into()), r.mean_speed, r.speed_rmse, r.yaw_rate_rmse, r.mean_yaw_rate, r.cost_of_transport, r.mean_height, r.swing_contact_fraction, r.stance_air_fraction),
            Err(e) => println!("{case:<30} error: {e}"),
        }
    }
}

fn vals_or(v: &str) -> Vec<f64> {
    if v.trim().chars().next().is_some_and(|c| c.is_ascii_alphabetic()) { vec![0.0] } else { vals(v) }
}
