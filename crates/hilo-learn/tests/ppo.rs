//! PPO: GAE by hand, loss gradient by finite differences, time-out bootstrapping, and a learning
//! test on the pendulum swing-up.

use hilo_learn::env::{EnvSpec, StepBuffers};
use hilo_learn::policy::ActorCriticConfig;
use hilo_learn::ppo::{compute_gae, gaussian_log_prob, ppo_loss, LossCoefs, LossInputs, Ppo, PpoConfig};
use hilo_learn::rng::Rng;
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};

#[test]
fn gae_matches_hand_computation_with_termination() {
    // N = 2 environments, T = 3 steps, step-major layout [t * N + i].
    // env 0: rewards 1, 2, 3; values 0.5, 1.0, 1.5; episode ends after step 1; V_T = 2.
    // env 1: rewards 0, 0, 1; values 0; no end; V_T = 0.
    let rewards = [1.0, 0.0, 2.0, 0.0, 3.0, 1.0];
    let values = [0.5, 0.0, 1.0, 0.0, 1.5, 0.0];
    let dones = [false, false, true, false, false, false];
    let last = [2.0, 0.0];
    let (g, l) = (0.9, 0.8);
    let mut adv = [0.0; 6];
    let mut ret = [0.0; 6];
    compute_gae(&rewards, &values, &dones, &last, g, l, &mut adv, &mut ret);
    // env 0 by hand: δ2 = 3 + .9·2 − 1.5 = 3.3; δ1 = 2 − 1 = 1 (done); δ0 = 1 + .9·1 − .5 = 1.4,
    // A0 = 1.4 + .9·.8·1 = 2.12.
    // env 1: δ = 0, 0, 1 → A2 = 1, A1 = .72, A0 = .5184.
    let want_adv = [2.12, 0.5184, 1.0, 0.72, 3.3, 1.0];
    for k in 0..6 {
        assert!((adv[k] - want_adv[k]).abs() < 1e-5, "adv[{k}] = {} want {}", adv[k], want_adv[k]);
        assert!((ret[k] - (want_adv[k] + values[k])).abs() < 1e-5);
    }
}

#[test]
fn gae_with_lambda_one_gives_discounted_returns() {
    let mut rng = Rng::new(2);
    let (t, n) = (7, 3);
    let rewards: Vec<f32> = (0..t * n).map(|_| rng.normal() as f32).collect();
    let values: Vec<f32> = (0..t * n).map(|_| rng.normal() as f32).collect();
    let dones: Vec<bool> = (0..t * n).map(|_| rng.uniform() < 0.2).collect();
    let last: Vec<f32> = (0..n).map(|_| rng.normal() as f32).collect();
    let (mut adv, mut ret) = (vec![0.0; t * n], vec![0.0; t * n]);
    compute_gae(&rewards, &values, &dones, &last, 0.9, 1.0, &mut adv, &mut ret);
    for i in 0..n {
        let mut g = last[i];
        for s in (0..t).rev() {
            let k = s * n + i;
            g = rewards[k] + if dones[k] { 0.0 } else { 0.9 * g };
            assert!((ret[k] - g).abs() < 1e-4, "return {} vs {}", ret[k], g);
        }
    }
}

