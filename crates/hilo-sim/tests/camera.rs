//! The exact ray cast against marching, and the depth camera against hand geometry.

use hilo_model::config::SplitMix64;
use hilo_model::spatial::{Mat3, Vec3};
use hilo_sim::{DepthCamera, DepthCameraConfig, DepthHistory, Terrain};

fn step_terrains() -> Vec<Terrain> {
    vec![
        Terrain::Stairs { step_height: 0.15, step_depth: 0.3, start_x: 0.7, num_steps: 8 },
        Terrain::PlankStairs { step_height: 0.15, step_depth: 0.33, gap: 0.05, start_x: 0.6, num_steps: 6 },
        Terrain::PyramidStairs { step_height: 0.12, step_depth: 0.27, platform: 0.6, num_steps: 6 },
        Terrain::PyramidStairs { step_height: -0.1, step_depth: 0.31, platform: 0.8, num_steps: 6 },
        Terrain::SteppingStones { stone_size: 0.45, gap: 0.3, start_x: 0.5, length: 4.0, depth: 0.4 },
        Terrain::Gap { start_x: 0.9, width: 0.6, depth: 0.4 },
        Terrain::Pit { start_x: 0.6, length: 0.8, depth: 0.3 },
        Terrain::StepUp { start_x: 1.1, height: 0.45 },
        Terrain::Flat { height: -0.2 },
        Terrain::Incline { angle: 0.2 },
    ]
}

/// On every piecewise-flat terrain the exact cell walk finds the first hit: the ray is above the
/// ground at 1 mm samples before it, its point is on a top (z = h just before) or a face (h
/// jumps across it), it is never later than fine marching's hit (1 mm steps, bisected), and
/// where marching finds none, neither does it (marching can only step over slivers, never
/// invent a hit).
#[test]
fn exact_raycast_matches_fine_marching() {
    let mut rng = SplitMix64::new(7);
    for t in step_terrains() {
        let (mut hits, mut agree) = (0, 0);
        for _ in 0..400 {
            let o = Vec3::new(rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(0.3, 0.9));
            let d = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 0.1)).normalize();
            let above = |s: f64| {
                let p = o + d * s;
                p.z - t.height(p.x, p.y)
            };
            if above(0.0) <= 0.0 {
                // an origin inside the ground hits at 0 in both
                assert_eq!(t.raycast_exact(&o, &d, 3.0), Ok(Some(0.0)));
                continue;
            }
            let exact = t.raycast_exact(&o, &d, 3.0).expect("exact on this terrain");
            let marched = t.raycast_marching(&o, &d, 3.0, 1e-3);
            match exact {
                Some(a) => {
                    hits += 1;
                    let mut s = 0.0;
                    while s < a - 1e-6 {
                        assert!(above(s) > -1e-9, "{t:?} o {o:?} d {d:?}: below ground at {s} before the hit {a}");
                        s += 1e-3;
                    }
                    let p = o + d * a;
                    let (before, after) = (o + d * (a - 1e-7), o + d * (a + 1e-7));
                    let on_top = (p.z - t.height(before.x, before.y)).abs() < 1e-6;
                    let on_face = p.z < t.height(after.x, after.y) + 1e-9 && p.z >= t.height(before.x, before.y) - 1e-6;
                    assert!(on_top || on_face, "{t:?} o {o:?} d {d:?}: hit {a} at {p:?} is on no surface");
                    let m = marched.expect("marching hits too where the exact cast hits");
                    assert!(a <= m + 2e-3, "{t:?}: exact {a} later than marched {m}");
                    agree += usize::from((a - m).abs() < 2e-3);
                }
                None => assert!(marched.is_none(), "{t:?} o {o:?} d {d:?}: marched hit {marched:?}, exact none"),
            }
        }
        assert!(hits > 100 && agree * 100 >= hits * 97, "{t:?}: {hits} hits, {agree} within 2 mm of marching");
    }
}

