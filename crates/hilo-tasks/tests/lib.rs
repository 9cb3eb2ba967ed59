//! hilo-tasks tests: controllers in closed loop with the simulator.

mod gait_transition;
mod walk;
