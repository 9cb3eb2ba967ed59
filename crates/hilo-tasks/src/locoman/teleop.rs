//! Keyboard teleoperation of LocoMan (`hilo play --task locoman --teleop`): single keys turned
//! into the robot commander's inputs — mode switches, walking velocity, 6-D nudges of the torso,
//! a gripper or a foot, the jaws.
//!
//! The thesis teleoperates through a vision-based motion-capture rig (§8.4.4) or a joystick; a
//! keyboard is the input every machine has. Each key press changes one command by one step, and
//! the command holds until the next press (no key repeat needed):
//! - modes: `1` stance, `2` locomotion, `3` loco-manipulation, `4` / `5` right / left
//!   single-gripper, `6` / `7` right / left single-foot manipulation, `8` bimanual (the robot
//!   kneels and sits upright on its rear calves, ≈ 20 s). A switch between two modes without a
//!   direct switcher goes through stance (e.g. walking → gripper: stop on four feet, stance, lift).
//! - walking (modes 2, 3): `w`/`s` forward speed ± [`TeleopConfig::speed_step`], `a`/`d` lateral,
//!   `q`/`e` yaw rate, space stops; limits [`TeleopConfig::max_velocity`].
//! - stance and manipulation: `w`/`s` ±x, `a`/`d` ±y (the torso's heading axes), `r`/`f` ±z by
//!   [`TeleopConfig::position_step`]; `u`/`o` roll, `i`/`k` pitch, `j`/`l` yaw by
//!   [`TeleopConfig::rotation_step`] (not for a foot); `t` toggles whether they move the torso or
//!   the manipulating gripper / foot (stance always moves the torso; in bimanual mode `t` toggles
//!   between the right and the left gripper, the torso is held by the rear legs). Each nudge moves the
//!   effector's final target and glides there in [`TeleopConfig::move_time`], so presses faster
//!   than the glide accumulate.
//! - `g` opens or closes the jaw of the manipulating gripper (the right one outside the gripper
//!   modes); `h` or `?` prints the keys; `x`, Esc or Ctrl-C quits.
//!
//! [`Teleop::key`] applies one key to a [`LocomanSim`] and returns what it did as a line of text;
//! the terminal, pacing and rendering are the CLI's.

use super::sim::{LocomanSim, LocomanSimConfig};
use hilo_model::Model;
use hilo_sim::{SimError, Terrain};
use std::path::Path;
use hilo_control::locoman::commander::{Effector, Keyframe, PoseScript, WalkCommand};
use hilo_control::wbc::{Mode, Side};
use hilo_model::robots::locoman::JAW_RANGE;
use hilo_model::rpy::{matrix_to_rpy, rpy_to_matrix};
use hilo_model::spatial::Vec3;

/// The key map as printed by `h`.
pub const HELP: &str = "modes: 1 stance  2 walk  3 loco-manipulation  4/5 right/left gripper  6/7 right/left foot  8 bimanual (sit upright)
walking: w/s forward ±  a/d left/right ±  q/e turn ±  space stop
stance/manipulation: w/s a/d r/f move x/y/z  u/o i/k j/l roll/pitch/yaw  t torso <-> effector (bimanual: right <-> left)  g jaw
h help  x/Esc/Ctrl-C quit";

/// Step sizes and limits of the keys (module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TeleopConfig {
    /// Forward and lateral speed change per press, m/s.
    pub speed_step: f64,
    /// Yaw-rate change per press, rad/s.
    pub yaw_step: f64,
    /// Largest |forward|, |lateral| speed (m/s) and |yaw rate| (rad/s).
    pub max_velocity: [f64; 3],
    /// Position nudge per press, m.
    pub position_step: f64,
    /// Rotation nudge per press, rad.
    pub rotation_step: f64,
    /// Time a nudge glides over, s.
    pub move_time: f64,
}

impl Default for TeleopConfig {
    fn default() -> Self {
        // 0.3 m/s is where the committed trot was measured (docs/locoman.md); the limits leave
        // some room above it
        TeleopConfig { speed_step: 0.05, yaw_step: 0.1, max_velocity: [0.5, 0.2, 0.8], position_step: 0.01, rotation_step: 0.05, move_time: 0.25 }
    }
}

/// The teleoperator's state: the walking command, the nudge target, the jaws.
#[derive(Debug, Clone)]
pub struct Teleop {
    /// Key steps and limits.
    pub config: TeleopConfig,
    walk: WalkCommand,
    torso_keys: bool,
    jaw_open: [bool; 2],
    quit: bool,
}

