//! Solves one QP dump (`hilo bench control --dump-qp DIR` writes them) with hilo's `QpSolver`
//! `reps` times and prints the solution's agreement with the dumped x and the mean time; a
//! steady single workload for profilers (`valgrind --tool=callgrind`).
//! `cargo run --release -p hilo-control --example qp_dump_solve -- DIR/mpc_trot.json [reps] [warm|cold]`

use hilo_control::qp::QpSolver;
use hilo_control::qp::dump::QpDump;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).ok_or("usage: qp_dump_solve FILE.json [reps] [warm|cold]")?;
    let reps: usize = args.get(2).map_or(Ok(10_000), |s| s.parse())?;
    let warm_mode = args.get(3).map(String::as_str) == Some("warm");
    let dump: QpDump = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let b = dump.buffers()?;
    let p = b.problem();
    let warm = if warm_mode { dump.warm_start.as_slice() } else { &[] };
    let mut s = QpSolver::new(b.n, b.b_eq.len(), b.lb.len());
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(s.solve(std::hint::black_box(&p), warm));
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / reps as f64;
    let dx = s.x().iter().zip(&dump.solution.x).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    println!("{}: {:?}, {} iterations, {} active, max |x - x_dump| {dx:.1e}, {us:.3} µs per solve ({})", dump.name, s.status(), s.iterations(), s.active_set().len(), if warm_mode { "warm" } else { "cold" });
    Ok(())
}
