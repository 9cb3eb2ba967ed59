//! The chapter-7 evaluation: Table 7.1 (the rows of skill policies on the 450 m mixed trail),
//! Table 7.2-style runs on trails with held-out classes, Fig. 7.8 (the learned policy's speed on
//! each class against the sweep's safe maximum), plots and camera/speed-map PNGs.

use super::demos::{SafeSpeeds, SessionLighting};
use super::perception::SpeedModel;
use super::pipeline::trail;
use super::skill::GaitSelector;
use super::sweep::uniform_trail;
use super::trail_run::{run_trail, SkillPolicy, TrailRun};
use super::walker::WalkerConfig;
use crate::error::TaskError;
use hilo_sim::{ColourJitter, RgbCamera, Terrain, TerrainClass};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The rows of Table 7.1.
pub fn table71_policies() -> Vec<SkillPolicy> {
    vec![
        SkillPolicy::Fixed { speed: 0.5 },
        SkillPolicy::Fixed { speed: 0.8 },
        SkillPolicy::Fixed { speed: 1.0 },
        SkillPolicy::Fixed { speed: 1.5 },
        SkillPolicy::SpeedOnly { gait_of: 1.0 },
        SkillPolicy::GaitOnly { speed: 0.8 },
        SkillPolicy::Operator,
        SkillPolicy::FullyAdaptive,
    ]
}

/// The learned speed on one class against its safe maximum.
#[derive(Debug, Clone, Serialize)]
pub struct ClassChoice {
    /// Class.
    pub class: TerrainClass,
    /// Held out of training.
    pub held_out: bool,
    /// Safe maximum from the sweep (m/s; NaN when not swept).
    pub safe_max: f64,
    /// Mean speed the learned policy selected (m/s).
    pub selected: f64,
    /// Its standard deviation over the decisions (m/s).
    pub selected_std: f64,
    /// Mean speed reached (m/s).
    pub achieved: f64,
    /// Failures on the 30 m stretch.
    pub failures: usize,
}

/// The whole evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct SemanticEval {
    /// Table 7.1: trail name and one run per policy.
    pub table71: (String, Vec<TrailRun>),
    /// Table 7.2: the learned policy on the other trails.
    pub table72: Vec<(String, TrailRun)>,
    /// Fig. 7.8.
    pub choices: Vec<ClassChoice>,
    /// Median milliseconds of one decision (render + network) on one core.
    pub decision_ms: f64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
}

/// Evaluation settings.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    /// Table 7.1's trail.
    pub trail: String,
    /// Table 7.2's trails.
    pub other_trails: Vec<String>,
    /// Simulated-time limit per run, as seconds per metre of trail.
    pub seconds_per_metre: f64,
    /// Low level.
    pub walker: WalkerConfig,
    /// Gait selector.
    pub selector: GaitSelector,
    /// Seed.
    pub seed: u64,
    /// Run Table 7.1.
    pub table71: bool,
    /// The camera's lighting per run (as in the demonstrations).
    pub lighting: SessionLighting,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig { trail: "mixed_450m".into(), other_trails: vec!["heldout_400m".into(), "mud_200m".into()], seconds_per_metre: 5.0, walker: WalkerConfig::default(), selector: GaitSelector::THESIS, seed: 1000, table71: true, lighting: SessionLighting::default() }
    }
}

