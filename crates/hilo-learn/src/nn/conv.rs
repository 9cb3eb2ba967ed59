//! Convolution building blocks for image-like inputs (the depth-image heightmap predictor):
//! [`Conv2d`] (valid padding, stride; im2col + gemm), [`MaxPool2d`] and [`LeakyRelu`], each with
//! an explicit backward pass and preallocated workspaces (no allocation in forward/backward).
//!
//! Layout: a batch of feature maps is row-major `[batch, channels, height, width]` (PyTorch's
//! NCHW). A conv layer's parameters are laid out as PyTorch's: weight `[out, in, kh, kw]`, then
//! bias `[out]`.

use super::gemm::{sgemm_strided, Par};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Shape of a 2-D convolution (valid padding).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Conv2dSpec {
    /// Input channels.
    pub in_channels: usize,
    /// Output channels.
    pub out_channels: usize,
    /// Kernel (height, width).
    pub kernel: (usize, usize),
    /// Stride (vertical, horizontal).
    pub stride: (usize, usize),
}

impl Conv2dSpec {
    /// A square `k × k` kernel with stride 1.
    pub fn new(in_channels: usize, out_channels: usize, k: usize) -> Self {
        Conv2dSpec { in_channels, out_channels, kernel: (k, k), stride: (1, 1) }
    }

    /// Output (height, width) for an input of `h × w`.
    ///
    /// # Panics
    /// If the kernel does not fit the input.
    pub fn out_hw(&self, h: usize, w: usize) -> (usize, usize) {
        let (kh, kw) = self.kernel;
        assert!(h >= kh && w >= kw, "conv: kernel {kh}×{kw} larger than input {h}×{w}");
        ((h - kh) / self.stride.0 + 1, (w - kw) / self.stride.1 + 1)
    }

    /// Inner dimension of the im2col product (`in · kh · kw`).
    pub fn patch(&self) -> usize {
        self.in_channels * self.kernel.0 * self.kernel.1
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.out_channels * self.patch() + self.out_channels
    }
}

/// A 2-D convolution layer: its spec and flat parameters (weight then bias).
#[derive(Debug, Clone, PartialEq)]
pub struct Conv2d {
    /// Shape.
    pub spec: Conv2dSpec,
    /// `[out, in, kh, kw]` weights followed by `[out]` biases.
    pub params: Vec<f32>,
}

/// Buffers of a [`Conv2d`] for batches of up to `capacity` inputs of one size.
#[derive(Debug, Clone)]
pub struct Conv2dWorkspace {
    capacity: usize,
    in_hw: (usize, usize),
    out_hw: (usize, usize),
    /// im2col patches per sample, `[capacity, patch, oh · ow]` (kept for backward).
    col: Vec<f32>,
    /// Outputs, `[capacity, out, oh, ow]`.
    out: Vec<f32>,
    /// Patch gradient of one sample, `[patch, oh · ow]`.
    dcol: Vec<f32>,
}

impl Conv2dWorkspace {
    /// Output (height, width).
    pub fn out_hw(&self) -> (usize, usize) {
        self.out_hw
    }
}

impl Conv2d {
    /// Parameters initialised like PyTorch's `nn.Conv2d`: U(±1/√fan_in), fan_in = in · kh · kw.
    pub fn new(spec: Conv2dSpec, rng: &mut Rng) -> Self {
        let bound = 1.0 / (spec.patch() as f64).sqrt();
        let params = (0..spec.num_params()).map(|_| rng.uniform_range(-bound, bound) as f32).collect();
        Conv2d { spec, params }
    }

    /// A workspace for batches of up to `capacity` inputs of `h × w`.
    pub fn workspace(&self, capacity: usize, h: usize, w: usize) -> Conv2dWorkspace {
        let (oh, ow) = self.spec.out_hw(h, w);
        let (k, p) = (self.spec.patch(), oh * ow);
        super::gemm::reserve_scratch();
        Conv2dWorkspace {
            capacity,
            in_hw: (h, w),
            out_hw: (oh, ow),
            col: vec![0.0; capacity * k * p],
            out: vec![0.0; capacity * self.spec.out_channels * p],
            dcol: vec![0.0; k * p],
        }
    }

    fn im2col(&self, x: &[f32], (h, w): (usize, usize), (oh, ow): (usize, usize), col: &mut [f32]) {
        let (kh, kw) = self.spec.kernel;
        let (sh, sw) = self.spec.stride;
        let p = oh * ow;
        for c in 0..self.spec.in_channels {
            let plane = &x[c * h * w..(c + 1) * h * w];
            for i in 0..kh {
                for j in 0..kw {
                    let row = &mut col[((c * kh + i) * kw + j) * p..][..p];
                    for oy in 0..oh {
                        let src = &plane[(oy * sh + i) * w + j..];
                        let dst = &mut row[oy * ow..(oy + 1) * ow];
                        for (ox, d) in dst.iter_mut().enumerate() {
                            *d = src[ox * sw];
                        }
                    }
                }
            }
        }
    }

