//! Analytic leg kinematics against the general tree and finite differences.

use crate::common::models;
use hilo_model::config::SplitMix64;
use hilo_model::spatial::Vec3;
use hilo_model::{forward_kinematics, Data, IkError, LegGeometry};

/// Joint angles within limits on the IK branch (|thigh + knee/2| < π/2 − margin).
fn sample_leg(model: &hilo_model::Model, leg: usize, rng: &mut SplitMix64) -> [f64; 3] {
    let js = model.legs[leg].joints;
    loop {
        let q: [f64; 3] = std::array::from_fn(|k| rng.uniform(model.joints[js[k]].lower, model.joints[js[k]].upper));
        if (q[1] + q[2] / 2.0).abs() < std::f64::consts::FRAC_PI_2 - 0.05 && q[2] < -0.05 {
            return q;
        }
    }
}

#[test]
fn analytic_leg_fk_matches_tree_fk() {
    let mut rng = SplitMix64::new(20);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..50 {
            let mut q = model.standing_configuration();
            q[3..7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            q[0..3].copy_from_slice(&[0.0, 0.0, 0.0]);
            let legs: Vec<[f64; 3]> = (0..4).map(|l| sample_leg(&model, l, &mut rng)).collect();
            for (l, ql) in legs.iter().enumerate() {
                for k in 0..3 {
                    q[7 + model.legs[l].joints[k]] = ql[k];
                }
            }
            forward_kinematics(&model, &mut data, &q);
            for (l, ql) in legs.iter().enumerate() {
                let g = LegGeometry::from_model(&model, l).unwrap();
                let p_tree = data.o_m_f[model.legs[l].foot_frame].trans;
                assert!((g.foot_position_in_base(*ql) - p_tree).norm() < 1e-12);
            }
        }
    }
}

#[test]
fn ik_fk_round_trip_and_jacobian() {
    let mut rng = SplitMix64::new(21);
    for model in models() {
        for l in 0..4 {
            let g = LegGeometry::from_model(&model, l).unwrap();
            for _ in 0..500 {
                let q = sample_leg(&model, l, &mut rng);
                let p = g.foot_position_in_base(q);
                let back = g.inverse_in_base(p).expect("reachable");
                for k in 0..3 {
                    assert!((back[k] - q[k]).abs() < 1e-9, "{} leg {l}: {q:?} -> {back:?}", model.name);
                }
                // Jacobian by central differences
                let j = g.jacobian(q);
                let h = 1e-6;
                for k in 0..3 {
                    let mut qp = q;
                    let mut qm = q;
                    qp[k] += h;
                    qm[k] -= h;
                    let d = (g.foot_position_in_hip(qp) - g.foot_position_in_hip(qm)) / (2.0 * h);
                    assert!((j.column(k) - d).norm() < 1e-8);
                }
                let vel = Vec3::new(0.3, -0.2, 0.5);
                let qd = g.joint_velocities(q, vel).unwrap();
                assert!((j * qd - vel).norm() < 1e-9);
            }
        }
    }
}

#[test]
fn unreachable_targets_return_errors_not_nan() {
    for model in models() {
        let g = LegGeometry::from_model(&model, 0).unwrap();
        let (min, max) = g.reach();
        for p in [Vec3::new(0.0, 0.0, -(max + 0.01)), Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 1.0), Vec3::new(0.0, g.l_hip * 0.5, 0.0)] {
            match g.inverse_in_hip(p) {
                Err(IkError::OutOfReach { distance, .. }) => assert!(distance.is_finite()),
                other => panic!("{p:?}: expected OutOfReach, got {other:?} (reach {min}..{max})"),
            }
        }
        assert_eq!(g.inverse_in_hip(Vec3::new(f64::NAN, 0.0, -0.2)), Err(IkError::NotFinite));
        // fully stretched leg: Jacobian singular
        let stretched = g.joint_velocities([0.0, 0.0, 0.0], Vec3::x());
        assert!(matches!(stretched, Err(IkError::Singular { .. })));
    }
}
