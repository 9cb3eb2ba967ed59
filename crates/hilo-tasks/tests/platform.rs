//! The task platform: env core, generic vector env, reward sink, config layering — checked on
//! the velocity-tracking task.

use hilo_learn::env::{StepBuffers, VecEnv};
use hilo_tasks::core::{ContactClass, CoreConfig, EnvCore};
use hilo_tasks::task::{RewardSink, Task, TaskConfig};
use hilo_tasks::vec_env::TaskVecEnv;
use hilo_tasks::velocity::{VelocityConfig, VelocityTracking};
use std::sync::Arc;

fn task(cfg: VelocityConfig) -> Arc<VelocityTracking> {
    Arc::new(VelocityTracking::new(cfg).unwrap())
}

#[test]
fn contact_classes_cover_feet_limbs_and_trunk() {
    let core = EnvCore::new(&CoreConfig::default(), hilo_sim::Terrain::default(), None).unwrap();
    let c = core.contact_classes();
    for l in 0..4 {
        assert!(c.contains(&ContactClass::Foot(l)), "no foot of leg {l}");
    }
    assert!(c.contains(&ContactClass::Trunk));
    assert!(c.iter().any(|x| matches!(x, ContactClass::Limb(_))), "the Go1's knees/calves are limbs");
}

#[test]
fn zero_action_stands_on_its_feet_without_body_contact() {
    // the reference PD (kp 20, kd 0.5) at the standing pose with a 5 ms physics step: the Go1
    // sags a little but stays up, feet down, no trunk or limb contact, over 4 s
    let cfg = VelocityConfig { noise: hilo_tasks::velocity::ObsNoise { enabled: false, ..Default::default() }, ..VelocityConfig::default() };
    let t = task(cfg);
    let mut env = TaskVecEnv::new(t.clone(), 1).unwrap();
    let mut out = StepBuffers::new(env.spec());
    env.reset(3, &mut out);
    let act = vec![0.0f32; 12];
    for _ in 0..200 {
        env.step(&act, &mut out);
        assert!(!out.terminated[0], "fell while standing still");
    }
    let s = &env.slots()[0].core.snap;
    assert!(s.height > 0.2 && s.height < 0.4, "base height {}", s.height);
    assert!(s.upright() > 0.99, "upright {}", s.upright());
    assert!(env.slots()[0].core.contacts.feet_now.iter().all(|c| *c), "all four feet in contact");
    assert_eq!(env.diverged(), 0);
}

#[test]
fn reward_terms_are_named_once_and_sum_to_the_reward() {
    let t = task(VelocityConfig::default());
    let mut env = TaskVecEnv::new(t.clone(), 3).unwrap();
    let names = env.spec().reward_terms.clone();
    assert_eq!(names.len(), 12);
    assert_eq!(names[11], "clip_to_positive");
    assert_eq!(names[0], "tracking_lin_vel");
    let mut out = StepBuffers::new(env.spec());
    env.reset(1, &mut out);
    let act: Vec<f32> = (0..36).map(|k| ((k * 7 % 11) as f32 - 5.0) * 0.1).collect();
    env.step(&act, &mut out);
    let nt = names.len();
    for i in 0..3 {
        let sum: f32 = out.reward_terms[i * nt..(i + 1) * nt].iter().sum();
        assert!((sum - out.reward[i]).abs() < 1e-6);
        // tracking_lin_vel is weight 1 × exp(..) × dt 0.02: in (0, 0.02]
        let r0 = out.reward_terms[i * nt];
        assert!(r0 > 0.0 && r0 <= 0.02 + 1e-7, "tracking term {r0}");
    }
    // a task that writes terms in another order is caught
    let slot = &env.slots()[0];
    let mut names: Vec<&'static str> = vec!["tracking_ang_vel"];
    let mut vals = vec![0.0; 12];
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| t.rewards(&slot.core, &slot.state, &mut RewardSink::writing(&mut names, &mut vals, 1.0))));
    assert!(caught.is_err());
}

