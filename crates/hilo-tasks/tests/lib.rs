//! hilo-tasks tests: controllers in closed loop with the simulator.

mod walk;