/// Over flat ground every pixel's depth is the distance along the optical axis to its ray's
/// hit on the plane, the image's vertical extent is the configured field of view, and a step
/// ahead shortens the rows that see its face.
#[test]
fn depth_camera_geometry_on_flat_ground_and_a_step() {
    let cfg = DepthCameraConfig::default();
    let cam = DepthCamera::new(cfg);
    assert_eq!((cfg.height, cfg.width, cam.len()), (48, 16, 48 * 16));
    let (pos, rot) = (Vec3::new(0.0, 0.0, 0.3), Mat3::identity());
    let mut img = vec![0.0f32; cam.len()];
    cam.render(&Terrain::Flat { height: 0.0 }, &pos, &rot, None, &mut img);
    let origin = pos + Vec3::from(cfg.mount);
    let (sp, cp) = cfg.pitch.sin_cos();
    let axis = Vec3::new(cp, 0.0, -sp);
    let tv = (cfg.fov_vertical_deg.to_radians() / 2.0).tan();
    let th = (cfg.fov_horizontal_deg.to_radians() / 2.0).tan();
    for r in 0..cfg.height {
        for c in 0..cfg.width {
            // the pixel centre on the image plane at unit distance, built independently
            let v = tv * (1.0 - 2.0 * (r as f64 + 0.5) / cfg.height as f64);
            let u = th * (1.0 - 2.0 * (c as f64 + 0.5) / cfg.width as f64);
            let d = (axis + Vec3::y() * u + Vec3::new(sp, 0.0, cp) * v).normalize();
            let t = -origin.z / d.z;
            let depth = (d * t).dot(&axis).min(cfg.far);
            let got = img[r * cfg.width + c] as f64;
            assert!((got - depth).abs() < 1e-5, "pixel ({r}, {c}): {got} vs {depth}");
        }
    }
    // top rows look farther than bottom rows; nothing beyond the far plane
    assert!(img[0] > img[(cfg.height - 1) * cfg.width] && img.iter().all(|x| *x <= 3.0));
    let mut step = vec![0.0f32; cam.len()];
    cam.render(&Terrain::StepUp { start_x: 0.8, height: 0.3 }, &pos, &rot, None, &mut step);
    let shorter = (0..cam.len()).filter(|&k| step[k] < img[k] - 0.05).count();
    assert!(shorter > cam.len() / 4, "a 0.3 m step 0.5 m ahead shortens {shorter} pixels");
    // noise and dropout change the image, deterministically in the seed
    let noisy = DepthCamera::new(DepthCameraConfig { noise_std: 0.01, dropout: 0.05, ..cfg });
    let (mut a, mut b) = (vec![0.0f32; cam.len()], vec![0.0f32; cam.len()]);
    noisy.render(&Terrain::Flat { height: 0.0 }, &pos, &rot, Some(&mut SplitMix64::new(3)), &mut a);
    noisy.render(&Terrain::Flat { height: 0.0 }, &pos, &rot, Some(&mut SplitMix64::new(3)), &mut b);
    assert_eq!(a, b);
    let near = img.iter().filter(|x| **x < 3.0).count();
    let dropped = (0..cam.len()).filter(|&k| img[k] < 3.0 && a[k] == 3.0).count();
    assert!(near > 300 && (dropped as f64 - 0.05 * near as f64).abs() < 0.03 * near as f64, "{dropped} of {near} pixels dropped at 5 %");
}

#[test]
fn depth_history_returns_the_frame_delay_renders_back() {
    let mut h = DepthHistory::new(2, 7);
    assert!(h.delayed(0).is_none());
    for k in 0..10 {
        h.push_slot().fill(k as f32);
    }
    assert_eq!(h.delayed(0).unwrap(), &[9.0, 9.0]);
    assert_eq!(h.delayed(5).unwrap(), &[4.0, 4.0]);
    assert_eq!(h.delayed(50).unwrap(), &[3.0, 3.0]);
    h.clear();
    h.push_slot().fill(1.0);
    assert_eq!(h.delayed(4).unwrap(), &[1.0, 1.0]);
}

/// Rendering (exact casts on every step terrain, noise on) and the latency ring allocate nothing.
#[test]
fn rendering_does_not_allocate() {
    let cam = DepthCamera::new(DepthCameraConfig { noise_std: 0.01, dropout: 0.01, ..DepthCameraConfig::default() });
    let mut img = vec![0.0f32; cam.len()];
    let mut ring = DepthHistory::new(cam.len(), 7);
    let mut rng = SplitMix64::new(1);
    let terrains = step_terrains();
    let n = crate::alloc_counter::allocations(|| {
        for t in &terrains {
            cam.render(t, &Vec3::new(0.2, 0.1, 0.3), &Mat3::identity(), Some(&mut rng), &mut img);
            cam.render(t, &Vec3::new(0.2, 0.1, 0.3), &Mat3::identity(), None, ring.push_slot());
            assert!(ring.delayed(3).is_some());
        }
    });
    assert_eq!(n, 0);
}
