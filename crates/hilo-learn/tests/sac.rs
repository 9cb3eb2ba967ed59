//! SAC: the squashed-Gaussian log-prob and its backward, the actor-loss gradient through the
//! critics by finite differences, Polyak averaging and replay wrap-around by hand, time-out vs
//! termination targets, the direction of α, determinism, checkpoints, an allocation-free update,
//! and a learning test on the pendulum swing-up against a random policy.

use hilo_learn::env::{BatchEnv, EnvSpec, Pendulum, PointMass, StepBuffers, VecEnv};
use hilo_learn::nn::Activation;
use hilo_learn::rng::Rng;
use hilo_learn::runner::{EpisodeTracker, RunnerConfig};
use hilo_learn::sac::squash::{backward_row, log_one_minus_tanh_sq, log_std_from_raw, sample_row};
use hilo_learn::sac::{polyak_update, FinalObs, ReplayBatch, ReplayBuffer, Sac, SacConfig, SacRunner};
use hilo_learn::wrappers::RescaleAction;
use hilo_learn::Error;

fn spec(n: usize, od: usize, cd: usize, ad: usize) -> EnvSpec {
    EnvSpec { num_envs: n, obs_dim: od, critic_obs_dim: cd, act_dim: ad, reward_terms: vec!["r".into()], metrics: vec![] }
}

fn small(batch: usize) -> SacConfig {
    SacConfig { actor_hidden: vec![8], critic_hidden: vec![8], activation: Activation::Tanh, batch_size: batch, buffer_size: 64, warmup_steps: 0, ..SacConfig::default() }
}

fn runner_cfg(seed: u64) -> RunnerConfig {
    RunnerConfig { seed, save_interval: 0, log_dir: None, progress: false }
}

#[test]
fn sac_log_one_minus_tanh_sq_is_exact_and_finite_where_the_naive_form_is_not() {
    for k in -800..=800 {
        let u = k as f32 * 0.01;
        let want = (1.0 - (u as f64).tanh().powi(2)).ln();
        let got = log_one_minus_tanh_sq(u) as f64;
        assert!((got - want).abs() < 2e-5 * want.abs().max(1.0), "u {u}: {got} vs {want}");
    }
    for u in [12.0f32, 30.0, 100.0, -100.0] {
        // 1 − tanh² u = 4 e^{−2|u|} / (1 + e^{−2|u|})² ≈ 4 e^{−2|u|}.
        let want = 2.0 * std::f64::consts::LN_2 - 2.0 * (u as f64).abs();
        assert!(((log_one_minus_tanh_sq(u) as f64) - want).abs() < 1e-4, "u {u}");
        assert!((1.0 - u.tanh() * u.tanh()).ln().is_infinite(), "the naive form must fail at u {u} for the test to mean anything");
    }
}

#[test]
fn sac_squashed_log_prob_is_the_change_of_variables() {
    // log π(a) = log N(u; μ, σ) − log(1 − a²) with u = atanh a, in f64.
    let head = [0.3f32, -1.2, 0.5, -0.4, 0.8, -2.0];
    let eps = [0.7f32, -1.1, 0.2];
    let mut a = [0.0f32; 3];
    let logp = sample_row(&head, &eps, &mut a);
    let mut want = 0.0f64;
    for j in 0..3 {
        let ls = log_std_from_raw(head[3 + j]) as f64;
        let u = head[j] as f64 + ls.exp() * eps[j] as f64;
        assert!((a[j] as f64 - u.tanh()).abs() < 1e-6);
        let z = (u - head[j] as f64) / ls.exp();
        want += -0.5 * z * z - ls - 0.5 * (2.0 * std::f64::consts::PI).ln() - (1.0 - u.tanh().powi(2)).ln();
    }
    assert!((logp as f64 - want).abs() < 1e-4, "{logp} vs {want}");
    // The log-std bound: raw ±∞ → [−5, 2].
    assert!((log_std_from_raw(-30.0) + 5.0).abs() < 1e-6 && (log_std_from_raw(30.0) - 2.0).abs() < 1e-6);
}

