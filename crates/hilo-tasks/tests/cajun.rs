//! CAJun environment (thesis ch.5): action and observation mapping, the eleven reward terms by
//! hand, termination, a scripted rollout, and the VecEnv contract (auto-reset, terminated vs
//! truncated).

use hilo_learn::env::{StepBuffers, VecEnv};
use hilo_sim::Terrain;
use hilo_tasks::cajun::*;
use std::f64::consts::{FRAC_PI_2, PI};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn action_mapping_by_hand() {
    let m = ActionMap::new(Gait::Pronk);
    // a = -1 → lower bounds, +1 → upper, 0 → mid-range
    let lo = m.decode(&[-1.0; ACT_DIM]);
    assert!(close(lo.frequency, 0.5, 1e-12) && close(lo.vx, -3.0, 1e-12) && close(lo.vz, -3.0, 1e-12) && close(lo.pitch_rate, -2.5, 1e-12));
    assert_eq!(lo.out_of_bound, 0.0);
    let hi = m.decode(&[1.0; ACT_DIM]);
    assert!(close(hi.frequency, 3.999, 1e-12) && close(hi.front[2], 0.2, 1e-12) && close(hi.front[1], 1e-3, 1e-12) && close(hi.rear[0], 0.1, 1e-12));
    let mid = m.decode(&[0.0; ACT_DIM]);
    assert!(close(mid.frequency, 0.5 * (0.5 + 3.999), 1e-12) && close(mid.vx, 0.0, 1e-12) && close(mid.front[2], 0.1, 1e-12));
    // mirrored residuals: channels 9..12 front, 12..15 rear
    let mut a = [0.0f32; ACT_DIM];
    a[9] = 0.5; // front x = -0.1 + 0.75 · 0.2 = 0.05
    a[14] = -1.0; // rear z = 0
    let c = m.decode(&a);
    assert!(close(c.front[0], 0.05, 1e-7) && close(c.rear[0], 0.0, 1e-12) && close(c.rear[2], 0.0, 1e-12));
    // out of bound: a = 3 on the frequency → x = lo + 2 (hi − lo), excess = (hi − lo) → 1; clipped
    let mut a = [0.0f32; ACT_DIM];
    a[0] = 3.0;
    a[2] = -2.0; // v_x = -3 - 3 = -6: excess 3 of range 6 → 0.25
    let c = m.decode(&a);
    assert!(close(c.out_of_bound, 1.0 + 0.25, 1e-9), "{}", c.out_of_bound);
    assert!(close(c.frequency, 3.999, 1e-12) && close(c.vx, -3.0, 1e-12));
    // NaN reads as mid-range, round trip of normalize/denormalize
    let mut a = [0.3f32; ACT_DIM];
    a[4] = f32::NAN;
    let x = m.denormalize(&a);
    assert!(close(x[4], 0.0, 1e-12));
    let back = m.normalize(&x);
    assert!((back[0] - 0.3).abs() < 1e-6 && back[4].abs() < 1e-6);
    // bound differs only in the residual y/z ranges
    let (bl, bh) = Gait::Bound.action_bounds();
    assert_eq!((bl[10], bh[10], bl[11], bh[11]), (-1e-4, 1e-4, -0.001, 0.2));
}

#[allow(clippy::approx_constant, reason = "3.14 is the reference's normalisation bound, not π")]
#[test]
fn observation_mapping_by_hand() {
    let o = ObsInputs {
        goal_offset_world: [0.0, 1.0, -0.032],
        yaw: FRAC_PI_2,
        phase: 2.0 * PI + FRAC_PI_2,
        height: 0.3,
        pitch: 0.314,
        velocity: [2.0, 0.7, -5.0],
        omega: [1.0, -1.57, 3.14],
        feet: [[0.25, -0.1, -0.2]; 4],
    };
    let raw = raw_observation(&o);
    // facing +y, a goal 1 m along +y is 1 m ahead
    assert!(close(raw[0], 1.0, 1e-12) && close(raw[1], 0.0, 1e-12) && close(raw[2], -0.032, 1e-12));
    assert!(close(raw[3], 0.0, 1e-12) && close(raw[4], 1.0, 1e-12));
    // roll, v_y and ω_x are zeroed as in the reference
    assert_eq!((raw[6], raw[9], raw[11]), (0.0, 0.0, 0.0));
    let mut n = [0.0f32; OBS_DIM];
    observation(&o, &mut n);
    let want: [(usize, f32); 12] = [(0, 0.5), (1, 0.0), (2, -0.032), (3, 0.0), (4, 1.0), (5, 0.0), (7, 0.1), (8, 0.5), (10, -0.5), (12, -0.5), (13, 1.0), (14, 0.5)];
    for (k, w) in want {
        assert!((n[k] - w).abs() < 1e-6, "obs[{k}] = {} want {w}", n[k]);
    }
    // foot y −0.1 of ±0.5 → −0.2; z −0.2 of [−0.4, 0] → 0
    assert!((n[15] + 0.2).abs() < 1e-6 && n[16].abs() < 1e-6);
}

