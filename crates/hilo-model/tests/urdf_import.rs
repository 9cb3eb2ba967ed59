//! URDF import of files hilo did not write: collision meshes (bounding primitives from STL/OBJ
//! files on disk, warnings for missing ones), duplicate names, and leg naming schemes.

use hilo_model::io::{from_urdf_file, from_urdf_str, UrdfImport};
use hilo_model::spatial::Vec3;
use hilo_model::{leg_from_name, CollisionKind, Model, ModelError, Shape};
use std::path::PathBuf;

/// A fresh folder under the system temp dir, unique to this process and test.
fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hilo-model-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The 12 triangles of the box [lo, hi], as a binary STL.
fn binary_stl_box(lo: Vec3, hi: Vec3) -> Vec<u8> {
    let c = |i: usize| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
    // two triangles per face; only the vertex set matters for the bounds
    let faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
    let mut out = vec![b'x'; 80];
    out.extend_from_slice(&12u32.to_le_bytes());
    for f in faces {
        for tri in [[f[0], f[1], f[2]], [f[0], f[2], f[3]]] {
            out.extend_from_slice(&[0u8; 12]);
            for v in tri {
                for x in c(v).iter() {
                    out.extend_from_slice(&(*x as f32).to_le_bytes());
                }
            }
            out.extend_from_slice(&[0u8; 2]);
        }
    }
    out
}

