//! `hilo bench ...`: release-mode timings, printed as a table or JSON.

use crate::timing::median_us;
use anyhow::Result;
use clap::{Args, Subcommand};
use hilo_model::config::{random_configuration, random_vector, SplitMix64};
use hilo_model::{aba, crba, forward_kinematics, frame_jacobian, rnea, Data, ReferenceFrame};
use nalgebra::DMatrix;
use serde::Serialize;
use std::hint::black_box;

/// Arguments of `hilo bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand, Debug)]
enum BenchWhat {
    /// Rigid-body dynamics: FK + foot Jacobians, RNEA, CRBA, ABA (median µs per call).
    Dynamics {
        #[command(flatten)]
        robot: super::RobotArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Number of timing batches (the median is reported).
        #[arg(long, default_value_t = 51)]
        batches: usize,
    },
    /// Simulator: physics steps per second (stand, trot, pronk or trot_rough scenario, N threads).
    Sim {
        #[command(flatten)]
        robot: super::RobotArgs,
        /// Scenario: stand (PD hold), trot (gait-like periodic PD command, contacts changing),
        /// pronk (all legs crouch and kick together: flight phases and four-foot impacts, the
        /// CAJun jump's pattern) or trot_rough (trot on 5 cm rough ground).
        #[arg(long, default_value = "trot")]
        scenario: String,
        /// Constraint-solver sweep budget (default: the simulator's, 30).
        #[arg(long)]
        iterations: Option<usize>,
        /// Constraint-solver early-exit tolerance on the largest impulse change per sweep, N·s
        /// (default: the simulator's, 1e-7).
        #[arg(long)]
        tolerance: Option<f64>,
        /// Worker threads (one world per thread unless --worlds is given).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Number of worlds.
        #[arg(long)]
        worlds: Option<usize>,
        /// Timed steps per world.
        #[arg(long, default_value_t = 20_000)]
        steps: usize,
        /// Physics time step (s).
        #[arg(long, default_value_t = 0.002)]
        dt: f64,
        /// Print JSON instead of a line.
        #[arg(long)]
        json: bool,
    },
    /// Learning: PPO update throughput and batched inference vs plain matmul FLOP rate.
    Learn {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// PPO minibatch size.
        #[arg(long, default_value_t = 24_576)]
        minibatch: usize,
    },
    /// Depth camera: one 48 x 16 frame (the chapter-6 camera) per terrain of the perceptive
    /// jumping grid at its top level, exact ray casts vs 2 cm marching (median µs per frame).
    Camera {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Number of timing batches (the median is reported).
        #[arg(long, default_value_t = 51)]
        batches: usize,
    },
    /// Low-level control: closed-form GRF, GRF QP, convex MPC N=10 stand/trot/pronk/bound, WBC,
    /// controller steps (median µs).
    Control {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Also write the MPC (stand, trot, pronk, bound) and GRF QPs exactly as hilo's solver
        /// receives them, one `hilo-qp-dump/1` JSON file per problem (schema in
        /// crates/hilo-control/BENCH.md), with hilo's solution and solve times.
        #[arg(long, value_name = "DIR")]
        dump_qp: Option<std::path::PathBuf>,
        /// Timed batches per case (the median batch mean is reported).
        #[arg(long, default_value_t = 51)]
        samples: usize,
        /// Calls per batch.
        #[arg(long, default_value_t = 20)]
        batch: usize,
        /// Untimed warm-up calls per case.
        #[arg(long, default_value_t = 200)]
        warmup: usize,
    },
}

/// Result of `hilo bench dynamics`.
#[derive(Serialize, Debug)]
pub struct DynamicsBench {
    /// Robot name.
    pub robot: String,
    /// `release` or `debug` (debug timings are meaningless).
    pub profile: &'static str,
    /// Forward kinematics of all frames plus the 6×nv world Jacobian of every foot (µs).
    pub fk_foot_jacobians_us: f64,
    /// Inverse dynamics (µs).
    pub rnea_us: f64,
    /// Mass matrix (µs).
    pub crba_us: f64,
    /// Forward dynamics (µs).
    pub aba_us: f64,
    /// Number of distinct random states cycled through.
    pub states: usize,
}

