//! Layered run configs: built-in defaults ← a TOML file ← `--set key=value` overrides, with
//! unknown keys rejected by name (the keys are those of the defaults plus the documented
//! optional ones), and the commented TOML that `hilo config TASK` prints.

use crate::error::TaskError;
use toml::{Table, Value};

/// Keys (dotted) that exist in `defaults` or are documented in `docs` (optional fields that
/// serialise to nothing while unset).
fn known(defaults: &Table, docs: &[(String, String)], path: &str) -> bool {
    docs.iter().any(|(k, _)| k == path) || lookup(defaults, path).is_some()
}

fn lookup<'a>(t: &'a Table, path: &str) -> Option<&'a Value> {
    let mut parts = path.split('.');
    let mut v = t.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

fn keys_of(defaults: &Table, prefix: &str) -> String {
    let t = if prefix.is_empty() { Some(defaults) } else { lookup(defaults, prefix).and_then(Value::as_table) };
    t.map(|t| t.keys().cloned().collect::<Vec<_>>().join(", ")).unwrap_or_default()
}

fn unknown(defaults: &Table, path: &str) -> TaskError {
    let parent = path.rsplit_once('.').map(|(p, _)| p).unwrap_or("");
    let section = if parent.is_empty() { "the top level".to_string() } else { format!("[{parent}]") };
    TaskError::Invalid(format!("unknown key `{path}` (keys of {section}: {})", keys_of(defaults, parent)))
}

/// Merges `over` into `base` recursively; every key must be known (see module docs).
fn merge(base: &mut Table, over: Table, defaults: &Table, docs: &[(String, String)], prefix: &str) -> Result<(), TaskError> {
    for (k, v) in over {
        let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        if !known(defaults, docs, &path) {
            return Err(unknown(defaults, &path));
        }
        match (base.get_mut(&k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o, defaults, docs, &path)?,
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
    Ok(())
}

/// Parses one `key=value` override: the value as a TOML value (`1.5`, `[0, 1]`, `true`,
/// `"go1"`), or as a bare string when it is not one (`robot=a1`).
pub fn parse_set(s: &str) -> Result<(String, Value), TaskError> {
    let (k, v) = s.split_once('=').ok_or_else(|| TaskError::Invalid(format!("--set {s:?}: expected key=value")))?;
    let (k, v) = (k.trim(), v.trim());
    if k.is_empty() || k.split('.').any(|p| p.is_empty()) {
        return Err(TaskError::Invalid(format!("--set {s:?}: empty key")));
    }
    let value = match toml::from_str::<Table>(&format!("v = {v}")) {
        Ok(mut t) => t.remove("v").expect("parsed key"),
        Err(_) => Value::String(v.to_string()),
    };
    Ok((k.to_string(), value))
}

/// `defaults` ← `file` (TOML text, `source` names it in errors) ← `sets` (`key=value`).
pub fn layered(defaults: &Table, docs: &[(String, String)], file: Option<(&str, &str)>, sets: &[String]) -> Result<Table, TaskError> {
    let mut t = defaults.clone();
    if let Some((text, source)) = file {
        let over: Table = toml::from_str(text).map_err(|e| TaskError::Invalid(format!("{source}: {e}")))?;
        merge(&mut t, over, defaults, docs, "").map_err(|e| TaskError::Invalid(format!("{source}: {e}")))?;
    }
    for s in sets {
        let (k, v) = parse_set(s)?;
        if !known(defaults, docs, &k) {
            return Err(unknown(defaults, &k));
        }
        let mut parts: Vec<&str> = k.split('.').collect();
        let last = parts.pop().expect("non-empty key");
        let mut cur = &mut t;
        for p in parts {
            cur = cur.entry(p.to_string()).or_insert_with(|| Value::Table(Table::new())).as_table_mut().ok_or_else(|| TaskError::Invalid(format!("--set {k}: `{p}` is not a table")))?;
        }
        if matches!(cur.get(last), Some(Value::Table(_))) {
            return Err(TaskError::Invalid(format!("--set {k}: `{k}` is a table; set one of its keys ({})", keys_of(defaults, &k))));
        }
        cur.insert(last.to_string(), v);
    }
    Ok(t)
}

/// The config as TOML with each documented key's doc as a comment above it.
pub fn commented(t: &Table, docs: &[(String, String)], title: &str) -> Result<String, TaskError> {
    let text = toml::to_string(t).map_err(|e| TaskError::Invalid(format!("config cannot be written as TOML: {e}")))?;
    let doc = |k: &str| docs.iter().find(|(d, _)| d == k).map(|(_, s)| s.as_str());
    let mut out = format!("# {title}\n# Every key may be set in a file passed with --config or with --set key=value.\n");
    let mut section = String::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some(h) = trimmed.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            section = h.to_string();
            if !out.ends_with("\n\n") {
                out.push('\n');
            }
            if let Some(d) = doc(&section) {
                out.push_str(&format!("# {d}\n"));
            }
        } else if let Some((k, _)) = trimmed.split_once(" = ") {
            let path = if section.is_empty() { k.to_string() } else { format!("{section}.{k}") };
            if let Some(d) = doc(&path) {
                out.push_str(&format!("# {d}\n"));
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// Deserialises a layered table into `T`, naming the file/override context in errors.
pub fn decode<T: serde::de::DeserializeOwned>(t: Table) -> Result<T, TaskError> {
    t.try_into().map_err(|e: toml::de::Error| TaskError::Invalid(format!("config: {}", e.to_string().trim())))
}
