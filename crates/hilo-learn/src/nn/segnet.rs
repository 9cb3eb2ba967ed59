//! A small fully-convolutional encoder–decoder segmentation network ([`SegNet`]) and a
//! per-pixel speed head ([`SpeedHead`]), with the blocks they need and nothing of robots:
//! images, labels, masks and speeds are just arrays.
//!
//! This module owns: "same"-padded convolution ([`Pad2d`], [`SameConv2d`]), nearest-neighbour
//! [`Upsample2x`], [`Relu`], [`softmax_cross_entropy`] (per-pixel, mean over non-ignored
//! pixels), the [`SegNet`] itself, the [`SpeedHead`], their explicit backward passes,
//! checkpoint tensors, and an allocation-free AdamW over parameter blocks ([`AdamW`]).
//!
//! The SegNet has an FCHarDNet / U-Net-like shape: encoder stages of 3×3 same conv and ReLU,
//! with a 2×2 max pool between stages; then, per pooled stage, a decoder step of ×2
//! upsampling, an additive skip from the encoder stage of that resolution (through a 1×1 conv
//! where channels differ), and 3×3 same conv and ReLU. The last decoder activation, at full
//! resolution, is the **embedding**; a 1×1 conv maps it to class logits. The SpeedHead is a
//! per-pixel MLP whose output for an image is its mean over a fixed set of masked pixels.
//!
//! Layout: feature maps are row-major `[batch, channels, height, width]` (NCHW, as
//! [`super::conv`]); per-pixel labels are `[batch, height, width]`. Every buffer lives in a
//! workspace made once, so forward, backward and the optimiser step do not allocate.

use super::adam::{clip_global_norm, Adam};
use super::conv::{Conv2d, Conv2dSpec, Conv2dWorkspace, MaxPool2d, MaxPoolWorkspace};
use super::gemm::{reserve_scratch, sgemm_strided, Par};
use crate::checkpoint::{take_f32, Tensor, TensorMap};
use crate::error::Result;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

// ---------------------------------------------------------------------------------------------
// Building blocks
// ---------------------------------------------------------------------------------------------

/// Zero padding of every `h × w` plane by `pad.0` rows above and below and `pad.1` columns left
/// and right; backward crops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Pad2d {
    /// (rows on each of top and bottom, columns on each of left and right).
    pub pad: (usize, usize),
}

impl Pad2d {
    /// Padded (height, width) of an `h × w` plane.
    pub fn out_hw(&self, h: usize, w: usize) -> (usize, usize) {
        (h + 2 * self.pad.0, w + 2 * self.pad.1)
    }

    /// Writes the padded copies of `planes` planes (`batch · channels`) of `x` into `out`
    /// (`[planes, h + 2·pad.0, w + 2·pad.1]`, overwritten).
    ///
    /// # Panics
    /// If `x` or `out` is too short.
    pub fn forward(&self, x: &[f32], planes: usize, (h, w): (usize, usize), out: &mut [f32]) {
        let (ph, pw) = self.out_hw(h, w);
        assert!(x.len() >= planes * h * w, "pad: x is [{planes} planes, {h}, {w}], got {} floats", x.len());
        assert!(out.len() >= planes * ph * pw, "pad: out is [{planes} planes, {ph}, {pw}], got {} floats", out.len());
        let (top, left) = self.pad;
        for pl in 0..planes {
            let src = &x[pl * h * w..(pl + 1) * h * w];
            let dst = &mut out[pl * ph * pw..(pl + 1) * ph * pw];
            dst[..top * pw].fill(0.0);
            dst[(top + h) * pw..].fill(0.0);
            for (y, row) in src.chunks_exact(w).enumerate() {
                let d = &mut dst[(top + y) * pw..(top + y + 1) * pw];
                d[..left].fill(0.0);
                d[left..left + w].copy_from_slice(row);
                d[left + w..].fill(0.0);
            }
        }
    }

    /// Backward of [`Pad2d::forward`]: crops `d_out` back to `h × w` planes, **overwriting**
    /// `d_input` (`[planes, h, w]`).
    pub fn backward(&self, d_out: &[f32], planes: usize, (h, w): (usize, usize), d_input: &mut [f32]) {
        let (ph, pw) = self.out_hw(h, w);
        assert!(d_out.len() >= planes * ph * pw, "pad: d_out is [{planes} planes, {ph}, {pw}], got {} floats", d_out.len());
        assert!(d_input.len() >= planes * h * w, "pad: d_input is [{planes} planes, {h}, {w}], got {} floats", d_input.len());
        let (top, left) = self.pad;
        for pl in 0..planes {
            let src = &d_out[pl * ph * pw..(pl + 1) * ph * pw];
            let dst = &mut d_input[pl * h * w..(pl + 1) * h * w];
            for (y, row) in dst.chunks_exact_mut(w).enumerate() {
                row.copy_from_slice(&src[(top + y) * pw + left..][..w]);
            }
        }
    }
}

/// A stride-1 convolution with an odd square kernel `k` and "same" zero padding (`k / 2` on
/// every side), so the output has the input's size: [`Pad2d`] then a valid [`Conv2d`] (PyTorch's
/// `nn.Conv2d(in, out, k, padding=k // 2)`; parameters are the inner conv's, same layout).
#[derive(Debug, Clone, PartialEq)]
pub struct SameConv2d {
    /// The inner valid convolution (its spec has stride 1 and an odd square kernel).
    pub conv: Conv2d,
}

/// Buffers of a [`SameConv2d`] for batches of up to `capacity` inputs of one size.
#[derive(Debug, Clone)]
pub struct SameConvWorkspace {
    capacity: usize,
    hw: (usize, usize),
    /// Padded inputs, `[capacity, in, h + 2p, w + 2p]` (empty for a 1×1 kernel).
    padded: Vec<f32>,
    /// Gradient w.r.t. the padded inputs (empty for a 1×1 kernel).
    d_padded: Vec<f32>,
    conv: Conv2dWorkspace,
}

impl SameConv2d {
    /// A `k × k` same convolution initialised like PyTorch's `nn.Conv2d` (U(±1/√fan_in)).
    ///
    /// # Panics
    /// If `k` is even.
    pub fn new(in_channels: usize, out_channels: usize, k: usize, rng: &mut Rng) -> Self {
        SameConv2d::from_conv(Conv2d::new(Conv2dSpec::new(in_channels, out_channels, k), rng))
    }

    /// Wraps a valid convolution with an odd square kernel and stride 1.
    ///
    /// # Panics
    /// If the kernel is not odd and square or the stride is not 1.
    pub fn from_conv(conv: Conv2d) -> Self {
        let (kh, kw) = conv.spec.kernel;
        assert!(kh == kw && kh % 2 == 1, "same conv: kernel {kh}×{kw} must be odd and square");
        assert_eq!(conv.spec.stride, (1, 1), "same conv: stride must be 1");
        SameConv2d { conv }
    }

