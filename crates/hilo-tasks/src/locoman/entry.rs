//! `hilo eval locoman`: the chapter-8 evaluations, options from `--set KEY=VALUE`.

use super::sequence::{mode_sequence, SequenceReport};
use super::sim::LocomanSimConfig;
use super::table84::{run_set, square_set, table84_sets, table84_text, TrackingRow};
use super::workspace::{workspace, WorkspaceConfig, WorkspaceVolumes};
use crate::config::parse_set;
use crate::error::TaskError;
use crate::registry::{as_bool, as_number, as_string};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Keys `hilo eval locoman --set` takes.
pub const EVAL_KEYS: &str = "script, table84, pick, pick.trials, pick.seed, carry, carry.trials, carry.seed, bimanual_pick, bimanual_pick.trials, square, workspace, workspace.samples, workspace.voxel, sequence, sequence.speed, bench, plots, gif";

/// What `hilo eval locoman` runs.
#[derive(Debug, Clone)]
pub struct LocomanEvalConfig {
    /// Table 8.4 (five trajectory sets).
    pub table84: bool,
    /// The square-drawing test.
    pub square: bool,
    /// Fig. 8.4 workspace volumes (Go1 foot and LocoMan gripper).
    pub workspace: Option<WorkspaceConfig>,
    /// The mode-switch sequence, walking at this speed (m/s).
    pub sequence: Option<f64>,
    /// Time the WBC beside the 12-joint WBIC.
    pub bench: bool,
    /// Folder for plots (desired vs actual).
    pub plots: Option<PathBuf>,
    /// GIF of the mode-switch sequence.
    pub gif: Option<PathBuf>,
    /// A user trajectory file to run (TOML, [`super::table84::ScriptFile`]).
    pub script: Option<PathBuf>,
    /// Pick-and-place trials and the seed of their cube poses (`None`: skip).
    pub pick: Option<(usize, u64)>,
    /// Carry trials (pick, then 2 m of loco-manipulation) and their seed (`None`: skip).
    pub carry: Option<(usize, u64)>,
    /// Bimanual pick trials, seed 1 (`None`, the default: skip; it misses its target, docs).
    pub bimanual_pick: Option<usize>,
}

impl Default for LocomanEvalConfig {
    fn default() -> Self {
        LocomanEvalConfig { table84: true, square: true, workspace: Some(WorkspaceConfig::default()), sequence: Some(0.3), bench: true, plots: None, gif: None, script: None, pick: Some((20, 1)), carry: Some((20, 1)), bimanual_pick: None }
    }
}

/// Workspace volumes of the Go1 foot and the LocoMan gripper, with the thesis's.
#[derive(Debug, Clone, Serialize)]
pub struct WorkspaceReport {
    /// How they were measured.
    pub config: WorkspaceConfig,
    /// Go1 foot.
    pub go1_foot: WorkspaceVolumes,
    /// LocoMan gripper centre.
    pub locoman_gripper: WorkspaceVolumes,
    /// Thesis Fig. 8.4 (single, bimanual, combined; Go1 then LocoMan), m³.
    pub thesis: [[f64; 3]; 2],
}

/// Median step times, µs, in one run (CPU named by the caller).
#[derive(Debug, Clone, Serialize)]
pub struct WbcBench {
    /// `UnifiedWbc::step`, 20-joint LocoMan, single-gripper mode.
    pub unified_wbc_locoman_us: f64,
    /// Full LocoMan control tick.
    pub locoman_tick_us: f64,
    /// `Wbic::step`, 12-joint Go1 trot.
    pub wbic_go1_us: f64,
}

/// Everything `hilo eval locoman` measured.
#[derive(Debug, Clone, Serialize, Default)]
pub struct LocomanReport {
    /// Table 8.4 rows.
    pub table84: Vec<TrackingRow>,
    /// The square-drawing test.
    pub square: Option<TrackingRow>,
    /// Workspace volumes.
    pub workspace: Option<WorkspaceReport>,
    /// Mode-switch sequence.
    pub sequence: Option<SequenceReport>,
    /// WBC timings.
    pub bench: Option<WbcBench>,
    /// The user script's tracking.
    pub script: Option<TrackingRow>,
    /// Pick-and-place trials.
    pub pick: Option<super::pick::PickReport>,
    /// Carry trials.
    pub carry: Option<super::pick::PickReport>,
    /// Bimanual pick trials.
    pub bimanual_pick: Option<super::bimanual_pick::BimanualPickReport>,
}

