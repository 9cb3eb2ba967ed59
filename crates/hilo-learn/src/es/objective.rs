//! Episodic evaluation of parameter vectors, in parallel over a population (rayon).

use super::policy::EsPolicy;
use crate::env::Env;
use crate::rng::Rng;
use crate::stats::RunningMeanStd;
use rayon::prelude::*;

/// Result of evaluating one parameter vector.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Mean episode return.
    pub ret: f64,
    /// Environment steps taken.
    pub steps: u64,
    /// Statistics of the raw observations visited (for ARS state normalisation).
    pub obs_stats: RunningMeanStd,
}

/// Something that scores a parameter vector; must be callable from several threads.
pub trait Objective: Sync {
    /// Evaluates `params` with randomness from `seed`; observations are normalised by
    /// `obs_norm` (frozen) when given.
    fn evaluate(&self, params: &[f32], seed: u64, obs_norm: Option<&RunningMeanStd>) -> Evaluation;
}

/// Runs `episodes` episodes of at most `max_steps` steps of a fresh env from `make` with an
/// [`EsPolicy`]; the score is the mean return. A terminated episode ends early.
#[derive(Debug, Clone)]
pub struct EpisodeObjective<F> {
    /// Builds an environment instance.
    pub make: F,
    /// Policy shape.
    pub policy: EsPolicy,
    /// Episode length limit.
    pub max_steps: usize,
    /// Episodes per evaluation.
    pub episodes: usize,
}

impl<E: Env, F: Fn() -> E + Sync> Objective for EpisodeObjective<F> {
    fn evaluate(&self, params: &[f32], seed: u64, obs_norm: Option<&RunningMeanStd>) -> Evaluation {
        let mut env = (self.make)();
        let (od, ad) = (env.obs_dim(), env.act_dim());
        assert_eq!(od, self.policy.obs_dim(), "policy and env observation widths differ");
        let nt = env.reward_terms().len();
        let mut rng = Rng::new(seed);
        let (mut obs, mut nobs, mut act, mut terms) = (vec![0.0; od], vec![0.0; od], vec![0.0; ad], vec![0.0; nt]);
        let mut scratch = self.policy.scratch();
        let mut stats = RunningMeanStd::new(od);
        let (mut total, mut steps) = (0.0f64, 0u64);
        for _ in 0..self.episodes {
            env.reset(&mut rng, &mut obs);
            for _ in 0..self.max_steps {
                stats.push(&obs);
                nobs.copy_from_slice(&obs);
                if let Some(n) = obs_norm {
                    n.normalize(&mut nobs, 10.0, 1e-8);
                }
                self.policy.act(params, &nobs, &mut act, &mut scratch);
                let done = env.step(&act, &mut obs, &mut terms);
                total += terms.iter().map(|&t| t as f64).sum::<f64>();
                steps += 1;
                if done {
                    break;
                }
            }
        }
        Evaluation { ret: total / self.episodes as f64, steps, obs_stats: stats }
    }
}

/// Evaluates each candidate with its seed, in parallel.
pub fn evaluate_population<O: Objective>(obj: &O, candidates: &[Vec<f32>], seeds: &[u64], obs_norm: Option<&RunningMeanStd>) -> Vec<Evaluation> {
    candidates.par_iter().zip(seeds.par_iter()).map(|(c, &s)| obj.evaluate(c, s, obs_norm)).collect()
}