    fn pad(&self) -> Pad2d {
        let k = self.conv.spec.kernel.0;
        Pad2d { pad: (k / 2, k / 2) }
    }

    /// A workspace for batches of up to `capacity` inputs of `h × w`.
    pub fn workspace(&self, capacity: usize, h: usize, w: usize) -> SameConvWorkspace {
        let pad = self.pad();
        let (ph, pw) = pad.out_hw(h, w);
        let n = if pad.pad == (0, 0) { 0 } else { capacity * self.conv.spec.in_channels * ph * pw };
        SameConvWorkspace { capacity, hw: (h, w), padded: vec![0.0; n], d_padded: vec![0.0; n], conv: self.conv.workspace(capacity, ph, pw) }
    }

    /// Forward pass over `batch` inputs `x` (`[batch, in, h, w]`); returns `[batch, out, h, w]`.
    ///
    /// # Panics
    /// If `batch` exceeds the workspace capacity or `x` is too short.
    pub fn forward<'w>(&self, x: &[f32], batch: usize, ws: &'w mut SameConvWorkspace) -> &'w [f32] {
        assert!(batch <= ws.capacity, "same conv: batch {batch} exceeds capacity {}", ws.capacity);
        let pad = self.pad();
        if pad.pad == (0, 0) {
            return self.conv.forward(x, batch, &mut ws.conv);
        }
        let planes = batch * self.conv.spec.in_channels;
        pad.forward(x, planes, ws.hw, &mut ws.padded);
        self.conv.forward(&ws.padded, batch, &mut ws.conv)
    }

    /// Backward pass for the last [`SameConv2d::forward`]: given `d_out` (`[batch, out, h, w]`),
    /// **overwrites** `grad` (the inner conv's `num_params`) and, if given, `d_input` (`[batch,
    /// in, h, w]`).
    pub fn backward(&self, batch: usize, ws: &mut SameConvWorkspace, d_out: &[f32], grad: &mut [f32], d_input: Option<&mut [f32]>) {
        let pad = self.pad();
        match d_input {
            None => self.conv.backward(batch, &mut ws.conv, d_out, grad, None),
            Some(dx) if pad.pad == (0, 0) => self.conv.backward(batch, &mut ws.conv, d_out, grad, Some(dx)),
            Some(dx) => {
                self.conv.backward(batch, &mut ws.conv, d_out, grad, Some(&mut ws.d_padded));
                pad.backward(&ws.d_padded, batch * self.conv.spec.in_channels, ws.hw, dx);
            }
        }
    }
}

/// Nearest-neighbour ×2 upsampling of every plane (each input value fills a 2×2 block);
/// backward sums each 2×2 block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Upsample2x;

impl Upsample2x {
    /// Writes the upsampled `planes` planes of `x` (`[planes, h, w]`) into `out` (`[planes, 2h,
    /// 2w]`, overwritten).
    ///
    /// # Panics
    /// If `x` or `out` is too short.
    pub fn forward(&self, x: &[f32], planes: usize, (h, w): (usize, usize), out: &mut [f32]) {
        assert!(x.len() >= planes * h * w, "upsample: x is [{planes} planes, {h}, {w}], got {} floats", x.len());
        assert!(out.len() >= planes * 4 * h * w, "upsample: out is [{planes} planes, {}, {}], got {} floats", 2 * h, 2 * w, out.len());
        let w2 = 2 * w;
        for pl in 0..planes {
            let src = &x[pl * h * w..(pl + 1) * h * w];
            let dst = &mut out[pl * 4 * h * w..(pl + 1) * 4 * h * w];
            for (y, row) in src.chunks_exact(w).enumerate() {
                let (top, bottom) = dst[2 * y * w2..(2 * y + 2) * w2].split_at_mut(w2);
                for (pair, &v) in top.chunks_exact_mut(2).zip(row) {
                    pair[0] = v;
                    pair[1] = v;
                }
                bottom.copy_from_slice(top);
            }
        }
    }

    /// Backward of [`Upsample2x::forward`]: **overwrites** `d_input` (`[planes, h, w]`) with the
    /// sums of the 2×2 blocks of `d_out` (`[planes, 2h, 2w]`).
    pub fn backward(&self, d_out: &[f32], planes: usize, (h, w): (usize, usize), d_input: &mut [f32]) {
        assert!(d_out.len() >= planes * 4 * h * w, "upsample: d_out is [{planes} planes, {}, {}], got {} floats", 2 * h, 2 * w, d_out.len());
        assert!(d_input.len() >= planes * h * w, "upsample: d_input is [{planes} planes, {h}, {w}], got {} floats", d_input.len());
        let w2 = 2 * w;
        for pl in 0..planes {
            let src = &d_out[pl * 4 * h * w..(pl + 1) * 4 * h * w];
            let dst = &mut d_input[pl * h * w..(pl + 1) * h * w];
            for (y, row) in dst.chunks_exact_mut(w).enumerate() {
                let (top, bottom) = src[2 * y * w2..(2 * y + 2) * w2].split_at(w2);
                for (x, d) in row.iter_mut().enumerate() {
                    *d = top[2 * x] + top[2 * x + 1] + bottom[2 * x] + bottom[2 * x + 1];
                }
            }
        }
    }
}

/// ReLU `y = max(x, 0)` (derivative taken as 0 at 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Relu;

impl Relu {
    /// Applies the activation in place.
    pub fn forward(&self, x: &mut [f32]) {
        x.iter_mut().for_each(|v| *v = v.max(0.0));
    }

    /// Multiplies `delta` by the derivative, taken from the outputs `y` of [`Relu::forward`].
    pub fn backward(&self, delta: &mut [f32], y: &[f32]) {
        assert!(y.len() >= delta.len(), "relu: y shorter than delta");
        delta.iter_mut().zip(y).for_each(|(d, &y)| {
            if y <= 0.0 {
                *d = 0.0;
            }
        });
    }
}

