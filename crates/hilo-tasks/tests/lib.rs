//! hilo-tasks tests: controllers in closed loop with the simulator.

mod cajun;
mod fuzz;
mod gait_transition;
mod platform;
mod versatile_jump;
mod walk;
