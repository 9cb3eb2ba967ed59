//! A multilayer perceptron with a flat f32 parameter vector, fused bias + activation, explicit
//! backward pass and preallocated workspaces (no allocation by this code in forward/backward).
//!
//! Layer l computes `Y_l = f_l(Y_{l-1} · W_l + b_l)` with `W_l` stored row-major `[in, out]`,
//! batches row-major `[batch, features]`. Parameters are laid out layer by layer as
//! `W_0, b_0, W_1, b_1, …`. Derivatives of the activations are taken from the stored outputs, so
//! pre-activations are never kept.

use super::activation::Activation;
use super::gemm::{matmul_a_bt, matmul_at_b, matmul_par, reserve_scratch, Par};
use crate::rng::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows per parallel chunk in element-wise passes.
const ROW_CHUNK: usize = 256;
/// Batches below this many elements are processed on one thread.
const PAR_MIN_ELEMS: usize = 1 << 16;

/// Shape and activations of an MLP.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MlpSpec {
    /// Layer widths including input and output, e.g. `[48, 512, 256, 128, 12]`.
    pub sizes: Vec<usize>,
    /// Activation of hidden layers.
    pub hidden: Activation,
    /// Activation of the output layer.
    pub output: Activation,
}

impl MlpSpec {
    /// An MLP `input → hidden… → output` with the given hidden activation and a linear output.
    pub fn new(input: usize, hidden: &[usize], output: usize, act: Activation) -> Self {
        let mut sizes = vec![input];
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        MlpSpec { sizes, hidden: act, output: Activation::Identity }
    }

    /// Number of layers (weight matrices).
    pub fn num_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Total number of parameters.
    pub fn num_params(&self) -> usize {
        self.sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
    }

    /// Input width.
    pub fn input(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        *self.sizes.last().expect("an MLP has at least one layer")
    }

    /// Multiply-adds per sample of a forward pass.
    pub fn macs_per_sample(&self) -> usize {
        self.sizes.windows(2).map(|w| w[0] * w[1]).sum()
    }

    fn activation(&self, l: usize) -> Activation {
        if l + 1 == self.num_layers() { self.output } else { self.hidden }
    }

    /// Offsets (weights, bias) of layer `l` in the flat parameter vector.
    pub fn offsets(&self, l: usize) -> (usize, usize) {
        let before: usize = self.sizes[..=l].windows(2).map(|w| w[0] * w[1] + w[1]).sum();
        (before, before + self.sizes[l] * self.sizes[l + 1])
    }
}

/// An MLP: its spec and flat parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    /// Shape.
    pub spec: MlpSpec,
    /// Flat parameters, `spec.num_params()` long (layout in the module docs).
    pub params: Vec<f32>,
}

/// Preallocated buffers for forward and backward passes up to `capacity` rows.
///
/// With [`Par::Seq`] (see [`MlpWorkspace::sequential`]) passes run on the calling thread and
/// allocate nothing; with [`Par::Rayon`] (the default) large batches use rayon's threads, and
/// this code still allocates nothing itself, but rayon's job queue may.
#[derive(Debug, Clone)]
pub struct MlpWorkspace {
    capacity: usize,
    par: Par,
    /// Per-chunk column sums for the parallel bias gradient, `[chunks, max width]`.
    colsum: Vec<f32>,
    /// Outputs of each layer, `[capacity, sizes[l + 1]]`.
    acts: Vec<Vec<f32>>,
    /// Two back-propagation buffers, `[capacity, max width]`.
    delta: [Vec<f32>; 2],
}

impl MlpWorkspace {
    /// Buffers for batches of up to `capacity` rows of `spec`.
    pub fn new(spec: &MlpSpec, capacity: usize) -> Self {
        let maxw = *spec.sizes.iter().max().expect("nonempty");
        reserve_scratch();
        MlpWorkspace {
            capacity,
            par: Par::Rayon,
            colsum: vec![0.0; capacity.div_ceil(COLSUM_ROWS) * maxw],
            acts: spec.sizes[1..].iter().map(|&w| vec![0.0; capacity * w]).collect(),
            delta: [vec![0.0; capacity * maxw], vec![0.0; capacity * maxw]],
        }
    }

    /// Maximum batch size.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The same workspace running every pass on the calling thread (allocation-free).
    pub fn sequential(mut self) -> Self {
        self.par = Par::Seq;
        self
    }

    /// Threading of the passes.
    pub fn par(&self) -> Par {
        self.par
    }