#[test]
fn loss_gradient_matches_finite_differences() {
    let (m, a) = (6, 2);
    let mut rng = Rng::new(11);
    let mut r = |s: f64| (rng.normal() * s) as f32;
    let mu: Vec<f32> = (0..m * a).map(|_| r(1.0)).collect();
    let log_std = vec![-0.3f32, 0.2];
    let actions: Vec<f32> = (0..m * a).map(|k| mu[k] + r(0.8)).collect();
    // Old log-probabilities off by up to ±0.4 so that some ratios are clipped.
    let old_logp: Vec<f32> = (0..m).map(|i| gaussian_log_prob(&actions[i * a..i * a + a], &mu[i * a..i * a + a], &log_std) + r(0.3)).collect();
    let values: Vec<f32> = (0..m).map(|_| r(1.0)).collect();
    let old_values: Vec<f32> = values.iter().map(|v| v + r(0.3)).collect();
    let advantages: Vec<f32> = (0..m).map(|_| r(1.0)).collect();
    let returns: Vec<f32> = (0..m).map(|_| r(1.0)).collect();
    let coefs = LossCoefs { clip: 0.2, value_coef: 0.7, entropy_coef: 0.01, clipped_value_loss: true };
    let loss = |mu: &[f32], ls: &[f32], v: &[f32]| {
        let inp = LossInputs { mu, log_std: ls, values: v, actions: &actions, old_logp: &old_logp, old_values: &old_values, advantages: &advantages, returns: &returns };
        let (mut a1, mut a2, mut a3) = (vec![0.0; m * a], vec![0.0; a], vec![0.0; m]);
        (ppo_loss(&inp, coefs, &mut a1, &mut a2, &mut a3), a1, a2, a3)
    };
    let (terms, d_mu, d_ls, d_v) = loss(&mu, &log_std, &values);
    assert!(terms.clip_frac > 0.0 && terms.clip_frac < 1.0, "test must exercise both branches: {}", terms.clip_frac);
    let h = 1e-3f32;
    let fd = |f: &dyn Fn(f32) -> f32| (f(h) - f(-h)) / (2.0 * h);
    let close = |an: f32, num: f32| (an - num).abs() < 2e-3 + 1e-2 * num.abs();
    for k in 0..m * a {
        let num = fd(&|e| {
            let mut p = mu.clone();
            p[k] += e;
            loss(&p, &log_std, &values).0.total
        });
        assert!(close(d_mu[k], num), "d_mu[{k}] {} vs {num}", d_mu[k]);
    }
    for k in 0..a {
        let num = fd(&|e| {
            let mut p = log_std.clone();
            p[k] += e;
            loss(&mu, &p, &values).0.total
        });
        assert!(close(d_ls[k], num), "d_log_std[{k}] {} vs {num}", d_ls[k]);
    }
    for k in 0..m {
        let num = fd(&|e| {
            let mut p = values.clone();
            p[k] += e;
            loss(&mu, &log_std, &p).0.total
        });
        assert!(close(d_v[k], num), "d_v[{k}] {} vs {num}", d_v[k]);
    }
}

#[test]
fn time_outs_are_bootstrapped_and_terminations_are_not() {
    let spec = EnvSpec { num_envs: 3, obs_dim: 2, critic_obs_dim: 2, act_dim: 1, reward_terms: vec!["r".into()], metrics: vec![] };
    let ac = ActorCriticConfig { actor_hidden: vec![4], critic_hidden: vec![4], ..Default::default() };
    let cfg = PpoConfig { num_steps_per_env: 1, num_mini_batches: 1, ..PpoConfig::default() };
    let mut ppo = Ppo::new(&spec, &ac, cfg, 0).unwrap();
    let mut out = StepBuffers::new(&spec);
    let mut act = vec![0.0; 3];
    ppo.act(&out.obs.clone(), &out.critic_obs.clone(), &mut act);
    out.reward = vec![1.0, 1.0, 1.0];
    out.final_critic_obs = vec![0.5, -1.0, 0.5, -1.0, 0.5, -1.0];
    out.truncated = vec![false, true, true];
    out.terminated = vec![false, false, true];
    ppo.process_env_step(&out);
    let mut ws = ppo.ac.critic.workspace(1);
    let v = ppo.ac.critic.forward(&[0.5, -1.0], 1, &mut ws)[0];
    assert!(v.abs() > 1e-3, "critic value must be nonzero for the test to mean anything");
    let r = &ppo.storage.rewards;
    assert_eq!(r[0], 1.0);
    assert!((r[1] - (1.0 + 0.99 * v)).abs() < 1e-6, "time-out bootstrapped: {} vs {}", r[1], 1.0 + 0.99 * v);
    assert_eq!(r[2], 1.0, "a termination wins over a time-out");
    assert_eq!(ppo.storage.dones, vec![false, true, true]);
}

/// Raw pendulum return (200 steps, mean over random starts) that every seed must beat: the
/// untrained policy gets about −1170, a policy that never swings up −700 to −1500, a good
/// swing-up −150 to −250.
const PENDULUM_SWUNG_UP: f64 = -500.0;
/// ... and that the median of the seeds must beat (a good swing-up for most seeds).
const PENDULUM_MEDIAN: f64 = -300.0;
/// Seeds trained (in parallel threads) for [`PENDULUM_ITERS`] iterations × 128 envs × 16 steps.
/// Seeds 1–8 gave −220, −276, −195, −347, −214, −235, −168, −175 (AVX-512 and AVX2 kernels
/// alike; seeds 1–3 with the portable non-FMA kernel, i.e. other rounding: −230, −274, −240).
/// At 100 iterations the spread was wider (−178 to −400, two of eight below −300).
const PENDULUM_SEEDS: [u64; 3] = [1, 2, 3];
const PENDULUM_ITERS: usize = 150;

