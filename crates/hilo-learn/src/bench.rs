//! `hilo bench learn`: PPO-update throughput and batched inference of MLP actor-critics, beside
//! the FLOP rate of a plain f32 matrix multiply of the same sizes measured in the same run.
//!
//! FLOPs of one update count the multiply-adds of forward (X·W), weight gradients (Xᵀ·Δ) and
//! input gradients (Δ·Wᵀ, not for the first layer) of actor and critic, 2 FLOPs each;
//! element-wise work, the loss, gradient clipping and Adam are timed but not counted.

use crate::env::EnvSpec;
use crate::nn::gemm::matmul;
use crate::nn::{Activation, MlpSpec};
use crate::policy::{ActorCriticConfig, PolicyInference};
use crate::ppo::{gaussian_log_prob, Ppo, PpoConfig};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What to measure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnBenchConfig {
    /// Hidden widths of each actor-critic measured (actor and critic alike).
    pub hidden: Vec<Vec<usize>>,
    /// Observation width (48 stands in for a quadruped's proprioception).
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// PPO minibatch size (legged_gym: 24 576).
    pub minibatch: usize,
    /// Batch of the inference measurement.
    pub inference_batch: usize,
    /// Timed repetitions per figure (the median is reported).
    pub repeats: usize,
    /// Seed of weights and data.
    pub seed: u64,
}

impl Default for LearnBenchConfig {
    fn default() -> Self {
        LearnBenchConfig {
            hidden: vec![vec![512, 256, 128], vec![256, 128, 64]],
            obs_dim: 48,
            act_dim: 12,
            minibatch: 24_576,
            inference_batch: 1024,
            repeats: 7,
            seed: 0,
        }
    }
}