/// Parses `--set` options.
pub fn config_from_sets(sets: &[String]) -> Result<LocomanEvalConfig, TaskError> {
    let mut c = LocomanEvalConfig::default();
    for s in sets {
        let (k, v) = parse_set(s)?;
        match k.as_str() {
            "table84" => c.table84 = as_bool(&k, &v)?,
            "square" => c.square = as_bool(&k, &v)?,
            "workspace" => c.workspace = if as_bool(&k, &v)? { c.workspace.or(Some(WorkspaceConfig::default())) } else { None },
            "workspace.samples" => c.workspace.get_or_insert_with(WorkspaceConfig::default).samples = as_number(&k, &v)? as usize,
            "workspace.voxel" => c.workspace.get_or_insert_with(WorkspaceConfig::default).voxel = as_number(&k, &v)?,
            "sequence" => c.sequence = if as_bool(&k, &v)? { c.sequence.or(Some(0.3)) } else { None },
            "sequence.speed" => c.sequence = Some(as_number(&k, &v)?),
            "bench" => c.bench = as_bool(&k, &v)?,
            "plots" => c.plots = Some(PathBuf::from(as_string(&k, &v)?)),
            "gif" => c.gif = Some(PathBuf::from(as_string(&k, &v)?)),
            "script" => c.script = Some(PathBuf::from(as_string(&k, &v)?)),
            "pick" => c.pick = if as_bool(&k, &v)? { c.pick.or(Some((20, 1))) } else { None },
            "pick.trials" => c.pick = Some((as_number(&k, &v)? as usize, c.pick.map_or(1, |p| p.1))),
            "pick.seed" => c.pick = Some((c.pick.map_or(20, |p| p.0), as_number(&k, &v)? as u64)),
            "carry" => c.carry = if as_bool(&k, &v)? { c.carry.or(Some((20, 1))) } else { None },
            "carry.trials" => c.carry = Some((as_number(&k, &v)? as usize, c.carry.map_or(1, |p| p.1))),
            "carry.seed" => c.carry = Some((c.carry.map_or(20, |p| p.0), as_number(&k, &v)? as u64)),
            "bimanual_pick" => c.bimanual_pick = if as_bool(&k, &v)? { c.bimanual_pick.or(Some(20)) } else { None },
            "bimanual_pick.trials" => c.bimanual_pick = Some(as_number(&k, &v)? as usize),
            _ => return Err(TaskError::Invalid(format!("unknown option `{k}` (locoman takes {EVAL_KEYS})"))),
        }
    }
    if let Some(w) = &c.workspace
        && (w.samples == 0 || w.voxel.is_nan() || w.voxel <= 0.0)
    {
        return Err(TaskError::Invalid(format!("workspace.samples must be > 0 and workspace.voxel > 0, got {} and {}", w.samples, w.voxel)));
    }
    Ok(c)
}

fn sim_err(e: hilo_sim::SimError) -> TaskError {
    TaskError::Invalid(format!("simulation: {e}"))
}

