//! The RGB camera: labels against the class at the ground point found independently, sky above
//! the horizon, colour statistics of a uniform region, no allocation per frame.

use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_sim::{ColourJitter, RgbCamera, RgbCameraConfig, Terrain, TerrainClass, Trail, TrailSegment, SKY};

fn trail() -> Trail {
    let seg = |class, length| TrailSegment { class, length };
    Trail { segments: vec![seg(TerrainClass::Asphalt, 1.2), seg(TerrainClass::DeepGrass, 1.0), seg(TerrainClass::Mud, 1.5), seg(TerrainClass::Gravel, 20.0)], start_x: 0.0, transition: 0.4, seed: 4 }
}

/// Every ground pixel's label is the class of the trail at the point its ray hits (outside the
/// ragged transitions, where either neighbour may be drawn); pixels whose ray points above the
/// horizon are sky, and a level camera 0.3 m up sees ground in its lower rows.
#[test]
fn labels_match_the_ground_point() {
    let tr = trail();
    let terrain = Terrain::Trail(tr.clone());
    let cam = RgbCamera::new(RgbCameraConfig::default());
    let (h, w) = (cam.config().height, cam.config().width);
    let mut image = vec![0.0; 3 * h * w];
    let mut labels = vec![0u8; h * w];
    let pos = Vec3::new(0.2, 0.0, 0.3);
    let rot = Mat3::identity();
    cam.render(&terrain, &pos, &rot, &ColourJitter::NONE, None, &mut image, &mut labels);
    let (mut ground, mut checked) = (0, 0);
    let boundaries = [1.2, 2.2, 3.7];
    for r in 0..h {
        for c in 0..w {
            let label = labels[r * w + c];
            match cam.ground_point(&terrain, &pos, &rot, r, c) {
                None => assert_eq!(label, SKY, "pixel ({r}, {c}) misses the ground but is labelled {label}"),
                Some(p) => {
                    ground += 1;
                    // the hit is bisected to 0.1 mm along the ray
                    assert!((p.z - terrain.visible_height(p.x, p.y)).abs() < 1e-4);
                    if boundaries.iter().all(|b| (p.x - b).abs() > 0.21) {
                        assert_eq!(label as usize, tr.class_at(p.x).index(), "pixel ({r}, {c}) at x = {:.2}", p.x);
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(ground > h * w / 2 && ground < h * w, "ground pixels {ground} of {}", h * w);
    assert!(checked > ground / 2, "checked {checked}");
    // the top row looks 0.35 rad down minus half the vertical fov (≈ 27.5°): above the horizon
    assert!(labels[..w].iter().all(|&l| l == SKY));
    assert!(labels[(h - 1) * w..].iter().all(|&l| l == TerrainClass::Asphalt.index() as u8));
    // all four classes appear
    for class in [TerrainClass::Asphalt, TerrainClass::DeepGrass, TerrainClass::Mud, TerrainClass::Gravel] {
        assert!(labels.contains(&(class.index() as u8)), "{class:?} not in the image");
    }
    assert!(image.iter().all(|v| (0.0..=1.0).contains(v)));
}

/// Pixels of one class average near its colour (shading ≥ 0.6 and mild haze up close), grass is
/// greener than asphalt, and jitter changes the brightness by its gain.
#[test]
fn colours_follow_the_class() {
    let cam = RgbCamera::new(RgbCameraConfig::default());
    let n = cam.pixels();
    let mean_rgb = |class: TerrainClass, jitter: &ColourJitter| {
        let t = Terrain::Trail(Trail { segments: vec![TrailSegment { class, length: 100.0 }], start_x: -50.0, transition: 0.5, seed: 2 });
        let (mut image, mut labels) = (vec![0.0; 3 * n], vec![0u8; n]);
        cam.render(&t, &Vec3::new(0.0, 0.0, 0.3), &Mat3::identity(), jitter, None, &mut image, &mut labels);
        let idx: Vec<usize> = (0..n).filter(|&i| labels[i] != SKY).collect();
        let m = |k: usize| idx.iter().map(|&i| image[k * n + i] as f64).sum::<f64>() / idx.len() as f64;
        [m(0), m(1), m(2)]
    };
    let asphalt = mean_rgb(TerrainClass::Asphalt, &ColourJitter::NONE);
    let grass = mean_rgb(TerrainClass::ShallowGrass, &ColourJitter::NONE);
    let c = TerrainClass::Asphalt.material().colour;
    for k in 0..3 {
        assert!(asphalt[k] > 0.6 * c[k] as f64 - 0.02 && asphalt[k] < c[k] as f64 * 1.1 + 0.05, "asphalt channel {k}: {} vs {}", asphalt[k], c[k]);
    }
    assert!(grass[1] > grass[0] + 0.1 && grass[1] > grass[2] + 0.1, "grass {grass:?}");
    let bright = mean_rgb(TerrainClass::Asphalt, &ColourJitter { brightness: 1.2, channel: [1.0; 3], noise: 0.0 });
    assert!((bright[0] / asphalt[0] - 1.2).abs() < 0.02, "{bright:?} vs {asphalt:?}");
    let mut rng = SplitMix64::new(1);
    let j = ColourJitter::sample(&mut rng);
    assert!(j.brightness >= 0.75 && j.brightness <= 1.25);
}

#[test]
fn rgb_render_allocates_nothing() {
    let terrain = Terrain::Trail(trail());
    let cam = RgbCamera::new(RgbCameraConfig::default());
    let n = cam.pixels();
    let (mut image, mut labels) = (vec![0.0; 3 * n], vec![0u8; n]);
    let mut rng = SplitMix64::new(3);
    let j = ColourJitter::sample(&mut rng);
    let pos = Vec3::new(0.5, 0.1, 0.3);
    let n_alloc = crate::alloc_counter::allocations(|| cam.render(&terrain, &pos, &Mat3::identity(), &j, Some(&mut rng), &mut image, &mut labels));
    assert_eq!(n_alloc, 0);
    assert!(RgbCameraConfig { width: 0, ..RgbCameraConfig::default() }.validate().is_err());
}
