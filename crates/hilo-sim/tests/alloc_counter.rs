//! The counting allocator lives in hilo-testkit (shared by every crate's tests).

pub use hilo_testkit::{allocations, allocations_global};
