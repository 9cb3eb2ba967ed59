//! The speed policy's perception (thesis §7.2.2): a segmentation network pre-trained on
//! rendered, labelled camera images (RUGD's role), its last hidden layer as the per-pixel
//! semantic embedding, and a per-pixel speed head (1 × 20 ReLU, SL) whose mean over the ground
//! region ahead (0.5–1.5 m ahead, 0.3 m wide) is the speed; fine-tuned on demonstrations. Also
//! the two baselines of Table 7.3: the head on one-hot predicted classes, and the whole network
//! trained from scratch on the demonstrations.

use crate::error::TaskError;
use hilo_learn::checkpoint::{load_checkpoint, save_checkpoint, TensorMap};
use hilo_learn::nn::segnet::{argmax_classes, mse_loss, one_hot, softmax_cross_entropy, SegNet, SegNetSpec, SegNetWorkspace, SpeedHead, SpeedHeadWorkspace};
use hilo_learn::rng::Rng;
use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_sim::{ColourJitter, RgbCamera, RgbCameraConfig, Terrain, TerrainClass, Trail, TrailSegment, NUM_CLASSES};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Classes the segmentation network predicts: the terrain classes and sky.
pub const SEG_CLASSES: usize = NUM_CLASSES + 1;

/// What the speed head reads at each pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Features {
    /// The pre-trained network's last hidden layer (the thesis's method).
    Hidden,
    /// A one-hot of the pre-trained network's predicted class.
    Labels,
    /// The hidden layer of a network trained from scratch on the demonstrations.
    Scratch,
}

/// Perception settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionConfig {
    /// The camera.
    pub camera: RgbCameraConfig,
    /// Ground region of the speed: from this far ahead of the base (m) …
    pub region_near: f64,
    /// … to this far (m) …
    pub region_far: f64,
    /// … and this far to each side (m).
    pub region_half_width: f64,
    /// Base height at which the region's pixels are found (m, flat ground, level base).
    pub nominal_height: f64,
    /// Rendered pre-training images.
    pub pretrain_images: usize,
    /// Pre-training epochs (thesis: 100 on RUGD).
    pub pretrain_epochs: usize,
    /// Pre-training batch (thesis: 10).
    pub pretrain_batch: usize,
    /// Learning rate of pre-training and fine-tuning (thesis: 0.001).
    pub lr: f32,
    /// Fine-tuning epochs of the speed head (thesis: 60).
    pub finetune_epochs: usize,
    /// Fine-tuning batch (thesis: 32).
    pub finetune_batch: usize,
    /// Hidden units of the speed head (SL: 20; default 4: on the 16-channel embedding 20 units
    /// fit the demonstrations below the labels' floor and lose it on the validation trail).
    pub head_hidden: usize,
    /// AdamW weight decay of the speed head's fine-tuning (decoupled, per step × lr).
    pub head_weight_decay: f32,
    /// Standardise each embedding channel (the demonstrations' mean and standard deviation
    /// over the region) before the head, as the reference's PCA of the embedding centres it.
    pub standardise_embedding: bool,
    /// Epochs of the from-scratch baseline over the demonstrations.
    pub scratch_epochs: usize,
    /// Pre-train on RUGD's coarser label set ([`pretrain_label`]: one `grass` for shallow and
    /// deep grass, `gravel` for pebbles), as the thesis did: the dataset's classes are not the
    /// distinctions that decide the speed. False: one label per terrain class.
    pub coarse_labels: bool,
    /// Viewpoints and lighting of the pre-training images (RUGD's role: another camera on
    /// another vehicle, many days). The default is the robot's own viewpoint.
    pub pretrain_conditions: ImageConditions,
    /// Seed.
    pub seed: u64,
}

/// The range of viewpoints and lighting a set of images is drawn from (uniform in each range).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImageConditions {
    /// Base height above the ground (m); the camera sits at its mount on the base.
    pub height: [f64; 2],
    /// Base pitch (rad, positive nose down); the camera adds its own pitch.
    pub pitch: [f64; 2],
    /// Base roll (rad).
    pub roll: [f64; 2],
    /// Base yaw relative to the trail (rad).
    pub yaw: [f64; 2],
    /// Brightness gain.
    pub brightness: [f64; 2],
    /// Each channel's gain is 1 ± up to this (white balance).
    pub white_balance: f64,
}

