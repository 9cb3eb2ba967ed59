//! CAJun environment and PPO timing for choosing the `cpu` preset (docs/cajun.md).
//!
//! `cargo run --release -p hilo-tasks --example cajun_bench -- [threads] [envs,envs,...] [steps] [joint dissipation]`
//! prints policy steps/s (each = 5 controller + 5 physics steps) of `CajunVecEnv` with random
//! actions for pronk, bound and the end-to-end pronk baseline, then the collection / learning
//! seconds of one PPO iteration for a few network sizes.

use hilo_learn::env::{StepBuffers, VecEnv};
use hilo_learn::nn::Activation;
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::PpoConfig;
use hilo_learn::rng::Rng;
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
use hilo_tasks::cajun::{CajunConfig, CajunVecEnv, Gait, PolicyKind};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let threads: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let sizes: Vec<usize> = args.get(2).map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect()).unwrap_or_else(|| vec![64, 256]);
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100);
    let dissipation: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    pool.install(|| {
        for (gait, policy) in [(Gait::Pronk, PolicyKind::Centroidal), (Gait::Bound, PolicyKind::Centroidal), (Gait::Pronk, PolicyKind::EndToEnd)] {
            let cfg = CajunConfig { policy, joint_dissipation: dissipation, ..CajunConfig::for_gait(gait) };
            let name = if policy == PolicyKind::EndToEnd { "pronk-e2e" } else { gait.name() };
            for &n in &sizes {
                let mut env = CajunVecEnv::for_config(&cfg, n).expect("env");
                let mut bufs = StepBuffers::new(env.spec());
                env.reset(1, &mut bufs);
                let mut rng = Rng::new(7);
                let mut act = vec![0.0f32; n * cfg.act_dim()];
                let mut resets = 0usize;
                let t0 = std::time::Instant::now();
                for _ in 0..steps {
                    for a in act.iter_mut() {
                        *a = (0.5 * rng.normal()) as f32;
                    }
                    env.step(&act, &mut bufs);
                    resets += (0..n).filter(|&i| bufs.done(i)).count();
                }
                let dt = t0.elapsed().as_secs_f64();
                let sps = (n * steps) as f64 / dt;
                println!("env {name} dissipation {dissipation} threads {threads} envs {n:>5}: {:>8.0} policy steps/s ({:>8.0} controller steps/s), {resets} episode ends in {} steps", sps, 5.0 * sps, n * steps);
            }
        }
        let cfg = CajunConfig { joint_dissipation: dissipation, ..CajunConfig::for_gait(Gait::Pronk) };
        for (hidden, n, t) in [(vec![512, 256, 128], 256, 24), (vec![256, 128, 64], 256, 24), (vec![128, 128, 64], 256, 24), (vec![128, 128, 64], 512, 24)] {
            let env = CajunVecEnv::for_config(&cfg, n).expect("env");
            let ac = ActorCriticConfig { actor_hidden: hidden.clone(), critic_hidden: hidden.clone(), activation: Activation::Elu, init_noise_std: 0.5, actor_output_scale: 0.1 };
            let ppo = PpoConfig { num_steps_per_env: t, ..PpoConfig::default() };
            let mut runner = OnPolicyRunner::new(env, ac, ppo, RunnerConfig { progress: false, ..RunnerConfig::default() }).expect("runner");
            let logs = runner.learn(2).expect("learn");
            let l = logs.last().expect("log");
            println!("ppo {hidden:?} envs {n} x {t}: collection {:.2} s, learn {:.2} s, {:.0} steps/s overall", l.collection_s, l.learn_s, l.sps);
        }
    });
}
