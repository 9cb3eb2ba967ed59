//! VecEnv contract, toy environments and wrappers.

use hilo_learn::checkpoint::TensorMap;
use hilo_learn::env::{BatchEnv, CartPole, Env, Pendulum, PointMass, StepBuffers, VecEnv};
use hilo_learn::rng::Rng;
use hilo_learn::wrappers::{NormalizeObs, RescaleAction, ScaleReward};

/// Observes the last action it received; one reward term equal to its first component.
#[derive(Debug, Default)]
struct Echo {
    last: [f32; 2],
}

impl Env for Echo {
    fn obs_dim(&self) -> usize {
        2
    }
    fn act_dim(&self) -> usize {
        2
    }
    fn reward_terms(&self) -> Vec<String> {
        vec!["a0".into()]
    }
    fn action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-10.0; 2], vec![10.0; 2])
    }
    fn reset(&mut self, _rng: &mut Rng, obs: &mut [f32]) {
        self.last = [0.0; 2];
        obs.copy_from_slice(&self.last);
    }
    fn step(&mut self, a: &[f32], obs: &mut [f32], terms: &mut [f32]) -> bool {
        self.last = [a[0], a[1]];
        obs.copy_from_slice(&self.last);
        terms[0] = a[0];
        false
    }
}

#[test]
fn truncation_keeps_final_observation_and_resets() {
    let mut short = BatchEnv::new(3, 5, |_| Pendulum::new());
    let mut long = BatchEnv::new(3, 100, |_| Pendulum::new());
    let mut bs = StepBuffers::new(short.spec());
    let mut bl = StepBuffers::new(long.spec());
    short.reset(42, &mut bs);
    long.reset(42, &mut bl);
    assert_eq!(bs.obs, bl.obs);
    let act = vec![0.5; 3];
    for t in 0..5 {
        short.step(&act, &mut bs);
        long.step(&act, &mut bl);
        let last = t == 4;
        assert!(bs.truncated.iter().all(|&x| x == last));
        assert!(bs.terminated.iter().all(|&x| !x));
    }
    // The final observation of the cut episode is the state the long run is in.
    assert_eq!(bs.final_critic_obs, bl.critic_obs);
    // The current observation already belongs to a fresh episode.
    assert_ne!(bs.obs, bl.obs);
    for i in 0..3 {
        let terms: f32 = bs.reward_terms[i * 3..i * 3 + 3].iter().sum();
        assert!((terms - bs.reward[i]).abs() < 1e-6);
    }
}

#[test]
fn cartpole_terminates_when_pushed() {
    let mut env = BatchEnv::new(2, 500, |_| CartPole::new());
    let mut b = StepBuffers::new(env.spec());
    env.reset(1, &mut b);
    let mut steps = 0;
    loop {
        env.step(&[1.0, 1.0], &mut b);
        steps += 1;
        if b.terminated[0] {
            break;
        }
        assert!(steps < 200, "a constant push must topple the pole");
    }
    assert!(!b.truncated[0]);
    assert!(steps > 5, "terminated implausibly early: {steps}");
    // Final state is beyond a limit.
    let f = &b.final_critic_obs[0..4];
    assert!(f[0].abs() > 2.4 || f[2].abs() > 12f32.to_radians());
}

#[test]
fn point_mass_pd_beats_zero_action() {
    let run = |gain: f32| {
        let mut env = BatchEnv::new(8, 100, |_| PointMass::new());
        let mut b = StepBuffers::new(env.spec());
        env.reset(3, &mut b);
        let mut ret = 0.0;
        let mut act = vec![0.0; 16];
        for _ in 0..100 {
            for i in 0..8 {
                for k in 0..2 {
                    act[i * 2 + k] = gain * b.obs[i * 4 + k] - 1.0 * b.obs[i * 4 + 2 + k];
                }
            }
            env.step(&act, &mut b);
            ret += b.reward.iter().sum::<f32>() / 8.0;
        }
        ret
    };
    let (zero, pd) = (run(0.0), run(3.0));
    assert!(pd > 0.5 * zero, "PD {pd} should at least halve the cost of zero action {zero}");
}

#[test]
fn rescale_maps_bounds_and_measures_out_of_bound() {
    let inner = BatchEnv::new(2, 10, |_| Echo::default());
    let mut env = RescaleAction::new(inner, vec![0.0, -4.0], vec![10.0, 4.0]);
    assert_eq!(env.spec().metrics, vec!["action_oob".to_string()]);
    let mut b = StepBuffers::new(env.spec());
    env.reset(0, &mut b);
    env.step(&[0.0, 1.0, 3.0, -1.5], &mut b);
    assert_eq!(&b.obs[0..2], &[5.0, 4.0]);
    assert_eq!(&b.obs[2..4], &[10.0, -4.0]);
    assert_eq!(b.metrics, vec![0.0, 2.5]);
}

#[test]
fn scale_reward_scales_terms() {
    let mut env = ScaleReward::new(BatchEnv::new(1, 10, |_| Echo::default()), 0.5);
    let mut b = StepBuffers::new(env.spec());
    env.reset(0, &mut b);
    env.step(&[3.0, 0.0], &mut b);
    assert_eq!(b.reward, vec![1.5]);
    assert_eq!(b.reward_terms, vec![1.5]);
}

#[test]
fn normaliser_whitens_and_round_trips() {
    let mut env = NormalizeObs::new(BatchEnv::new(16, 200, |_| Pendulum::new()), 10.0);
    let mut b = StepBuffers::new(env.spec());
    env.reset(5, &mut b);
    let mut rng = Rng::new(9);
    let mut act = vec![0.0; 16];
    let (mut s, mut s2, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for t in 0..400 {
        rng.fill_normal_f32(&mut act);
        act.iter_mut().for_each(|a| *a *= 2.0);
        env.step(&act, &mut b);
        if t >= 200 {
            for i in 0..16 {
                let x = b.obs[i * 3 + 2] as f64;
                s += x;
                s2 += x * x;
                n += 1.0;
            }
        }
    }
    let mean = s / n;
    let var = s2 / n - mean * mean;
    assert!(mean.abs() < 0.2, "normalised mean {mean}");
    assert!((var - 1.0).abs() < 0.3, "normalised var {var}");
    let mut t = TensorMap::new();
    env.state_tensors("env.", &mut t);
    let mut env2 = NormalizeObs::new(BatchEnv::new(16, 200, |_| Pendulum::new()), 10.0);
    env2.load_state_tensors("env.", &t).unwrap();
    assert_eq!(env2.policy_stats, env.policy_stats);
    assert_eq!(env2.critic_stats, env.critic_stats);
    assert!(env2.load_state_tensors("missing.", &t).is_err());
}
