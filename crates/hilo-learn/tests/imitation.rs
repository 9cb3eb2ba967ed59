//! Behaviour cloning regresses a known map; DAgger makes an MLP student match a PD expert.

use hilo_learn::env::{BatchEnv, PointMass, StepBuffers, VecEnv};
use hilo_learn::imitation::{dagger_collect, Dataset, SupervisedConfig, SupervisedTrainer};
use hilo_learn::nn::{Activation, Mlp, MlpSpec};
use hilo_learn::rng::Rng;

#[test]
fn dataset_ring_buffer_overwrites_oldest() {
    let mut d = Dataset::new(1, 1, 3);
    d.push_batch(&[1.0, 2.0], &[10.0, 20.0]);
    d.push_batch(&[3.0, 4.0], &[30.0, 40.0]);
    assert_eq!(d.len(), 3);
    assert_eq!(d.row(0), (&[4.0][..], &[40.0][..]));
    assert_eq!(d.row(1), (&[2.0][..], &[20.0][..]));
}

#[test]
fn behaviour_cloning_fits_a_smooth_map() {
    let mut rng = Rng::new(1);
    let mut data = Dataset::new(3, 2, 4096);
    for _ in 0..4096 {
        let x: Vec<f32> = (0..3).map(|_| rng.uniform_range(-1.0, 1.0) as f32).collect();
        let t = [x[0] - 0.5 * x[1] + 0.2, (x[2] * 1.5).sin()];
        data.push_batch(&x, &t);
    }
    let net = Mlp::new(MlpSpec::new(3, &[32, 32], 2, Activation::Tanh), &mut rng);
    let mut tr = SupervisedTrainer::new(net, SupervisedConfig { learning_rate: 3e-3, epochs: 30, minibatch: 128, ..Default::default() });
    let before = tr.evaluate(&data);
    tr.train(&data);
    let after = tr.evaluate(&data);
    eprintln!("BC mse before {before:.4} after {after:.5}");
    assert!(before > 0.1, "{before}");
    assert!(after < 2e-3, "BC did not fit: mse {after}");
}

fn pd_expert(b: &StepBuffers, act: &mut [f32]) {
    for i in 0..act.len() / 2 {
        for k in 0..2 {
            act[i * 2 + k] = (3.0 * b.obs[i * 4 + k] - 1.5 * b.obs[i * 4 + 2 + k]).clamp(-1.0, 1.0);
        }
    }
}

#[test]
fn dagger_student_matches_expert() {
    let mut env = BatchEnv::new(16, 100, |_| PointMass::new());
    let mut rng = Rng::new(2);
    let student = Mlp::new(MlpSpec::new(4, &[32, 32], 2, Activation::Tanh), &mut rng);
    let mut tr = SupervisedTrainer::new(student, SupervisedConfig { learning_rate: 3e-3, epochs: 20, minibatch: 128, ..Default::default() });
    let mut data = Dataset::new(4, 2, 50_000);
    let expert_reward = dagger_collect(&mut env, &tr.net, &mut pd_expert, 1.0, 200, 7, &mut Dataset::new(4, 2, 1));
    let untrained = dagger_collect(&mut env, &tr.net, &mut pd_expert, 0.0, 200, 7, &mut Dataset::new(4, 2, 1));
    for it in 0..4 {
        let beta = if it == 0 { 1.0 } else { 0.0 };
        dagger_collect(&mut env, &tr.net, &mut pd_expert, beta, 100, 100 + it, &mut data);
        tr.train(&data);
    }
    let student = dagger_collect(&mut env, &tr.net, &mut pd_expert, 0.0, 200, 7, &mut Dataset::new(4, 2, 1));
    eprintln!("DAgger reward/step: expert {expert_reward:.4}, untrained {untrained:.4}, student {student:.4}");
    assert!(untrained < expert_reward - 0.02, "test needs a gap: {untrained} vs {expert_reward}");
    assert!(student > expert_reward - 0.1 * (expert_reward - untrained).abs(), "student {student} vs expert {expert_reward}");
    let _ = env.spec();
}