    fn col2im_add(&self, dcol: &[f32], (h, w): (usize, usize), (oh, ow): (usize, usize), dx: &mut [f32]) {
        let (kh, kw) = self.spec.kernel;
        let (sh, sw) = self.spec.stride;
        let p = oh * ow;
        for c in 0..self.spec.in_channels {
            let plane = &mut dx[c * h * w..(c + 1) * h * w];
            for i in 0..kh {
                for j in 0..kw {
                    let row = &dcol[((c * kh + i) * kw + j) * p..][..p];
                    for oy in 0..oh {
                        let base = (oy * sh + i) * w + j;
                        for (ox, &g) in row[oy * ow..(oy + 1) * ow].iter().enumerate() {
                            plane[base + ox * sw] += g;
                        }
                    }
                }
            }
        }
    }

    /// Forward pass over `batch` inputs `x` (`[batch, in, h, w]`); returns `[batch, out, oh, ow]`.
    ///
    /// # Panics
    /// If `batch` exceeds the workspace capacity or `x` is too short.
    pub fn forward<'w>(&self, x: &[f32], batch: usize, ws: &'w mut Conv2dWorkspace) -> &'w [f32] {
        assert!(batch <= ws.capacity, "conv: batch {batch} exceeds capacity {}", ws.capacity);
        let (h, w) = ws.in_hw;
        let (oh, ow) = ws.out_hw;
        let (ic, oc, k, p) = (self.spec.in_channels, self.spec.out_channels, self.spec.patch(), oh * ow);
        assert!(x.len() >= batch * ic * h * w, "conv: x is [batch, {ic}, {h}, {w}]");
        let (wt, bias) = self.params.split_at(oc * k);
        for b in 0..batch {
            let col = &mut ws.col[b * k * p..(b + 1) * k * p];
            self.im2col(&x[b * ic * h * w..(b + 1) * ic * h * w], (h, w), (oh, ow), col);
            let out = &mut ws.out[b * oc * p..(b + 1) * oc * p];
            sgemm_strided(Par::Seq, oc, k, p, 1.0, wt, k, 1, col, p, 1, 0.0, out);
            for (row, &bv) in out.chunks_exact_mut(p).zip(bias) {
                row.iter_mut().for_each(|y| *y += bv);
            }
        }
        &ws.out[..batch * oc * p]
    }

    /// Backward pass for the last [`Conv2d::forward`] (same `x`): given `d_out` (`[batch, out,
    /// oh, ow]`), **overwrites** `grad` (`num_params`) and, if given, `d_input` (`[batch, in, h,
    /// w]`).
    pub fn backward(&self, batch: usize, ws: &mut Conv2dWorkspace, d_out: &[f32], grad: &mut [f32], d_input: Option<&mut [f32]>) {
        let (h, w) = ws.in_hw;
        let (oh, ow) = ws.out_hw;
        let (ic, oc, k, p) = (self.spec.in_channels, self.spec.out_channels, self.spec.patch(), oh * ow);
        assert_eq!(grad.len(), self.params.len(), "conv: grad has one entry per parameter");
        assert!(d_out.len() >= batch * oc * p, "conv: d_out is [batch, {oc}, {oh}, {ow}]");
        let (gw, gb) = grad.split_at_mut(oc * k);
        gw.fill(0.0);
        gb.fill(0.0);
        let wt = &self.params[..oc * k];
        let mut d_input = d_input;
        if let Some(dx) = d_input.as_deref_mut() {
            assert!(dx.len() >= batch * ic * h * w, "conv: d_input is [batch, {ic}, {h}, {w}]");
            dx[..batch * ic * h * w].fill(0.0);
        }
        for b in 0..batch {
            let col = &ws.col[b * k * p..(b + 1) * k * p];
            let dy = &d_out[b * oc * p..(b + 1) * oc * p];
            // dW += dY · colᵀ, db += row sums of dY.
            sgemm_strided(Par::Seq, oc, p, k, 1.0, dy, p, 1, col, 1, p, 1.0, gw);
            for (g, row) in gb.iter_mut().zip(dy.chunks_exact(p)) {
                *g += row.iter().sum::<f32>();
            }
            if let Some(dx) = d_input.as_deref_mut() {
                // dcol = Wᵀ · dY, scattered back onto the input.
                sgemm_strided(Par::Seq, k, oc, p, 1.0, wt, 1, k, dy, p, 1, 0.0, &mut ws.dcol);
                self.col2im_add(&ws.dcol, (h, w), (oh, ow), &mut dx[b * ic * h * w..(b + 1) * ic * h * w]);
            }
        }
    }
}

