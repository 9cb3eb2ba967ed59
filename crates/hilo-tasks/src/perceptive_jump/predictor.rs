//! The heightmap predictor (thesis §6.4.2; JC src/agents/heightmap_prediction): depth images
//! from the trunk camera plus proprioception → the 30 heights the motion policy reads, a
//! conv + GRU + MLP network ([`ConvGruSpec::heightmap`]) trained by DAgger — alternately rolling
//! out the fixed motion policy with the predictor's heights in the loop and fitting the
//! predictor to the ground truth on everything collected so far (masked MSE, AdamW).
//!
//! The same machinery trains Table 6.6's **IL** baseline ([`StudentKind::Actions`]): a student
//! with the same network that maps depth images and the proprioceptive observation (the task and
//! robot blocks, 41 numbers) straight to the motion policy's actions, trained by DAgger on the
//! teacher's actions with the student driving.
//!
//! Inputs per 100 Hz policy step: the depth frame rendered `delay` camera frames ago (camera at
//! 50 Hz, delay drawn per episode in [4, 6] frames), as clip(depth / 3 m, 0, 1); roll and pitch
//! (and six zeros, JC's base state of 8); each foot's (x, z) in the yaw frame times its planned
//! contact (8). Targets: the true heights (no bias) relative to the base.

use super::*;
use crate::run::{Policy, PolicyRunner};
use crate::task::Task;
use crate::vec_env::Slot;
use hilo_learn::checkpoint::{load_checkpoint, save_checkpoint, take_f32, Tensor, TensorMap};
use hilo_learn::nn::{ConvGruRegressor, ConvGruSpec, ConvGruWorkspace};
use hilo_learn::rng::Rng;
use hilo_model::config::SplitMix64;
use hilo_sim::{DepthCamera, DepthCameraConfig, DepthHistory};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Width of the proprioceptive input (base state 8 + contact-masked feet 8).
pub const VECTOR_DIM: usize = 16;
/// Width of the IL student's vector input: the policy observation without its heights.
pub const IL_VECTOR_DIM: usize = OBS_DIM - NUM_HEIGHTS;

/// What the student network outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudentKind {
    /// The 30 heights, read by the fixed motion policy (the thesis's system).
    #[default]
    Heights,
    /// The motion policy's 16 actions, directly (the IL baseline).
    Actions,
}

/// DAgger settings (defaults sized for the 2-core machine; JC's in the field docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PredictorConfig {
    /// The motion policy checkpoint (teacher; fixed).
    pub teacher: String,
    /// Heightmap predictor (`heights`) or the IL baseline's student (`actions`).
    pub kind: StudentKind,
    /// DAgger iterations (JC 30).
    pub iterations: usize,
    /// Environments rolled out per collection (JC 10).
    pub envs: usize,
    /// Policy steps per episode; each collection is one episode per environment (JC: 10 s
    /// episodes, 5000 steps per collection).
    pub episode_steps: usize,
    /// Gradient steps per iteration (JC 1500).
    pub grad_steps: usize,
    /// Trajectories per gradient step (JC 4).
    pub batch: usize,
    /// AdamW learning rate (JC 1e-3).
    pub lr: f32,
    /// AdamW weight decay (PyTorch default 0.01).
    pub weight_decay: f32,
    /// Policy steps per camera frame (JC camera_dt 0.02 s = 2).
    pub camera_every: usize,
    /// Image latency range in camera frames (JC 4–6).
    pub delay_frames: [usize; 2],
    /// Depth noise (std, m) and dropout probability of the camera.
    pub noise: [f64; 2],
    /// Seed.
    pub seed: u64,
}

impl Default for PredictorConfig {
    fn default() -> Self {
        PredictorConfig { teacher: String::new(), kind: StudentKind::Heights, iterations: 15, envs: 10, episode_steps: 500, grad_steps: 150, batch: 4, lr: 1e-3, weight_decay: 0.01, camera_every: 2, delay_frames: [4, 6], noise: [0.01, 0.01], seed: 1 }
    }
}

