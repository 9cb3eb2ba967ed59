//! Mutation fuzzing of the input boundaries (no cargo-fuzz: it needs a nightly toolchain): each
//! target starts from the valid inputs of its corpus (`fuzz/corpus/<target>/`), applies random
//! byte and token mutations (flips, deletions, duplications, splices, and values that broke
//! parsers before: NaN, inf, huge and negative sizes), and calls the parser under
//! `catch_unwind`. A panic or an input slower than 2 s fails the test and prints the input,
//! which then goes into the corpus as a regression case.
//!
//! The default run is time-bounded (a few seconds per target, fixed seed, so CI is
//! reproducible); `HILO_FUZZ_INPUTS=1000000 cargo test --release -p hilo-tasks --test lib fuzz_
//! -- --nocapture --test-threads 5` runs a million inputs per target (cargo test: nextest's
//! slow-test limit of 5 minutes would end the checkpoint targets, about 7 minutes each).

use hilo_learn::rng::Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Tokens spliced into inputs: the values that tend to break numeric and size handling.
const TOKENS: &[&str] = &["nan", "inf", "-inf", "NaN", "1e308", "-1e308", "1e-300", "0", "-1", "-0.0", "4294967296", "18446744073709551615", "9223372036854775807", "\"\"", "[]", "[[", "]]", "{", "}", "=", "\"", "\n", " ", "true", "1e9", "65536", "<", ">", "/>", "\"-1\"", "\"nan\"", "\"1e300\""];

fn corpus(target: &str) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).flatten().map(|e| e.path()).collect();
    files.sort();
    files.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

fn mutate(seed: &[u8], rng: &mut Rng, others: &[Vec<u8>]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = if v.is_empty() { 0 } else { rng.below(v.len() + 1) };
        match rng.below(7) {
            0 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let n = (1 + rng.below(16)).min(v.len() - at.min(v.len()));
                v.drain(at.min(v.len())..at.min(v.len()) + n);
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                v.splice(at..at, t.iter().copied());
            }
            3 => {
                // replace the number at a random position by a token
                let s = at.min(v.len());
                let e = (s..v.len()).find(|&i| !(v[i].is_ascii_digit() || v[i] == b'.' || v[i] == b'-' || v[i] == b'e')).unwrap_or(v.len());
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                v.splice(s..e, t.iter().copied());
            }
            4 if !others.is_empty() => {
                let o = &others[rng.below(others.len())];
                if !o.is_empty() {
                    let a = rng.below(o.len());
                    let b = (a + rng.below(64)).min(o.len());
                    v.splice(at..at, o[a..b].iter().copied());
                }
            }
            5 if !v.is_empty() => {
                let a = rng.below(v.len());
                let b = (a + rng.below(32)).min(v.len());
                let chunk = v[a..b].to_vec();
                v.splice(at..at, chunk);
            }
            _ if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] = rng.below(256) as u8;
            }
            _ => {}
        }
    }
    v
}

/// Runs `f` on mutated corpus inputs until `HILO_FUZZ_INPUTS` inputs (default: `seconds` of
/// wall clock); returns the number of inputs run. Panics (with the input) on a crash or hang.
fn fuzz(target: &str, seconds: f64, mut f: impl FnMut(&[u8])) -> usize {
    let seeds = corpus(target);
    assert!(!seeds.is_empty(), "{target}: empty corpus");
    let budget: Option<usize> = std::env::var("HILO_FUZZ_INPUTS").ok().and_then(|s| s.parse().ok());
    let mut rng = Rng::new(0xF022 ^ target.len() as u64);
    let t0 = Instant::now();
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut n = 0usize;
    // every corpus entry as it is first (the regression cases), then mutations
    let mut failure = None;
    while budget.map_or(t0.elapsed().as_secs_f64() < seconds || n < seeds.len(), |b| n < b) {
        let input = if n < seeds.len() { seeds[n].clone() } else { mutate(&seeds[rng.below(seeds.len())], &mut rng, &seeds) };
        let t = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| f(&input)));
        let slow = t.elapsed() > Duration::from_secs(2);
        if r.is_err() || slow {
            failure = Some((input, if slow { "took more than 2 s" } else { "panicked" }));
            break;
        }
        n += 1;
    }
    std::panic::set_hook(prev);
    if let Some((input, what)) = failure {
        panic!("{target}: input {n} {what}: {:?}", String::from_utf8_lossy(&input));
    }
    eprintln!("fuzz {target}: {n} inputs, no panic or hang ({:.1} s)", t0.elapsed().as_secs_f64());
    n
}

