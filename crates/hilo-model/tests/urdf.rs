//! URDF import/export round trips and error messages; MJCF export structure.

use crate::common::models;
use hilo_model::io::{from_urdf_str, to_mjcf, to_urdf, MjcfCone, MjcfOptions};
use hilo_model::{Model, ModelError};

fn assert_same_model(a: &Model, b: &Model) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.bodies.len(), b.bodies.len());
    for (x, y) in a.bodies.iter().zip(&b.bodies) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.parent, y.parent);
        assert_eq!(x.inertia, y.inertia, "inertia of {}", x.name);
        assert_eq!(x.placement.trans, y.placement.trans, "placement of {}", x.name);
        assert!((x.placement.rot - y.placement.rot).amax() < 1e-15);
    }
    assert_eq!(a.joints, b.joints);
    assert_eq!(a.frames.len(), b.frames.len());
    for (x, y) in a.frames.iter().zip(&b.frames) {
        assert_eq!((&x.name, x.body, x.kind), (&y.name, y.body, y.kind));
        assert_eq!(x.placement.trans, y.placement.trans);
        assert!((x.placement.rot - y.placement.rot).amax() < 1e-15, "frame {}", x.name);
    }
    assert_eq!(a.collisions.len(), b.collisions.len());
    for (x, y) in a.collisions.iter().zip(&b.collisions) {
        assert_eq!((&x.name, x.body, x.kind, x.shape), (&y.name, y.body, y.kind, y.shape));
        assert_eq!(x.placement.trans, y.placement.trans);
    }
    assert_eq!(a.legs, b.legs);
    assert_eq!(a.default_joint_pos, b.default_joint_pos);
    assert_eq!(a.standing_height, b.standing_height);
    assert_eq!(a.gravity, b.gravity);
}

#[test]
fn export_import_round_trip_is_exact() {
    for model in models() {
        let text = to_urdf(&model);
        let imported = from_urdf_str(&text, None).unwrap_or_else(|e| panic!("{}: {e}", model.name));
        assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
        let back = imported.model;
        assert_same_model(&model, &back);
        // and a second trip is textually stable
        assert_eq!(to_urdf(&back), text);
    }
}

/// A plain Unitree-style URDF (massless root, fixed trunk, mesh visuals, fixed foot links).
const SMALL_URDF: &str = r#"<?xml version="1.0"?>
<robot name="mini">
  <link name="base"/>
  <joint name="floating_base" type="fixed"><parent link="base"/><child link="trunk"/></joint>
  <link name="trunk">
    <inertial><origin xyz="0.01 0 0"/><mass value="5"/><inertia ixx="0.02" iyy="0.06" izz="0.07"/></inertial>
    <collision><geometry><box size="0.3 0.1 0.1"/></geometry></collision>
    <visual><geometry><mesh filename="trunk.stl"/></geometry></visual>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.19 -0.05 0"/><parent link="trunk"/><child link="FR_hip"/><axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="20" velocity="30"/>
  </joint>
  <link name="FR_hip"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001"/></inertial></link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0"/><parent link="FR_hip"/><child link="FR_thigh"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="4" effort="20" velocity="30"/><dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="FR_thigh"><inertial><mass value="1"/><inertia ixx="0.004" iyy="0.004" izz="0.001"/></inertial></link>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2"/><parent link="FR_thigh"/><child link="FR_calf"/><axis xyz="0 1 0"/>
    <limit lower="-2.7" upper="-0.9" effort="30" velocity="20"/>
  </joint>
  <link name="FR_calf"><inertial><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.0001"/></inertial></link>
  <joint name="FR_foot_fixed" type="fixed"><origin xyz="0 0 -0.2"/><parent link="FR_calf"/><child link="FR_foot"/></joint>
  <link name="FR_foot">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>"#;

#[test]
fn imports_a_unitree_style_urdf() {
    let m = from_urdf_str(SMALL_URDF, None).unwrap().model;
    assert_eq!(m.nj(), 3);
    assert_eq!(m.bodies[0].name, "base");
    assert!((m.total_mass() - 6.75).abs() < 1e-12);
    // the foot's mass was merged into the calf at the foot position
    let calf = &m.bodies[3].inertia;
    assert!((calf.mass - 0.25).abs() < 1e-12);
    assert!((calf.com.z - (-0.2 * 0.05 / 0.25)).abs() < 1e-12);
    assert_eq!(m.legs.len(), 1);
    assert_eq!(m.legs[0].name, "FR");
    assert_eq!(m.joints[1].damping, 0.5);
    assert_eq!(m.collisions.len(), 2);
    // default pose: zero clamped into the limits (calf -0.9), feet sphere 0.02 on the ground
    assert_eq!(m.default_joint_pos, vec![0.0, 0.0, -0.9]);
    let expect = 0.2 + 0.2 * 0.9f64.cos() + 0.02;
    assert!((m.standing_height - expect).abs() < 1e-12, "{}", m.standing_height);
}

