//! A GRU cell in PyTorch's convention, unrolled over short sequences, with an explicit
//! backward pass through time (BPTT) and preallocated workspaces.
//!
//! ```text
//! r  = σ(W_ir x + b_ir + W_hr h + b_hr)
//! z  = σ(W_iz x + b_iz + W_hz h + b_hz)
//! n  = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn))
//! h' = (1 − z) ⊙ n + z ⊙ h
//! ```
//!
//! Parameters are laid out as PyTorch's `nn.GRU` (one layer): `weight_ih [3H, I]`,
//! `weight_hh [3H, H]` (gate rows in the order r, z, n), `bias_ih [3H]`, `bias_hh [3H]`.
//! Sequences are row-major `[T, batch, features]`.

use super::gemm::{sgemm_strided, Par};
use crate::rng::Rng;

/// A single-layer GRU: input and hidden widths and flat parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Gru {
    /// Input width I.
    pub input: usize,
    /// Hidden width H.
    pub hidden: usize,
    /// `weight_ih, weight_hh, bias_ih, bias_hh` (module docs).
    pub params: Vec<f32>,
}

/// Buffers of a [`Gru`] for up to `max_t` steps of up to `capacity` sequences.
#[derive(Debug, Clone)]
pub struct GruWorkspace {
    capacity: usize,
    max_t: usize,
    par: Par,
    /// Hidden states `h_0 … h_T`, `[T + 1, batch, H]`.
    hs: Vec<f32>,
    /// Gate activations r, z, n per step, `[T, batch, 3H]`.
    gates: Vec<f32>,
    /// `W_hn h + b_hn` per step, `[T, batch, H]`.
    ghn: Vec<f32>,
    /// Gate pre-activations from the input / hidden products of one step, `[batch, 3H]`.
    gi: Vec<f32>,
    gh: Vec<f32>,
    /// Backward: ∂L/∂h of the running step and the pre-activation gradients.
    dh: Vec<f32>,
    dgi: Vec<f32>,
    dgh: Vec<f32>,
}

impl GruWorkspace {
    /// Sets the threading of the products (default [`Par::Seq`]: allocation-free).
    pub fn set_par(&mut self, par: Par) {
        self.par = par;
    }
}

#[inline]
fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