/// Per-pixel softmax cross-entropy of `logits` (`[batch, classes, pixels]`) against `labels`
/// (`[batch, pixels]`), averaged over the pixels whose label is not `ignore_label`; writes the
/// gradient of that mean into `d_logits` (`[batch, classes, pixels]`, overwritten; zero at
/// ignored pixels) and returns the loss (0 with a zero gradient when every pixel is ignored).
/// Log-sum-exp with the per-pixel maximum subtracted, so large logits stay finite.
///
/// # Panics
/// If a slice is too short or a counted label is not below `classes`.
pub fn softmax_cross_entropy(logits: &[f32], labels: &[u8], batch: usize, classes: usize, pixels: usize, ignore_label: Option<u8>, d_logits: &mut [f32]) -> f32 {
    let n = batch * classes * pixels;
    assert!(classes >= 1, "softmax_cross_entropy: needs at least one class");
    assert!(logits.len() >= n, "softmax_cross_entropy: logits are [batch {batch}, classes {classes}, pixels {pixels}] = {n} floats, got {}", logits.len());
    assert!(d_logits.len() >= n, "softmax_cross_entropy: d_logits are [batch {batch}, classes {classes}, pixels {pixels}] = {n} floats, got {}", d_logits.len());
    assert!(labels.len() >= batch * pixels, "softmax_cross_entropy: labels are [batch {batch}, pixels {pixels}], got {}", labels.len());
    d_logits[..n].fill(0.0);
    let count = labels[..batch * pixels].iter().filter(|&&l| Some(l) != ignore_label).count();
    if count == 0 {
        return 0.0;
    }
    let inv = 1.0 / count as f32;
    let mut loss = 0.0f64;
    for b in 0..batch {
        let z = &logits[b * classes * pixels..(b + 1) * classes * pixels];
        let d = &mut d_logits[b * classes * pixels..(b + 1) * classes * pixels];
        for (p, &l) in labels[b * pixels..(b + 1) * pixels].iter().enumerate() {
            if Some(l) == ignore_label {
                continue;
            }
            let l = l as usize;
            assert!(l < classes, "softmax_cross_entropy: label {l} at image {b} pixel {p} is not below {classes} classes");
            let m = (0..classes).map(|c| z[c * pixels + p]).fold(f32::NEG_INFINITY, f32::max);
            let mut s = 0.0f32;
            for c in 0..classes {
                let e = (z[c * pixels + p] - m).exp();
                d[c * pixels + p] = e;
                s += e;
            }
            loss += (s.ln() + (m - z[l * pixels + p])) as f64;
            let k = inv / s;
            for c in 0..classes {
                d[c * pixels + p] *= k;
            }
            d[l * pixels + p] -= inv;
        }
    }
    (loss / count as f64) as f32
}

/// Writes the per-pixel argmax class of `logits` (`[batch, classes, pixels]`) into `out`
/// (`[batch, pixels]`); ties go to the lowest class.
///
/// # Panics
/// If a slice is too short or `classes` is 0 or above 256.
pub fn argmax_classes(logits: &[f32], batch: usize, classes: usize, pixels: usize, out: &mut [u8]) {
    assert!((1..=256).contains(&classes), "argmax_classes: {classes} classes do not fit u8 labels");
    assert!(logits.len() >= batch * classes * pixels, "argmax_classes: logits are [batch {batch}, classes {classes}, pixels {pixels}]");
    assert!(out.len() >= batch * pixels, "argmax_classes: out is [batch {batch}, pixels {pixels}]");
    for b in 0..batch {
        let z = &logits[b * classes * pixels..(b + 1) * classes * pixels];
        let o = &mut out[b * pixels..(b + 1) * pixels];
        o.fill(0);
        for c in 1..classes {
            for (p, best) in o.iter_mut().enumerate() {
                if z[c * pixels + p] > z[*best as usize * pixels + p] {
                    *best = c as u8;
                }
            }
        }
    }
}

/// One-hot encodes per-pixel classes (`[batch, pixels]`) into `out` (`[batch, classes,
/// pixels]`, overwritten), e.g. predicted classes as [`SpeedHead`] features.
///
/// # Panics
/// If a slice is too short or a label is not below `classes`.
pub fn one_hot(labels: &[u8], batch: usize, classes: usize, pixels: usize, out: &mut [f32]) {
    assert!(labels.len() >= batch * pixels, "one_hot: labels are [batch {batch}, pixels {pixels}]");
    assert!(out.len() >= batch * classes * pixels, "one_hot: out is [batch {batch}, classes {classes}, pixels {pixels}]");
    out[..batch * classes * pixels].fill(0.0);
    for b in 0..batch {
        for (p, &l) in labels[b * pixels..(b + 1) * pixels].iter().enumerate() {
            assert!((l as usize) < classes, "one_hot: label {l} at image {b} pixel {p} is not below {classes} classes");
            out[(b * classes + l as usize) * pixels + p] = 1.0;
        }
    }
}

/// Flat indices (`row · width + column`) of the pixels of the rectangle `rows × cols` of a
/// `height × width` image, row by row: a [`SpeedHead`] mask.
///
/// # Panics
/// If the rectangle is empty or leaves the image.
pub fn rect_mask(height: usize, width: usize, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> Vec<usize> {
    assert!(rows.start < rows.end && rows.end <= height, "rect_mask: rows {rows:?} outside 0..{height} or empty");
    assert!(cols.start < cols.end && cols.end <= width, "rect_mask: columns {cols:?} outside 0..{width} or empty");
    rows.flat_map(|r| cols.clone().map(move |c| r * width + c)).collect()
}

// ---------------------------------------------------------------------------------------------
// AdamW over parameter blocks
// ---------------------------------------------------------------------------------------------

/// AdamW (decoupled weight decay) over several parameter blocks, with optional global-norm
/// clipping; the step allocates nothing.
#[derive(Debug, Clone)]
pub struct AdamW {
    adams: Vec<Adam>,
    /// Learning rate.
    pub lr: f32,
    /// Decoupled weight decay (0 = plain Adam).
    pub weight_decay: f32,
    /// Global gradient-norm clip over all blocks (0 = off).
    pub max_grad_norm: f32,
}

impl AdamW {
    /// Zeroed moments for blocks of the given lengths; no clipping.
    pub fn new(block_lens: impl IntoIterator<Item = usize>, lr: f32, weight_decay: f32) -> Self {
        AdamW { adams: block_lens.into_iter().map(Adam::new).collect(), lr, weight_decay, max_grad_norm: 0.0 }
    }

    /// One step of every block of `params` against the matching block of `grads` (clipped in
    /// place first when `max_grad_norm > 0`).
    ///
    /// # Panics
    /// If the number of blocks or a block's length differs from the optimiser's.
    pub fn step<'a, G: AsRef<[f32]> + AsMut<[f32]>>(&mut self, params: impl Iterator<Item = &'a mut [f32]>, grads: &mut [G]) {
        assert_eq!(grads.len(), self.adams.len(), "AdamW: {} gradient blocks for {} parameter blocks", grads.len(), self.adams.len());
        if self.max_grad_norm > 0.0 {
            clip_global_norm(grads, self.max_grad_norm);
        }
        let (lr, wd) = (self.lr, self.weight_decay);
        let mut stepped = 0;
        for ((p, g), adam) in params.zip(grads.iter()).zip(&mut self.adams) {
            if wd > 0.0 {
                p.iter_mut().for_each(|x| *x *= 1.0 - lr * wd);
            }
            adam.step(p, g.as_ref(), lr);
            stepped += 1;
        }
        assert_eq!(stepped, self.adams.len(), "AdamW: {stepped} parameter blocks for {} moments", self.adams.len());
    }
}

