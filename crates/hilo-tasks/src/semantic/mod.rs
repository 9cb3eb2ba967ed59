//! Semantics-aware speed and gait selection (thesis chapter 7), the simulated counterpart: A1
//! walks trails of terrain classes ([`hilo_sim::material`]) under convex MPC; a skill policy
//! looks at the trail through an RGB camera and picks a speed (a segmentation network's last
//! hidden layer → a per-pixel speed map → its mean over the ground ahead) and the gait of that
//! speed (the gait selector of Fig. 7.3). See docs/semantic_skills.md.

pub mod demos;
pub mod entry;
pub mod eval;
pub mod perception;
pub mod pipeline;
pub mod selector_search;
pub mod skill;
pub mod sweep;
pub mod trail_run;
pub mod walker;

pub use demos::{DemoConfig, DemoSet, Operator, OperatorConfig, SafeSpeeds};
pub use perception::{Features, PerceptionConfig, SpeedModel};
pub use pipeline::{PipelineConfig, PipelineReport};
pub use skill::{GaitSelector, Skill};
pub use sweep::{sweep, sweep_text, SweepConfig, SweepReport};
pub use trail_run::{run_trail, SkillPolicy, TrailRun};
pub use walker::{Failure, SkillWalker, WalkerConfig};
