//! Semantic locomotion skills (thesis ch.7): the gait selector and the operator by hand, the
//! built-in trails, the safe-speed file, the walker's clock across resets, and a tiny
//! pre-train + fine-tune run that must learn to tell a fast class from a slow one.

use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_sim::{ColourJitter, RgbCamera, Terrain, TerrainClass, Trail, TrailSegment};
use hilo_tasks::semantic::demos::{region_target, Operator, OperatorConfig, SafeSpeeds};
use hilo_tasks::semantic::perception::{fit_head, pretrain, FeatureScale, region_features, region_mask, Features, PerceptionConfig, SpeedModel};
use hilo_tasks::semantic::pipeline::{load_safe, save_safe, trail, TRAILS};
use hilo_tasks::semantic::skill::GaitSelector;
use hilo_tasks::semantic::sweep::{uniform_trail, SweepConfig};
use hilo_tasks::semantic::walker::{SkillWalker, WalkerConfig};
use std::path::Path;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn gait_selector_interpolates_between_the_thesis_boundaries() {
    let g = GaitSelector::THESIS;
    let mid = g.skill(1.0);
    assert!(close(mid.frequency, 3.15, 1e-12) && close(mid.swing_height, 0.14, 1e-12) && close(mid.base_height, 0.28, 1e-12) && mid.speed == 1.0);
    let q = g.skill(0.75);
    assert!(close(q.frequency, 2.8 + 0.25 * 0.7, 1e-12) && close(q.swing_height, 0.16 - 0.25 * 0.04, 1e-12));
    // clamped outside [0.5, 1.5], speed kept
    let lo = g.skill(0.2);
    assert!(close(lo.frequency, 2.8, 1e-12) && lo.speed == 0.2);
    assert!(close(g.skill(3.0).frequency, 3.5, 1e-12));
    // the ablations keep one of the two
    let s = g.skill_with_gait_of(1.4, 1.0);
    assert!(s.speed == 1.4 && close(s.frequency, 3.15, 1e-12));
    // the sweep walks each speed's own gait, or Speed-Only's fixed one with `gait_of`
    let own = SweepConfig::default();
    assert_eq!(own.skill(0.5), g.skill(0.5));
    let fixed = SweepConfig { gait_of: Some(1.0), ..SweepConfig::default() };
    let slow = fixed.skill(0.5);
    assert!(slow.speed == 0.5 && close(slow.frequency, 3.15, 1e-12) && close(slow.swing_height, 0.14, 1e-12) && close(slow.base_height, 0.28, 1e-12));
}

fn two_class_trail() -> Trail {
    Trail { segments: vec![TrailSegment { class: TerrainClass::Asphalt, length: 10.0 }, TrailSegment { class: TerrainClass::Mud, length: 10.0 }], start_x: 0.0, transition: 0.5, seed: 3 }
}

#[test]
fn operator_target_is_the_region_mean_less_the_margin() {
    let t = two_class_trail();
    let safe = SafeSpeeds(vec![(TerrainClass::Asphalt, 1.5), (TerrainClass::Mud, 0.75)]);
    // region 0.5..1.5 m ahead: all asphalt, all mud, and 6 of 11 points on asphalt
    assert!(close(region_target(&t, 2.0, &safe, 0.1, [0.5, 1.5]), 1.4, 1e-12));
    assert!(close(region_target(&t, 14.0, &safe, 0.1, [0.5, 1.5]), 0.65, 1e-12));
    let boundary = t.start_x + 10.0;
    let x = boundary - 1.05; // points at x + 0.5 .. x + 1.5: 0.5 + 0.1 i < 1.05 for i ≤ 5
    let by_hand = (6.0 * 1.5 + 5.0 * 0.75) / 11.0 - 0.1;
    let got = region_target(&t, x, &safe, 0.1, [0.5, 1.5]);
    assert!(close(got, by_hand, 1e-12), "{got} vs {by_hand}");
    // an unswept class falls back to the slowest skill; the range clamps
    assert!(close(region_target(&t, 2.0, &SafeSpeeds(vec![]), 0.0, [0.5, 1.5]), 0.5, 1e-12));
    // first-order lag without noise: one step moves by 1 - exp(-dt/lag) of the gap
    let cfg = OperatorConfig { noise: 0.0, ..OperatorConfig::default() };
    let mut op = Operator::new(cfg.clone(), 1);
    let v = op.command(&t, 2.0, &safe, 1.0 / 3.0);
    let a = 1.0 - (-1.0 / 3.0 / cfg.lag).exp();
    let target = 1.5 - cfg.margin;
    assert!(close(v, 0.5 + a * (target - 0.5), 1e-12), "{v}");
    for _ in 0..60 {
        op.command(&t, 2.0, &safe, 1.0 / 3.0);
    }
    assert!(close(op.command(&t, 2.0, &safe, 1.0 / 3.0), target, 1e-9));
}