/// Runs a benchmark.
pub fn run(a: &BenchArgs) -> Result<()> {
    match &a.what {
        BenchWhat::Dynamics { robot, json, batches } => {
            if !(1..=100_000).contains(batches) {
                anyhow::bail!("--batches {batches} is outside [1, 100000]");
            }
            let r = bench_dynamics(robot, *batches)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!("hilo bench dynamics ({}, {} build), median µs per call:", r.robot, r.profile);
                println!("  FK + foot Jacobians {:>8.3}", r.fk_foot_jacobians_us);
                println!("  RNEA                {:>8.3}", r.rnea_us);
                println!("  CRBA                {:>8.3}", r.crba_us);
                println!("  ABA                 {:>8.3}", r.aba_us);
            }
            Ok(())
        }
        BenchWhat::Sim { robot, scenario, iterations, tolerance, threads, worlds, steps, dt, json } => {
            if !(1..=1024).contains(threads) || !(1..=1_000_000_000).contains(steps) || worlds.is_some_and(|w| !(1..=1_000_000).contains(&w)) {
                anyhow::bail!("--threads {threads} must be in [1, 1024], --steps {steps} in [1, 1e9], --worlds {} in [1, 1e6]", worlds.map_or("unset".into(), |w| w.to_string()));
            }
            let scenario: hilo_sim::Scenario = scenario.parse()?;
            if iterations.is_some_and(|i| i == 0) || tolerance.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
                anyhow::bail!("--iterations must be >= 1 and --tolerance finite and >= 0 (got {iterations:?}, {tolerance:?})");
            }
            let opts = hilo_sim::SimBenchOptions {
                robot: robot.robot.clone(),
                scenario,
                threads: *threads,
                worlds: *worlds,
                steps: *steps,
                dt: *dt,
                iterations: *iterations,
                tolerance: *tolerance,
                ..Default::default()
            };
            let r = match &robot.urdf {
                Some(_) => hilo_sim::bench_sim_model(&opts, robot.model()?)?,
                None => hilo_sim::bench_sim(&opts)?,
            };
            if *json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "hilo bench sim ({} build): {} {:?}, {} thread(s), {} world(s), dt {} s: {:.0} steps/s ({:.1} contacts/step, {:.1} solver sweeps/step, {:.0} % of steps in flight, {} diverged)",
                    profile(),
                    r.robot,
                    r.scenario,
                    r.threads,
                    r.worlds,
                    r.dt,
                    r.steps_per_second,
                    r.mean_contacts,
                    r.mean_sweeps,
                    100.0 * r.flight_fraction,
                    r.diverged
                );
            }
            Ok(())
        }
        BenchWhat::Learn { json, minibatch } => {
            if !(1..=1 << 22).contains(minibatch) {
                anyhow::bail!("--minibatch {minibatch} is outside [1, 4194304]");
            }
            let cfg = hilo_learn::bench::LearnBenchConfig { minibatch: *minibatch, ..Default::default() };
            let r = hilo_learn::bench::bench_learn(&cfg);
            if *json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!("hilo bench learn ({} build, minibatch {}, {} rayon threads):", profile(), minibatch, r.rayon_threads);
                println!("  {:<16} {:>12} {:>12} {:>12} {:>8} {:>14}", "hidden", "samples/s", "upd GFLOP/s", "mm GFLOP/s", "ratio", "infer µs/env");
                for n in &r.nets {
                    println!(
                        "  {:<16} {:>12.0} {:>12.1} {:>12.1} {:>8.2} {:>14.3}",
                        format!("{:?}", n.hidden),
                        n.update_samples_per_s,
                        n.update_gflops,
                        n.matmul_gflops,
                        n.update_vs_matmul,
                        n.inference_us_per_env
                    );
                }
            }
            Ok(())
        }
        BenchWhat::Camera { json, batches } => {
            if !(1..=100_000).contains(batches) {
                anyhow::bail!("--batches {batches} is outside [1, 100000]");
            }
            let rows = bench_camera(*batches);
            if *json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                println!("depth frame 48 x 16 rays ({}), median µs per frame:", if cfg!(debug_assertions) { "debug" } else { "release" });
                for r in &rows {
                    println!("  {:<16} exact {:>7.1}   marching 2 cm {:>8.1}   ({:.1}x)", r.terrain, r.exact_us, r.marching_us, r.marching_us / r.exact_us);
                }
            }
            Ok(())
        }
        BenchWhat::Control { json, dump_qp, samples, batch, warmup } => {
            if !(1..=100_000).contains(samples) || !(1..=100_000).contains(batch) || *warmup > 1_000_000 {
                anyhow::bail!("--samples {samples} and --batch {batch} must be in [1, 100000], --warmup {warmup} in [0, 1000000]");
            }
            let opts = hilo_control::bench::BenchOptions { samples: *samples, batch: *batch, warmup: *warmup };
            let r = hilo_control::bench::bench_control(&opts);
            let mut value = serde_json::to_value(&r)?;
            if let Some(dir) = dump_qp {
                let files = write_qp_dumps(dir, &opts)?;
                value["qp_dumps"] = serde_json::to_value(&files)?;
            }
            if *json {
                println!("{}", serde_json::to_string_pretty(&value)?);
            } else {
                println!("hilo bench control ({} build), median µs per call:", profile());
                print_cases(&value);
                if let Some(files) = value.get("qp_dumps").and_then(|f| f.as_array()) {
                    println!("QP dumps (QpSolver::solve on the dumped buffers, median µs):");
                    println!("  {:<26} {:>4} {:>5} {:>7} {:>10} {:>10}  file", "problem", "n", "rows", "active", "warm", "cold");
                    for f in files {
                        println!(
                            "  {:<26} {:>4} {:>5} {:>7} {:>10.3} {:>10.3}  {}",
                            f["name"].as_str().unwrap_or("?"),
                            f["n"].as_u64().unwrap_or(0),
                            f["m_in"].as_u64().unwrap_or(0),
                            f["active"].as_u64().unwrap_or(0),
                            f["warm_median_us"].as_f64().unwrap_or(f64::NAN),
                            f["cold_median_us"].as_f64().unwrap_or(f64::NAN),
                            f["file"].as_str().unwrap_or("?")
                        );
                    }
                }
            }
            Ok(())
        }
    }
}

