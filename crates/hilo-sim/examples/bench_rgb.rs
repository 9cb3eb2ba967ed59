//! RGB camera frames per second on a mixed trail: `cargo run --release -p hilo-sim --example bench_rgb -- [frames] [march_growth]`.
//! Prints the median milliseconds of one 48 x 64 frame (render + labels) on one core.
use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_sim::{ColourJitter, RgbCamera, RgbCameraConfig, Terrain, TerrainClass, Trail, TrailSegment};

fn main() {
    let frames: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let segments = TerrainClass::ALL.iter().map(|&class| TrailSegment { class, length: 6.0 }).collect();
    let terrain = Terrain::Trail(Trail { segments, start_x: 0.0, transition: 0.5, seed: 1 });
    let mut cfg = RgbCameraConfig::default();
    if let Some(g) = std::env::args().nth(2).and_then(|s| s.parse().ok()) {
        cfg.march_growth = g;
    }
    let cam = RgbCamera::new(cfg);
    let (mut img, mut lab) = (vec![0.0f32; 3 * cam.pixels()], vec![0u8; cam.pixels()]);
    let mut rng = SplitMix64::new(1);
    let jitter = ColourJitter::sample(&mut rng);
    let mut ms = Vec::with_capacity(frames);
    for k in 0..frames {
        let x = 0.5 + 55.0 * k as f64 / frames as f64;
        let t = std::time::Instant::now();
        cam.render(&terrain, &Vec3::new(x, 0.0, 0.3), &Mat3::identity(), &jitter, Some(&mut rng), &mut img, &mut lab);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    println!("rgb camera {}x{} (march growth {}): median {:.3} ms, p90 {:.3} ms over {frames} frames", cam.config().height, cam.config().width, cam.config().march_growth, ms[frames / 2], ms[frames * 9 / 10]);
}
