//! Mesh files referenced by URDF `<mesh filename>`: locating them (`package://`, `file://`,
//! absolute and relative paths) and reading their vertices' axis-aligned bounds (binary and ASCII
//! STL, Wavefront OBJ). hilo's collision model has no meshes, so the importer replaces a collision
//! mesh by a primitive that bounds these extents.

use crate::spatial::Vec3;
use std::path::{Path, PathBuf};

/// How many folders above the URDF's own a mesh is looked for: a description package keeps its
/// URDF one or two levels down (`pkg/urdf/robot.urdf`, `pkg/robots/xacro/..`), and a ROS
/// workspace puts packages side by side one level above that.
const SEARCH_DEPTH: usize = 4;

/// Candidate files for a URDF mesh `filename`, most likely first. `base` is the URDF's folder
/// (`None` when the URDF came as text without one: then only absolute paths can be found).
///
/// `package://PKG/REST` is tried, in the URDF's folder and each of its parents, as `DIR/REST`
/// where `DIR` is named `PKG` (the URDF sits inside its package), then as `DIR/PKG/REST` (packages
/// side by side), then as `DIR/REST` for any folder (a package checked out under another name).
/// A relative path is tried against the URDF's folder (the URDF rule), then against its parents.
pub(crate) fn candidates(filename: &str, base: Option<&Path>) -> Vec<PathBuf> {
    let ancestors = |b: &Path| b.ancestors().take(SEARCH_DEPTH + 1).map(Path::to_path_buf).collect::<Vec<_>>();
    if let Some(rest) = filename.strip_prefix("package://") {
        let Some(base) = base else { return Vec::new() };
        let (pkg, rest) = rest.split_once('/').unwrap_or((rest, ""));
        let dirs = ancestors(base);
        let mut out: Vec<PathBuf> = dirs.iter().filter(|d| d.file_name().is_some_and(|n| n == pkg)).map(|d| d.join(rest)).collect();
        out.extend(dirs.iter().map(|d| d.join(pkg).join(rest)));
        out.extend(dirs.iter().map(|d| d.join(rest)));
        dedup(out)
    } else {
        let path = Path::new(filename.strip_prefix("file://").unwrap_or(filename));
        if path.is_absolute() {
            vec![path.to_path_buf()]
        } else {
            match base {
                Some(b) => dedup(ancestors(b).iter().map(|d| d.join(path)).collect()),
                None => Vec::new(),
            }
        }
    }
}

fn dedup(paths: Vec<PathBuf>) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::with_capacity(paths.len());
    for p in paths {
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

/// Axis-aligned bounds (min, max) of a mesh file's vertices, in the mesh's own units. The format
/// is chosen by the extension (`.stl`, `.obj`, case-insensitive); an STL whose size matches its
/// triangle count is binary, otherwise ASCII. Errors say what is wrong with the file.
pub(crate) fn bounds(path: &Path) -> Result<(Vec3, Vec3), String> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read it: {e}"))?;
    let mut b = Bounds::default();
    match ext.as_str() {
        "stl" => stl(&bytes, &mut b)?,
        "obj" => obj(&bytes, &mut b)?,
        other => return Err(format!("the '.{other}' mesh format is not supported (STL, OBJ)")),
    }
    match b.min_max {
        Some(mm) => Ok(mm),
        None => Err("it has no vertices".into()),
    }
}

#[derive(Default)]
struct Bounds {
    min_max: Option<(Vec3, Vec3)>,
}

impl Bounds {
    fn add(&mut self, p: Vec3) -> Result<(), String> {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(format!("it has a non-finite vertex ({} {} {})", p.x, p.y, p.z));
        }
        self.min_max = Some(match self.min_max {
            None => (p, p),
            Some((lo, hi)) => (lo.inf(&p), hi.sup(&p)),
        });
        Ok(())
    }
}

fn stl(bytes: &[u8], b: &mut Bounds) -> Result<(), String> {
    // binary: 80-byte header, u32 triangle count, 50 bytes per triangle (normal, 3 vertices as
    // f32 little-endian, u16 attribute); ASCII files start with "solid" but so do some binary ones,
    // hence the size test first
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
            for t in 0..n {
                for v in 0..3 {
                    let o = 84 + 50 * t + 12 + 12 * v;
                    b.add(Vec3::new(f(o), f(o + 4), f(o + 8)))?;
                }
            }
            return Ok(());
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| "it is neither a binary STL (size does not match its triangle count) nor ASCII text".to_string())?;
    if !text.trim_start().starts_with("solid") {
        return Err("it is neither a binary STL (size does not match its triangle count) nor an ASCII STL (no 'solid' line)".into());
    }
    for (k, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        if w.next() == Some("vertex") {
            b.add(three(w, k + 1)?)?;
        }
    }
    Ok(())
}

fn obj(bytes: &[u8], b: &mut Bounds) -> Result<(), String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "it is not UTF-8 text".to_string())?;
    for (k, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        // only geometric vertices; `vn`, `vt` and faces do not move the bounds
        if w.next() == Some("v") {
            b.add(three(w, k + 1)?)?;
        }
    }
    Ok(())
}

fn three<'a>(mut w: impl Iterator<Item = &'a str>, line: usize) -> Result<Vec3, String> {
    let mut v = [0.0; 3];
    for x in &mut v {
        let t = w.next().ok_or_else(|| format!("line {line}: a vertex needs 3 coordinates"))?;
        *x = t.parse().map_err(|_| format!("line {line}: '{t}' is not a number"))?;
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}
