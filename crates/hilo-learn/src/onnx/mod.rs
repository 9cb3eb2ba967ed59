//! ONNX export of deterministic policies: an [`crate::nn::Mlp`]-layout network or a linear ES
//! policy, optionally preceded by an observation normaliser, as one self-contained ONNX model
//! (opset [`OPSET`], IR version [`IR_VERSION`]) that any ONNX runtime executes.
//!
//! The graph, with `B` a symbolic batch dimension named `batch`:
//!
//! - input [`INPUT`] (`obs`), float32 `[B, obs_dim]`;
//! - with a normaliser: `Sub(obs, obs_mean)` → `Mul(·, obs_inv_std)` → `Clip(·, -clip, clip)`,
//!   exactly `((x - mean) * inv_std).clamp(-clip, clip)` in f32;
//! - an MLP: per layer `l` a `Gemm(x, layer{l}.weight [in, out], layer{l}.bias [out])` followed by
//!   `Elu` (α = 1), `Tanh` or `Relu` (none for `Identity`); a linear policy: one
//!   `Gemm(x, linear.weight [act, obs], linear.bias, transB = 1)`;
//! - output [`OUTPUT`] (`actions`), float32 `[B, act_dim]`.
//!
//! Initializers hold the parameters bit for bit (`raw_data`, little-endian f32). Model-level
//! `metadata_props` are whatever the caller passes (the CLI records the task, observation groups,
//! action names, hilo version and checkpoint). The protobuf encoding is in [`proto`], by hand.

mod proto;

use crate::error::{Error, Result};
use crate::es::EsPolicy;
use crate::nn::{Activation, MlpSpec};
use proto::Message;

/// ONNX operator set the graph is written against (ONNX 1.12; every current runtime runs it).
pub const OPSET: i64 = 17;
/// ONNX IR version that goes with [`OPSET`].
pub const IR_VERSION: i64 = 8;
/// Name of the graph input (float32 `[batch, obs_dim]`).
pub const INPUT: &str = "obs";
/// Name of the graph output (float32 `[batch, act_dim]`).
pub const OUTPUT: &str = "actions";
/// Name of the symbolic batch dimension of input and output.
pub const BATCH_DIM: &str = "batch";

/// `TensorProto.DataType.FLOAT`.
const FLOAT: i64 = 1;
/// `AttributeProto.AttributeType` values used here.
const ATTR_FLOAT: i64 = 1;
const ATTR_INT: i64 = 2;

/// The network of a policy to export.
#[derive(Debug, Clone, Copy)]
pub enum OnnxNet<'a> {
    /// An MLP with the parameter layout of [`crate::nn::Mlp`] (`W_l` row-major `[in, out]`,
    /// then `b_l`, layer by layer).
    Mlp {
        /// Widths and activations.
        spec: &'a MlpSpec,
        /// Flat parameters, `spec.num_params()` long.
        params: &'a [f32],
    },
    /// `a = W·x + b` with `W` row-major `[act, obs]` then `b` ([`EsPolicy::Linear`]).
    Linear {
        /// Observation width.
        obs_dim: usize,
        /// Action width.
        act_dim: usize,
        /// `act_dim × obs_dim` weights then `act_dim` biases.
        params: &'a [f32],
    },
}

impl<'a> OnnxNet<'a> {
    /// The network of an ES policy with its flat parameters.
    pub fn from_es(shape: &'a EsPolicy, params: &'a [f32]) -> Self {
        match shape {
            EsPolicy::Linear { obs_dim, act_dim } => OnnxNet::Linear { obs_dim: *obs_dim, act_dim: *act_dim, params },
            EsPolicy::Mlp(spec) => OnnxNet::Mlp { spec, params },
        }
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        match self {
            OnnxNet::Mlp { spec, .. } => spec.input(),
            OnnxNet::Linear { obs_dim, .. } => *obs_dim,
        }
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        match self {
            OnnxNet::Mlp { spec, .. } => spec.output_dim(),
            OnnxNet::Linear { act_dim, .. } => *act_dim,
        }
    }