impl PredictorConfig {
    /// The defaults with `key=value` overrides (TOML values), validated; an unknown key or a bad
    /// value is named in the error.
    pub fn from_sets(sets: &[String]) -> Result<Self, TaskError> {
        let mut table = toml::Table::new();
        for s in sets {
            let (k, v) = crate::config::parse_set(s)?;
            table.insert(k, v);
        }
        let cfg: PredictorConfig = toml::Value::Table(table).try_into().map_err(|e| TaskError::Invalid(format!("perceptive-predictor settings: {e}")))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks the values; errors name the key.
    pub fn validate(&self) -> Result<(), TaskError> {
        let bad = |k: &str, why: String| Err(TaskError::Invalid(format!("predictor.{k} {why}")));
        if self.teacher.is_empty() {
            return bad("teacher", "must name the motion policy checkpoint".into());
        }
        for (k, v, lo, hi) in [("iterations", self.iterations, 1, 1000), ("envs", self.envs, 1, 256), ("episode_steps", self.episode_steps, 10, 5000), ("grad_steps", self.grad_steps, 1, 100_000), ("batch", self.batch, 1, 64), ("camera_every", self.camera_every, 1, 100)] {
            if !(lo..=hi).contains(&v) {
                return bad(k, format!("{v} is outside [{lo}, {hi}]"));
            }
        }
        if self.delay_frames[0] > self.delay_frames[1] || self.delay_frames[1] > 30 {
            return bad("delay_frames", format!("{:?} must be [lo, hi] within [0, 30]", self.delay_frames));
        }
        if !(self.lr > 0.0 && self.lr < 1.0 && self.weight_decay >= 0.0 && self.weight_decay < 1.0) {
            return bad("lr/weight_decay", "lr in (0, 1), weight_decay in [0, 1)".into());
        }
        Ok(())
    }
}

/// The trained predictor (or IL student) with the camera it was trained on.
#[derive(Debug, Clone)]
pub struct HeightmapPredictor {
    /// What it outputs.
    pub kind: StudentKind,
    /// The network.
    pub net: ConvGruRegressor,
    /// Camera settings.
    pub camera: DepthCameraConfig,
    /// Policy steps per camera frame.
    pub camera_every: usize,
    /// Image latency range, camera frames.
    pub delay_frames: [usize; 2],
}

/// What a predictor checkpoint records besides the weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct PredictorMeta {
    #[serde(default)]
    kind: StudentKind,
    spec: ConvGruSpec,
    camera: DepthCameraConfig,
    camera_every: usize,
    delay_frames: [usize; 2],
    config: PredictorConfig,
    iteration: usize,
}

impl HeightmapPredictor {
    /// Saves the network (atomically) as `stem.safetensors` + `stem.toml`.
    fn save(&self, stem: &Path, config: &PredictorConfig, iteration: usize) -> Result<(), TaskError> {
        let mut t = TensorMap::new();
        for (k, b) in self.net.blocks().iter().enumerate() {
            t.insert(format!("block{k}"), Tensor::f32(vec![b.len()], b.to_vec()));
        }
        let meta = PredictorMeta { kind: self.kind, spec: self.net.spec.clone(), camera: self.camera, camera_every: self.camera_every, delay_frames: self.delay_frames, config: config.clone(), iteration };
        save_checkpoint(stem, &t, &meta).map_err(|e| TaskError::Invalid(format!("{}: {e}", stem.display())))
    }

    /// Loads a predictor from a folder (its `predictor_latest`) or a checkpoint stem.
    pub fn load(path: &Path) -> Result<(Self, usize), TaskError> {
        let stem = if path.is_dir() { path.join("predictor_latest") } else { path.to_path_buf() };
        let err = |e: String| TaskError::Invalid(format!("predictor {}: {e}", stem.display()));
        let (t, meta): (TensorMap, PredictorMeta) = load_checkpoint(&stem).map_err(|e| err(e.to_string()))?;
        let mut net = ConvGruRegressor::new(meta.spec.clone(), &mut Rng::new(0));
        let lens: Vec<usize> = net.blocks().iter().map(|b| b.len()).collect();
        for (k, len) in lens.into_iter().enumerate() {
            let v = take_f32(&t, &format!("block{k}"), len).map_err(|e| err(e.to_string()))?;
            net.set_block(k, &v);
        }
        Ok((HeightmapPredictor { kind: meta.kind, net, camera: meta.camera, camera_every: meta.camera_every, delay_frames: meta.delay_frames }, meta.iteration))
    }
}