impl Default for ImageConditions {
    fn default() -> Self {
        ImageConditions { height: [0.24, 0.32], pitch: [-0.08, 0.08], roll: [-0.05, 0.05], yaw: [-0.3, 0.3], brightness: ColourJitter::BRIGHTNESS, white_balance: ColourJitter::WHITE_BALANCE }
    }
}

impl ImageConditions {
    /// Checks that every range is ordered and finite, heights positive, gains positive.
    pub fn validate(&self, field: &str) -> Result<(), TaskError> {
        for (name, r) in [("height", self.height), ("pitch", self.pitch), ("roll", self.roll), ("yaw", self.yaw), ("brightness", self.brightness)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
                return Err(TaskError::Invalid(format!("{field}.{name} = {r:?} must be finite with low <= high")));
            }
        }
        if self.height[0] <= 0.0 || self.brightness[0] <= 0.0 || !(0.0..1.0).contains(&self.white_balance) {
            return Err(TaskError::Invalid(format!("{field}: height and brightness must be > 0 and white_balance in [0, 1) (got {:?}, {:?}, {})", self.height, self.brightness, self.white_balance)));
        }
        Ok(())
    }
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        PerceptionConfig {
            camera: RgbCameraConfig::default(),
            region_near: 0.5,
            region_far: 1.5,
            region_half_width: 0.15,
            nominal_height: 0.28,
            pretrain_images: 4000,
            pretrain_epochs: 8,
            pretrain_batch: 10,
            lr: 1e-3,
            finetune_epochs: 60,
            finetune_batch: 32,
            head_hidden: 4,
            head_weight_decay: 0.0,
            standardise_embedding: true,
            scratch_epochs: 4,
            coarse_labels: false,
            pretrain_conditions: ImageConditions::default(),
            seed: 1,
        }
    }
}

/// The pixels whose rays hit flat ground inside the region when the base is level at the
/// nominal height (a trapezoid in the image, SL's ground mask).
pub fn region_mask(cfg: &PerceptionConfig) -> Vec<usize> {
    let cam = RgbCamera::new(cfg.camera);
    let flat = Terrain::Flat { height: 0.0 };
    let pos = Vec3::new(0.0, 0.0, cfg.nominal_height);
    let (h, w) = (cfg.camera.height, cfg.camera.width);
    let mut mask = Vec::new();
    for r in 0..h {
        for c in 0..w {
            if let Some(p) = cam.ground_point(&flat, &pos, &Mat3::identity(), r, c)
                && p.x >= cfg.region_near
                && p.x <= cfg.region_far
                && p.y.abs() <= cfg.region_half_width
            {
                mask.push(r * w + c);
            }
        }
    }
    mask
}

/// A random trail of `classes`: segments of 4–20 m, no class twice in a row.
pub fn random_trail(classes: &[TerrainClass], length: f64, seed: u64) -> Trail {
    let mut rng = SplitMix64::new(seed);
    let mut segments: Vec<TrailSegment> = Vec::new();
    let mut total = 0.0;
    while total < length {
        let mut class = classes[(rng.uniform(0.0, classes.len() as f64) as usize).min(classes.len() - 1)];
        if classes.len() > 1 && segments.last().is_some_and(|s| s.class == class) {
            class = classes[(class_pos(classes, class) + 1) % classes.len()];
        }
        let l = rng.uniform(4.0, 20.0);
        segments.push(TrailSegment { class, length: l });
        total += l;
    }
    Trail { segments, start_x: 0.0, transition: 0.5, seed }
}

fn class_pos(classes: &[TerrainClass], c: TerrainClass) -> usize {
    classes.iter().position(|&x| x == c).unwrap_or(0)
}

