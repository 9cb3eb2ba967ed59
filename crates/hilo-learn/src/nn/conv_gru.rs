//! A recurrent image regressor: a conv stack embeds each single-channel image, the embedding is
//! concatenated with a vector input, a GRU integrates the sequence, and an MLP maps each hidden
//! state to the output — the shape of the chapter-6 heightmap predictor (JC
//! lstm_heightmap_predictor.py: conv (2, 4, 8) channels, kernels (5, 4, 3), each followed by a
//! leaky ReLU and, for strides > 1, a max pool of that size; GRU 256; MLP 3 × 256 ELU). The
//! learning crate knows nothing of robots: images, vectors and targets are just arrays.
//!
//! Training is on whole sequences, row-major `[T, batch, ...]`, with a masked MSE (the mean
//! square error over the outputs of a step, averaged over the steps whose mask is 1), by BPTT
//! through every block and AdamW; [`ConvGruWorkspace`] holds every buffer of a
//! `(max_t, batch)` problem, so forward, backward and the optimiser step do not allocate.

use super::activation::Activation;
use super::adam::{clip_global_norm, Adam};
use super::conv::{Conv2d, Conv2dSpec, Conv2dWorkspace, LeakyRelu, MaxPool2d, MaxPoolWorkspace};
use super::gru::{Gru, GruWorkspace};
use super::mlp::{Mlp, MlpSpec, MlpWorkspace};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Shape of a [`ConvGruRegressor`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvGruSpec {
    /// Image (rows, columns), one channel.
    pub image: (usize, usize),
    /// Conv layers: (output channels, square kernel, max-pool size after it; 1 = none).
    pub convs: Vec<(usize, usize, usize)>,
    /// Width of the vector input concatenated with the image embedding.
    pub vector: usize,
    /// GRU hidden width.
    pub hidden: usize,
    /// MLP hidden layers (ELU).
    pub mlp: Vec<usize>,
    /// Output width.
    pub output: usize,
}

impl ConvGruSpec {
    /// JC's heightmap predictor for `image` (48 × 16), `vector` proprioceptive inputs and
    /// `output` heights.
    pub fn heightmap(image: (usize, usize), vector: usize, output: usize) -> Self {
        ConvGruSpec { image, convs: vec![(2, 5, 2), (4, 4, 1), (8, 3, 1)], vector, hidden: 256, mlp: vec![256, 256, 256], output }
    }

    /// Width of the image embedding: channels × rows × columns after the last conv layer's
    /// activation and pool (computed without allocating: it is read in every step).
    pub fn embedding(&self) -> usize {
        let (mut c, (mut h, mut w)) = (1, self.image);
        for &(oc, k, pool) in &self.convs {
            assert!(h >= k && w >= k, "conv_gru: kernel {k} larger than the {h} x {w} map");
            (h, w) = (h - k + 1, w - k + 1);
            if pool > 1 {
                (h, w) = ((h - pool) / pool + 1, (w - pool) / pool + 1);
            }
            c = oc;
        }
        c * h * w
    }
}

/// The network: conv layers, GRU, MLP.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvGruRegressor {
    /// Shape.
    pub spec: ConvGruSpec,
    /// Conv layers.
    pub convs: Vec<Conv2d>,
    /// GRU over [embedding, vector].
    pub gru: Gru,
    /// Head.
    pub mlp: Mlp,
}

/// Buffers for sequences of up to `max_t` steps of up to `batch` sequences.
#[derive(Debug, Clone)]
pub struct ConvGruWorkspace {
    max_t: usize,
    batch: usize,
    conv: Vec<Conv2dWorkspace>,
    pool: Vec<Option<(MaxPool2d, MaxPoolWorkspace)>>,
    /// Activated conv outputs per layer (before the pool), `[n, c, h, w]`.
    act: Vec<Vec<f32>>,
    /// Gradients w.r.t. the activated outputs and the layer inputs.
    d_act: Vec<Vec<f32>>,
    d_in: Vec<Vec<f32>>,
    /// Per-image sizes of each layer's activation, input and (pooled) output.
    sizes: Vec<(usize, usize, usize)>,
    /// Gradient of the current stage's output during backward.
    d_top: Vec<f32>,
    /// GRU hidden states and outputs of the last forward, `[t, batch, ·]`.
    hs: Vec<f32>,
    out: Vec<f32>,
    gru_in: Vec<f32>,
    d_gru_in: Vec<f32>,
    gru: GruWorkspace,
    h0: Vec<f32>,
    mlp: MlpWorkspace,
    d_out: Vec<f32>,
    d_hidden: Vec<f32>,
    grads: Vec<Vec<f32>>,
}

