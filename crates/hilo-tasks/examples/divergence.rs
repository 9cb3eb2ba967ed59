//! Where training episodes diverge (docs/velocity_tracking.md, docs/perceptive_jumping.md): runs
//! a checkpoint's policy in its own training set-up (curriculum, randomisation, perturbations)
//! with every environment started at `level`, and prints the divergences by terrain type, level
//! and kind with the simulator's first message for each.
//!
//! `cargo run --release -p hilo-tasks --example divergence -- velocity|perceptive [checkpoint] [envs] [steps] [level]`
use hilo_learn::env::{StepBuffers, VecEnv};
use hilo_tasks::perceptive_jump::{grid::TYPES, PerceptiveJumpTask};
use hilo_tasks::run::{load_policy, PolicyRunner};
use hilo_tasks::task::Task;
use hilo_tasks::vec_env::TaskVecEnv;
use hilo_tasks::velocity::VelocityTracking;
use std::collections::BTreeMap;
use std::sync::Arc;

fn run<T: Task>(ckpt: &str, n: usize, steps: usize, level: usize, levels: impl Fn(&T::Config) -> usize, column: impl Fn(&T::State) -> String) {
    let p = load_policy::<T>(std::path::Path::new(ckpt)).unwrap_or_else(|e| panic!("{e}"));
    let level = level.min(levels(&p.config.task) - 1);
    let task = Arc::new(T::new(p.config.task.clone()).expect("task"));
    let mut env = TaskVecEnv::new(task, n).expect("env");
    for s in env.slots_mut() {
        s.level = level;
    }
    let mut out = StepBuffers::new(env.spec());
    env.reset(11, &mut out);
    let mut runner = PolicyRunner::new(&p.policy, n);
    let mut act = vec![0.0f32; n * env.spec().act_dim];
    let mut by_cause: BTreeMap<(String, usize, String), (usize, String)> = BTreeMap::new();
    let mut seen = vec![0u64; n];
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        act.copy_from_slice(runner.act(&out.obs, n));
        env.step(&act, &mut out);
        for (i, s) in env.slots().iter().enumerate() {
            if s.diverged > seen[i] {
                seen[i] = s.diverged;
                let (lvl, step, msg) = s.last_divergence.clone().expect("recorded");
                let kind = msg.split(':').nth(1).unwrap_or("").split_whitespace().next().unwrap_or("").to_string();
                let e = by_cause.entry((column(&s.state), lvl, kind)).or_insert((0, String::new()));
                e.0 += 1;
                if e.1.is_empty() {
                    e.1 = format!("step {step}: {msg}");
                }
            }
        }
    }
    println!("{ckpt}: {n} envs x {steps} policy steps from level {level} ({:.0} s): {} divergences", t0.elapsed().as_secs_f64(), env.diverged());
    for ((column, lvl, kind), (count, example)) in &by_cause {
        println!("  {column:<16} level {lvl} {kind:<10}: {count:>4}  e.g. {example}");
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = args.get(1).map(String::as_str).unwrap_or("velocity");
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(256);
    let steps: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let level: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(usize::MAX);
    match task {
        "velocity" => {
            let ckpt = args.get(2).cloned().unwrap_or("checkpoints/velocity_tracking/rough".into());
            run::<VelocityTracking>(&ckpt, n, steps, level, |c| c.terrain.levels, |s| hilo_tasks::core::TERRAIN_TYPES[s.column].to_string());
        }
        "perceptive" => {
            let ckpt = args.get(2).cloned().unwrap_or("checkpoints/perceptive_jumping/motion".into());
            run::<PerceptiveJumpTask>(&ckpt, n, steps, level, |c| c.terrain.levels, |s| TYPES[s.column].to_string());
        }
        other => panic!("unknown task {other}: velocity or perceptive"),
    }
}
