//! Versatile jumping (thesis ch. 4): the acceleration controller + WBIC in closed loop, the
//! reward of eq. 4.2 against hand computations, early termination, the E2E mode, config errors,
//! learning on a tiny budget and the committed checkpoint.

use hilo_tasks::run::TaskObjective;
use hilo_tasks::task::{EpisodeEnd, Task};
use hilo_tasks::vec_env::Slot;
use hilo_tasks::versatile_jump::eval::run_trial;
use hilo_tasks::versatile_jump::{JumpMode, VersatileJumpConfig, VersatileJumpTask};
use std::sync::Arc;

fn nominal() -> VersatileJumpConfig {
    VersatileJumpConfig { randomization: Default::default(), ..VersatileJumpConfig::default() }
}

#[test]
fn controller_alone_lands_every_jump_of_the_nominal_sequence_in_its_direction() {
    let task = Arc::new(VersatileJumpTask::new(nominal()).unwrap());
    let t = run_trial(&task, None, 1, true).unwrap();
    assert!(t.failed_at.is_none(), "{:?} {:?}", t.failed_at, t.divergence);
    assert_eq!(t.landings.len(), 7);
    let a: Vec<[f64; 3]> = t.landings.iter().map(|l| l.achieved).collect();
    eprintln!("{a:?}");
    assert!(a[0][0].abs() < 0.1 && a[0][1].abs() < 0.05, "in place: {:?}", a[0]);
    assert!(a[1][0] > 0.3, "forward: {:?}", a[1]);
    assert!(a[2][0] < -0.15, "backward: {:?}", a[2]);
    assert!(a[3][1] > 0.05 && a[4][1] < -0.05, "left {:?}, right {:?}", a[3], a[4]);
    assert!(a[5][2] > 0.5 && a[6][2] < -0.5, "turns {:?} {:?}", a[5], a[6]);
    // flights: the trace shows all four feet off the ground in the middle of every flight
    for k in 0..7 {
        let mid = k as f64 + 0.75;
        let row = t.trace.iter().find(|r| r.time >= mid).unwrap();
        assert!(!row.stance && row.contacts.iter().all(|c| !c), "jump {k} at {mid} s: {row:?}");
    }
}

#[test]
fn reward_terms_are_eq_4_2_and_sum_to_the_reward() {
    let cfg = nominal();
    let task = VersatileJumpTask::new(cfg.clone()).unwrap();
    let mut slot = Slot::new(&task, 0, 3).unwrap();
    slot.step(&task, &[0.0; 6]);
    assert_eq!(slot.end, None);
    let t = slot.terms();
    assert_eq!(t.len(), 5);
    // first 20 ms of the first stance: all feet down, upright, near the in-place target
    assert!((t[0] - 4.0).abs() < 1e-6, "alive {}", t[0]);
    assert!(t[1] <= 0.0 && t[1] > -0.01, "position {}", t[1]);
    assert!(t[2] <= 0.0 && t[2] > -1e-3, "orientation {}", t[2]);
    assert_eq!(t[3], 0.0, "contact: all feet down in the scheduled stance");
    assert!(t[4] <= 0.0 && t[4] > -1e-3);
    // hand computation of the position term at the end of the step (its last tick's share):
    // −w_p d² / max(D, 0.2) with D = 0 for the in-place jump
    let s = slot.core.world().sensors().base_position;
    let tgt = slot.state.target;
    let d2 = (s.x - tgt[0]).powi(2) + (s.y - tgt[1]).powi(2);
    assert!((t[1] as f64 + d2 / 0.2).abs() < 2e-4, "{} vs {}", t[1], -d2 / 0.2);
    // in flight (0.6 s) with all feet in the air the contact term is 0, mid-stance it would be
    // −0.4 × 4 per tick if every foot disagreed; a robot standing through the flight pays it
    let e2e = VersatileJumpTask::new(VersatileJumpConfig { mode: JumpMode::EndToEnd, ..cfg }).unwrap();
    let mut slot = Slot::new(&e2e, 0, 3).unwrap();
    for _ in 0..30 {
        slot.step(&e2e, &[0.0; 12]);
    }
    assert_eq!(slot.end, None, "zero joint action stands");
    let t = slot.terms();
    assert!((t[3] + 0.4 * 4.0).abs() < 1e-5, "standing through the scheduled flight: contact {}", t[3]);
}

#[test]
fn early_termination_names_its_reason() {
    let task = VersatileJumpTask::new(VersatileJumpConfig { min_height: 0.4, ..nominal() }).unwrap();
    let mut slot = Slot::new(&task, 0, 1).unwrap();
    slot.step(&task, &[0.0; 6]);
    assert_eq!(slot.end, Some(EpisodeEnd::Terminated("base_low")));
    assert_eq!(slot.state.ended, Some("base_low"));
    // a preparation pose 6 cm high puts the trunk on the ground: terminates, not diverges
    let mut cfg = nominal();
    cfg.accel.prep_height = 0.06;
    let task = Arc::new(VersatileJumpTask::new(cfg).unwrap());
    let t = run_trial(&task, None, 1, false).unwrap();
    let (_, why) = t.failed_at.expect("crouching to 6 cm fails");
    assert!(["base_low", "tipped", "body_contact"].contains(&why), "{why} {:?}", t.divergence);
}

#[test]
fn bad_config_values_name_their_key() {
    for (cfg, key) in [
        (VersatileJumpConfig { jumps: vec![[5.0, 0.0, 0.0]], ..nominal() }, "jumps[0]"),
        (VersatileJumpConfig { jumps: vec![], ..nominal() }, "jumps"),
        (VersatileJumpConfig { stance_time: 0.0, ..nominal() }, "stance_time"),
        (VersatileJumpConfig { residual_scale: [1.0, 1.0, f64::NAN, 1.0, 1.0, 1.0], ..nominal() }, "residual_scale"),
    ] {
        let e = VersatileJumpTask::new(cfg).unwrap_err().to_string();
        assert!(e.contains(key), "{e} should name {key}");
    }
    let mut c = nominal();
    c.accel.box_z = [0.4, 0.2];
    assert!(VersatileJumpTask::new(c).unwrap_err().to_string().contains("accel.box_z"));
}