// ---------------------------------------------------------------------------------------------
// SegNet
// ---------------------------------------------------------------------------------------------

/// Shape of a [`SegNet`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SegNetSpec {
    /// Image rows (divisible by 2^(stages − 1)).
    pub height: usize,
    /// Image columns (divisible by 2^(stages − 1)).
    pub width: usize,
    /// Image channels (3 for RGB).
    pub in_channels: usize,
    /// Channels of each encoder stage (at least two stages; a 2×2 max pool follows every stage
    /// but the last).
    pub encoder: Vec<usize>,
    /// Channels of the embedding (the last decoder activation, full resolution).
    pub embedding: usize,
    /// Number of classes (at most 256: labels are `u8`).
    pub classes: usize,
}

impl SegNetSpec {
    /// The default small net for RGB `height × width` images: encoder [8, 16, 16], embedding 16.
    pub fn small(height: usize, width: usize, classes: usize) -> Self {
        SegNetSpec { height, width, in_channels: 3, encoder: vec![8, 16, 16], embedding: 16, classes }
    }

    /// Number of encoder stages.
    pub fn stages(&self) -> usize {
        self.encoder.len()
    }

    /// Pixels per image (`height · width`).
    pub fn pixels(&self) -> usize {
        self.height * self.width
    }

    /// (height, width) of encoder stage `s` (the input's, halved `s` times).
    pub fn stage_hw(&self, s: usize) -> (usize, usize) {
        (self.height >> s, self.width >> s)
    }

    /// Checks the spec.
    ///
    /// # Panics
    /// With a message naming what is wrong: fewer than two stages, a zero width, more than 256
    /// classes, or an image size not divisible by 2^(stages − 1).
    pub fn validate(&self) {
        let s = self.stages();
        assert!(s >= 2, "segnet: the encoder needs at least two stages (one pooled), got {:?}", self.encoder);
        assert!(self.in_channels > 0 && self.embedding > 0 && self.encoder.iter().all(|&c| c > 0), "segnet: channel counts must be positive: {self:?}");
        assert!((1..=256).contains(&self.classes), "segnet: {} classes (1 to 256: labels are u8)", self.classes);
        let f = 1usize << (s - 1);
        assert!(
            self.height > 0 && self.width > 0 && self.height.is_multiple_of(f) && self.width.is_multiple_of(f),
            "segnet: image {}×{} is not divisible by 2^{} = {f} (an encoder of {s} stages pools {} times)",
            self.height,
            self.width,
            s - 1,
            s - 1
        );
    }

    /// Channels entering decoder step `j` (0 = deepest) and leaving it.
    fn decoder_channels(&self, j: usize) -> (usize, usize) {
        let s = self.stages();
        let cin = if j == 0 { self.encoder[s - 1] } else { self.decoder_channels(j - 1).1 };
        let stage = s - 2 - j;
        (cin, if stage == 0 { self.embedding } else { self.encoder[stage] })
    }
}

/// The segmentation network: encoder stages, decoder steps with additive skips, 1×1 class head.
#[derive(Debug, Clone, PartialEq)]
pub struct SegNet {
    /// Shape.
    pub spec: SegNetSpec,
    /// Encoder stage convs (3×3 same), shallowest first.
    pub encoder: Vec<SameConv2d>,
    /// Decoder convs (3×3 same), deepest first: step `j` works at the resolution of encoder
    /// stage `stages − 2 − j`.
    pub decoder: Vec<SameConv2d>,
    /// Per decoder step, the 1×1 conv matching the skip's channels to the upsampled map's
    /// (`None` where they are equal).
    pub skips: Vec<Option<Conv2d>>,
    /// 1×1 conv embedding → class logits.
    pub head: Conv2d,
}

/// Gradients of every [`SegNet`] parameter block (order of [`SegNet::blocks`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SegNetGrad {
    /// One gradient per parameter block.
    pub blocks: Vec<Vec<f32>>,
}

impl SegNetGrad {
    /// Euclidean norm over all blocks.
    pub fn norm(&self) -> f32 {
        self.blocks.iter().flatten().map(|&x| (x as f64) * (x as f64)).sum::<f64>().sqrt() as f32
    }
}

/// Every buffer of a [`SegNet`] forward and backward for batches of up to `capacity` images.
#[derive(Debug, Clone)]
pub struct SegNetWorkspace {
    spec: SegNetSpec,
    capacity: usize,
    enc: Vec<SameConvWorkspace>,
    /// ReLU outputs of the encoder stages (before the pool), `[capacity, c, h, w]`.
    enc_act: Vec<Vec<f32>>,
    d_enc_act: Vec<Vec<f32>>,
    pool: Vec<MaxPoolWorkspace>,
    /// Gradient w.r.t. each pool's output (= the next stage's input).
    d_pool_out: Vec<Vec<f32>>,
    dec: Vec<SameConvWorkspace>,
    proj: Vec<Option<Conv2dWorkspace>>,
    /// Decoder conv inputs: upsampled map + skip.
    up: Vec<Vec<f32>>,
    d_up: Vec<Vec<f32>>,
    /// ReLU outputs of the decoder convs; the last is the embedding.
    dec_act: Vec<Vec<f32>>,
    d_dec_act: Vec<Vec<f32>>,
    head: Conv2dWorkspace,
    logits: Vec<f32>,
    scratch: Vec<f32>,
}

impl SegNetWorkspace {
    /// Largest batch.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The embedding of the last forward, `[batch, embedding, height, width]`.
    pub fn embedding(&self, batch: usize) -> &[f32] {
        let n = batch * self.spec.embedding * self.spec.pixels();
        &self.dec_act[self.dec_act.len() - 1][..n]
    }

    /// The class logits of the last forward, `[batch, classes, height, width]`.
    pub fn logits(&self, batch: usize) -> &[f32] {
        &self.logits[..batch * self.spec.classes * self.spec.pixels()]
    }
}

const POOL: MaxPool2d = MaxPool2d { kernel: (2, 2), stride: (2, 2) };
const RELU: Relu = Relu;
const UP: Upsample2x = Upsample2x;

/// He-uniform weights (U(±√(6/fan_in)), for a conv followed by a ReLU) and zero biases.
fn he_conv(in_channels: usize, out_channels: usize, k: usize, rng: &mut Rng) -> SameConv2d {
    let spec = Conv2dSpec::new(in_channels, out_channels, k);
    let bound = (6.0 / spec.patch() as f64).sqrt();
    let nw = out_channels * spec.patch();
    let params = (0..spec.num_params()).map(|i| if i < nw { rng.uniform_range(-bound, bound) as f32 } else { 0.0 }).collect();
    SameConv2d::from_conv(Conv2d { spec, params })
}