fn inputs() -> RewardInputs {
    RewardInputs {
        upright: 0.9,
        desired_contact: [true, true, false, false],
        actual_contact: [true, false, false, true],
        knee_contact: [false, false, false, true],
        foot_vel_xy: [[0.3, 0.4], [1.0, 0.0], [5.0, 5.0], [0.0, 0.0]],
        foot_height: [0.02, 0.02, 0.03, 0.05],
        out_of_bound: 0.25,
        frequency: 2.0,
        base: [0.5, 0.1, 0.62],
        goal: [1.0, 0.1],
        distance: 0.8,
        motor_power: 2500.0,
    }
}

#[test]
fn reward_terms_by_hand() {
    let r = inputs();
    let raw = r.raw_terms();
    // upright = R22
    assert!(close(raw[0], 0.9, 1e-12));
    // contact consistency: legs 0 and 2 agree → 2/4
    assert!(close(raw[1], 0.5, 1e-12));
    // slipping: stance legs 0, 1: (0.09 + 0.16) + 1.0 = 1.25 → / 4 = 0.3125, negated
    assert!(close(raw[2], -0.3125, 1e-12));
    // clearance: swing legs 2, 3: clip(0.01, 0, 0.02)/0.02 = 0.5, clip(0.03) → 1 → 1.5/4
    assert!(close(raw[3], 0.375, 1e-12));
    assert!(close(raw[4], -0.25, 1e-12));
    // one knee of four
    assert!(close(raw[5], -0.25, 1e-12));
    // 1.5 − clip(2, 1.5, 4)
    assert!(close(raw[6], -0.5, 1e-12));
    // ((0.5 − 1)/0.8)² = 0.390625
    assert!(close(raw[7], -0.390625, 1e-12));
    // height clipped at 0.5
    assert!(close(raw[8], 0.5, 1e-12));
    // alive 1; energy clipped at 2000 W
    assert_eq!((raw[9], raw[10]), (1.0, -2000.0));
    let w = r.terms(&REWARD_WEIGHTS);
    for k in 0..NUM_TERMS {
        assert!(close(w[k], raw[k] * REWARD_WEIGHTS[k] * 2.0, 1e-15), "term {k}");
    }
    // CAJun leaves alive and energy out; the end-to-end baseline adds 0.02 and 1e-6
    assert_eq!((w[9], w[10]), (0.0, 0.0));
    let e = r.terms(&E2E_REWARD_WEIGHTS);
    assert!(close(e[9], 0.04, 1e-15) && close(e[10], -2000.0 * 1e-6 * 2.0, 1e-15));
    assert_eq!(&e[..9], &w[..9]);
    // slipping is clipped at 1; frequency below 1.5 gives 0
    let mut r2 = inputs();
    r2.foot_vel_xy = [[10.0, 0.0]; 4];
    r2.frequency = 1.0;
    let raw2 = r2.raw_terms();
    assert_eq!(raw2[2], -1.0);
    assert_eq!(raw2[6], 0.0);
    assert_eq!(REWARD_TERMS.len(), REWARD_WEIGHTS.len());
}

/// A hand-made action: pronk/bound at `f` Hz, forward 0.5 m/s, some upward push, small lift.
fn scripted(gait: Gait, f: f64) -> [f32; ACT_DIM] {
    let m = ActionMap::new(gait);
    let mut x = [0.0; ACT_DIM];
    for k in 0..ACT_DIM {
        x[k] = 0.5 * (m.lo[k] + m.hi[k]);
    }
    x[0] = f;
    x[2] = 0.5;
    x[4] = 0.3;
    x[11] = 0.05;
    x[14] = 0.05;
    m.normalize(&x)
}

