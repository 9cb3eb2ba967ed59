//! Terrain types: TOML descriptions, heights, normals, ray casts, and a robot on each.
use crate::common::*;
use hilo_model::spatial::Vec3;
use hilo_sim::{MotorCommand, SimConfig, SimError, Terrain, World};

const COURSES: [&str; 9] = [
    "type = \"flat\"\nheight = 0.0",
    "type = \"incline\"\nangle = 0.1",
    "type = \"heightfield\"\nnx = 2\nny = 2\nresolution = 1.0\norigin = [0.0, 0.0]\nheights = [0.0, 1.0, 0.0, 1.0]",
    "type = \"stairs\"\nstep_height = 0.1\nstep_depth = 0.3\nstart_x = 1.0\nnum_steps = 5",
    "type = \"stepping_stones\"\nstone_size = 0.3\ngap = 0.1\nstart_x = 1.0\nlength = 3.0\ndepth = 0.5",
    "type = \"gap\"\nstart_x = 1.0\nwidth = 0.3",
    "type = \"pit\"\nstart_x = 1.0\nlength = 1.0\ndepth = 0.2",
    "type = \"step_up\"\nstart_x = 1.0\nheight = 0.15",
    "type = \"rough\"\namplitude = 0.05\ncell_size = 0.2\nseed = 9",
];

#[test]
fn every_terrain_type_parses_from_toml_and_round_trips() {
    for text in COURSES {
        let t = Terrain::from_toml(text).unwrap();
        let back = Terrain::from_toml(&toml::to_string(&t).unwrap()).unwrap();
        assert_eq!(t, back);
    }
    assert!(matches!(Terrain::from_toml("type = \"flat\"\nheigth = 1.0"), Err(SimError::Toml(_))));
    assert!(matches!(Terrain::from_toml("type = \"volcano\""), Err(SimError::Toml(_))));
    assert!(matches!(Terrain::from_toml("type = \"stairs\"\nstep_height = 0.1\nstep_depth = 0.0"), Err(SimError::Config { .. })));
    assert!(matches!(Terrain::from_toml("type = \"heightfield\"\nnx = 2\nny = 2\nresolution = 1.0\nheights = [0.0]"), Err(SimError::Config { .. })));
}

/// Plank stairs: step k over [start + (k − 1) run, start + k run) at k · rise, except the slot of
/// the first `gap` m, open to the floor; flat at the top after the last step.
#[test]
fn plank_stairs_heights_by_hand() {
    let t = Terrain::from_toml("type = \"plank_stairs\"\nstep_height = 0.15\nstep_depth = 0.33\ngap = 0.05\nstart_x = 1.0\nnum_steps = 3").unwrap();
    assert!(t.has_steps());
    for (x, h) in [(0.9, 0.0), (1.02, 0.0), (1.06, 0.15), (1.32, 0.15), (1.34, 0.0), (1.40, 0.3), (1.70, 0.0), (1.80, 0.45), (5.0, 0.45)] {
        assert!((t.height(x, 0.3) - h).abs() < 1e-12, "x {x}: {} vs {h}", t.height(x, 0.3));
    }
    assert!(Terrain::from_toml("type = \"plank_stairs\"\nstep_height = 0.15\nstep_depth = 0.33\ngap = 0.33").is_err());
}

