//! `hilo list`: what is built in — robots, gaits, controllers, tasks and the pretrained
//! checkpoints found in the repository.

use anyhow::Result;
use clap::ValueEnum;
use hilo_model::robots;
use std::path::{Path, PathBuf};

/// Prints the tables.
pub fn run() -> Result<()> {
    println!("robots:");
    println!("  {:<8} {:>9} {:>7} {:>16} {:>12}", "name", "mass [kg]", "joints", "standing h [m]", "legs");
    for name in robots::ROBOTS {
        let m = robots::by_name(name)?;
        let legs: Vec<_> = m.legs.iter().map(|l| l.name.as_str()).collect();
        println!("  {:<8} {:>9.3} {:>7} {:>16.4} {:>12}", m.name, m.total_mass(), m.nj(), m.standing_height, legs.join(","));
    }
    println!("\ngaits (hilo walk --gait):");
    for g in hilo_control::gait::GaitPreset::ALL {
        let p = g.params();
        println!("  {:<11} {:>4.2} Hz, swing ratio {:.2}", hilo_tasks::walk::gait_name(g), p.frequency_hz, p.swing_ratio);
    }
    println!("\ncontrollers:");
    println!("  stance (hilo walk --solver): closed-form (CAJun clipped LS), qp (friction-pyramid GRF QP), mpc (convex MPC 10 x 25 ms)");
    println!("  estimators: Kalman filter (MIT, default), cheap velocity filter (CAJun)");
    println!("  swing: Raibert footholds + residual, IK -> joint PD; whole-body: WBIC (ControllerConfig::use_wbc)");
    println!("\ntasks (hilo train|eval|play|config TASK [--config FILE] [--set key=value]):");
    for t in hilo_tasks::registry::tasks() {
        println!("  {:<18} {}", t.name(), t.summary());
    }
    println!("  {:<18} ch. 7: camera -> speed and gait over convex MPC, A1 on terrain trails (hilo train|eval semantic-skills --set key=value; docs/semantic_skills.md)", "semantic-skills");
    println!("  {:<18} ch. 8: Go1 with calf-mounted manipulators, unified WBC, operation modes (hilo eval locoman --set key=value; hilo play --task locoman --teleop; docs/locoman.md)", "locoman");
    println!("  toy task with its own flags (hilo train TASK --help):");
    for t in super::train::Task::value_variants() {
        if let Some(pv) = t.to_possible_value() {
            println!("  {:<18} {}", pv.get_name(), pv.get_help().map(|h| h.to_string()).unwrap_or_default());
        }
    }
    println!("\npretrained checkpoints:");
    let found = checkpoints();
    if found.is_empty() {
        println!("  none found (looked in ./checkpoints and {})", repo_checkpoints().display());
    }
    let root = repo_root();
    for p in found {
        let rel = p.strip_prefix(&root).or_else(|_| p.strip_prefix(std::env::current_dir().unwrap_or_default())).unwrap_or(&p);
        let task = hilo_tasks::registry::tasks().iter().find(|t| t.pretrained().iter().any(|d| rel.starts_with(d))).map(|t| format!("  ({})", t.name())).unwrap_or_default();
        println!("  {}{task}", rel.display());
    }
    Ok(())
}

fn repo_root() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("..");
    p.canonicalize().unwrap_or(p)
}

fn repo_checkpoints() -> PathBuf {
    repo_root().join("checkpoints")
}

/// Checkpoint stems (`*.toml` with a `.safetensors` beside them) under ./checkpoints or the
/// repository's checkpoints folder, three levels deep.
fn checkpoints() -> Vec<PathBuf> {
    let root = [PathBuf::from("checkpoints"), repo_checkpoints()].into_iter().find(|p| p.is_dir()).map(|p| p.canonicalize().unwrap_or(p));
    let mut out = Vec::new();
    let Some(root) = root else { return out };
    let mut dirs = vec![root.clone()];
    for _ in 0..2 {
        let level: Vec<PathBuf> = dirs.iter().flat_map(|d| std::fs::read_dir(d).into_iter().flatten().flatten().map(|e| e.path()).filter(|p| p.is_dir())).collect();
        dirs.extend(level);
        dirs.sort();
        dirs.dedup();
    }
    for d in dirs {
        if let Ok(rd) = std::fs::read_dir(&d) {
            for e in rd.flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "toml") && p.with_extension("safetensors").exists() {
                    out.push(p.with_extension(""));
                }
            }
        }
    }
    out.sort();
    out
}
