//! CMA-ES on sphere and Rosenbrock; ARS and CMA-ES learn a linear policy on the point-mass task.

use hilo_learn::env::PointMass;
use hilo_learn::es::{Ars, ArsConfig, Cmaes, CmaesConfig, Covariance, EpisodeObjective, EsPolicy, Objective};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
}

fn minimise(cfg: CmaesConfig, x0: &[f64], f: fn(&[f64]) -> f64, gens: usize, target: f64) -> (f64, usize) {
    let mut es = Cmaes::new(cfg, x0);
    for g in 0..gens {
        let fx: Vec<f64> = es.ask().iter().map(|x| f(x)).collect();
        es.tell(&fx);
        if es.best.1 < target {
            return (es.best.1, g + 1);
        }
    }
    (es.best.1, gens)
}

#[test]
fn cmaes_full_solves_sphere_and_rosenbrock() {
    let cfg = CmaesConfig { sigma0: 0.5, popsize: 0, covariance: Covariance::Full, ..Default::default() };
    let (f, g) = minimise(cfg.clone(), &[1.0; 10], sphere, 1000, 1e-10);
    assert!(f < 1e-10, "sphere: {f} after {g} generations");
    let (f, g) = minimise(cfg, &[0.0; 6], rosenbrock, 4000, 1e-8);
    assert!(f < 1e-8, "rosenbrock: {f} after {g} generations");
}

#[test]
fn cmaes_separable_and_mirrored_solve_sphere() {
    let cfg = CmaesConfig { sigma0: 0.5, popsize: 0, covariance: Covariance::Separable, ..Default::default() };
    let (f, g) = minimise(cfg, &[1.0; 60], sphere, 3000, 1e-8);
    assert!(f < 1e-8, "separable sphere: {f} after {g}");
    let cfg = CmaesConfig { sigma0: 0.5, popsize: 0, mirrored: true, ..Default::default() };
    let (f, g) = minimise(cfg, &[1.0; 10], sphere, 1500, 1e-8);
    assert!(f < 1e-8, "mirrored sphere: {f} after {g}");
}

fn objective() -> EpisodeObjective<fn() -> PointMass> {
    EpisodeObjective { make: PointMass::new, policy: EsPolicy::Linear { obs_dim: 4, act_dim: 2 }, max_steps: 100, episodes: 4 }
}

/// Return over 100 steps below which the point mass counts as reaching its target:
/// zero action scores about −10, a tuned PD controller about −3.5.
const POINT_MASS_SOLVED: f64 = -5.0;

fn eval_mean(obj: &impl Objective, params: &[f32], norm: Option<&hilo_learn::stats::RunningMeanStd>) -> f64 {
    (0..8).map(|s| obj.evaluate(params, 10_000 + s, norm).ret).sum::<f64>() / 8.0
}

#[test]
fn ars_learns_linear_point_mass_policy() {
    let obj = objective();
    let zero = eval_mean(&obj, &[0.0; 10], None);
    let cfg = ArsConfig { num_directions: 8, top_directions: 4, step_size: 0.05, noise: 0.1, ..Default::default() };
    let mut ars = Ars::new(cfg, vec![0.0; 10], 4);
    for _ in 0..60 {
        ars.step(&obj);
    }
    let after = eval_mean(&obj, &ars.params, ars.normalizer());
    eprintln!("ARS point mass: zero policy {zero:.2}, after 60 iterations {after:.2}");
    assert!(zero < -8.0, "{zero}");
    assert!(after > POINT_MASS_SOLVED, "ARS did not learn: {after:.2}");
}

#[test]
fn cmaes_learns_linear_point_mass_policy() {
    let obj = objective();
    let cfg = CmaesConfig { sigma0: 0.5, popsize: 16, ..Default::default() };
    let mut es = Cmaes::new(cfg, &[0.0; 10]);
    assert!(es.is_full());
    for _ in 0..40 {
        es.step_policy(&obj);
    }
    let mean: Vec<f32> = es.mean.iter().map(|&v| v as f32).collect();
    let after = eval_mean(&obj, &mean, None);
    eprintln!("CMA-ES point mass: after 40 generations {after:.2}");
    assert!(after > POINT_MASS_SOLVED, "CMA-ES did not learn: {after:.2}");
}