#[test]
fn heights_match_the_definitions() {
    let t: Vec<Terrain> = COURSES.iter().map(|s| Terrain::from_toml(s).unwrap()).collect();
    // incline
    assert!((t[1].height(2.0, 5.0) - 2.0 * 0.1f64.tan()).abs() < 1e-15);
    let n = t[1].normal(0.3, 0.0);
    assert!((n - Vec3::new(-0.1f64.sin(), 0.0, 0.1f64.cos())).norm() < 1e-12);
    // heightfield: nodes and the bilinear midpoint, slope 1 along x
    assert_eq!(t[2].height(1.0, 0.0), 1.0);
    assert!((t[2].height(0.5, 0.5) - 0.5).abs() < 1e-15);
    assert!((t[2].height_gradient(0.5, 0.5).1 - 1.0).abs() < 1e-15);
    // stairs: step k at [1 + 0.3 (k − 1), 1 + 0.3 k), capped at 5 steps
    assert_eq!(t[3].height(0.99, 0.0), 0.0);
    assert!((t[3].height(1.01, 0.0) - 0.1).abs() < 1e-12);
    assert!((t[3].height(1.35, 0.0) - 0.2).abs() < 1e-12);
    assert!((t[3].height(10.0, 0.0) - 0.5).abs() < 1e-12);
    // stepping stones: stone at [1, 1.3] × [−0.15, 0.15], gap after
    assert_eq!(t[4].height(1.1, 0.0), 0.0);
    assert_eq!(t[4].height(1.35, 0.0), -0.5);
    assert_eq!(t[4].height(1.1, 0.2), -0.5);
    assert_eq!(t[4].height(1.5, 0.0), 0.0);
    // gap (default depth 1 m), pit, step-up
    assert_eq!(t[5].height(1.1, 0.0), -1.0);
    assert_eq!(t[5].height(1.4, 0.0), 0.0);
    assert_eq!(t[6].height(1.5, 3.0), -0.2);
    assert_eq!(t[7].height(1.0, 0.0), 0.15);
    assert_eq!(t[7].height(0.9, 0.0), 0.0);
    // rough: bounded, deterministic in the seed, continuous
    let r2 = Terrain::Rough { amplitude: 0.05, cell_size: 0.2, seed: 10 };
    let mut differs = false;
    for i in 0..200 {
        let (x, y) = (i as f64 * 0.037 - 3.0, i as f64 * 0.011);
        let h = t[8].height(x, y);
        assert!((0.0..=0.05).contains(&h));
        assert_eq!(h, t[8].height(x, y));
        assert!((t[8].height(x + 1e-6, y) - h).abs() < 1e-5);
        differs |= r2.height(x, y) != h;
    }
    assert!(differs);
}

#[test]
fn ray_casts_hit_where_the_geometry_says() {
    let flat = Terrain::Flat { height: 0.1 };
    let d = flat.raycast(&Vec3::new(0.0, 0.0, 1.0), &Vec3::new(0.0, 0.0, -1.0), 5.0, 0.05).unwrap();
    assert!((d - 0.9).abs() < 1e-9);
    assert!(flat.raycast(&Vec3::new(0.0, 0.0, 1.0), &Vec3::new(0.0, 0.0, 1.0), 5.0, 0.05).is_none());
    // slanted ray onto an incline z = tan(a) x: origin (0, 0, 1), direction (cos b, 0, −sin b)
    let a = 0.2f64;
    let b = 0.6f64;
    let inc = Terrain::Incline { angle: a };
    let dir = Vec3::new(b.cos(), 0.0, -b.sin());
    let t = inc.raycast(&Vec3::new(0.0, 0.0, 1.0), &dir, 10.0, 0.05).unwrap();
    let exact = 1.0 / (b.sin() + a.tan() * b.cos());
    assert!((t - exact).abs() < 1e-9, "{t} vs {exact}");
    // horizontal ray hits the first stair riser at x = start_x
    let stairs = Terrain::Stairs { step_height: 0.1, step_depth: 0.3, start_x: 1.0, num_steps: 5 };
    let t = stairs.raycast(&Vec3::new(0.0, 0.0, 0.05), &Vec3::x(), 5.0, 0.02).unwrap();
    assert!((t - 1.0).abs() < 1e-9);
}

#[test]
fn go1_stands_on_every_course_without_diverging() {
    let model = hilo_model::robots::go1();
    for text in COURSES {
        let terrain = Terrain::from_toml(text).unwrap();
        let mut w = World::new(model.clone(), terrain.clone(), SimConfig { dt: 0.002, ..Default::default() }).unwrap();
        w.set_command(&MotorCommand::pd(&model.default_joint_pos, 100.0, 2.0)).unwrap();
        // spawn above the highest terrain point under the robot
        let top = (0..=20).flat_map(|i| (0..=10).map(move |j| (i, j))).map(|(i, j)| terrain.height(-0.3 + 0.03 * i as f64, -0.2 + 0.04 * j as f64)).fold(f64::MIN, f64::max);
        w.reset_standing(model.standing_height + top + 0.05).unwrap();
        w.step_n(1000).unwrap();
        let z = w.sensors().base_position.z - terrain.height(w.q()[0], w.q()[1]);
        assert!(z > 0.15, "{text}: base {z} m above ground");
        let _ = planar_speed(&w);
    }
}