    /// Sets the threading of the passes.
    pub fn set_par(&mut self, par: Par) {
        self.par = par;
    }
}

/// Rows per chunk of the parallel column sums.
const COLSUM_ROWS: usize = ROW_CHUNK * 4;

fn bias_act_rows(par: Par, z: &mut [f32], bias: &[f32], act: Activation) {
    // Dispatch once so that each inner loop is monomorphic and vectorises.
    match act {
        Activation::Elu => bias_act_impl(par, z, bias, |v| Activation::Elu.apply(v)),
        Activation::Tanh => bias_act_impl(par, z, bias, |v| Activation::Tanh.apply(v)),
        Activation::Relu => bias_act_impl(par, z, bias, |v| v.max(0.0)),
        Activation::Identity => bias_act_impl(par, z, bias, |v| v),
    }
}

fn bias_act_impl(par: Par, z: &mut [f32], bias: &[f32], f: impl Fn(f32) -> f32 + Sync + Copy) {
    let w = bias.len();
    let rows = |rows: &mut [f32]| {
        for row in rows.chunks_exact_mut(w) {
            for (y, &b) in row.iter_mut().zip(bias) {
                *y = f(*y + b);
            }
        }
    };
    if par == Par::Rayon && z.len() >= PAR_MIN_ELEMS {
        z.par_chunks_mut(ROW_CHUNK * w).for_each(rows);
    } else {
        rows(z);
    }
}

fn mul_derivative(par: Par, delta: &mut [f32], y: &[f32], act: Activation) {
    match act {
        Activation::Elu => mul_derivative_impl(par, delta, y, |y| Activation::Elu.derivative_from_output(y)),
        Activation::Tanh => mul_derivative_impl(par, delta, y, |y| 1.0 - y * y),
        Activation::Relu => mul_derivative_impl(par, delta, y, |y| if y > 0.0 { 1.0 } else { 0.0 }),
        Activation::Identity => {}
    }
}

fn mul_derivative_impl(par: Par, delta: &mut [f32], y: &[f32], f: impl Fn(f32) -> f32 + Sync + Copy) {
    let g = |(d, y): (&mut [f32], &[f32])| {
        for (d, &y) in d.iter_mut().zip(y) {
            *d *= f(y);
        }
    };
    if par == Par::Rayon && delta.len() >= PAR_MIN_ELEMS {
        delta.par_chunks_mut(ROW_CHUNK * 64).zip(y.par_chunks(ROW_CHUNK * 64)).for_each(g);
    } else {
        g((delta, y));
    }
}

/// Column sums of `d` (`[rows, w]`) into `out`, in a fixed chunk order (deterministic);
/// `partial` holds one row of `w` per chunk of [`COLSUM_ROWS`] rows.
fn col_sums(par: Par, d: &[f32], w: usize, out: &mut [f32], partial: &mut [f32]) {
    out.fill(0.0);
    let rows = d.len() / w;
    let sum_rows = |c: &[f32], s: &mut [f32]| {
        for row in c.chunks_exact(w) {
            for (o, &x) in s.iter_mut().zip(row) {
                *o += x;
            }
        }
    };
    if par == Par::Seq || d.len() < PAR_MIN_ELEMS {
        sum_rows(d, out);
        return;
    }
    let chunks = rows.div_ceil(COLSUM_ROWS);
    let partial = &mut partial[..chunks * w];
    partial.fill(0.0);
    d[..rows * w].par_chunks(COLSUM_ROWS * w).zip(partial.par_chunks_mut(w)).for_each(|(c, s)| sum_rows(c, s));
    for p in partial.chunks_exact(w) {
        for (o, &x) in out.iter_mut().zip(p) {
            *o += x;
        }
    }
}

impl Mlp {
    /// Parameters initialised like PyTorch's `nn.Linear`: weights and biases U(±1/√fan_in).
    pub fn new(spec: MlpSpec, rng: &mut Rng) -> Self {
        let mut params = vec![0.0; spec.num_params()];
        for l in 0..spec.num_layers() {
            let (wo, bo) = spec.offsets(l);
            let (i, o) = (spec.sizes[l], spec.sizes[l + 1]);
            let bound = 1.0 / (i as f64).sqrt();
            for p in &mut params[wo..bo + o] {
                *p = rng.uniform_range(-bound, bound) as f32;
            }
        }
        Mlp { spec, params }
    }

    /// Multiplies the last layer's weights and bias by `scale` (small initial outputs).
    pub fn scale_output_layer(&mut self, scale: f32) {
        let l = self.spec.num_layers() - 1;
        let (wo, _) = self.spec.offsets(l);
        self.params[wo..].iter_mut().for_each(|p| *p *= scale);
    }