#[test]
fn sac_squash_backward_matches_finite_differences() {
    // L = Σ c_j a_j + w log π, through μ and the raw log-std, at points away from saturation
    // and one where tanh u saturates (gradient through the stable log term only).
    let eps = [0.9f32, -0.6, 1.3];
    let c = [0.7f32, -1.3, 0.4];
    let w = 0.35f32;
    for head in [[0.2f32, -0.7, 1.1, -0.3, 0.6, -1.5], [6.0, -0.2, 0.1, 1.5, 0.4, -0.9]] {
        let loss = |h: &[f32]| {
            let mut a = [0.0f32; 3];
            let lp = sample_row(h, &eps, &mut a);
            (0..3).map(|j| c[j] as f64 * a[j] as f64).sum::<f64>() + w as f64 * lp as f64
        };
        let mut d_head = [0.0f32; 6];
        backward_row(&head, &eps, &c, w, &mut d_head);
        for k in 0..6 {
            let h = 1e-3f32;
            let (mut p, mut m) = (head, head);
            p[k] += h;
            m[k] -= h;
            let num = (loss(&p) - loss(&m)) / (2.0 * h as f64);
            assert!((d_head[k] as f64 - num).abs() < 2e-3 + 1e-2 * num.abs(), "head {head:?} d[{k}] {} vs {num}", d_head[k]);
        }
    }
}

#[test]
fn sac_actor_loss_gradient_matches_finite_differences() {
    // Asymmetric: the actor sees 3 numbers, the critics 4 plus the 2 action components.
    let (rows, od, cd, ad) = (6, 3, 4, 2);
    let mut sac = Sac::new(&spec(1, od, cd, ad), SacConfig { init_alpha: 0.4, ..small(8) }, 5).unwrap();
    let mut rng = Rng::new(21);
    let mut r = |n: usize, s: f64| (0..n).map(|_| (rng.normal() * s) as f32).collect::<Vec<f32>>();
    let (obs, cobs, eps) = (r(rows * od, 1.0), r(rows * cd, 1.0), r(rows * ad, 1.0));
    // Larger actor outputs so that the actions are spread over (−1, 1), not all near 0.
    sac.actor.params.iter_mut().for_each(|p| *p *= 2.0);
    let (loss0, grad) = sac.actor_loss(&obs, &cobs, &eps, rows).unwrap();
    let grad = grad.to_vec();
    assert!(loss0.is_finite());
    let n = sac.actor.params.len();
    let mut checked = 0;
    let mut max_err = 0.0f64;
    for k in 0..n {
        let h = 2e-3f32;
        let p0 = sac.actor.params[k];
        sac.actor.params[k] = p0 + h;
        let lp = sac.actor_loss(&obs, &cobs, &eps, rows).unwrap().0 as f64;
        sac.actor.params[k] = p0 - h;
        let lm = sac.actor_loss(&obs, &cobs, &eps, rows).unwrap().0 as f64;
        sac.actor.params[k] = p0;
        let num = (lp - lm) / (2.0 * h as f64);
        let err = (grad[k] as f64 - num).abs();
        max_err = max_err.max(err);
        assert!(err < 2e-3 + 2e-2 * num.abs(), "param {k}: analytic {} vs numeric {num}", grad[k]);
        checked += usize::from(num.abs() > 1e-3);
    }
    assert!(checked > n / 2, "too few parameters with a visible gradient ({checked} of {n})");
    eprintln!("actor loss {loss0:.4}: {n} parameters, max |analytic − numeric| {max_err:.2e}");
}

#[test]
fn sac_polyak_update_by_hand() {
    let mut t = [1.0f32, 2.0, -3.0];
    polyak_update(&mut t, &[3.0, -2.0, 1.0], 0.25);
    assert_eq!(t, [1.5, 1.0, -2.0]);
    // Inside an update: targets move τ of the way to the critics after their step.
    let mut sac = Sac::new(&spec(1, 2, 2, 1), SacConfig { tau: 0.5, ..small(4) }, 3).unwrap();
    let mut rng = Rng::new(4);
    for _ in 0..8 {
        let v: Vec<f32> = (0..6).map(|_| rng.normal() as f32).collect();
        sac.replay.push(&v[0..2], &v[0..2], &v[2..3], v[3], &v[4..6], &v[4..6], false);
    }
    let (t1, t2) = (sac.q1_target.params.clone(), sac.q2_target.params.clone());
    sac.update();
    assert_ne!(sac.q1.params, t1, "the critic step must move the critic");
    for (k, (&after, &before)) in sac.q1_target.params.iter().zip(&t1).enumerate() {
        assert!((after - (0.5 * before + 0.5 * sac.q1.params[k])).abs() < 1e-6);
    }
    for (k, (&after, &before)) in sac.q2_target.params.iter().zip(&t2).enumerate() {
        assert!((after - (0.5 * before + 0.5 * sac.q2.params[k])).abs() < 1e-6);
    }
}

