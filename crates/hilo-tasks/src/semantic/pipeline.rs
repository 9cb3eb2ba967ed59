//! `hilo train semantic-skills`: every step of chapter 7 in one command, each written to the
//! output folder — the safe-speed sweep (`sweep.json`, `safe_speeds.toml`), pre-training of the
//! segmentation network on rendered labelled images (`pretrain.jsonl`), 40 minutes of
//! demonstrations, fine-tuning of the speed head on the hidden layer (`speed_model.*`,
//! `finetune.jsonl`), with validation on a trail no demonstration saw; optionally Table 7.3
//! (`table73.json`: hidden layer vs predicted labels vs from scratch, several seeds).

use super::demos::{record, DemoConfig, DemoSet, SafeSpeeds};
use super::perception::{fit_head, FeatureScale, fit_scratch, pixel_accuracy, pretrain, pretrain_label, random_trail, region_features, region_mask, render_labelled, Features, PerceptionConfig, SpeedModel};
use super::skill::GaitSelector;
use super::sweep::{sweep, sweep_text, SweepConfig};
use super::walker::WalkerConfig;
use crate::error::TaskError;
use hilo_learn::checkpoint::write_atomic;
use hilo_sim::{TerrainClass, Trail};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The built-in trails (TOML, `type = "trail"`).
pub const TRAILS: [(&str, &str); 4] = [
    ("mixed_450m", include_str!("trails/mixed_450m.toml")),
    ("heldout_400m", include_str!("trails/heldout_400m.toml")),
    ("mud_200m", include_str!("trails/mud_200m.toml")),
    ("validation_120m", include_str!("trails/validation_120m.toml")),
];

/// A built-in trail by name, or a TOML file.
pub fn trail(name_or_path: &str) -> Result<Trail, TaskError> {
    let text = match TRAILS.iter().find(|(n, _)| *n == name_or_path) {
        Some((_, t)) => t.to_string(),
        None => std::fs::read_to_string(name_or_path).map_err(|e| TaskError::Invalid(format!("trail `{name_or_path}` is neither built in ({}) nor a readable file: {e}", TRAILS.iter().map(|t| t.0).collect::<Vec<_>>().join(", "))))?,
    };
    match hilo_sim::Terrain::from_toml(&text).map_err(|e| TaskError::Invalid(format!("trail {name_or_path}: {e}")))? {
        hilo_sim::Terrain::Trail(t) => Ok(t),
        _ => Err(TaskError::Invalid(format!("trail {name_or_path}: not `type = \"trail\"`"))),
    }
}

/// Everything the pipeline needs.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PipelineConfig {
    /// The sweep.
    pub sweep: SweepConfig,
    /// Perception and training.
    pub perception: PerceptionConfig,
    /// Demonstrations.
    pub demos: DemoConfig,
    /// Minutes of demonstrations on the validation trail.
    pub validation_minutes: f64,
    /// Low level.
    pub walker: WalkerConfig,
    /// Gait selector.
    pub selector: GaitSelector,
    /// Also run Table 7.3 (three ways to train the speed model × `table_seeds`).
    pub table: bool,
    /// Seeds of Table 7.3 (thesis: 5).
    pub table_seeds: usize,
    /// Reuse `sweep.json` / `safe_speeds.toml` from the output folder when present.
    pub reuse_sweep: bool,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            sweep: SweepConfig::default(),
            perception: PerceptionConfig::default(),
            demos: DemoConfig::default(),
            validation_minutes: 5.0,
            walker: WalkerConfig::default(),
            selector: GaitSelector::THESIS,
            table: false,
            table_seeds: 5,
            reuse_sweep: true,
        }
    }
}

/// Mean ± std of Table 7.3's column.
#[derive(Debug, Clone, Serialize)]
pub struct LossColumn {
    /// Method.
    pub method: Features,
    /// Validation MSE per seed ((m/s)²).
    pub losses: Vec<f32>,
    /// Mean.
    pub mean: f32,
    /// Standard deviation.
    pub std: f32,
    /// Training seconds per seed.
    pub seconds: f64,
}

/// What the pipeline did.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineReport {
    /// Safe maximum per class.
    pub safe: SafeSpeeds,
    /// Seconds of the sweep.
    pub sweep_seconds: f64,
    /// Seconds to render the pre-training images.
    pub render_seconds: f64,
    /// Seconds of pre-training.
    pub pretrain_seconds: f64,
    /// Final held-out pixel accuracy (pre-training images).
    pub pretrain_accuracy: f32,
    /// Pixel accuracy of the pre-trained network on the robot's validation frames (the
    /// distribution shift from the pre-training images shows as the drop from
    /// `pretrain_accuracy`).
    pub robot_pixel_accuracy: f32,
    /// Seconds to record the demonstrations (both sets).
    pub demo_seconds: f64,
    /// Demonstration frames and simulated minutes.
    pub demo_frames: usize,
    /// Simulated minutes of demonstrations.
    pub demo_minutes: f64,
    /// Failures while demonstrating.
    pub demo_failures: usize,
    /// Seconds of fine-tuning.
    pub finetune_seconds: f64,
    /// Validation MSE of the committed model ((m/s)²).
    pub validation_loss: f32,
    /// Pre-training + demonstrations + fine-tuning (s): the 30-minute budget.
    pub learning_seconds: f64,
    /// Table 7.3 (when run).
    pub table: Vec<LossColumn>,
}

