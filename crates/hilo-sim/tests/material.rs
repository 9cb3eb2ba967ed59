//! Trails and materials: the height function against finite differences and its bounds, TOML
//! and validation, per-material friction in the contacts, and the drag layer against an
//! independent computation of the force it must apply (momentum change in free space).

use hilo_model::config::{integrate, SplitMix64};
use hilo_model::spatial::Vec3;
use hilo_model::{centroidal, forward_kinematics, Data, Shape};
use hilo_sim::{MotorCommand, SimConfig, Terrain, TerrainClass, Trail, TrailSegment, World};

fn mixed_trail() -> Trail {
    let seg = |class, length| TrailSegment { class, length };
    Trail {
        segments: vec![seg(TerrainClass::Asphalt, 2.0), seg(TerrainClass::Rock, 2.0), seg(TerrainClass::DeepGrass, 1.5), seg(TerrainClass::Mud, 2.0), seg(TerrainClass::Pebbles, 2.0)],
        start_x: -1.0,
        transition: 0.6,
        seed: 3,
    }
}

/// The gradient is the derivative of the height (central differences, across transitions too),
/// the height stays inside the advertised bounds, and the blend is continuous at boundaries.
#[test]
fn trail_height_gradient_and_bounds() {
    let trail = mixed_trail();
    let t = Terrain::Trail(trail.clone());
    let (lo, hi) = trail.height_bounds();
    let mut rng = SplitMix64::new(11);
    let e = 1e-6;
    for _ in 0..4000 {
        let (x, y) = (rng.uniform(-2.0, 10.0), rng.uniform(-2.0, 2.0));
        let (h, gx, gy) = t.height_gradient(x, y);
        assert!(h >= lo - 1e-12 && h <= hi + 1e-12, "height {h} at ({x}, {y}) outside [{lo}, {hi}]");
        let fx = (t.height(x + e, y) - t.height(x - e, y)) / (2.0 * e);
        let fy = (t.height(x, y + e) - t.height(x, y - e)) / (2.0 * e);
        assert!((fx - gx).abs() < 1e-5 && (fy - gy).abs() < 1e-5, "gradient ({gx}, {gy}) vs FD ({fx}, {fy}) at ({x}, {y})");
    }
    // boundaries at x = 1, 3, 4.5, 6.5: no jump across them
    for b in [1.0, 3.0, 4.5, 6.5] {
        let (a, c) = (t.height(b - 1e-9, 0.3), t.height(b + 1e-9, 0.3));
        assert!((a - c).abs() < 1e-7, "height jumps at x = {b}: {a} vs {c}");
    }
    // rock is rougher than asphalt: height spread over a 2 m stretch
    let spread = |x0: f64| {
        let hs: Vec<f64> = (0..400).map(|i| t.height(x0 + 0.004 * i as f64, 0.1 * i as f64 % 1.0)).collect();
        hs.iter().cloned().fold(f64::MIN, f64::max) - hs.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(spread(-0.9) < 0.004 && spread(1.4) > 0.03, "asphalt {} rock {}", spread(-0.9), spread(1.4));
    assert_eq!(trail.class_at(0.0), TerrainClass::Asphalt);
    assert_eq!(trail.class_at(2.0), TerrainClass::Rock);
    assert_eq!(trail.class_at(5.0), TerrainClass::Mud);
    assert_eq!(trail.class_at(100.0), TerrainClass::Pebbles);
    // properties blend continuously: halfway through the asphalt→rock transition
    let mid = trail.properties(1.0).friction;
    let (fa, fr) = (TerrainClass::Asphalt.material().friction, TerrainClass::Rock.material().friction);
    assert!((mid - 0.5 * (fa + fr)).abs() < 1e-9, "{mid}");
    // the visible surface of mud is its sinkage above the firm ground
    assert!((t.visible_height(5.5, 0.0) - t.height(5.5, 0.0) - TerrainClass::Mud.material().sinkage).abs() < 1e-12);
}

/// Ray casts on a trail (bounded marching) land on the surface.
#[test]
fn trail_raycast_hits_surface() {
    let t = Terrain::Trail(mixed_trail());
    let mut rng = SplitMix64::new(5);
    for _ in 0..300 {
        let o = Vec3::new(rng.uniform(-1.0, 7.0), rng.uniform(-1.0, 1.0), 0.4);
        let d = Vec3::new(rng.uniform(0.2, 1.0), rng.uniform(-0.3, 0.3), -rng.uniform(0.2, 1.0)).normalize();
        let hit = t.raycast(&o, &d, 5.0, 0.01).expect("a downward ray hits the trail");
        let p = o + d * hit;
        assert!((p.z - t.height(p.x, p.y)).abs() < 1e-6, "hit {p:?} is off the surface");
        // nothing earlier: the ray is above the ground at 5 mm samples before the hit
        let mut s = 0.0;
        while s < hit - 0.005 {
            let q = o + d * s;
            assert!(q.z > t.height(q.x, q.y), "ray below the ground at {s} before the hit at {hit}");
            s += 0.005;
        }
    }
}

#[test]
fn trail_toml_and_validation() {
    let t = Terrain::from_toml("type = \"trail\"\nseed = 2\nsegments = [{ class = \"gravel\", length = 3.0 }, { class = \"shallow_grass\", length = 4.0 }]").unwrap();
    let Terrain::Trail(trail) = t else { panic!("not a trail") };
    assert_eq!(trail.segments.len(), 2);
    assert_eq!(trail.segments[1].class, TerrainClass::ShallowGrass);
    assert_eq!(trail.transition, 0.5);
    let bad = Terrain::from_toml("type = \"trail\"\nsegments = [{ class = \"gravel\", length = 0.1 }]").unwrap_err().to_string();
    assert!(bad.contains("segments[0].length"), "{bad}");
    let unknown = Terrain::from_toml("type = \"trail\"\nsegments = [{ class = \"lava\", length = 3.0 }]").unwrap_err().to_string();
    assert!(unknown.contains("lava") || unknown.contains("variant"), "{unknown}");
    let empty = Terrain::from_toml("type = \"trail\"\nsegments = []").unwrap_err().to_string();
    assert!(empty.contains("segments"), "{empty}");
    for c in TerrainClass::ALL {
        assert_eq!(TerrainClass::by_name(c.name()), Some(c));
        assert_eq!(TerrainClass::from_index(c.index()), Some(c));
    }
}

fn one_class(class: TerrainClass) -> Terrain {
    Terrain::Trail(Trail { segments: vec![TrailSegment { class, length: 100.0 }], start_x: -50.0, transition: 0.5, seed: 1 })
}

/// A robot standing on mud has contacts with mud's friction, on asphalt asphalt's, scaled by the
/// randomisation's friction scale.
#[test]
fn contacts_take_the_material_friction() {
    let model = hilo_model::robots::a1();
    for class in [TerrainClass::Mud, TerrainClass::Asphalt] {
        let mut w = World::new(model.clone(), one_class(class), SimConfig::default()).unwrap();
        w.set_command(&MotorCommand::pd(&model.default_joint_pos, 60.0, 2.0)).unwrap();
        w.reset_standing(model.standing_height + 0.03).unwrap();
        w.step_n(300).unwrap();
        assert!(w.contacts().len() >= 4, "{class:?}: {} contacts", w.contacts().len());
        for c in w.contacts() {
            assert!((c.mu - class.material().friction).abs() < 1e-12, "{class:?}: contact mu {}", c.mu);
        }
    }
}

/// In free space (no gravity, no contact) the total linear momentum changes in one step by the
/// layer's drag impulse, computed here independently: sphere velocities by finite differences
/// of their positions, immersion from the terrain, F = −drag · s · |v| v.
#[test]
fn drag_layer_impulse_matches_independent_force() {
    let mut model = hilo_model::robots::a1();
    model.gravity = Vec3::zeros();
    let terrain = one_class(TerrainClass::DeepGrass);
    let mat = TerrainClass::DeepGrass.material();
    let config = SimConfig { joint_limits: false, ..SimConfig::default() };
    let mut w = World::new(model.clone(), terrain.clone(), config.clone()).unwrap();
    w.set_command(&MotorCommand::pd(&model.default_joint_pos, 0.0, 0.0)).unwrap();
    // feet about 5 cm above the firm ground: inside the 16 cm layer, out of contact
    let mut q = model.standing_configuration();
    q[2] = model.standing_height + 0.05;
    let mut rng = SplitMix64::new(9);
    let mut v = vec![0.0; model.nv()];
    v.iter_mut().for_each(|x| *x = rng.uniform(-1.0, 1.0));
    v[0] = 1.2;
    w.reset(&q, &v).unwrap();
    let mut data = Data::new(&model);
    let p0 = centroidal(&model, &mut data, &q, &v).linear_momentum;
    // independent drag force
    let sphere_centres = |q: &[f64]| {
        let mut d = Data::new(&model);
        forward_kinematics(&model, &mut d, q);
        model.collisions.iter().filter_map(|c| match c.shape {
            Shape::Sphere { radius } => Some((d.o_m_i[c.body].compose(&c.placement).trans, radius)),
            _ => None,
        }).collect::<Vec<_>>()
    };
    let eps = 1e-7;
    let mut q_eps = q.clone();
    integrate(&model, &q, &v, eps, &mut q_eps);
    let (c0, c1) = (sphere_centres(&q), sphere_centres(&q_eps));
    let mut force = Vec3::zeros();
    let mut immersed_spheres = 0;
    for ((p, r), (p1, _)) in c0.iter().zip(&c1) {
        let s = ((terrain.height(p.x, p.y) + mat.layer - (p.z - r)) / mat.layer).clamp(0.0, 1.0);
        immersed_spheres += usize::from(s > 0.0);
        let vp = (p1 - p) / eps;
        force += vp * (-mat.drag * s * vp.norm());
    }
    assert!(immersed_spheres >= 4, "the feet must be in the layer ({immersed_spheres})");
    w.step().unwrap();
    assert!(w.contacts().is_empty(), "no contact expected");
    let p1 = centroidal(&model, &mut data, w.q(), w.v()).linear_momentum;
    let dt = w.config().dt;
    let got = (p1 - p0) / dt;
    assert!((got - force).norm() < 0.01 * force.norm() + 1e-3, "momentum rate {got:?} vs drag force {force:?}");
    // and with the layer gone (asphalt) momentum is conserved
    let mut w2 = World::new(model.clone(), one_class(TerrainClass::Asphalt), config).unwrap();
    w2.set_command(&MotorCommand::pd(&model.default_joint_pos, 0.0, 0.0)).unwrap();
    w2.reset(&q, &v).unwrap();
    w2.step().unwrap();
    let p2 = centroidal(&model, &mut data, w2.q(), w2.v()).linear_momentum;
    // (up to the integrator's O(dt²) drift, a hundredth of the drag impulse)
    assert!((p2 - p0).norm() < 0.01 * force.norm() * dt, "momentum changed without drag: {:?} (drag impulse {})", p2 - p0, force.norm() * dt);
}
