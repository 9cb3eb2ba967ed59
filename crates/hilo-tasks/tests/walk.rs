//! Closed-loop locomotion in hilo-sim (issue 4's acceptance runs live here).

use hilo_control::gait::GaitPreset;
use hilo_control::stance::StanceSolver;
use hilo_tasks::walk::{run_walk, WalkConfig};

#[test]
fn go1_stands_with_the_qp_stance() {
    let cfg = WalkConfig { speed: 0.0, seconds: 3.0, settle: 1.0, gait: GaitPreset::SlowTrot, solver: StanceSolver::Qp, ..WalkConfig::default() };
    let r = run_walk(&cfg, None, |_| {}).unwrap();
    eprintln!("{r:?}");
    assert!(!r.fell);
}