/// AdamW state for every block.
#[derive(Debug, Clone)]
pub struct ConvGruOptimizer {
    adams: Vec<Adam>,
    /// Learning rate (JC 1e-3).
    pub lr: f32,
    /// Decoupled weight decay (PyTorch AdamW default 0.01).
    pub weight_decay: f32,
    /// Global gradient-norm clip (0 = off).
    pub max_grad_norm: f32,
}

const LEAKY: LeakyRelu = LeakyRelu { slope: 0.01 };

impl ConvGruRegressor {
    /// A network initialised like PyTorch's modules.
    pub fn new(spec: ConvGruSpec, rng: &mut Rng) -> Self {
        let mut c = 1;
        let convs: Vec<Conv2d> = spec
            .convs
            .iter()
            .map(|&(oc, k, _)| {
                let l = Conv2d::new(Conv2dSpec::new(c, oc, k), rng);
                c = oc;
                l
            })
            .collect();
        let gru = Gru::new(spec.embedding() + spec.vector, spec.hidden, rng);
        let mlp = Mlp::new(MlpSpec::new(spec.hidden, &spec.mlp, spec.output, Activation::Elu), rng);
        ConvGruRegressor { spec, convs, gru, mlp }
    }

    /// Every parameter block (conv layers, GRU, MLP), in a fixed order.
    pub fn blocks(&self) -> Vec<&[f32]> {
        let mut v: Vec<&[f32]> = self.convs.iter().map(|c| c.params.as_slice()).collect();
        v.push(&self.gru.params);
        v.push(&self.mlp.params);
        v
    }

    /// The blocks of [`ConvGruRegressor::blocks`], mutably (an iterator: the optimiser step
    /// walks them without allocating).
    fn blocks_mut(&mut self) -> impl Iterator<Item = &mut [f32]> {
        let convs = self.convs.iter_mut().map(|c| c.params.as_mut_slice());
        convs.chain(std::iter::once(self.gru.params.as_mut_slice())).chain(std::iter::once(self.mlp.params.as_mut_slice()))
    }

    /// Overwrites parameter block `k` (order of [`ConvGruRegressor::blocks`]).
    ///
    /// # Panics
    /// If `k` or the length is wrong.
    pub fn set_block(&mut self, k: usize, values: &[f32]) {
        self.blocks_mut().nth(k).expect("block index").copy_from_slice(values);
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.blocks().iter().map(|b| b.len()).sum()
    }