/// One environment's perception state: camera, frame ring, latency, GRU state.
pub struct Perception {
    camera: DepthCamera,
    history: DepthHistory,
    delay: usize,
    delay_frames: [usize; 2],
    every: usize,
    noise: SplitMix64,
    hidden: Vec<f32>,
    image: Vec<f32>,
    vector: Vec<f32>,
    kind: StudentKind,
    ws: ConvGruWorkspace,
}

impl Perception {
    /// State for one environment of `p`.
    pub fn new(p: &HeightmapPredictor, camera: DepthCameraConfig, seed: u64) -> Self {
        let cam = DepthCamera::new(camera);
        let n = cam.len();
        Perception { history: DepthHistory::new(n, p.delay_frames[1] + 1), camera: cam, delay: p.delay_frames[0], delay_frames: p.delay_frames, every: p.camera_every, noise: SplitMix64::new(seed), hidden: vec![0.0; p.net.spec.hidden], image: vec![0.0; n], vector: vec![0.0; p.net.spec.vector], kind: p.kind, ws: p.net.workspace(1, 1) }
    }

    /// Episode start: clears frames and memory, draws the latency from the predictor's range.
    pub fn reset(&mut self, rng: &mut Rng) {
        let [lo, hi] = self.delay_frames;
        self.history.clear();
        self.hidden.fill(0.0);
        self.delay = lo + rng.below(hi - lo + 1);
    }

    /// Renders when a frame is due at policy step `step` and writes the predictor inputs of the
    /// current state (delayed image, proprioception) into `self.image` / `self.vector`.
    pub fn sense(&mut self, task: &PerceptiveJumpTask, slot: &Slot<PerceptiveJumpTask>, step: usize) {
        let w = slot.core.world();
        if step.is_multiple_of(self.every) || self.history.delayed(0).is_none() {
            let s = w.sensors();
            let rot = hilo_model::config::base_rotation(&w.q()[..7]);
            self.camera.render(w.terrain(), &s.base_position, &rot, Some(&mut self.noise), self.history.push_slot());
        }
        let far = self.camera.config().far;
        let img = self.history.delayed(self.delay).expect("a frame was rendered");
        for (o, d) in self.image.iter_mut().zip(img) {
            *o = (*d as f64 / far).clamp(0.0, 1.0) as f32;
        }
        match self.kind {
            StudentKind::Heights => self.vector.copy_from_slice(&proprioception(task, slot)),
            StudentKind::Actions => self.vector.copy_from_slice(&slot.obs()[..IL_VECTOR_DIM]),
        }
    }

    /// The predictor's image input of the last [`Perception::sense`] (depth / far, in [0, 1]).
    pub fn image(&self) -> &[f32] {
        &self.image
    }

    /// One predictor step from the inputs of [`Perception::sense`]: the 30 heights (m).
    pub fn predict(&mut self, p: &HeightmapPredictor) -> [f64; NUM_HEIGHTS] {
        let y = self.output(p);
        std::array::from_fn(|k| y[k] as f64)
    }

    /// One network step from the inputs of [`Perception::sense`]: its raw output (heights, or
    /// the IL student's normalised actions).
    pub fn output(&mut self, p: &HeightmapPredictor) -> &[f32] {
        p.net.step(&self.image, &self.vector, &mut self.hidden, 1, &mut self.ws)
    }
}

