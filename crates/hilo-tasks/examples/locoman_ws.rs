//! Fig. 8.4 study: workspace volumes of the Go1 foot and the LocoMan gripper at several voxel
//! sizes and sample counts, and the convex hulls of the same points (how the measure moves the
//! numbers).
use hilo_tasks::locoman::workspace::{workspace, WorkspaceConfig};
fn main() {
    let lm = hilo_model::robots::by_name("locoman").unwrap();
    let go1 = hilo_model::robots::by_name("go1").unwrap();
    for voxel in [0.02, 0.03, 0.05] {
        for samples in [200_000usize, 800_000] {
            let cfg = WorkspaceConfig { voxel, samples, ..WorkspaceConfig::default() };
            let t = std::time::Instant::now();
            let a = workspace(&go1, [go1.frame_id("FR_foot").unwrap(), go1.frame_id("FL_foot").unwrap()], &cfg);
            let b = workspace(&lm, [lm.frame_id("FR_gripper").unwrap(), lm.frame_id("FL_gripper").unwrap()], &cfg);
            println!("voxel {voxel} samples {samples}: go1 foot {:.3} {:.3} {:.3} (rej {:.2}; hulls {:.3} {:.3} {:.3}) | locoman gripper {:.3} {:.3} {:.3} (rej {:.2}; hulls {:.3} {:.3} {:.3})  {:.1}s", a.single_arm, a.bimanual, a.combined, a.rejected, a.hull[0], a.hull[1], a.hull[2], b.single_arm, b.bimanual, b.combined, b.rejected, b.hull[0], b.hull[1], b.hull[2], t.elapsed().as_secs_f64());
        }
    }
}
