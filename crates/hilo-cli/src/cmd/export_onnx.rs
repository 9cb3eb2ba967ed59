//! `hilo export onnx --checkpoint DIR`: a task checkpoint's deterministic policy as a
//! self-contained ONNX model (graph and names in `hilo_learn::onnx`), with the task's layouts
//! in the model's metadata, and optionally a JSON file of seeded random observations with the
//! actions hilo's own inference ([`PolicyRunner::act`]) gives for them, which
//! `tools/onnx_check.sh` compares with onnxruntime.

use anyhow::{bail, Context, Result};
use clap::Args;
use hilo_learn::onnx::{policy_to_onnx, ObsNormalizer, OnnxNet, PolicyExport};
use hilo_learn::rng::Rng;
use hilo_tasks::registry::{self, TaskEntry, TaskPolicy};
use hilo_tasks::run::{Policy, PolicyRunner, ES_OBS_CLIP};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `hilo export onnx` (ignored by the other formats, which reject `--checkpoint`).
#[derive(Args, Debug)]
#[command(next_help_heading = "ONNX (export onnx)")]
pub struct OnnxArgs {
    /// Task checkpoint folder or stem whose policy to export (required for onnx).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Task of the checkpoint (default: the one registered task whose config the checkpoint's
    /// recorded config decodes as).
    #[arg(long)]
    task: Option<String>,
    /// Also write seeded random observations and hilo's actions for them to this JSON file
    /// (`{"obs": [[...]], "actions": [[...]], ...}`; tools/onnx_check.sh reads it).
    #[arg(long, value_name = "FILE")]
    reference_out: Option<PathBuf>,
    /// Observation rows in --reference-out.
    #[arg(long, default_value_t = 256, value_name = "N")]
    reference_samples: usize,
    /// Seed of the observations in --reference-out.
    #[arg(long, default_value_t = 0, value_name = "SEED")]
    reference_seed: u64,
}

impl OnnxArgs {
    /// An error if an ONNX-only option was given to another format.
    pub fn reject(&self, format: &str) -> Result<()> {
        if self.checkpoint.is_some() || self.task.is_some() || self.reference_out.is_some() {
            bail!("--checkpoint, --task and --reference-out belong to `hilo export onnx`, not `export {format}`");
        }
        Ok(())
    }
}

/// Writes the ONNX model (and the reference file) for `a` to `output` (`-`: standard output).
pub fn run(a: &OnnxArgs, output: &Path) -> Result<()> {
    let ckpt = a.checkpoint.as_deref().context("export onnx needs --checkpoint DIR (a task checkpoint, e.g. checkpoints/cajun/pronk)")?;
    let ckpt = super::task::repo_path(ckpt);
    let (entry, tp): (&dyn TaskEntry, TaskPolicy) = match &a.task {
        Some(name) => {
            let entry = registry::find(name)?;
            (entry, entry.load_policy(&ckpt).with_context(|| format!("loading {} as a {name} checkpoint", ckpt.display()))?)
        }
        None => registry::detect(&ckpt)?,
    };
    let metadata = metadata(entry.name(), &tp);
    let doc = format!("hilo {} policy from {}: obs [batch, {}] -> actions [batch, {}]", entry.name(), tp.source.display(), obs_dim(&tp), tp.actions.dim());
    let (net, norm) = match &tp.policy {
        Policy::Ppo(ac) => (OnnxNet::Mlp { spec: &ac.actor.spec, params: &ac.actor.params }, None),
        Policy::Es { shape, params, norm } => (OnnxNet::from_es(shape, params), norm.as_ref().map(|(m, s)| ObsNormalizer { mean: m, inv_std: s, clip: ES_OBS_CLIP })),
        Policy::Sac(_) => bail!("{}: SAC checkpoints have no ONNX export yet (the graph would need the tanh of the head's mean half)", tp.source.display()),
    };
    let bytes = policy_to_onnx(&PolicyExport { net, norm, metadata: &metadata, doc: &doc }).with_context(|| format!("exporting {}", tp.source.display()))?;
    if output.as_os_str() == "-" {
        if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
            bail!("an ONNX model is binary: pass -o FILE.onnx (or redirect standard output)");
        }
        std::io::stdout().write_all(&bytes).context("writing the model to standard output")?;
    } else {
        std::fs::write(output, &bytes).with_context(|| format!("cannot write {}", output.display()))?;
        eprintln!("wrote {} ({} bytes, {} policy of {}, obs {} -> actions {})", output.display(), bytes.len(), entry.name(), tp.source.display(), obs_dim(&tp), tp.actions.dim());
    }
    if let Some(path) = &a.reference_out {
        let text = reference(entry.name(), &tp, a.reference_samples, a.reference_seed)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {} ({} reference rows, seed {})", path.display(), a.reference_samples, a.reference_seed);
    }
    Ok(())
}

