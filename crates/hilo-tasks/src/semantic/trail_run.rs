//! A skill policy over a whole trail (thesis Tables 7.1, 7.2): the policy decides at 3 Hz from
//! the camera frame, the walker follows; failures are counted and the robot is stood up where
//! it failed. The run ends at the trail's end or at a time limit.

use super::demos::{Operator, OperatorConfig, SafeSpeeds, SessionLighting};
use super::perception::SpeedModel;
use super::skill::{GaitSelector, Skill};
use super::walker::{Failure, SkillWalker, WalkerConfig};
use crate::error::TaskError;
use hilo_model::config::SplitMix64;
use hilo_sim::{RgbCamera, Terrain, TerrainClass, Trail};
use serde::{Deserialize, Serialize};

/// How speed and gait are chosen (the rows of Table 7.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SkillPolicy {
    /// A fixed speed with its selector gait (Fixed-Slow/Mean/Medium/Fast).
    Fixed {
        /// Speed (m/s).
        speed: f64,
    },
    /// The learned speed with the gait of a fixed speed (Speed-Only: the gait of 1.0 m/s).
    SpeedOnly {
        /// Speed whose gait is kept (m/s).
        gait_of: f64,
    },
    /// A fixed speed with the gait of the learned speed (Gait-Only: 0.8 m/s).
    GaitOnly {
        /// Speed (m/s).
        speed: f64,
    },
    /// The learned speed and its gait (the thesis's method).
    FullyAdaptive,
    /// The demonstrating operator (knows the terrain; the human-demonstration row).
    Operator,
}

impl SkillPolicy {
    /// Table 7.1's name of the row.
    pub fn name(&self) -> String {
        match self {
            SkillPolicy::Fixed { speed } => match *speed {
                s if (s - 0.5).abs() < 1e-9 => "Fixed-Slow".into(),
                s if (s - 0.8).abs() < 1e-9 => "Fixed-Mean".into(),
                s if (s - 1.0).abs() < 1e-9 => "Fixed-Medium".into(),
                s if (s - 1.5).abs() < 1e-9 => "Fixed-Fast".into(),
                s => format!("Fixed-{s:.2}"),
            },
            SkillPolicy::SpeedOnly { .. } => "Speed-Only".into(),
            SkillPolicy::GaitOnly { .. } => "Gait-Only".into(),
            SkillPolicy::FullyAdaptive => "Fully-Adaptive".into(),
            SkillPolicy::Operator => "Operator (demonstrator)".into(),
        }
    }

    /// Whether the policy needs the speed model.
    pub fn needs_model(&self) -> bool {
        matches!(self, SkillPolicy::SpeedOnly { .. } | SkillPolicy::GaitOnly { .. } | SkillPolicy::FullyAdaptive)
    }
}

/// Speeds per class during a run.
#[derive(Debug, Clone, Serialize)]
pub struct ClassSpeeds {
    /// Class under the base.
    pub class: TerrainClass,
    /// Mean commanded speed (m/s).
    pub commanded: f64,
    /// Mean forward speed (m/s).
    pub achieved: f64,
    /// Decisions counted.
    pub decisions: usize,
}

/// One decision of a run (for plots).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Decision {
    /// Time (s).
    pub time: f64,
    /// Base x (m).
    pub x: f64,
    /// The skill chosen.
    pub skill: Skill,
    /// Speed from the model (m/s; NaN without one).
    pub predicted: f64,
    /// Forward speed at the decision (m/s).
    pub actual: f64,
}

/// What a run measured.
#[derive(Debug, Clone, Serialize)]
pub struct TrailRun {
    /// Policy name.
    pub policy: String,
    /// Trail length (m).
    pub length: f64,
    /// Simulated seconds to the end (or to the limit).
    pub time: f64,
    /// Whether the end was reached.
    pub completed: bool,
    /// Failures.
    pub failures: usize,
    /// Where and why each failure happened (x m, class, kind).
    pub failure_sites: Vec<(f64, TerrainClass, Failure)>,
    /// Mean speed over the trail (m/s).
    pub mean_speed: f64,
    /// Speeds per class.
    pub per_class: Vec<ClassSpeeds>,
    /// Decisions (every one).
    pub decisions: Vec<Decision>,
}