impl SegNet {
    /// A network for `spec`: He-uniform 3×3 convs (zero biases), PyTorch-initialised 1×1
    /// skip projections and head.
    ///
    /// # Panics
    /// If the spec is invalid ([`SegNetSpec::validate`]).
    pub fn new(spec: SegNetSpec, rng: &mut Rng) -> Self {
        spec.validate();
        let s = spec.stages();
        let mut c = spec.in_channels;
        let encoder = spec
            .encoder
            .iter()
            .map(|&oc| {
                let l = he_conv(c, oc, 3, rng);
                c = oc;
                l
            })
            .collect();
        let (mut decoder, mut skips) = (Vec::new(), Vec::new());
        for j in 0..s - 1 {
            let (cin, cout) = spec.decoder_channels(j);
            let skip_c = spec.encoder[s - 2 - j];
            skips.push((skip_c != cin).then(|| Conv2d::new(Conv2dSpec::new(skip_c, cin, 1), rng)));
            decoder.push(he_conv(cin, cout, 3, rng));
        }
        let head = Conv2d::new(Conv2dSpec::new(spec.embedding, spec.classes, 1), rng);
        SegNet { spec, encoder, decoder, skips, head }
    }

    /// Every parameter block: encoder convs, decoder convs, the present skip projections (in
    /// decoder order), the head.
    pub fn blocks(&self) -> Vec<&[f32]> {
        let mut v: Vec<&[f32]> = self.encoder.iter().chain(&self.decoder).map(|c| c.conv.params.as_slice()).collect();
        v.extend(self.skips.iter().flatten().map(|c| c.params.as_slice()));
        v.push(&self.head.params);
        v
    }

    /// Names of the blocks of [`SegNet::blocks`] (`enc{s}`, `dec{j}`, `skip{j}`, `head`).
    pub fn block_names(&self) -> Vec<String> {
        let mut v: Vec<String> = (0..self.encoder.len()).map(|s| format!("enc{s}")).collect();
        v.extend((0..self.decoder.len()).map(|j| format!("dec{j}")));
        v.extend(self.skips.iter().enumerate().filter(|(_, p)| p.is_some()).map(|(j, _)| format!("skip{j}")));
        v.push("head".into());
        v
    }

    /// The blocks of [`SegNet::blocks`], mutably, without allocating.
    pub fn blocks_mut(&mut self) -> impl Iterator<Item = &mut [f32]> {
        let convs = self.encoder.iter_mut().chain(self.decoder.iter_mut()).map(|c| c.conv.params.as_mut_slice());
        let skips = self.skips.iter_mut().flatten().map(|c| c.params.as_mut_slice());
        convs.chain(skips).chain(std::iter::once(self.head.params.as_mut_slice()))
    }

    /// Overwrites parameter block `k` (order of [`SegNet::blocks`]).
    ///
    /// # Panics
    /// If `k` or the length is wrong.
    pub fn set_block(&mut self, k: usize, values: &[f32]) {
        let b = self.blocks_mut().nth(k).unwrap_or_else(|| panic!("segnet: no parameter block {k}"));
        assert_eq!(b.len(), values.len(), "segnet: block {k} has {} parameters", b.len());
        b.copy_from_slice(values);
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.blocks().iter().map(|b| b.len()).sum()
    }

    /// The parameters as checkpoint tensors `{prefix}{name}` (names of [`SegNet::block_names`]).
    pub fn to_tensors(&self, prefix: &str) -> TensorMap {
        self.block_names().into_iter().zip(self.blocks()).map(|(n, b)| (format!("{prefix}{n}"), Tensor::f32(vec![b.len()], b.to_vec()))).collect()
    }

    /// Loads the parameters written by [`SegNet::to_tensors`] (same spec); an error names a
    /// missing, mis-sized or non-finite tensor, and nothing is changed then.
    pub fn load_tensors(&mut self, tensors: &TensorMap, prefix: &str) -> Result<()> {
        let lens: Vec<usize> = self.blocks().iter().map(|b| b.len()).collect();
        let values = self.block_names().iter().zip(lens).map(|(n, len)| take_f32(tensors, &format!("{prefix}{n}"), len)).collect::<Result<Vec<_>>>()?;
        for (k, v) in values.iter().enumerate() {
            self.set_block(k, v);
        }
        Ok(())
    }

    /// Zero gradients shaped like the parameter blocks.
    pub fn grad(&self) -> SegNetGrad {
        SegNetGrad { blocks: self.blocks().iter().map(|b| vec![0.0; b.len()]).collect() }
    }

    /// A fresh AdamW optimiser for this network (no clipping; set `max_grad_norm` for it).
    pub fn optimizer(&self, lr: f32, weight_decay: f32) -> AdamW {
        AdamW::new(self.blocks().iter().map(|b| b.len()), lr, weight_decay)
    }

    /// One optimiser step on `grad` (clipped in place if the optimiser clips).
    pub fn apply(&mut self, opt: &mut AdamW, grad: &mut SegNetGrad) {
        opt.step(self.blocks_mut(), &mut grad.blocks);
    }

    /// Index of decoder step `j`'s skip projection in [`SegNet::blocks`].
    fn skip_block(&self, j: usize) -> usize {
        self.encoder.len() + self.decoder.len() + self.skips[..j].iter().filter(|p| p.is_some()).count()
    }

    /// A workspace for batches of up to `capacity` images.
    pub fn workspace(&self, capacity: usize) -> SegNetWorkspace {
        let spec = &self.spec;
        let s_n = spec.stages();
        let (mut enc, mut enc_act, mut d_enc_act, mut pool, mut d_pool_out) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut scratch = 0;
        for s in 0..s_n {
            let (h, w) = spec.stage_hw(s);
            let c = spec.encoder[s];
            enc.push(self.encoder[s].workspace(capacity, h, w));
            enc_act.push(vec![0.0; capacity * c * h * w]);
            d_enc_act.push(vec![0.0; capacity * c * h * w]);
            if s + 1 < s_n {
                pool.push(POOL.workspace(capacity, c, h, w));
                d_pool_out.push(vec![0.0; capacity * c * (h / 2) * (w / 2)]);
                scratch = scratch.max(capacity * c * h * w);
            }
        }
        let (mut dec, mut proj, mut up, mut d_up, mut dec_act, mut d_dec_act) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for j in 0..s_n - 1 {
            let (h, w) = spec.stage_hw(s_n - 2 - j);
            let (cin, cout) = spec.decoder_channels(j);
            dec.push(self.decoder[j].workspace(capacity, h, w));
            proj.push(self.skips[j].as_ref().map(|p| p.workspace(capacity, h, w)));
            up.push(vec![0.0; capacity * cin * h * w]);
            d_up.push(vec![0.0; capacity * cin * h * w]);
            dec_act.push(vec![0.0; capacity * cout * h * w]);
            d_dec_act.push(vec![0.0; capacity * cout * h * w]);
        }
        SegNetWorkspace {
            spec: spec.clone(),
            capacity,
            enc,
            enc_act,
            d_enc_act,
            pool,
            d_pool_out,
            dec,
            proj,
            up,
            d_up,
            dec_act,
            d_dec_act,
            head: self.head.workspace(capacity, spec.height, spec.width),
            logits: vec![0.0; capacity * spec.classes * spec.pixels()],
            scratch: vec![0.0; scratch],
        }
    }

