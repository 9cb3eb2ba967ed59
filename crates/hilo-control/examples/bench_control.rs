//! Runs the hilo-control bench and prints a table plus the JSON report.
//! `cargo run --release -p hilo-control --example bench_control`

use hilo_control::bench::{BenchOptions, bench_control};

fn main() {
    let report = bench_control(&BenchOptions::default());
    println!("{:<28} {:>10} {:>10} {:>6} {:>6} {:>6} {:>6}", "case", "median µs", "min µs", "vars", "rows", "iters", "active");
    for c in report.cases() {
        println!("{:<28} {:>10.3} {:>10.3} {:>6} {:>6} {:>6} {:>6}", c.name, c.median_us, c.min_us, c.vars, c.rows, c.iterations, c.active);
    }
    println!("{}", serde_json::to_string(&report).expect("report serialises"));
}