/// One written QP dump, as listed in `hilo bench control --dump-qp DIR --json` (`qp_dumps`).
#[derive(Serialize, Debug)]
struct DumpedQp {
    name: String,
    file: String,
    n: usize,
    m_in: usize,
    active: usize,
    warm_median_us: f64,
    cold_median_us: f64,
}

/// Writes `DIR/<name>.json` for every problem of [`hilo_control::bench::qp_dumps`].
fn write_qp_dumps(dir: &std::path::Path, opts: &hilo_control::bench::BenchOptions) -> Result<Vec<DumpedQp>> {
    use anyhow::Context;
    std::fs::create_dir_all(dir).with_context(|| format!("--dump-qp: cannot create {}", dir.display()))?;
    let mut out = Vec::new();
    for d in hilo_control::bench::qp_dumps(opts) {
        let path = dir.join(format!("{}.json", d.name));
        let text = serde_json::to_string(&d)?;
        std::fs::write(&path, text).with_context(|| format!("--dump-qp: cannot write {}", path.display()))?;
        out.push(DumpedQp {
            name: d.name.clone(),
            file: path.display().to_string(),
            n: d.n,
            m_in: d.a_in.len(),
            active: d.solution.active_set.len(),
            warm_median_us: d.timing.warm_median_us,
            cold_median_us: d.timing.cold_median_us,
        });
    }
    Ok(out)
}

fn profile() -> &'static str {
    if cfg!(debug_assertions) { "debug" } else { "release" }
}

/// Prints every `{name: {median_us, ..}}` entry of a bench report as a table row.
fn print_cases(value: &serde_json::Value) {
    if let Some(obj) = value.as_object() {
        for (name, case) in obj {
            if let Some(us) = case.get("median_us").and_then(|x| x.as_f64()) {
                println!("  {name:<28} {us:>10.3}");
            }
        }
    }
}