impl Gru {
    /// Parameters initialised like PyTorch: U(±1/√H).
    pub fn new(input: usize, hidden: usize, rng: &mut Rng) -> Self {
        let n = 3 * hidden * (input + hidden) + 6 * hidden;
        let bound = 1.0 / (hidden as f64).sqrt();
        Gru { input, hidden, params: (0..n).map(|_| rng.uniform_range(-bound, bound) as f32).collect() }
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// Offsets of `weight_hh`, `bias_ih`, `bias_hh` in the flat parameters.
    fn offsets(&self) -> (usize, usize, usize) {
        let (i, h) = (self.input, self.hidden);
        let whh = 3 * h * i;
        let bih = whh + 3 * h * h;
        (whh, bih, bih + 3 * h)
    }

    /// A workspace for up to `max_t` steps of up to `capacity` sequences.
    pub fn workspace(&self, capacity: usize, max_t: usize) -> GruWorkspace {
        let (b, h) = (capacity, self.hidden);
        super::gemm::reserve_scratch();
        GruWorkspace {
            capacity,
            max_t,
            par: Par::Seq,
            hs: vec![0.0; (max_t + 1) * b * h],
            gates: vec![0.0; max_t * b * 3 * h],
            ghn: vec![0.0; max_t * b * h],
            gi: vec![0.0; b * 3 * h],
            gh: vec![0.0; b * 3 * h],
            dh: vec![0.0; b * h],
            dgi: vec![0.0; b * 3 * h],
            dgh: vec![0.0; b * 3 * h],
        }
    }

    /// Runs `t` steps over `xs` (`[t, batch, I]`) from `h0` (`[batch, H]`); returns the hidden
    /// states `h_1 … h_t` (`[t, batch, H]`, the last `batch · H` of which is the final state) and
    /// keeps what [`Gru::backward`] needs. For step-by-step inference call it with `t = 1` and
    /// the previous state as `h0`.
    ///
    /// # Panics
    /// If `t` or `batch` exceed the workspace or a slice is too short.
    pub fn forward<'w>(&self, xs: &[f32], h0: &[f32], t: usize, batch: usize, ws: &'w mut GruWorkspace) -> &'w [f32] {
        let (ni, nh) = (self.input, self.hidden);
        assert!(t <= ws.max_t && batch <= ws.capacity, "gru: {t} steps × {batch} exceed the workspace");
        assert!(xs.len() >= t * batch * ni && h0.len() >= batch * nh, "gru: xs [t, batch, {ni}], h0 [batch, {nh}]");
        let (whh_o, bih_o, bhh_o) = self.offsets();
        let p = &self.params;
        let (w_ih, w_hh) = (&p[..whh_o], &p[whh_o..bih_o]);
        let (b_ih, b_hh) = (&p[bih_o..bhh_o], &p[bhh_o..]);
        let bh = batch * nh;
        ws.hs[..bh].copy_from_slice(&h0[..bh]);
        for s in 0..t {
            let x = &xs[s * batch * ni..(s + 1) * batch * ni];
            // gi = x · W_ihᵀ, gh = h · W_hhᵀ (both [batch, 3H]).
            sgemm_strided(ws.par, batch, ni, 3 * nh, 1.0, x, ni, 1, w_ih, 1, ni, 0.0, &mut ws.gi);
            let (prev, next) = ws.hs.split_at_mut((s + 1) * bh);
            let h = &prev[s * bh..];
            sgemm_strided(ws.par, batch, nh, 3 * nh, 1.0, h, nh, 1, w_hh, 1, nh, 0.0, &mut ws.gh);
            let gates = &mut ws.gates[s * batch * 3 * nh..(s + 1) * batch * 3 * nh];
            let ghn = &mut ws.ghn[s * bh..(s + 1) * bh];
            let hn = &mut next[..bh];
            for b in 0..batch {
                let gi = &ws.gi[b * 3 * nh..(b + 1) * 3 * nh];
                let gh = &ws.gh[b * 3 * nh..(b + 1) * 3 * nh];
                let g = &mut gates[b * 3 * nh..(b + 1) * 3 * nh];
                for j in 0..nh {
                    let r = sigmoid(gi[j] + b_ih[j] + gh[j] + b_hh[j]);
                    let z = sigmoid(gi[nh + j] + b_ih[nh + j] + gh[nh + j] + b_hh[nh + j]);
                    let hh = gh[2 * nh + j] + b_hh[2 * nh + j];
                    let n = (gi[2 * nh + j] + b_ih[2 * nh + j] + r * hh).tanh();
                    g[j] = r;
                    g[nh + j] = z;
                    g[2 * nh + j] = n;
                    ghn[b * nh + j] = hh;
                    hn[b * nh + j] = (1.0 - z) * n + z * h[b * nh + j];
                }
            }
        }
        &ws.hs[bh..(t + 1) * bh]
    }

    /// BPTT for the last [`Gru::forward`] (same `xs`, `t`, `batch`): given `d_hs = ∂L/∂h_s` for
    /// every output state (`[t, batch, H]`; zeros where a state is not used), **overwrites**
    /// `grad` (`num_params`) and, if given, `d_xs` (`[t, batch, I]`) and `d_h0` (`[batch, H]`).
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        xs: &[f32],
        t: usize,
        batch: usize,
        ws: &mut GruWorkspace,
        d_hs: &[f32],
        grad: &mut [f32],
        d_xs: Option<&mut [f32]>,
        d_h0: Option<&mut [f32]>,
    ) {
        let (ni, nh) = (self.input, self.hidden);
        let bh = batch * nh;
        assert_eq!(grad.len(), self.params.len(), "gru: grad has one entry per parameter");
        assert!(d_hs.len() >= t * bh, "gru: d_hs is [t, batch, {nh}]");
        let (whh_o, bih_o, _) = self.offsets();
        grad.fill(0.0);
        let p = &self.params;
        let (w_ih, w_hh) = (&p[..whh_o], &p[whh_o..bih_o]);
        let (g_wih, rest) = grad.split_at_mut(whh_o);
        let (g_whh, rest) = rest.split_at_mut(bih_o - whh_o);
        let (g_bih, g_bhh) = rest.split_at_mut(3 * nh);
        let mut d_xs = d_xs;
        ws.dh[..bh].fill(0.0);
        for s in (0..t).rev() {
            let x = &xs[s * batch * ni..(s + 1) * batch * ni];
            let h = &ws.hs[s * bh..(s + 1) * bh];
            let gates = &ws.gates[s * batch * 3 * nh..(s + 1) * batch * 3 * nh];
            let ghn = &ws.ghn[s * bh..(s + 1) * bh];
            for b in 0..batch {
                let g = &gates[b * 3 * nh..(b + 1) * 3 * nh];
                let dgi = &mut ws.dgi[b * 3 * nh..(b + 1) * 3 * nh];
                let dgh = &mut ws.dgh[b * 3 * nh..(b + 1) * 3 * nh];
                for j in 0..nh {
                    let k = b * nh + j;
                    let dh = ws.dh[k] + d_hs[s * bh + k];
                    let (r, z, n) = (g[j], g[nh + j], g[2 * nh + j]);
                    let dn = dh * (1.0 - z);
                    let dz = dh * (h[k] - n);
                    let dan = dn * (1.0 - n * n);
                    let dr = dan * ghn[k];
                    let dar = dr * r * (1.0 - r);
                    let daz = dz * z * (1.0 - z);
                    dgi[j] = dar;
                    dgi[nh + j] = daz;
                    dgi[2 * nh + j] = dan;
                    dgh[j] = dar;
                    dgh[nh + j] = daz;
                    dgh[2 * nh + j] = dan * r;
                    // Direct path h → h'; the path through the products is added below.
                    ws.dh[k] = dh * z;
                }
            }
            let (dgi, dgh) = (&ws.dgi[..batch * 3 * nh], &ws.dgh[..batch * 3 * nh]);
            // Weight gradients: dW_ih += dgiᵀ · x, dW_hh += dghᵀ · h.
            sgemm_strided(ws.par, 3 * nh, batch, ni, 1.0, dgi, 1, 3 * nh, x, ni, 1, 1.0, g_wih);
            sgemm_strided(ws.par, 3 * nh, batch, nh, 1.0, dgh, 1, 3 * nh, h, nh, 1, 1.0, g_whh);
            for b in 0..batch {
                for (gb, &d) in g_bih.iter_mut().zip(&dgi[b * 3 * nh..(b + 1) * 3 * nh]) {
                    *gb += d;
                }
                for (gb, &d) in g_bhh.iter_mut().zip(&dgh[b * 3 * nh..(b + 1) * 3 * nh]) {
                    *gb += d;
                }
            }
            // dh_{s} += dgh · W_hh; dx_s = dgi · W_ih.
            sgemm_strided(ws.par, batch, 3 * nh, nh, 1.0, dgh, 3 * nh, 1, w_hh, nh, 1, 1.0, &mut ws.dh);
            if let Some(dx) = d_xs.as_deref_mut() {
                let dx = &mut dx[s * batch * ni..(s + 1) * batch * ni];
                sgemm_strided(ws.par, batch, 3 * nh, ni, 1.0, dgi, 3 * nh, 1, w_ih, ni, 1, 0.0, dx);
            }
        }
        if let Some(d0) = d_h0 {
            d0[..bh].copy_from_slice(&ws.dh[..bh]);
        }
    }
}