fn obs_dim(tp: &TaskPolicy) -> usize {
    tp.obs.iter().map(|g| g.len()).sum()
}

/// The model's `metadata_props`: plain values, lists as JSON (documented in docs/onnx.md).
fn metadata(task: &str, tp: &TaskPolicy) -> Vec<(String, String)> {
    let mut offset = 0;
    let groups: Vec<_> = tp
        .obs
        .iter()
        .map(|g| {
            let v = json!({ "name": g.name, "shape": g.shape, "offset": offset });
            offset += g.len();
            v
        })
        .collect();
    let (algorithm, normalizer) = match &tp.policy {
        Policy::Ppo(_) => ("ppo", "none".to_string()),
        Policy::Sac(_) => ("sac", "none".to_string()),
        Policy::Es { norm: Some(_), .. } => ("es", format!("clip((obs - obs_mean) * obs_inv_std, -{ES_OBS_CLIP}, {ES_OBS_CLIP}), in the graph")),
        Policy::Es { norm: None, .. } => ("es", "none".to_string()),
    };
    let kv = |k: &str, v: String| (k.to_string(), v);
    vec![
        kv("hilo_version", env!("CARGO_PKG_VERSION").into()),
        kv("task", task.into()),
        kv("checkpoint", tp.source.display().to_string()),
        kv("iteration", tp.iteration.to_string()),
        kv("algorithm", algorithm.into()),
        kv("obs_normalizer", normalizer),
        kv("obs_dim", offset.to_string()),
        kv("obs_groups", serde_json::Value::Array(groups).to_string()),
        kv("act_dim", tp.actions.dim().to_string()),
        kv("action_names", json!(tp.actions.names).to_string()),
        kv("action_low", json!(tp.actions.low).to_string()),
        kv("action_high", json!(tp.actions.high).to_string()),
    ]
}

/// Scale of the observation rows of [`reference`], cycled over the rows: unit normal rows, and
/// ×10 and ×1000 rows that push a normalised policy's inputs into its ±10 clamp.
const REFERENCE_SCALES: [f32; 4] = [1.0, 1.0, 10.0, 1000.0];

/// The reference file: `rows` seeded random observations (scales [`REFERENCE_SCALES`]) and the
/// actions [`PolicyRunner::act`] gives for them, as JSON numbers that parse back to the exact
/// f32 values (written through f64, whose shortest form is exact for an f32).
fn reference(task: &str, tp: &TaskPolicy, rows: usize, seed: u64) -> Result<String> {
    if !(1..=1_000_000).contains(&rows) {
        bail!("--reference-samples {rows} must be in [1, 1000000]");
    }
    let (od, ad) = (obs_dim(tp), tp.actions.dim());
    let mut rng = Rng::new(seed);
    let mut obs = vec![0.0f32; rows * od];
    rng.fill_normal_f32(&mut obs);
    for (r, row) in obs.chunks_exact_mut(od).enumerate() {
        row.iter_mut().for_each(|x| *x *= REFERENCE_SCALES[r % REFERENCE_SCALES.len()]);
    }
    let mut runner = PolicyRunner::new(&tp.policy, rows);
    let act = runner.act(&obs, rows);
    if let Some(i) = act.iter().position(|x| !x.is_finite()) {
        bail!("hilo's policy gives a non-finite action {} for reference row {} (entry {})", act[i], i / ad, i % ad);
    }
    let table = |v: &[f32], w: usize| v.chunks_exact(w).map(|r| r.iter().map(|&x| x as f64).collect::<Vec<f64>>()).collect::<Vec<_>>();
    let j = json!({
        "task": task,
        "checkpoint": tp.source.display().to_string(),
        "seed": seed,
        "scales": REFERENCE_SCALES,
        "obs_dim": od,
        "act_dim": ad,
        "obs": table(&obs, od),
        "actions": table(act, ad),
    });
    Ok(serde_json::to_string(&j)?)
}