fn bench_dynamics(robot: &super::RobotArgs, batches: usize) -> Result<DynamicsBench> {
    let model = robot.model()?;
    let mut data = Data::new(&model);
    let mut rng = SplitMix64::new(7);
    let n = 64;
    let states: Vec<_> = (0..n)
        .map(|_| (random_configuration(&model, &mut rng), random_vector(model.nv(), 2.0, &mut rng), random_vector(model.nv(), 5.0, &mut rng)))
        .collect();
    let feet = model.foot_frames();
    let mut jac = DMatrix::zeros(6, model.nv());
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % n;
        k
    };
    let fk = median_us(
        || {
            let (q, _, _) = &states[next()];
            forward_kinematics(&model, &mut data, q);
            for &f in &feet {
                frame_jacobian(&model, &data, f, ReferenceFrame::World, &mut jac);
            }
            black_box(&jac);
        },
        batches,
    );
    let rnea_t = median_us(
        || {
            let (q, v, a) = &states[next()];
            black_box(rnea(&model, &mut data, q, v, a));
        },
        batches,
    );
    let crba_t = median_us(
        || {
            let (q, _, _) = &states[next()];
            black_box(crba(&model, &mut data, q));
        },
        batches,
    );
    let aba_t = median_us(
        || {
            let (q, v, a) = &states[next()];
            black_box(aba(&model, &mut data, q, v, a));
        },
        batches,
    );
    Ok(DynamicsBench {
        robot: model.name.clone(),
        profile: profile(),
        fk_foot_jacobians_us: fk,
        rnea_us: rnea_t,
        crba_us: crba_t,
        aba_us: aba_t,
        states: n,
    })
}

/// One row of `hilo bench camera`.
#[derive(Serialize, Debug)]
pub struct CameraBench {
    /// Terrain of the perceptive-jumping grid (top level) or flat ground.
    pub terrain: String,
    /// Median µs per frame with the exact ray casts.
    pub exact_us: f64,
    /// Median µs per frame marching every ray in 2 cm steps (the generic fallback).
    pub marching_us: f64,
}

fn bench_camera(batches: usize) -> Vec<CameraBench> {
    use hilo_sim::{DepthCamera, DepthCameraConfig, Terrain};
    use hilo_tasks::perceptive_jump::grid::{TerrainGrid, TYPES};
    let cam = DepthCamera::new(DepthCameraConfig::default());
    let cfg = *cam.config();
    let grid = TerrainGrid { stairs_down_share: 0.0, ..TerrainGrid::default() };
    let mut rng = hilo_learn::rng::Rng::new(1);
    let mut terrains: Vec<(String, Terrain)> = vec![("flat".into(), Terrain::Flat { height: 0.0 })];
    terrains.extend(TYPES.iter().enumerate().map(|(k, n)| (n.to_string(), grid.terrain(k, grid.levels - 1, &mut rng))));
    // the base 0.8 m before each type's first edge, standing height
    let pos = hilo_model::spatial::Vec3::new(0.95, 0.1, 0.3);
    let rot = hilo_model::spatial::Mat3::identity();
    let mut out = vec![0.0f32; cam.len()];
    let origin = pos + hilo_model::spatial::Vec3::from(cfg.mount);
    terrains
        .into_iter()
        .map(|(name, t)| {
            let exact_us = median_us(|| cam.render(&t, &pos, &rot, None, black_box(&mut out)), batches);
            // the same rays with the marching cast (what every terrain had before the exact one)
            let (sp, cp) = cfg.pitch.sin_cos();
            let dirs: Vec<_> = (0..cam.len()).map(|k| {
                let (r, c) = ((k / cfg.width) as f64, (k % cfg.width) as f64);
                let v = (cfg.fov_vertical_deg.to_radians() / 2.0).tan() * (1.0 - 2.0 * (r + 0.5) / cfg.height as f64);
                let u = (cfg.fov_horizontal_deg.to_radians() / 2.0).tan() * (1.0 - 2.0 * (c + 0.5) / cfg.width as f64);
                (hilo_model::spatial::Vec3::new(cp, 0.0, -sp) + hilo_model::spatial::Vec3::y() * u + hilo_model::spatial::Vec3::new(sp, 0.0, cp) * v).normalize()
            }).collect();
            let marching_us = median_us(|| for (o, d) in out.iter_mut().zip(&dirs) {
                *o = t.raycast_marching(&origin, d, 6.0, 0.02).unwrap_or(3.0) as f32;
            }, batches);
            CameraBench { terrain: name, exact_us, marching_us }
        })
        .collect()
}