#[test]
fn scripted_rollout_is_finite() {
    for gait in [Gait::Pronk, Gait::Bound] {
        let mut env = CajunEnv::new(CajunConfig::for_gait(gait), Terrain::Flat { height: 0.0 }, 3).unwrap();
        let a = scripted(gait, 2.0);
        let mut sums = [0.0; NUM_TERMS];
        let mut steps = 0;
        for _ in 0..150 {
            let out = *env.step_policy(&a);
            steps += 1;
            assert!(out.terms.iter().all(|t| t.is_finite()), "{gait:?}: {:?}", out.terms);
            assert!(out.obs.iter().all(|t| t.is_finite()));
            for k in 0..NUM_TERMS {
                sums[k] += out.terms[k];
            }
            if out.end.is_some() {
                break;
            }
        }
        // 2 Hz for up to 1.5 s: the phase counter advanced by f · t cycles
        let t = steps as f64 * 0.01;
        // (a fall ends the last policy step early, after at least one controller step)
        let cycles = env.phase() / (2.0 * PI);
        assert!(cycles <= 2.0 * t + 1e-6 && cycles >= 2.0 * (t - 0.008) - 1e-6, "{gait:?}: {cycles} cycles in {t} s");
        assert!(env.jumps() <= 3);
        // upright accrues ~0.02 · f · R22 per controller step
        assert!(sums[0] > 0.0 && sums[0] <= 0.02 * 2.0 * 5.0 * steps as f64 + 1e-9);
        eprintln!("{gait:?}: {steps} steps, sums {sums:?}, end {:?}", env.out.end);
    }
}

#[test]
fn tilted_robot_terminates() {
    let mut env = CajunEnv::new(CajunConfig::default(), Terrain::Flat { height: 0.0 }, 1).unwrap();
    let model = env.model().clone();
    let mut q = model.standing_configuration();
    q[2] = 0.4;
    // 80° roll about x: R22 = cos 80° ≈ 0.17 < 0.5
    let h = 80f64.to_radians() / 2.0;
    q[3] = h.cos();
    q[4] = h.sin();
    q[5] = 0.0;
    q[6] = 0.0;
    let v = vec![0.0; model.nv()];
    env.world_mut().reset(&q, &v).unwrap();
    let out = *env.step_policy(&scripted(Gait::Pronk, 2.0));
    assert_eq!(out.end, Some(EndReason::Tilted));
    assert!(EndReason::Tilted.terminal() && !EndReason::TimeOut.terminal());
    // a base below 0.15 m terminates as too low
    let mut env = CajunEnv::new(CajunConfig::default(), Terrain::Flat { height: 0.0 }, 1).unwrap();
    let mut q = model.standing_configuration();
    q[2] = 0.12;
    env.world_mut().reset(&q, &v).unwrap();
    let out = *env.step_policy(&scripted(Gait::Pronk, 2.0));
    assert!(out.end.is_some_and(|e| e.terminal()), "{:?}", out.end);
}

#[test]
fn vec_env_contract_auto_reset_and_truncation() {
    // one jump per episode at ~4 Hz: the episode times out after ≈ 25 policy steps
    let cfg = CajunConfig { max_jumps: 1, ..CajunConfig::for_gait(Gait::Pronk) };
    let mut env = CajunVecEnv::for_config(&cfg, 3).unwrap();
    let spec = env.spec().clone();
    assert_eq!((spec.obs_dim, spec.act_dim, spec.reward_terms.len()), (OBS_DIM, ACT_DIM, NUM_TERMS));
    let mut bufs = StepBuffers::new(&spec);
    env.reset(5, &mut bufs);
    let first_obs = bufs.obs[..OBS_DIM].to_vec();
    // phase 0 at reset: cos = 1, sin = 0
    assert!((first_obs[3] - 1.0).abs() < 1e-6 && first_obs[4].abs() < 1e-6);
    let a: Vec<f32> = (0..3).flat_map(|_| scripted(Gait::Pronk, 3.999)).collect();
    let mut ended = [None; 3];
    for step in 1..=40 {
        env.step(&a, &mut bufs);
        for i in 0..3 {
            let r: f32 = bufs.reward_terms[i * NUM_TERMS..(i + 1) * NUM_TERMS].iter().sum();
            assert!((r - bufs.reward[i]).abs() < 1e-5, "reward is the sum of its terms");
            if bufs.done(i) && ended[i].is_none() {
                ended[i] = Some((step, bufs.terminated[i], bufs.truncated[i]));
                // auto-reset: the new episode's first observation (phase 0), its step counter 0
                let o = &bufs.obs[i * OBS_DIM..(i + 1) * OBS_DIM];
                assert!((o[3] - 1.0).abs() < 1e-6 && o[4].abs() < 1e-6, "env {i} obs {o:?}");
                assert_eq!(env.slots()[i].state.steps, 0);
                assert_eq!(env.slots()[i].state.jumps, 0);
                // the final observation is the ended state's, not the reset one
                let f = &bufs.final_critic_obs[i * OBS_DIM..(i + 1) * OBS_DIM];
                assert!(f.iter().zip(o).any(|(x, y)| (x - y).abs() > 1e-3));
            }
        }
    }
    for (i, e) in ended.iter().enumerate() {
        let (step, terminated, truncated) = e.unwrap_or_else(|| panic!("env {i} never ended"));
        if truncated {
            assert!(!terminated);
            // one cycle at 3.999 Hz = 0.25 s = 25 policy steps
            assert!((25..=26).contains(&step), "env {i} truncated at {step}");
        } else {
            assert!(terminated, "env {i}");
        }
    }
    assert!(ended.iter().any(|e| e.is_some_and(|(_, _, tr)| tr)), "no time-out: {ended:?}");
}