fn json_line<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default() + "\n"
}

fn mean_std(v: &[f32]) -> (f32, f32) {
    let n = v.len().max(1) as f32;
    let m = v.iter().sum::<f32>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f32>() / n).sqrt())
}

/// Runs the pipeline into `out`; `log` gets one line per step.
pub fn run(cfg: &PipelineConfig, out: &Path, mut log: impl FnMut(&str)) -> Result<PipelineReport, TaskError> {
    std::fs::create_dir_all(out).map_err(|e| TaskError::Invalid(format!("cannot create {}: {e}", out.display())))?;
    let io = |e: hilo_learn::Error| TaskError::Learn(e);
    // 1. safe speeds
    let safe_path = out.join("safe_speeds.toml");
    let t = std::time::Instant::now();
    let safe = match std::fs::read_to_string(&safe_path).ok().filter(|_| cfg.reuse_sweep) {
        Some(text) => {
            log(&format!("sweep: reusing {}", safe_path.display()));
            load_safe(&text, &safe_path)?
        }
        None => {
            log(&format!("sweep: {} classes x {} speeds x {} trials of {:.0} m", cfg.sweep.classes.len(), cfg.sweep.speeds.len(), cfg.sweep.trials, cfg.sweep.distance));
            let r = sweep(&cfg.sweep)?;
            log(&sweep_text(&r, &cfg.sweep.speeds));
            write_atomic(&out.join("sweep.json"), serde_json::to_string_pretty(&r).unwrap_or_default().as_bytes()).map_err(io)?;
            let safe = SafeSpeeds(r.safe_max.iter().map(|&(c, v)| (c, v.max(0.5))).collect());
            write_atomic(&safe_path, save_safe(&safe).as_bytes()).map_err(io)?;
            safe
        }
    };
    let sweep_seconds = t.elapsed().as_secs_f64();
    // 2. pre-training
    let p = &cfg.perception;
    p.pretrain_conditions.validate("perception.pretrain_conditions")?;
    let t = std::time::Instant::now();
    let (images, labels) = render_labelled(p, p.pretrain_images, p.seed ^ 0x1234);
    let render_seconds = t.elapsed().as_secs_f64();
    log(&format!("pretrain: rendered {} labelled images in {render_seconds:.0} s", p.pretrain_images));
    let t = std::time::Instant::now();
    let mut lines = String::new();
    let (net, epochs) = pretrain(p, &images, &labels, |e| {
        log(&format!("pretrain epoch {:>3}  loss {:.4}  held-out pixel accuracy {:.3}  ({:.0} s)", e.epoch, e.loss, e.accuracy, e.seconds));
    });
    drop((images, labels));
    for e in &epochs {
        lines += &json_line(e);
    }
    write_atomic(&out.join("pretrain.jsonl"), lines.as_bytes()).map_err(io)?;
    let pretrain_seconds = t.elapsed().as_secs_f64();
    let pretrain_accuracy = epochs.last().map_or(f32::NAN, |e| e.accuracy);
    // 3. demonstrations: training trails and the validation trail
    let t = std::time::Instant::now();
    let trails: Vec<Trail> = (0..cfg.demos.trails).map(|k| random_trail(&TerrainClass::TRAINING, 600.0, cfg.demos.seed.wrapping_mul(1000).wrapping_add(k as u64))).collect();
    let demos = record(&cfg.demos, &trails, &safe, p, &cfg.walker, &cfg.selector)?;
    let val_cfg = DemoConfig { minutes: cfg.validation_minutes, trails: 1, seed: cfg.demos.seed ^ 0x7A11, ..cfg.demos.clone() };
    let val = record(&val_cfg, &[trail("validation_120m")?], &safe, p, &cfg.walker, &cfg.selector)?;
    let demo_seconds = t.elapsed().as_secs_f64();
    log(&format!("demonstrations: {} frames ({:.1} simulated min, {} failures) + {} validation frames in {demo_seconds:.0} s", demos.speeds.len(), demos.seconds / 60.0, demos.failures, val.speeds.len()));
    let val_labels: Vec<u8> = val.labels.iter().map(|&l| if p.coarse_labels { pretrain_label(l) } else { l }).collect();
    let robot_pixel_accuracy = pixel_accuracy(&net, &val.images, &val_labels);
    log(&format!("pre-trained network on the robot's validation frames: pixel accuracy {robot_pixel_accuracy:.3} (pre-training images {pretrain_accuracy:.3})"));
    // 4. fine-tuning on the hidden layer
    let t = std::time::Instant::now();
    let mask = region_mask(p);
    let (model, ft) = finetune(p, &net, &demos, &val, &mask, Features::Hidden, p.seed)?;
    let finetune_seconds = t.elapsed().as_secs_f64();
    let mut lines = String::new();
    for e in &ft {
        lines += &json_line(e);
    }
    write_atomic(&out.join("finetune.jsonl"), lines.as_bytes()).map_err(io)?;
    model.save(&out.join("speed_model"))?;
    let validation_loss = model.loss(&val.images, &val.speeds);
    log(&format!("fine-tune: {} epochs in {finetune_seconds:.0} s; validation MSE {validation_loss:.4} (m/s)^2; wrote {}", ft.len(), out.join("speed_model.safetensors").display()));
    let learning_seconds = render_seconds + pretrain_seconds + demo_seconds + finetune_seconds;
    // 5. Table 7.3
    let mut table = Vec::new();
    if cfg.table {
        for method in [Features::Hidden, Features::Labels, Features::Scratch] {
            let mut losses = Vec::new();
            let t = std::time::Instant::now();
            for s in 0..cfg.table_seeds {
                let seed = p.seed.wrapping_add(100 + s as u64);
                let loss = match method {
                    Features::Scratch => {
                        let (n2, h2, _) = fit_scratch(p, &demos.images, &demos.speeds, &mask, None, seed);
                        SpeedModel { net: n2, head: h2, features: Features::Scratch, mask: mask.clone(), camera: p.camera, scale: None }.loss(&val.images, &val.speeds)
                    }
                    m => finetune(p, &net, &demos, &val, &mask, m, seed)?.0.loss(&val.images, &val.speeds),
                };
                log(&format!("table 7.3: {method:?} seed {s}: validation MSE {loss:.4}"));
                losses.push(loss);
            }
            let (mean, std) = mean_std(&losses);
            table.push(LossColumn { method, losses, mean, std, seconds: t.elapsed().as_secs_f64() / cfg.table_seeds.max(1) as f64 });
        }
        write_atomic(&out.join("table73.json"), serde_json::to_string_pretty(&table).unwrap_or_default().as_bytes()).map_err(io)?;
    }
    let report = PipelineReport {
        safe,
        sweep_seconds,
        render_seconds,
        pretrain_seconds,
        pretrain_accuracy,
        robot_pixel_accuracy,
        demo_seconds,
        demo_frames: demos.speeds.len(),
        demo_minutes: demos.seconds / 60.0,
        demo_failures: demos.failures,
        finetune_seconds,
        validation_loss,
        learning_seconds,
        table,
    };
    write_atomic(&out.join("pipeline.json"), serde_json::to_string_pretty(&report).unwrap_or_default().as_bytes()).map_err(io)?;
    Ok(report)
}

