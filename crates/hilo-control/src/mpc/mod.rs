//! Convex model-predictive control of the trunk (Di Carlo et al. 2018, "Dynamic Locomotion in
//! the MIT Cheetah 3 Through Convex Model-Predictive Control"; facts §2.1).
//!
//! - [`srb`]: the 13-state single-rigid-body model with yaw-rotated inertia and its exact
//!   zero-order-hold discretisation; [`expm`]: the Padé matrix exponential that checks it.
//! - [`condensed`]: [`ConvexMpc`], the condensed dense QP over the stance-foot forces of the
//!   horizon (swing variables removed), built with fixed-size blocks, solved by [`crate::qp`] with
//!   warm start, and a one-step GRF QP fallback when a solve fails.

pub mod condensed;
pub mod expm;
pub mod srb;

pub use condensed::{ConvexMpc, MpcInput, MpcSolution, velocity_reference};
pub use srb::{SrbModel, State};

use crate::params;

/// MPC configuration. `Default` = FE (A1, thesis ch. 3) values of facts §2.1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MpcConfig {
    /// Horizon length N (1 ..= [`params::MPC_MAX_HORIZON`]).
    pub horizon: usize,
    /// Step of the horizon, s.
    pub dt: f64,
    /// Diagonal state weights S over the 13 states (see [`srb`]).
    pub state_weight: [f64; 13],
    /// Force weight α (cost α‖u‖²), > 0.
    pub force_weight: f64,
    /// Friction coefficient μ of the 4-face pyramid.
    pub mu: f64,
    /// Normal-force bounds of a planned stance foot, as multiples of m·g₀.
    pub fz_bounds_mg: [f64; 2],
    /// Iteration cap of the QP solver.
    pub max_iter: usize,
    /// Warm-start from the previous active set.
    pub warm_start: bool,
}

impl Default for MpcConfig {
    fn default() -> Self {
        MpcConfig {
            horizon: params::MPC_HORIZON,
            dt: params::MPC_DT,
            state_weight: params::MPC_STATE_WEIGHT,
            force_weight: params::MPC_FORCE_WEIGHT,
            mu: params::MPC_MU,
            fz_bounds_mg: params::MPC_FZ_BOUNDS_MG,
            max_iter: 200,
            warm_start: true,
        }
    }
}

#[cfg(test)]
mod tests;
