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
    assert!(out.contains("gait_transition/model_latest  (gait-transition)"), "pretrained checkpoint listed with its task: {out}");
}

#[test]
fn locoman_teleop_plays_a_key_script_and_a_piped_keyboard() {
    let keys = tmp("keys.txt");
    std::fs::write(&keys, "# walk, then the right gripper\n0.2 2\n0.3 w\n0.3 w\n0.3 w\n0.3 w\n2.5 4\n7.0 r\n7.5 z\n").unwrap();
    let plots = tmp("teleop_plots");
    let (ok, out, err) = hilo(&["play", "--task", "locoman", "--teleop", "--set", &format!("keys={}", keys.display()), "--seconds", "8", "--plots", plots.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("switching to locomotion") && out.contains("velocity +0.20 m/s") && out.contains("through stance") && out.contains("does nothing"), "{out}");
    assert!(out.contains("right gripper target") && out.contains("mode right gripper; no fall"), "{out}");
    assert!(plots.join("teleop.png").exists());
    // a pipe instead of a terminal: keys as they come, real time; x quits
    let mut child = Command::new(env!("CARGO_BIN_EXE_hilo")).args(["play", "--task", "locoman", "--teleop", "--seconds", "5"]).stdin(std::process::Stdio::piped()).stdout(std::process::Stdio::piped()).spawn().unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(b"2ww").unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        stdin.write_all(b"x").unwrap();
    }
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("velocity +0.10 m/s") && text.contains("quit"), "{text}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--teleop"]);
    assert!(!ok && err.contains("--task locoman --teleop"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "locoman", "--teleop", "--set", "keys=/nonexistent/keys.txt"]);
    assert!(!ok && err.contains("/nonexistent/keys.txt"), "{err}");
}

