//! Checkpoints: named tensors in a safetensors file plus the config that made them as TOML.
//!
//! Writes are atomic: data goes to a temporary file in the same folder, is flushed and synced,
//! then renamed over the target, so a crash mid-save leaves the previous checkpoint intact.

use crate::error::{Error, Result};
use safetensors::tensor::{Dtype, TensorView};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Tensor contents.
#[derive(Debug, Clone, PartialEq)]
pub enum TensorData {
    /// 32-bit floats (network parameters, optimiser moments).
    F32(Vec<f32>),
    /// 64-bit floats (running statistics, counters).
    F64(Vec<f64>),
}

/// A named tensor's shape and data (row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    /// Shape; the product equals the data length.
    pub shape: Vec<usize>,
    /// Values.
    pub data: TensorData,
}

/// Tensors by name, sorted (deterministic file layout).
pub type TensorMap = BTreeMap<String, Tensor>;

impl Tensor {
    /// An f32 tensor.
    pub fn f32(shape: Vec<usize>, data: Vec<f32>) -> Self {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len());
        Tensor { shape, data: TensorData::F32(data) }
    }
    /// An f64 tensor.
    pub fn f64(shape: Vec<usize>, data: Vec<f64>) -> Self {
        debug_assert_eq!(shape.iter().product::<usize>(), data.len());
        Tensor { shape, data: TensorData::F64(data) }
    }
    /// The values as f32 (converting f64).
    pub fn to_f32(&self) -> Vec<f32> {
        match &self.data {
            TensorData::F32(v) => v.clone(),
            TensorData::F64(v) => v.iter().map(|&x| x as f32).collect(),
        }
    }
    /// The values as f64 (converting f32).
    pub fn to_f64(&self) -> Vec<f64> {
        match &self.data {
            TensorData::F32(v) => v.iter().map(|&x| x as f64).collect(),
            TensorData::F64(v) => v.clone(),
        }
    }
    fn bytes(&self) -> (Dtype, Vec<u8>) {
        match &self.data {
            TensorData::F32(v) => (Dtype::F32, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            TensorData::F64(v) => (Dtype::F64, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
        }
    }
}

/// Fetches tensor `name` as f32 with the expected length and finite values, or an error naming
/// the tensor (missing, wrong length, or the first non-finite entry: a checkpoint with NaN
/// parameters is not loaded).
pub fn take_f32(t: &TensorMap, name: &str, len: usize) -> Result<Vec<f32>> {
    let v = t.get(name).ok_or_else(|| Error::Tensor { name: name.into(), msg: "missing".into() })?.to_f32();
    if v.len() != len {
        return Err(Error::Shape { what: name.to_string(), expected: len, got: v.len() });
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::Tensor { name: name.into(), msg: format!("entry {i} is {} (not finite)", v[i]) });
    }
    Ok(v)
}

/// Fetches tensor `name` as f64 with the expected length and finite values, or an error naming
/// the tensor.
pub fn take_f64(t: &TensorMap, name: &str, len: usize) -> Result<Vec<f64>> {
    let v = t.get(name).ok_or_else(|| Error::Tensor { name: name.into(), msg: "missing".into() })?.to_f64();
    if v.len() != len {
        return Err(Error::Shape { what: name.to_string(), expected: len, got: v.len() });
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::Tensor { name: name.into(), msg: format!("entry {i} is {} (not finite)", v[i]) });
    }
    Ok(v)
}

/// Writes `bytes` to `path` atomically (temp file in the same folder, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))?;
    Ok(())
}

/// Serialises tensors to safetensors bytes.
pub fn tensors_to_bytes(tensors: &TensorMap) -> Result<Vec<u8>> {
    let raw: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = tensors
        .iter()
        .map(|(k, t)| {
            let (dt, b) = t.bytes();
            (k.clone(), dt, t.shape.clone(), b)
        })
        .collect();
    let mut views = Vec::with_capacity(raw.len());
    for (k, dt, shape, b) in &raw {
        let v = TensorView::new(*dt, shape.clone(), b)
            .map_err(|e| Error::Checkpoint { path: PathBuf::new(), msg: format!("tensor {k}: {e}") })?;
        views.push((k.clone(), v));
    }
    safetensors::serialize(views, None)
        .map_err(|e| Error::Checkpoint { path: PathBuf::new(), msg: e.to_string() })
}

/// Parses safetensors bytes (f32 and f64 tensors only).
pub fn tensors_from_bytes(bytes: &[u8], path: &Path) -> Result<TensorMap> {
    let err = |msg: String| Error::Checkpoint { path: path.to_path_buf(), msg };
    let st = safetensors::SafeTensors::deserialize(bytes).map_err(|e| err(e.to_string()))?;
    let mut out = TensorMap::new();
    for (name, view) in st.tensors() {
        let shape = view.shape().to_vec();
        let d = view.data();
        let t = match view.dtype() {
            Dtype::F32 => Tensor::f32(
                shape,
                d.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect(),
            ),
            Dtype::F64 => Tensor::f64(
                shape,
                d.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect(),
            ),
            other => return Err(err(format!("tensor {name}: unsupported dtype {other:?}"))),
        };
        out.insert(name, t);
    }
    Ok(out)
}

