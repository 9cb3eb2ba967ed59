//! LocoMan (thesis chapter 8): the Go1 with calf-mounted manipulators under the unified
//! whole-body controller and the robot commander of hilo-control, simulated in hilo-sim, and the
//! chapter's evaluations (Table 8.4 tracking, square drawing, Fig. 8.4 workspace, pick-and-place,
//! the mode-switch sequence) and keyboard teleoperation.

pub mod bimanual_pick;
pub mod entry;
pub mod hull;
pub mod sequence;
pub mod pick;
pub mod sim;
pub mod table84;
pub mod teleop;
pub mod workspace;