/// Runs `policy` over `trail`. `model` is needed for the learned policies, `safe` for the
/// operator; the camera's lighting is drawn once from `lighting`. The limit is `time_limit`
/// simulated seconds.
#[allow(clippy::too_many_arguments, reason = "one run's inputs, each a different thing")]
pub fn run_trail(policy: SkillPolicy, model: Option<&SpeedModel>, safe: Option<&SafeSpeeds>, trail: &Trail, walker: &WalkerConfig, selector: &GaitSelector, lighting: &SessionLighting, seed: u64, time_limit: f64) -> Result<TrailRun, TaskError> {
    if policy.needs_model() && model.is_none() {
        return Err(TaskError::Invalid(format!("{} needs a speed model", policy.name())));
    }
    let mut w = SkillWalker::new(walker, trail, trail.start_x, seed)?;
    let terrain = Terrain::Trail(trail.clone());
    let camera = model.map(|m| RgbCamera::new(m.camera));
    let mut ws = model.map(|m| m.workspace());
    let px = camera.as_ref().map_or(0, |c| c.pixels());
    let (mut image, mut labels) = (vec![0.0f32; 3 * px], vec![0u8; px]);
    let mut rng = SplitMix64::new(seed ^ 0x5EED);
    let jitter = lighting.sample(&mut rng);
    let mut operator = Operator::new(OperatorConfig::default(), seed);
    let dt = w.decision_dt();
    let end = trail.end_x();
    let mut run = TrailRun { policy: policy.name(), length: trail.length(), time: 0.0, completed: false, failures: 0, failure_sites: Vec::new(), mean_speed: 0.0, per_class: Vec::new(), decisions: Vec::new() };
    let mut acc: Vec<(TerrainClass, f64, f64, usize)> = Vec::new();
    let t0 = w.time();
    while w.time() - t0 < time_limit {
        let p = w.position();
        if p.x >= end {
            run.completed = true;
            break;
        }
        let predicted = match (model, camera.as_ref(), ws.as_mut()) {
            (Some(m), Some(cam), Some(ws)) if policy.needs_model() => {
                cam.render(&terrain, &p, &w.rotation(), &jitter, Some(&mut rng), &mut image, &mut labels);
                (m.predict(&image, ws) as f64).clamp(0.5, 1.5)
            }
            _ => f64::NAN,
        };
        let skill = match policy {
            SkillPolicy::Fixed { speed } => selector.skill(speed),
            SkillPolicy::SpeedOnly { gait_of } => selector.skill_with_gait_of(predicted, gait_of),
            SkillPolicy::GaitOnly { speed } => selector.skill_with_gait_of(speed, predicted),
            SkillPolicy::FullyAdaptive => selector.skill(predicted),
            SkillPolicy::Operator => selector.skill(operator.command(trail, p.x, safe.ok_or_else(|| TaskError::Invalid("the operator needs the safe speeds".into()))?, dt)),
        };
        let actual = w.speed();
        run.decisions.push(Decision { time: w.time() - t0, x: p.x, skill, predicted, actual });
        let class = trail.class_at(p.x);
        match acc.iter_mut().find(|a| a.0 == class) {
            Some(a) => {
                a.1 += skill.speed;
                a.2 += actual;
                a.3 += 1;
            }
            None => acc.push((class, skill.speed, actual, 1)),
        }
        w.set_skill(skill);
        if let Some(f) = w.walk(dt, |_| {}) {
            run.failures += 1;
            let x = w.position().x;
            run.failure_sites.push((x, trail.class_at(x), f));
            w.reset_at(x.min(end))?;
        }
    }
    run.time = w.time() - t0;
    run.mean_speed = (w.position().x - trail.start_x).min(trail.length()) / run.time.max(1e-9);
    run.per_class = acc.into_iter().map(|(class, c, a, n)| ClassSpeeds { class, commanded: c / n as f64, achieved: a / n as f64, decisions: n }).collect();
    Ok(run)
}