fn walking(m: Mode) -> bool {
    matches!(m, Mode::Locomotion | Mode::LocoManipulation)
}

/// Short name of a mode for status lines.
pub fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Stance => "stance",
        Mode::Locomotion => "locomotion",
        Mode::LocoManipulation => "loco-manipulation",
        Mode::SingleGripper { side: Side::Right } => "right gripper",
        Mode::SingleGripper { side: Side::Left } => "left gripper",
        Mode::SingleFoot { leg: 0 } => "right foot",
        Mode::SingleFoot { leg: 1 } => "left foot",
        Mode::SingleFoot { .. } => "rear foot",
        Mode::Bimanual => "bimanual",
    }
}

impl Teleop {
    /// A teleoperator with `config`, standing still, jaws closed.
    pub fn new(config: TeleopConfig) -> Self {
        Teleop { config, walk: WalkCommand::default(), torso_keys: false, jaw_open: [false; 2], quit: false }
    }

    /// True once a quit key was pressed.
    pub fn quit(&self) -> bool {
        self.quit
    }

    /// The walking command now.
    pub fn walk(&self) -> WalkCommand {
        self.walk
    }

    /// Applies `key` to `sim` and says what it did.
    pub fn key(&mut self, key: char, sim: &mut LocomanSim) -> String {
        let c = self.config;
        let mode = sim.commander.final_mode();
        match key {
            'x' | 'X' | '\u{1b}' | '\u{3}' => {
                self.quit = true;
                "quit".into()
            }
            'h' | '?' => HELP.into(),
            '1' => self.switch(sim, Mode::Stance),
            '2' => self.switch(sim, Mode::Locomotion),
            '3' => self.switch(sim, Mode::LocoManipulation),
            '4' => self.switch(sim, Mode::SingleGripper { side: Side::Right }),
            '5' => self.switch(sim, Mode::SingleGripper { side: Side::Left }),
            '6' => self.switch(sim, Mode::SingleFoot { leg: 0 }),
            '7' => self.switch(sim, Mode::SingleFoot { leg: 1 }),
            '8' => self.switch(sim, Mode::Bimanual),
            'g' => {
                let side = match mode {
                    Mode::SingleGripper { side } => side.index(),
                    Mode::Bimanual => usize::from(self.torso_keys),
                    _ => 0,
                };
                self.jaw_open[side] = !self.jaw_open[side];
                sim.controller.set_jaw(side, if self.jaw_open[side] { JAW_RANGE.1 } else { JAW_RANGE.0 });
                format!("{} jaw {}", ["right", "left"][side], if self.jaw_open[side] { "open" } else { "closed" })
            }
            't' => {
                self.torso_keys = !self.torso_keys;
                if mode == Mode::Bimanual {
                    format!("keys move the {} gripper", if self.torso_keys { "left" } else { "right" })
                } else {
                    format!("keys move the {}", if self.torso_keys { "torso" } else { "manipulating effector" })
                }
            }
            _ if walking(mode) => {
                let (k, d) = match key {
                    'w' => (0, c.speed_step),
                    's' => (0, -c.speed_step),
                    'a' => (1, c.speed_step),
                    'd' => (1, -c.speed_step),
                    'q' => (2, c.yaw_step),
                    'e' => (2, -c.yaw_step),
                    ' ' => {
                        self.walk.velocity = [0.0; 3];
                        sim.commander.set_walk(self.walk);
                        return "stop".into();
                    }
                    _ => return format!("key {key:?} does nothing while walking (h: help)"),
                };
                // rounded to the step so that + then − returns to exactly zero
                let v = &mut self.walk.velocity;
                v[k] = (((v[k] + d) / d.abs()).round() * d.abs()).clamp(-c.max_velocity[k], c.max_velocity[k]);
                let v = *v;
                sim.commander.set_walk(self.walk);
                format!("velocity {:+.2} m/s, {:+.2} m/s, {:+.2} rad/s", v[0], v[1], v[2])
            }
            _ => self.nudge(key, sim, mode),
        }
    }

    /// Queues the switchers from the final queued mode to `target`, through stance where no
    /// direct switcher exists.
    fn switch(&mut self, sim: &mut LocomanSim, target: Mode) -> String {
        let from = sim.commander.final_mode();
        if from == target {
            return format!("already {}", mode_name(target));
        }
        let direct = from == Mode::Stance || target == Mode::Stance || (walking(from) && walking(target));
        let route: &[Mode] = if direct { &[target] } else { &[Mode::Stance, target] };
        for &m in route {
            if let Err(e) = sim.commander.switch_to(m) {
                return e;
            }
        }
        if walking(target) && !walking(from) {
            // a new walk starts at rest
            self.walk = WalkCommand::default();
            sim.commander.set_walk(self.walk);
        }
        self.torso_keys = false;
        format!("switching to {}{}", mode_name(target), if direct { "" } else { " (through stance)" })
    }

