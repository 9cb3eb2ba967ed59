//! Imitation learning: a dataset buffer, a supervised (MSE) trainer for behaviour cloning, and
//! DAgger data collection (Ross, Gordon & Bagnell 2011) on any [`VecEnv`].

use crate::env::{StepBuffers, VecEnv};
use crate::nn::{clip_global_norm, Adam, Mlp, MlpWorkspace};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// A ring buffer of (input, target) rows; once full, the oldest rows are overwritten.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Input width.
    pub input_dim: usize,
    /// Target width.
    pub target_dim: usize,
    capacity: usize,
    inputs: Vec<f32>,
    targets: Vec<f32>,
    len: usize,
    next: usize,
}

impl Dataset {
    /// An empty dataset holding at most `capacity` rows.
    pub fn new(input_dim: usize, target_dim: usize, capacity: usize) -> Self {
        assert!(capacity > 0, "dataset capacity must be > 0");
        Dataset { input_dim, target_dim, capacity, inputs: vec![0.0; capacity * input_dim], targets: vec![0.0; capacity * target_dim], len: 0, next: 0 }
    }

    /// Rows stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no row is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds `n` rows (`inputs` `[n, input_dim]`, `targets` `[n, target_dim]`).
    pub fn push_batch(&mut self, inputs: &[f32], targets: &[f32]) {
        let (di, dt) = (self.input_dim, self.target_dim);
        assert_eq!(inputs.len() % di, 0, "inputs: [n, input_dim]");
        let n = inputs.len() / di;
        assert_eq!(targets.len(), n * dt, "targets: [n, target_dim]");
        for r in 0..n {
            let k = self.next;
            self.inputs[k * di..(k + 1) * di].copy_from_slice(&inputs[r * di..(r + 1) * di]);
            self.targets[k * dt..(k + 1) * dt].copy_from_slice(&targets[r * dt..(r + 1) * dt]);
            self.next = (self.next + 1) % self.capacity;
            self.len = (self.len + 1).min(self.capacity);
        }
    }

    /// Row `k`'s input and target.
    pub fn row(&self, k: usize) -> (&[f32], &[f32]) {
        assert!(k < self.len, "row {k} out of {}", self.len);
        let (di, dt) = (self.input_dim, self.target_dim);
        (&self.inputs[k * di..(k + 1) * di], &self.targets[k * dt..(k + 1) * dt])
    }
}

/// Supervised training configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SupervisedConfig {
    /// Adam learning rate.
    pub learning_rate: f32,
    /// Passes over the dataset per `train` call.
    pub epochs: usize,
    /// Minibatch size.
    pub minibatch: usize,
    /// Global gradient-norm clip.
    pub max_grad_norm: f32,
    /// Shuffling seed.
    pub seed: u64,
}

impl Default for SupervisedConfig {
    fn default() -> Self {
        SupervisedConfig { learning_rate: 1e-3, epochs: 10, minibatch: 256, max_grad_norm: 1.0, seed: 0 }
    }
}

/// Trains an MLP to regress targets from inputs (mean squared error).
#[derive(Debug, Clone)]
pub struct SupervisedTrainer {
    /// The network trained.
    pub net: Mlp,
    /// Configuration.
    pub cfg: SupervisedConfig,
    adam: Adam,
    ws: MlpWorkspace,
    rng: Rng,
    x: Vec<f32>,
    t: Vec<f32>,
    d_out: Vec<f32>,
    grad: Vec<f32>,
    perm: Vec<usize>,
}

impl SupervisedTrainer {
    /// A trainer for `net`.
    pub fn new(net: Mlp, cfg: SupervisedConfig) -> Self {
        let m = cfg.minibatch;
        let (di, dt) = (net.spec.input(), net.spec.output_dim());
        SupervisedTrainer {
            adam: Adam::new(net.params.len()),
            ws: net.workspace(m),
            rng: Rng::new(cfg.seed),
            x: vec![0.0; m * di],
            t: vec![0.0; m * dt],
            d_out: vec![0.0; m * dt],
            grad: vec![0.0; net.params.len()],
            perm: Vec::new(),
            net,
            cfg,
        }
    }