/// Runs the evaluations of `c`.
pub fn evaluate(c: &LocomanEvalConfig) -> Result<LocomanReport, TaskError> {
    let model = hilo_model::robots::locoman();
    let cfg = LocomanSimConfig::default();
    let mut r = LocomanReport::default();
    if let Some(path) = &c.script {
        let set = super::table84::script_set(path).map_err(TaskError::Invalid)?;
        r.script = Some(run_set(&model, &set, cfg).map_err(sim_err)?);
    }
    if c.table84 {
        for set in table84_sets() {
            r.table84.push(run_set(&model, &set, cfg).map_err(sim_err)?);
        }
    }
    if c.square {
        r.square = Some(run_set(&model, &square_set(), cfg).map_err(sim_err)?);
    }
    if let Some(w) = &c.workspace {
        let go1 = hilo_model::robots::go1();
        let ids = |m: &hilo_model::Model, a: &str, b: &str| -> Result<[usize; 2], TaskError> { Ok([m.frame_id(a).map_err(|e| TaskError::Invalid(e.to_string()))?, m.frame_id(b).map_err(|e| TaskError::Invalid(e.to_string()))?]) };
        r.workspace = Some(WorkspaceReport {
            config: *w,
            go1_foot: workspace(&go1, ids(&go1, "FR_foot", "FL_foot")?, w),
            locoman_gripper: workspace(&model, ids(&model, "FR_gripper", "FL_gripper")?, w),
            thesis: [[0.34, 0.38, 0.63], [0.68, 0.83, 1.14]],
        });
    }
    if let Some((trials, seed)) = c.pick {
        if trials == 0 {
            return Err(TaskError::Invalid("pick.trials must be > 0".into()));
        }
        r.pick = Some(super::pick::pick_and_place(&model, trials, seed).map_err(sim_err)?);
    }
    if let Some((trials, seed)) = c.carry {
        if trials == 0 {
            return Err(TaskError::Invalid("carry.trials must be > 0".into()));
        }
        r.carry = Some(super::pick::pick_and_place_with(&model, &super::pick::PickConfig::carry(), trials, seed).map_err(sim_err)?);
    }
    if let Some(trials) = c.bimanual_pick {
        if trials == 0 {
            return Err(TaskError::Invalid("bimanual_pick.trials must be > 0".into()));
        }
        r.bimanual_pick = Some(super::bimanual_pick::bimanual_pick(&model, &super::bimanual_pick::BimanualPickConfig::default(), trials, 1).map_err(sim_err)?);
    }
    if let Some(speed) = c.sequence {
        r.sequence = Some(mode_sequence(&model, speed, c.gif.as_deref(), cfg).map_err(sim_err)?);
    }
    if c.bench {
        let b = hilo_control::bench::bench_control(&hilo_control::bench::BenchOptions::default());
        r.bench = Some(WbcBench { unified_wbc_locoman_us: b.wbc_step_locoman.median_us, locoman_tick_us: b.locoman_tick.median_us, wbic_go1_us: b.wbc_step.median_us });
    }
    if let Some(dir) = &c.plots {
        write_plots(&r, dir)?;
    }
    Ok(r)
}

/// The report as text.
pub fn text(r: &LocomanReport) -> String {
    let mut s = String::new();
    if let Some(row) = &r.script {
        s += &table84_text(std::slice::from_ref(row));
    }
    if !r.table84.is_empty() {
        s += &table84_text(&r.table84);
    }
    if let Some(sq) = &r.square {
        s += &format!(
            "square drawing (0.25 × 0.1 × 0.25 m): gripper {:.2} mm ({:.2} truth) [thesis 1.06], {:.4} rad; torso {:.2} mm, {:.4} rad [thesis 0.023]\n",
            sq.estimator.eef_translation_mm.unwrap_or(f64::NAN),
            sq.truth.eef_translation_mm.unwrap_or(f64::NAN),
            sq.estimator.eef_rotation_rad.unwrap_or(f64::NAN),
            sq.estimator.torso_translation_mm,
            sq.estimator.torso_rotation_rad
        );
    }
    if let Some(w) = &r.workspace {
        s += &format!("workspace (m³; {} samples, {} m voxels): single-arm / bimanual / combined\n", w.config.samples, w.config.voxel);
        s += &format!("  Go1 foot         {:.3} / {:.3} / {:.3}  [thesis 0.34 / 0.38 / 0.63]\n", w.go1_foot.single_arm, w.go1_foot.bimanual, w.go1_foot.combined);
        s += &format!("  LocoMan gripper  {:.3} / {:.3} / {:.3}  [thesis 0.68 / 0.83 / 1.14]\n", w.locoman_gripper.single_arm, w.locoman_gripper.bimanual, w.locoman_gripper.combined);
        let (g, l) = (w.go1_foot.hull, w.locoman_gripper.hull);
        s += &format!("  convex hulls of the same points: Go1 foot {:.3} / {:.3} / {:.3}, LocoMan gripper {:.3} / {:.3} / {:.3}\n", g[0], g[1], g[2], l[0], l[1], l[2]);
        let (g, l) = (w.go1_foot.bound, w.locoman_gripper.bound);
        s += &format!(
            "  reach bound (balls of the reach radius, {:.3} / {:.3} m, about the hips): Go1 foot {:.3} / {:.3} / {:.3}, LocoMan gripper {:.3} / {:.3} / {:.3}\n",
            w.go1_foot.reach, w.locoman_gripper.reach, g[0], g[1], g[2], l[0], l[1], l[2]
        );
        s += &format!(
            "  gain             {:.2}× / {:.2}× / {:.2}×  [thesis 2.00× / 2.18× / 1.81×]\n",
            w.locoman_gripper.single_arm / w.go1_foot.single_arm,
            w.locoman_gripper.bimanual / w.go1_foot.bimanual,
            w.locoman_gripper.combined / w.go1_foot.combined
        );
    }
    for p in [&r.pick, &r.carry].into_iter().flatten() {
        s += &super::pick::pick_text(p);
    }
    if let Some(b) = &r.bimanual_pick {
        s += &super::bimanual_pick::bimanual_pick_text(b);
    }
    if let Some(q) = &r.sequence {
        s += &format!(
            "mode sequence: {} (max tilt {:.3} rad outside sitting), walking speeds {:?} m/s, bimanual gripper tracking {:.1} / {:.1} mm ({:.1} / {:.1} truth)\n",
            if q.fell { "FELL" } else { "no fall" },
            q.max_tilt,
            q.walk_speeds.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
            q.bimanual_tracking[0] * 1e3,
            q.bimanual_tracking[1] * 1e3,
            q.bimanual_tracking_truth[0] * 1e3,
            q.bimanual_tracking_truth[1] * 1e3
        );
        for st in &q.steps {
            s += &format!("  {:<28} t {:>6.2} s  mode {:<32} torso z {:.3} m, pitch {:+.2} rad\n", st.name, st.end_time, st.mode, st.torso_height, st.torso_pitch);
        }
    }
    if let Some(b) = &r.bench {
        s += &format!("WBC step (median, one core): LocoMan 20 joints {:.1} µs (tick {:.1} µs); Go1 12 joints {:.1} µs\n", b.unified_wbc_locoman_us, b.locoman_tick_us, b.wbic_go1_us);
    }
    s
}