/// Roll, pitch, six zeros, then each foot's (x, z) in the yaw frame times its planned contact
/// (the feet and contacts of the policy's own observation inputs).
pub fn proprioception(task: &PerceptiveJumpTask, slot: &Slot<PerceptiveJumpTask>) -> [f32; VECTOR_DIM] {
    let o = task.obs_inputs(&slot.core, &slot.state);
    let roll = hilo_model::rpy::quaternion_wxyz_to_rpy(slot.core.world().sensors().base_quaternion).x;
    let mut v = [0.0f32; VECTOR_DIM];
    v[0] = roll as f32;
    v[1] = o.pitch as f32;
    for l in 0..4 {
        let m = if o.desired_contact[l] { 1.0 } else { 0.0 };
        v[8 + 2 * l] = (o.feet[l][0] * m) as f32;
        v[9 + 2 * l] = (o.feet[l][2] * m) as f32;
    }
    v
}

/// Replaces the height block of a policy observation with `heights` (m).
pub fn with_heights(obs: &[f32], heights: &[f64; NUM_HEIGHTS], out: &mut [f32]) {
    out.copy_from_slice(obs);
    for (k, h) in heights.iter().enumerate() {
        out[OBS_DIM - NUM_HEIGHTS + k] = (h / HEIGHT_RANGE) as f32;
    }
}

/// One collected episode: inputs and targets per step.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// Images `[t, rows · cols]`.
    pub images: Vec<f32>,
    /// Proprioception `[t, 16]`.
    pub vectors: Vec<f32>,
    /// Targets `[t, output]`: the true heights, or the teacher's actions (IL).
    pub targets: Vec<f32>,
    /// Steps.
    pub len: usize,
}

/// A DAgger iteration's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DaggerIteration {
    /// Iteration (0 = the teacher-only collection).
    pub iteration: usize,
    /// Mean training loss of the fitting phase (m², over the 30 heights).
    pub loss: f64,
    /// RMSE of the student's outputs during this iteration's rollouts (heights, m; or
    /// normalised actions for IL); NaN for the teacher collection.
    pub rollout_rmse: f64,
    /// Mean distance travelled per episode of the rollouts, m.
    pub travelled: f64,
    /// Wall clock so far, s.
    pub seconds: f64,
}

fn teacher_task(cfg: &PerceptiveJumpConfig) -> Result<PerceptiveJumpTask, TaskError> {
    // JC: uniform random terrain types and levels for the predictor's data
    PerceptiveJumpTask::new(PerceptiveJumpConfig { pitch_torque: 0.0, height_bias: [0.0; 2], ..cfg.clone() })
}

