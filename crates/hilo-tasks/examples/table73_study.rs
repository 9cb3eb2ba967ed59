//! Table 7.3 study: which speed-head settings generalise to the validation trail.
//!
//! `cargo run --release -p hilo-tasks --example table73_study -- CACHE [coarse] [fixed_light]`
//! pre-trains once and records the demonstrations once (cached under CACHE), then fits the
//! head on the hidden layer and on the labels with several regularisations, two seeds each,
//! and prints the validation MSE ((m/s)²) of each.

use hilo_learn::nn::segnet::SpeedHead;
use hilo_tasks::semantic::demos::{record, DemoConfig, DemoSet};
use hilo_tasks::semantic::perception::{fit_head, head_loss, FeatureScale, pixel_accuracy, pretrain, pretrain_label, random_trail, region_features, region_mask, render_labelled, Features, PerceptionConfig, SpeedModel};
use hilo_tasks::semantic::pipeline::{load_safe, trail};
use hilo_tasks::semantic::{GaitSelector, WalkerConfig};
use hilo_sim::TerrainClass;
use rayon::prelude::*;
use std::path::Path;

fn save_f32(p: &Path, v: &[f32]) {
    std::fs::write(p, v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
}
fn load_f32(p: &Path) -> Option<Vec<f32>> {
    let b = std::fs::read(p).ok()?;
    Some(b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cache = Path::new(&args[1]);
    let coarse = args.iter().any(|a| a == "coarse");
    let fixed_light = args.iter().any(|a| a == "fixed_light");
    std::fs::create_dir_all(cache).unwrap();
    let p = PerceptionConfig { coarse_labels: coarse, ..PerceptionConfig::default() };
    let mut demos_cfg = DemoConfig::default();
    if fixed_light {
        demos_cfg.lighting.brightness = [1.0, 1.0];
        demos_cfg.lighting.white_balance = 0.0;
    }
    let safe = load_safe(&std::fs::read_to_string("checkpoints/semantic_skills/safe_speeds.toml").unwrap(), Path::new("safe")).unwrap();
    let net_stem = cache.join("net");
    let mask = region_mask(&p);
    let net = match SpeedModel::load(&net_stem) {
        Ok(m) => m.net,
        Err(_) => {
            let (images, labels) = render_labelled(&p, p.pretrain_images, p.seed ^ 0x1234);
            let (net, ep) = pretrain(&p, &images, &labels, |e| eprintln!("pretrain {} acc {:.3}", e.epoch, e.accuracy));
            let _ = ep;
            let mut rng = hilo_learn::rng::Rng::new(0);
            SpeedModel { net: net.clone(), head: SpeedHead::new(1, 1, &mut rng), features: Features::Hidden, mask: mask.clone(), camera: p.camera, scale: None }.save(&net_stem).unwrap();
            net
        }
    };
    let load_set = |name: &str| -> Option<DemoSet> {
        Some(DemoSet { images: load_f32(&cache.join(format!("{name}_img")))?, speeds: load_f32(&cache.join(format!("{name}_spd")))?, labels: std::fs::read(cache.join(format!("{name}_lab"))).ok()?, ..DemoSet::default() })
    };
    let (demos, val) = match (load_set("demos"), load_set("val")) {
        (Some(d), Some(v)) => (d, v),
        _ => {
            let w = WalkerConfig::default();
            let trails: Vec<_> = (0..demos_cfg.trails).map(|k| random_trail(&TerrainClass::TRAINING, 600.0, demos_cfg.seed.wrapping_mul(1000).wrapping_add(k as u64))).collect();
            let d = record(&demos_cfg, &trails, &safe, &p, &w, &GaitSelector::THESIS).unwrap();
            let vc = DemoConfig { minutes: 5.0, trails: 1, seed: demos_cfg.seed ^ 0x7A11, ..demos_cfg.clone() };
            let v = record(&vc, &[trail("validation_120m").unwrap()], &safe, &p, &w, &GaitSelector::THESIS).unwrap();
            for (n, s) in [("demos", &d), ("val", &v)] {
                save_f32(&cache.join(format!("{n}_img")), &s.images);
                save_f32(&cache.join(format!("{n}_spd")), &s.speeds);
                std::fs::write(cache.join(format!("{n}_lab")), &s.labels).unwrap();
            }
            (d, v)
        }
    };
    let vl: Vec<u8> = val.labels.iter().map(|&l| if coarse { pretrain_label(l) } else { l }).collect();
    println!("robot-frame pixel accuracy {:.3}; {} demo frames, {} val frames", pixel_accuracy(&net, &val.images, &vl), demos.speeds.len(), val.speeds.len());
    let m = mask.len();
    for kind in [Features::Labels, Features::Hidden] {
        let (f, d) = region_features(&net, &demos.images, &mask, kind);
        let (fv, _) = region_features(&net, &val.images, &mask, kind);
        // per-channel standardisation by the demonstrations' statistics
        let scale = FeatureScale::fit(&f, d, m);
        let (mut fs, mut fvs) = (f.clone(), fv.clone());
        scale.apply(&mut fs, m);
        scale.apply(&mut fvs, m);
        let (fs, fvs) = (&fs, &fvs);
        let variants: Vec<(&str, PerceptionConfig)> = vec![
            ("base", p.clone()),
            ("wd0.1", PerceptionConfig { head_weight_decay: 0.1, ..p.clone() }),
            ("wd1", PerceptionConfig { head_weight_decay: 1.0, ..p.clone() }),
            ("h4", PerceptionConfig { head_hidden: 4, ..p.clone() }),
            ("ep15", PerceptionConfig { finetune_epochs: 15, ..p.clone() }),
            ("lr3e-4", PerceptionConfig { lr: 3e-4, ..p.clone() }),
            ("h1", PerceptionConfig { head_hidden: 1, ..p.clone() }),
            ("std", p.clone()),
            ("std_wd0.1", PerceptionConfig { head_weight_decay: 0.1, ..p.clone() }),
            ("std_h4", PerceptionConfig { head_hidden: 4, ..p.clone() }),
            ("std_h8", PerceptionConfig { head_hidden: 8, ..p.clone() }),
            ("h4_wd1", PerceptionConfig { head_hidden: 4, head_weight_decay: 1.0, ..p.clone() }),
        ];
        let variants: Vec<(String, PerceptionConfig, u64)> = variants.into_iter().flat_map(|(n, c)| [101u64, 102, 103].map(|s| (format!("{n}#{s}"), c.clone(), s))).collect();
        let only: Vec<String> = std::env::var("VARIANTS").map(|v| v.split(',').map(String::from).collect()).unwrap_or_default();
        let lines: Vec<String> = variants
            .into_par_iter()
            .filter(|(name, _, _)| only.is_empty() || only.iter().any(|o| *o == format!("{kind:?}:{}", name.split('#').next().unwrap_or(""))))
            .map(|(name, cfg, seed)| {
                let (f, fv) = if name.starts_with("std") { (fs.as_slice(), fvs.as_slice()) } else { (f.as_slice(), fv.as_slice()) };
                let (head, log) = fit_head(&cfg, f, d, m, &demos.speeds, Some((fv, &val.speeds)), seed);
                let tr = log.last().map_or(f32::NAN, |e| e.train_loss);
                let best = log.iter().map(|e| e.val_loss).fold(f32::INFINITY, f32::min);
                let curve: Vec<String> = log.iter().step_by(10).map(|e| format!("{:.4}", e.val_loss)).collect();
                format!("{kind:?} {name}: val {:.4} (train {:.4}, best epoch {:.4}) curve {}", head_loss(&head, &fv, d, m, &val.speeds), tr, best, curve.join(" "))
            })
            .collect();
        for l in lines {
            println!("{l}");
        }
    }

}