/// `n` labelled images from random base poses over random trails of the training classes
/// (pre-training data), pose and lighting drawn per image from `cfg.pretrain_conditions`
/// (default: base 0.24–0.32 m up, yaw ±0.3, pitch ±0.08, roll ±0.05 rad, brightness
/// 0.75–1.25, white balance ±0.1). Returns images `[n, 3, H, W]` and labels `[n, H, W]`
/// ([`pretrain_label`]s when `cfg.coarse_labels`).
pub fn render_labelled(cfg: &PerceptionConfig, n: usize, seed: u64) -> (Vec<f32>, Vec<u8>) {
    let cam = RgbCamera::new(cfg.camera);
    let px = cam.pixels();
    let mut images = vec![0.0f32; n * 3 * px];
    let mut labels = vec![0u8; n * px];
    images.par_chunks_mut(3 * px).zip(labels.par_chunks_mut(px)).enumerate().for_each(|(i, (img, lab))| {
        let mut rng = SplitMix64::new(seed.wrapping_mul(0x9E37).wrapping_add(i as u64));
        // a new trail every 16 images
        let trail = random_trail(&TerrainClass::TRAINING, 120.0, seed ^ (i as u64 / 16).wrapping_mul(0xABCD));
        let x = rng.uniform(0.0, trail.length() - 5.0);
        let y = rng.uniform(-0.3, 0.3);
        let terrain = Terrain::Trail(trail);
        let c = &cfg.pretrain_conditions;
        let z = terrain.height(x, y) + rng.uniform(c.height[0], c.height[1]);
        let rot = hilo_model::rpy::rpy_to_matrix(&Vec3::new(rng.uniform(c.roll[0], c.roll[1]), rng.uniform(c.pitch[0], c.pitch[1]), rng.uniform(c.yaw[0], c.yaw[1])));
        let jitter = ColourJitter::sample_in(&mut rng, c.brightness, c.white_balance);
        cam.render(&terrain, &Vec3::new(x, y, z), &rot, &jitter, Some(&mut rng), img, lab);
    });
    if cfg.coarse_labels {
        labels.iter_mut().for_each(|l| *l = pretrain_label(*l));
    }
    (images, labels)
}

/// The pre-training label of a rendered label (a class index or sky) in RUGD's terms: RUGD has
/// one `grass` class (no shallow or deep) and no pebbles (`gravel`), so shallow and deep grass
/// share the shallow-grass index and pebbles take gravel's.
pub fn pretrain_label(label: u8) -> u8 {
    match TerrainClass::from_index(label as usize) {
        Some(TerrainClass::DeepGrass) => TerrainClass::ShallowGrass.index() as u8,
        Some(TerrainClass::Pebbles) => TerrainClass::Gravel.index() as u8,
        _ => label,
    }
}

/// One pre-training epoch's numbers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PretrainEpoch {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Mean training cross-entropy.
    pub loss: f32,
    /// Pixel accuracy on held-out images.
    pub accuracy: f32,
    /// Seconds since the start.
    pub seconds: f64,
}

/// Pixel accuracy of `net` on `images` / `labels`.
pub fn pixel_accuracy(net: &SegNet, images: &[f32], labels: &[u8]) -> f32 {
    let px = net.spec.pixels();
    let n = labels.len() / px;
    let mut ws = net.workspace(16);
    let mut pred = vec![0u8; 16 * px];
    let mut right = 0usize;
    for b0 in (0..n).step_by(16) {
        let b = (n - b0).min(16);
        net.forward(&images[b0 * 3 * px..(b0 + b) * 3 * px], b, &mut ws);
        net.predict_classes(&ws, b, &mut pred[..b * px]);
        right += pred[..b * px].iter().zip(&labels[b0 * px..(b0 + b) * px]).filter(|(p, l)| p == l).count();
    }
    right as f32 / (n * px).max(1) as f32
}