#[test]
fn cmaes_trains_an_mlp_policy() {
    let policy = EsPolicy::mlp(4, &[8], 2);
    let n = policy.num_params();
    let obj = EpisodeObjective { make: PointMass::new as fn() -> PointMass, policy, max_steps: 100, episodes: 4 };
    let zero = eval_mean(&obj, &vec![0.0; n], None);
    let cfg = CmaesConfig { sigma0: 0.3, popsize: 16, covariance: Covariance::Separable, ..Default::default() };
    let mut es = Cmaes::new(cfg, &vec![0.0; n]);
    for _ in 0..40 {
        es.step_policy(&obj);
    }
    let mean: Vec<f32> = es.mean.iter().map(|&v| v as f32).collect();
    let after = eval_mean(&obj, &mean, None);
    eprintln!("CMA-ES (separable) MLP point mass: zero {zero:.2}, after 40 generations {after:.2}");
    assert!(after > 0.5 * zero, "MLP policy did not improve: {after:.2} vs {zero:.2}");
}

#[test]
fn es_runner_logs_checkpoints_and_resumes_bitwise() {
    use hilo_learn::es::{load_es_policy, EsAlgo, EsRunner, EsRunnerConfig};
    let dir = std::env::temp_dir().join(format!("hilo-es-runner-{}", std::process::id()));
    let policy = EsPolicy::Linear { obs_dim: 4, act_dim: 2 };
    for algo in [EsAlgo::Cmaes(CmaesConfig { sigma0: 0.5, popsize: 8, ..Default::default() }), EsAlgo::Ars(ArsConfig { num_directions: 4, top_directions: 2, step_size: 0.05, noise: 0.1, ..Default::default() })] {
        let _ = std::fs::remove_dir_all(&dir);
        // 6 generations straight
        let mut a = EsRunner::new(objective(), policy.clone(), &[0.0; 10], algo.clone(), EsRunnerConfig::default()).unwrap();
        let logs = a.learn_with(6, |_| {}).unwrap();
        assert_eq!(logs.len(), 6);
        assert!(logs[5].best_return >= logs[0].max_return);
        // 3, checkpoint, a fresh runner loads it, 3 more: the same parameters bit for bit
        let cfg = EsRunnerConfig { save_interval: 0, log_dir: Some(dir.clone()) };
        let mut b = EsRunner::new(objective(), policy.clone(), &[0.0; 10], algo.clone(), cfg.clone()).unwrap();
        b.learn_with(3, |_| {}).unwrap();
        let mut c = EsRunner::new(objective(), policy.clone(), &[0.0; 10], algo.clone(), cfg).unwrap();
        c.load(&dir.join("model_latest")).unwrap();
        assert_eq!(c.iteration, 3);
        c.learn_with(3, |_| {}).unwrap();
        assert_eq!(a.params(), c.params(), "{algo:?}: resumed run differs");
        assert_eq!(a.total_steps, c.total_steps);
        // one JSONL line per generation, and the saved policy is the runner's
        assert_eq!(std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap().lines().count(), 6);
        let (meta, params, _) = load_es_policy(&dir.join("model_latest")).unwrap();
        assert_eq!(meta.iteration, 6);
        assert_eq!(params, c.params());
        // a checkpoint of another strategy is refused
        let other = match algo {
            EsAlgo::Cmaes(_) => EsAlgo::Ars(ArsConfig::default()),
            EsAlgo::Ars(_) => EsAlgo::Cmaes(CmaesConfig::default()),
        };
        let mut d = EsRunner::new(objective(), policy.clone(), &[0.0; 10], other, EsRunnerConfig::default()).unwrap();
        assert!(d.load(&dir.join("model_latest")).is_err());
    }
    let e = EsRunner::new(objective(), policy.clone(), &[0.0; 3], EsAlgo::Cmaes(CmaesConfig::default()), EsRunnerConfig::default()).unwrap_err();
    assert!(e.to_string().contains("x0"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