#[test]
fn built_in_trails_parse_with_their_lengths_and_held_out_classes() {
    let want = [("mixed_450m", 450.0), ("heldout_400m", 400.0), ("mud_200m", 200.0), ("validation_120m", 120.0)];
    assert_eq!(TRAILS.len(), want.len());
    for (name, len) in want {
        let t = trail(name).unwrap();
        assert!(close(t.length(), len, 1e-9), "{name}: {} m", t.length());
    }
    let mixed = trail("mixed_450m").unwrap();
    assert!(mixed.segments.iter().all(|s| !s.class.held_out()), "Table 7.1's trail uses training classes only");
    let held = trail("heldout_400m").unwrap();
    assert!(held.segments.iter().any(|s| s.class.held_out()));
    let e = trail("no_such_trail").unwrap_err().to_string();
    assert!(e.contains("no_such_trail") && e.contains("mixed_450m"), "{e}");
}

#[test]
fn safe_speeds_round_trip_and_unknown_classes_are_named() {
    let s = SafeSpeeds(vec![(TerrainClass::Asphalt, 1.5), (TerrainClass::DeepGrass, 0.75)]);
    let back = load_safe(&save_safe(&s), Path::new("x.toml")).unwrap();
    assert!(close(back.of(TerrainClass::Asphalt), 1.5, 0.0) && close(back.of(TerrainClass::DeepGrass), 0.75, 0.0));
    let e = load_safe("[safe_max]\nlava = 1.0\n", Path::new("bad.toml")).unwrap_err().to_string();
    assert!(e.contains("bad.toml") && e.contains("lava"), "{e}");
}

#[test]
fn walker_clock_runs_on_across_a_reset() {
    let t = uniform_trail(TerrainClass::Asphalt, 1);
    let mut w = SkillWalker::new(&WalkerConfig::default(), &t, 0.0, 1).unwrap();
    w.set_skill(GaitSelector::THESIS.skill(0.5));
    assert!(w.walk(0.3, |_| {}).is_none());
    let before = w.time();
    assert!(close(before, 0.3, 1e-6), "{before}");
    w.reset_at(w.position().x).unwrap();
    assert!(w.time() >= before, "a reset must not rewind the run's clock ({} < {before})", w.time());
    assert!(w.walk(0.2, |_| {}).is_none());
    assert!(close(w.time() - before, 0.2, 0.01), "{}", w.time());
}

/// Frames of a uniform trail from the level base at the nominal height, a few x and colour draws.
fn frames(cfg: &PerceptionConfig, class: TerrainClass, n: usize, seed: u64) -> (Vec<f32>, Vec<u8>) {
    let cam = RgbCamera::new(cfg.camera);
    let px = cam.pixels();
    let terrain = Terrain::Trail(uniform_trail(class, seed));
    let mut rng = SplitMix64::new(seed);
    let (mut img, mut lab) = (vec![0.0f32; n * 3 * px], vec![0u8; n * px]);
    for k in 0..n {
        let x = 3.0 + 1.7 * k as f64;
        let jitter = ColourJitter::sample(&mut rng);
        let p = Vec3::new(x, 0.0, terrain.height(x, 0.0) + cfg.nominal_height);
        cam.render(&terrain, &p, &Mat3::identity(), &jitter, Some(&mut rng), &mut img[k * 3 * px..(k + 1) * 3 * px], &mut lab[k * px..(k + 1) * px]);
    }
    (img, lab)
}

