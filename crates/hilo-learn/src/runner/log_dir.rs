//! What both training loops (PPO and ES) write into a run folder: `metrics.jsonl`, one line per
//! iteration written in a single call (a kill cannot glue two lines together), and the
//! `model_<iteration>` / `model_latest` checkpoint pairs; and what a resume needs of it: the
//! newest complete checkpoint, metrics cut back to it, no stale temporary files, and a lock so
//! that two runs cannot write into one folder.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `<dir>/metrics.jsonl` opened for appending (created with `dir` when missing).
#[derive(Debug)]
pub struct MetricsFile {
    file: std::fs::File,
    path: PathBuf,
}

impl MetricsFile {
    /// Opens the metrics file of `dir`, if there is a folder.
    pub fn open(dir: Option<&Path>) -> Result<Option<Self>> {
        let Some(d) = dir else { return Ok(None) };
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
        let path = d.join("metrics.jsonl");
        let file = std::fs::OpenOptions::new().create(true).append(true).open(&path).map_err(|e| Error::io(&path, e))?;
        Ok(Some(MetricsFile { file, path }))
    }

    /// Appends `row` as one JSON line.
    pub fn append(&mut self, row: &impl serde::Serialize) -> Result<()> {
        let line = format!("{}\n", serde_json::to_string(row)?);
        self.file.write_all(line.as_bytes()).map_err(|e| Error::io(&self.path, e))
    }
}

/// Saves `model_<iteration>` and `model_latest` in `dir` with `save(stem)`.
pub fn save_numbered(dir: Option<&Path>, iteration: usize, save: impl Fn(&Path) -> Result<()>) -> Result<()> {
    if let Some(d) = dir {
        save(&d.join(format!("model_{iteration}")))?;
        save(&d.join("model_latest"))?;
    }
    Ok(())
}

/// The newest complete checkpoint in `dir` (`model_latest` or a `model_<n>`, whichever
/// complete pair records the highest iteration; `model_latest` on a tie) and its iteration.
pub fn newest_complete_checkpoint(dir: &Path) -> Option<(PathBuf, usize)> {
    let mut best: Option<(PathBuf, usize)> = crate::checkpoint::complete_checkpoint_iteration(&dir.join("model_latest")).map(|i| (dir.join("model_latest"), i));
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".toml").filter(|s| s.strip_prefix("model_").is_some_and(|n| n.parse::<usize>().is_ok())) else { continue };
        let path = dir.join(stem);
        if let Some(i) = crate::checkpoint::complete_checkpoint_iteration(&path).filter(|i| best.as_ref().is_none_or(|(_, b)| i > b)) {
            best = Some((path, i));
        }
    }
    best
}

/// Removes the temporary files an interrupted atomic write leaves in `dir` (`.<name>.tmp<pid>`).
pub fn remove_temp_files(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.contains(".tmp") {
            std::fs::remove_file(e.path()).map_err(|err| Error::io(e.path(), err))?;
        }
    }
    Ok(())
}

/// Drops the lines of `metrics.jsonl` past `iteration` (written after the checkpoint a resumed
/// run starts from) and any line that is not a complete JSON object (a write cut by a kill), so
/// that the file holds one line per iteration.
pub fn truncate_metrics(path: &Path, iteration: usize) -> Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(()) };
    let keep: String = text
        .lines()
        .filter(|l| serde_json::from_str::<serde_json::Value>(l).ok().and_then(|v| v["iteration"].as_u64()).is_some_and(|i| i as usize <= iteration))
        .map(|l| format!("{l}\n"))
        .collect();
    crate::checkpoint::write_atomic(path, keep.as_bytes())
}

/// A run folder opened for training: locked for the run's lifetime, cleared of temporary files,
/// and with the checkpoint a resume continues from.
#[derive(Debug)]
pub struct RunDir {
    _lock: RunLock,
    dir: PathBuf,
    /// The newest complete checkpoint (stem, iteration) when resuming from one.
    pub resume_from: Option<(PathBuf, usize)>,
}

impl RunDir {
    /// Opens `dir` (created when missing) for a fresh run or, with `resume`, for continuing its
    /// newest complete checkpoint ([`newest_complete_checkpoint`]; none yet: a fresh start). A
    /// fresh run into a folder that holds a complete checkpoint is [`Error::RunExists`].
    pub fn open(dir: &Path, resume: bool) -> Result<Self> {
        let lock = RunLock::acquire(dir)?;
        remove_temp_files(dir)?;
        let newest = newest_complete_checkpoint(dir);
        if newest.is_some() && !resume {
            return Err(Error::RunExists { dir: dir.to_path_buf() });
        }
        Ok(RunDir { _lock: lock, dir: dir.to_path_buf(), resume_from: newest })
    }