    fn check_ws(&self, batch: usize, ws: &SegNetWorkspace) {
        assert!(ws.spec == self.spec, "segnet: workspace made for {:?}, network is {:?}", ws.spec, self.spec);
        assert!(batch <= ws.capacity, "segnet: batch {batch} exceeds the workspace capacity {}", ws.capacity);
    }

    /// Forward pass over `batch` images (`[batch, in_channels, height, width]`); the embedding
    /// and logits are then [`SegNetWorkspace::embedding`] and [`SegNetWorkspace::logits`].
    ///
    /// # Panics
    /// If `batch` exceeds the capacity, `images` is too short, or `ws` is another spec's.
    pub fn forward(&self, images: &[f32], batch: usize, ws: &mut SegNetWorkspace) {
        self.check_ws(batch, ws);
        let spec = &self.spec;
        let need = batch * spec.in_channels * spec.pixels();
        assert!(images.len() >= need, "segnet: images are [batch {batch}, {}, {}, {}] = {need} floats, got {}", spec.in_channels, spec.height, spec.width, images.len());
        let s_n = spec.stages();
        let SegNetWorkspace { enc, enc_act, pool, dec, proj, up, dec_act, head, logits, .. } = ws;
        for s in 0..s_n {
            let y = if s == 0 {
                self.encoder[0].forward(&images[..need], batch, &mut enc[0])
            } else {
                let pooled = POOL.forward(&enc_act[s - 1], batch, &mut pool[s - 1]);
                self.encoder[s].forward(pooled, batch, &mut enc[s])
            };
            let a = &mut enc_act[s][..y.len()];
            a.copy_from_slice(y);
            RELU.forward(a);
        }
        for j in 0..s_n - 1 {
            let s = s_n - 2 - j;
            let (h, w) = spec.stage_hw(s);
            let (cin, _) = spec.decoder_channels(j);
            let nu = batch * cin * h * w;
            let prev: &[f32] = if j == 0 { &enc_act[s_n - 1] } else { &dec_act[j - 1] };
            UP.forward(prev, batch * cin, (h / 2, w / 2), &mut up[j][..nu]);
            let skip: &[f32] = match (&self.skips[j], &mut proj[j]) {
                (Some(p), Some(pw)) => p.forward(&enc_act[s], batch, pw),
                _ => &enc_act[s][..nu],
            };
            up[j][..nu].iter_mut().zip(skip).for_each(|(u, &k)| *u += k);
            let y = self.decoder[j].forward(&up[j][..nu], batch, &mut dec[j]);
            let a = &mut dec_act[j][..y.len()];
            a.copy_from_slice(y);
            RELU.forward(a);
        }
        let z = self.head.forward(&dec_act[s_n - 2], batch, head);
        logits[..z.len()].copy_from_slice(z);
    }

    /// Backward pass for the last [`SegNet::forward`] (same batch): from the gradient of a loss
    /// w.r.t. the logits and/or directly w.r.t. the embedding (both `[batch, ·, height,
    /// width]`; with both, their effects add), **overwrites** `grad` with the gradient w.r.t.
    /// every parameter.
    ///
    /// # Panics
    /// If both gradients are `None`, a slice is too short, or `grad` is shaped for another net.
    pub fn backward(&self, batch: usize, ws: &mut SegNetWorkspace, d_logits: Option<&[f32]>, d_embedding: Option<&[f32]>, grad: &mut SegNetGrad) {
        self.check_ws(batch, ws);
        assert!(d_logits.is_some() || d_embedding.is_some(), "segnet: backward needs d_logits and/or d_embedding");
        let nblocks = self.num_blocks();
        assert_eq!(grad.blocks.len(), nblocks, "segnet: grad has {} blocks, the network {nblocks}", grad.blocks.len());
        let spec = &self.spec;
        let s_n = spec.stages();
        let SegNetWorkspace { enc, enc_act, d_enc_act, pool, d_pool_out, dec, proj, d_up, dec_act, d_dec_act, head, scratch, .. } = ws;
        // embedding gradient: through the head, plus the direct one
        let ne = batch * spec.embedding * spec.pixels();
        let de = &mut d_dec_act[s_n - 2][..ne];
        match d_logits {
            Some(dl) => {
                let nl = batch * spec.classes * spec.pixels();
                assert!(dl.len() >= nl, "segnet: d_logits are [batch {batch}, {}, {}, {}] = {nl} floats, got {}", spec.classes, spec.height, spec.width, dl.len());
                self.head.backward(batch, head, &dl[..nl], &mut grad.blocks[nblocks - 1], Some(de));
            }
            None => {
                grad.blocks[nblocks - 1].fill(0.0);
                de.fill(0.0);
            }
        }
        if let Some(dm) = d_embedding {
            assert!(dm.len() >= ne, "segnet: d_embedding is [batch {batch}, {}, {}, {}] = {ne} floats, got {}", spec.embedding, spec.height, spec.width, dm.len());
            de.iter_mut().zip(dm).for_each(|(d, &g)| *d += g);
        }
        // decoder, last step first; skips write the first contribution to the encoder gradients
        for j in (0..s_n - 1).rev() {
            let s = s_n - 2 - j;
            let (h, w) = spec.stage_hw(s);
            let (cin, cout) = spec.decoder_channels(j);
            let (na, nu, ns) = (batch * cout * h * w, batch * cin * h * w, batch * spec.encoder[s] * h * w);
            RELU.backward(&mut d_dec_act[j][..na], &dec_act[j][..na]);
            self.decoder[j].backward(batch, &mut dec[j], &d_dec_act[j][..na], &mut grad.blocks[s_n + j], Some(&mut d_up[j][..nu]));
            match (&self.skips[j], &mut proj[j]) {
                (Some(p), Some(pw)) => p.backward(batch, pw, &d_up[j][..nu], &mut grad.blocks[self.skip_block(j)], Some(&mut d_enc_act[s][..ns])),
                _ => d_enc_act[s][..ns].copy_from_slice(&d_up[j][..nu]),
            }
            let np = batch * cin * (h / 2) * (w / 2);
            let target = if j == 0 { &mut d_enc_act[s_n - 1][..np] } else { &mut d_dec_act[j - 1][..np] };
            UP.backward(&d_up[j][..nu], batch * cin, (h / 2, w / 2), target);
        }
        // encoder, deepest stage first; the pools add the path through the next stage
        for s in (0..s_n).rev() {
            let (h, w) = spec.stage_hw(s);
            let n = batch * spec.encoder[s] * h * w;
            if s + 1 < s_n {
                POOL.backward(batch, &pool[s], &d_pool_out[s], &mut scratch[..n]);
                d_enc_act[s][..n].iter_mut().zip(&scratch[..n]).for_each(|(d, &g)| *d += g);
            }
            RELU.backward(&mut d_enc_act[s][..n], &enc_act[s][..n]);
            let d_in = if s > 0 { Some(&mut d_pool_out[s - 1][..batch * spec.encoder[s - 1] * h * w]) } else { None };
            self.encoder[s].backward(batch, &mut enc[s], &d_enc_act[s][..n], &mut grad.blocks[s], d_in);
        }
    }

