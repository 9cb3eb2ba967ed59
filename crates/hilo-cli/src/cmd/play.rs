//! `hilo play --task TASK --checkpoint DIR`: runs a trained policy and renders it (GIF).

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use hilo_model::spatial::Vec3;
use hilo_tasks::gait_transition::train::load_policy;
use hilo_tasks::gait_transition::{run_episode, GaitTransitionEnv};
use hilo_viz::animation::{Ground, RobotGif};
use std::path::PathBuf;

/// Tasks with a playable policy.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PlayTask {
    /// Learned gait transitions over the convex MPC (thesis ch. 3).
    GaitTransition,
    /// CAJun continuous jumping (thesis ch. 5); default checkpoint checkpoints/cajun/pronk.
    Cajun,
}

/// Arguments of `hilo play`.
#[derive(Args, Debug)]
pub struct PlayArgs {
    /// Task of the policy.
    #[arg(long, value_enum, default_value = "gait-transition")]
    task: PlayTask,
    /// Checkpoint folder (or file stem) written by `hilo train`.
    #[arg(long, default_value = "checkpoints/gait_transition")]
    checkpoint: PathBuf,
    /// Simulated seconds (at most the task's episode).
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Write an animated GIF (30 fps, 640 × 360).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Write gait-diagram and CoM-trajectory PNGs into this folder.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Write a Rerun recording (needs a build with `--features rerun`).
    #[arg(long)]
    rrd: Option<PathBuf>,
    /// cajun: commanded jump distance, m.
    #[arg(long, default_value_t = 1.0)]
    distance: f64,
    /// cajun: put a gap of this width (m) ahead of the start (see --gap-at).
    #[arg(long)]
    gap: Option<f64>,
    /// cajun: distance from the start to the gap's near edge, m (a blind policy's footholds
    /// depend on it; `hilo eval cajun` lists which starts cross which widths).
    #[arg(long, default_value_t = 1.5)]
    gap_at: f64,
}

/// `path`, or the same path under the source tree when run from elsewhere (the defaults are
/// relative to the repository root).
fn checkpoint_path(path: &std::path::Path) -> PathBuf {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(path);
    if path.exists() || !repo.exists() { path.to_path_buf() } else { repo }
}

/// Runs the policy.
pub fn run(a: &PlayArgs) -> Result<()> {
    if !(a.seconds > 0.0 && a.seconds <= 600.0) {
        bail!("--seconds {} is outside (0, 600]", a.seconds);
    }
    match a.task {
        PlayTask::Cajun => play_cajun(a)?,
        PlayTask::GaitTransition => {
            let ckpt = checkpoint_path(&a.checkpoint);
            let p = load_policy(&ckpt).map_err(|e| anyhow!(e)).context("hilo play needs a checkpoint from `hilo train gait-transition` (a pretrained one is in checkpoints/gait_transition)")?;
            let mut env = GaitTransitionEnv::new(p.meta.env.clone()).map_err(|e| anyhow!(e))?;
            let policy_dt = env.cfg.control_dt * env.cfg.policy_every as f64;
            env.cfg.episode_steps = env.cfg.episode_steps.min((a.seconds / policy_dt).round().max(1.0) as usize);
            env.frame_every = Some(1.0 / 30.0);
            let model = env.model().clone();
            let mut gif = match &a.gif {
                Some(path) => Some(RobotGif::create(path, &model, 640, 360, 30.0).with_context(|| format!("cannot create {}", path.display()))?),
                None => None,
            };
            let mut rrd = super::rrd::Recorder::create(a.rrd.as_deref(), &model)?;
            let bar = super::progress::bar(env.cfg.episode_steps as u64, "playing");
            let mut err = None;
            let mut speed = Vec::new();
            let (mut contacts, mut com) = (Vec::new(), Vec::new());
            let (summary, _) = run_episode(&mut env, &p.meta.policy, &p.params, p.norm.as_ref(), 7, |e, g, _| {
                bar.inc(1);
                speed.push((e.time(), e.last.v, g.frequency_hz));
                for (k, f) in e.frames.iter().enumerate() {
                    contacts.push(f.contacts.to_vec());
                    com.push((f.time, f.q[0], f.q[1], f.q[2]));
                    let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy([f.q[3], f.q[4], f.q[5], f.q[6]]).z;
                    let cmd = Vec3::new(yaw.cos() * f.v_des, yaw.sin() * f.v_des, 0.0);
                    // actual velocity: finite difference to the next frame (the policy step's mean at the last)
                    let v = e.frames.get(k + 1).map(|n| Vec3::new(n.q[0] - f.q[0], n.q[1] - f.q[1], 0.0) / (n.time - f.time).max(1e-9)).unwrap_or_else(|| Vec3::new(yaw.cos() * e.last.v, yaw.sin() * e.last.v, 0.0));
                    rrd.log(f.time, &f.q, &f.contacts, &[], cmd, v);
                    if let (Some(w), None) = (gif.as_mut(), &err) {
                        err = w.push(&f.q, &f.contacts, Some(cmd), &Ground::Flat).err();
                    }
                }
            });
            bar.finish_and_clear();
            rrd.finish()?;
            if let Some(e) = err {
                return Err(e).context("writing the GIF");
            }
            if let (Some(w), Some(path)) = (gif, &a.gif) {
                let n = w.finish()?;
                eprintln!("wrote {} ({n} frames)", path.display());
            }
            if let Some(dir) = &a.plots {
                super::plot::run_plots(dir, &format!("{} learned gait transitions", model.name), 1.0 / 30.0, contacts, &com)?;
            }
            let last = speed.last().copied().unwrap_or((0.0, 0.0, 0.0));
            println!(
                "gait-transition policy ({}), {:.1} s: return {:.0}, {}, final speed {:.2} m/s at {:.2} Hz stepping",
                model.name,
                env.time(),
                summary.ret,
                if summary.fell { "FELL" } else { "no fall" },
                last.1,
                last.2
            );
        }
    }
    Ok(())
}