#[test]
fn auto_reset_starts_a_new_episode_and_keeps_the_final_observation() {
    // a 0.1 s episode (5 policy steps) is truncated at step 5
    let cfg = VelocityConfig { episode_s: 0.1, ..VelocityConfig::default() };
    let mut env = TaskVecEnv::new(task(cfg), 2).unwrap();
    let mut out = StepBuffers::new(env.spec());
    env.reset(7, &mut out);
    let act = vec![0.0f32; 24];
    for k in 1..=5 {
        env.step(&act, &mut out);
        assert_eq!(out.truncated[0], k == 5, "step {k}");
        assert!(!out.terminated[0]);
    }
    assert_eq!(env.slots()[0].steps, 0, "reset after the time limit");
    // the new episode's observation: at rest, so the joint rates (×0.05) are ~0 while the
    // final critic observation is the moving end state of the old one
    let od = env.spec().obs_dim;
    let rates = &out.critic_obs[24..36];
    assert!(rates.iter().all(|x| x.abs() < 1e-6), "{rates:?}");
    assert_ne!(&out.final_critic_obs[..od], &out.critic_obs[..od]);
}

#[test]
fn same_seed_same_rollout() {
    let run = || {
        let mut env = TaskVecEnv::new(task(VelocityConfig::default()), 2).unwrap();
        let mut out = StepBuffers::new(env.spec());
        env.reset(11, &mut out);
        let act: Vec<f32> = (0..24).map(|k| (k as f32 * 0.37).sin()).collect();
        for _ in 0..20 {
            env.step(&act, &mut out);
        }
        out.obs.clone()
    };
    assert_eq!(run(), run());
}

#[test]
fn bad_config_values_name_the_key() {
    let mut cfg = VelocityConfig::default();
    cfg.core.sim_dt = 0.5;
    let e = VelocityTracking::new(cfg).unwrap_err().to_string();
    assert!(e.contains("core.sim_dt"), "{e}");
    let mut cfg = VelocityConfig::default();
    cfg.commands.lin_vel_x = [1.0, -1.0];
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("commands.lin_vel_x"), "{e}");
    let mut cfg = VelocityConfig::default();
    cfg.core.robot = "spot".into();
    assert!(cfg.validate().unwrap_err().to_string().contains("spot"));
}

#[test]
fn config_layers_defaults_file_and_overrides_and_names_unknown_keys() {
    use hilo_tasks::config::{commented, layered};
    use hilo_tasks::registry::{find, resolve};
    let entry = find("velocity-tracking").unwrap();
    let defaults = entry.default_config().unwrap();
    let docs = entry.docs();
    // every key of the default config is documented (so `hilo config` explains all of them)
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            out.push(p.clone());
            if let toml::Value::Table(t) = v
                && !p.starts_with("train.ppo")
                && !p.starts_with("train.policy")
            {
                walk(t, &p, out);
            }
        }
    }
    let mut keys = Vec::new();
    walk(&defaults, "", &mut keys);
    let undocumented: Vec<_> = keys.iter().filter(|k| !docs.iter().any(|(d, _)| d == *k)).collect();
    assert!(undocumented.is_empty(), "keys without docs: {undocumented:?}");
    // file then --set, later wins; a bare word is a string
    let file = "[task]\nkp = 30.0\n[task.core]\nrobot = \"a1\"\n";
    let t = layered(&defaults, &docs, Some((file, "f.toml")), &["task.kp=35".into(), "task.core.robot=go1".into(), "task.commands.lin_vel_x=[0.0, 1.0]".into()]).unwrap();
    let cfg: hilo_tasks::run::RunConfig<VelocityConfig> = hilo_tasks::config::decode(t.clone()).unwrap();
    assert_eq!(cfg.task.kp, 35.0);
    assert_eq!(cfg.task.core.robot, "go1");
    assert_eq!(cfg.task.commands.lin_vel_x, [0.0, 1.0]);
    assert_eq!(cfg.task.kd, VelocityConfig::default().kd);
    // unknown keys, in a file or an override, name the dotted key and the known siblings
    let e = layered(&defaults, &docs, Some(("[task]\nkpp = 1\n", "f.toml")), &[]).unwrap_err().to_string();
    assert!(e.contains("f.toml") && e.contains("task.kpp") && e.contains("kp"), "{e}");
    let e = layered(&defaults, &docs, None, &["task.core.gravity=1".into()]).unwrap_err().to_string();
    assert!(e.contains("task.core.gravity") && e.contains("sim_dt"), "{e}");
    let e = layered(&defaults, &docs, None, &["task.core=1".into()]).unwrap_err().to_string();
    assert!(e.contains("is a table"), "{e}");
    // bad values are caught by validate() with the key
    let e = resolve(entry, None, &["train.num_envs=0".into()]).unwrap_err().to_string();
    assert!(e.contains("train.num_envs"), "{e}");
    let e = resolve(entry, None, &["task.kp=stiff".into()]).unwrap_err().to_string();
    assert!(e.contains("kp"), "{e}");
    // the commented TOML parses back to the same table
    let text = commented(&t, &docs, "x").unwrap();
    assert!(text.contains("# Joint PD stiffness"));
    assert_eq!(toml::from_str::<toml::Table>(&text).unwrap(), t);
    assert!(find("moonwalk").err().unwrap().to_string().contains("velocity-tracking"));
}