    /// Number of parameter blocks (without allocating).
    fn num_blocks(&self) -> usize {
        self.encoder.len() + self.decoder.len() + self.skips.iter().flatten().count() + 1
    }

    /// Writes the per-pixel argmax classes of the last forward into `out` (`[batch, height,
    /// width]`).
    pub fn predict_classes(&self, ws: &SegNetWorkspace, batch: usize, out: &mut [u8]) {
        self.check_ws(batch, ws);
        argmax_classes(ws.logits(batch), batch, self.spec.classes, self.spec.pixels(), out);
    }
}

// ---------------------------------------------------------------------------------------------
// Speed head
// ---------------------------------------------------------------------------------------------

/// A per-pixel MLP (`in_channels` → `hidden` ReLU → 1) whose output for an image is the mean of
/// its per-pixel outputs over a fixed set of masked pixels (e.g. the ground in front of the
/// robot). Features are full maps `[batch, in_channels, pixels]` (a [`SegNet`] embedding, or a
/// [`one_hot`] of predicted classes); the mask (flat pixel indices) is the workspace's.
/// Parameters, PyTorch `nn.Linear` layout: `W1 [hidden, in]`, `b1 [hidden]`, `w2 [1, hidden]`,
/// `b2 [1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedHead {
    /// Feature channels per pixel.
    pub in_channels: usize,
    /// Hidden width.
    pub hidden: usize,
    /// Flat parameters (layout above).
    pub params: Vec<f32>,
}

/// Buffers of a [`SpeedHead`] for up to `capacity` images of `pixels` pixels and one mask.
#[derive(Debug, Clone)]
pub struct SpeedHeadWorkspace {
    capacity: usize,
    pixels: usize,
    mask: Vec<usize>,
    /// Masked features, `[capacity, in, m]`.
    gathered: Vec<f32>,
    /// Hidden ReLU outputs, `[capacity, hidden, m]`.
    hidden: Vec<f32>,
    /// Per-image hidden means over the mask, `[capacity, hidden]`.
    pooled: Vec<f32>,
    out: Vec<f32>,
    d_hidden: Vec<f32>,
    d_gathered: Vec<f32>,
    /// Hidden layer over a whole image, `[hidden, pixels]` (for [`SpeedHead::speed_map`]).
    map_hidden: Vec<f32>,
}

impl SpeedHeadWorkspace {
    /// The mask's flat pixel indices.
    pub fn mask(&self) -> &[usize] {
        &self.mask
    }

    /// Largest batch.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
}

impl SpeedHead {
    /// A head initialised like PyTorch's `nn.Linear` layers (U(±1/√fan_in)).
    pub fn new(in_channels: usize, hidden: usize, rng: &mut Rng) -> Self {
        assert!(in_channels > 0 && hidden > 0, "speed head: widths must be positive ({in_channels}, {hidden})");
        let (b1, b2) = (1.0 / (in_channels as f64).sqrt(), 1.0 / (hidden as f64).sqrt());
        let mut params = Vec::with_capacity(hidden * in_channels + 2 * hidden + 1);
        params.extend((0..hidden * (in_channels + 1)).map(|_| rng.uniform_range(-b1, b1) as f32));
        params.extend((0..hidden + 1).map(|_| rng.uniform_range(-b2, b2) as f32));
        SpeedHead { in_channels, hidden, params }
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.hidden * self.in_channels + 2 * self.hidden + 1
    }

    fn split(&self) -> (&[f32], &[f32], &[f32], f32) {
        let (h, d) = (self.hidden, self.in_channels);
        let (w1, rest) = self.params.split_at(h * d);
        let (b1, rest) = rest.split_at(h);
        (w1, b1, &rest[..h], rest[h])
    }

    /// A workspace for up to `capacity` images of `pixels` pixels, averaging over `mask`
    /// (flat pixel indices; repeats count twice).
    ///
    /// # Panics
    /// If the mask is empty or an index is not below `pixels`.
    pub fn workspace(&self, capacity: usize, pixels: usize, mask: &[usize]) -> SpeedHeadWorkspace {
        assert!(!mask.is_empty(), "speed head: empty mask");
        if let Some(&bad) = mask.iter().find(|&&p| p >= pixels) {
            panic!("speed head: mask index {bad} is not below {pixels} pixels");
        }
        reserve_scratch();
        let (m, h, d) = (mask.len(), self.hidden, self.in_channels);
        SpeedHeadWorkspace {
            capacity,
            pixels,
            mask: mask.to_vec(),
            gathered: vec![0.0; capacity * d * m],
            hidden: vec![0.0; capacity * h * m],
            pooled: vec![0.0; capacity * h],
            out: vec![0.0; capacity],
            d_hidden: vec![0.0; h * m],
            d_gathered: vec![0.0; d * m],
            map_hidden: vec![0.0; h * pixels],
        }
    }