    /// Runs `cfg.epochs` epochs; returns the mean minibatch loss of the last epoch.
    pub fn train(&mut self, data: &Dataset) -> f32 {
        assert_eq!(data.input_dim, self.net.spec.input(), "dataset input width");
        assert_eq!(data.target_dim, self.net.spec.output_dim(), "dataset target width");
        let (di, dt) = (data.input_dim, data.target_dim);
        self.perm.clear();
        self.perm.extend(0..data.len());
        let mut last = f32::NAN;
        for _ in 0..self.cfg.epochs {
            self.rng.shuffle(&mut self.perm);
            let (mut sum, mut count) = (0.0f64, 0usize);
            for chunk in self.perm.chunks(self.cfg.minibatch) {
                let m = chunk.len();
                for (r, &k) in chunk.iter().enumerate() {
                    let (x, t) = data.row(k);
                    self.x[r * di..(r + 1) * di].copy_from_slice(x);
                    self.t[r * dt..(r + 1) * dt].copy_from_slice(t);
                }
                let y = self.net.forward(&self.x, m, &mut self.ws);
                let scale = 1.0 / (m * dt) as f32;
                let mut loss = 0.0f64;
                for k in 0..m * dt {
                    let e = y[k] - self.t[k];
                    loss += (e * e) as f64;
                    self.d_out[k] = 2.0 * e * scale;
                }
                self.net.backward(&self.x, m, &mut self.ws, &self.d_out, &mut self.grad, None);
                clip_global_norm(&mut [&mut self.grad], self.cfg.max_grad_norm);
                self.adam.step(&mut self.net.params, &self.grad, self.cfg.learning_rate);
                sum += loss * scale as f64;
                count += 1;
            }
            last = (sum / count.max(1) as f64) as f32;
        }
        last
    }

    /// Mean squared error over the whole dataset.
    pub fn evaluate(&mut self, data: &Dataset) -> f32 {
        let (di, dt) = (data.input_dim, data.target_dim);
        let mut sum = 0.0f64;
        let m = self.cfg.minibatch;
        for start in (0..data.len()).step_by(m) {
            let n = m.min(data.len() - start);
            for r in 0..n {
                let (x, t) = data.row(start + r);
                self.x[r * di..(r + 1) * di].copy_from_slice(x);
                self.t[r * dt..(r + 1) * dt].copy_from_slice(t);
            }
            let y = self.net.forward(&self.x, n, &mut self.ws);
            sum += (0..n * dt).map(|k| ((y[k] - self.t[k]) as f64).powi(2)).sum::<f64>();
        }
        (sum / (data.len() * dt) as f64) as f32
    }
}

/// Collects `steps` steps of DAgger data: each environment follows the expert with
/// probability `beta` per step and the student otherwise; every visited policy observation is
/// labelled with the expert's action and added to `data`. Returns the mean reward per step.
pub fn dagger_collect<E: VecEnv>(
    env: &mut E,
    student: &Mlp,
    expert: &mut dyn FnMut(&StepBuffers, &mut [f32]),
    beta: f64,
    steps: usize,
    seed: u64,
    data: &mut Dataset,
) -> f64 {
    let spec = env.spec().clone();
    let (n, ad) = (spec.num_envs, spec.act_dim);
    let mut bufs = StepBuffers::new(&spec);
    let mut rng = Rng::new(seed);
    let mut ws = student.workspace(n);
    let mut expert_act = vec![0.0; n * ad];
    let mut act = vec![0.0; n * ad];
    env.reset(seed, &mut bufs);
    let mut total = 0.0;
    for _ in 0..steps {
        expert(&bufs, &mut expert_act);
        data.push_batch(&bufs.obs, &expert_act);
        let s = student.forward(&bufs.obs, n, &mut ws);
        for i in 0..n {
            let src = if rng.uniform() < beta { &expert_act } else { s };
            act[i * ad..(i + 1) * ad].copy_from_slice(&src[i * ad..(i + 1) * ad]);
        }
        env.step(&act, &mut bufs);
        total += bufs.reward.iter().map(|&r| r as f64).sum::<f64>();
    }
    total / (steps * n) as f64
}