#[test]
fn config_rejects_bad_values() {
    let bad = CajunConfig { distance_range: [1.0, 0.3], ..CajunConfig::default() };
    assert!(bad.validate().is_err());
    let bad = CajunConfig { fixed_frequency: Some(9.0), ..CajunConfig::default() };
    assert!(bad.validate().is_err());
    assert!(CajunEnv::new(CajunConfig { robot: "nope".into(), ..CajunConfig::default() }, Terrain::Flat { height: 0.0 }, 0).is_err());
    assert_eq!(Gait::by_name("BOUND"), Some(Gait::Bound));
    assert_eq!(Gait::by_name("trot"), None);
    let toml = toml::to_string(&CajunConfig::for_gait(Gait::Bound)).unwrap();
    let back: CajunConfig = toml::from_str(&toml).unwrap();
    assert_eq!(back, CajunConfig::for_gait(Gait::Bound));
}

#[test]
fn train_checkpoint_then_eval_round_trip() {
    use hilo_tasks::cajun::eval::{evaluate, load_policy, write_plots, EvalConfig};
    use hilo_tasks::cajun::CajunTask;
    use hilo_tasks::run::{train, RunConfig, TrainSettings};
    let dir = std::env::temp_dir().join(format!("hilo-cajun-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut settings = hilo_tasks::cajun::train::train_settings();
    settings.num_envs = 4;
    settings.ppo.num_steps_per_env = 8;
    settings.iterations = 2;
    settings.seed = 3;
    settings.save_interval = 1;
    let cfg = RunConfig { task: CajunConfig::for_gait(Gait::Bound), train: settings };
    let mut n = 0;
    let r = train::<CajunTask>(&cfg, &dir, false, &mut |_| n += 1).unwrap();
    assert_eq!((n, r.iterations, r.total_steps, r.run_steps), (2, 2, 64, 64));
    let p = load_policy(&dir).unwrap();
    assert_eq!((p.iteration, p.config.task.gait, p.config.train.num_envs), (2, Gait::Bound, 4));
    let ec = EvalConfig { gap_widths: vec![0.3], payloads: vec![0.0, 2.0], ..EvalConfig::default() };
    let rep = evaluate(&dir, &ec, |_, _| {}).unwrap();
    assert_eq!((rep.gaps.len(), rep.payloads.len()), (1, 2));
    // every width is tried from each start; the fraction counts the crossings
    let g = &rep.gaps[0];
    assert_eq!(g.runs.len(), ec.gap_starts.len());
    let n = g.runs.iter().filter(|r| r.1).count();
    assert_eq!((g.crossed, g.crossed_fraction), (n > 0, n as f64 / g.runs.len() as f64));
    assert!(g.runs.iter().all(|r| r.1 == (r.2 > r.0 + 0.3 + 0.5)));
    // the solver defaults to the one trained with
    assert_eq!(rep.solver, hilo_control::stance::StanceSolver::ClosedForm);
    let none = EvalConfig { gap_starts: vec![], ..ec.clone() };
    assert!(evaluate(&dir, &none, |_, _| {}).is_err());
    assert!(rep.distance_6x1m.is_finite() && rep.run_6x1m.jumps <= 6);
    assert!(rep.alternating.per_jump.iter().all(|j| j.command == 1.0 || j.command == 0.3));
    let pngs = write_plots(&rep, &dir.join("eval")).unwrap();
    assert!(pngs.iter().all(|p| p.exists()));
    // a missing checkpoint is a clear error naming the file
    let err = load_policy(&std::env::temp_dir().join("hilo-cajun-missing")).unwrap_err().to_string();
    assert!(err.contains("hilo-cajun-missing") && err.contains(".toml"), "{err}");
    // resuming to 3 iterations: the totals continue, the run's own steps do not
    let more = RunConfig { train: TrainSettings { iterations: 3, ..cfg.train.clone() }, ..cfg.clone() };
    let r2 = train::<CajunTask>(&more, &dir, true, &mut |_| {}).unwrap();
    assert_eq!((r2.total_steps, r2.run_steps), (96, 32));
    assert_eq!(load_policy(&dir).unwrap().iteration, 3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn end_to_end_action_and_joint_command_by_hand() {
    // a = -1 → lower bounds, +1 → upper; an excess is measured and clipped
    let (lo, t) = decode_e2e(&[-1.0; E2E_ACT_DIM]);
    assert!(close(lo.frequency, 0.5, 1e-12) && lo.out_of_bound == 0.0);
    assert_eq!(t, [-0.3, -0.2, -2.4, -0.3, -0.2, -2.4]);
    let mut a = [1.0f32; E2E_ACT_DIM];
    a[3] = 3.0; // calf: x = −2.4 + 2 · 1.2 = 0 → excess 1.2 of range 1.2 → 1, clipped to −1.2
    let (hi, t) = decode_e2e(&a);
    assert!(close(hi.frequency, 3.999, 1e-12) && close(hi.out_of_bound, 1.0, 1e-9) && close(t[2], -1.2, 1e-12));
    assert_eq!((hi.vx, hi.vz, hi.pitch_rate), (0.0, 0.0, 0.0));
    // front targets on FR/FL, rear on RR/RL, left hips mirrored, each within ±0.5 rad of q
    let model = hilo_model::robots::go1();
    let nj = model.nj();
    let q = model.default_joint_pos.clone(); // (0, 0.9, −1.8) per leg
    let mut cmd = hilo_sim::MotorCommand::zeros(nj);
    e2e_motor_command(&model, &[0.2, 1.0, -1.6, -0.1, 0.1, -2.0], &q, &mut cmd);
    let want = [[0.2, 1.0, -1.6], [-0.2, 1.0, -1.6], [-0.1, 0.4, -2.0], [0.1, 0.4, -2.0]];
    for (l, leg) in model.legs.iter().enumerate() {
        for k in 0..3 {
            let j = leg.joints[k];
            assert!(close(cmd.q_des[j], want[l][k], 1e-12), "{} joint {k}: {}", leg.name, cmd.q_des[j]);
            assert_eq!((cmd.kp[j], cmd.kd[j], cmd.tau_ff[j]), (50.0, 0.5, 0.0));
        }
    }
}

#[test]
fn end_to_end_env_steps_and_has_its_action_width() {
    let cfg = CajunConfig { policy: PolicyKind::EndToEnd, distance_range: [1.0, 1.0], ..CajunConfig::for_gait(Gait::Pronk) };
    let mut env = CajunVecEnv::for_config(&cfg, 2).unwrap();
    let spec = env.spec().clone();
    assert_eq!((spec.obs_dim, spec.act_dim), (OBS_DIM, E2E_ACT_DIM));
    let mut bufs = StepBuffers::new(&spec);
    env.reset(1, &mut bufs);
    // the standing pose as targets at 2 Hz: the robot stands, alive and energy accrue
    let x = [2.0, 0.0, 0.9, -1.8, 0.0, 0.9, -1.8];
    let a: Vec<f32> = (0..2).flat_map(|_| (0..E2E_ACT_DIM).map(|k| (2.0 * (x[k] - E2E_ACTION_LOW[k]) / (E2E_ACTION_HIGH[k] - E2E_ACTION_LOW[k]) - 1.0) as f32)).collect();
    for _ in 0..20 {
        env.step(&a, &mut bufs);
        assert!(!bufs.done(0) && !bufs.done(1));
    }
    // alive = 0.02 · f · 5 controller steps per policy step
    assert!(close(bufs.reward_terms[9] as f64, 0.02 * 2.0 * 5.0, 1e-6), "{}", bufs.reward_terms[9]);
    assert!(bufs.reward_terms[10] < 0.0);
    let e = &env.slots()[0];
    assert!((e.core.world().sensors().base_position.z - 0.27).abs() < 0.05);
    assert!(close(e.state.phase / (2.0 * PI), 2.0 * 0.2, 1e-6));
}

#[test]
fn joint_dissipation_scales_the_simulated_joints() {
    let env = CajunEnv::new(CajunConfig { joint_dissipation: 0.5, ..CajunConfig::default() }, Terrain::Flat { height: 0.0 }, 0).unwrap();
    let built = hilo_model::robots::go1();
    for (a, b) in env.model().joints.iter().zip(&built.joints) {
        assert!(close(a.damping, 0.5 * b.damping, 1e-15) && close(a.friction, 0.5 * b.friction, 1e-15));
    }
    assert_eq!(CajunConfig::default().joint_dissipation, 0.0);
    assert!(CajunConfig { joint_dissipation: 1.5, ..CajunConfig::default() }.validate().is_err());
}