#[test]
fn fuzz_terrain_toml() {
    let n = fuzz("terrain_toml", 3.0, |b| {
        if let Ok(t) = hilo_sim::Terrain::from_toml(&String::from_utf8_lossy(b)) {
            // a validated terrain answers height and normal queries with finite numbers
            for (x, y) in [(0.0, 0.0), (1.3, -0.7), (-5.0, 2.0), (40.0, 0.1)] {
                let (h, n) = t.height_normal(x, y);
                assert!(h.is_finite() && n.iter().all(|c| c.is_finite()), "non-finite terrain query");
            }
        }
    });
    assert!(n > 0);
}

#[test]
fn fuzz_urdf_import() {
    let n = fuzz("urdf", 3.0, |b| {
        if let Ok(hilo_model::io::UrdfImport { model: m, .. }) = hilo_model::io::from_urdf_str(&String::from_utf8_lossy(b), None) {
            let mut d = hilo_model::Data::new(&m);
            let q = m.standing_configuration();
            hilo_model::forward_kinematics(&m, &mut d, &q);
        }
    });
    assert!(n > 0);
}

#[test]
fn fuzz_task_config_toml() {
    let entries = hilo_tasks::registry::tasks();
    let n = fuzz("task_config_toml", 3.0, |b| {
        let text = String::from_utf8_lossy(b);
        for e in entries {
            let defaults = e.default_config().expect("defaults");
            if let Ok(t) = hilo_tasks::config::layered(&defaults, &e.docs(), Some((&text, "fuzz.toml")), &[]) {
                let _ = e.check(&t);
            }
        }
    });
    assert!(n > 0);
}

/// A checkpoint pair in a temp folder: `toml` and `tensors` as given, loaded through the
/// platform's loader (what `hilo eval` and `hilo play` run on a checkpoint argument).
fn load_pair(dir: &Path, toml: &[u8], tensors: &[u8]) {
    std::fs::write(dir.join("model_latest.toml"), toml).unwrap();
    std::fs::write(dir.join("model_latest.safetensors"), tensors).unwrap();
    if let Ok(p) = hilo_tasks::run::load_policy::<hilo_tasks::gait_transition::GaitTransitionTask>(dir) {
        // a policy that loads gives finite actions on a finite observation
        let mut r = hilo_tasks::run::PolicyRunner::new(&p.policy, 1);
        assert!(r.act(&[0.5, 0.4, 0.0, 0.0], 1).iter().all(|a| a.is_finite()), "a loaded policy gave a non-finite action");
    }
}

fn pair_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hilo-fuzz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn fuzz_checkpoint_toml() {
    let dir = pair_dir("toml");
    let tensors = corpus("checkpoint_tensors").remove(0);
    let n = fuzz("checkpoint_toml", 3.0, |b| load_pair(&dir, b, &tensors));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(n > 0);
}

#[test]
fn fuzz_checkpoint_tensors() {
    let dir = pair_dir("tensors");
    // the TOML without its integrity mark (a pair written before marks), so that mutated
    // tensors reach the safetensors parser instead of the mark check
    let toml: Vec<u8> = String::from_utf8(corpus("checkpoint_toml").remove(0)).unwrap().lines().filter(|l| !l.starts_with("# hilo-checkpoint")).flat_map(|l| format!("{l}\n").into_bytes()).collect();
    let n = fuzz("checkpoint_tensors", 3.0, |b| load_pair(&dir, &toml, b));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(n > 0);
}