    /// A 6-D nudge of the effector the keys move in `mode`.
    fn nudge(&mut self, key: char, sim: &mut LocomanSim, mode: Mode) -> String {
        let c = self.config;
        let (dp, drpy) = match key {
            'w' => ([1.0, 0.0, 0.0], [0.0; 3]),
            's' => ([-1.0, 0.0, 0.0], [0.0; 3]),
            'a' => ([0.0, 1.0, 0.0], [0.0; 3]),
            'd' => ([0.0, -1.0, 0.0], [0.0; 3]),
            'r' => ([0.0, 0.0, 1.0], [0.0; 3]),
            'f' => ([0.0, 0.0, -1.0], [0.0; 3]),
            'u' => ([0.0; 3], [1.0, 0.0, 0.0]),
            'o' => ([0.0; 3], [-1.0, 0.0, 0.0]),
            'i' => ([0.0; 3], [0.0, 1.0, 0.0]),
            'k' => ([0.0; 3], [0.0, -1.0, 0.0]),
            'j' => ([0.0; 3], [0.0, 0.0, 1.0]),
            'l' => ([0.0; 3], [0.0, 0.0, -1.0]),
            ' ' => return "space stops walking; nothing to stop here".into(),
            _ => return format!("key {key:?} does nothing (h: help)"),
        };
        if sim.commander.switching() {
            return "wait: a mode switch is running".into();
        }
        let effector = match mode {
            Mode::SingleGripper { side } if !self.torso_keys => Effector::Gripper(side),
            Mode::SingleFoot { leg } if !self.torso_keys => Effector::Foot(leg),
            Mode::Bimanual => Effector::Gripper(if self.torso_keys { Side::Left } else { Side::Right }),
            _ => Effector::Torso,
        };
        if matches!(effector, Effector::Foot(_)) && drpy != [0.0; 3] {
            return "a foot has no orientation to turn (t: move the torso)".into();
        }
        let t = sim.time();
        let now = sim.commander.target(effector, t);
        let goal = sim.commander.target(effector, f64::INFINITY);
        let torso = sim.commander.target(Effector::Torso, f64::INFINITY);
        let heading = rpy_to_matrix(&Vec3::new(0.0, 0.0, torso.rot[(1, 0)].atan2(torso.rot[(0, 0)])));
        let p = goal.pos + heading * (Vec3::from(dp) * c.position_step);
        let r = heading * rpy_to_matrix(&(Vec3::from(drpy) * c.rotation_step)) * heading.transpose() * goal.rot;
        let d = p - now.pos;
        let w = matrix_to_rpy(&(r * now.rot.transpose()));
        let script = PoseScript { keyframes: vec![Keyframe { t: 0.0, pos: [0.0; 3], rpy: [0.0; 3] }, Keyframe { t: c.move_time, pos: d.into(), rpy: w.into() }] };
        sim.commander.play(effector, script, t);
        let name = match effector {
            Effector::Torso => "torso".to_string(),
            Effector::Gripper(s) => format!("{} gripper", ["right", "left"][s.index()]),
            Effector::Foot(l) => format!("{} foot", ["right", "left", "rear right", "rear left"][l]),
        };
        let rpy = matrix_to_rpy(&r);
        format!("{name} target ({:.3}, {:.3}, {:.3}) m, rpy ({:+.2}, {:+.2}, {:+.2}) rad", p.x, p.y, p.z, rpy.x, rpy.y, rpy.z)
    }
}

/// What a teleoperation session did.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TeleopReport {
    /// Keys handled: (simulated time s, key, what it did).
    pub keys: Vec<(f64, char, String)>,
    /// True if the robot fell ([`LocomanSim::tilt_and_fall`]) or the world diverged.
    pub fell: bool,
    /// Largest torso tilt ([`LocomanSim::tilt_and_fall`]), rad.
    pub max_tilt: f64,
    /// Torso displacement from the start (truth, world x, y), m.
    pub displacement: [f64; 2],
    /// Mode at the end.
    pub final_mode: String,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Every 20th tick: (t s, torso x, y, z m, right gripper x, y, z m; truth).
    #[serde(skip)]
    pub trace: Vec<[f64; 7]>,
}

