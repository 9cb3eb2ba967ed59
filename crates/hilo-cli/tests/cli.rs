//! The `hilo` binary as a user meets it: outputs, files, and one-line errors naming the culprit.

use std::process::Command;

fn hilo(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hilo")).args(args).output().expect("run hilo");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hilo-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn list_shows_robots_with_mass_joints_and_height() {
    let (ok, out, _) = hilo(&["list"]);
    assert!(ok);
    assert!(out.contains("go1") && out.contains("12.031") && out.contains("0.2848"), "{out}");
    assert!(out.contains("a1") && out.contains("16.223"), "{out}");
    assert!(out.contains("fly-trot") && out.contains("mpc") && out.contains("gait-transition"), "{out}");
    assert!(out.contains("gait_transition/policy"), "pretrained checkpoint listed: {out}");
}

#[test]
fn export_urdf_and_mjcf_write_loadable_files() {
    let urdf = tmp("go1.urdf");
    let (ok, _, err) = hilo(&["export", "urdf", "--robot", "go1", "-o", urdf.to_str().unwrap()]);
    assert!(ok, "{err}");
    let back = hilo_model::io::from_urdf_file(&urdf).unwrap();
    assert_eq!(back.nj(), 12);
    assert!((back.total_mass() - hilo_model::robots::go1().total_mass()).abs() < 1e-12);
    let mjcf = tmp("a1.xml");
    let (ok, _, err) = hilo(&["export", "mjcf", "--robot", "a1", "-o", mjcf.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(std::fs::read_to_string(&mjcf).unwrap().contains("<freejoint"));
}

#[test]
fn errors_are_one_line_and_name_the_bad_value() {
    let (ok, _, err) = hilo(&["export", "urdf", "--robot", "spot"]);
    assert!(!ok);
    assert!(err.contains("spot") && err.contains("go1") && err.contains("hilo list"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let (ok, _, err) = hilo(&["plot", "/nonexistent/run"]);
    assert!(!ok);
    assert!(err.contains("/nonexistent/run/metrics.jsonl"), "{err}");
    let (ok, _, err) = hilo(&["demo", "--dt", "0.5"]);
    assert!(!ok && err.contains("--dt 0.5"), "{err}");
    let (ok, _, err) = hilo(&["train", "walrus"]);
    assert!(!ok && err.contains("pendulum"), "unknown task should list the tasks: {err}");
}

#[test]
fn demo_conserves_momentum_and_balances_weight() {
    let (ok, out, err) = hilo(&["demo", "--robot", "go1", "--seconds", "0.2"]);
    assert!(ok, "{err}");
    let value = |key: &str| -> f64 {
        let line = out.lines().find(|l| l.contains(key)).unwrap_or_else(|| panic!("no '{key}' in {out}"));
        line.split('=').nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
    };
    assert!(value("max |Δ linear momentum|") < 1e-6);
    assert!(value("max |Δ angular momentum|") < 1e-6);
    let fz = value("sum of f_z");
    assert!((fz - 12.031448 * 9.81).abs() < 1e-3, "{fz}");
}

#[test]
fn train_pendulum_writes_metrics_checkpoint_and_plots() {
    let dir = tmp("run");
    let (ok, out, err) = hilo(&["train", "pendulum", "--iterations", "4", "--envs", "16", "--out", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("4 iterations"), "{out}");
    let lines = std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap().lines().count();
    assert_eq!(lines, 4);
    assert!(dir.join("plots").join("steps_per_second.png").exists());
    let (ok, out, _) = hilo(&["plot", dir.to_str().unwrap()]);
    // 4 × 16 steps end no 200-step episode: only the throughput curve has data
    assert!(ok && out.contains("steps_per_second.png") && !out.contains("return.png"), "{out}");
}

#[test]
fn walk_writes_a_gif_with_30_frames_per_second_and_plots() {
    let gif = tmp("walk.gif");
    let plots = tmp("walkplots");
    let (ok, out, err) = hilo(&["walk", "--seconds", "1", "--speed", "0.3", "--gif", gif.to_str().unwrap(), "--plots", plots.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(report["fell"], false);
    assert!(err.contains("30 frames"), "{err}");
    assert!(plots.join("gait_diagram.png").exists() && plots.join("com_trajectory.png").exists());
    let (ok, _, err) = hilo(&["walk", "--gait", "gallop"]);
    assert!(!ok && err.contains("gallop") && err.contains("slow-trot"), "{err}");
    let (ok, _, err) = hilo(&["walk", "--terrain", "type = \"lava\""]);
    assert!(!ok && err.contains("--terrain"), "{err}");
}

#[test]
fn play_renders_the_pretrained_gait_policy_and_names_missing_checkpoints() {
    let gif = tmp("play.gif");
    let ckpt = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/gait_transition");
    let (ok, out, err) = hilo(&["play", "--task", "gait-transition", "--checkpoint", ckpt, "--seconds", "1", "--gif", gif.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("no fall"), "{out}");
    assert!(err.contains("30 frames") || err.contains("31 frames"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "gait-transition", "--checkpoint", "/nonexistent/ckpt"]);
    assert!(!ok && err.contains("/nonexistent/ckpt") && err.contains("policy.toml"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "moonwalk"]);
    assert!(!ok && err.contains("gait-transition"), "unknown task should list the tasks: {err}");
}

#[test]
fn play_cajun_jumps_forward_and_rejects_bad_commands() {
    let gif = tmp("jump.gif");
    let ckpt = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints/cajun/pronk");
    let (ok, out, err) = hilo(&["play", "--task", "cajun", "--checkpoint", ckpt, "--seconds", "1", "--gif", gif.to_str().unwrap()]);
    assert!(ok, "{err}");
    // 1 s of the pretrained pronk: at least one jump and clearly forward, no fall
    let fwd: f64 = out.split(" m forward").next().and_then(|s| s.rsplit(", ").next()).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("{out}"));
    assert!(fwd > 0.5 && !out.contains("ended TooLow") && !out.contains("ended Tilted"), "{out}");
    assert!(err.contains("30 frames") || err.contains("31 frames"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", ckpt, "--distance=-1"]);
    assert!(!ok && err.contains("--distance"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", ckpt, "--gap", "9"]);
    assert!(!ok && err.contains("--gap"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", "/nonexistent/jump"]);
    assert!(!ok && err.contains("cajun.toml"), "{err}");
}

#[cfg(not(feature = "rerun"))]
#[test]
fn rrd_without_the_feature_says_how_to_enable_it() {
    let (ok, _, err) = hilo(&["walk", "--seconds", "0.1", "--rrd", tmp("x.rrd").to_str().unwrap()]);
    assert!(!ok && err.contains("--features rerun"), "{err}");
}

#[cfg(feature = "rerun")]
#[test]
fn walk_writes_a_rerun_recording() {
    let rrd = tmp("walk.rrd");
    let (ok, _, err) = hilo(&["walk", "--seconds", "0.5", "--rrd", rrd.to_str().unwrap()]);
    assert!(ok, "{err}");
    let bytes = std::fs::read(&rrd).unwrap();
    assert_eq!(&bytes[..3], b"RRF");
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
}