/// Pre-trains the segmentation network (Adam, per-pixel cross-entropy); the last 10 % of the
/// images are held out for the accuracy. `on_epoch` sees each epoch.
pub fn pretrain(cfg: &PerceptionConfig, images: &[f32], labels: &[u8], mut on_epoch: impl FnMut(&PretrainEpoch)) -> (SegNet, Vec<PretrainEpoch>) {
    let spec = SegNetSpec::small(cfg.camera.height, cfg.camera.width, SEG_CLASSES);
    let px = spec.pixels();
    let n = labels.len() / px;
    let n_val = (n / 10).max(1);
    let n_train = n - n_val;
    let mut rng = Rng::new(cfg.seed);
    let mut net = SegNet::new(spec.clone(), &mut rng);
    let mut opt = net.optimizer(cfg.lr, 0.0);
    let mut grad = net.grad();
    let bsz = cfg.pretrain_batch.max(1);
    let mut ws = net.workspace(bsz);
    let mut batch_img = vec![0.0f32; bsz * 3 * px];
    let mut batch_lab = vec![0u8; bsz * px];
    let mut d_logits = vec![0.0f32; bsz * SEG_CLASSES * px];
    let mut order: Vec<usize> = (0..n_train).collect();
    let t0 = std::time::Instant::now();
    let mut log = Vec::new();
    for epoch in 1..=cfg.pretrain_epochs {
        shuffle(&mut order, &mut rng);
        let (mut sum, mut count) = (0.0f32, 0usize);
        for chunk in order.chunks(bsz) {
            let b = chunk.len();
            for (k, &i) in chunk.iter().enumerate() {
                batch_img[k * 3 * px..(k + 1) * 3 * px].copy_from_slice(&images[i * 3 * px..(i + 1) * 3 * px]);
                batch_lab[k * px..(k + 1) * px].copy_from_slice(&labels[i * px..(i + 1) * px]);
            }
            net.forward(&batch_img[..b * 3 * px], b, &mut ws);
            let loss = softmax_cross_entropy(ws.logits(b), &batch_lab[..b * px], b, SEG_CLASSES, px, None, &mut d_logits[..b * SEG_CLASSES * px]);
            net.backward(b, &mut ws, Some(&d_logits[..b * SEG_CLASSES * px]), None, &mut grad);
            net.apply(&mut opt, &mut grad);
            sum += loss;
            count += 1;
        }
        let accuracy = pixel_accuracy(&net, &images[n_train * 3 * px..], &labels[n_train * px..]);
        let e = PretrainEpoch { epoch, loss: sum / count.max(1) as f32, accuracy, seconds: t0.elapsed().as_secs_f64() };
        on_epoch(&e);
        log.push(e);
    }
    (net, log)
}

fn shuffle(v: &mut [usize], rng: &mut Rng) {
    for i in (1..v.len()).rev() {
        let j = rng.below(i + 1);
        v.swap(i, j);
    }
}

/// Per-image features at the region's pixels, `[n, d, mask]`: the network's embedding
/// ([`Features::Hidden`]) or a one-hot of its predicted classes ([`Features::Labels`]).
pub fn region_features(net: &SegNet, images: &[f32], mask: &[usize], kind: Features) -> (Vec<f32>, usize) {
    let px = net.spec.pixels();
    let n = images.len() / (3 * px);
    let d = match kind {
        Features::Labels => SEG_CLASSES,
        _ => net.spec.embedding,
    };
    let m = mask.len();
    let mut out = vec![0.0f32; n * d * m];
    let chunk = 16;
    out.par_chunks_mut(chunk * d * m).enumerate().for_each(|(ci, o)| {
        let b0 = ci * chunk;
        let b = (n - b0).min(chunk);
        let mut ws = net.workspace(b);
        net.forward(&images[b0 * 3 * px..(b0 + b) * 3 * px], b, &mut ws);
        let full: Vec<f32> = match kind {
            Features::Labels => {
                let mut pred = vec![0u8; b * px];
                net.predict_classes(&ws, b, &mut pred);
                let mut oh = vec![0.0f32; b * SEG_CLASSES * px];
                one_hot(&pred, b, SEG_CLASSES, px, &mut oh);
                oh
            }
            _ => ws.embedding(b).to_vec(),
        };
        for k in 0..b {
            for c in 0..d {
                for (j, &p) in mask.iter().enumerate() {
                    o[(k * d + c) * m + j] = full[(k * d + c) * px + p];
                }
            }
        }
    });
    (out, d)
}

/// One fine-tuning epoch's numbers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FinetuneEpoch {
    /// Epoch (1-based).
    pub epoch: usize,
    /// Mean training MSE ((m/s)²).
    pub train_loss: f32,
    /// Validation MSE ((m/s)²), NaN without validation data.
    pub val_loss: f32,
}

/// Mean squared error of `head` on gathered features.
pub fn head_loss(head: &SpeedHead, features: &[f32], d: usize, m: usize, speeds: &[f32]) -> f32 {
    let n = speeds.len();
    if n == 0 {
        return f32::NAN;
    }
    let mask: Vec<usize> = (0..m).collect();
    let mut ws = head.workspace(64, m, &mask);
    let mut sum = 0.0f64;
    for b0 in (0..n).step_by(64) {
        let b = (n - b0).min(64);
        let pred = head.forward(&features[b0 * d * m..(b0 + b) * d * m], b, &mut ws);
        sum += pred.iter().zip(&speeds[b0..b0 + b]).map(|(p, s)| ((p - s) as f64).powi(2)).sum::<f64>();
    }
    (sum / n as f64) as f32
}