/// Fits the head on `kind` features of the pre-trained `net` (Hidden or Labels).
fn finetune(p: &PerceptionConfig, net: &hilo_learn::nn::segnet::SegNet, demos: &DemoSet, val: &DemoSet, mask: &[usize], kind: Features, seed: u64) -> Result<(SpeedModel, Vec<super::perception::FinetuneEpoch>), TaskError> {
    let (mut f, d) = region_features(net, &demos.images, mask, kind);
    let (mut fv, _) = region_features(net, &val.images, mask, kind);
    let scale = (kind == Features::Hidden && p.standardise_embedding).then(|| FeatureScale::fit(&f, d, mask.len()));
    if let Some(sc) = &scale {
        sc.apply(&mut f, mask.len());
        sc.apply(&mut fv, mask.len());
    }
    let (head, log) = fit_head(p, &f, d, mask.len(), &demos.speeds, Some((&fv, &val.speeds)), seed);
    Ok((SpeedModel { net: net.clone(), head, features: kind, mask: mask.to_vec(), camera: p.camera, scale }, log))
}

#[derive(Serialize, Deserialize)]
struct SafeFile {
    safe_max: std::collections::BTreeMap<String, f64>,
}

/// The safe speeds as TOML (`[safe_max] class = m/s`).
pub fn save_safe(s: &SafeSpeeds) -> String {
    let f = SafeFile { safe_max: s.0.iter().map(|(c, v)| (c.name().to_string(), *v)).collect() };
    format!("# Safe maximum speed per class (m/s): the sweep of `hilo train semantic-skills` (its first step; `hilo eval semantic-skills --set sweep=true --seed 1` repeats it).\n{}", toml::to_string(&f).unwrap_or_default())
}

/// Reads [`save_safe`]'s TOML; unknown classes are errors naming them.
pub fn load_safe(text: &str, path: &Path) -> Result<SafeSpeeds, TaskError> {
    let f: SafeFile = toml::from_str(text).map_err(|e| TaskError::Invalid(format!("{}: {e}", path.display())))?;
    let mut v = Vec::new();
    for (name, speed) in f.safe_max {
        let c = TerrainClass::by_name(&name).ok_or_else(|| TaskError::Invalid(format!("{}: unknown class `{name}`", path.display())))?;
        v.push((c, speed));
    }
    Ok(SafeSpeeds(v))
}