    /// Per-image masked mean of the per-pixel outputs for `batch` feature maps (`[batch,
    /// in_channels, pixels]`); returns `[batch]`.
    ///
    /// # Panics
    /// If `batch` exceeds the capacity or `features` is too short.
    pub fn forward<'w>(&self, features: &[f32], batch: usize, ws: &'w mut SpeedHeadWorkspace) -> &'w [f32] {
        assert!(batch <= ws.capacity, "speed head: batch {batch} exceeds capacity {}", ws.capacity);
        let (m, h, d, px) = (ws.mask.len(), self.hidden, self.in_channels, ws.pixels);
        assert!(features.len() >= batch * d * px, "speed head: features are [batch {batch}, {d}, {px}], got {} floats", features.len());
        let (w1, b1, w2, b2) = self.split();
        for b in 0..batch {
            let g = &mut ws.gathered[b * d * m..(b + 1) * d * m];
            for c in 0..d {
                let plane = &features[(b * d + c) * px..(b * d + c + 1) * px];
                for (dst, &p) in g[c * m..(c + 1) * m].iter_mut().zip(&ws.mask) {
                    *dst = plane[p];
                }
            }
            let hid = &mut ws.hidden[b * h * m..(b + 1) * h * m];
            sgemm_strided(Par::Seq, h, d, m, 1.0, w1, d, 1, g, m, 1, 0.0, hid);
            let pooled = &mut ws.pooled[b * h..(b + 1) * h];
            for ((row, &bias), pm) in hid.chunks_exact_mut(m).zip(b1).zip(pooled.iter_mut()) {
                let mut sum = 0.0f32;
                for v in row.iter_mut() {
                    *v = (*v + bias).max(0.0);
                    sum += *v;
                }
                *pm = sum / m as f32;
            }
            ws.out[b] = b2 + w2.iter().zip(pooled.iter()).map(|(a, p)| a * p).sum::<f32>();
        }
        &ws.out[..batch]
    }

    /// Backward pass for the last [`SpeedHead::forward`]: given `d_out` (`[batch]`),
    /// **overwrites** `grad` (`num_params`) and, if given, `d_features` (`[batch, in_channels,
    /// pixels]`, zero outside the mask).
    pub fn backward(&self, batch: usize, ws: &mut SpeedHeadWorkspace, d_out: &[f32], grad: &mut [f32], d_features: Option<&mut [f32]>) {
        let (m, h, d, px) = (ws.mask.len(), self.hidden, self.in_channels, ws.pixels);
        assert_eq!(grad.len(), self.num_params(), "speed head: grad has one entry per parameter");
        assert!(d_out.len() >= batch, "speed head: d_out is [batch {batch}]");
        let mut d_features = d_features;
        if let Some(df) = d_features.as_deref_mut() {
            assert!(df.len() >= batch * d * px, "speed head: d_features are [batch {batch}, {d}, {px}], got {} floats", df.len());
            df[..batch * d * px].fill(0.0);
        }
        grad.fill(0.0);
        let (w1, _, w2, _) = self.split();
        let (gw1, rest) = grad.split_at_mut(h * d);
        let (gb1, rest) = rest.split_at_mut(h);
        let (gw2, gb2) = rest.split_at_mut(h);
        for b in 0..batch {
            let go = d_out[b];
            gb2[0] += go;
            let per = go / m as f32;
            let hid = &ws.hidden[b * h * m..(b + 1) * h * m];
            for k in 0..h {
                gw2[k] += go * ws.pooled[b * h + k];
                let mut sum = 0.0f32;
                for (dh, &y) in ws.d_hidden[k * m..(k + 1) * m].iter_mut().zip(&hid[k * m..(k + 1) * m]) {
                    *dh = if y > 0.0 { w2[k] * per } else { 0.0 };
                    sum += *dh;
                }
                gb1[k] += sum;
            }
            let g = &ws.gathered[b * d * m..(b + 1) * d * m];
            // dW1 += dH · Gᵀ
            sgemm_strided(Par::Seq, h, m, d, 1.0, &ws.d_hidden, m, 1, g, 1, m, 1.0, gw1);
            if let Some(df) = d_features.as_deref_mut() {
                // dG = W1ᵀ · dH, scattered back onto the mask's pixels
                sgemm_strided(Par::Seq, d, h, m, 1.0, w1, 1, d, &ws.d_hidden, m, 1, 0.0, &mut ws.d_gathered);
                for c in 0..d {
                    let plane = &mut df[(b * d + c) * px..(b * d + c + 1) * px];
                    for (&gv, &p) in ws.d_gathered[c * m..(c + 1) * m].iter().zip(&ws.mask) {
                        plane[p] += gv;
                    }
                }
            }
        }
    }

    /// The per-pixel output over a whole image (`features`: `[in_channels, pixels]`, one image)
    /// into `out` (`[pixels]`), for plots; leaves the training buffers alone.
    ///
    /// # Panics
    /// If a slice is too short.
    pub fn speed_map(&self, features: &[f32], ws: &mut SpeedHeadWorkspace, out: &mut [f32]) {
        let (h, d, px) = (self.hidden, self.in_channels, ws.pixels);
        assert!(features.len() >= d * px, "speed head: speed_map features are [{d}, {px}], got {} floats", features.len());
        assert!(out.len() >= px, "speed head: speed_map out is [{px}], got {}", out.len());
        let (w1, b1, w2, b2) = self.split();
        let mh = &mut ws.map_hidden;
        sgemm_strided(Par::Seq, h, d, px, 1.0, w1, d, 1, features, px, 1, 0.0, mh);
        for (row, &bias) in mh.chunks_exact_mut(px).zip(b1) {
            row.iter_mut().for_each(|v| *v = (*v + bias).max(0.0));
        }
        sgemm_strided(Par::Seq, 1, h, px, 1.0, w2, h, 1, mh, px, 1, 0.0, out);
        out[..px].iter_mut().for_each(|v| *v += b2);
    }

    /// A fresh AdamW optimiser for this head (one block; no clipping).
    pub fn optimizer(&self, lr: f32, weight_decay: f32) -> AdamW {
        AdamW::new([self.params.len()], lr, weight_decay)
    }

    /// One optimiser step on `grad` (`num_params`; clipped in place if the optimiser clips).
    pub fn apply(&mut self, opt: &mut AdamW, grad: &mut [f32]) {
        opt.step(std::iter::once(self.params.as_mut_slice()), &mut [grad]);
    }

    /// The parameters as the checkpoint tensor `{prefix}params`.
    pub fn to_tensors(&self, prefix: &str) -> TensorMap {
        TensorMap::from([(format!("{prefix}params"), Tensor::f32(vec![self.params.len()], self.params.clone()))])
    }

    /// Loads the parameters written by [`SpeedHead::to_tensors`] (same widths).
    pub fn load_tensors(&mut self, tensors: &TensorMap, prefix: &str) -> Result<()> {
        self.params = take_f32(tensors, &format!("{prefix}params"), self.num_params())?;
        Ok(())
    }
}

/// Mean squared error of `pred` against `target` (same length); writes its gradient into
/// `d_pred` (overwritten) and returns the loss.
///
/// # Panics
/// If the lengths differ or are zero.
pub fn mse_loss(pred: &[f32], target: &[f32], d_pred: &mut [f32]) -> f32 {
    let n = pred.len();
    assert!(n > 0 && target.len() == n && d_pred.len() >= n, "mse_loss: pred {n}, target {}, d_pred {} (same, non-zero)", target.len(), d_pred.len());
    let mut loss = 0.0f64;
    for ((d, &p), &t) in d_pred.iter_mut().zip(pred).zip(target) {
        let e = p - t;
        loss += (e as f64) * (e as f64);
        *d = 2.0 * e / n as f32;
    }
    (loss / n as f64) as f32
}
