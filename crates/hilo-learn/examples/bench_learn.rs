//! Prints the `hilo bench learn` report as JSON:
//! `cargo run --release -p hilo-learn --example bench_learn`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let report = hilo_learn::bench::bench_learn(&hilo_learn::bench::LearnBenchConfig::default());
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