/// Desired vs actual plots of the square test and the Table 8.4 gripper set with torso motion,
/// and the mode sequence's torso and gripper traces.
pub fn write_plots(r: &LocomanReport, dir: &Path) -> Result<Vec<PathBuf>, TaskError> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).map_err(|e| TaskError::Invalid(format!("cannot create {}: {e}", dir.display())))?;
    let viz = |p: &Path, e: hilo_viz::VizError| TaskError::Invalid(format!("{}: {e}", p.display()));
    let mut out = Vec::new();
    let mut rows: Vec<(&str, &TrackingRow)> = r.table84.iter().filter(|t| t.name.starts_with("Gripper-M w torso")).map(|t| ("table84_gripper", t)).collect();
    if let Some(sq) = &r.square {
        rows.push(("square", sq));
    }
    if let Some(sc) = &r.script {
        rows.push(("script", sc));
    }
    for (stem, row) in rows {
        let p = dir.join(format!("{stem}.png"));
        let axis = |k: usize, des: bool| row.trace.iter().map(|t| (t.0, if des { t.1[k] } else { t.2[k] })).collect::<Vec<_>>();
        let mut plot = LinePlot::new(&format!("{}: gripper desired vs estimated", row.name), "t [s]", "position [m]");
        for (k, n) in ["x", "y", "z"].iter().enumerate() {
            plot = plot.with(Series::line(&format!("{n} desired"), axis(k, true))).with(Series::line(&format!("{n} actual"), axis(k, false)));
        }
        plot.save(&p).map_err(|e| viz(&p, e))?;
        out.push(p);
        let p = dir.join(format!("{stem}_yz.png"));
        LinePlot::new(&format!("{}: gripper path (y-z)", row.name), "y [m]", "z [m]")
            .with(Series::line("desired", row.trace.iter().map(|t| (t.1[1], t.1[2])).collect()))
            .with(Series::line("actual", row.trace.iter().map(|t| (t.2[1], t.2[2])).collect()))
            .save(&p)
            .map_err(|e| viz(&p, e))?;
        out.push(p);
    }
    if let Some(q) = &r.sequence {
        let p = dir.join("mode_sequence.png");
        LinePlot::new("mode sequence: torso and right gripper (truth)", "t [s]", "m / rad")
            .with(Series::line("torso z [m]", q.trace.iter().map(|t| (t.0, t.1)).collect()))
            .with(Series::line("torso pitch [rad]", q.trace.iter().map(|t| (t.0, t.2)).collect()))
            .with(Series::line("gripper z [m]", q.trace.iter().map(|t| (t.0, t.4)).collect()))
            .save(&p)
            .map_err(|e| viz(&p, e))?;
        out.push(p);
    }
    Ok(out)
}

/// `hilo eval locoman --set …`: the report as JSON and as text.
pub fn eval(sets: &[String]) -> Result<(serde_json::Value, String), TaskError> {
    let c = config_from_sets(sets)?;
    let r = evaluate(&c)?;
    let json = serde_json::to_value(&r).map_err(|e| TaskError::Invalid(e.to_string()))?;
    Ok((json, text(&r)))
}