/// Fits a speed head on gathered features `[n, d, m]` → `speeds` (Adam, MSE); validation
/// loss per epoch on `val` when given.
pub fn fit_head(cfg: &PerceptionConfig, features: &[f32], d: usize, m: usize, speeds: &[f32], val: Option<(&[f32], &[f32])>, seed: u64) -> (SpeedHead, Vec<FinetuneEpoch>) {
    let mut rng = Rng::new(seed);
    let mut head = SpeedHead::new(d, cfg.head_hidden, &mut rng);
    let mut opt = head.optimizer(cfg.lr, cfg.head_weight_decay);
    let mut grad = vec![0.0f32; head.num_params()];
    let bsz = cfg.finetune_batch.max(1);
    let mask: Vec<usize> = (0..m).collect();
    let mut ws = head.workspace(bsz, m, &mask);
    let n = speeds.len();
    let mut batch = vec![0.0f32; bsz * d * m];
    let mut target = vec![0.0f32; bsz];
    let mut d_out = vec![0.0f32; bsz];
    let mut order: Vec<usize> = (0..n).collect();
    let mut log = Vec::new();
    for epoch in 1..=cfg.finetune_epochs {
        shuffle(&mut order, &mut rng);
        let (mut sum, mut count) = (0.0f32, 0usize);
        for chunk in order.chunks(bsz) {
            let b = chunk.len();
            for (k, &i) in chunk.iter().enumerate() {
                batch[k * d * m..(k + 1) * d * m].copy_from_slice(&features[i * d * m..(i + 1) * d * m]);
                target[k] = speeds[i];
            }
            let pred = head.forward(&batch[..b * d * m], b, &mut ws).to_vec();
            sum += mse_loss(&pred, &target[..b], &mut d_out[..b]);
            count += 1;
            head.backward(b, &mut ws, &d_out[..b], &mut grad, None);
            head.apply(&mut opt, &mut grad);
        }
        let val_loss = val.map_or(f32::NAN, |(f, s)| head_loss(&head, f, d, m, s));
        log.push(FinetuneEpoch { epoch, train_loss: sum / count.max(1) as f32, val_loss });
    }
    (head, log)
}

/// The from-scratch baseline: a fresh segmentation network and head trained end to end on the
/// demonstration images → speeds (gradients through the embedding); validation loss per epoch.
pub fn fit_scratch(cfg: &PerceptionConfig, images: &[f32], speeds: &[f32], mask: &[usize], val: Option<(&[f32], &[f32])>, seed: u64) -> (SegNet, SpeedHead, Vec<FinetuneEpoch>) {
    let spec = SegNetSpec::small(cfg.camera.height, cfg.camera.width, SEG_CLASSES);
    let px = spec.pixels();
    let mut rng = Rng::new(seed);
    let mut net = SegNet::new(spec.clone(), &mut rng);
    let mut head = SpeedHead::new(spec.embedding, cfg.head_hidden, &mut rng);
    let (mut opt_n, mut opt_h) = (net.optimizer(cfg.lr, 0.0), head.optimizer(cfg.lr, 0.0));
    let (mut grad_n, mut grad_h) = (net.grad(), vec![0.0f32; head.num_params()]);
    let bsz = cfg.finetune_batch.max(1);
    let mut ws = net.workspace(bsz);
    let mut hws = head.workspace(bsz, px, mask);
    let mut batch = vec![0.0f32; bsz * 3 * px];
    let (mut target, mut d_out) = (vec![0.0f32; bsz], vec![0.0f32; bsz]);
    let mut d_emb = vec![0.0f32; bsz * spec.embedding * px];
    let n = speeds.len();
    let mut order: Vec<usize> = (0..n).collect();
    let mut log = Vec::new();
    for epoch in 1..=cfg.scratch_epochs {
        shuffle(&mut order, &mut rng);
        let (mut sum, mut count) = (0.0f32, 0usize);
        for chunk in order.chunks(bsz) {
            let b = chunk.len();
            for (k, &i) in chunk.iter().enumerate() {
                batch[k * 3 * px..(k + 1) * 3 * px].copy_from_slice(&images[i * 3 * px..(i + 1) * 3 * px]);
                target[k] = speeds[i];
            }
            net.forward(&batch[..b * 3 * px], b, &mut ws);
            let pred = head.forward(ws.embedding(b), b, &mut hws).to_vec();
            sum += mse_loss(&pred, &target[..b], &mut d_out[..b]);
            count += 1;
            head.backward(b, &mut hws, &d_out[..b], &mut grad_h, Some(&mut d_emb[..b * spec.embedding * px]));
            net.backward(b, &mut ws, None, Some(&d_emb[..b * spec.embedding * px]), &mut grad_n);
            net.apply(&mut opt_n, &mut grad_n);
            head.apply(&mut opt_h, &mut grad_h);
        }
        let val_loss = val.map_or(f32::NAN, |(img, s)| {
            let model = SpeedModel { net: net.clone(), head: head.clone(), features: Features::Scratch, mask: mask.to_vec(), camera: cfg.camera, scale: None };
            model.loss(img, s)
        });
        log.push(FinetuneEpoch { epoch, train_loss: sum / count.max(1) as f32, val_loss });
    }
    (net, head, log)
}