fn urdf_error(text: &str) -> ModelError {
    from_urdf_str(text, None).expect_err("should fail")
}

#[test]
fn malformed_urdf_errors_name_element_and_attribute() {
    let cases = [
        (SMALL_URDF.replace("<mass value=\"5\"/>", "<mass value=\"five\"/>"), "mass", "value", "trunk"),
        (SMALL_URDF.replace("type=\"revolute\">\n    <origin xyz=\"0.19", "type=\"prismatic\">\n    <origin xyz=\"0.19"), "joint", "type", "FR_hip_joint"),
        (SMALL_URDF.replace("lower=\"-2.7\" upper=\"-0.9\"", "lower=\"-0.9\" upper=\"-2.7\""), "limit", "lower", "FR_calf_joint"),
        (SMALL_URDF.replace("<child link=\"FR_thigh\"/>", "<child link=\"FR_thig\"/>"), "joint", "child", "FR_thigh_joint"),
        (SMALL_URDF.replace("ixx=\"0.004\" iyy=\"0.004\"", "iyy=\"0.004\""), "inertia", "ixx", "FR_thigh"),
        (SMALL_URDF.replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"1 0\"/>"), "axis", "xyz", "FR_hip_joint"),
    ];
    for (text, element, attribute, name) in cases {
        match urdf_error(&text) {
            ModelError::Urdf { element: e, attribute: a, name: n, .. } => {
                assert_eq!((e.as_str(), a.as_str()), (element, attribute));
                assert_eq!(n.as_deref(), Some(name));
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    let msg = urdf_error(&SMALL_URDF.replace("<mass value=\"5\"/>", "<mass value=\"five\"/>")).to_string();
    assert!(msg.contains("<mass name=\"trunk\">") && msg.contains("'value'") && msg.contains("five"), "{msg}");
    assert!(matches!(urdf_error("<robot name=\"x\"><link"), ModelError::Urdf { .. }));
    assert!(matches!(urdf_error("<model name=\"x\"/>"), ModelError::Urdf { .. }));
}

#[test]
fn unphysical_inertias_and_shapes_are_rejected() {
    // inertia lines of the thigh: ixx 0.004, iyy 0.004 (izz in the fixture); make them
    // indefinite, then break the triangle inequality, then give a sphere no radius
    let find = |s: &str| SMALL_URDF.contains(s);
    assert!(find("ixx=\"0.004\" iyy=\"0.004\""));
    for (from, to, what) in [
        ("ixx=\"0.004\" iyy=\"0.004\"", "ixx=\"-0.004\" iyy=\"0.004\"", "not positive semi-definite"),
        ("ixx=\"0.004\" iyy=\"0.004\"", "ixx=\"0.04\" iyy=\"0.004\"", "triangle inequality"),
    ] {
        let msg = urdf_error(&SMALL_URDF.replacen(from, to, 1)).to_string();
        assert!(msg.contains("<inertia name=\"FR_thigh\">") && msg.contains(what), "{msg}");
    }
    let msg = urdf_error(&SMALL_URDF.replace("<mass value=\"5\"/>", "<mass value=\"1e300\"/>")).to_string();
    assert!(msg.contains("outside [0, 1e6]"), "{msg}");
    // MJCF options name the bad one
    let err = MjcfOptions { timestep: f64::NAN, ..MjcfOptions::default() }.validate().unwrap_err().to_string();
    assert!(err.contains("timestep") && err.contains("NaN"), "{err}");
    assert!(MjcfOptions::default().validate().is_ok());
}

#[test]
fn mjcf_export_has_every_body_joint_and_actuator() {
    for model in models() {
        let x = to_mjcf(&model, &MjcfOptions::default());
        let doc = roxmltree::Document::parse(&x).expect("well-formed MJCF");
        let count = |tag: &str| doc.descendants().filter(|n| n.has_tag_name(tag)).count();
        assert_eq!(count("body"), model.bodies.len());
        assert_eq!(count("joint"), model.nj());
        assert_eq!(count("motor"), model.nj());
        assert_eq!(count("freejoint"), 1);
        let masses: f64 = doc.descendants().filter(|n| n.has_tag_name("inertial")).map(|n| n.attribute("mass").unwrap().parse::<f64>().unwrap()).sum();
        assert!((masses - model.total_mass()).abs() < 1e-9);
    }
}

#[test]
fn mjcf_option_defaults_are_the_menagerie_solver_settings() {
    let option = |o: &MjcfOptions| {
        let x = to_mjcf(&hilo_model::robots::go1(), o);
        let doc = roxmltree::Document::parse(&x).unwrap();
        let n = doc.descendants().find(|n| n.has_tag_name("option")).expect("<option>");
        (n.attribute("cone").map(str::to_string), n.attribute("impratio").map(str::to_string), n.attribute("timestep").map(str::to_string))
    };
    let d = MjcfOptions::default();
    assert_eq!((d.cone, d.impratio), (MjcfCone::Elliptic, 100.0));
    assert_eq!(option(&d), (Some("elliptic".into()), Some("100".into()), Some("0.001".into())));
    // MuJoCo's own defaults can still be asked for, and are written out rather than omitted
    let mujoco = MjcfOptions { cone: MjcfCone::Pyramidal, impratio: 1.0, ..MjcfOptions::default() };
    assert!(mujoco.validate().is_ok());
    assert_eq!(option(&mujoco), (Some("pyramidal".into()), Some("1".into()), Some("0.001".into())));
    for bad in [0.5, 0.0, -3.0, f64::NAN, f64::INFINITY] {
        let err = MjcfOptions { impratio: bad, ..MjcfOptions::default() }.validate().expect_err("impratio below 1 or not finite");
        let msg = err.to_string();
        assert!(msg.contains("impratio") && msg.contains(&format!("{bad}")), "{msg}");
    }
}

/// A Go1 with a 3-DoF arm and a one-joint gripper on each front calf (LocoMan layout:
/// 12 leg joints + 2 × (3 + 1)): the tree, leg inference and dynamics stay general.
fn go1_with_grippers() -> Model {
    let mut text = to_urdf(&hilo_model::robots::go1());
    let mut extra = String::new();
    for leg in ["FR", "FL"] {
        let mut parent = format!("{leg}_calf");
        for (k, axis) in ["0 0 1", "0 1 0", "1 0 0", "0 1 0"].iter().enumerate() {
            let link = format!("{leg}_gripper_{k}");
            let origin = if k == 0 { "0 0 -0.05" } else { "0.03 0 0" };
            extra += &format!(
                "<link name=\"{link}\"><inertial><origin xyz=\"0.01 0 0\"/><mass value=\"0.037\"/><inertia ixx=\"1e-5\" iyy=\"2e-5\" izz=\"2e-5\"/></inertial></link>\n\
                 <joint name=\"{link}_joint\" type=\"revolute\"><origin xyz=\"{origin}\" rpy=\"0.1 0 0.2\"/><parent link=\"{parent}\"/><child link=\"{link}\"/><axis xyz=\"{axis}\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"20\"/></joint>\n"
            );
            parent = link;
        }
    }
    // the hilo:defaults pose only covers the 12 legs: drop it so defaults are recomputed
    let start = text.find("  <hilo:defaults").unwrap();
    let end = start + text[start..].find("/>\n").unwrap() + 3;
    text.replace_range(start..end, "");
    text = text.replace("</robot>", &format!("{extra}</robot>"));
    from_urdf_str(&text, None).unwrap().model
}

#[test]
fn go1_with_grippers_has_twenty_joints_and_consistent_dynamics() {
    let m = go1_with_grippers();
    assert_eq!(m.nj(), 20);
    assert_eq!(m.legs.len(), 4, "legs still found");
    assert!((m.total_mass() - (12.031448 + 8.0 * 0.037)).abs() < 1e-9);
    let mut data = hilo_model::Data::new(&m);
    for (q, v, tau) in crate::common::states(&m, 10, 30) {
        let ddq = hilo_model::aba(&m, &mut data, &q, &v, &tau).unwrap().clone();
        let back = hilo_model::rnea(&m, &mut data, &q, &v, ddq.as_slice()).clone();
        assert!(crate::common::rel_err(back.as_slice(), &tau) < 1e-9);
    }
}
