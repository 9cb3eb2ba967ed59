//! PPO swings up the pendulum: `cargo run --release -p hilo-learn --example ppo_pendulum [iters]`.

use hilo_learn::runner::{OnPolicyRunner, RunnerConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let iters: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(60);
    let seed: u64 = std::env::args().nth(2).map(|s| s.parse()).transpose()?.unwrap_or(1);
    let (env, ac, ppo) = hilo_learn::presets::pendulum_ppo(128);
    let mut runner = OnPolicyRunner::new(env, ac, ppo, RunnerConfig { seed, save_interval: 0, ..Default::default() })?;
    let t0 = std::time::Instant::now();
    for chunk in 0..iters / 10 {
        let logs = runner.learn(10)?;
        let l = logs.last().unwrap();
        println!(
            "it {:4} steps {:8} return {:8.2} (x10 = raw) kl {:.4} lr {:.2e} std {:.3} ev {:.3} vloss {:.3} {:.1}s",
            (chunk + 1) * 10, l.total_steps, l.mean_return, l.ppo.approx_kl, l.ppo.learning_rate, l.ppo.action_std,
            l.ppo.explained_variance, l.ppo.value_loss, t0.elapsed().as_secs_f64()
        );
    }
    println!("eval return (deterministic, raw units x0.1): {:.2}", runner.evaluate(400, 99));
    Ok(())
}