/// Per-channel standardisation of the head's input: `(x - mean[c]) / std[c]` for channel `c`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureScale {
    /// Mean per channel.
    pub mean: Vec<f32>,
    /// Standard deviation per channel (at least 1e-6).
    pub std: Vec<f32>,
}

impl FeatureScale {
    /// The statistics of features `[n, d, m]` over images and pixels.
    pub fn fit(features: &[f32], d: usize, m: usize) -> Self {
        let (mut sum, mut sq) = (vec![0.0f64; d], vec![0.0f64; d]);
        for (k, &x) in features.iter().enumerate() {
            let c = (k / m) % d;
            sum[c] += x as f64;
            sq[c] += (x as f64).powi(2);
        }
        let count = (features.len() / d.max(1)).max(1) as f64;
        let mean: Vec<f64> = sum.iter().map(|s| s / count).collect();
        let std = sq.iter().zip(&mean).map(|(q, mu)| ((q / count - mu * mu).max(0.0).sqrt().max(1e-6)) as f32).collect();
        FeatureScale { mean: mean.into_iter().map(|v| v as f32).collect(), std }
    }

    /// Standardises features `[n, d, per_channel]` in place.
    pub fn apply(&self, features: &mut [f32], per_channel: usize) {
        let d = self.mean.len();
        for (k, x) in features.iter_mut().enumerate() {
            let c = (k / per_channel) % d;
            *x = (*x - self.mean[c]) / self.std[c];
        }
    }
}

/// The speed model: network, head and the region it averages over.
#[derive(Debug, Clone)]
pub struct SpeedModel {
    /// Segmentation network (its embedding or predicted classes feed the head).
    pub net: SegNet,
    /// Per-pixel speed head.
    pub head: SpeedHead,
    /// What the head reads.
    pub features: Features,
    /// Region pixels.
    pub mask: Vec<usize>,
    /// Camera the model was trained for.
    pub camera: RgbCameraConfig,
    /// Standardisation of the embedding before the head (hidden-layer models).
    pub scale: Option<FeatureScale>,
}

/// Buffers of [`SpeedModel::predict`] for one image.
pub struct SpeedModelWorkspace {
    net: SegNetWorkspace,
    head: SpeedHeadWorkspace,
    pred: Vec<u8>,
    onehot: Vec<f32>,
    scaled: Vec<f32>,
}

#[derive(Serialize, Deserialize)]
struct SpeedModelMeta {
    spec: SegNetSpec,
    head_in: usize,
    head_hidden: usize,
    features: Features,
    mask: Vec<usize>,
    camera: RgbCameraConfig,
    #[serde(default)]
    scale: Option<FeatureScale>,
}

impl SpeedModel {
    /// A workspace for one image at a time.
    pub fn workspace(&self) -> SpeedModelWorkspace {
        let px = self.net.spec.pixels();
        SpeedModelWorkspace { net: self.net.workspace(1), head: self.head.workspace(1, px, &self.mask), pred: vec![0; px], onehot: vec![0.0; SEG_CLASSES * px], scaled: vec![0.0; if self.scale.is_some() { self.net.spec.embedding * px } else { 0 }] }
    }