fn train_pendulum(seed: u64) -> (f64, f64, u64) {
    let (env, ac, ppo) = hilo_learn::presets::pendulum_ppo(128);
    let rc = RunnerConfig { seed, save_interval: 0, log_dir: None, progress: false };
    let mut runner = OnPolicyRunner::new(env, ac, ppo, rc).unwrap();
    let before = runner.evaluate(200, 99) * 10.0;
    let logs = runner.learn(PENDULUM_ITERS).unwrap();
    let after = runner.evaluate(400, 99) * 10.0;
    (before, after, logs.last().unwrap().total_steps)
}

#[test]
fn ppo_swings_up_the_pendulum() {
    let results: Vec<(f64, f64, u64)> = std::thread::scope(|s| {
        let handles: Vec<_> = PENDULUM_SEEDS.iter().map(|&seed| s.spawn(move || train_pendulum(seed))).collect();
        handles.into_iter().map(|h| h.join().expect("training thread")).collect()
    });
    for (seed, (before, after, steps)) in PENDULUM_SEEDS.iter().zip(&results) {
        eprintln!("pendulum seed {seed}: deterministic return before {before:.1}, after {PENDULUM_ITERS} iterations ({steps} steps) {after:.1}");
        assert!(*before < -700.0, "seed {seed}: untrained policy already good? {before}");
        assert!(*after > PENDULUM_SWUNG_UP, "seed {seed}: PPO did not swing up the pendulum: return {after:.1}");
    }
    let mut after: Vec<f64> = results.iter().map(|r| r.1).collect();
    after.sort_by(f64::total_cmp);
    let median = after[after.len() / 2];
    assert!(median > PENDULUM_MEDIAN, "median return over seeds {median:.1} (all: {after:?})");
}

#[test]
fn the_std_moves_by_the_learning_rate_in_the_space_adam_optimises() {
    use hilo_learn::nn::Adam;
    use hilo_learn::ppo::{std_adam_step, std_grad_to_param_space, StdParam};
    // Adam's first step is lr · sign(g) (bias-corrected m / sqrt(v) = ±1): in log σ for `Log`,
    // in σ for `Scalar`, whose gradient is ∂L/∂log σ / σ (hand-derived, σ = 0.5 and 2).
    let lr = 0.01f32;
    let log_std0 = [0.5f32.ln(), 2.0f32.ln()];
    let dl_dlog = [0.3f32, -0.8];
    for (param, expect) in [(StdParam::Log, [0.5 * (-lr).exp(), 2.0 * lr.exp()]), (StdParam::Scalar, [0.5 - lr, 2.0 + lr])] {
        let (mut log_std, mut g, mut buf) = (log_std0, dl_dlog, [0.0f32; 2]);
        std_grad_to_param_space(param, &log_std, &mut g);
        if param == StdParam::Scalar {
            assert!((g[0] - 0.3 / 0.5).abs() < 1e-6 && (g[1] + 0.8 / 2.0).abs() < 1e-6, "{g:?}");
        } else {
            assert_eq!(g, dl_dlog);
        }
        let mut adam = Adam::new(2);
        std_adam_step(param, &mut adam, &mut log_std, &g, &mut buf, lr);
        for k in 0..2 {
            let std = log_std[k].exp();
            assert!((std - expect[k]).abs() < 2e-5, "{param:?} component {k}: σ {std}, expected {}", expect[k]);
        }
    }
    // σ cannot cross zero under `Scalar`
    let (mut log_std, mut buf) = ([1e-3f32.ln()], [0.0f32]);
    std_adam_step(StdParam::Scalar, &mut Adam::new(1), &mut log_std, &[1.0], &mut buf, 0.5);
    assert!(log_std[0].is_finite() && (log_std[0].exp() - 1e-6).abs() < 1e-9, "{}", log_std[0].exp());
}

#[test]
fn gradients_are_clipped_jointly_or_per_network() {
    use hilo_learn::ppo::clip_gradients;
    // actor (3, 4) with σ's gradient (0), critic (0, 12): norms 5 and 12, joint 13
    let (mut a, mut s, mut c) = ([3.0f32, 4.0], [0.0f32], [0.0f32, 12.0]);
    assert!((clip_gradients(false, &mut a, &mut s, &mut c, 1.0) - 13.0).abs() < 1e-5);
    let close = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-6);
    assert!(close(&a, &[3.0 / 13.0, 4.0 / 13.0]) && close(&c, &[0.0, 12.0 / 13.0]), "{a:?} {c:?}");
    let (mut a, mut s, mut c) = ([3.0f32, 4.0], [0.0f32], [0.0f32, 12.0]);
    assert!((clip_gradients(true, &mut a, &mut s, &mut c, 1.0) - 13.0).abs() < 1e-5);
    assert!(close(&a, &[0.6, 0.8]) && close(&c, &[0.0, 1.0]), "{a:?} {c:?}");
}