/// Rolls out `envs` episodes with the teacher policy at random (type, level); the policy reads
/// the predictor's heights when `student` is given. Returns the trajectories, the RMSE of the
/// predictions (if any) and the mean distance travelled.
pub fn collect(task: &PerceptiveJumpTask, policy: &Policy, predictor: &HeightmapPredictor, student: bool, cfg: &PredictorConfig, rng: &mut Rng) -> Result<(Vec<Trajectory>, f64, f64), TaskError> {
    let levels = task.config().terrain.levels;
    let jobs: Vec<(usize, usize, u64)> = (0..cfg.envs).map(|_| (rng.below(grid::TYPES.len()), rng.below(levels), rng.next_u64())).collect();
    let results: Vec<Result<(Trajectory, f64, usize, f64), TaskError>> = std::thread::scope(|s| {
        let chunks: Vec<_> = jobs.chunks(jobs.len().div_ceil(2).max(1)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                s.spawn(move || {
                    let mut runner = PolicyRunner::new(policy, 1);
                    chunk.iter().map(|&(column, level, seed)| run_one(task, &mut runner, predictor, student, cfg, column, level, seed)).collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("collection thread")).collect()
    });
    let (mut trajs, mut sq, mut count, mut travelled) = (Vec::new(), 0.0, 0usize, 0.0);
    for r in results {
        let (t, s, c, d) = r?;
        trajs.push(t);
        sq += s;
        count += c;
        travelled += d;
    }
    let rmse = if count > 0 { (sq / count as f64).sqrt() } else { f64::NAN };
    Ok((trajs, rmse, travelled / cfg.envs as f64))
}

#[allow(clippy::too_many_arguments)]
fn run_one(task: &PerceptiveJumpTask, runner: &mut PolicyRunner, predictor: &HeightmapPredictor, student: bool, cfg: &PredictorConfig, column: usize, level: usize, seed: u64) -> Result<(Trajectory, f64, usize, f64), TaskError> {
    let mut slot = Slot::new(task, 0, seed)?;
    slot.state.column = column;
    slot.level = level;
    slot.reset_with(task, seed)?;
    let mut rng = Rng::new(seed ^ 0x5eed);
    let camera = DepthCameraConfig { noise_std: cfg.noise[0], dropout: cfg.noise[1], ..predictor.camera };
    let mut per = Perception::new(predictor, camera, seed);
    per.reset(&mut rng);
    let mut traj = Trajectory::default();
    let mut obs = vec![0.0f32; OBS_DIM];
    let (mut sq, mut n) = (0.0, 0usize);
    for step in 0..cfg.episode_steps {
        per.sense(task, &slot, step);
        let out = per.output(predictor).to_vec();
        traj.images.extend_from_slice(&per.image);
        traj.vectors.extend_from_slice(&per.vector);
        traj.len += 1;
        let act = match predictor.kind {
            StudentKind::Heights => {
                let truth = task.heights(&slot.core, &slot.state, false);
                traj.targets.extend(truth.iter().map(|h| *h as f32));
                if student {
                    let pred: [f64; NUM_HEIGHTS] = std::array::from_fn(|k| out[k] as f64);
                    sq += truth.iter().zip(&pred).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / NUM_HEIGHTS as f64;
                    n += 1;
                    with_heights(slot.obs(), &pred, &mut obs);
                } else {
                    obs.copy_from_slice(slot.obs());
                }
                runner.act_checked(&obs, 1, step)?.to_vec()
            }
            StudentKind::Actions => {
                // the teacher labels every state on the true heights; the student drives
                let teacher = runner.act_checked(slot.obs(), 1, step)?.to_vec();
                traj.targets.extend_from_slice(&teacher);
                if student {
                    sq += teacher.iter().zip(&out).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>() / ACT_DIM as f64;
                    n += 1;
                    out
                } else {
                    teacher
                }
            }
        };
        slot.step(task, &act);
        if slot.end.is_some() {
            break;
        }
    }
    let p = slot.core.world().sensors().base_position;
    Ok((traj, sq, n, slot.state.travelled([p.x, p.y, p.z])))
}

/// Fits the predictor on `data` for `steps` gradient steps of `batch` random trajectories;
/// returns the mean loss.
pub fn fit(net: &mut ConvGruRegressor, opt: &mut hilo_learn::nn::ConvGruOptimizer, ws: &mut ConvGruWorkspace, data: &[Trajectory], steps: usize, batch: usize, rng: &mut Rng) -> f64 {
    let max_t = data.iter().map(|t| t.len).max().unwrap_or(0);
    let (px, vd, od) = (net.spec.image.0 * net.spec.image.1, net.spec.vector, net.spec.output);
    let mut images = vec![0.0f32; max_t * batch * px];
    let mut vectors = vec![0.0f32; max_t * batch * vd];
    let mut targets = vec![0.0f32; max_t * batch * od];
    let mut mask = vec![0.0f32; max_t * batch];
    let mut total = 0.0;
    for _ in 0..steps {
        let picks: Vec<&Trajectory> = (0..batch).map(|_| &data[rng.below(data.len())]).collect();
        let t = picks.iter().map(|p| p.len).max().unwrap_or(1);
        images[..t * batch * px].fill(0.0);
        vectors[..t * batch * vd].fill(0.0);
        targets[..t * batch * od].fill(0.0);
        mask[..t * batch].fill(0.0);
        for (b, tr) in picks.iter().enumerate() {
            for s in 0..tr.len {
                let row = s * batch + b;
                images[row * px..(row + 1) * px].copy_from_slice(&tr.images[s * px..(s + 1) * px]);
                vectors[row * vd..(row + 1) * vd].copy_from_slice(&tr.vectors[s * vd..(s + 1) * vd]);
                targets[row * od..(row + 1) * od].copy_from_slice(&tr.targets[s * od..(s + 1) * od]);
                mask[row] = 1.0;
            }
        }
        net.forward(&images, &vectors, t, batch, ws);
        total += net.loss_and_grad(&targets, &mask, t, batch, ws) as f64;
        net.apply(opt, ws);
    }
    total / steps.max(1) as f64
}

/// DAgger: a teacher collection, then `iterations` × (fit, collect with the predictor in the
/// loop); writes `predictor_latest` (and `predictor_N` every iteration) and `dagger.jsonl` to
/// `out`. `resume` continues from the newest `predictor_latest` (the data buffer restarts from a
/// fresh teacher collection).
pub fn train_predictor(cfg: &PredictorConfig, out: &Path, resume: bool, mut progress: impl FnMut(&DaggerIteration)) -> Result<Vec<DaggerIteration>, TaskError> {
    cfg.validate()?;
    let teacher = crate::run::load_policy::<PerceptiveJumpTask>(Path::new(&cfg.teacher))?;
    let task = teacher_task(&teacher.config.task)?;
    std::fs::create_dir_all(out).map_err(|e| TaskError::Invalid(format!("cannot create {}: {e}", out.display())))?;
    let camera = DepthCameraConfig::default();
    let mut rng = Rng::new(cfg.seed);
    let (mut predictor, start) = match resume {
        true if out.join("predictor_latest.toml").is_file() => {
            let (p, it) = HeightmapPredictor::load(out)?;
            if p.kind != cfg.kind {
                return Err(TaskError::Invalid(format!("{}: --resume of a {:?} student with kind {:?}", out.display(), p.kind, cfg.kind)));
            }
            (p, it)
        }
        _ => {
            let spec = match cfg.kind {
                StudentKind::Heights => ConvGruSpec::heightmap((camera.height, camera.width), VECTOR_DIM, NUM_HEIGHTS),
                StudentKind::Actions => ConvGruSpec::heightmap((camera.height, camera.width), IL_VECTOR_DIM, ACT_DIM),
            };
            (HeightmapPredictor { kind: cfg.kind, net: ConvGruRegressor::new(spec, &mut rng), camera, camera_every: cfg.camera_every, delay_frames: cfg.delay_frames }, 0)
        }
    };
    let t0 = std::time::Instant::now();
    let mut log = Vec::new();
    let (mut data, _, travelled) = collect(&task, &teacher.policy, &predictor, false, cfg, &mut rng)?;
    let first = DaggerIteration { iteration: start, loss: f64::NAN, rollout_rmse: f64::NAN, travelled, seconds: t0.elapsed().as_secs_f64() };
    progress(&first);
    log.push(first);
    let max_t = cfg.episode_steps;
    let mut ws = predictor.net.workspace(max_t, cfg.batch);
    let mut opt = predictor.net.optimizer(cfg.lr, cfg.weight_decay);
    for it in start + 1..=cfg.iterations {
        let loss = fit(&mut predictor.net, &mut opt, &mut ws, &data, cfg.grad_steps, cfg.batch, &mut rng);
        predictor.save(&out.join(format!("predictor_{it}")), cfg, it)?;
        predictor.save(&out.join("predictor_latest"), cfg, it)?;
        let (more, rmse, travelled) = collect(&task, &teacher.policy, &predictor, true, cfg, &mut rng)?;
        data.extend(more);
        let row = DaggerIteration { iteration: it, loss, rollout_rmse: rmse, travelled, seconds: t0.elapsed().as_secs_f64() };
        progress(&row);
        let line = serde_json::to_string(&row).map_err(|e| TaskError::Invalid(e.to_string()))?;
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new().create(true).append(true).open(out.join("dagger.jsonl")).map_err(|e| TaskError::Invalid(e.to_string()))?;
        writeln!(f, "{line}").map_err(|e| TaskError::Invalid(e.to_string()))?;
        log.push(row);
    }
    Ok(log)
}