#[test]
fn speed_model_learns_a_fast_and_a_slow_class() {
    // Adam moves a weight by about lr per step: the head needs ~1 000 steps to reach 1.4 m/s
    let cfg = PerceptionConfig { pretrain_epochs: 4, finetune_epochs: 100, finetune_batch: 4, ..PerceptionConfig::default() };
    let mut images = Vec::new();
    let mut labels = Vec::new();
    let mut speeds = Vec::new();
    for (k, (class, v)) in [(TerrainClass::Asphalt, 1.4f32), (TerrainClass::DeepGrass, 0.6)].into_iter().enumerate() {
        let (i, l) = frames(&cfg, class, 24, 10 + k as u64);
        images.extend(i);
        labels.extend(l);
        speeds.extend(std::iter::repeat_n(v, 24));
    }
    // interleave so that pre-training's held-out tail holds both classes
    let px = cfg.camera.height * cfg.camera.width;
    let order: Vec<usize> = (0..48).map(|i| if i % 2 == 0 { i / 2 } else { 24 + i / 2 }).collect();
    let img: Vec<f32> = order.iter().flat_map(|&i| images[i * 3 * px..(i + 1) * 3 * px].to_vec()).collect();
    let lab: Vec<u8> = order.iter().flat_map(|&i| labels[i * px..(i + 1) * px].to_vec()).collect();
    let spd: Vec<f32> = order.iter().map(|&i| speeds[i]).collect();
    let (net, log) = pretrain(&cfg, &img, &lab, |_| {});
    assert!(log.last().unwrap().loss < log[0].loss, "pre-training loss did not fall: {:?}", log.iter().map(|e| e.loss).collect::<Vec<_>>());
    let mask = region_mask(&cfg);
    assert!(mask.len() > 20, "region mask has {} pixels", mask.len());
    let (mut f, d) = region_features(&net, &img, &mask, Features::Hidden);
    let scale = FeatureScale::fit(&f, d, mask.len());
    scale.apply(&mut f, mask.len());
    let (head, ft) = fit_head(&cfg, &f, d, mask.len(), &spd, None, 5);
    assert!(ft.last().unwrap().train_loss < 0.02, "fine-tune MSE {:?}", ft.last());
    let model = SpeedModel { net, head, features: Features::Hidden, mask, camera: cfg.camera, scale: Some(scale) };
    // fresh frames (other x, other colour draws)
    let mut ws = model.workspace();
    for (class, want, seed) in [(TerrainClass::Asphalt, 1.4, 90u64), (TerrainClass::DeepGrass, 0.6, 91)] {
        let (i, _) = frames(&cfg, class, 4, seed);
        let mean = (0..4).map(|k| model.predict(&i[k * 3 * px..(k + 1) * 3 * px], &mut ws) as f64).sum::<f64>() / 4.0;
        assert!(close(mean, want, 0.2), "{class:?}: predicted {mean:.3} m/s, want {want}");
    }
    // the saved model predicts the same
    let dir = std::env::temp_dir().join(format!("hilo_semantic_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    model.save(&dir.join("m")).unwrap();
    let back = SpeedModel::load(&dir.join("m")).unwrap();
    let (i, _) = frames(&cfg, TerrainClass::Asphalt, 1, 7);
    let mut ws2 = back.workspace();
    assert_eq!(model.predict(&i, &mut ws), back.predict(&i, &mut ws2));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn feature_scale_standardises_each_channel() {
    // [n = 2, d = 2, m = 2]: channel 0 holds 1, 3, 5, 7 (mean 4, std sqrt(5)); channel 1 is constant 2
    let f = [1.0f32, 3.0, 2.0, 2.0, 5.0, 7.0, 2.0, 2.0];
    let s = FeatureScale::fit(&f, 2, 2);
    assert!((s.mean[0] - 4.0).abs() < 1e-6 && (s.std[0] - 5.0f32.sqrt()).abs() < 1e-6, "{s:?}");
    assert!((s.mean[1] - 2.0).abs() < 1e-6 && s.std[1] == 1e-6, "a constant channel keeps the floor std: {s:?}");
    let mut g = f;
    s.apply(&mut g, 2);
    assert!((g[0] + 3.0 / 5.0f32.sqrt()).abs() < 1e-6 && (g[5] - 3.0 / 5.0f32.sqrt()).abs() < 1e-6 && g[2] == 0.0, "{g:?}");
}

#[test]
fn session_lighting_draws_inside_its_range_and_names_bad_keys() {
    let l = hilo_tasks::semantic::demos::SessionLighting::default();
    assert!(l.validate("demos.lighting").is_ok());
    let mut rng = SplitMix64::new(3);
    for _ in 0..100 {
        let j = l.sample(&mut rng);
        assert!((0.95..=1.05).contains(&j.brightness) && j.channel.iter().all(|c| (0.98..=1.02).contains(c)), "{j:?}");
    }
    let bad = hilo_tasks::semantic::demos::SessionLighting { brightness: [1.2, 1.0], white_balance: 0.0 };
    let e = bad.validate("demos.lighting").unwrap_err().to_string();
    assert!(e.contains("demos.lighting") && e.contains("1.2"), "{e}");
}
