//! Gait-transition environment (thesis ch.3): reward terms, power model, action mapping,
//! closed-loop trot ramp, ES improvement, checkpoint round trip.

use hilo_tasks::gait_transition::*;

#[test]
#[ignore = "probe: cargo nextest run -p hilo-tasks --run-ignored only probe_ -- --nocapture"]
fn probe_trot_ramp_timing() {
    for sim_dt in [0.001, 0.002] {
        for (name, g) in [("slow-trot", trot_prior()), ("fly-trot", GaitAction { frequency_hz: 4.0, swing_ratio: 0.6, offsets: [std::f64::consts::PI, std::f64::consts::PI, 0.0] })] {
            let cfg = GaitTransitionConfig { sim_dt, ..GaitTransitionConfig::default() };
            let mut env = GaitTransitionEnv::new(cfg).unwrap();
            env.reset_episode(1).unwrap();
            let t0 = std::time::Instant::now();
            let mut ret = 0.0;
            let mut n = 0;
            for _ in 0..400 {
                let fell = env.step_gait(&g);
                ret += env.last().terms.iter().sum::<f64>();
                n += 1;
                if fell { break; }
            }
            eprintln!("sim_dt {sim_dt} {name}: {n} steps, t {:.2}, ret {ret:.0}, v {:.2} vdes {:.2}, wall {:.2}s", env.time(), env.last().v, env.last().v_des, t0.elapsed().as_secs_f64());
        }
    }
}

use hilo_tasks::gait_transition::eval::{classify, hand_gaits, GaitClass};
use hilo_tasks::run::{load_policy, Policy, PolicyRunner, RunConfig, TaskObjective, TrainAlgo};
use hilo_tasks::task::Task;
use hilo_learn::es::Objective;
use std::f64::consts::PI;
use std::sync::Arc;

#[test]
fn reward_terms_match_a_hand_computation() {
    let w = RewardWeights { alive: 3.0, w_speed: 1.0, w_energy: 0.37, mass: 15.0, min_speed: 0.3 };
    // v̄ = 1.0, v = 0.8, P = 147 W: s = 0.2, speed −0.04, energy −0.37·147/(15·9.8·1) = −0.37.
    let t = w.terms(1.0, 0.8, 147.0);
    assert!((t[0] - 3.0).abs() < 1e-12);
    assert!((t[1] + 0.04).abs() < 1e-12, "{t:?}");
    assert!((t[2] + 0.37).abs() < 1e-12, "{t:?}");
    // Below 0.3 m/s the denominators use 0.3; the relative error is clipped at 1.
    let t = w.terms(0.1, 2.0, 44.1);
    assert!((t[1] + 1.0).abs() < 1e-12, "{t:?}");
    assert!((t[2] + 0.37 * 44.1 / (15.0 * 9.8 * 0.3)).abs() < 1e-12, "{t:?}");
    // The reference's per-step coefficient 0.0025 = w_e / (m g).
    assert!((0.37_f64 / (15.0 * 9.8) - 0.0025).abs() < 2e-5);
}

#[test]
fn power_model_is_clamped_and_alpha_follows_the_gear_ratio() {
    assert!((motor_power(2.0, 3.0, 0.3) - (6.0 + 1.2)).abs() < 1e-12);
    // Braking (negative mechanical power) larger than the heat: clamped at 0 (no regeneration).
    assert_eq!(motor_power(2.0, -3.0, 0.3), 0.0);
    assert!((motor_power(2.0, -0.5, 0.3) - (-1.0 + 1.2)).abs() < 1e-12, "heat exceeds braking: positive");
    // Per-motor clamp before the sum.
    assert!((power(&[2.0, 2.0], &[3.0, -3.0], 0.3) - 7.2).abs() < 1e-12);
    // eq. 3.20: 25 / 9.1² ≈ 0.30; Go1 from its model gear ratio 6.33.
    assert!((heat_coefficient(25.0, 9.1) - 0.3019).abs() < 1e-3);
    let a1 = GaitTransitionEnv::new(GaitTransitionConfig::default()).unwrap();
    assert_eq!(a1.alpha(), 0.3);
    assert_eq!(a1.weights().mass, 15.0);
    let go1 = GaitTransitionEnv::new(GaitTransitionConfig { robot: "go1".into(), ..GaitTransitionConfig::default() }).unwrap();
    let g = go1.model().joints[0].motor.gear_ratio;
    assert!((go1.alpha() - 25.0 / (g * g)).abs() < 1e-12 && (go1.alpha() - 0.624).abs() < 0.01, "{}", go1.alpha());
}

#[test]
fn action_mapping_covers_the_ranges_and_round_trips() {
    let lo = GaitAction::from_action(&[-1.0; 8]);
    let hi = GaitAction::from_action(&[5.0; 8]);
    assert!((lo.frequency_hz - 0.001).abs() < 1e-12 && (hi.frequency_hz - 4.0).abs() < 1e-12);
    assert!((lo.swing_ratio - 0.01).abs() < 1e-12 && (hi.swing_ratio - 0.99).abs() < 1e-12);
    // (sin, cos) = (-1, -1) → −3π/4.
    assert!((lo.offsets[0] + 0.75 * PI).abs() < 1e-12);
    let nan = GaitAction::from_action(&[f32::NAN; 8]);
    assert!(nan.frequency_hz.is_finite() && nan.swing_ratio.is_finite() && nan.offsets.iter().all(|x| x.is_finite()));
    for (name, g) in hand_gaits() {
        let back = GaitAction::from_action(&g.to_action());
        assert!((back.frequency_hz - g.frequency_hz).abs() < 1e-6, "{name}");
        assert!((back.swing_ratio - g.swing_ratio).abs() < 1e-6, "{name}");
        for k in 0..3 {
            let d = (back.offsets[k] - g.offsets[k]).rem_euclid(2.0 * PI);
            assert!(d.min(2.0 * PI - d) < 1e-6, "{name} offset {k}");
        }
        let p = back.params();
        assert_eq!(p.phase_offsets[0], 0.0);
    }
    // The initial thesis policy with the trot prior commands the prior.
    let pol = thesis_policy(OBS_DIM);
    let x = initial_params(&pol, Some(trot_prior()), HiddenInit::Reference, 1);
    let mut act = [0.0f32; 8];
    pol.act(&x, &[0.5, 0.4, 0.0, 0.0], &mut act, &mut pol.scratch());
    let g = GaitAction::from_action(&act);
    assert!((g.frequency_hz - 2.0).abs() < 0.05 && (g.swing_ratio - 0.5).abs() < 0.02, "{g:?}");
    assert_eq!(classify(g.offsets, g.swing_ratio, 0.0), GaitClass::Trot);
}