/// `hilo play --task cajun`: one episode of a CAJun policy at a fixed distance command.
fn play_cajun(a: &PlayArgs) -> Result<()> {
    use hilo_learn::policy::PolicyInference;
    use hilo_sim::Terrain;
    use hilo_tasks::cajun::{eval::load_policy, CajunConfig, CajunEnv};
    if !(a.distance > 0.0 && a.distance < 5.0) {
        bail!("--distance {} is outside (0, 5) m", a.distance);
    }
    let dir = if a.checkpoint.as_path() == std::path::Path::new("checkpoints/gait_transition") { PathBuf::from("checkpoints/cajun/pronk") } else { a.checkpoint.clone() };
    let dir = checkpoint_path(&dir);
    let p = load_policy(&dir).map_err(|e| anyhow!(e)).context("hilo play --task cajun needs a `hilo train cajun` folder (pretrained: checkpoints/cajun/pronk, checkpoints/cajun/bound)")?;
    let terrain = match a.gap {
        Some(w) if !(w > 0.0 && w < 3.0) => bail!("--gap {w} is outside (0, 3) m"),
        Some(_) if !(a.gap_at > 0.3 && a.gap_at < 20.0) => bail!("--gap-at {} is outside (0.3, 20) m", a.gap_at),
        Some(w) => Terrain::Gap { start_x: a.gap_at, width: w, depth: 0.4 },
        None => Terrain::Flat { height: 0.0 },
    };
    let cfg = CajunConfig { distance_schedule: vec![a.distance], max_jumps: 1000, episode_seconds: a.seconds, randomization: Default::default(), ..p.info.env.clone() };
    let mut env = CajunEnv::new(cfg, terrain.clone(), 1).map_err(|e| anyhow!(e))?;
    let model = env.model().clone();
    let mut gif = match &a.gif {
        Some(path) => Some(RobotGif::create(path, &model, 640, 360, 30.0).with_context(|| format!("cannot create {}", path.display()))?),
        None => None,
    };
    let mut rrd = super::rrd::Recorder::create(a.rrd.as_deref(), &model)?;
    let height = |x: f64, y: f64| terrain.height(x, y);
    let ground = if a.gap.is_some() { Ground::Heights { height: &height, floor: -0.6, tile: 0.05 } } else { Ground::Flat };
    let mut inf = PolicyInference::new(&p.ac, 1);
    let policy_dt = env.cfg.control_dt * env.cfg.policy_every as f64;
    let steps = (a.seconds / policy_dt).round().max(1.0) as usize;
    let bar = super::progress::bar(steps as u64, "playing");
    let (mut contacts, mut com) = (Vec::new(), Vec::new());
    let x0 = env.world().sensors().base_position.x;
    let (mut next_frame, mut ended) = (0.0, None);
    for _ in 0..steps {
        let act = inf.act(&p.ac, env.obs(), 1).to_vec();
        let out = *env.step_policy(&act);
        bar.inc(1);
        let t = env.world().time();
        let s = env.world().sensors();
        let q = env.world().q().to_vec();
        let c = s.foot_contact.clone();
        let v = s.base_linear_velocity_world;
        let yaw = hilo_model::rpy::quaternion_wxyz_to_rpy(s.base_quaternion).z;
        // the arrow is the commanded jump: `distance` ahead along the heading
        let cmd = Vec3::new(yaw.cos(), yaw.sin(), 0.0) * a.distance;
        rrd.log(t, &q, &c, &[], cmd, Vec3::new(v.x, v.y, v.z));
        if t + 1e-9 >= next_frame {
            next_frame += 1.0 / 30.0;
            contacts.push(c.clone());
            com.push((t, q[0], q[1], q[2]));
            if let Some(w) = gif.as_mut() {
                w.push(&q, &c, Some(cmd), &ground).context("writing the GIF")?;
            }
        }
        if out.end.is_some() {
            ended = out.end;
            break;
        }
    }
    bar.finish_and_clear();
    rrd.finish()?;
    if let (Some(w), Some(path)) = (gif, &a.gif) {
        let n = w.finish()?;
        eprintln!("wrote {} ({n} frames)", path.display());
    }
    if let Some(dir) = &a.plots {
        super::plot::run_plots(dir, &format!("{} CAJun {}", model.name, p.info.env.gait.name()), 1.0 / 30.0, contacts, &com)?;
    }
    let x = env.world().sensors().base_position.x;
    println!(
        "cajun {} policy ({}), {:.1} s at a {:.2} m command: {} jumps, {:.2} m forward{}",
        p.info.env.gait.name(),
        model.name,
        env.world().time(),
        a.distance,
        env.jumps(),
        x - x0,
        ended.map(|e| format!(", ended {e:?}")).unwrap_or_default()
    );
    Ok(())
}
