//! Evolution strategies: ARS V2-t and CMA-ES over linear and MLP policies, evaluating the
//! population in parallel with rayon, and their training loop ([`EsRunner`]: logging,
//! checkpoints, resume).

mod ars;
mod cmaes;
mod objective;
mod policy;
mod runner;

pub use ars::{Ars, ArsConfig, EsStats};
pub use cmaes::{Cmaes, CmaesConfig, Covariance};
pub use objective::{evaluate_population, EpisodeObjective, Evaluation, Objective};
pub use policy::{EsPolicy, PolicyScratch};
pub use runner::{load_es_policy, EsAlgo, EsCheckpointMeta, EsIterationLog, EsRunner, EsRunnerConfig, EsState};