/// Largest |a(0) + a(2.5) − 2 a(1.25)| over the 8 outputs' pre-tanh values, for speed
/// observations [v, v, 0, 0] (how far from affine in the speed the policy with parameters `x` is).
fn speed_curvature(pol: &hilo_learn::es::EsPolicy, x: &[f32]) -> f64 {
    let mut act = [0.0f32; 8];
    let mut out = Vec::new();
    for v in [0.0f32, 1.25, 2.5] {
        pol.act(x, &[v, v, 0.0, 0.0], &mut act, &mut pol.scratch());
        out.push(act.map(|a| (a as f64).clamp(-0.999999, 0.999999).atanh()));
    }
    (0..8).map(|k| (out[0][k] + out[2][k] - 2.0 * out[1][k]).abs()).fold(0.0, f64::max)
}

#[test]
fn hidden_init_sets_how_nonlinear_in_the_speed_the_policy_starts() {
    let pol = thesis_policy(OBS_DIM);
    let hilo_learn::es::EsPolicy::Mlp(spec) = &pol else { panic!("thesis policy is an MLP") };
    let (w0, b0) = spec.offsets(0);
    let (w1, b1) = spec.offsets(1);
    let std = |v: &[f32]| (v.iter().map(|&x| (x as f64).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    let mut curv = Vec::new();
    for init in [HiddenInit::Reference, HiddenInit::FanIn] {
        let mut x = initial_params(&pol, Some(trot_prior()), init, 5);
        // Output weights start at zero: both commands the trot prior at every speed.
        for v in [0.0f32, 1.0, 2.5] {
            let mut act = [0.0f32; 8];
            pol.act(&x, &[v, v, 0.0, 0.0], &mut act, &mut pol.scratch());
            let g = GaitAction::from_action(&act);
            assert!((g.frequency_hz - 2.0).abs() < 0.05 && classify(g.offsets, g.swing_ratio, 0.0) == GaitClass::Trot, "{init:?} v {v}: {g:?}");
        }
        assert!(x[w1..b1].iter().all(|&w| w == 0.0), "{init:?}: output weights start at zero");
        let (w, b) = (&x[w0..b0], &x[b0..b0 + 256]);
        match init {
            HiddenInit::Reference => {
                assert!((std(w) - 0.01).abs() < 0.001, "N(0, 0.01²) weights, rms {}", std(w));
                assert!(b.iter().all(|&v| v == 0.0), "zero biases");
            }
            HiddenInit::FanIn => {
                // U(±1/√4): inside ±0.5 with rms 0.5/√3.
                for v in [w, b] {
                    assert!(v.iter().all(|x| x.abs() <= 0.5), "U(±0.5)");
                    assert!((std(v) - 0.5 / 3f64.sqrt()).abs() < 0.03, "rms {}", std(v));
                }
            }
        }
        let mut rng = hilo_learn::rng::Rng::new(2);
        for v in &mut x[w1..b1] {
            *v = 0.1 * rng.normal() as f32;
        }
        curv.push(speed_curvature(&pol, &x));
    }
    eprintln!("pre-activation bend over 0 … 2.5 m/s: reference {:.2e}, fan-in {:.2e}", curv[0], curv[1]);
    // With the same output weights, the reference init is affine in the speed to within 1e-3 of
    // pre-activation; the fan-in features bend the output by two orders of magnitude more.
    assert!(curv[0] < 1e-3, "reference curvature {}", curv[0]);
    assert!(curv[1] > 0.1, "fan-in curvature {}", curv[1]);
}

#[test]
fn table_3_1_gaits_are_classified_as_the_thesis_names_them() {
    let want = [GaitClass::Walk, GaitClass::Trot, GaitClass::Trot, GaitClass::FlyTrot];
    for ((name, g), w) in hand_gaits().into_iter().zip(want) {
        assert_eq!(classify(g.offsets, g.swing_ratio, if g.swing_ratio > 0.5 { 0.1 } else { 0.0 }), w, "{name}");
    }
    assert_eq!(classify([0.0, 0.0, 0.0], 0.5, 0.0), GaitClass::Other, "pronk");
    assert_eq!(classify([PI, 0.0, PI], 0.5, 0.0), GaitClass::Other, "pace");
}

#[test]
fn hand_tuned_trot_runs_a_short_ramp_without_falling() {
    let cfg = GaitTransitionConfig { episode_steps: 60, profile: SpeedProfile { max_speed: 1.0, ramp_seconds: 2.0 }, ..GaitTransitionConfig::default() };
    let mut env = GaitTransitionEnv::new(cfg).unwrap();
    let mut obs = vec![0.0f32; OBS_DIM];
    env.reset_episode(1).unwrap();
    let mut terms = [0.0; 3];
    let mut last_v = 0.0;
    for k in 0..60 {
        let fell = env.step_gait(&trot_prior());
        assert!(!fell, "fell at policy step {k}");
        for i in 0..3 {
            terms[i] += env.last().terms[i];
        }
        last_v = env.last().v;
    }
    env.observe(&mut obs);
    eprintln!("terms {terms:?}, v {last_v:.2}, obs {obs:?}");
    assert!((terms[0] - 60.0 * 25.0 * 3.0).abs() < 1e-6, "alive bonus per controller step");
    assert!(terms[1] < 0.0 && terms[2] < 0.0);
    assert!((last_v - 1.0).abs() < 0.3, "tracks the ramp: v = {last_v}");
    assert!((obs[0] - 1.0).abs() < 1e-6 && (obs[1] - 1.0).abs() < 0.35, "obs = [v̄, v̂]: {obs:?}");
    // Energy is being spent, CoT in a plausible range.
    let cot = -terms[2] / (0.37 * 1500.0);
    assert!(cot > 0.1 && cot < 10.0, "mean energy penalty / w_e = {cot}");
}

#[test]
fn extended_observation_has_imu_joints_and_phases() {
    let cfg = GaitTransitionConfig { extended_obs: true, episode_steps: 4, ..GaitTransitionConfig::default() };
    let mut env = GaitTransitionEnv::new(cfg).unwrap();
    let mut obs = vec![0.0f32; OBS_DIM_EXTENDED];
    env.reset_episode(1).unwrap();
    env.step_gait(&trot_prior());
    env.observe(&mut obs);
    assert!(obs.iter().all(|x| x.is_finite()));
    // hip-pitch joints near the standing pose, unit phase vectors
    assert!((obs[10 + 1] - 0.9).abs() < 0.4, "{obs:?}");
    for l in 0..4 {
        let n = obs[22 + 2 * l].hypot(obs[23 + 2 * l]);
        assert!((n - 1.0).abs() < 1e-5);
    }
}

#[test]
fn flat_baselines_drive_the_joints_through_the_pd_and_observe_imu_and_joints() {
    use hilo_tasks::gait_transition::flat::{E2E_SCALE, PMTG_ACT_DIM};
    use hilo_tasks::gait_transition::footfall::analyse;
    let base = GaitTransitionConfig { episode_steps: 60, ..GaitTransitionConfig::default() };
    for (arch, od, ad) in [(Architecture::Hierarchical, 4, 8), (Architecture::E2e, 22, 12), (Architecture::Pmtg, 24, PMTG_ACT_DIM)] {
        let task = GaitTransitionTask::new(GaitTransitionConfig { architecture: arch, ..base.clone() }).unwrap();
        assert_eq!((task.obs_spec().policy_dim(), task.action_spec().dim()), (od, ad), "{arch:?}");
        assert_eq!(task.action_prior().is_some(), arch == Architecture::Hierarchical, "only the gait policy starts from the trot prior");
    }
    let bad = GaitTransitionConfig { architecture: Architecture::E2e, extended_obs: true, ..base.clone() };
    assert!(GaitTransitionTask::new(bad).unwrap_err().to_string().contains("extended_obs"));

    // E2E: zero action holds the standing pose; an action on FR's calf moves it to its target
    let mut env = GaitTransitionEnv::new(GaitTransitionConfig { architecture: Architecture::E2e, ..base.clone() }).unwrap();
    let q0: Vec<f64> = env.model().default_joint_pos.clone();
    env.reset_episode(1).unwrap();
    assert!(env.step_gait(&trot_prior()), "a fixed gait needs the MPC: step_gait reports failure");
    env.reset_episode(1).unwrap();
    for _ in 0..20 {
        assert!(!env.step_action(&[0.0; 12]));
    }
    let obs = env.obs().to_vec();
    assert_eq!(obs.len(), 22);
    // within the PD's sag under the robot's weight (kp 100: ≈ 0.06 rad at the calves)
    for j in 0..12 {
        assert!((obs[10 + j] as f64 - q0[j]).abs() < 0.1, "joint {j}: {} vs {}", obs[10 + j], q0[j]);
    }
    assert!(obs[4].abs() < 0.02 && obs[5].abs() < 0.05, "roll/pitch {:?}", &obs[4..6]);
    assert!(env.last().v.abs() < 0.05 && !env.last().fell);
    let mut a = [0.0f32; 12];
    a[2] = 0.25;
    for _ in 0..4 {
        env.step_action(&a);
    }
    let target = q0[2] + 0.25 * E2E_SCALE[2];
    let (before, q) = (obs[12] as f64, env.obs()[12] as f64);
    assert!((q - target).abs() < 0.1 && q - before > 0.08, "FR calf {q} vs target {target} (before {before})");

    // PMTG: zero action runs the trot TG at 2 Hz; all four feet step and the phase is observed
    let cfg = GaitTransitionConfig { architecture: Architecture::Pmtg, ..base };
    let dt_pol = cfg.control_dt * cfg.policy_every as f64;
    let mut env = GaitTransitionEnv::new(cfg).unwrap();
    env.state_mut().log_contacts = true;
    env.reset_episode(1).unwrap();
    let mut feet = Vec::new();
    let n = 40;
    for _ in 0..n {
        assert!(!env.step_action(&[0.0; PMTG_ACT_DIM]), "the TG trot fell");
        feet.extend_from_slice(&env.state().foot_log);
    }
    let f = analyse(&feet[feet.len() / 2..], 0.002);
    assert_eq!(f.stepping_legs, 4, "{f:?}");
    assert!((f.frequency_hz - 2.0).abs() < 0.15, "{f:?}");
    let phase = (std::f64::consts::TAU * 2.0 * n as f64 * dt_pol).rem_euclid(std::f64::consts::TAU);
    let o = env.obs();
    assert!((o[22] as f64 - phase.sin()).abs() < 1e-4 && (o[23] as f64 - phase.cos()).abs() < 1e-4, "{:?} vs {phase}", &o[22..]);
}

#[test]
fn cmaes_improves_the_objective_on_a_tiny_budget() {
    use hilo_learn::es::{Cmaes, CmaesConfig};
    // 2 s episodes ramping to 1.5 m/s; start from the reference's zero output (a 2 Hz pronk),
    // which the tiny budget must beat.
    let cfg = GaitTransitionConfig { episode_steps: 40, profile: SpeedProfile { max_speed: 1.5, ramp_seconds: 2.0 }, ..GaitTransitionConfig::default() };
    let pol = thesis_policy(OBS_DIM);
    let x0 = initial_params(&pol, None, HiddenInit::Reference, 3);
    let obj = TaskObjective::new(Arc::new(GaitTransitionTask::new(cfg).unwrap()), pol.clone(), 1).unwrap();
    let start = obj.evaluate(&x0, 1, None);
    let x: Vec<f64> = x0.iter().map(|&v| v as f64).collect();
    let mut es = Cmaes::new(CmaesConfig { sigma0: 0.1, popsize: 8, seed: 5, ..CmaesConfig::default() }, &x);
    let mut best = f64::NEG_INFINITY;
    for _ in 0..4 {
        best = best.max(es.step_policy(&obj).max_return);
    }
    let mean: Vec<f32> = es.mean.iter().map(|&v| v as f32).collect();
    let end = obj.evaluate(&mean, 1, None);
    eprintln!("start {:.1} ({} steps), best candidate {best:.1}, mean after {:.1} ({} steps)", start.ret, start.steps, end.ret, end.steps);
    assert!(start.steps < 40, "the zero-output pronk falls within the episode");
    assert!(best > start.ret + 50.0, "best candidate {best} vs start {}", start.ret);
}

#[test]
fn training_writes_the_platform_checkpoint_with_the_prior_and_resumes() {
    // `hilo train gait-transition` with 10-step episodes: the checkpoint holds the thesis policy,
    // which after 1 generation of σ 0.004 still commands the slow-trot prior; resume continues
    let dir = std::env::temp_dir().join(format!("hilo-gt-train-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut cfg = RunConfig { task: GaitTransitionConfig { episode_steps: 10, ..GaitTransitionConfig::default() }, train: hilo_tasks::gait_transition::train::train_settings() };
    cfg.train.iterations = 1;
    cfg.train.es.cmaes.popsize = 4;
    hilo_tasks::run::train::<GaitTransitionTask>(&cfg, &dir, false, &mut |_| {}).unwrap();
    let p = load_policy::<GaitTransitionTask>(&dir).unwrap();
    assert_eq!(p.iteration, 1);
    assert_eq!(p.config, cfg);
    let Policy::Es { shape, .. } = &p.policy else { panic!("an ES checkpoint") };
    assert_eq!(*shape, thesis_policy(OBS_DIM));
    let mut runner = PolicyRunner::new(&p.policy, 1);
    let g = GaitAction::from_action(runner.act(&[1.0, 0.9, 0.0, 0.0], 1));
    assert!((g.frequency_hz - 2.0).abs() < 0.1 && classify(g.offsets, g.swing_ratio, 0.0) == GaitClass::Trot, "{g:?}");
    cfg.train.iterations = 2;
    hilo_tasks::run::train::<GaitTransitionTask>(&cfg, &dir, true, &mut |_| {}).unwrap();
    assert_eq!(load_policy::<GaitTransitionTask>(&dir).unwrap().iteration, 2);
    let lines = std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 2, "one metrics line per generation: {lines}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ppo_logs_every_reward_term() {
    // the runner keys its per-term means `reward/<term>`; the pre-platform task looked up
    // `<term>` and logged NaN for all three
    let dir = std::env::temp_dir().join(format!("hilo-gt-ppo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let task = GaitTransitionConfig { episode_steps: 20, profile: SpeedProfile { max_speed: 1.0, ramp_seconds: 1.0 }, reward_scale: 1.0 / 75.0, ..GaitTransitionConfig::default() };
    let mut cfg = RunConfig { task, train: hilo_tasks::gait_transition::train::train_settings() };
    cfg.train.algo = TrainAlgo::Ppo;
    cfg.train.iterations = 1;
    cfg.train.num_envs = 4;
    cfg.train.ppo.num_steps_per_env = 20;
    hilo_tasks::run::train::<GaitTransitionTask>(&cfg, &dir, false, &mut |_| {}).unwrap();
    let line: serde_json::Value = serde_json::from_str(std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap().lines().next().unwrap()).unwrap();
    let terms: Vec<f64> = ["reward/alive", "reward/speed", "reward/energy"].iter().map(|k| line[k].as_f64().unwrap_or(f64::NAN)).collect();
    assert!(terms.iter().all(|v| v.is_finite()), "{line}");
    // per-episode sums; alive: 3 per controller step × 25 steps × 1/75 = 1 per policy step of
    // an episode that did not fall within it, so its sum is at most the episode length
    let len = line["mean_episode_length"].as_f64().unwrap();
    assert!(terms[0] > 0.0 && terms[0] <= len + 1e-6 && terms[0] > len - 1.0, "{terms:?} vs length {len}");
    assert!(terms[1] <= 0.0 && terms[2] < 0.0, "{terms:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn committed_baselines_reproduce_fig_3_7_e2e_stands_and_pmtg_trots_behind_the_command() {
    // docs/gait_transition.md "Non-hierarchical baselines": the ramp returns and what the
    // measured foot contacts show
    use hilo_tasks::gait_transition::eval::run_ramp;
    use hilo_tasks::gait_transition::footfall::analyse;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gait_transition_baselines");
    let load = |d: &str| load_policy::<GaitTransitionTask>(&std::path::Path::new(root).join(d)).unwrap();
    let (e2e, pmtg) = (load("e2e"), load("pmtg"));
    assert_eq!((e2e.config.task.architecture, pmtg.config.task.architecture), (Architecture::E2e, Architecture::Pmtg));
    let to_rows = |c: &[Vec<bool>]| c.iter().map(|r| [r[0], r[1], r[2], r[3]]).collect::<Vec<_>>();
    let r = run_ramp(&e2e).unwrap();
    assert!(!r.fell && (r.ret - 19694.0).abs() < 1.0, "E2E ramp return {}", r.ret);
    let stands = r.windows.iter().filter(|w| w.2 == GaitClass::Stand).count();
    assert!(stands as f64 >= 0.9 * r.windows.len() as f64, "E2E stands in {stands} of {} windows", r.windows.len());
    let top = r.speed_trace.iter().map(|x| x.2).fold(f64::MIN, f64::max);
    assert!(top < 0.3, "E2E never moves faster than {top} m/s");
    let r = run_ramp(&pmtg).unwrap();
    assert!(!r.fell && (r.ret - 25086.0).abs() < 1.0, "PMTG ramp return {}", r.ret);
    // the measured contacts (every 10 ms) of the last 5 s at v̄ 2.5 m/s: a four-legged trot
    let n = r.foot_contacts.len();
    let f = analyse(&to_rows(&r.foot_contacts[n - 500..]), r.contact_dt);
    assert_eq!(f.stepping_legs, 4, "{f:?}");
    assert!(matches!(f.pattern, GaitClass::Trot | GaitClass::FlyTrot), "{f:?}");
    let tail: Vec<f64> = r.speed_trace.iter().rev().take(100).map(|x| x.2).collect();
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!(mean > 1.5 && mean < 2.0, "PMTG holds {mean} m/s of the 2.5 asked for");
}

#[test]
fn the_three_levers_seeds_reproduce_their_ramps() {
    // docs/gait_transition.md "Retrained with both levers": seeds 1, 2, 3, same settings
    use hilo_tasks::gait_transition::eval::run_ramp;
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gait_transition_levers"));
    for (dir, seed, ret, cot) in [("", 1, 25505.0, 1.020), ("seed2", 2, 25477.0, 1.023), ("seed3", 3, 25477.0, 1.020)] {
        let p = load_policy::<GaitTransitionTask>(&root.join(dir)).unwrap();
        let t = &p.config.task;
        assert_eq!((p.config.train.seed, t.mpc_lateral_velocity_weight, t.swing_clearance), (seed, Some(0.01), Some(0.04)), "{dir}");
        let r = run_ramp(&p).unwrap();
        assert!(!r.fell && (r.ret - ret).abs() < 1.0 && (r.cot - cot).abs() < 5e-4, "seed {seed}: return {} CoT {}", r.ret, r.cot);
    }
}

#[test]
fn committed_checkpoint_reproduces_its_ramp_return_and_matches_the_default_run_config() {
    // the checkpoint migrated from the pre-platform format: the ramp episode's return is the
    // one recorded by the evaluation before the port (eval.json), and `hilo train
    // gait-transition` with built-in defaults is the run that made it
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gait_transition");
    let p = load_policy::<GaitTransitionTask>(std::path::Path::new(dir)).unwrap();
    let defaults = RunConfig { task: GaitTransitionConfig::default(), train: hilo_tasks::gait_transition::train::train_settings() };
    assert_eq!(p.config, defaults);
    let eval: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{dir}/eval/eval.json")).unwrap()).unwrap();
    let mut env = GaitTransitionEnv::new(p.config.task.clone()).unwrap();
    let s = run_episode(&mut env, &p.policy, 7, |_, _| {}).unwrap();
    let want = eval["ramp"]["ret"].as_f64().unwrap();
    assert!(!s.fell && s.steps == 400);
    assert!((s.ret - want).abs() < 1e-9 * want, "ramp return {} vs {want} before the port", s.ret);
}

/// The policy observation that ended environment `i`'s last episode (the hook `train` gives).
fn final_obs(e: &hilo_tasks::vec_env::TaskVecEnv<GaitTransitionTask>, i: usize) -> &[f32] {
    e.slots()[i].final_obs()
}

#[test]
fn sac_trains_resumes_and_loads_as_its_deterministic_actor() {
    // `hilo train gait-transition --set train.algo=sac task.extended_obs=true` on a tiny budget:
    // the checkpoint loads as Policy::Sac whose actions are tanh μ of the actor a SacRunner
    // trains from the same config and seed (bit for bit), the eval and the algorithm table
    // take it, resume continues to the new total and a bad SAC key is named
    use hilo_learn::env::VecEnv;
    use hilo_learn::sac::{deterministic_actions, SacConfig, SacRunner};
    let dir = std::env::temp_dir().join(format!("hilo-gt-sac-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let task = GaitTransitionConfig { episode_steps: 10, extended_obs: true, reward_scale: 1.0 / 75.0, ..GaitTransitionConfig::default() };
    let mut cfg = RunConfig { task, train: hilo_tasks::gait_transition::train::train_settings() };
    cfg.train.algo = TrainAlgo::Sac;
    (cfg.train.iterations, cfg.train.num_envs) = (2, 2);
    cfg.train.sac = SacConfig { actor_hidden: vec![16], critic_hidden: vec![16], batch_size: 8, buffer_size: 500, warmup_steps: 12, steps_per_iteration: 8, ..SacConfig::default() };
    let r = hilo_tasks::run::train::<GaitTransitionTask>(&cfg, &dir, false, &mut |_| {}).unwrap();
    assert_eq!((r.iterations, r.total_steps), (2, 2 * 8 * 2));
    let p = load_policy::<GaitTransitionTask>(&dir).unwrap();
    assert_eq!((p.iteration, p.total_steps), (2, 32));
    assert_eq!(p.config, cfg);
    let Policy::Sac(actor) = &p.policy else { panic!("an SAC checkpoint, got {:?}", p.policy) };
    assert_eq!((actor.spec.input(), actor.spec.output_dim()), (OBS_DIM_EXTENDED, 2 * ACT_DIM));
    // the same run straight on hilo-learn's runner
    let env = hilo_tasks::vec_env::TaskVecEnv::new(Arc::new(GaitTransitionTask::new(cfg.task.clone()).unwrap()), 2).unwrap();
    let rc = hilo_learn::runner::RunnerConfig { seed: cfg.train.seed, save_interval: 0, log_dir: None, progress: false };
    let mut runner = SacRunner::new(env, cfg.train.sac.clone(), rc).unwrap().with_final_obs(final_obs);
    let logs = runner.learn(2).unwrap();
    assert!(logs[1].updates > 0, "the budget reaches gradient steps");
    assert_eq!(runner.sac.actor.params, actor.params, "the checkpoint's actor is the trained one");
    // observations from the env (reset, then after random steps), a row of each extended group
    let mut bufs = hilo_learn::env::StepBuffers::new(runner.env.spec());
    runner.env.reset(3, &mut bufs);
    let mut obs = bufs.obs.clone();
    runner.env.step(&[0.3f32; 2 * ACT_DIM], &mut bufs);
    obs.extend_from_slice(&bufs.obs);
    let rows = obs.len() / OBS_DIM_EXTENDED;
    let mut want = vec![0.0f32; rows * ACT_DIM];
    deterministic_actions(&runner.sac.actor, &obs, rows, &mut runner.sac.actor.workspace(rows), &mut want);
    let mut pr = PolicyRunner::new(&p.policy, rows);
    let got = pr.act(&obs, rows).to_vec();
    assert_eq!(got, want, "loaded SAC policy acts as tanh mu of the trained actor");
    assert!(got.iter().all(|a| a.abs() < 1.0) && got.iter().any(|a| a.abs() > 1e-3), "{got:?}");
    // the stochastic head's mean: not the raw μ (the tanh is applied)
    let head = runner.sac.actor.forward(&obs, rows, &mut runner.sac.actor.workspace(rows)).to_vec();
    assert!((0..ACT_DIM).all(|k| (got[k] - head[k].tanh()).abs() < 1e-6) && (0..ACT_DIM).any(|k| (got[k] - head[k]).abs() > 1e-7), "{head:?}");
    // evaluation: an episode, and the algorithm-table row with its label
    let mut genv = GaitTransitionEnv::new(p.config.task.clone()).unwrap();
    let s = run_episode(&mut genv, &p.policy, 7, |_, _| {}).unwrap();
    assert!(s.steps >= 1 && s.ret.is_finite());
    let ecfg = hilo_tasks::gait_transition::eval::EvalConfig { bins: vec![0.5], settle_seconds: 0.1, measure_seconds: 0.2, ..Default::default() };
    let rows = hilo_tasks::gait_transition::eval::algorithm_table(std::slice::from_ref(&dir), &ecfg).unwrap();
    assert_eq!((rows[0].label.as_str(), rows[0].iterations, rows[0].hidden_init), ("SAC (extended obs)", 2, None));
    assert!(rows[0].train_seconds > 0.0, "training time from the SAC metrics lines");
    // resume to 3 iterations: one more metrics line, counters continue
    cfg.train.iterations = 3;
    let r = hilo_tasks::run::train::<GaitTransitionTask>(&cfg, &dir, true, &mut |_| {}).unwrap();
    assert_eq!((r.iterations, r.run_steps), (3, 16));
    assert_eq!(load_policy::<GaitTransitionTask>(&dir).unwrap().iteration, 3);
    let lines = std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 3, "{lines}");
    // an invalid SAC value names its key
    cfg.train.sac.batch_size = 0;
    let e = hilo_tasks::run::train::<GaitTransitionTask>(&cfg, &dir.join("bad"), false, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("train.sac.batch_size"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_mpc_lateral_weight_decides_whether_three_legs_share_the_walks_load() {
    use hilo_tasks::gait_transition::eval::{run_bin, Driver, EvalConfig};
    // the config reaches the controller, and a bad value names the field
    let loose = GaitTransitionConfig { mpc_lateral_velocity_weight: Some(0.01), ..GaitTransitionConfig::default() };
    assert_eq!(GaitTransitionTask::default_controller(&loose).stance.mpc.state_weight[10], 0.01);
    assert_eq!(GaitTransitionTask::default_controller(&GaitTransitionConfig::default()).stance.mpc.state_weight[10], hilo_control::params::TUNED_MPC_STATE_WEIGHT[10]);
    let bad = GaitTransitionConfig { mpc_lateral_velocity_weight: Some(-1.0), ..GaitTransitionConfig::default() };
    assert!(GaitTransitionTask::new(bad).unwrap_err().to_string().contains("mpc_lateral_velocity_weight"));
    // Table 3.1 walk at 0.5 m/s: with the tuned v_y weight the body holds its line and the
    // weight rests on a diagonal pair (the third stance foot carries < 0.38 of the largest
    // load); free to sway, the three share it (> 0.44). Measured 0.295 / 0.524 over this 2 s
    // window (0.29 / 0.52 over the eval's 4 s).
    let ec = EvalConfig { settle_seconds: 1.0, measure_seconds: 2.0, ..EvalConfig::default() };
    let walk = hand_gaits()[0].1;
    let share = |cfg: &GaitTransitionConfig| {
        let r = run_bin(cfg, &ec, Driver::Fixed(walk), 0.5).unwrap();
        assert!(!r.fell);
        let b = r.breakdown;
        // the ledger accounts for the CoT: stance + swing battery = the eq. 3.20 energy
        assert!((b.stance + b.swing - r.cot).abs() < 1e-6 * r.cot.max(1.0), "{b:?} vs CoT {}", r.cot);
        assert!(b.heat > b.work_pos && b.joints[2] > b.joints[0], "{b:?}");
        assert!((b.legs_in_stance[1] - 0.8).abs() < 0.03, "{b:?}");
        b.three_leg_share
    };
    let (tight, free) = (share(&GaitTransitionConfig::default()), share(&loose));
    assert!(tight < 0.38 && free > 0.44, "three-leg load share {tight:.3} (tuned) vs {free:.3} (v_y weight 0.01)");
}

// ---- generalisation tests (thesis Fig. 3.6, `gait_transition::generalise`) ----

use hilo_tasks::gait_transition::eval::Driver;
use hilo_tasks::gait_transition::generalise::{run_setup, schedule_speed, validate_schedule, Case, Failure, GrassPatch, Setup, SpeedSteps, StepCourse};

fn committed_policy() -> hilo_tasks::gait_transition::eval::LoadedPolicy {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gait_transition");
    load_policy::<GaitTransitionTask>(std::path::Path::new(dir)).unwrap()
}

/// Runs `setup` with `driver`, printing the truth every 0.1 s (t, x, z, pitch, v̄, v, f, swing).
fn probe_run(label: &str, cfg: &GaitTransitionConfig, driver: Driver<'_>, setup: &Setup) {
    let dt = cfg.control_dt * cfg.policy_every as f64;
    let steps = (setup.duration() / dt).ceil() as usize;
    let noise = std::env::var("GEN_NOISE").map_or(true, |v| v != "0");
    let mut env = GaitTransitionEnv::new(GaitTransitionConfig { episode_steps: steps, noise, ..cfg.clone() }).unwrap();
    if let Some(t) = setup.terrain() {
        env.set_terrain(t).unwrap();
    }
    match setup {
        Setup::SpeedSteps(s) => env.state_mut().speed_schedule = Some(s.schedule()),
        Setup::Step(c) => env.state_mut().hold_speed = Some(c.speed),
        Setup::Grass(g) => env.state_mut().hold_speed = Some(g.speed),
    }
    env.state_mut().frame_every = Some(0.1);
    env.reset_episode(0).unwrap();
    let mut runner = match driver {
        Driver::Policy(p) => Some(PolicyRunner::new(&p.policy, 1)),
        Driver::Fixed(_) => None,
    };
    for k in 0..steps {
        let (ended, g) = match (&mut runner, driver) {
            (Some(r), _) => {
                let a = r.act_checked(env.obs(), 1, k).unwrap();
                let g = GaitAction::from_action(a);
                (env.step_action(a), g)
            }
            (None, Driver::Fixed(g)) => (env.step_gait(&g), g),
            _ => unreachable!(),
        };
        for f in &env.state().frames {
            let rpy = hilo_model::rpy::quaternion_wxyz_to_rpy([f.q[3], f.q[4], f.q[5], f.q[6]]);
            eprintln!("{label}: t {:.2} x {:.3} z {:.3} pitch {:+.3} roll {:+.3} vdes {:.2} v {:.2} f {:.2} sw {:.2} off {:.2?} c {:?}", f.time, f.q[0], f.q[2], rpy.y, rpy.x, f.v_des, env.last().v, g.frequency_hz, g.swing_ratio, g.offsets, f.contacts);
        }
        if ended {
            eprintln!("{label}: ENDED at {:.2} fell {}", env.time(), env.last().fell);
            break;
        }
    }
}

#[test]
#[ignore = "probe: cargo nextest run -p hilo-tasks --run-ignored only -E 'test(probe_generalisation)' --no-capture"]
fn probe_generalisation() {
    let p = committed_policy();
    let cfg = p.config.task.clone();
    let which = std::env::var("GEN_PROBE").unwrap_or_default();
    let fly = GaitAction::from_params(&hilo_control::gait::GaitPreset::FlyTrot.params());
    if which.contains("step") {
        let s = Setup::Step(StepCourse::nominal());
        probe_run("policy", &cfg, Driver::Policy(&p), &s);
        probe_run("trot", &cfg, Driver::Fixed(trot_prior()), &s);
        let t = GaitTransitionConfig { use_truth: true, ..cfg.clone() };
        probe_run("trot-truth", &t, Driver::Fixed(trot_prior()), &s);
        probe_run("policy-truth", &t, Driver::Policy(&p), &s);
    }
    if which.contains("sweep") {
        let rapid = GaitAction::from_params(&hilo_control::gait::GaitPreset::RapidTrot.params());
        for h in [0.02, 0.04, 0.05, 0.06, 0.07, 0.08, 0.10] {
            let s = Setup::Step(StepCourse { height: h, ..StepCourse::nominal() });
            for (name, d) in [("policy", Driver::Policy(&p)), ("trot", Driver::Fixed(trot_prior())), ("rapid", Driver::Fixed(rapid))] {
                let r = run_setup(&cfg, d, &s, 0, false).unwrap();
                eprintln!("step {h:.2} {name}: success {} {:?}", r.success, r.failure);
            }
        }
        for (top, dur) in [(2.0, 1.0), (2.0, 0.9), (2.0, 0.8), (2.0, 0.7), (2.0, 0.5), (1.5, 0.5), (1.5, 1.0), (2.5, 1.0)] {
            let s = Setup::SpeedSteps(SpeedSteps { top_speed: top, accel_s: dur, brake_s: dur, ..SpeedSteps::nominal() });
            for (name, d) in [("policy", Driver::Policy(&p)), ("fly", Driver::Fixed(fly)), ("rapid", Driver::Fixed(rapid))] {
                let r = run_setup(&cfg, d, &s, 0, false).unwrap();
                eprintln!("speed {top:.1} over {dur:.1} s ({:.1} m/s2) {name}: success {} {:?} top {:?} final {:?}", top / dur, r.success, r.failure, r.top_mean_speed, r.final_speed);
            }
        }
    }
    if which.contains("wall") {
        // what the simulator reports when a trot walks into a 35 cm wall
        let task = GaitTransitionTask::new(GaitTransitionConfig { noise: true, ..cfg.clone() }).unwrap();
        let wall = StepCourse { height: 0.35, ..StepCourse::nominal() };
        let mut core = hilo_tasks::core::EnvCore::new(task.core_config(), wall.terrain(), task.controller_config()).unwrap();
        let mut st = task.new_state(0);
        st.hold_speed = Some(wall.speed);
        task.reset(&mut core, &mut st, &mut hilo_learn::rng::Rng::new(0), 0).unwrap();
        let rapid = GaitAction::from_params(&hilo_control::gait::GaitPreset::RapidTrot.params());
        for _ in 0..200 {
            if let Err(e) = task.step_gait(&mut core, &mut st, &rapid) {
                eprintln!("wall: t {:.3} x {:.3}: {e}", core.world().time(), core.world().sensors().base_position.x);
                break;
            }
            if st.last.fell {
                eprintln!("wall: fell at {:.3}", st.last.time);
                break;
            }
        }
    }
    if which.contains("speed") {
        let s = Setup::SpeedSteps(SpeedSteps { accel_s: 0.6, top_speed: 1.67, ..SpeedSteps::nominal() });
        probe_run("policy", &cfg, Driver::Policy(&p), &s);
        probe_run("fly", &cfg, Driver::Fixed(fly), &s);
        probe_run("trot", &cfg, Driver::Fixed(trot_prior()), &s);
    }
}

#[test]
fn speed_schedule_interpolates_at_hand_computed_points() {
    let pts = SpeedSteps::nominal().schedule();
    assert_eq!(pts, vec![(0.0, 0.0), (0.5, 0.0), (1.5, 2.0), (4.5, 2.0), (5.5, 0.0), (7.5, 0.0)]);
    // before, on and between the corners: 2 m/s² up from 0.5 s, 2 m/s² down from 4.5 s
    for (t, want) in [(-1.0, 0.0), (0.25, 0.0), (0.5, 0.0), (1.0, 1.0), (1.25, 1.5), (1.5, 2.0), (3.0, 2.0), (4.75, 1.5), (5.0, 1.0), (5.5, 0.0), (20.0, 0.0)] {
        assert!((schedule_speed(&pts, t) - want).abs() < 1e-12, "v̄({t}) = {} != {want}", schedule_speed(&pts, t));
    }
    assert_eq!(schedule_speed(&[], 3.0), 0.0);
    // equal times make a jump: the earlier value up to the corner, the later after it
    let jump = [(0.0, 0.5), (1.0, 0.5), (1.0, 2.0)];
    assert_eq!((schedule_speed(&jump, 1.0), schedule_speed(&jump, 1.0 + 1e-9)), (0.5, 2.0));
    assert!(validate_schedule(&pts).is_ok() && validate_schedule(&jump).is_ok());
    for bad in [vec![], vec![(1.0, 0.0), (0.5, 1.0)], vec![(0.0, f64::NAN)], vec![(0.0, 6.0)]] {
        let e = validate_schedule(&bad).unwrap_err().to_string();
        assert!(e.contains("speed_schedule"), "{e}");
    }
    // the env follows the schedule (over hold_speed) and keeps it across resets
    let mut env = GaitTransitionEnv::new(GaitTransitionConfig::default()).unwrap();
    env.state_mut().hold_speed = Some(0.3);
    env.state_mut().speed_schedule = Some(pts.clone());
    env.reset_episode(3).unwrap();
    assert_eq!(env.state().speed_schedule.as_ref(), Some(&pts), "kept across reset");
    assert_eq!(env.state().desired_speed(env.cfg(), 1.25), 1.5);
    for _ in 0..20 {
        assert!(!env.step_gait(&trot_prior()));
    }
    assert!((env.last().v_des - 1.0).abs() < 1e-9, "v̄ at t = 1.0 s: {}", env.last().v_des);
}

#[test]
fn generalisation_settings_are_the_documented_ones() {
    let (s, seed) = Setup::draw(Case::Step, 3, false);
    assert_eq!((s, seed), (Setup::Step(StepCourse { speed: 0.8, riser_x: 1.25, height: 0.08 }), 3));
    // time limit: ramp 0.8 s + 1.5 · 2.25 m / 0.8 m/s + 1 s
    assert!((s.duration() - (0.8 + 1.5 * 2.25 / 0.8 + 1.0)).abs() < 1e-12);
    let t = s.terrain().unwrap();
    assert_eq!((t.height(1.24, 0.0), t.height(1.26, 0.3), t.height(50.0, 0.0)), (0.0, 0.08, 0.08), "one riser, flat top");
    assert_eq!(Setup::draw(Case::SpeedSteps, 4, false).0.duration(), 7.5);
    let (g, _) = Setup::draw(Case::Grass, 2, false);
    assert_eq!(g, Setup::Grass(GrassPatch { speed: 0.8, start_x: 1.5, length: 3.0, class: hilo_sim::material::TerrainClass::ShallowGrass, seed: 2 }));
    let Some(hilo_sim::Terrain::Trail(trail)) = g.terrain() else { panic!("a trail") };
    assert_eq!((trail.class_at(1.0).name(), trail.class_at(3.0).name(), trail.class_at(5.0).name()), ("asphalt", "shallow_grass", "asphalt"));
    assert!((g.target_x().unwrap() - 5.0).abs() < 1e-12);
    // randomised draws: reproducible, inside the documented ranges, not all alike
    let mut deep = 0;
    for k in 0..50 {
        for case in Case::ALL {
            assert_eq!(Setup::draw(case, k, true), Setup::draw(case, k, true));
        }
        let Setup::SpeedSteps(s) = Setup::draw(Case::SpeedSteps, k, true).0 else { panic!() };
        assert!((0.2..=1.0).contains(&s.stand_s) && (1.5..=2.5).contains(&s.top_speed) && (0.5..=1.0).contains(&s.accel_s) && (0.5..=1.0).contains(&s.brake_s), "{s:?}");
        assert_eq!((s.hold_s, s.rest_s), (3.0, 2.0));
        let Setup::Step(c) = Setup::draw(Case::Step, k, true).0 else { panic!() };
        assert!((0.5..=1.2).contains(&c.speed) && (1.0..=1.5).contains(&c.riser_x) && (0.06..=0.10).contains(&c.height), "{c:?}");
        let Setup::Grass(g) = Setup::draw(Case::Grass, k, true).0 else { panic!() };
        assert!((0.5..=1.5).contains(&g.speed) && (1.0..=2.0).contains(&g.start_x) && (2.0..=4.0).contains(&g.length), "{g:?}");
        deep += usize::from(g.class == hilo_sim::material::TerrainClass::DeepGrass);
    }
    assert!((10..=40).contains(&deep), "deep grass in {deep} of 50");
    assert_ne!(Setup::draw(Case::Step, 0, true), Setup::draw(Case::Step, 1, true));
}

#[test]
fn step_case_passes_a_low_step_with_a_hand_tuned_trot_and_fails_at_a_wall() {
    // the Table 3.1 rapid trot at the nominal 0.8 m/s: a 5 cm riser is passed (it passes up to
    // 7 cm, the slow trot up to 5 cm: docs/gait_transition.md), a 35 cm wall is not
    let cfg = GaitTransitionConfig::default();
    let rapid = GaitAction::from_params(&hilo_control::gait::GaitPreset::RapidTrot.params());
    let low = Setup::Step(StepCourse { height: 0.05, ..StepCourse::nominal() });
    let r = run_setup(&cfg, Driver::Fixed(rapid), &low, 0, false).unwrap();
    assert!(r.success && r.failure.is_none(), "{:?}", r.failure);
    assert!(r.final_x >= 2.25 && r.final_x < 2.4, "stops once 1 m past the riser: x {}", r.final_x);
    assert!(r.time < low.duration(), "{} s", r.time);
    let wall = Setup::Step(StepCourse { height: 0.35, ..StepCourse::nominal() });
    let r = run_setup(&cfg, Driver::Fixed(rapid), &wall, 0, false).unwrap();
    assert!(!r.success, "walked over a 35 cm wall: {r:?}");
    match r.failure {
        // walking into the wall ends in a fall or (the trunk inside the wall) a divergence
        Some(Failure::Fell { x, .. } | Failure::Diverged { x, .. } | Failure::ShortOfTarget { x, .. }) => assert!(x < 1.25, "the base stays before the wall: x {x}"),
        f => panic!("unexpected failure {f:?}"),
    }
}

#[test]
fn generalise_options_are_checked() {
    use hilo_tasks::gait_transition::entry::registry_eval;
    use hilo_tasks::registry::RunOptions;
    let p = committed_policy();
    let opts = |sets: &[&str]| RunOptions { seconds: None, seed: 0, sets: sets.iter().map(|s| s.to_string()).collect() };
    for (sets, want) in [
        (&["generalise=1"][..], "generalise must be true or false"),
        (&["generalise=true", "generalise.trials=0"][..], "generalise.trials must be a whole number of trials in [1, 10000], got 0"),
        (&["generalise=true", "generalise.trials=2.5"][..], "generalise.trials must be a whole number"),
        (&["generalise=true", "generalise.trials=lots"][..], "got \"lots\""),
        (&["generalise.trials=3"][..], "generalise.trials needs generalise=true"),
        (&["generalise=true", "hand=false"][..], "hand does not apply with generalise=true"),
        (&["generalise.seed=3"][..], "unknown option `generalise.seed`"),
    ] {
        let e = registry_eval(&p, &opts(sets)).unwrap_err().to_string();
        assert!(e.contains(want), "{sets:?}: {e}");
    }
}