#[test]
fn sac_replay_buffer_wraps_around() {
    let mut rb = ReplayBuffer::new(3, 1, 2, 1);
    for k in 0..5 {
        let x = k as f32;
        rb.push(&[x], &[x, -x], &[x / 10.0], 10.0 * x, &[x + 0.5], &[x + 0.5, -x], k % 2 == 0);
        assert_eq!(rb.len(), (k + 1).min(3));
    }
    assert_eq!((rb.len(), rb.capacity(), rb.position()), (3, 3, 2));
    // Slots 0, 1, 2 hold pushes 3, 4, 2 (3 and 4 overwrote 0 and 1).
    assert_eq!([rb.obs(0)[0], rb.obs(1)[0], rb.obs(2)[0]], [3.0, 4.0, 2.0]);
    assert_eq!(rb.critic_obs(1), &[4.0, -4.0]);
    assert_eq!(rb.next_critic_obs(0), &[3.5, -3.0]);
    let mut b = ReplayBatch::new(3, 1, 2, 1);
    rb.gather(&[0, 1, 2], &mut b);
    assert_eq!(b.rewards, vec![30.0, 40.0, 20.0]);
    assert_eq!(b.actions, vec![0.3, 0.4, 0.2]);
    assert_eq!(b.next_obs, vec![3.5, 4.5, 2.5]);
    assert_eq!(b.not_terminal, vec![1.0, 0.0, 0.0]);
    // Sampling only ever returns held slots, and all of them.
    let (mut rng, mut idx, mut seen) = (Rng::new(1), vec![0; 3], [false; 3]);
    for _ in 0..50 {
        rb.sample(&mut rng, &mut idx, &mut b);
        idx.iter().for_each(|&k| seen[k] = true);
        assert!(b.rewards.iter().all(|r| [20.0, 30.0, 40.0].contains(r)));
    }
    assert_eq!(seen, [true; 3]);
    rb.clear();
    assert!(rb.is_empty());
}