/// The comment line a checkpoint's TOML ends with: the byte length and FNV-1a hash of the
/// tensor file it was written with.
const MARK: &str = "# hilo-checkpoint tensors";

/// FNV-1a, 64 bit: the integrity mark of a checkpoint pair (not cryptographic; it tells a
/// tensor file from another one).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

fn mark(bytes: &[u8]) -> String {
    format!("{MARK} bytes={} fnv1a64={:016x}", bytes.len(), fnv1a(bytes))
}

/// Saves `<stem>.safetensors` and `<stem>.toml` (the config) as one unit: each file is written
/// atomically, the tensors first, and the TOML ends with a mark of the tensor bytes it belongs
/// to, so a kill between the two renames leaves a pair that [`load_checkpoint`] rejects as
/// incomplete (and resume passes over) instead of tensors of one iteration under the config of
/// another.
pub fn save_checkpoint<C: serde::Serialize>(stem: &Path, tensors: &TensorMap, config: &C) -> Result<()> {
    let bytes = tensors_to_bytes(tensors)?;
    write_atomic(&stem.with_extension("safetensors"), &bytes)?;
    let toml = toml::to_string(config).map_err(|e| Error::Toml(e.to_string()))?;
    write_atomic(&stem.with_extension("toml"), format!("{toml}\n{}\n", mark(&bytes)).as_bytes())
}

/// Checks a pair's mark: `Ok(())` when the TOML carries none (written before marks) or it
/// matches the tensor bytes.
fn check_mark(text: &str, bytes: &[u8], tp: &Path) -> Result<()> {
    match text.lines().rev().find(|l| l.starts_with(MARK)) {
        Some(line) if line.trim_end() != mark(bytes) => Err(Error::Checkpoint {
            path: tp.to_path_buf(),
            msg: "incomplete checkpoint: the tensor file is not the one its TOML was written with (a save was interrupted); resume picks the newest complete checkpoint".into(),
        }),
        _ => Ok(()),
    }
}

/// Loads tensors and config saved by [`save_checkpoint`], rejecting an incomplete pair.
pub fn load_checkpoint<C: serde::de::DeserializeOwned>(stem: &Path) -> Result<(TensorMap, C)> {
    let tp = stem.with_extension("safetensors");
    let bytes = std::fs::read(&tp).map_err(|e| Error::io(&tp, e))?;
    let cp = stem.with_extension("toml");
    let text = std::fs::read_to_string(&cp).map_err(|e| Error::io(&cp, e))?;
    check_mark(&text, &bytes, &tp)?;
    let tensors = tensors_from_bytes(&bytes, &tp)?;
    let config = toml::from_str(&text).map_err(|e| Error::Toml(format!("{}: {e}", cp.display())))?;
    Ok((tensors, config))
}

/// The iteration recorded by the checkpoint pair at `stem` if the pair is complete (both files,
/// matching mark, an `iteration` key), else `None`.
pub fn complete_checkpoint_iteration(stem: &Path) -> Option<usize> {
    let bytes = std::fs::read(stem.with_extension("safetensors")).ok()?;
    let text = std::fs::read_to_string(stem.with_extension("toml")).ok()?;
    check_mark(&text, &bytes, stem).ok()?;
    let t: toml::Table = toml::from_str(&text).ok()?;
    t.get("iteration")?.as_integer().and_then(|i| usize::try_from(i).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_or_missing_tensors_are_named() {
        let mut t = TensorMap::new();
        t.insert("w".into(), Tensor::f32(vec![3], vec![1.0, f32::NAN, 2.0]));
        t.insert("v".into(), Tensor::f64(vec![1], vec![f64::INFINITY]));
        assert_eq!(take_f32(&t, "w", 3).unwrap_err().to_string(), "tensor w: entry 1 is NaN (not finite)");
        assert!(take_f64(&t, "v", 1).unwrap_err().to_string().contains("entry 0 is inf"));
        assert_eq!(take_f32(&t, "x", 1).unwrap_err().to_string(), "tensor x: missing");
        assert!(matches!(take_f32(&t, "w", 2), Err(Error::Shape { .. })));
    }

    #[test]
    fn round_trip_bytes() {
        let mut t = TensorMap::new();
        t.insert("a".into(), Tensor::f32(vec![2, 2], vec![1.0, -2.5, 3.0, f32::MIN_POSITIVE]));
        t.insert("b".into(), Tensor::f64(vec![1], vec![1e300]));
        let bytes = tensors_to_bytes(&t).unwrap();
        let back = tensors_from_bytes(&bytes, Path::new("x")).unwrap();
        assert_eq!(t, back);
        assert!(tensors_from_bytes(&bytes[..bytes.len() - 3], Path::new("x")).is_err());
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("hilo-learn-ckpt-{}", std::process::id()));
        let p = dir.join("c.bin");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let n = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(n, 1, "temporary files left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