    fn features<'w>(&self, image: &[f32], ws: &'w mut SpeedModelWorkspace) -> (&'w [f32], &'w mut SpeedHeadWorkspace) {
        self.net.forward(image, 1, &mut ws.net);
        let px = self.net.spec.pixels();
        match self.features {
            Features::Labels => {
                argmax_classes(ws.net.logits(1), 1, SEG_CLASSES, px, &mut ws.pred);
                one_hot(&ws.pred, 1, SEG_CLASSES, px, &mut ws.onehot);
                (&ws.onehot, &mut ws.head)
            }
            _ => match &self.scale {
                Some(scale) => {
                    ws.scaled.copy_from_slice(ws.net.embedding(1));
                    scale.apply(&mut ws.scaled, px);
                    (&ws.scaled, &mut ws.head)
                }
                None => (ws.net.embedding(1), &mut ws.head),
            },
        }
    }

    /// The speed (m/s) for one image `[3, H, W]`.
    pub fn predict(&self, image: &[f32], ws: &mut SpeedModelWorkspace) -> f32 {
        let (f, hws) = self.features(image, ws);
        self.head.forward(f, 1, hws)[0]
    }

    /// The speed map (m/s per pixel, `[H, W]`) and the predicted classes of one image.
    pub fn speed_map(&self, image: &[f32], ws: &mut SpeedModelWorkspace) -> (Vec<f32>, Vec<u8>) {
        let px = self.net.spec.pixels();
        let (f, hws) = self.features(image, ws);
        let f = f.to_owned();
        let mut map = vec![0.0f32; px];
        self.head.speed_map(&f, hws, &mut map);
        let mut pred = vec![0u8; px];
        argmax_classes(ws.net.logits(1), 1, SEG_CLASSES, px, &mut pred);
        (map, pred)
    }

    /// Mean squared error over images `[n, 3, H, W]` and their speeds.
    pub fn loss(&self, images: &[f32], speeds: &[f32]) -> f32 {
        let px = self.net.spec.pixels();
        let sum: f64 = images
            .par_chunks(3 * px)
            .zip(speeds.par_iter())
            .map_init(|| self.workspace(), |ws, (img, s)| ((self.predict(img, ws) - s) as f64).powi(2))
            .sum();
        (sum / speeds.len().max(1) as f64) as f32
    }

    /// Writes `<stem>.safetensors` and `<stem>.toml` atomically.
    pub fn save(&self, stem: &Path) -> Result<(), TaskError> {
        let mut t: TensorMap = self.net.to_tensors("net.");
        t.extend(self.head.to_tensors("head."));
        let meta = SpeedModelMeta { spec: self.net.spec.clone(), head_in: self.head.in_channels, head_hidden: self.head.hidden, features: self.features, mask: self.mask.clone(), camera: self.camera, scale: self.scale.clone() };
        save_checkpoint(stem, &t, &meta)?;
        Ok(())
    }

    /// Reads a model written by [`SpeedModel::save`].
    pub fn load(stem: &Path) -> Result<Self, TaskError> {
        let (t, meta): (TensorMap, SpeedModelMeta) = load_checkpoint(stem)?;
        let mut rng = Rng::new(0);
        let mut net = SegNet::new(meta.spec.clone(), &mut rng);
        net.load_tensors(&t, "net.")?;
        let mut head = SpeedHead::new(meta.head_in, meta.head_hidden, &mut rng);
        head.load_tensors(&t, "head.")?;
        let px = meta.spec.pixels();
        if let Some(&bad) = meta.mask.iter().find(|&&p| p >= px) {
            return Err(TaskError::Invalid(format!("{}: mask pixel {bad} outside the {px}-pixel image", stem.display())));
        }
        if let Some(sc) = &meta.scale
            && (sc.mean.len() != meta.head_in || sc.std.len() != meta.head_in)
        {
            return Err(TaskError::Invalid(format!("{}: feature scale has {} / {} channels, the head reads {}", stem.display(), sc.mean.len(), sc.std.len(), meta.head_in)));
        }
        Ok(SpeedModel { net, head, features: meta.features, mask: meta.mask, camera: meta.camera, scale: meta.scale })
    }
}