#[test]
fn ars_improves_on_the_controller_alone_within_a_tiny_budget() {
    use hilo_learn::es::{Ars, ArsConfig, Objective};
    // one 1 m forward jump (the controller alone lands about half of it); 3 ARS iterations of
    // 4 directions must find a residual that scores better
    let cfg = VersatileJumpConfig { jumps: vec![[1.0, 0.0, 0.0]], ..nominal() };
    let task = Arc::new(VersatileJumpTask::new(cfg).unwrap());
    let ts = hilo_tasks::versatile_jump::train::train_settings();
    let pol = hilo_learn::es::EsPolicy::Mlp({
        let mut s = hilo_learn::nn::MlpSpec::new(26, &ts.es.hidden, 6, hilo_learn::nn::Activation::Tanh);
        s.output = ts.es.output;
        s
    });
    let x0 = hilo_tasks::run::es_initial_params(&pol, ts.es.hidden_init, None, 1).unwrap();
    let obj = TaskObjective::new(task, pol.clone(), 1).unwrap();
    let start = obj.evaluate(&x0, 1, None).ret;
    let mut ars = Ars::new(ArsConfig { num_directions: 4, top_directions: 2, noise: 0.05, step_size: 0.05, normalize_obs: false, seed: 3 }, x0.clone(), 26);
    let mut best = f64::NEG_INFINITY;
    for _ in 0..3 {
        best = best.max(ars.step(&obj).max_return);
    }
    eprintln!("controller alone {start:.1}, best ARS candidate {best:.1}");
    assert!(best > start + 1.0, "best candidate {best} vs controller alone {start}");
}

#[test]
fn committed_checkpoint_is_the_default_run_and_beats_the_controller_alone() {
    // the pretrained residual: the default task config; nominally it scores above the
    // controller alone through a level trunk (the orientation term), and on 5 randomised
    // episodes (the first 5 trials of Table 4.1) it lands more jumps
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/versatile_jumping/residual");
    let p = hilo_tasks::run::load_policy::<VersatileJumpTask>(std::path::Path::new(dir)).unwrap();
    assert_eq!(p.config.task, VersatileJumpConfig::default());
    assert_eq!(p.config.train.es, hilo_tasks::versatile_jump::train::train_settings().es);
    let task = Arc::new(VersatileJumpTask::new(nominal()).unwrap());
    let with = run_trial(&task, Some(&p.policy), 1, false).unwrap();
    let without = run_trial(&task, None, 1, false).unwrap();
    assert!(with.failed_at.is_none(), "{:?}", with.failed_at);
    assert!(with.ret > without.ret + 30.0, "policy {} vs controller alone {}", with.ret, without.ret);
    assert!(with.terms[2] > without.terms[2] + 20.0, "orientation {} vs {}", with.terms[2], without.terms[2]);
    let eval: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{dir}/eval/eval.json")).unwrap()).unwrap();
    assert!((with.ret - eval["policy_nominal"]["ret"].as_f64().unwrap()).abs() < 1e-6, "nominal return {} vs the committed eval", with.ret);
    let random = Arc::new(VersatileJumpTask::new(VersatileJumpConfig::default()).unwrap());
    let landed = |pol: Option<&hilo_tasks::run::Policy>| -> usize { (2..7).map(|s| run_trial(&random, pol, s, false).unwrap().landings.len()).sum() };
    let (a, b) = (landed(Some(&p.policy)), landed(None));
    assert!(a > b + 5, "randomised: {a} jumps landed with the policy, {b} without");
}

#[test]
fn every_task_config_key_is_documented() {
    let entry = hilo_tasks::registry::find("versatile-jumping").unwrap();
    let defaults = entry.default_config().unwrap();
    let docs = entry.docs();
    let task = defaults["task"].as_table().unwrap();
    let mut keys = Vec::new();
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            let p = format!("{prefix}.{k}");
            out.push(p.clone());
            if let toml::Value::Table(t) = v {
                walk(t, &p, out);
            }
        }
    }
    walk(task, "task", &mut keys);
    let undocumented: Vec<_> = keys.iter().filter(|k| !docs.iter().any(|(d, _)| d == *k)).collect();
    assert!(undocumented.is_empty(), "keys without docs: {undocumented:?}");
    assert!(keys.len() > 30);
}

#[test]
fn a_policy_step_allocates_nothing_in_every_mode() {
    // the hot path: 10 ticks of acceleration controller + WBIC + physics (or joint PD), the
    // reward terms and the observation; landings go into a buffer sized for the jump list
    for mode in [JumpMode::Residual, JumpMode::PolicyOnly, JumpMode::EndToEnd] {
        let task = VersatileJumpTask::new(VersatileJumpConfig { mode, ..nominal() }).unwrap();
        let ad = task.action_spec().dim();
        let mut slot = Slot::new(&task, 0, 1).unwrap();
        let act = vec![0.1f32; ad];
        slot.step(&task, &act);
        let mut steps = 0;
        let n = hilo_testkit::allocations(|| {
            while steps < 120 && slot.end.is_none() {
                slot.step(&task, &act);
                steps += 1;
            }
        });
        assert!(steps >= 20, "{mode:?}: only {steps} steps before the end");
        assert_eq!(n, 0, "{mode:?}: {n} allocations in {steps} policy steps");
    }
}