/// Three environments after one step: 0 goes on, 1 timed out, 2 terminated (and timed out:
/// the termination wins).
fn ended_step(sp: &EnvSpec) -> StepBuffers {
    let mut out = StepBuffers::new(sp);
    out.obs = vec![1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
    out.critic_obs = out.obs.clone();
    out.final_critic_obs = vec![9.0, 9.0, -0.5, 0.7, 0.8, -0.9];
    out.reward = vec![1.0, 2.0, 3.0];
    out.truncated = vec![false, true, true];
    out.terminated = vec![false, false, true];
    out
}

#[test]
fn sac_time_outs_are_bootstrapped_and_terminations_are_not() {
    let sp = spec(3, 2, 2, 1);
    let cfg = SacConfig { gamma: 0.9, init_alpha: 0.5, ..small(4) };
    let mut sac = Sac::new(&sp, cfg.clone(), 2).unwrap();
    let (obs, act) = (vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6], vec![0.1, -0.2, 0.3]);
    let out = ended_step(&sp);
    sac.store_step(&obs, &obs, &act, &out, None).unwrap();
    let rb = &sac.replay;
    assert_eq!(rb.len(), 3);
    assert_eq!((rb.next_obs(0), rb.next_critic_obs(0), rb.terminal(0)), (&[1.0, 1.0][..], &[1.0, 1.0][..], false));
    assert_eq!((rb.next_obs(1), rb.next_critic_obs(1), rb.terminal(1)), (&[-0.5, 0.7][..], &[-0.5, 0.7][..], false));
    assert!(rb.terminal(2));
    assert_eq!((rb.obs(1), rb.action(1), rb.reward(1)), (&[0.3, 0.4][..], &[-0.2][..], 2.0));

    let eps = [0.3f32, -0.4, 0.5];
    let y = sac.td_targets(&[0, 1, 2], &eps).unwrap();
    // By hand: a' ~ π(·|o'), y = r + γ (min Q'ᵢ(s', a') − α log π(a'|o')).
    let mut ws_a = sac.actor.workspace(1);
    let mut ws_q = sac.q1_target.workspace(1);
    for k in 0..2 {
        let no = sac.replay.next_obs(k).to_vec();
        let head = sac.actor.forward(&no, 1, &mut ws_a).to_vec();
        let mut a = [0.0f32];
        let lp = sample_row(&head, &eps[k..k + 1], &mut a);
        let q_in = [sac.replay.next_critic_obs(k)[0], sac.replay.next_critic_obs(k)[1], a[0]];
        let q1 = sac.q1_target.forward(&q_in, 1, &mut ws_q)[0];
        let q2 = sac.q2_target.forward(&q_in, 1, &mut ws_q)[0];
        let want = sac.replay.reward(k) + 0.9 * (q1.min(q2) - 0.5 * lp);
        assert!((y[k] - want).abs() < 1e-5, "slot {k}: {} vs {want}", y[k]);
        assert!((y[k] - sac.replay.reward(k)).abs() > 1e-3, "the bootstrap must be visible");
    }
    assert_eq!(y[2], 3.0, "no bootstrap after a termination");

    // `drop` leaves the time-out out; given final observations are used for the policy.
    let mut sac = Sac::new(&sp, SacConfig { final_obs: FinalObs::Drop, ..cfg.clone() }, 2).unwrap();
    sac.store_step(&obs, &obs, &act, &out, None).unwrap();
    assert_eq!(sac.replay.len(), 2);
    assert!(!sac.replay.terminal(0) && sac.replay.terminal(1));
    let mut sac = Sac::new(&sp, cfg.clone(), 2).unwrap();
    let fin = [7.0, 7.0, 8.0, 8.0, 9.0, 9.0];
    sac.store_step(&obs, &obs, &act, &out, Some(&fin)).unwrap();
    assert_eq!((sac.replay.next_obs(1), sac.replay.next_critic_obs(1)), (&[8.0, 8.0][..], &[-0.5, 0.7][..]));

    // Critic observations of another width cannot stand for the policy's.
    let sp3 = spec(3, 2, 3, 1);
    let mut sac = Sac::new(&sp3, cfg, 2).unwrap();
    let mut out3 = StepBuffers::new(&sp3);
    out3.truncated[1] = true;
    let err = sac.store_step(&obs, &[0.0; 9], &act, &out3, None).unwrap_err();
    assert!(matches!(err, Error::Config { field: "final_obs", .. }), "{err}");
    assert!(matches!(sac.store_step(&obs[..4], &[0.0; 9], &act, &out3, None), Err(Error::Shape { .. })));
}

#[test]
fn sac_alpha_moves_towards_the_target_entropy() {
    let sp = spec(1, 2, 2, 1);
    let cfg = SacConfig { target_entropy: Some(0.0), ..small(16) };
    // Entropy 1 above the target 0: α falls; entropy −1 below: α rises.
    let mut sac = Sac::new(&sp, cfg.clone(), 1).unwrap();
    sac.update_alpha(-1.0);
    assert!(sac.alpha() < 1.0, "{}", sac.alpha());
    let mut sac = Sac::new(&sp, cfg.clone(), 1).unwrap();
    sac.update_alpha(1.0);
    assert!(sac.alpha() > 1.0, "{}", sac.alpha());
    let mut sac = Sac::new(&sp, SacConfig { autotune: false, ..cfg.clone() }, 1).unwrap();
    sac.update_alpha(1.0);
    assert_eq!(sac.alpha(), 1.0);

    // Through full updates: a squashed 1-D action has entropy ≤ ln 2, so a target of +5 is
    // never reached (α must rise) and one of −20 is always exceeded (α must fall).
    for (target, rises) in [(5.0, true), (-20.0, false)] {
        let mut sac = Sac::new(&sp, SacConfig { target_entropy: Some(target), alpha_lr: 1e-2, ..cfg.clone() }, 1).unwrap();
        let mut rng = Rng::new(9);
        for _ in 0..32 {
            let v: Vec<f32> = (0..6).map(|_| rng.normal() as f32).collect();
            sac.replay.push(&v[0..2], &v[0..2], &[v[2].tanh()], v[3], &v[4..6], &v[4..6], false);
        }
        let mut last = sac.alpha();
        for _ in 0..20 {
            let s = sac.update();
            assert_eq!(s.alpha > last, rises, "target {target}: α {last} → {}", s.alpha);
            last = s.alpha;
        }
    }
}

fn point_mass_runner(seed: u64) -> SacRunner<BatchEnv<PointMass>> {
    let cfg = SacConfig { actor_hidden: vec![16], critic_hidden: vec![16], batch_size: 32, buffer_size: 500, warmup_steps: 100, steps_per_iteration: 100, ..SacConfig::default() };
    SacRunner::new(BatchEnv::new(2, 50, |_| PointMass::new()), cfg, runner_cfg(seed)).unwrap()
}