    /// A workspace for up to `max_t` steps of `batch` sequences.
    pub fn workspace(&self, max_t: usize, batch: usize) -> ConvGruWorkspace {
        let n = max_t * batch;
        let mut conv = Vec::new();
        let mut pool = Vec::new();
        let (mut act, mut d_act, mut d_in, mut sizes) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut c, (mut h, mut w)) = (1, self.spec.image);
        for (layer, &(oc, k, p)) in self.convs.iter().zip(&self.spec.convs) {
            let ws = layer.workspace(n, h, w);
            let input = c * h * w;
            d_in.push(vec![0.0; n * input]);
            let (oh, ow) = (h - k + 1, w - k + 1);
            conv.push(ws);
            act.push(vec![0.0; n * oc * oh * ow]);
            d_act.push(vec![0.0; n * oc * oh * ow]);
            if p > 1 {
                let mp = MaxPool2d::new(p, p);
                let pw = mp.workspace(n, oc, oh, ow);
                (h, w) = pw.out_hw();
                pool.push(Some((mp, pw)));
            } else {
                (h, w) = (oh, ow);
                pool.push(None);
            }
            sizes.push((oc * oh * ow, input, oc * h * w));
            c = oc;
        }
        let widest = sizes.iter().map(|s| s.0.max(s.1).max(s.2)).max().unwrap_or(0);
        let gi = self.gru.input;
        ConvGruWorkspace {
            max_t,
            batch,
            conv,
            pool,
            act,
            d_act,
            d_in,
            sizes,
            d_top: vec![0.0; n * widest],
            hs: vec![0.0; n * self.spec.hidden],
            out: vec![0.0; n * self.spec.output],
            gru_in: vec![0.0; n * gi],
            d_gru_in: vec![0.0; n * gi],
            gru: self.gru.workspace(batch, max_t),
            h0: vec![0.0; batch * self.spec.hidden],
            mlp: self.mlp.workspace(n),
            d_out: vec![0.0; n * self.spec.output],
            d_hidden: vec![0.0; n * self.spec.hidden],
            grads: self.blocks().iter().map(|b| vec![0.0; b.len()]).collect(),
        }
    }

    /// Embeds `n` images (`[n, rows, cols]`) into `ws.gru_in` rows (`[n, embedding + vector]`,
    /// the vector part written from `vectors`, `[n, vector]`).
    fn encode(&self, images: &[f32], vectors: &[f32], n: usize, ws: &mut ConvGruWorkspace) {
        let (e, v) = (self.spec.embedding(), self.spec.vector);
        let mut input: &[f32] = images;
        for l in 0..self.convs.len() {
            let y = self.convs[l].forward(input, n, &mut ws.conv[l]);
            let a = &mut ws.act[l][..y.len()];
            a.copy_from_slice(y);
            LEAKY.forward(a);
            input = match &mut ws.pool[l] {
                Some((mp, pw)) => mp.forward(&ws.act[l][..], n, pw),
                None => &ws.act[l][..],
            };
        }
        for r in 0..n {
            let row = &mut ws.gru_in[r * (e + v)..(r + 1) * (e + v)];
            row[..e].copy_from_slice(&input[r * e..(r + 1) * e]);
            row[e..].copy_from_slice(&vectors[r * v..(r + 1) * v]);
        }
    }

    /// Outputs for `t` steps of `batch` sequences from a zero state: `images` `[t, batch, rows,
    /// cols]`, `vectors` `[t, batch, vector]`; returns `[t, batch, output]`.
    pub fn forward<'w>(&self, images: &[f32], vectors: &[f32], t: usize, batch: usize, ws: &'w mut ConvGruWorkspace) -> &'w [f32] {
        assert!(t <= ws.max_t && batch <= ws.batch, "conv_gru: {t} x {batch} exceeds the workspace {} x {}", ws.max_t, ws.batch);
        let n = t * batch;
        self.encode(images, vectors, n, ws);
        ws.h0.fill(0.0);
        let nh = self.spec.hidden;
        let hs = self.gru.forward(&ws.gru_in, &ws.h0[..batch * nh], t, batch, &mut ws.gru);
        ws.hs[..n * nh].copy_from_slice(&hs[..n * nh]);
        let o = self.spec.output;
        let y = self.mlp.forward(&ws.hs[..n * nh], n, &mut ws.mlp);
        ws.out[..n * o].copy_from_slice(&y[..n * o]);
        &ws.out[..n * o]
    }

    /// One inference step of `batch` sequences from the hidden state `h` (`[batch, hidden]`,
    /// updated in place): returns `[batch, output]`.
    pub fn step<'w>(&self, image: &[f32], vector: &[f32], h: &mut [f32], batch: usize, ws: &'w mut ConvGruWorkspace) -> &'w [f32] {
        self.encode(image, vector, batch, ws);
        let nh = self.spec.hidden;
        let out = self.gru.forward(&ws.gru_in, &h[..batch * nh], 1, batch, &mut ws.gru);
        h[..batch * nh].copy_from_slice(&out[..batch * nh]);
        self.mlp.forward(&h[..batch * nh], batch, &mut ws.mlp)
    }

    /// Masked MSE of the last [`ConvGruRegressor::forward`]'s outputs against `targets` (`[t,
    /// batch, output]`) with `mask` (`[t, batch]`, 0 or 1); writes its gradient into the
    /// workspace for [`ConvGruRegressor::apply`] and returns the loss.
    pub fn loss_and_grad(&self, targets: &[f32], mask: &[f32], t: usize, batch: usize, ws: &mut ConvGruWorkspace) -> f32 {
        let (n, o, nh) = (t * batch, self.spec.output, self.spec.hidden);
        let count = mask[..n].iter().sum::<f32>().max(1.0);
        let mut loss = 0.0;
        for r in 0..n {
            for k in 0..o {
                let e = ws.out[r * o + k] - targets[r * o + k];
                loss += mask[r] * e * e / o as f32;
                ws.d_out[r * o + k] = mask[r] * 2.0 * e / (o as f32 * count);
            }
        }
        // head, then BPTT, then the conv stack from the embedding's gradient
        let nb = self.convs.len();
        let ConvGruWorkspace { conv, pool, act, d_act, d_in, sizes, d_top, hs, gru_in, d_gru_in, gru, mlp, d_out, d_hidden, grads, .. } = ws;
        let (g_convs, g_rest) = grads.split_at_mut(nb);
        let (g_gru, g_mlp) = g_rest.split_at_mut(1);
        self.mlp.backward(&hs[..n * nh], n, mlp, &d_out[..n * o], &mut g_mlp[0], Some(&mut d_hidden[..n * nh]));
        self.gru.backward(gru_in, t, batch, gru, &d_hidden[..n * nh], &mut g_gru[0], Some(&mut d_gru_in[..n * self.gru.input]), None);
        let (e, v) = (self.spec.embedding(), self.spec.vector);
        for r in 0..n {
            d_top[r * e..(r + 1) * e].copy_from_slice(&d_gru_in[r * (e + v)..r * (e + v) + e]);
        }
        for l in (0..nb).rev() {
            let (a, input, stage) = sizes[l];
            let (al, il) = (n * a, n * input);
            match &pool[l] {
                Some((mp, pw)) => mp.backward(n, pw, &d_top[..n * stage], &mut d_act[l][..al]),
                None => d_act[l][..al].copy_from_slice(&d_top[..al]),
            }
            LEAKY.backward(&mut d_act[l][..al], &act[l][..al]);
            let d_input = if l > 0 { Some(&mut d_in[l][..il]) } else { None };
            self.convs[l].backward(n, &mut conv[l], &d_act[l][..al], &mut g_convs[l], d_input);
            if l > 0 {
                d_top[..il].copy_from_slice(&d_in[l][..il]);
            }
        }
        loss / count
    }

    /// One AdamW step on the gradients in `ws` (after [`ConvGruRegressor::loss_and_grad`]).
    pub fn apply(&mut self, opt: &mut ConvGruOptimizer, ws: &mut ConvGruWorkspace) {
        if opt.max_grad_norm > 0.0 {
            clip_global_norm(&mut ws.grads, opt.max_grad_norm);
        }
        let (lr, wd) = (opt.lr, opt.weight_decay);
        for ((p, g), adam) in self.blocks_mut().zip(&ws.grads).zip(&mut opt.adams) {
            if wd > 0.0 {
                p.iter_mut().for_each(|x| *x *= 1.0 - lr * wd);
            }
            adam.step(p, g, lr);
        }
    }

    /// A fresh AdamW optimiser for this network.
    pub fn optimizer(&self, lr: f32, weight_decay: f32) -> ConvGruOptimizer {
        ConvGruOptimizer { adams: self.blocks().iter().map(|b| Adam::new(b.len())).collect(), lr, weight_decay, max_grad_norm: 1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> (ConvGruRegressor, Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>, usize, usize) {
        let spec = ConvGruSpec { image: (9, 7), convs: vec![(2, 3, 2), (3, 2, 1)], vector: 3, hidden: 5, mlp: vec![4], output: 2 };
        let mut rng = Rng::new(11);
        let net = ConvGruRegressor::new(spec, &mut rng);
        let (t, b) = (3, 2);
        let n = t * b;
        let r = |k: usize, rng: &mut Rng| (0..k).map(|_| rng.uniform_range(-1.0, 1.0) as f32).collect::<Vec<f32>>();
        let images = r(n * 63, &mut rng);
        let vectors = r(n * 3, &mut rng);
        let targets = r(n * 2, &mut rng);
        let mut mask = vec![1.0; n];
        mask[4] = 0.0;
        (net, images, vectors, targets, mask, t, b)
    }

    /// Every block's gradient (conv layers, GRU, MLP head) matches central finite differences
    /// of the masked loss, and a step at a masked position does not move the loss.
    #[test]
    fn gradients_match_finite_differences() {
        let (mut net, images, vectors, targets, mask, t, b) = tiny();
        let mut ws = net.workspace(t, b);
        net.forward(&images, &vectors, t, b, &mut ws);
        let loss = net.loss_and_grad(&targets, &mask, t, b, &mut ws);
        assert!(loss > 0.0);
        let grads = ws.grads.clone();
        let nblocks = grads.len();
        let loss_at = |net: &ConvGruRegressor| {
            let mut w = net.workspace(t, b);
            net.forward(&images, &vectors, t, b, &mut w);
            net.loss_and_grad(&targets, &mask, t, b, &mut w) as f64
        };
        for blk in 0..nblocks {
            let len = grads[blk].len();
            let mut checked = 0;
            for k in (0..len).step_by((len / 12).max(1)) {
                let h = 1e-2f32;
                let orig = net.blocks()[blk][k];
                net.blocks_mut().nth(blk).unwrap()[k] = orig + h;
                let up = loss_at(&net);
                net.blocks_mut().nth(blk).unwrap()[k] = orig - h;
                let down = loss_at(&net);
                net.blocks_mut().nth(blk).unwrap()[k] = orig;
                let fd = (up - down) / (2.0 * h as f64);
                let g = grads[blk][k] as f64;
                assert!((fd - g).abs() <= 2e-3 + 2e-2 * g.abs().max(fd.abs()), "block {blk} param {k}: analytic {g} vs fd {fd}");
                checked += 1;
            }
            assert!(checked >= 5);
        }
        // the masked step's target does not enter the loss
        let mut t2 = targets.clone();
        t2[4 * 2] += 5.0;
        let mut w = net.workspace(t, b);
        net.forward(&images, &vectors, t, b, &mut w);
        assert_eq!(net.loss_and_grad(&t2, &mask, t, b, &mut w), loss);
    }

    /// Stepping one sequence at a time from the carried state gives the sequence forward's
    /// outputs; a few hundred AdamW steps fit a small sequence task.
    #[test]
    fn step_inference_matches_forward_and_training_fits() {
        let (mut net, images, vectors, targets, mask, t, b) = tiny();
        let mut ws = net.workspace(t, b);
        let full = net.forward(&images, &vectors, t, b, &mut ws).to_vec();
        let mut h = vec![0.0; b * 5];
        let mut one = net.workspace(1, b);
        for s in 0..t {
            let y = net.step(&images[s * b * 63..(s + 1) * b * 63], &vectors[s * b * 3..(s + 1) * b * 3], &mut h, b, &mut one);
            for k in 0..b * 2 {
                assert!((y[k] - full[s * b * 2 + k]).abs() < 1e-5);
            }
        }
        let mut opt = net.optimizer(1e-2, 0.01);
        net.forward(&images, &vectors, t, b, &mut ws);
        let first = net.loss_and_grad(&targets, &mask, t, b, &mut ws);
        let mut last = first;
        for _ in 0..300 {
            net.forward(&images, &vectors, t, b, &mut ws);
            last = net.loss_and_grad(&targets, &mask, t, b, &mut ws);
            net.apply(&mut opt, &mut ws);
        }
        assert!(last < 0.05 * first, "loss {first} -> {last}");
    }
}
