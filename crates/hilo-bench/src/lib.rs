//! Criterion benchmarks of hilo live in `benches/`; run `cargo bench -p hilo-bench`.
//! This crate is not a default workspace member, so `cargo nextest run` does not build criterion.