    /// A workspace for batches of up to `capacity` rows.
    pub fn workspace(&self, capacity: usize) -> MlpWorkspace {
        MlpWorkspace::new(&self.spec, capacity)
    }

    /// Forward pass over `batch` rows of `x` (`[batch, input]`); returns the output rows
    /// (`[batch, output]`, inside the workspace) and keeps activations for [`Mlp::backward`].
    ///
    /// # Panics
    /// If `batch` exceeds the workspace capacity or `x` is too short.
    pub fn forward<'w>(&self, x: &[f32], batch: usize, ws: &'w mut MlpWorkspace) -> &'w [f32] {
        forward_with(&self.spec, &self.params, x, batch, ws)
    }

    /// Backward pass for the last [`Mlp::forward`] on the same `x`: given `d_out = ∂L/∂Y`
    /// (`[batch, output]`), **overwrites** `grad` (`num_params`) with ∂L/∂θ and, if given,
    /// `d_input` (`[batch, input]`) with ∂L/∂X.
    pub fn backward(
        &self,
        x: &[f32],
        batch: usize,
        ws: &mut MlpWorkspace,
        d_out: &[f32],
        grad: &mut [f32],
        d_input: Option<&mut [f32]>,
    ) {
        let spec = &self.spec;
        let nl = spec.num_layers();
        assert_eq!(grad.len(), self.params.len(), "grad: one entry per parameter");
        let out_w = spec.output_dim();
        assert!(d_out.len() >= batch * out_w, "d_out: [batch, output]");
        let MlpWorkspace { acts, delta, colsum, par, .. } = ws;
        let par = *par;
        let [d_a, d_b] = delta;
        let (mut cur, mut next) = (d_a, d_b);
        cur[..batch * out_w].copy_from_slice(&d_out[..batch * out_w]);
        mul_derivative(par, &mut cur[..batch * out_w], &acts[nl - 1][..batch * out_w], spec.activation(nl - 1));
        let mut d_input = d_input;
        for l in (0..nl).rev() {
            let (i, o) = (spec.sizes[l], spec.sizes[l + 1]);
            let (wo, bo) = spec.offsets(l);
            let input: &[f32] = if l == 0 { &x[..batch * i] } else { &acts[l - 1][..batch * i] };
            let d = &cur[..batch * o];
            let (gw, gb) = grad[wo..bo + o].split_at_mut(i * o);
            matmul_at_b(par, batch, i, o, input, d, 0.0, gw);
            col_sums(par, d, o, gb, colsum);
            let w = &self.params[wo..bo];
            if l > 0 {
                matmul_a_bt(par, batch, o, i, d, w, 0.0, &mut next[..batch * i]);
                mul_derivative(par, &mut next[..batch * i], &acts[l - 1][..batch * i], spec.activation(l - 1));
                std::mem::swap(&mut cur, &mut next);
            } else if let Some(di) = d_input.as_deref_mut() {
                matmul_a_bt(par, batch, o, i, d, w, 0.0, &mut di[..batch * i]);
            }
        }
    }
}

/// Forward pass with an explicit parameter vector (used by evolution strategies, which evaluate
/// many parameter vectors of one spec). See [`Mlp::forward`].
pub fn forward_with<'w>(spec: &MlpSpec, params: &[f32], x: &[f32], batch: usize, ws: &'w mut MlpWorkspace) -> &'w [f32] {
    assert!(batch <= ws.capacity, "batch {batch} exceeds workspace capacity {}", ws.capacity);
    assert!(x.len() >= batch * spec.input(), "x: [batch, {}]", spec.input());
    assert_eq!(params.len(), spec.num_params(), "params: one entry per parameter");
    let nl = spec.num_layers();
    for l in 0..nl {
        let (i, o) = (spec.sizes[l], spec.sizes[l + 1]);
        let (wo, bo) = spec.offsets(l);
        let (before, rest) = ws.acts.split_at_mut(l);
        let input: &[f32] = if l == 0 { &x[..batch * i] } else { &before[l - 1][..batch * i] };
        let out = &mut rest[0][..batch * o];
        matmul_par(ws.par, batch, i, o, input, &params[wo..bo], 0.0, out);
        bias_act_rows(ws.par, out, &params[bo..bo + o], spec.activation(l));
    }
    &ws.acts[nl - 1][..batch * spec.output_dim()]
}