    /// Cuts `metrics.jsonl` back to the checkpoint the run continues from (empty for a fresh
    /// run): lines a killed run wrote after its last checkpoint go. Call once the resume is
    /// accepted.
    pub fn truncate_metrics(&self) -> Result<()> {
        truncate_metrics(&self.dir.join("metrics.jsonl"), self.resume_from.as_ref().map_or(0, |(_, i)| *i))
    }
}

/// Exclusive use of a run folder while it lives: `<dir>/.lock` holds the owner's process id and
/// is removed on drop. A lock whose process is gone (a killed run) is taken over.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
}

impl RunLock {
    /// Takes the lock of `dir` (created when missing), or [`Error::Locked`] naming the holder.
    pub fn acquire(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let path = dir.join(".lock");
        for _ in 0..2 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    f.write_all(std::process::id().to_string().as_bytes()).map_err(|e| Error::io(&path, e))?;
                    return Ok(RunLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid: u32 = std::fs::read_to_string(&path).ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0);
                    if pid != 0 && pid != std::process::id() && process_alive(pid) {
                        return Err(Error::Locked { dir: dir.to_path_buf(), pid });
                    }
                    // stale (its process is gone) or unreadable: take it over
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(Error::io(&path, e)),
            }
        }
        Err(Error::Locked { dir: dir.to_path_buf(), pid: 0 })
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether process `pid` exists (Linux: `/proc/<pid>`; elsewhere assumed alive).
fn process_alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") { Path::new(&format!("/proc/{pid}")).exists() } else { true }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::{load_checkpoint, save_checkpoint, Tensor, TensorMap};

    #[derive(serde::Serialize, serde::Deserialize)]
    struct Meta {
        iteration: usize,
    }

    fn tensors(x: f32) -> TensorMap {
        let mut t = TensorMap::new();
        t.insert("p".into(), Tensor::f32(vec![2], vec![x, -x]));
        t
    }

    #[test]
    fn an_interrupted_save_is_passed_over_for_the_newest_complete_checkpoint() {
        let dir = std::env::temp_dir().join(format!("hilo-logdir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for it in [10, 20] {
            save_numbered(Some(&dir), it, |stem| save_checkpoint(stem, &tensors(it as f32), &Meta { iteration: it })).unwrap();
        }
        assert_eq!(newest_complete_checkpoint(&dir), Some((dir.join("model_latest"), 20)));
        // a kill after model_30's pair and model_latest's new tensors, before its TOML
        save_checkpoint(&dir.join("model_30"), &tensors(30.0), &Meta { iteration: 30 }).unwrap();
        let bytes = crate::checkpoint::tensors_to_bytes(&tensors(30.0)).unwrap();
        crate::checkpoint::write_atomic(&dir.join("model_latest.safetensors"), &bytes).unwrap();
        let err = load_checkpoint::<Meta>(&dir.join("model_latest")).err().expect("torn pair rejected").to_string();
        assert!(err.contains("incomplete checkpoint"), "{err}");
        assert_eq!(newest_complete_checkpoint(&dir), Some((dir.join("model_30"), 30)));
        let (t, m): (TensorMap, Meta) = load_checkpoint(&dir.join("model_30")).unwrap();
        assert_eq!((m.iteration, t["p"].to_f32()), (30, vec![30.0, -30.0]));
        // metrics: lines past the checkpoint and a torn last line are dropped; temp files go
        std::fs::write(dir.join("metrics.jsonl"), "{\"iteration\":29}\n{\"iteration\":30}\n{\"iteration\":31}\n{\"itera").unwrap();
        std::fs::write(dir.join(".model_latest.toml.tmp123"), "x").unwrap();
        truncate_metrics(&dir.join("metrics.jsonl"), 30).unwrap();
        remove_temp_files(&dir).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap(), "{\"iteration\":29}\n{\"iteration\":30}\n");
        assert!(!dir.join(".model_latest.toml.tmp123").exists());
        // the lock: held while alive, taken over once its holder is gone
        let lock = RunLock::acquire(&dir).unwrap();
        std::fs::write(dir.join(".lock"), "1").unwrap();
        let err = RunLock::acquire(&dir).unwrap_err().to_string();
        assert!(err.contains("in use by another run (pid 1"), "{err}");
        std::fs::write(dir.join(".lock"), "4000000000").unwrap();
        drop(lock);
        std::fs::write(dir.join(".lock"), "4000000000").unwrap();
        let again = RunLock::acquire(&dir).expect("stale lock taken over");
        drop(again);
        assert!(!dir.join(".lock").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
