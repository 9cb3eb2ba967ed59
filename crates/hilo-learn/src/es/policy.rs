//! Policies with an external flat parameter vector, for evolution strategies: linear
//! (`a = W·x + b`, W row-major `[act, obs]` then b) and MLP (layout of [`crate::nn::Mlp`]).

use crate::nn::{forward_with, Activation, MlpSpec, MlpWorkspace};
use serde::{Deserialize, Serialize};

/// A parametric policy shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EsPolicy {
    /// Linear map from (normalised) observation to action.
    Linear {
        /// Observation width.
        obs_dim: usize,
        /// Action width.
        act_dim: usize,
    },
    /// An MLP.
    Mlp(MlpSpec),
}

/// Per-worker scratch space for [`EsPolicy::act`].
#[derive(Debug, Clone)]
pub struct PolicyScratch {
    ws: Option<MlpWorkspace>,
}

impl EsPolicy {
    /// An MLP policy `obs → hidden… → act` with tanh hidden units and a linear output.
    pub fn mlp(obs_dim: usize, hidden: &[usize], act_dim: usize) -> Self {
        EsPolicy::Mlp(MlpSpec::new(obs_dim, hidden, act_dim, Activation::Tanh))
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        match self {
            EsPolicy::Linear { obs_dim, act_dim } => act_dim * obs_dim + act_dim,
            EsPolicy::Mlp(s) => s.num_params(),
        }
    }

    /// Checks that the shape is usable before anything is sized from it: widths in
    /// [1, 65 536], at most 16 layers, at most 2²⁸ parameters (a shape read from a file).
    pub fn check_size(&self) -> crate::Result<()> {
        let widths: Vec<usize> = match self {
            EsPolicy::Linear { obs_dim, act_dim } => vec![*obs_dim, *act_dim],
            EsPolicy::Mlp(s) => s.sizes.clone(),
        };
        let ok = widths.len() >= 2 && widths.len() <= 17 && widths.iter().all(|w| (1..=65_536).contains(w)) && widths.windows(2).map(|w| w[0] * w[1] + w[1]).sum::<usize>() <= 1 << 28;
        if ok { Ok(()) } else { Err(crate::Error::Config { field: "policy", msg: format!("widths {widths:?} must be 2 to 17 sizes in [1, 65536] with at most 2^28 parameters") }) }
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        match self {
            EsPolicy::Linear { obs_dim, .. } => *obs_dim,
            EsPolicy::Mlp(s) => s.input(),
        }
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        match self {
            EsPolicy::Linear { act_dim, .. } => *act_dim,
            EsPolicy::Mlp(s) => s.output_dim(),
        }
    }

    /// Scratch space for single-observation inference.
    pub fn scratch(&self) -> PolicyScratch {
        match self {
            EsPolicy::Linear { .. } => PolicyScratch { ws: None },
            EsPolicy::Mlp(s) => PolicyScratch { ws: Some(MlpWorkspace::new(s, 1)) },
        }
    }

    /// Action for one observation.
    pub fn act(&self, params: &[f32], obs: &[f32], act: &mut [f32], scratch: &mut PolicyScratch) {
        match self {
            EsPolicy::Linear { obs_dim, act_dim } => {
                let (w, b) = params.split_at(act_dim * obs_dim);
                for j in 0..*act_dim {
                    act[j] = b[j] + w[j * obs_dim..(j + 1) * obs_dim].iter().zip(obs).map(|(w, x)| w * x).sum::<f32>();
                }
            }
            EsPolicy::Mlp(s) => {
                let ws = scratch.ws.as_mut().expect("MLP scratch");
                act.copy_from_slice(forward_with(s, params, obs, 1, ws));
            }
        }
    }
}