#[test]
fn export_urdf_and_mjcf_write_loadable_files() {
    let urdf = tmp("go1.urdf");
    let (ok, _, err) = hilo(&["export", "urdf", "--robot", "go1", "-o", urdf.to_str().unwrap()]);
    assert!(ok, "{err}");
    let back = hilo_model::io::from_urdf_file(&urdf).unwrap().model;
    assert_eq!(back.nj(), 12);
    assert!((back.total_mass() - hilo_model::robots::go1().total_mass()).abs() < 1e-12);
    let mjcf = tmp("a1.xml");
    let (ok, _, err) = hilo(&["export", "mjcf", "--robot", "a1", "-o", mjcf.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(std::fs::read_to_string(&mjcf).unwrap().contains("<freejoint"));
}

#[test]
fn urdf_flag_runs_an_imported_robot_exactly_like_the_built_in_one() {
    let urdf = tmp("a1_walk.urdf");
    let (ok, _, err) = hilo(&["export", "urdf", "--robot", "a1", "-o", urdf.to_str().unwrap()]);
    assert!(ok, "{err}");
    let walk = |robot: &[&str]| {
        let (ok, out, err) = hilo(&[&["walk", "--seconds", "2", "--json"], robot].concat());
        assert!(ok, "{robot:?}: {err}");
        let mut report: serde_json::Value = serde_json::from_str(&out).unwrap();
        report.as_object_mut().unwrap().remove("wall_seconds");
        (report, err)
    };
    let (imported, err) = walk(&["--urdf", urdf.to_str().unwrap()]);
    assert!(!err.contains("warning"), "an exported URDF imports without warnings: {err}");
    let (built_in, _) = walk(&["--robot", "a1"]);
    assert_eq!(imported["robot"], "a1");
    assert_eq!(imported, built_in, "the URDF round trip is exact, so the walk is too");
    let (ok, out, _) = hilo(&["demo", "--urdf", urdf.to_str().unwrap(), "--seconds", "0.1"]);
    assert!(ok && out.starts_with("a1: 16.223 kg, 12 joints"), "{out}");

    let (ok, _, err) = hilo(&["walk", "--robot", "a1", "--urdf", urdf.to_str().unwrap()]);
    assert!(!ok && err.contains("'--robot <ROBOT>' cannot be used with '--urdf <FILE>'"), "{err}");

    // the importer's warnings reach stderr, naming file, link and mesh
    let text = std::fs::read_to_string(&urdf).unwrap();
    let meshy = tmp("a1_meshy.urdf");
    std::fs::write(&meshy, text.replacen("<collision name=\"trunk_box\">", "<collision name=\"trunk_mesh\"><geometry><mesh filename=\"package://a1_description/meshes/trunk.stl\"/></geometry></collision><collision name=\"trunk_box\">", 1)).unwrap();
    let (ok, out, err) = hilo(&["export", "urdf", "--urdf", meshy.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("<robot name=\"a1\""), "the URDF still goes to stdout");
    let line = err.lines().find(|l| l.starts_with("warning:")).unwrap_or_else(|| panic!("no warning in {err}"));
    assert!(line.contains(meshy.to_str().unwrap()) && line.contains("link 'trunk'") && line.contains("package://a1_description/meshes/trunk.stl"), "{line}");

    let (ok, _, err) = hilo(&["bench", "dynamics", "--urdf", "/nonexistent/robot.urdf"]);
    assert!(!ok && err.contains("/nonexistent/robot.urdf"), "{err}");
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
    assert!(out.contains("\"fell\":false"), "{out}");
    // 1 s at 25 fps
    assert!(err.contains("25 frames") || err.contains("26 frames"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "gait-transition", "--checkpoint", "/nonexistent/ckpt"]);
    assert!(!ok && err.contains("/nonexistent/ckpt") && err.contains("model_latest.toml"), "{err}");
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
    let summary: serde_json::Value = serde_json::from_str(out.split_once(": ").map(|x| x.1).unwrap_or_else(|| panic!("{out}")).trim()).unwrap();
    assert!(summary["forward_m"].as_f64().unwrap() > 0.5 && summary["jumps"].as_u64().unwrap() >= 1, "{out}");
    assert!(summary["ended"].is_null(), "{out}");
    assert!(err.contains("25 frames") || err.contains("26 frames"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", ckpt, "--set", "distance=-1"]);
    assert!(!ok && err.contains("distance"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", ckpt, "--set", "gap=9"]);
    assert!(!ok && err.contains("gap"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", ckpt, "--set", "jump=1"]);
    assert!(!ok && err.contains("jump") && err.contains("distance"), "{err}");
    let (ok, _, err) = hilo(&["play", "--task", "cajun", "--checkpoint", "/nonexistent/jump"]);
    assert!(!ok && err.contains("/nonexistent/jump"), "{err}");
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

#[test]
fn registered_task_configs_train_resume_eval_and_play_through_one_set_of_flags() {
    // the full default config, commented, round-trips through --config
    let (ok, out, err) = hilo(&["config", "velocity-tracking"]);
    assert!(ok, "{err}");
    assert!(out.contains("[task.core]") && out.contains("# Joint PD stiffness") && out.contains("num_envs = 1024"), "{out}");
    let file = tmp("vt.toml");
    std::fs::write(&file, &out).unwrap();
    let (ok, layered, err) = hilo(&["config", "velocity-tracking", "--config", file.to_str().unwrap(), "--set", "task.kp=25"]);
    assert!(ok && layered.contains("kp = 25"), "{err}");
    // unknown keys and bad values are one-line errors naming the key
    let (ok, _, err) = hilo(&["config", "velocity-tracking", "--set", "task.kpp=1"]);
    assert!(!ok && err.contains("task.kpp") && err.contains("kp"), "{err}");
    let (ok, _, err) = hilo(&["train", "velocity-tracking", "--set", "task.core.sim_dt=0.5"]);
    assert!(!ok && err.contains("core.sim_dt"), "{err}");
    let (ok, _, err) = hilo(&["train", "velocity-tracking", "--set", "task.kp=stiff"]);
    assert!(!ok && err.contains("kp"), "{err}");
    // a tiny run, resumed to 3 iterations, then evaluated and played from its checkpoint
    let dir = tmp("vt_run");
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let tiny = ["--set", "train.num_envs=8", "--set", "train.ppo.num_steps_per_env=4", "--set", "train.policy.actor_hidden=[16]", "--set", "train.policy.critic_hidden=[16]"];
    let mut args = vec!["train", "velocity-tracking", "--out", d, "--set", "train.iterations=2"];
    args.extend(tiny);
    let (ok, out, err) = hilo(&args);
    assert!(ok && out.contains("2 iterations"), "{out}{err}");
    let (ok, _, err) = hilo(&args);
    assert!(!ok && err.contains("--resume"), "a second run into the same --out is refused: {err}");
    let mut args = vec!["train", "velocity-tracking", "--out", d, "--resume", "--set", "train.iterations=3"];
    args.extend(tiny);
    let (ok, out, err) = hilo(&args);
    assert!(ok && out.contains("3 iterations (96 steps in total)") && out.contains("this run 32 steps"), "{out}{err}");
    assert_eq!(std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap().lines().count(), 3);
    let (ok, out, err) = hilo(&["eval", "velocity-tracking", "--checkpoint", d, "--seconds", "1", "--set", "episodes=2", "--set", "command=[0.5, 0, 0]", "--json"]);
    assert!(ok, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(r["iterations"], 3);
    assert_eq!(r["commands"][0]["command"][0], 0.5);
    assert!(r["commands"][0]["speed_rmse"].as_f64().unwrap() > 0.0);
    let gif = tmp("vt.gif");
    let (ok, _, err) = hilo(&["play", "--task", "velocity-tracking", "--checkpoint", d, "--seconds", "1", "--gif", gif.to_str().unwrap()]);
    assert!(ok && err.contains("25 frames"), "{err}");
    let (ok, _, err) = hilo(&["eval", "velocity-tracking", "--checkpoint", "/nonexistent/vt"]);
    assert!(!ok && err.contains("/nonexistent/vt"), "{err}");
}

/// Kills `hilo train ARGS --out DIR --resume` with SIGKILL at `kills` random moments (up to
/// `max_ms` after its start), resuming each time, then lets it finish; checks after every kill
/// that `metrics.jsonl` is whole lines of consecutive iterations and that no resume failed, at
/// the end that it holds exactly one line per iteration, and that finishing from the checkpoint
/// of the last kill twice gives bit-identical networks. Returns the number of clean resumes.
fn kill_and_resume(name: &str, args: &[&str], total: usize, kills: usize, max_ms: u64) -> usize {
    let dir = tmp(&format!("kill-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |d: &std::path::Path| {
        let mut a: Vec<&str> = vec!["train"];
        a.extend_from_slice(args);
        a.extend(["--resume", "--out", d.to_str().unwrap()]);
        Command::new(env!("CARGO_BIN_EXE_hilo")).args(&a).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().expect("spawn hilo")
    };
    let lines = |d: &std::path::Path| -> Vec<serde_json::Value> {
        let text = std::fs::read_to_string(d.join("metrics.jsonl")).unwrap_or_default();
        text.lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{name}: torn metrics line {l:?}: {e}"))).collect()
    };
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut clean = 0;
    for k in 0..kills {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let delay = std::time::Duration::from_millis((state >> 33) % max_ms);
        let mut child = run(&dir);
        std::thread::sleep(delay);
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            assert!(status.success(), "{name}: resume {k} failed: {err}");
        } else {
            child.kill().unwrap();
            child.wait().unwrap();
        }
        let its: Vec<u64> = lines(&dir).iter().map(|v| v["iteration"].as_u64().expect("iteration")).collect();
        assert!(its.iter().enumerate().all(|(i, &it)| it == i as u64 + 1), "{name}: after kill {k} the metrics iterations are {its:?}");
        clean += 1;
    }
    let copy = tmp(&format!("kill-{name}-copy"));
    let _ = std::fs::remove_dir_all(&copy);
    std::fs::create_dir_all(&copy).unwrap();
    for e in std::fs::read_dir(&dir).unwrap().flatten().filter(|e| e.path().is_file()) {
        std::fs::copy(e.path(), copy.join(e.file_name())).unwrap();
    }
    for d in [&dir, &copy] {
        let out = run(d).wait_with_output().unwrap();
        assert!(out.status.success(), "{name}: final resume failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    let its: Vec<u64> = lines(&dir).iter().map(|v| v["iteration"].as_u64().unwrap()).collect();
    assert_eq!(its, (1..=total as u64).collect::<Vec<_>>(), "{name}: one metrics line per iteration");
    let a = std::fs::read(dir.join("model_latest.safetensors")).unwrap();
    let b = std::fs::read(copy.join("model_latest.safetensors")).unwrap();
    assert!(a == b, "{name}: two resumes from the same checkpoint differ");
    assert!(!dir.join(".lock").exists() && std::fs::read_dir(&dir).unwrap().flatten().all(|e| !e.file_name().to_string_lossy().contains(".tmp")), "{name}: lock or temporary files left behind");
    let _ = std::fs::remove_dir_all(&copy);
    let _ = std::fs::remove_dir_all(&dir);
    clean
}

#[test]
fn training_survives_sigkill_at_random_moments() {
    let t0 = std::time::Instant::now();
    let p = kill_and_resume("pendulum", &["pendulum", "--iterations", "60", "--envs", "16"], 60, 50, 900);
    let c = kill_and_resume("cajun", &["cajun", "--set", "train.iterations=12", "--set", "train.num_envs=16", "--set", "train.ppo.num_steps_per_env=8", "--set", "train.save_interval=2"], 12, 50, 1200);
    eprintln!("clean resumes after SIGKILL: pendulum {p}/50, cajun {c}/50 ({:.0} s)", t0.elapsed().as_secs_f64());
    assert_eq!((p, c), (50, 50));
}

#[test]
fn a_second_run_into_the_same_folder_fails_fast() {
    let dir = tmp("locked");
    let _ = std::fs::remove_dir_all(&dir);
    let mut first = Command::new(env!("CARGO_BIN_EXE_hilo")).args(["train", "pendulum", "--iterations", "100000", "--envs", "16", "--out", dir.to_str().unwrap()]).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let (ok, _, err) = hilo(&["train", "pendulum", "--iterations", "10", "--out", dir.to_str().unwrap(), "--resume"]);
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(!ok && err.contains("in use by another run") && err.contains(".lock"), "{err}");
    // the killed run's lock is stale: a resume takes it over
    let (ok, _, err) = hilo(&["train", "pendulum", "--iterations", "30", "--envs", "16", "--out", dir.to_str().unwrap(), "--resume"]);
    assert!(ok, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_inputs_get_one_line_errors_not_panics_or_silent_output() {
    let cases: [(&[&str], &str); 8] = [
        (&["bench", "dynamics", "--batches", "0"], "--batches 0 is outside"),
        (&["bench", "control", "--samples", "0"], "--samples 0 and --batch 20 must be in"),
        (&["bench", "sim", "--threads", "100000"], "--threads 100000 must be in"),
        (&["export", "mjcf", "--timestep", "NaN", "-o", "/tmp/hilo-nan.xml"], "timestep"),
        (&["train", "pendulum", "--envs", "100000000", "--out", "/tmp/hilo-cli-big"], "--envs in [1, 65536]"),
        (&["train", "velocity-tracking", "--set", "train.ppo.learning_rate=nan", "--out", "/tmp/hilo-cli-nan"], "train.ppo.learning_rate NaN"),
        (&["walk", "--robot", "go2"], "unknown robot 'go2' (choose one of: go1, a1, locoman)"),
        (&["walk", "--terrain", "type = \"gap\"\nwidth = nan"], "terrain.width"),
    ];
    for (args, want) in cases {
        let (ok, _, err) = hilo(args);
        assert!(!ok && err.contains(want) && !err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    }
    assert!(!std::path::Path::new("/tmp/hilo-nan.xml").exists());
    // a walk shorter than the default 2 s settle window is scored after a quarter of its length
    let (ok, out, err) = hilo(&["walk", "--seconds", "1", "--json"]);
    assert!(ok, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(r["speed_rmse"].as_f64().is_some_and(|x| x > 0.0), "{r}");
}

#[test]
fn bench_control_dump_qp_writes_problems_hilo_resolves_to_the_dumped_x() {
    let dir = tmp("qp-dump");
    let (ok, out, err) = hilo(&["bench", "control", "--dump-qp", dir.to_str().unwrap(), "--samples", "1", "--batch", "1", "--warmup", "0", "--json"]);
    assert!(ok, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    let listed = report["qp_dumps"].as_array().expect("qp_dumps listed in the JSON report");
    let names: Vec<&str> = listed.iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["mpc_stand", "mpc_trot", "mpc_pronk", "mpc_bound", "grf_qp", "grf_qp_friction_binding"]);
    assert!(report["mpc_pronk_solve"]["median_us"].as_f64().unwrap() > 0.0 && report["mpc_bound_solve"]["vars"] == 48);
    for name in names {
        let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
        let d: hilo_control::qp::dump::QpDump = serde_json::from_str(&text).unwrap();
        assert_eq!(d.schema, hilo_control::qp::dump::SCHEMA);
        assert!(d.timing.warm_median_us > 0.0 && d.timing.cold_median_us > 0.0, "{name}");
        let b = d.buffers().unwrap();
        let mut s = hilo_control::qp::QpSolver::new(b.n, 0, b.lb.len());
        assert_eq!(s.solve(&b.problem(), &[]), hilo_control::qp::QpStatus::Solved, "{name}");
        // exact parsing (float_roundtrip) gives the very bits hilo solved, hence the very x
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(s.x()), bits(&d.solution.x), "{name}: re-solve of the read-back file differs");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_onnx_detects_the_task_and_writes_the_model_and_exact_reference_actions() {
    use hilo_tasks::run::{Policy, PolicyRunner};
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../checkpoints");
    for (dir, task) in [("versatile_jumping/residual", "versatile-jumping"), ("velocity_tracking/flat", "velocity-tracking")] {
        let ckpt = format!("{root}/{dir}");
        let (model, refj) = (tmp(&format!("{}.onnx", dir.replace('/', "_"))), tmp(&format!("{}.json", dir.replace('/', "_"))));
        let (ok, _, err) = hilo(&["export", "onnx", "--checkpoint", &ckpt, "-o", model.to_str().unwrap(), "--reference-out", refj.to_str().unwrap(), "--reference-samples", "12", "--reference-seed", "7"]);
        assert!(ok, "{dir}: {err}");
        let bytes = std::fs::read(&model).unwrap();
        // ModelProto field 1 (ir_version) = 8 comes first; the metadata names the task and layouts
        assert_eq!(&bytes[..2], [0x08, 0x08], "{dir}");
        let text = String::from_utf8_lossy(&bytes);
        for key in ["hilo_version", "obs_groups", "action_names", "checkpoint", "Gemm"] {
            assert!(text.contains(key), "{dir}: no {key} in the model");
        }
        assert!(text.contains(task), "{dir}: the detected task is recorded");
        let (_, p) = hilo_tasks::registry::detect(std::path::Path::new(&ckpt)).unwrap();
        // the first layer's weights are in the file bit for bit
        let w0: Vec<u8> = match &p.policy {
            Policy::Ppo(ac) => ac.actor.params[..ac.actor.spec.sizes[0] * ac.actor.spec.sizes[1]].iter().flat_map(|x| x.to_le_bytes()).collect(),
            Policy::Es { params, .. } => params[..64].iter().flat_map(|x| x.to_le_bytes()).collect(),
            Policy::Sac(_) => unreachable!("{dir}: no committed SAC checkpoint is exported"),
        };
        assert!(bytes.windows(w0.len()).any(|w| w == w0), "{dir}: first-layer weights not found verbatim");
        // the reference actions are hilo's inference on the reference observations, exactly
        let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&refj).unwrap()).unwrap();
        let rows = |k: &str| -> Vec<f32> { j[k].as_array().unwrap().iter().flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32)).collect() };
        let (obs, act) = (rows("obs"), rows("actions"));
        assert_eq!((j["task"].as_str(), j["obs"].as_array().unwrap().len(), obs.len() % 12), (Some(task), 12, 0));
        assert!(obs.iter().any(|x| x.abs() > 100.0), "{dir}: large-magnitude rows");
        let mut runner = PolicyRunner::new(&p.policy, 12);
        let want = runner.act(&obs, 12);
        assert_eq!(act.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), "{dir}");
    }
    // --task overrides detection, and a wrong one names the checkpoint's config
    let (ok, _, err) = hilo(&["export", "onnx", "--checkpoint", &format!("{root}/cajun/pronk"), "--task", "gait-transition", "-o", tmp("x.onnx").to_str().unwrap()]);
    assert!(!ok && err.contains("gait-transition") && err.contains("env_config"), "{err}");
    let (ok, _, err) = hilo(&["export", "onnx", "--checkpoint", "/nonexistent/ckpt", "-o", tmp("x.onnx").to_str().unwrap()]);
    assert!(!ok && err.contains("/nonexistent/ckpt"), "{err}");
    let (ok, _, err) = hilo(&["export", "onnx", "-o", tmp("x.onnx").to_str().unwrap()]);
    assert!(!ok && err.contains("--checkpoint"), "{err}");
    let (ok, _, err) = hilo(&["export", "urdf", "--checkpoint", &format!("{root}/cajun/pronk")]);
    assert!(!ok && err.contains("export onnx"), "{err}");
}

#[test]
fn semantic_skills_sweep_runs_and_bad_options_are_named() {
    let (ok, out, err) = hilo(&["eval", "semantic-skills", "--set", "sweep=true", "--set", "classes=[\"asphalt\"]", "--set", "speeds=[0.5]", "--set", "trials=1", "--set", "distance=1.5"]);
    assert!(ok, "{err}");
    assert!(out.contains("asphalt") && out.contains("1/1") && out.contains("0.50"), "{out}");
    let (ok, _, err) = hilo(&["eval", "semantic-skills", "--set", "bogus=1"]);
    assert!(!ok && err.contains("bogus") && err.contains("sweep"), "{err}");
    let (ok, _, err) = hilo(&["eval", "semantic-skills", "--set", "sweep=true", "--set", "classes=[\"lava\"]"]);
    assert!(!ok && err.contains("lava") && err.contains("deep_grass"), "{err}");
    let (ok, _, err) = hilo(&["train", "semantic-skills", "--iterations", "3"]);
    assert!(!ok && err.contains("--set"), "{err}");
    let (ok, _, err) = hilo(&["eval", "semantic-skills", "--checkpoint", "/nonexistent/sem"]);
    assert!(!ok && err.contains("/nonexistent/sem"), "{err}");
}

#[test]
fn locoman_eval_runs_a_script_and_the_workspace_and_names_bad_input() {
    let root = env!("CARGO_MANIFEST_DIR");
    let script = format!("{root}/../../configs/locoman/gripper_wave.toml");
    let (ok, out, err) = hilo(&["eval", "locoman", "--json", "--set", &format!("script={script}"), "--set", "table84=false", "--set", "square=false", "--set", "sequence=false", "--set", "bench=false", "--set", "pick=false", "--set", "workspace.samples=3000"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON on stdout");
    let eef = v["script"]["estimator"]["eef_translation_mm"].as_f64().unwrap();
    assert!(eef > 0.0 && eef < 2.0, "scripted gripper MAE {eef} mm");
    let ws = &v["workspace"];
    let (go1, lm) = (ws["go1_foot"]["single_arm"].as_f64().unwrap(), ws["locoman_gripper"]["single_arm"].as_f64().unwrap());
    assert!(go1 > 0.0 && lm > go1, "the manipulator enlarges the workspace: {go1} vs {lm}");
    let (ok, _, err) = hilo(&["eval", "locoman", "--set", "bogus=1"]);
    assert!(!ok && err.contains("bogus") && err.contains("table84"), "{err}");
    let bad = tmp("bad_mode.toml");
    std::fs::write(&bad, "mode = \"handstand\"\n[torso]\nkeyframes = [{ t = 0.0 }, { t = 1.0, pos = [0.0, 0.0, 0.01] }]\n").unwrap();
    let (ok, _, err) = hilo(&["eval", "locoman", "--set", &format!("script={}", bad.display()), "--set", "table84=false"]);
    assert!(!ok && err.contains("handstand") && err.contains("bad_mode.toml"), "{err}");
}