#[test]
fn a_ball_sliding_into_a_riser_stops_at_the_face() {
    let r = 0.03;
    let model = ball_model(r, 0.5);
    let terrain = Terrain::StepUp { start_x: 0.5, height: 0.1 };
    let mut w = World::new(model, terrain, SimConfig { dt: 0.002, friction: 0.0, ..Default::default() }).unwrap();
    let mut q = vec![0.0; 7];
    q[2] = r;
    q[3] = 1.0;
    w.reset(&q, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let mut max_x: f64 = 0.0;
    for _ in 0..1000 {
        w.step().unwrap();
        max_x = max_x.max(w.q()[0]);
    }
    println!("ball vs riser: max centre x {max_x:.5} (face at 0.5, r {r}), final vx {:.4}", w.v()[0]);
    assert!(max_x < 0.5 - r + 1e-3, "went through the face: {max_x}");
    assert!(w.v()[0] <= 1e-6);
    // a ball rolling onto the top from above lands on it
    let mut q2 = q.clone();
    q2[0] = 0.6;
    q2[2] = 0.1 + r + 0.05;
    w.reset(&q2, &[0.0; 6]).unwrap();
    w.step_n(500).unwrap();
    assert!((w.q()[2] - (0.1 + r)).abs() < 1e-3);
}

#[test]
fn a_box_sliding_into_a_riser_stops_at_the_face_and_is_not_lifted_onto_the_step() {
    // the box's bottom corners cross the face before the contact stops them; measured straight
    // down they are 8 cm inside the step (deeper than the divergence guard's 5 cm), through the
    // face only millimetres. Stopped at its bottom edge without friction the box tips forward
    // over the edge a little (0.25 J of kinetic energy lifts 2 kg by 1.3 cm), so the test asks
    // that it stays off the step, not that it stays flat.
    let size = Vec3::new(0.2, 0.1, 0.1);
    let model = box_model(size, 2.0);
    let terrain = Terrain::StepUp { start_x: 0.5, height: 0.08 };
    let mut w = World::new(model, terrain, SimConfig { dt: 0.002, friction: 0.0, ..Default::default() }).unwrap();
    let mut q = vec![0.0; 7];
    q[2] = 0.05;
    q[3] = 1.0;
    w.reset(&q, &[0.5, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let (mut max_x, mut max_z): (f64, f64) = (0.0, 0.0);
    for _ in 0..500 {
        w.step().unwrap_or_else(|e| panic!("box vs riser: {e}"));
        max_x = max_x.max(w.q()[0]);
        max_z = max_z.max(w.q()[2]);
    }
    println!("box vs riser: max centre x {max_x:.5} (front face at x + 0.1, riser at 0.5), max z {max_z:.5}, final vx {:.4}", w.v()[0]);
    assert!(max_x < 0.4 + 1e-2, "went through the face: {max_x}");
    assert!(max_z < 0.05 + 0.02, "lifted onto the step: {max_z}");
    assert!(w.q()[0] < 0.4 && w.v()[0] <= 0.0, "not pushed back off the face: x {}, vx {}", w.q()[0], w.v()[0]);
}

#[test]
fn unphysical_terrains_are_rejected_naming_the_field() {
    let cases = [
        ("type = \"gap\"\nwidth = -1.0", "terrain.width"),
        ("type = \"gap\"\nwidth = nan", "terrain.width"),
        ("type = \"stairs\"\nstep_height = 0.1\nstep_depth = 1e-300", "terrain.step_depth"),
        ("type = \"pit\"\nlength = 1.0\ndepth = inf", "terrain.depth"),
        ("type = \"rough\"\namplitude = -0.1", "terrain.amplitude"),
        ("type = \"incline\"\nangle = 2.0", "terrain.angle"),
        ("type = \"heightfield\"\nnx = 4294967296\nny = 4294967296\nresolution = 0.1\nheights = [0.0]", "terrain.heights"),
        ("type = \"heightfield\"\nnx = 1\nny = 1\nresolution = 0.1\nheights = [nan]", "terrain.heights[0]"),
    ];
    for (text, field) in cases {
        match Terrain::from_toml(text) {
            Err(SimError::Config { field: f, reason }) => assert!(f == field, "{text}: field {f} ({reason})"),
            other => panic!("{text}: {other:?}"),
        }
    }
    // a course may start behind the robot (the env core lifts a spawn out of it)
    assert!(Terrain::from_toml("type = \"stairs\"\nstep_height = 0.05\nstep_depth = 0.3\nstart_x = -0.5").is_ok());
}