/// A running teleoperation: the simulated robot, the teleoperator, an optional GIF.
pub struct TeleopSession {
    /// The simulated LocoMan.
    pub sim: LocomanSim,
    /// Key state.
    pub teleop: Teleop,
    gif: Option<hilo_viz::animation::RobotGif>,
    ticks: usize,
    start: [f64; 2],
    report: TeleopReport,
}

fn gif_err(e: hilo_viz::VizError) -> SimError {
    SimError::Config { field: "gif".into(), reason: e.to_string() }
}

impl TeleopSession {
    /// LocoMan standing on flat ground; `gif` writes 20 frames per simulated second.
    pub fn new(model: &Model, config: TeleopConfig, gif: Option<&Path>) -> Result<Self, SimError> {
        let sim = LocomanSim::new(model, Terrain::Flat { height: 0.0 }, LocomanSimConfig::default())?;
        let gif = match gif {
            Some(p) => Some(hilo_viz::animation::RobotGif::create(p, model, 480, 320, 20.0).map_err(gif_err)?),
            None => None,
        };
        let q = sim.world.q();
        let start = [q[0], q[1]];
        let report = TeleopReport { keys: vec![], fell: false, max_tilt: 0.0, displacement: [0.0; 2], final_mode: String::new(), sim_time: 0.0, trace: vec![] };
        Ok(TeleopSession { sim, teleop: Teleop::new(config), gif, ticks: 0, start, report })
    }

    /// Applies `key` now and logs it; returns what it did.
    pub fn key(&mut self, key: char) -> String {
        let msg = self.teleop.key(key, &mut self.sim);
        self.report.keys.push((self.sim.time(), key, msg.clone()));
        msg
    }

    /// One 400 Hz control tick (commander, WBC, physics), the fall check and the GIF frame.
    pub fn tick(&mut self) -> Result<(), SimError> {
        self.sim.tick()?;
        self.ticks += 1;
        let (tilt, fell) = self.sim.tilt_and_fall();
        self.report.max_tilt = self.report.max_tilt.max(tilt);
        self.report.fell |= fell;
        let q = self.sim.world.q();
        if self.ticks.is_multiple_of(20) {
            let (x, y, z) = (q[0], q[1], q[2]);
            let f = self.sim.controller.layout().frames.grippers[0];
            let g = self.sim.frame_poses(f).truth.0;
            self.report.trace.push([self.sim.time(), x, y, z, g.x, g.y, g.z]);
            if let Some(gif) = &mut self.gif {
                let contacts = self.sim.world.sensors().foot_contact.clone();
                gif.push(self.sim.world.q(), &contacts[..4], None, &hilo_viz::animation::Ground::Flat).map_err(gif_err)?;
            }
        }
        Ok(())
    }

    /// One status line: time, mode, velocity command, torso and right-gripper position.
    pub fn status(&mut self) -> String {
        let q = self.sim.world.q();
        let (x, y, z) = (q[0], q[1], q[2]);
        let v = self.teleop.walk().velocity;
        let f = self.sim.controller.layout().frames.grippers[0];
        let g = self.sim.frame_poses(f).truth.0;
        let m = self.sim.commander.final_mode();
        let now = mode_name(self.sim.mode());
        let mode = if self.sim.commander.switching() || m != self.sim.mode() { format!("{now} -> {}", mode_name(m)) } else { now.to_string() };
        format!("t {:6.1} s  {mode:<30} cmd ({:+.2}, {:+.2}, {:+.2})  torso ({:.2}, {:.2}, {:.3}) m  gripper ({:.3}, {:.3}, {:.3}) m{}", self.sim.time(), v[0], v[1], v[2], x, y, z, g.x, g.y, g.z, if self.report.fell { "  FELL" } else { "" })
    }

    /// Ends the session (closes the GIF) and returns its report.
    pub fn finish(mut self) -> Result<TeleopReport, SimError> {
        if let Some(g) = self.gif.take() {
            g.finish().map_err(gif_err)?;
        }
        let q = self.sim.world.q();
        self.report.displacement = [q[0] - self.start[0], q[1] - self.start[1]];
        self.report.final_mode = mode_name(self.sim.mode()).into();
        self.report.sim_time = self.sim.time();
        Ok(self.report)
    }
}