    fn check(&self) -> Result<()> {
        let (expected, got) = match self {
            OnnxNet::Mlp { spec, params } => {
                if spec.sizes.len() < 2 || spec.sizes.contains(&0) {
                    return Err(Error::Config { field: "sizes", msg: format!("MLP widths {:?} must be at least two sizes, none zero", spec.sizes) });
                }
                (spec.num_params(), params.len())
            }
            OnnxNet::Linear { obs_dim, act_dim, params } => {
                if *obs_dim == 0 || *act_dim == 0 {
                    return Err(Error::Config { field: "linear policy", msg: format!("obs_dim {obs_dim} and act_dim {act_dim} must be positive") });
                }
                (obs_dim * act_dim + act_dim, params.len())
            }
        };
        if expected != got {
            return Err(Error::Shape { what: "ONNX export: policy parameters".into(), expected, got });
        }
        Ok(())
    }
}

/// An observation normaliser folded into the graph ahead of the network:
/// `((obs - mean) * inv_std).clamp(-clip, clip)`.
#[derive(Debug, Clone, Copy)]
pub struct ObsNormalizer<'a> {
    /// Per-entry mean.
    pub mean: &'a [f32],
    /// Per-entry inverse standard deviation.
    pub inv_std: &'a [f32],
    /// Bound of the normalised value (hilo's ES runner uses 10).
    pub clip: f32,
}

/// Everything written into one ONNX model.
#[derive(Debug, Clone, Copy)]
pub struct PolicyExport<'a> {
    /// The network.
    pub net: OnnxNet<'a>,
    /// Observation normaliser applied first, if any.
    pub norm: Option<ObsNormalizer<'a>>,
    /// Model `metadata_props` (key, value), in order.
    pub metadata: &'a [(String, String)],
    /// Model `doc_string` (one line on what the model is).
    pub doc: &'a str,
}