/// 2-D max pooling (valid padding) per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MaxPool2d {
    /// Window (height, width).
    pub kernel: (usize, usize),
    /// Stride (vertical, horizontal).
    pub stride: (usize, usize),
}

/// Buffers of a [`MaxPool2d`]: outputs and the argmax of every output (for backward).
#[derive(Debug, Clone)]
pub struct MaxPoolWorkspace {
    capacity: usize,
    channels: usize,
    in_hw: (usize, usize),
    out_hw: (usize, usize),
    out: Vec<f32>,
    argmax: Vec<u32>,
}

impl MaxPoolWorkspace {
    /// Output (height, width).
    pub fn out_hw(&self) -> (usize, usize) {
        self.out_hw
    }
}

impl MaxPool2d {
    /// A square `k × k` window with stride `s`.
    pub fn new(k: usize, s: usize) -> Self {
        MaxPool2d { kernel: (k, k), stride: (s, s) }
    }

    /// Output (height, width) for an input of `h × w`.
    pub fn out_hw(&self, h: usize, w: usize) -> (usize, usize) {
        let (kh, kw) = self.kernel;
        assert!(h >= kh && w >= kw, "pool: window {kh}×{kw} larger than input {h}×{w}");
        ((h - kh) / self.stride.0 + 1, (w - kw) / self.stride.1 + 1)
    }

    /// A workspace for up to `capacity` inputs of `channels × h × w`.
    pub fn workspace(&self, capacity: usize, channels: usize, h: usize, w: usize) -> MaxPoolWorkspace {
        let (oh, ow) = self.out_hw(h, w);
        let n = capacity * channels * oh * ow;
        MaxPoolWorkspace { capacity, channels, in_hw: (h, w), out_hw: (oh, ow), out: vec![0.0; n], argmax: vec![0; n] }
    }

    /// Forward pass; returns `[batch, channels, oh, ow]`. Ties go to the first maximum.
    pub fn forward<'w>(&self, x: &[f32], batch: usize, ws: &'w mut MaxPoolWorkspace) -> &'w [f32] {
        assert!(batch <= ws.capacity, "pool: batch {batch} exceeds capacity {}", ws.capacity);
        let ((h, w), (oh, ow)) = (ws.in_hw, ws.out_hw);
        let planes = batch * ws.channels;
        assert!(x.len() >= planes * h * w, "pool: x too short");
        let (kh, kw) = self.kernel;
        let (sh, sw) = self.stride;
        for pl in 0..planes {
            let src = &x[pl * h * w..(pl + 1) * h * w];
            for oy in 0..oh {
                for ox in 0..ow {
                    let (mut best, mut arg) = (f32::NEG_INFINITY, (oy * sh) * w + ox * sw);
                    for i in 0..kh {
                        for j in 0..kw {
                            let idx = (oy * sh + i) * w + ox * sw + j;
                            if src[idx] > best {
                                best = src[idx];
                                arg = idx;
                            }
                        }
                    }
                    let o = pl * oh * ow + oy * ow + ox;
                    ws.out[o] = best;
                    ws.argmax[o] = arg as u32;
                }
            }
        }
        &ws.out[..planes * oh * ow]
    }

    /// Backward pass for the last forward: **overwrites** `d_input` (`[batch, channels, h, w]`).
    pub fn backward(&self, batch: usize, ws: &MaxPoolWorkspace, d_out: &[f32], d_input: &mut [f32]) {
        let ((h, w), (oh, ow)) = (ws.in_hw, ws.out_hw);
        let planes = batch * ws.channels;
        d_input[..planes * h * w].fill(0.0);
        for pl in 0..planes {
            let dx = &mut d_input[pl * h * w..(pl + 1) * h * w];
            for o in pl * oh * ow..(pl + 1) * oh * ow {
                dx[ws.argmax[o] as usize] += d_out[o];
            }
        }
    }
}

/// Leaky ReLU `y = x` for `x > 0`, `slope · x` otherwise (PyTorch default slope 0.01).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeakyRelu {
    /// Slope for negative inputs (must be > 0, so that the sign of the output is the input's).
    pub slope: f32,
}

impl Default for LeakyRelu {
    fn default() -> Self {
        LeakyRelu { slope: 0.01 }
    }
}

impl LeakyRelu {
    /// Applies the activation in place.
    pub fn forward(&self, x: &mut [f32]) {
        let s = self.slope;
        x.iter_mut().for_each(|v| *v = if *v > 0.0 { *v } else { s * *v });
    }

    /// Multiplies `delta` by the derivative, taken from the outputs `y` of [`LeakyRelu::forward`].
    pub fn backward(&self, delta: &mut [f32], y: &[f32]) {
        let s = self.slope;
        delta.iter_mut().zip(y).for_each(|(d, &y)| *d *= if y > 0.0 { 1.0 } else { s });
    }
}