/// Plays the timed `keys` ([`parse_key_script`]) for `seconds` of simulated time (stops early on
/// a quit key), as fast as the machine runs.
pub fn run_key_script(model: &Model, keys: &[(f64, char)], seconds: f64, gif: Option<&Path>) -> Result<TeleopReport, SimError> {
    let mut s = TeleopSession::new(model, TeleopConfig::default(), gif)?;
    let mut next = 0;
    while s.sim.time() < seconds && !s.teleop.quit() {
        while next < keys.len() && keys[next].0 <= s.sim.time() + 1e-9 {
            s.key(keys[next].1);
            next += 1;
        }
        if s.teleop.quit() {
            break;
        }
        match s.tick() {
            Ok(()) => {}
            Err(SimError::Diverged { .. }) => {
                s.report.fell = true;
                break;
            }
            Err(e) => return Err(e),
        }
    }
    s.finish()
}

/// A timed key script (`hilo play --task locoman --teleop --set keys=FILE`): one `TIME KEY` per
/// line, TIME in simulated seconds (non-decreasing), KEY one character or `space` / `esc`;
/// blank lines and `#` comments are skipped. Errors name the line.
pub fn parse_key_script(text: &str) -> Result<Vec<(f64, char)>, String> {
    let mut out: Vec<(f64, char)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let n = i + 1;
        let (t, k) = line.split_once(char::is_whitespace).ok_or(format!("line {n}: expected `TIME KEY`, got `{line}`"))?;
        let t: f64 = t.parse().map_err(|_| format!("line {n}: time `{t}` is not a number"))?;
        if !t.is_finite() || t < 0.0 || out.last().is_some_and(|&(p, _)| t < p) {
            return Err(format!("line {n}: time {t} must be ≥ 0 and not before the previous line's"));
        }
        let k = k.trim();
        let key = match k {
            "space" => ' ',
            "esc" => '\u{1b}',
            _ if k.chars().count() == 1 => k.chars().next().unwrap_or(' '),
            _ => return Err(format!("line {n}: key `{k}` must be one character, `space` or `esc`")),
        };
        out.push((t, key));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_script_walks_stops_lifts_the_gripper_and_returns() {
        let model = hilo_model::robots::locoman();
        // walk forward at 0.3 m/s, stop, right gripper up 3 cm and forward 2 cm, jaw open, stance
        let mut keys = vec![(0.2, '2')];
        keys.extend([(0.3, 'w'); 6]);
        keys.extend([(3.3, '4'), (8.0, 'r'), (8.0, 'r'), (8.0, 'r'), (8.0, 'w'), (8.0, 'w'), (8.1, 'g'), (8.2, 'q'), (9.5, '1')]);
        let r = run_key_script(&model, &keys, 13.0, None).unwrap();
        assert!(!r.fell, "fell (tilt {})", r.max_tilt);
        assert_eq!(r.final_mode, "stance");
        assert!(r.keys.iter().any(|k| k.1 == 'q' && k.2.contains("does nothing")));
        assert!(r.keys.iter().any(|k| k.1 == '4' && k.2.contains("through stance")), "{:?}", r.keys);
        // about 3 s at 0.3 m/s (the trot makes about 2/3 of its command, docs/locoman.md), and
        // the torso back at its standing height where the walk stopped after the manipulation
        // (a switcher queued while walking once returned the torso to where the walk began)
        assert!(r.displacement[0] > 0.4 && r.displacement[0] < 1.0, "walked {:?}", r.displacement);
        let last = r.trace.last().unwrap();
        assert!(last[3] > 0.26, "torso at {last:?}");
        // the gripper: lifted by the switch, then 3 cm higher and 2 cm further forward at 9.5 s
        let at = |t: f64| r.trace.iter().find(|p| p[0] >= t).copied().unwrap();
        let (a, b) = (at(7.9), at(9.4));
        assert!((b[6] - a[6] - 0.03).abs() < 0.005 && (b[4] - a[4] - 0.02).abs() < 0.005, "gripper from {a:?} to {b:?}");
        let quit = run_key_script(&model, &[(0.1, 'x')], 5.0, None).unwrap();
        assert!(quit.sim_time < 0.2, "quit at {}", quit.sim_time);
    }

    #[test]
    fn key_scripts_parse_and_bad_lines_are_named() {
        let s = parse_key_script("# walk\n0.5 2\n1.0 w\n1.0 space\n\n3 esc\n").unwrap();
        assert_eq!(s, vec![(0.5, '2'), (1.0, 'w'), (1.0, ' '), (3.0, '\u{1b}')]);
        assert!(parse_key_script("1 w\n0.5 s").unwrap_err().contains("line 2"));
        assert!(parse_key_script("1 ww").unwrap_err().contains("line 1"));
        assert!(parse_key_script("abc w").unwrap_err().contains("not a number"));
        assert!(parse_key_script("2").unwrap_err().contains("TIME KEY"));
    }
}