/// A `TensorProto` of f32 values with `dims`, named `name`, values bit for bit in `raw_data`.
fn tensor(name: &str, dims: &[usize], values: &[f32]) -> Message {
    let mut t = Message::new();
    for &d in dims {
        t.int(1, d as i64);
    }
    t.int(2, FLOAT).string(8, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    t.bytes(9, &raw);
    t
}

/// A `ValueInfoProto`: float32 tensor `[batch, width]`.
fn batch_value(name: &str, width: usize) -> Message {
    let mut batch = Message::new();
    batch.string(2, BATCH_DIM);
    let mut w = Message::new();
    w.int(1, width as i64);
    let mut shape = Message::new();
    shape.message(1, &batch).message(1, &w);
    let mut tt = Message::new();
    tt.int(1, FLOAT).message(2, &shape);
    let mut ty = Message::new();
    ty.message(1, &tt);
    let mut v = Message::new();
    v.string(1, name).message(2, &ty);
    v
}

/// Graph under construction: nodes and initializers, each node named after its output.
struct Graph {
    nodes: Vec<Message>,
    inits: Vec<Message>,
}

impl Graph {
    fn node(&mut self, op: &str, inputs: &[&str], output: &str, attrs: &[Message]) {
        let mut n = Message::new();
        for i in inputs {
            n.string(1, i);
        }
        n.string(2, output).string(3, output).string(4, op);
        for a in attrs {
            n.message(5, a);
        }
        self.nodes.push(n);
    }

    fn init(&mut self, name: &str, dims: &[usize], values: &[f32]) {
        self.inits.push(tensor(name, dims, values));
    }
}

fn attr_float(name: &str, v: f32) -> Message {
    let mut a = Message::new();
    a.string(1, name).float(2, v).int(20, ATTR_FLOAT);
    a
}

fn attr_int(name: &str, v: i64) -> Message {
    let mut a = Message::new();
    a.string(1, name).int(3, v).int(20, ATTR_INT);
    a
}

/// The ONNX model of `e` as protobuf bytes (an `.onnx` file). Errors name the part whose size
/// does not fit (parameters, normaliser) or a clip bound that is not positive and finite.
pub fn policy_to_onnx(e: &PolicyExport) -> Result<Vec<u8>> {
    e.net.check()?;
    let od = e.net.obs_dim();
    let mut g = Graph { nodes: Vec::new(), inits: Vec::new() };
    let mut x = INPUT.to_string();
    if let Some(n) = &e.norm {
        for (what, v) in [("ONNX export: normaliser mean", n.mean), ("ONNX export: normaliser inv_std", n.inv_std)] {
            if v.len() != od {
                return Err(Error::Shape { what: what.into(), expected: od, got: v.len() });
            }
        }
        if !(n.clip.is_finite() && n.clip > 0.0) {
            return Err(Error::Config { field: "normaliser clip", msg: format!("{} must be positive and finite", n.clip) });
        }
        g.init("obs_mean", &[od], n.mean);
        g.init("obs_inv_std", &[od], n.inv_std);
        // Clip (opset ≥ 11) takes its bounds as scalar (rank-0) tensor inputs
        g.init("obs_clip_min", &[], &[-n.clip]);
        g.init("obs_clip_max", &[], &[n.clip]);
        g.node("Sub", &[INPUT, "obs_mean"], "obs_centered", &[]);
        g.node("Mul", &["obs_centered", "obs_inv_std"], "obs_scaled", &[]);
        g.node("Clip", &["obs_scaled", "obs_clip_min", "obs_clip_max"], "obs_normalized", &[]);
        x = "obs_normalized".into();
    }
    match e.net {
        OnnxNet::Linear { obs_dim, act_dim, params } => {
            let (w, b) = params.split_at(obs_dim * act_dim);
            g.init("linear.weight", &[act_dim, obs_dim], w);
            g.init("linear.bias", &[act_dim], b);
            // W is stored [act, obs] (a = W·x), so the Gemm multiplies by its transpose
            g.node("Gemm", &[&x, "linear.weight", "linear.bias"], OUTPUT, &[attr_int("transB", 1)]);
        }
        OnnxNet::Mlp { spec, params } => {
            let layers = spec.num_layers();
            for l in 0..layers {
                let (wo, bo) = spec.offsets(l);
                let (n_in, n_out) = (spec.sizes[l], spec.sizes[l + 1]);
                let (wn, bn) = (format!("layer{l}.weight"), format!("layer{l}.bias"));
                g.init(&wn, &[n_in, n_out], &params[wo..bo]);
                g.init(&bn, &[n_out], &params[bo..bo + n_out]);
                let act = if l + 1 == layers { spec.output } else { spec.hidden };
                let last = l + 1 == layers;
                let (z, y) = match act {
                    Activation::Identity if last => (OUTPUT.to_string(), OUTPUT.to_string()),
                    Activation::Identity => (format!("layer{l}.out"), format!("layer{l}.out")),
                    _ if last => (format!("layer{l}.pre"), OUTPUT.to_string()),
                    _ => (format!("layer{l}.pre"), format!("layer{l}.out")),
                };
                g.node("Gemm", &[&x, &wn, &bn], &z, &[]);
                match act {
                    Activation::Elu => g.node("Elu", &[&z], &y, &[attr_float("alpha", 1.0)]),
                    Activation::Tanh => g.node("Tanh", &[&z], &y, &[]),
                    Activation::Relu => g.node("Relu", &[&z], &y, &[]),
                    Activation::Identity => {}
                }
                x = y;
            }
        }
    }
    let mut graph = Message::new();
    for n in &g.nodes {
        graph.message(1, n);
    }
    graph.string(2, "hilo_policy");
    for t in &g.inits {
        graph.message(5, t);
    }
    graph.message(11, &batch_value(INPUT, od)).message(12, &batch_value(OUTPUT, e.net.act_dim()));

    let mut opset = Message::new();
    opset.string(1, "").int(2, OPSET);
    let mut model = Message::new();
    model.int(1, IR_VERSION).string(2, "hilo").string(3, env!("CARGO_PKG_VERSION")).string(6, e.doc).message(7, &graph).message(8, &opset);
    for (k, v) in e.metadata {
        let mut kv = Message::new();
        kv.string(1, k).string(2, v);
        model.message(14, &kv);
    }
    Ok(model.into_bytes())
}
