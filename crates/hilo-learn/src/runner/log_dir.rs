//! What both training loops (PPO and ES) write into a run folder: `metrics.jsonl`, one line per
//! iteration written in a single call (a kill cannot glue two lines together), and the
//! `model_<iteration>` / `model_latest` checkpoint pair.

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
