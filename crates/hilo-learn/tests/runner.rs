//! Runner: seeded reproducibility, checkpoint round trip (identical actions), resume, JSONL.

use hilo_learn::env::{BatchEnv, PointMass, StepBuffers, VecEnv};
use hilo_learn::policy::{ActorCriticConfig, PolicyInference};
use hilo_learn::ppo::PpoConfig;
use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};
use hilo_learn::wrappers::NormalizeObs;

type Env = NormalizeObs<BatchEnv<PointMass>>;

fn make(seed: u64, log_dir: Option<std::path::PathBuf>) -> OnPolicyRunner<Env> {
    let env = NormalizeObs::new(BatchEnv::new(8, 50, |_| PointMass::new()), 10.0);
    let ac = ActorCriticConfig { actor_hidden: vec![16, 16], critic_hidden: vec![16], ..Default::default() };
    let ppo = PpoConfig { num_steps_per_env: 16, ..PpoConfig::default() };
    OnPolicyRunner::new(env, ac, ppo, RunnerConfig { seed, save_interval: 2, log_dir, progress: false }).unwrap()
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hilo-learn-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn same_seed_same_result_other_seed_differs() {
    let mut a = make(3, None);
    let mut b = make(3, None);
    let mut c = make(4, None);
    a.learn(3).unwrap();
    b.learn(3).unwrap();
    c.learn(3).unwrap();
    assert_eq!(a.ppo.ac, b.ppo.ac);
    assert_eq!(a.env.policy_stats, b.env.policy_stats);
    assert_ne!(a.ppo.ac, c.ppo.ac);
}

#[test]
fn checkpoint_round_trip_gives_identical_actions_and_resume_continues() {
    let dir = tmp("ckpt");
    let mut a = make(5, Some(dir.clone()));
    let logs = a.learn(3).unwrap();
    assert_eq!(logs.len(), 3);
    // Checkpoints at iteration 2 (interval) and 3 (end), plus latest.
    for f in ["model_2.safetensors", "model_2.toml", "model_3.safetensors", "model_latest.toml", "metrics.jsonl"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let jsonl = std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = jsonl.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    for key in ["reward/distance", "reward/effort", "mean_episode_length", "sps", "value_loss", "surrogate_loss", "approx_kl", "learning_rate", "entropy"] {
        assert!(lines[2].get(key).is_some(), "metrics line lacks {key}: {}", lines[2]);
    }
    assert_eq!(lines[2]["iteration"], 3);

    let mut b = make(99, None);
    assert_ne!(a.ppo.ac, b.ppo.ac);
    b.load(&dir.join("model_latest")).unwrap();
    assert_eq!(a.ppo.ac, b.ppo.ac);
    assert_eq!(a.env.policy_stats, b.env.policy_stats);
    assert_eq!(b.iteration, 3);
    // Identical actions through the whole inference path (normaliser + actor).
    let obs_of = |r: &mut OnPolicyRunner<Env>| {
        r.env.set_training(false);
        let mut bufs = StepBuffers::new(r.env.spec());
        r.env.reset(123, &mut bufs);
        let mut inf = PolicyInference::new(&r.ppo.ac, 8);
        inf.act(&r.ppo.ac, &bufs.obs, 8).to_vec()
    };
    let (xa, xb) = (obs_of(&mut a), obs_of(&mut b));
    assert_eq!(xa, xb);
    // Resuming continues counting and training from the checkpoint.
    let more = b.learn(1).unwrap();
    assert_eq!(more[0].iteration, 4);
    assert_ne!(a.ppo.ac, b.ppo.ac);
    // A missing checkpoint is a clear error naming the file.
    let err = b.load(&dir.join("nope")).unwrap_err().to_string();
    assert!(err.contains("nope.safetensors"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
