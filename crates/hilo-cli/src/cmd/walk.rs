//! `hilo walk`: the low-level controller alone drives a robot in the simulator along a velocity
//! command; prints the locomotion metrics and optionally writes a GIF and plots.

use anyhow::{anyhow, Context, Result};
use clap::Args;
use hilo_control::stance::StanceSolver;
use hilo_model::spatial::Vec3;
use hilo_sim::Terrain;
use hilo_tasks::walk::{gait_by_name, run_walk, use_tuned_in_place_gait, WalkConfig};
use hilo_viz::animation::{Ground, RobotGif};
use std::path::PathBuf;

/// Arguments of `hilo walk`.
#[derive(Args, Debug)]
pub struct WalkArgs {
    #[command(flatten)]
    robot: super::RobotArgs,
    /// Gait: walk, crawl, slow-trot, rapid-trot, fly-trot, pace, pronk, bound.
    #[arg(long, default_value = "slow-trot")]
    gait: String,
    /// Stance solver: closed-form (CAJun clipped least squares), qp (one-step friction-pyramid
    /// QP) or mpc (convex MPC, 10 × 25 ms).
    #[arg(long, default_value = "qp")]
    solver: StanceSolver,
    /// Forward speed command (m/s).
    #[arg(long, default_value_t = 0.5)]
    speed: f64,
    /// Lateral speed command (m/s).
    #[arg(long, default_value_t = 0.0)]
    lateral: f64,
    /// Yaw-rate command (rad/s).
    #[arg(long, default_value_t = 0.0)]
    yaw_rate: f64,
    /// Simulated seconds.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Terrain as a TOML table, e.g. 'type = "stairs"\nstep_height = 0.05\nstep_depth = 0.3'.
    #[arg(long)]
    terrain: Option<String>,
    /// Use the raw preset for pronk and bound (by default their tuned in-place settings).
    #[arg(long)]
    preset_params: bool,
    /// Use the simulator's true base state instead of the state estimator.
    #[arg(long)]
    truth: bool,
    /// Write an animated GIF (30 fps, 640 × 360).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Write a Rerun recording (needs a build with `--features rerun`).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// Write gait-diagram and CoM-trajectory PNGs into this folder.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// Runs the walk.
pub fn run(a: &WalkArgs) -> Result<()> {
    let gait = gait_by_name(&a.gait).ok_or_else(|| anyhow!("unknown gait '{}' (walk, crawl, slow-trot, rapid-trot, fly-trot, pace, pronk, bound)", a.gait))?;
    let terrain = match &a.terrain {
        None => Terrain::Flat { height: 0.0 },
        Some(t) => Terrain::from_toml(&t.replace("\\n", "\n")).with_context(|| "in --terrain")?,
    };
    let solver = a.solver;
    // runs shorter than 8 s are scored after a quarter of their length (default: after 2 s)
    let settle = WalkConfig::default().settle.min(a.seconds / 4.0);
    let model = a.robot.model()?;
    let mut cfg = WalkConfig { robot: a.robot.robot.clone(), model: a.robot.urdf.is_some().then(|| model.clone()), gait, solver, speed: a.speed, lateral: a.lateral, yaw_rate: a.yaw_rate, seconds: a.seconds, settle, terrain: terrain.clone(), use_truth: a.truth, ..WalkConfig::default() };
    if !a.preset_params && use_tuned_in_place_gait(&mut cfg) {
        eprintln!("note: {} uses the tuned in-place settings of docs/control.md (--preset-params for the raw preset)", a.gait);
    }
    let mut gif = match &a.gif {
        Some(p) => Some(RobotGif::create(p, &model, 640, 360, 30.0).with_context(|| format!("cannot create {}", p.display()))?),
        None => None,
    };
    let height = |x: f64, y: f64| terrain.height(x, y);
    let ground = match terrain {
        Terrain::Flat { height: 0.0 } => Ground::Flat,
        _ => Ground::Heights { height: &height, floor: -0.6, tile: 0.05 },
    };
    let mut rrd = super::rrd::Recorder::create(a.rrd.as_deref(), &model)?;
    let (mut contacts, mut com) = (Vec::new(), Vec::new());
    let mut next_gif = 0.0;
    let mut gif_err = None;
    let bar = super::progress::bar((a.seconds * 100.0) as u64, "simulating");
    let report = run_walk(&cfg, Some(0.01), |f| {
        contacts.push(f.contacts.to_vec());
        rrd.log(f.time, &f.q, &f.contacts, &f.foot_forces, f.command_world, f.base_velocity_world);
        com.push((f.time, f.q[0], f.q[1], f.q[2]));
        bar.set_position((f.time * 100.0) as u64);
        let due = f.time + 1e-9 >= next_gif && gif_err.is_none();
        if let (Some(g), true) = (gif.as_mut(), due) {
            let cmd = Vec3::new(f.command_world.x, f.command_world.y, 0.0);
            if let Err(e) = g.push(&f.q, &f.contacts, Some(cmd), &ground) {
                gif_err = Some(e);
            }
            next_gif += 1.0 / 30.0;
        }
    })?;
    bar.finish_and_clear();
    rrd.finish()?;
    if let Some(e) = gif_err {
        return Err(e).context("writing the GIF");
    }
    if let (Some(g), Some(p)) = (gif, &a.gif) {
        let n = g.finish()?;
        eprintln!("wrote {} ({} frames)", p.display(), n);
    }
    if let Some(dir) = &a.plots {
        super::plot::run_plots(dir, &format!("{} {} {:.2} m/s", report.robot, report.gait, a.speed), 0.01, contacts, &com)?;
    }
    if report.speed_rmse.is_nan() {
        eprintln!("warning: the robot fell before the settle window ended: tracking metrics are null (NaN)");
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} {} ({} stance) at {:.2} m/s for {:.1} s: {}; mean speed {:.3} m/s, speed RMSE {:.3} m/s, yaw-rate RMSE {:.3} rad/s, CoT {:.3}, {:.1}x real time",
            report.robot,
            report.gait,
            report.solver,
            a.speed,
            report.duration,
            report.fall_time.map(|t| format!("FELL at {t:.2} s")).unwrap_or_else(|| "no fall".into()),
            report.mean_speed,
            report.speed_rmse,
            report.yaw_rate_rmse,
            report.cost_of_transport,
            report.duration / report.wall_seconds.max(1e-9)
        );
    }
    Ok(())
}