#[test]
fn sac_runs_are_deterministic_for_a_seed() {
    let run = |seed| {
        let mut r = point_mass_runner(seed);
        let logs = r.learn(2).unwrap();
        (r.sac.actor.params.clone(), r.sac.q1.params.clone(), r.sac.log_alpha, logs[1].mean_return, logs[1].updates)
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
    // 200 transitions from 2 envs: updates start after 100 and run once per vector step.
    assert_eq!(a.4, 100);
}

#[test]
fn sac_checkpoint_round_trip_and_config_errors() {
    let dir = std::env::temp_dir().join(format!("hilo-learn-sac-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut r = point_mass_runner(3);
    r.learn(2).unwrap();
    let stem = dir.join("model");
    r.save(&stem).unwrap();
    let mut fresh = point_mass_runner(4);
    fresh.load(&stem).unwrap();
    assert_eq!(fresh.sac.actor.params, r.sac.actor.params);
    assert_eq!(fresh.sac.q2_target.params, r.sac.q2_target.params);
    assert_eq!((fresh.sac.log_alpha, fresh.sac.updates, fresh.iteration, fresh.total_steps), (r.sac.log_alpha, r.sac.updates, 2, 400));
    assert_eq!(fresh.sac.rng, r.sac.rng);
    // Training goes on after a load: no second warm-up, updates once the empty buffer holds a
    // batch of 32 (after 16 of the 100 vector steps of 2 envs).
    let logs = fresh.learn(1).unwrap();
    assert_eq!(logs[0].updates, 85);
    let cfg = SacConfig { actor_hidden: vec![8], critic_hidden: vec![16], batch_size: 32, buffer_size: 500, ..SacConfig::default() };
    let mut other = SacRunner::new(BatchEnv::new(2, 50, |_| PointMass::new()), cfg, runner_cfg(1)).unwrap();
    assert!(matches!(other.load(&stem), Err(Error::Checkpoint { .. })));
    std::fs::remove_dir_all(&dir).unwrap();

    let sp = spec(1, 2, 2, 1);
    for (cfg, field) in [
        (SacConfig { batch_size: 0, ..SacConfig::default() }, "batch_size"),
        (SacConfig { buffer_size: 100, ..SacConfig::default() }, "buffer_size"),
        (SacConfig { tau: 0.0, ..SacConfig::default() }, "tau"),
        (SacConfig { gamma: 1.5, ..SacConfig::default() }, "gamma"),
        (SacConfig { target_entropy: Some(f32::NAN), ..SacConfig::default() }, "target_entropy"),
        (SacConfig { critic_hidden: vec![0], ..SacConfig::default() }, "critic_hidden"),
    ] {
        match Sac::new(&sp, cfg, 1) {
            Err(Error::Config { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected a config error, got {:?}", other.map(|_| ())),
        }
    }
    assert_eq!(SacConfig::default().target_entropy_for(12), -12.0);
}

#[test]
fn sac_update_and_environment_step_allocate_nothing() {
    let sp = spec(4, 6, 8, 3);
    let mut sac = Sac::new(&sp, SacConfig { actor_hidden: vec![32, 32], critic_hidden: vec![32, 32], batch_size: 64, buffer_size: 256, ..SacConfig::default() }, 1).unwrap();
    let mut out = StepBuffers::new(&sp);
    let mut rng = Rng::new(2);
    rng.fill_normal_f32(&mut out.obs);
    rng.fill_normal_f32(&mut out.critic_obs);
    out.truncated[1] = true;
    out.terminated[2] = true;
    let (obs, cobs) = (out.obs.clone(), out.critic_obs.clone());
    let fin = obs.clone();
    let mut act = vec![0.0; 12];
    for _ in 0..20 {
        sac.act(&obs, &mut act);
        sac.store_step(&obs, &cobs, &act, &out, Some(&fin)).unwrap();
    }
    sac.update();
    let n = hilo_testkit::allocations(|| {
        for _ in 0..3 {
            sac.act(&obs, &mut act);
            sac.store_step(&obs, &cobs, &act, &out, Some(&fin)).unwrap();
            std::hint::black_box(sac.update());
        }
    });
    assert_eq!(n, 0, "{n} allocations in SAC act / store / update");
}

// ---------------------------------------------------------------------------------------------
// Learning: pendulum swing-up (raw rewards, 200-step episodes, torque ±2 N·m).

type PendulumEnv = RescaleAction<BatchEnv<Pendulum>>;

fn pendulum(n: usize) -> PendulumEnv {
    RescaleAction::new(BatchEnv::new(n, 200, |_| Pendulum::new()), vec![-2.0], vec![2.0])
}

/// Mean return of `episodes` pendulum episodes with uniform random actions in [−1, 1].
fn random_return(episodes: usize, seed: u64) -> f64 {
    let mut env = pendulum(episodes);
    let mut bufs = StepBuffers::new(env.spec());
    let mut tracker = EpisodeTracker::new(env.spec());
    let mut rng = Rng::new(seed);
    let mut a = vec![0.0f32; episodes];
    env.reset(seed, &mut bufs);
    for _ in 0..200 {
        a.iter_mut().for_each(|x| *x = rng.uniform_range(-1.0, 1.0) as f32);
        env.step(&a, &mut bufs);
        tracker.record(&bufs);
    }
    assert_eq!(tracker.finished_returns.len(), episodes);
    tracker.mean_return()
}

/// SAC on one pendulum for [`PENDULUM_STEPS`] steps: [64, 64] ReLU nets, batch 128, Adam 10⁻³
/// for all three, 1000 random steps, one update per step; the rest are the paper's defaults.
fn pendulum_sac(seed: u64) -> SacRunner<PendulumEnv> {
    let cfg = SacConfig {
        actor_hidden: vec![64, 64],
        critic_hidden: vec![64, 64],
        actor_lr: 1e-3,
        critic_lr: 1e-3,
        alpha_lr: 1e-3,
        batch_size: 128,
        buffer_size: 20_000,
        warmup_steps: 1000,
        steps_per_iteration: 1000,
        ..SacConfig::default()
    };
    SacRunner::new(pendulum(1), cfg, runner_cfg(seed)).unwrap()
}

/// Environment steps of the learning test (5000 gradient steps after the warm-up).
const PENDULUM_STEPS: usize = 6000;
/// Deterministic return over 10 episodes that every seed must beat. Measured (test profile,
/// 2-core AMD EPYC VM): uniform random actions −1206 (32 episodes), the untrained policy −1507
/// to −1627; after 6000 steps seeds 1–6 gave −169, −168, −264, −167, −168, −155 (after 5000,
/// seed 1 gave −435: some starts not yet swung up). Two seeds in parallel take about 16 s.
const PENDULUM_SOLVED: f64 = -450.0;
/// The random policy must be below this for the comparison to mean anything.
const PENDULUM_RANDOM_BELOW: f64 = -900.0;
const PENDULUM_SEEDS: [u64; 2] = [1, 2];

#[test]
fn sac_swings_up_the_pendulum() {
    let t0 = std::time::Instant::now();
    let random = random_return(32, 5);
    let results: Vec<(f64, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = PENDULUM_SEEDS
            .iter()
            .map(|&seed| {
                s.spawn(move || {
                    let mut r = pendulum_sac(seed);
                    let before = r.evaluate(400, 99);
                    let logs = r.learn(PENDULUM_STEPS / 1000).unwrap();
                    assert_eq!(logs.last().unwrap().total_steps, PENDULUM_STEPS as u64);
                    (before, r.evaluate(2000, 99))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("training thread")).collect()
    });
    let secs = t0.elapsed().as_secs_f64();
    eprintln!("pendulum: random actions {random:.1} (32 episodes)");
    for (seed, (before, after)) in PENDULUM_SEEDS.iter().zip(&results) {
        eprintln!("pendulum seed {seed}: deterministic return untrained {before:.1}, after {PENDULUM_STEPS} steps {after:.1} (10 episodes)");
    }
    eprintln!("pendulum: {} seeds in {secs:.1} s", PENDULUM_SEEDS.len());
    assert!(random < PENDULUM_RANDOM_BELOW, "random policy return {random:.1}");
    for (seed, (before, after)) in PENDULUM_SEEDS.iter().zip(&results) {
        assert!(*before < PENDULUM_RANDOM_BELOW, "seed {seed}: untrained policy already good? {before:.1}");
        assert!(*after > PENDULUM_SOLVED, "seed {seed}: SAC did not swing up the pendulum: {after:.1} (random {random:.1})");
    }
}