#[test]
fn training_on_the_platform_learns_to_stand_longer() {
    // 12 PPO iterations on 64 robots: the episodes get longer than the first iteration's
    // (falls become rarer), and a checkpoint written by the run loads back for evaluation
    use hilo_tasks::run::{load_policy, train, RunConfig};
    let dir = std::env::temp_dir().join(format!("hilo-vt-learn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut settings = hilo_tasks::velocity::train_settings();
    settings.num_envs = 64;
    settings.iterations = 12;
    settings.ppo.num_steps_per_env = 24;
    settings.policy.actor_hidden = vec![64, 64];
    settings.policy.critic_hidden = vec![64, 64];
    let cfg = RunConfig { task: VelocityConfig::default(), train: settings };
    let mut lens = Vec::new();
    let r = train::<VelocityTracking>(&cfg, &dir, false, &mut |l| lens.push(l.mean_episode_length)).unwrap();
    assert_eq!(r.iterations, 12);
    assert_eq!(r.diverged, 0);
    let first = lens.iter().copied().find(|x| x.is_finite()).unwrap();
    let best = lens.iter().copied().filter(|x| x.is_finite()).fold(0.0, f64::max);
    assert!(best > 1.5 * first, "episode lengths {lens:?}");
    let p = load_policy::<VelocityTracking>(&dir).unwrap();
    assert_eq!(p.iteration, 12);
    assert_eq!(p.config, cfg);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn evolution_strategies_train_a_registered_task_resume_and_evaluate() {
    // CMA-ES through the same run config: 2 generations, resumed to 4, equal to 4 straight;
    // the ES checkpoint loads for evaluation like a PPO one
    use hilo_tasks::run::{load_policy, train, Policy, RunConfig, TrainAlgo};
    let base = std::env::temp_dir().join(format!("hilo-vt-es-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let mut train_cfg = hilo_tasks::velocity::train_settings();
    train_cfg.algo = TrainAlgo::Cmaes;
    train_cfg.es.hidden = vec![8];
    train_cfg.es.cmaes.popsize = 6;
    train_cfg.es.cmaes.sigma0 = 0.1;
    let task = VelocityConfig { episode_s: 0.2, ..VelocityConfig::default() };
    let run = |dir: &std::path::Path, iterations: usize, resume: bool| {
        let cfg = RunConfig { task: task.clone(), train: hilo_tasks::run::TrainSettings { iterations, ..train_cfg.clone() } };
        train::<VelocityTracking>(&cfg, dir, resume, &mut |_| {}).unwrap()
    };
    let straight = base.join("straight");
    let r = run(&straight, 4, false);
    assert_eq!(r.iterations, 4);
    // 4 generations x 6 candidates x 10 policy steps (no falls in 0.2 s)
    assert_eq!(r.total_steps, 4 * 6 * 10);
    let resumed = base.join("resumed");
    run(&resumed, 2, false);
    let r2 = run(&resumed, 4, true);
    assert_eq!((r2.iterations, r2.run_steps), (4, 2 * 6 * 10));
    // resuming with another config names the keys that differ
    let other = RunConfig { task: task.clone(), train: hilo_tasks::run::TrainSettings { iterations: 6, seed: 9, ..train_cfg.clone() } };
    let err = train::<VelocityTracking>(&other, &resumed, true, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("differs in train.seed (1 vs 9)") && !err.contains("iterations"), "{err}");
    let (a, b) = (load_policy::<VelocityTracking>(&straight).unwrap(), load_policy::<VelocityTracking>(&resumed).unwrap());
    match (&a.policy, &b.policy) {
        (Policy::Es { params: pa, .. }, Policy::Es { params: pb, .. }) => assert_eq!(pa, pb, "resumed ES run differs"),
        _ => panic!("expected ES policies"),
    }
    let opts = hilo_tasks::velocity::eval::EvalOptions { episodes: 2, seconds: 0.5, settle: 0.1, commands: vec![[0.5, 0.0, 0.0]], ..Default::default() };
    let rep = hilo_tasks::velocity::eval::evaluate(&a, &opts).unwrap();
    assert!(rep.commands[0].speed_rmse.is_finite());
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn init_from_a_narrower_observation_starts_as_the_old_policy() {
    // a flat (48-entry) checkpoint initialises a policy that also sees the 187-entry height
    // scan: the scan's weights start at zero, so both give the same actions
    use hilo_learn::policy::{ActorCritic, PolicyInference};
    use hilo_tasks::run::{init_from_checkpoint, load_policy, train, Policy, RunConfig};
    let dir = std::env::temp_dir().join(format!("hilo-vt-widen-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut settings = hilo_tasks::velocity::train_settings();
    (settings.num_envs, settings.iterations, settings.ppo.num_steps_per_env) = (8, 1, 4);
    settings.policy.actor_hidden = vec![16];
    settings.policy.critic_hidden = vec![16];
    let cfg = RunConfig { task: VelocityConfig::default(), train: settings.clone() };
    train::<VelocityTracking>(&cfg, &dir, false, &mut |_| {}).unwrap();
    let Policy::Ppo(flat) = load_policy::<VelocityTracking>(&dir).unwrap().policy else { panic!("PPO checkpoint") };
    let mut rng = hilo_learn::rng::Rng::new(4);
    let mut wide = ActorCritic::new(&settings.policy, 48 + 187, 48 + 187, 12, &mut rng);
    init_from_checkpoint(&mut wide, &dir).unwrap();
    let obs: Vec<f32> = (0..48 + 187).map(|k| ((k * 37 % 19) as f32 - 9.0) * 0.1).collect();
    let a_wide = PolicyInference::new(&wide, 1).act(&wide, &obs, 1).to_vec();
    let a_flat = PolicyInference::new(&flat, 1).act(&flat, &obs[..48], 1).to_vec();
    assert_eq!(a_wide, a_flat);
    // other hidden layers are refused, naming the checkpoint
    let mut other = ActorCritic::new(&hilo_learn::policy::ActorCriticConfig { actor_hidden: vec![8], critic_hidden: vec![8], ..settings.policy.clone() }, 48, 48, 12, &mut rng);
    let e = init_from_checkpoint(&mut other, &dir).unwrap_err().to_string();
    assert!(e.contains("train.init_from") && e.contains("hidden"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn spawning_on_every_curriculum_terrain_keeps_the_feet_above_ground() {
    // the hardest level of each terrain type, many seeds: no foot starts inside the terrain
    // (that is a penetration the simulator reports as divergence)
    let mut cfg = VelocityConfig::default();
    cfg.terrain.enabled = true;
    let top = cfg.terrain.levels - 1;
    let t = task(cfg.clone());
    for column in 0..hilo_tasks::core::TERRAIN_TYPES.len() {
        for seed in 0..20u64 {
            let mut core = EnvCore::new(&cfg.core, cfg.terrain.terrain(column, top, seed), None).unwrap();
            core.reset_standing(seed, [0.0; 3]).unwrap();
            let d = core.world_mut().min_distance();
            // (spheres on slopes: the contact distance along the normal is a little shorter than
            // the vertical clearance the lift ensures)
            assert!(d > -2e-3, "type {} seed {seed}: deepest point {d} m below the ground", hilo_tasks::core::TERRAIN_TYPES[column]);
            core.step_policy().unwrap();
        }
    }
    let _ = t;
}

#[test]
fn heading_commands_steer_the_yaw_rate_towards_the_heading() {
    let mut cfg = VelocityConfig::default();
    cfg.commands.heading_command = true;
    let mut env = TaskVecEnv::new(task(cfg), 4).unwrap();
    let mut out = StepBuffers::new(env.spec());
    env.reset(2, &mut out);
    env.step(&[0.0f32; 48], &mut out);
    for s in env.slots() {
        let yaw = s.core.snap.rpy.z;
        let c = s.state.cmd;
        let err = (c.heading - yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!((c.command[2] - (0.5 * err).clamp(-1.0, 1.0)).abs() < 1e-12, "heading {} yaw {yaw} command {}", c.heading, c.command[2]);
    }
    // the headings differ between environments (sampled), so do the commands
    assert!(env.slots().windows(2).any(|w| w[0].state.cmd.heading != w[1].state.cmd.heading));
}

#[test]
fn platform_pieces_match_hand_computed_cases() {
    use hilo_tasks::core::terms::soft_limits;
    use hilo_tasks::core::{add_uniform_noise, CommandRanges, TerrainCurriculum, VelocityCommand};
    let mut rng = hilo_learn::rng::Rng::new(4);
    // curriculum rule: up above 4 m, down below the threshold, random past the top, 0 when off
    let c = TerrainCurriculum { enabled: true, levels: 5, ..TerrainCurriculum::default() };
    assert_eq!(c.next_level_by_distance(2, 4.5, 4.0, 1.0, &mut rng), 3);
    assert_eq!(c.next_level_by_distance(2, 0.5, 4.0, 1.0, &mut rng), 1);
    assert_eq!(c.next_level_by_distance(0, 0.5, 4.0, 1.0, &mut rng), 0);
    assert_eq!(c.next_level_by_distance(2, 2.0, 4.0, 1.0, &mut rng), 2);
    let tops: Vec<usize> = (0..50).map(|_| c.next_level_by_distance(4, 9.0, 4.0, 1.0, &mut rng)).collect();
    assert!(tops.iter().all(|&l| l < 5) && tops.iter().any(|&l| l != tops[0]), "random level past the top: {tops:?}");
    assert_eq!(TerrainCurriculum::default().next_level_by_distance(3, 9.0, 4.0, 1.0, &mut rng), 0);
    // soft limits: middle ± 0.9 half range
    let m = hilo_model::robots::go1();
    let (lo, hi) = soft_limits(&m, 0.9);
    let j = &m.joints[1];
    assert!((lo[1] - (j.lower + 0.05 * (j.upper - j.lower))).abs() < 1e-12 && (hi[1] - (j.upper - 0.05 * (j.upper - j.lower))).abs() < 1e-12);
    // noise stays within its half-width, none where the width is 0 or noise is off; clipped
    let clean = [1.0f32, 2.0, 50.0];
    let mut out = [0.0f32; 3];
    add_uniform_noise(&clean, &[0.1, 0.0, 0.0], true, 10.0, &mut rng, &mut out);
    assert!((out[0] - 1.0).abs() <= 0.1 && out[0] != 1.0 && out[1] == 2.0 && out[2] == 10.0, "{out:?}");
    add_uniform_noise(&clean, &[0.1, 0.0, 0.0], false, 100.0, &mut rng, &mut out);
    assert_eq!(out, clean);
    // commands: resampled every resample_s / dt steps, small planar commands zeroed, fixed kept
    let r = CommandRanges { resample_s: 0.1, zero_below: 0.3, ..CommandRanges::default() };
    let mut cmd = VelocityCommand::default();
    cmd.reset(&r, 0.02, 0.0, &mut rng);
    assert_eq!(cmd.until_resample, 5);
    let first = cmd.command;
    for _ in 0..4 {
        cmd.step(&r, 0.02, 0.0, &mut rng);
        assert_eq!(cmd.command, first);
    }
    cmd.step(&r, 0.02, 0.0, &mut rng);
    assert!(cmd.command != first && cmd.until_resample == 5);
    for _ in 0..200 {
        cmd.reset(&r, 0.02, 0.0, &mut rng);
        let p = cmd.command[0].hypot(cmd.command[1]);
        assert!(p == 0.0 || p >= 0.3, "planar command {p} below zero_below survived");
    }
    let mut fixed = VelocityCommand { command: [0.7, 0.0, 0.2], fixed: true, ..VelocityCommand::default() };
    fixed.reset(&CommandRanges { heading_command: true, ..r.clone() }, 0.02, 1.0, &mut rng);
    assert_eq!(fixed.command, [0.7, 0.0, 0.2]);
}

#[test]
fn the_final_observation_of_an_ended_episode_is_the_one_a_longer_episode_sees_then() {
    // same seed and actions; one env's episode is cut at step 5, the other's goes on: the cut
    // one's final_obs must be the other's observation after step 5, and differ from its own
    // (reset) observation
    let run = |episode_s: f64| {
        let cfg = VelocityConfig { episode_s, ..VelocityConfig::default() };
        let mut env = TaskVecEnv::new(task(cfg), 1).unwrap();
        let mut out = StepBuffers::new(env.spec());
        env.reset(3, &mut out);
        let act: Vec<f32> = (0..12).map(|k| 0.3 * (k as f32).sin()).collect();
        for _ in 0..5 {
            env.step(&act, &mut out);
        }
        (out.clone(), env.slots()[0].final_obs().to_vec())
    };
    let (short, final_obs) = run(0.1);
    let (long, _) = run(0.2);
    assert!(short.truncated[0] && !long.truncated[0]);
    assert_eq!(final_obs, long.obs);
    assert_ne!(final_obs, short.obs);
}

#[test]
fn every_registered_task_makes_a_type_erased_env_with_its_layouts() {
    use hilo_tasks::registry;
    for entry in registry::tasks() {
        let t = registry::resolve(*entry, None, &[]).unwrap();
        let mut env = entry.make_env(t, 2, 0).unwrap();
        let (os, acts) = (env.obs_spec(), env.action_spec());
        assert_eq!(env.spec().obs_dim, os.policy_dim(), "{}", entry.name());
        assert_eq!(env.spec().act_dim, acts.dim(), "{}", entry.name());
        assert_eq!(env.q(1).len(), env.model().nq(), "{}", entry.name());
        assert!(env.policy_dt() > 0.0 && env.max_episode_steps() > 0);
        let mut out = StepBuffers::new(env.spec());
        env.reset(1, &mut out);
        let mid: Vec<f32> = (0..2).flat_map(|_| acts.low.iter().zip(&acts.high).map(|(l, h)| 0.5 * (l + h))).collect();
        env.step(&mid, &mut out);
        assert!(out.obs.iter().all(|x| x.is_finite()), "{}", entry.name());
        assert_eq!(env.episode_end(0).is_some(), out.terminated[0] || out.truncated[0]);
    }
    let e = registry::find("velocity-tracking").unwrap();
    let bad = registry::resolve(e, None, &["task.no_such_key=1".into()]).unwrap_err().to_string();
    assert!(bad.contains("no_such_key"), "{bad}");
}

#[test]
fn every_pretrained_checkpoint_is_detected_as_its_task_with_its_layouts() {
    // `hilo export onnx` finds the task from the checkpoint alone; the three versatile-jumping
    // ablations are not in the registry's pretrained list but are that task's checkpoints too
    use hilo_tasks::registry::{detect, find};
    use hilo_tasks::run::Policy;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints");
    // (folder, task, PPO, observation normaliser: ARS normalises, CMA-ES and PPO do not here)
    let cases = [
        ("cajun/pronk", "cajun", true, false),
        ("cajun/bound", "cajun", true, false),
        ("cajun/bound_randomized", "cajun", true, false),
        ("cajun/e2e_pronk", "cajun", true, false),
        ("cajun/e2e_bound", "cajun", true, false),
        ("gait_transition", "gait-transition", false, false),
        ("gait_transition_baselines/e2e", "gait-transition", false, false),
        ("gait_transition_baselines/pmtg", "gait-transition", false, false),
        ("velocity_tracking/flat", "velocity-tracking", true, false),
        ("velocity_tracking/rough", "velocity-tracking", true, false),
        ("versatile_jumping/residual", "versatile-jumping", false, true),
        ("versatile_jumping/policy_only", "versatile-jumping", false, true),
        ("versatile_jumping/end_to_end", "versatile-jumping", false, true),
    ];
    for (dir, name, ppo, normalised) in cases {
        let path = std::path::Path::new(root).join(dir);
        let (entry, p) = detect(&path).unwrap_or_else(|e| panic!("{dir}: {e}"));
        assert_eq!(entry.name(), name, "{dir}");
        let od: usize = p.obs.iter().map(|g| g.len()).sum();
        let (net_in, net_out) = match &p.policy {
            Policy::Ppo(ac) => (ac.actor.spec.input(), ac.act_dim()),
            Policy::Sac(actor) => (actor.spec.input(), actor.spec.output_dim() / 2),
            Policy::Es { shape, norm, .. } => {
                assert_eq!(norm.is_some(), normalised, "{dir}: normaliser");
                assert!(norm.as_ref().is_none_or(|(m, s)| m.len() == od && s.len() == od), "{dir}: normaliser width");
                (shape.obs_dim(), shape.act_dim())
            }
        };
        assert_eq!((matches!(p.policy, Policy::Ppo(_)), net_in, net_out), (ppo, od, p.actions.dim()), "{dir}");
        assert!(p.obs.iter().all(|g| !g.name.is_empty()) && p.actions.names.iter().all(|n| !n.is_empty()), "{dir}: named layouts");
    }
    // a checkpoint of another task is refused naming the key that does not fit
    let e = find("cajun").unwrap().load_policy(&std::path::Path::new(root).join("velocity_tracking/flat")).unwrap_err().to_string();
    assert!(e.contains("env_config") && e.contains("model_latest.toml"), "{e}");
    let e = detect(std::path::Path::new(root)).err().expect("no checkpoint in the checkpoints folder itself").to_string();
    assert!(e.contains("no checkpoint at"), "{e}");
}

#[test]
fn a_shard_steps_exactly_as_its_environments_do_in_the_whole_set() {
    // environments 3..5 built alone (another process's shard) against the same rows of a set of
    // 5: same terrain columns, seeds and resets, so the same observations and rewards bit for bit
    let mut cfg = VelocityConfig::default();
    cfg.terrain.enabled = true;
    let mut whole = TaskVecEnv::new(task(cfg.clone()), 5).unwrap();
    let mut shard = TaskVecEnv::shard(task(cfg), 2, 3).unwrap();
    let (mut ow, mut os) = (StepBuffers::new(whole.spec()), StepBuffers::new(shard.spec()));
    whole.reset(7, &mut ow);
    shard.reset(7, &mut os);
    let od = whole.spec().obs_dim;
    let act = |n: usize, t: usize| -> Vec<f32> { (0..n * 12).map(|k| 0.4 * ((k % 12 + t) as f32).sin()).collect() };
    for t in 0..60 {
        assert_eq!(&ow.obs[3 * od..5 * od], &os.obs[..], "step {t}");
        assert_eq!(&ow.reward[3..5], &os.reward[..], "step {t}");
        whole.step(&act(5, t), &mut ow);
        shard.step(&act(2, t), &mut os);
    }
    // and a shard is not just any two environments
    assert_ne!(&ow.obs[..2 * od], &os.obs[..]);
    assert!(TaskVecEnv::shard(task(VelocityConfig::default()), 0, 3).is_err());
}