/// An octahedron with the given centre and radius, as an ASCII STL (the vertices are what counts).
fn ascii_stl_octahedron(c: Vec3, r: f64) -> String {
    let p = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y(), Vec3::z(), -Vec3::z()].map(|a| c + a * r);
    let mut s = String::from("solid foot\n");
    for (a, b, d) in [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)] {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for v in [p[a], p[b], p[d]] {
            s += &format!("      vertex {} {} {}\n", v.x, v.y, v.z);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid foot\n"
}

/// One Unitree-style leg (FR) under a trunk, with the given collision elements on trunk, thigh
/// and foot.
fn one_leg_urdf(trunk: &str, thigh: &str, foot: &str) -> String {
    format!(
        r#"<robot name="meshy">
  <link name="trunk">
    <inertial><mass value="5"/><inertia ixx="0.02" iyy="0.06" izz="0.07"/></inertial>
    {trunk}
  </link>
  <joint name="FR_hip_joint" type="revolute"><origin xyz="0.19 -0.05 0"/><parent link="trunk"/><child link="FR_hip"/><axis xyz="1 0 0"/><limit lower="-0.8" upper="0.8" effort="20" velocity="30"/></joint>
  <link name="FR_hip"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001"/></inertial></link>
  <joint name="FR_thigh_joint" type="revolute"><origin xyz="0 -0.08 0"/><parent link="FR_hip"/><child link="FR_thigh"/><axis xyz="0 1 0"/><limit lower="-1" upper="4" effort="20" velocity="30"/></joint>
  <link name="FR_thigh"><inertial><mass value="1"/><inertia ixx="0.004" iyy="0.004" izz="0.001"/></inertial>
    {thigh}
  </link>
  <joint name="FR_calf_joint" type="revolute"><origin xyz="0 0 -0.2"/><parent link="FR_thigh"/><child link="FR_calf"/><axis xyz="0 1 0"/><limit lower="-2.7" upper="-0.9" effort="30" velocity="20"/></joint>
  <link name="FR_calf"><inertial><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.0001"/></inertial></link>
  <joint name="FR_foot_fixed" type="fixed"><origin xyz="0 0 -0.2"/><parent link="FR_calf"/><child link="FR_foot"/></joint>
  <link name="FR_foot">
    {foot}
  </link>
</robot>"#
    )
}

/// A `<collision>` with a mesh, its `scale` attribute (if any) and an `<origin>` element (or "").
fn mesh(file: &str, scale: Option<&str>, origin: &str) -> String {
    let scale = scale.map(|s| format!(" scale=\"{s}\"")).unwrap_or_default();
    format!(r#"<collision>{origin}<geometry><mesh filename="{file}"{scale}/></geometry></collision>"#)
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).amax() < 1e-6
}

#[test]
fn collision_meshes_become_bounding_primitives() {
    // a ROS-style package: pkg/urdf/robot.urdf with meshes in pkg/meshes
    let root = temp_dir("meshes");
    let pkg = root.join("meshy_description");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    // trunk: binary STL in millimetres, x in [-100, 300], y in [-50, 50], z in [0, 100]
    std::fs::write(pkg.join("meshes/trunk.stl"), binary_stl_box(Vec3::new(-100.0, -50.0, 0.0), Vec3::new(300.0, 50.0, 100.0))).unwrap();
    // thigh: OBJ (with normals and faces that must not count), mirrored in z by the scale
    std::fs::write(pkg.join("meshes/thigh.obj"), "# thigh\nv 0 -0.01 -0.2\nv 0.02 0.01 0\nvn 5 5 5\nvt 0.5 0.5\nv 0.01 0 -0.1 1.0\nf 1 2 3\n").unwrap();
    // foot: ASCII STL of an octahedron of radius 0.02 centred 5 mm below the foot frame
    std::fs::write(pkg.join("meshes/foot.STL"), ascii_stl_octahedron(Vec3::new(0.0, 0.0, -0.005), 0.02)).unwrap();
    let text = one_leg_urdf(
        &mesh("package://meshy_description/meshes/trunk.stl", Some("0.001 0.001 0.001"), r#"<origin xyz="0.01 0 0"/>"#),
        &mesh("../meshes/thigh.obj", Some("1 1 -1"), r#"<origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/>"#),
        &mesh("package://meshy_description/meshes/foot.STL", None, ""),
    );
    let file = pkg.join("urdf/meshy.urdf");
    std::fs::write(&file, &text).unwrap();
    let UrdfImport { model, warnings, .. } = from_urdf_file(&file).unwrap();
    assert_eq!(model.collisions.len(), 3, "{warnings:?}");

    let trunk = &model.collisions[0];
    assert_eq!((trunk.body, trunk.kind), (0, CollisionKind::Trunk));
    match trunk.shape {
        Shape::Box { size } => assert!(close(size, Vec3::new(0.4, 0.1, 0.1)), "{size}"),
        other => panic!("trunk: {other:?}"),
    }
    // origin 0.01 plus the box centre (0.1, 0, 0.05)
    assert!(close(trunk.placement.trans, Vec3::new(0.11, 0.0, 0.05)), "{}", trunk.placement.trans);

    // thigh: z mirrored to [0, 0.2], centre (0.01, 0, 0.1) turned 90° about z by the origin
    let thigh = &model.collisions[1];
    assert_eq!(thigh.body, 2);
    match thigh.shape {
        Shape::Box { size } => assert!(close(size, Vec3::new(0.02, 0.02, 0.2)), "{size}"),
        other => panic!("thigh: {other:?}"),
    }
    assert!(close(thigh.placement.trans, Vec3::new(0.0, 0.01, 0.1)), "{}", thigh.placement.trans);

    // foot link: a sphere of the mesh's radius at its centre, on the calf body at the foot frame
    let foot = &model.collisions[2];
    assert_eq!((foot.body, foot.kind), (3, CollisionKind::Foot));
    match foot.shape {
        Shape::Sphere { radius } => assert!((radius - 0.02).abs() < 1e-7, "{radius}"),
        other => panic!("foot: {other:?}"),
    }
    assert!(close(foot.placement.trans, Vec3::new(0.0, 0.0, -0.205)), "{}", foot.placement.trans);
    // the standing height uses the foot sphere: calf at -0.9 rad, sphere radius on the ground
    let expect = 0.2 + 0.2 * 0.9f64.cos() + 0.02;
    assert!((model.standing_height - expect).abs() < 1e-6, "{}", model.standing_height);

    // every approximation is reported, naming link and file
    assert_eq!(warnings.len(), 3, "{warnings:?}");
    assert!(warnings[0].contains("'trunk'") && warnings[0].contains("trunk.stl") && warnings[0].contains("bounding box 0.4"), "{}", warnings[0]);
    assert!(warnings[2].contains("'FR_foot'") && warnings[2].contains("sphere of radius"), "{}", warnings[2]);
}

#[test]
fn missing_or_unreadable_meshes_are_left_out_with_a_warning() {
    let dir = temp_dir("missing");
    std::fs::write(dir.join("thigh.dae"), "<COLLADA/>").unwrap();
    std::fs::write(dir.join("foot.stl"), "not an stl").unwrap();
    let text = one_leg_urdf(
        &mesh("package://nowhere/meshes/trunk.stl", None, ""),
        &mesh("thigh.dae", None, ""),
        &format!("{}<collision><geometry><sphere radius=\"0.02\"/></geometry></collision>", mesh("foot.stl", None, "")),
    );
    let file = dir.join("robot.urdf");
    std::fs::write(&file, &text).unwrap();
    let UrdfImport { model, warnings, .. } = from_urdf_file(&file).unwrap();
    // only the foot sphere is left
    assert_eq!(model.collisions.len(), 1);
    assert_eq!(model.collisions[0].shape, Shape::Sphere { radius: 0.02 });
    assert_eq!(warnings.len(), 3, "{warnings:?}");
    let w = &warnings[0];
    assert!(w.contains("link 'trunk'") && w.contains("package://nowhere/meshes/trunk.stl") && w.contains("left out") && w.contains("not found"), "{w}");
    assert!(w.contains(&dir.join("nowhere/meshes/trunk.stl").display().to_string()), "the places looked in are named: {w}");
    assert!(warnings[1].contains("link 'FR_thigh'") && warnings[1].contains("'.dae' mesh format is not supported"), "{}", warnings[1]);
    assert!(warnings[2].contains("link 'FR_foot'") && warnings[2].contains("foot.stl") && warnings[2].contains("neither a binary STL"), "{}", warnings[2]);

    // from text alone, relative and package paths cannot be found, and the warning says why
    let imported = from_urdf_str(&text, None).unwrap();
    assert!(imported.warnings[1].contains("thigh.dae") && imported.warnings[1].contains("without its folder"), "{:?}", imported.warnings);
}

fn small_error(text: &str) -> (String, ModelError) {
    let e = from_urdf_str(text, None).expect_err("should fail");
    (e.to_string(), e)
}

#[test]
fn duplicate_joint_and_link_names_are_errors_naming_them() {
    let base = one_leg_urdf("", "", "");
    let (msg, e) = small_error(&base.replace("<joint name=\"FR_thigh_joint\"", "<joint name=\"FR_hip_joint\""));
    assert!(matches!(e, ModelError::Urdf { ref element, ref name, ref attribute, .. } if element == "joint" && name.as_deref() == Some("FR_hip_joint") && attribute == "name"), "{e:?}");
    assert!(msg.contains("duplicate joint name") && msg.contains("FR_hip_joint"), "{msg}");

    let (msg, e) = small_error(&base.replace("</robot>", "<link name=\"FR_thigh\"/></robot>"));
    assert!(matches!(e, ModelError::Urdf { ref element, ref name, .. } if element == "link" && name.as_deref() == Some("FR_thigh")), "{e:?}");
    assert!(msg.contains("duplicate link name") && msg.contains("FR_thigh"), "{msg}");
}

/// A four-legged URDF, legs written in `order`, every name made by `names(leg, part)` with `leg`
/// one of FR, FL, RR, RL and `part` one of hip_joint, thigh_joint, calf_joint, hip, thigh, calf,
/// foot.
fn quadruped(order: [&str; 4], names: impl Fn(&str, &str) -> String) -> String {
    let mut s = String::from("<robot name=\"quad\">\n<link name=\"base\"><inertial><mass value=\"8\"/><inertia ixx=\"0.05\" iyy=\"0.1\" izz=\"0.12\"/></inertial></link>\n");
    for leg in order {
        let (sx, sy) = match leg {
            "FR" => (1.0, -1.0),
            "FL" => (1.0, 1.0),
            "RR" => (-1.0, -1.0),
            _ => (-1.0, 1.0),
        };
        let n = |part: &str| names(leg, part);
        let inertial = "<inertial><mass value=\"0.5\"/><inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"/></inertial>";
        s += &format!(
            "<joint name=\"{}\" type=\"revolute\"><origin xyz=\"{} {} 0\"/><parent link=\"base\"/><child link=\"{}\"/><axis xyz=\"1 0 0\"/><limit lower=\"-0.8\" upper=\"0.8\" effort=\"20\" velocity=\"30\"/></joint>\n<link name=\"{}\">{inertial}</link>\n",
            n("hip_joint"), 0.2 * sx, 0.05 * sy, n("hip"), n("hip")
        );
        s += &format!(
            "<joint name=\"{}\" type=\"revolute\"><origin xyz=\"0 {} 0\"/><parent link=\"{}\"/><child link=\"{}\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"4\" effort=\"20\" velocity=\"30\"/></joint>\n<link name=\"{}\">{inertial}</link>\n",
            n("thigh_joint"), 0.08 * sy, n("hip"), n("thigh"), n("thigh")
        );
        s += &format!(
            "<joint name=\"{}\" type=\"revolute\"><origin xyz=\"0 0 -0.2\"/><parent link=\"{}\"/><child link=\"{}\"/><axis xyz=\"0 1 0\"/><limit lower=\"-2.7\" upper=\"-0.9\" effort=\"30\" velocity=\"20\"/></joint>\n<link name=\"{}\">{inertial}</link>\n",
            n("calf_joint"), n("thigh"), n("calf"), n("calf")
        );
        s += &format!(
            "<joint name=\"{}_fixed\" type=\"fixed\"><origin xyz=\"0 0 -0.2\"/><parent link=\"{}\"/><child link=\"{}\"/></joint>\n<link name=\"{}\"><collision><geometry><sphere radius=\"0.02\"/></geometry></collision></link>\n",
            n("foot"), n("calf"), n("foot"), n("foot")
        );
    }
    s + "</robot>\n"
}

/// Legs come out FR, FL, RR, RL, each with the joints and foot its names say.
fn assert_legs(model: &Model, names: impl Fn(&str, &str) -> String) {
    let got: Vec<&str> = model.legs.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(got, ["FR", "FL", "RR", "RL"]);
    for leg in &model.legs {
        assert_eq!(model.frames[leg.foot_frame].name, names(&leg.name, "foot"), "foot of {}", leg.name);
        let joints: Vec<&str> = leg.joints.iter().map(|&j| model.joints[j].name.as_str()).collect();
        assert_eq!(joints, [names(&leg.name, "hip_joint"), names(&leg.name, "thigh_joint"), names(&leg.name, "calf_joint")], "joints of {}", leg.name);
        // the name matches the geometry: right legs at -y, front legs at +x
        let hip = &model.bodies[leg.joints[0] + 1].placement.trans;
        assert_eq!((hip.x > 0.0, hip.y < 0.0), (leg.name.starts_with('F'), leg.name.ends_with('R')), "{} at {hip}", leg.name);
    }
}

#[test]
fn leg_naming_schemes_map_onto_fr_fl_rr_rl() {
    type Names = Box<dyn Fn(&str, &str) -> String>;
    let code = |map: [&'static str; 4]| move |leg: &str| map[["FR", "FL", "RR", "RL"].iter().position(|l| *l == leg).unwrap()];
    let anymal = code(["RF", "LF", "RH", "LH"]);
    let spot = code(["front_right", "front_left", "rear_right", "rear_left"]);
    let run_together = code(["rightfront", "leftfront", "rightback", "leftback"]);
    let cheetah = code(["fr", "fl", "hr", "hl"]);
    let schemes: Vec<(&str, Names)> = vec![
        ("ANYmal", Box::new(move |leg, part| {
            let p = match part { "hip_joint" => "HAA", "thigh_joint" => "HFE", "calf_joint" => "KFE", "hip" => "HIP", "thigh" => "THIGH", "calf" => "SHANK", _ => "FOOT" };
            format!("{}_{p}", anymal(leg))
        })),
        // joints fr_hip, fr_thigh, fr_calf; links fr_hip_link, ...
        ("lower case", Box::new(|leg, part| match part.strip_suffix("_joint") {
            Some(p) => format!("{}_{p}", leg.to_lowercase()),
            None => format!("{}_{part}_link", leg.to_lowercase()),
        })),
        ("Spot", Box::new(move |leg, part| {
            let p = match part { "hip_joint" => "hip_x", "thigh_joint" => "hip_y", "calf_joint" => "knee", "hip" => "hip", "thigh" => "upper_leg", "calf" => "lower_leg", _ => "foot" };
            format!("{}_{p}", spot(leg))
        })),
        ("run together", Box::new(move |leg, part| format!("{}_{part}", run_together(leg)))),
        ("Mini Cheetah", Box::new(move |leg, part| {
            let c = cheetah(leg);
            match part {
                "hip_joint" => format!("torso_to_abduct_{c}_j"),
                "thigh_joint" => format!("abduct_{c}_to_thigh_{c}_j"),
                "calf_joint" => format!("thigh_{c}_to_knee_{c}_j"),
                "hip" => format!("abduct_{c}"),
                "thigh" => format!("thigh_{c}"),
                "calf" => format!("shank_{c}"),
                _ => format!("toe_{c}"),
            }
        })),
        // the foot names no leg: the joints above it do
        ("anonymous feet", Box::new(|leg, part| if part == "foot" { format!("foot_{}", ["FR", "FL", "RR", "RL"].iter().position(|l| *l == leg).unwrap()) } else { format!("{leg}_{part}") })),
    ];
    for (scheme, names) in &schemes {
        // written in ANYmal's order, so the importer has to sort
        let text = quadruped(["FL", "FR", "RL", "RR"], names);
        let imported = from_urdf_str(&text, None).unwrap_or_else(|e| panic!("{scheme}: {e}"));
        assert!(imported.warnings.is_empty(), "{scheme}: {:?}", imported.warnings);
        assert_legs(&imported.model, names);
    }
}

#[test]
fn leg_from_name_reads_words_and_rejects_the_rest() {
    for (name, leg) in [
        ("FR_hip_joint", Some("FR")),
        ("fr_hip", Some("FR")),
        ("RF_HAA", Some("FR")),
        ("LF_FOOT", Some("FL")),
        ("LH_KFE", Some("RL")),
        ("RH_SHANK", Some("RR")),
        ("FR_thigh", Some("FR")),
        ("front_left_hip_x", Some("FL")),
        ("rear_right_foot", Some("RR")),
        ("rightfront", Some("FR")),
        ("RearLeftFoot", Some("RL")),
        ("hind_left_knee", Some("RL")),
        ("toe_hr", Some("RR")),
        ("abduct_fl_to_thigh_fl_j", Some("FL")),
        ("BL_foot", Some("RL")),
        ("trunk", None),
        ("front_hip", None),
        ("left_foot", None),
        ("fr_to_rl_link", None),
        ("frame", None),
        ("leg3_foot", None),
    ] {
        assert_eq!(leg_from_name(name), leg, "{name}");
    }
}

#[test]
fn unmappable_or_repeated_legs_are_errors_naming_them() {
    let numbered = |leg: &str, part: &str| {
        let k = ["FR", "FL", "RR", "RL"].iter().position(|l| *l == leg).unwrap();
        if k == 2 { format!("leg{k}_{part}") } else { format!("{leg}_{part}") }
    };
    let (msg, e) = small_error(&quadruped(["FR", "FL", "RR", "RL"], numbered));
    assert!(matches!(e, ModelError::Urdf { .. }), "{e:?}");
    assert!(msg.contains("foot frame 'leg2_foot'") && msg.contains("leg2_hip_joint, leg2_thigh_joint, leg2_calf_joint"), "{msg}");
    assert!(!msg.contains("'FR_foot'"), "only the unmapped leg is named: {msg}");

    // two feet that both claim FR
    let twice = |leg: &str, part: &str| if leg == "RR" { format!("rf_{part}") } else { format!("{leg}_{part}") };
    let (msg, _) = small_error(&quadruped(["FR", "FL", "RR", "RL"], twice));
    assert!(msg.contains("'FR_foot'") && msg.contains("'rf_foot'") && msg.contains("both map onto leg FR"), "{msg}");
}

#[test]
fn a_foot_without_three_joints_is_reported() {
    let text = one_leg_urdf("", "", "").replace(
        "</robot>",
        "<joint name=\"tail_toe_fixed\" type=\"fixed\"><origin xyz=\"-0.3 0 0\"/><parent link=\"trunk\"/><child link=\"tail_toe\"/></joint><link name=\"tail_toe\"/></robot>",
    );
    let imported = from_urdf_str(&text, None).unwrap();
    assert_eq!(imported.model.legs.len(), 1);
    assert_eq!(imported.warnings.len(), 1, "{:?}", imported.warnings);
    assert!(imported.warnings[0].contains("'tail_toe'") && imported.warnings[0].contains("0 movable joint(s)"), "{:?}", imported.warnings);
}
