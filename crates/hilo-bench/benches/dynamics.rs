//! Rigid-body dynamics on the built-in robots: FK + foot Jacobians, RNEA, CRBA, ABA.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use hilo_model::config::{random_configuration, random_vector, SplitMix64};
use hilo_model::{aba, crba, forward_kinematics, frame_jacobian, rnea, robots, Data, ReferenceFrame};
use hilo_model::nalgebra::DMatrix;
use std::hint::black_box;

fn dynamics(c: &mut Criterion) {
    for name in robots::ROBOTS {
        let model = robots::by_name(name).unwrap();
        let mut data = Data::new(&model);
        let mut rng = SplitMix64::new(7);
        let q = random_configuration(&model, &mut rng);
        let v = random_vector(model.nv(), 2.0, &mut rng);
        let a = random_vector(model.nv(), 5.0, &mut rng);
        let feet = model.foot_frames();
        let mut jac = DMatrix::zeros(6, model.nv());
        c.bench_function(&format!("{name}/fk_foot_jacobians"), |b| {
            b.iter(|| {
                forward_kinematics(&model, &mut data, black_box(&q));
                for &f in &feet {
                    frame_jacobian(&model, &data, f, ReferenceFrame::World, &mut jac);
                }
                black_box(&jac);
            })
        });
        c.bench_function(&format!("{name}/rnea"), |b| b.iter(|| black_box(rnea(&model, &mut data, black_box(&q), &v, &a)[0])));
        c.bench_function(&format!("{name}/crba"), |b| b.iter(|| black_box(crba(&model, &mut data, black_box(&q))[(6, 6)])));
        c.bench_function(&format!("{name}/aba"), |b| b.iter(|| black_box(aba(&model, &mut data, black_box(&q), &v, &a).map(|x| x[0]))));
    }
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