/// Median time of one decision: render a frame and run the speed model, one core (ms).
pub fn decision_time_ms(model: &SpeedModel) -> f64 {
    let cam = RgbCamera::new(model.camera);
    let terrain = Terrain::Trail(trail("mixed_450m").unwrap_or_else(|_| uniform_trail(TerrainClass::Gravel, 1)));
    let px = cam.pixels();
    let (mut img, mut lab) = (vec![0.0f32; 3 * px], vec![0u8; px]);
    let mut ws = model.workspace();
    let mut times = Vec::new();
    for k in 0..41 {
        let t = std::time::Instant::now();
        let p = hilo_model::spatial::Vec3::new(20.0 + 7.3 * k as f64, 0.0, 0.28);
        cam.render(&terrain, &p, &hilo_model::spatial::Mat3::identity(), &ColourJitter::NONE, None, &mut img, &mut lab);
        std::hint::black_box(model.predict(&img, &mut ws));
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Runs the evaluation.
pub fn evaluate(model: &SpeedModel, safe: &SafeSpeeds, cfg: &EvalConfig) -> Result<SemanticEval, TaskError> {
    let t0 = std::time::Instant::now();
    let decision_ms = decision_time_ms(model);
    let main = trail(&cfg.trail)?;
    let limit = |len: f64| len * cfg.seconds_per_metre;
    let rows: Vec<Result<TrailRun, TaskError>> = if cfg.table71 { table71_policies().par_iter().map(|&p| run_trail(p, Some(model), Some(safe), &main, &cfg.walker, &cfg.selector, &cfg.lighting, cfg.seed, limit(main.length()))).collect() } else { Vec::new() };
    let table71 = (cfg.trail.clone(), rows.into_iter().collect::<Result<Vec<_>, _>>()?);
    let others: Vec<(String, hilo_sim::Trail)> = cfg.other_trails.iter().map(|n| trail(n).map(|t| (n.clone(), t))).collect::<Result<_, _>>()?;
    let table72: Vec<Result<(String, TrailRun), TaskError>> = others.par_iter().map(|(n, t)| run_trail(SkillPolicy::FullyAdaptive, Some(model), Some(safe), t, &cfg.walker, &cfg.selector, &cfg.lighting, cfg.seed + 1, limit(t.length())).map(|r| (n.clone(), r))).collect();
    let table72 = table72.into_iter().collect::<Result<Vec<_>, _>>()?;
    let choices: Vec<Result<ClassChoice, TaskError>> = TerrainClass::ALL
        .par_iter()
        .map(|&class| {
            let mut t = uniform_trail(class, cfg.seed + class.index() as u64);
            t.start_x = 0.0;
            t.segments[0].length = 30.0;
            let r = run_trail(SkillPolicy::FullyAdaptive, Some(model), Some(safe), &t, &cfg.walker, &cfg.selector, &cfg.lighting, cfg.seed + 7, limit(30.0))?;
            // skip the first 2 s (the start from rest)
            let sel: Vec<f64> = r.decisions.iter().filter(|d| d.time > 2.0).map(|d| d.skill.speed).collect();
            let n = sel.len().max(1) as f64;
            let mean = sel.iter().sum::<f64>() / n;
            let std = (sel.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            let safe_max = safe.0.iter().find(|(c, _)| *c == class).map_or(f64::NAN, |(_, v)| *v);
            Ok(ClassChoice { class, held_out: class.held_out(), safe_max, selected: mean, selected_std: std, achieved: r.mean_speed, failures: r.failures })
        })
        .collect();
    let choices = choices.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(SemanticEval { table71, table72, choices, decision_ms, wall_seconds: t0.elapsed().as_secs_f64() })
}

/// The report as text: Table 7.1, Table 7.2, Fig. 7.8.
pub fn text(r: &SemanticEval) -> String {
    let mut t = format!("Table 7.1 on {} ({:.0} m):\n", r.table71.0, r.table71.1.first().map_or(0.0, |x| x.length));
    t += &format!("{:<24} {:>10} {:>10} {:>9} {:>10}  failures at\n", "policy", "time min", "failures", "complete", "mean m/s");
    for run in &r.table71.1 {
        let sites: Vec<String> = run.failure_sites.iter().take(6).map(|(x, c, _)| format!("{:.0} m {}", x, c.name())).collect();
        t += &format!("{:<24} {:>10.2} {:>10} {:>9} {:>10.3}  {}\n", run.policy, run.time / 60.0, run.failures, run.completed, run.mean_speed, sites.join(", "));
    }
    t += "Table 7.2 (Fully-Adaptive):\n";
    for (name, run) in &r.table72 {
        t += &format!("  {:<16} {:>6.0} m  {:>6.2} min  failures {}  mean {:.3} m/s\n", name, run.length, run.time / 60.0, run.failures, run.mean_speed);
    }
    t += "Fig. 7.8 (selected speed vs safe maximum):\n";
    for c in &r.choices {
        t += &format!("  {:<14}{} safe max {:>5.2}  selected {:.2} +- {:.2}  achieved {:.2}  failures {}\n", c.class.name(), if c.held_out { "*" } else { " " }, c.safe_max, c.selected, c.selected_std, c.achieved, c.failures);
    }
    t += &format!("decision (render + network, one core): {:.2} ms median; evaluation {:.0} s\n", r.decision_ms, r.wall_seconds);
    t
}

/// Writes the plots: the Fully-Adaptive speed along the trail, Fig. 7.8's bars, and camera
/// frames with their predicted classes and speed maps.
pub fn write_plots(r: &SemanticEval, model: &SpeedModel, dir: &Path) -> Result<Vec<PathBuf>, TaskError> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| TaskError::Invalid(format!("cannot create {}: {e}", dir.display())))?;
    let viz = |p: &Path, e: hilo_viz::VizError| TaskError::Invalid(format!("{}: {e}", p.display()));
    let mut written = Vec::new();
    let mut plot = LinePlot::new("speed along the 450 m trail", "x [m]", "speed [m/s]");
    for run in r.table71.1.iter().filter(|run| matches!(run.policy.as_str(), "Fully-Adaptive" | "Fixed-Slow" | "Operator (demonstrator)")) {
        plot = plot.with(Series::line(&format!("{} commanded", run.policy), run.decisions.iter().map(|d| (d.x, d.skill.speed)).collect()));
        if run.policy == "Fully-Adaptive" {
            plot = plot.with(Series::line("Fully-Adaptive actual", run.decisions.iter().map(|d| (d.x, d.actual)).collect()));
        }
    }
    let p = dir.join("trail_speed.png");
    plot.save(&p).map_err(|e| viz(&p, e))?;
    written.push(p);
    let p = dir.join("safe_speed.png");
    let idx = |k: usize| k as f64;
    LinePlot::new("Fig. 7.8: selected speed vs the sweep's safe maximum (by class index)", "class (asphalt, gravel, pebbles, rock, shallow grass, deep grass, mud, moss*, mulch*, dirt*)", "speed [m/s]")
        .with(Series::line_markers("safe maximum", r.choices.iter().enumerate().map(|(k, c)| (idx(k), c.safe_max)).collect()))
        .with(Series::line_markers("selected", r.choices.iter().enumerate().map(|(k, c)| (idx(k), c.selected)).collect()))
        .with(Series::line_markers("achieved", r.choices.iter().enumerate().map(|(k, c)| (idx(k), c.achieved)).collect()))
        .save(&p)
        .map_err(|e| viz(&p, e))?;
    written.push(p);
    let p = dir.join("speed_maps.png");
    speed_map_sheet(model, &p)?;
    written.push(p);
    Ok(written)
}

/// The three colours of pixel `i` of a frame: the camera's, its predicted class's (sky blue for
/// sky) and its speed on a blue (0.3 m/s) → red (1.7 m/s) scale, dimmed outside the region.
fn panel_colours(model: &SpeedModel, img: &[f32], map: &[f32], pred: &[u8], i: usize) -> [hilo_viz::Rgb; 3] {
    use hilo_viz::Rgb;
    let px = map.len();
    let rgb = Rgb((img[i] * 255.0) as u8, (img[px + i] * 255.0) as u8, (img[2 * px + i] * 255.0) as u8);
    let class = match TerrainClass::from_index(pred[i] as usize) {
        Some(c) => {
            let m = c.material().colour;
            Rgb((m[0] * 255.0) as u8, (m[1] * 255.0) as u8, (m[2] * 255.0) as u8)
        }
        None => Rgb(150, 190, 240),
    };
    let v = ((map[i] - 0.3) / 1.4).clamp(0.0, 1.0);
    let speed = Rgb((255.0 * v) as u8, (80.0 + 100.0 * (1.0 - (2.0 * v - 1.0).abs())) as u8, (255.0 * (1.0 - v)) as u8);
    let inside = model.mask.binary_search(&i).is_ok();
    [rgb, class, if inside { speed } else { speed.shade(0.55) }]
}

/// A sheet of camera frames on the 450 m trail: image, predicted classes, speed map (rows).
pub fn speed_map_sheet(model: &SpeedModel, path: &Path) -> Result<(), TaskError> {
    use hilo_viz::{Canvas, Rgb};
    let cam = RgbCamera::new(model.camera);
    let (h, w) = (model.camera.height, model.camera.width);
    let px = h * w;
    let terrain = Terrain::Trail(trail("mixed_450m")?);
    let xs = [20.0, 38.0, 55.0, 88.0, 128.0, 168.0];
    let s = 3usize;
    let mut c = Canvas::new(xs.len() * (w * s + 6), 3 * (h * s + 6), Rgb(255, 255, 255));
    let mut ws = model.workspace();
    for (col, &x) in xs.iter().enumerate() {
        let (mut img, mut lab) = (vec![0.0f32; 3 * px], vec![0u8; px]);
        let p = hilo_model::spatial::Vec3::new(x, 0.0, 0.28 + terrain.height(x, 0.0));
        cam.render(&terrain, &p, &hilo_model::spatial::Mat3::identity(), &ColourJitter::NONE, None, &mut img, &mut lab);
        let (map, pred) = model.speed_map(&img, &mut ws);
        let ox = col * (w * s + 6);
        for r in 0..h {
            for q in 0..w {
                for (row, colr) in panel_colours(model, &img, &map, &pred, r * w + q).into_iter().enumerate() {
                    c.rect((ox + q * s) as i64, (row * (h * s + 6) + r * s) as i64, s as i64, s as i64, colr);
                }
            }
        }
    }
    c.save_png(path).map_err(|e| TaskError::Invalid(format!("{}: {e}", path.display())))
}

/// A GIF of the Fully-Adaptive policy on `trail` from `x0` for `seconds` (25 fps): the robot
/// over the trail's visible surface, and top left the camera frame, the predicted classes and
/// the speed map (region pixels bright) with the chosen speed and the class underfoot.
/// The camera's lighting is drawn once from `lighting`. Returns the frame count.
#[allow(clippy::too_many_arguments, reason = "one recording's inputs, each a different thing")]
pub fn write_gif(model: &SpeedModel, trail: &hilo_sim::Trail, walker: &WalkerConfig, selector: &GaitSelector, lighting: &SessionLighting, x0: f64, seconds: f64, seed: u64, path: &Path) -> Result<usize, TaskError> {
    use super::walker::SkillWalker;
    use hilo_viz::animation::{Ground, RobotGif};
    use hilo_viz::Rgb;
    let viz = |e: hilo_viz::VizError| TaskError::Invalid(format!("{}: {e}", path.display()));
    let mut w = SkillWalker::new(walker, trail, x0, seed)?;
    let terrain = Terrain::Trail(trail.clone());
    let cam = RgbCamera::new(model.camera);
    let (h, wd) = (model.camera.height, model.camera.width);
    let px = h * wd;
    let (mut img, mut lab) = (vec![0.0f32; 3 * px], vec![0u8; px]);
    let mut ws = model.workspace();
    let mut gif = RobotGif::create(path, w.world().model(), 640, 360, 25.0).map_err(viz)?;
    gif.view = (2.0, -1.9, 0.4);
    let height = |x: f64, y: f64| terrain.visible_height(x, y);
    let ground = Ground::Heights { height: &height, floor: -0.3, tile: 0.05 };
    let every = (0.04 / walker.control_dt).round().max(1.0) as usize;
    let mut rng = hilo_model::config::SplitMix64::new(seed);
    let jitter = lighting.sample(&mut rng);
    let t0 = w.time();
    let mut tick = 0usize;
    let mut err = None;
    while w.time() - t0 < seconds {
        let p = w.position();
        cam.render(&terrain, &p, &w.rotation(), &jitter, Some(&mut rng), &mut img, &mut lab);
        let speed = (model.predict(&img, &mut ws) as f64).clamp(0.5, 1.5);
        let (map, pred) = model.speed_map(&img, &mut ws);
        let skill = selector.skill(speed);
        w.set_skill(skill);
        let label = format!("{:.2} m/s  {:.1} Hz  on {}", speed, skill.frequency, trail.class_at(p.x).name());
        let failed = w.walk(w.decision_dt(), |world| {
            tick += 1;
            if !tick.is_multiple_of(every) || err.is_some() {
                return;
            }
            let contacts = world.sensors().foot_contact.clone();
            let r = gif.push_with(world.q(), &contacts, None, &ground, |c| {
                let s = 2i64;
                for r in 0..h {
                    for q in 0..wd {
                        for (panel, col) in panel_colours(model, &img, &map, &pred, r * wd + q).into_iter().enumerate() {
                            c.rect(8 + panel as i64 * (wd as i64 * s + 6) + q as i64 * s, 8 + r as i64 * s, s, s, col);
                        }
                    }
                }
                c.text(8, 8 + h as i64 * s + 6, &label, 2, Rgb(20, 20, 20));
            });
            if let Err(e) = r {
                err = Some(e);
            }
        });
        if let Some(e) = err.take() {
            return Err(viz(e));
        }
        if failed.is_some() {
            let x = w.position().x;
            w.reset_at(x)?;
        }
    }
    gif.finish().map_err(viz)
}
