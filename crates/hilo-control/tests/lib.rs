//! hilo-control integration tests: one binary (one link), one module per topic.

mod no_alloc;
mod no_alloc_controller;
mod no_alloc_wbc;
