//! Resting contact: a Go1 under PD on flat ground and on a slope.
use crate::common::*;
use hilo_sim::SimConfig;

#[test]
fn standing_go1_sinks_less_than_2mm() {
    for dt in [0.001, 0.002] {
        let mut w = go1_standing(SimConfig { dt, ..Default::default() }, 100.0, 2.0);
        let steps = (3.0 / dt) as usize;
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            w.step().unwrap();
            if k > steps / 3 {
                for c in w.contacts() {
                    worst = worst.max(-c.distance);
                }
            }
        }
        let s = w.sensors();
        println!("dt {dt}: base z {:.5} m, worst penetration {:.3} mm, contacts {}, iters {}", s.base_position.z, worst * 1e3, s.num_contacts, s.solver_iterations);
        assert!(worst < 0.002, "sink {worst}");
        assert!(s.foot_contact.iter().all(|&c| c));
    }
}