/// Figures for one network size.
#[derive(Debug, Clone, Serialize)]
pub struct NetBench {
    /// Hidden widths.
    pub hidden: Vec<usize>,
    /// Actor parameters.
    pub actor_params: usize,
    /// Critic parameters.
    pub critic_params: usize,
    /// Median seconds of one PPO minibatch update (gather, forward, loss, backward, clip, Adam).
    pub update_s: f64,
    /// Minibatch samples per second through the update.
    pub update_samples_per_s: f64,
    /// Counted FLOPs of one update.
    pub update_flops: f64,
    /// Update FLOP rate, GFLOP/s.
    pub update_gflops: f64,
    /// FLOP rate of the plain forward matmuls (actor and critic, same batch), GFLOP/s.
    pub matmul_gflops: f64,
    /// update_gflops / matmul_gflops.
    pub update_vs_matmul: f64,
    /// Median µs per environment of deterministic actor inference at `inference_batch`, on one
    /// thread (the allocation-free [`PolicyInference::new`] path).
    pub inference_us_per_env: f64,
    /// The same with the batch split over rayon's threads ([`PolicyInference::parallel`]).
    pub inference_parallel_us_per_env: f64,
    /// Median µs of actor inference for one observation.
    pub inference_batch1_us: f64,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct LearnBenchReport {
    /// The configuration measured.
    pub config: LearnBenchConfig,
    /// Threads available to rayon.
    pub rayon_threads: usize,
    /// Microkernel of the blocked gemm on this CPU (`avx512`, `avx2` or `portable`).
    pub gemm_kernel: String,
    /// One entry per network size.
    pub nets: Vec<NetBench>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_median(repeats: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up
    median((0..repeats.max(1)).map(|_| {
        let t = Instant::now();
        f();
        t.elapsed().as_secs_f64()
    }).collect())
}

fn update_flops(spec: &MlpSpec, batch: usize) -> f64 {
    let macs = spec.macs_per_sample() as f64;
    let first = (spec.sizes[0] * spec.sizes[1]) as f64;
    2.0 * batch as f64 * (macs + macs + (macs - first))
}

fn bench_net(cfg: &LearnBenchConfig, hidden: &[usize]) -> NetBench {
    let m = cfg.minibatch;
    let spec = EnvSpec { num_envs: m, obs_dim: cfg.obs_dim, critic_obs_dim: cfg.obs_dim, act_dim: cfg.act_dim, reward_terms: vec![], metrics: vec![] };
    let ac_cfg = ActorCriticConfig { actor_hidden: hidden.to_vec(), critic_hidden: hidden.to_vec(), activation: Activation::Elu, init_noise_std: 1.0, actor_output_scale: 1.0 };
    let ppo_cfg = PpoConfig { num_steps_per_env: 1, num_learning_epochs: 1, num_mini_batches: 1, ..PpoConfig::default() };
    let mut ppo = Ppo::new(&spec, &ac_cfg, ppo_cfg, cfg.seed).expect("valid bench config");
    let mut rng = Rng::new(cfg.seed ^ 0xBEEF);
    let fill = |rng: &mut Rng, ppo: &mut Ppo| {
        let s = &mut ppo.storage;
        rng.fill_normal_f32(&mut s.obs);
        s.critic_obs.copy_from_slice(&s.obs);
        rng.fill_normal_f32(&mut s.actions);
        s.mu.fill(0.0);
        let ad = s.act_dim;
        s.log_std.copy_from_slice(&ppo.ac.log_std);
        for i in 0..s.batch_size() {
            s.logp[i] = gaussian_log_prob(&s.actions[i * ad..(i + 1) * ad], &s.mu[i * ad..(i + 1) * ad], &s.log_std);
        }
        rng.fill_normal_f32(&mut s.values);
        rng.fill_normal_f32(&mut s.returns);
        rng.fill_normal_f32(&mut s.advantages);
        s.step = s.num_steps;
    };
    // Plain matmuls of the same sizes: the forward products of actor and critic at batch m.
    let specs = [ppo.ac.actor.spec.clone(), ppo.ac.critic.spec.clone()];
    let mut bufs: Vec<(usize, usize, Vec<f32>, Vec<f32>, Vec<f32>)> = Vec::new();
    for s in &specs {
        for w in s.sizes.windows(2) {
            let mut a = vec![0.0; m * w[0]];
            let mut b = vec![0.0; w[0] * w[1]];
            rng.fill_normal_f32(&mut a);
            rng.fill_normal_f32(&mut b);
            bufs.push((w[0], w[1], a, b, vec![0.0; m * w[1]]));
        }
    }
    let mm_flops: f64 = specs.iter().map(|s| 2.0 * m as f64 * s.macs_per_sample() as f64).sum();
    // Updates and matmuls alternate so that both see the same machine load; first round is warm-up.
    let (mut times, mut mm_times) = (Vec::new(), Vec::new());
    for r in 0..=cfg.repeats.max(1) {
        fill(&mut rng, &mut ppo);
        let t = Instant::now();
        ppo.update();
        let up = t.elapsed().as_secs_f64();
        let t = Instant::now();
        for (k, n, a, b, c) in bufs.iter_mut() {
            matmul(m, *k, *n, a, b, 0.0, c);
        }
        let mm = t.elapsed().as_secs_f64();
        if r > 0 {
            times.push(up);
            mm_times.push(mm);
        }
    }
    let update_s = median(times);
    let mm_s = median(mm_times);
    let flops = update_flops(&ppo.ac.actor.spec, m) + update_flops(&ppo.ac.critic.spec, m);

    let nb = cfg.inference_batch;
    let mut inf = PolicyInference::new(&ppo.ac, nb);
    let mut obs = vec![0.0; nb * cfg.obs_dim];
    rng.fill_normal_f32(&mut obs);
    let inf_s = time_median(cfg.repeats.max(1) * 20, || {
        std::hint::black_box(inf.act(&ppo.ac, &obs, nb));
    });
    let mut infp = PolicyInference::parallel(&ppo.ac, nb);
    let infp_s = time_median(cfg.repeats.max(1) * 20, || {
        std::hint::black_box(infp.act(&ppo.ac, &obs, nb));
    });
    let mut inf1 = PolicyInference::new(&ppo.ac, 1);
    let inf1_s = time_median(cfg.repeats.max(1) * 200, || {
        std::hint::black_box(inf1.act(&ppo.ac, &obs[..cfg.obs_dim], 1));
    });
    let update_gflops = flops / update_s / 1e9;
    let matmul_gflops = mm_flops / mm_s / 1e9;
    NetBench {
        hidden: hidden.to_vec(),
        actor_params: ppo.ac.actor.params.len() + ppo.ac.log_std.len(),
        critic_params: ppo.ac.critic.params.len(),
        update_s,
        update_samples_per_s: m as f64 / update_s,
        update_flops: flops,
        update_gflops,
        matmul_gflops,
        update_vs_matmul: update_gflops / matmul_gflops,
        inference_us_per_env: inf_s * 1e6 / nb as f64,
        inference_parallel_us_per_env: infp_s * 1e6 / nb as f64,
        inference_batch1_us: inf1_s * 1e6,
    }
}

/// Runs the measurement (seconds to tens of seconds on 2 cores; use a release build).
pub fn bench_learn(cfg: &LearnBenchConfig) -> LearnBenchReport {
    LearnBenchReport {
        config: cfg.clone(),
        rayon_threads: rayon::current_num_threads(),
        gemm_kernel: crate::nn::gemm::kernel_name().to_string(),
        nets: cfg.hidden.iter().map(|h| bench_net(cfg, h)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_bench_reports_consistent_figures() {
        let cfg = LearnBenchConfig { hidden: vec![vec![8, 8]], obs_dim: 4, act_dim: 2, minibatch: 64, inference_batch: 16, repeats: 1, seed: 0 };
        let r = bench_learn(&cfg);
        let n = &r.nets[0];
        assert_eq!(n.actor_params, 4 * 8 + 8 + 8 * 8 + 8 + 8 * 2 + 2 + 2);
        // forward 4·8 + 8·8 + 8·2 = 112 MACs; update = 2·64·(112 + 112 + 80) for the actor.
        let critic_macs = 4 * 8 + 8 * 8 + 8;
        let want = 2.0 * 64.0 * ((112 + 112 + 80) + (critic_macs + critic_macs + critic_macs - 32)) as f64;
        assert_eq!(n.update_flops, want);
        assert!(n.update_s > 0.0 && n.update_samples_per_s.is_finite());
        assert!(serde_json::to_string(&r).unwrap().contains("update_vs_matmul"));
    }
}
