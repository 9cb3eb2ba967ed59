//! `hilo play --task locoman --teleop`: keyboard teleoperation of LocoMan in real time
//! (`hilo_tasks::locoman::teleop` has the key map), or a timed key script with
//! `--set keys=FILE` (as fast as the machine runs).
//!
//! The terminal goes into non-canonical, no-echo mode through `stty` (no terminal crate in the
//! dependency tree; it is restored on exit, on Ctrl-C — read as a key, not a signal — and on
//! errors). Arrow keys map to w/a/s/d. Without a terminal (stdin a pipe), bytes are read as they
//! come, so `(sleep 1; printf 2www) | hilo play --task locoman --teleop` drives it too.

use anyhow::{bail, Context, Result};
use hilo_tasks::locoman::teleop::{parse_key_script, run_key_script, TeleopConfig, TeleopReport, TeleopSession, HELP};
use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Outputs and limits of a teleoperation run.
pub struct TeleopArgs<'a> {
    /// Simulated seconds at most (`None`: 600 s live on a terminal, 20 s otherwise).
    pub seconds: Option<f64>,
    /// `--set` options (`keys=FILE`).
    pub sets: &'a [String],
    /// GIF to write.
    pub gif: Option<&'a Path>,
    /// Folder for the trace plot.
    pub plots: Option<&'a Path>,
}

/// Runs a teleoperation session (module docs).
pub fn run(a: &TeleopArgs) -> Result<()> {
    let mut keys_file: Option<PathBuf> = None;
    for s in a.sets {
        match s.split_once('=') {
            Some(("keys", v)) => keys_file = Some(PathBuf::from(v.trim().trim_matches('"'))),
            _ => bail!("unknown option `{s}` for --teleop (takes keys=FILE: a timed key script, one `TIME KEY` per line)"),
        }
    }
    let model = hilo_model::robots::locoman();
    let live = keys_file.is_none();
    let tty = std::io::stdin().is_terminal();
    let seconds = a.seconds.unwrap_or(if live && tty { 600.0 } else { 20.0 });
    if !(seconds > 0.0 && seconds <= 3600.0) {
        bail!("--seconds {seconds} is outside (0, 3600]");
    }
    let report = if let Some(path) = keys_file {
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read the key script {}", path.display()))?;
        let keys = parse_key_script(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let r = run_key_script(&model, &keys, seconds, a.gif)?;
        for (t, k, msg) in &r.keys {
            println!("t {t:6.2} s  {:<6} {msg}", key_name(*k));
        }
        r
    } else {
        live_session(&model, seconds, tty, a.gif)?
    };
    println!(
        "{:.1} s simulated; torso moved ({:+.2}, {:+.2}) m; mode {}; {} (largest tilt {:.3} rad); {} keys",
        report.sim_time,
        report.displacement[0],
        report.displacement[1],
        report.final_mode,
        if report.fell { "FELL" } else { "no fall" },
        report.max_tilt,
        report.keys.len()
    );
    if let Some(g) = a.gif {
        println!("wrote {}", g.display());
    }
    if let Some(dir) = a.plots {
        let p = write_plot(&report, dir)?;
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn key_name(k: char) -> String {
    match k {
        ' ' => "space".into(),
        '\u{1b}' => "esc".into(),
        '\u{3}' => "ctrl-c".into(),
        c => c.to_string(),
    }
}

/// The terminal in non-canonical, no-echo, no-signal mode until dropped.
struct RawTerminal {
    saved: String,
}

impl RawTerminal {
    fn enable() -> Result<Self> {
        let out = Command::new("stty").arg("-g").stdin(Stdio::inherit()).output().context("cannot run `stty` to read keys one at a time")?;
        if !out.status.success() {
            bail!("`stty -g` failed: {}", String::from_utf8_lossy(&out.stderr).trim());
        }
        let saved = String::from_utf8_lossy(&out.stdout).trim().to_string();
        let st = Command::new("stty").args(["-icanon", "-echo", "-isig", "min", "1", "time", "0"]).stdin(Stdio::inherit()).status()?;
        if !st.success() {
            bail!("`stty -icanon -echo` failed");
        }
        Ok(RawTerminal { saved })
    }
}

impl Drop for RawTerminal {
    fn drop(&mut self) {
        let _ = Command::new("stty").arg(&self.saved).stdin(Stdio::inherit()).status();
    }
}

/// Reads stdin on a thread, sending keys (arrow sequences as w/a/s/d).
fn key_reader() -> mpsc::Receiver<char> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut stdin = std::io::stdin().lock();
        let mut buf = [0u8; 64];
        while let Ok(n) = stdin.read(&mut buf) {
            if n == 0 {
                break;
            }
            let mut i = 0;
            while i < n {
                let b = buf[i];
                if b == 0x1b && i + 2 < n && buf[i + 1] == b'[' {
                    let arrow = match buf[i + 2] {
                        b'A' => Some('w'),
                        b'B' => Some('s'),
                        b'C' => Some('d'),
                        b'D' => Some('a'),
                        _ => None,
                    };
                    if let Some(c) = arrow
                        && tx.send(c).is_err()
                    {
                        return;
                    }
                    i += 3;
                    continue;
                }
                if b != b'\n' && b != b'\r' && b.is_ascii() && tx.send(b as char).is_err() {
                    return;
                }
                i += 1;
            }
        }
    });
    rx
}

/// The real-time loop: keys in, 400 Hz ticks paced to the wall clock, a status line at 10 Hz.
fn live_session(model: &hilo_model::Model, seconds: f64, tty: bool, gif: Option<&Path>) -> Result<TeleopReport> {
    let raw = if tty {
        match RawTerminal::enable() {
            Ok(r) => Some(r),
            Err(e) => {
                eprintln!("warning: {e:#}; keys take effect after Enter");
                None
            }
        }
    } else {
        None
    };
    let mut s = TeleopSession::new(model, TeleopConfig::default(), gif)?;
    let keys = key_reader();
    let mut out = std::io::stdout();
    let stdout_tty = out.is_terminal();
    let clear = if stdout_tty { "\r\x1b[K" } else { "" };
    writeln!(out, "LocoMan teleoperation ({seconds:.0} s at most)\n{HELP}")?;
    let wall = Instant::now();
    let mut ticks = 0usize;
    let mut behind = 0.0f64;
    let result = (|| -> Result<()> {
        while s.sim.time() < seconds && !s.teleop.quit() {
            while let Ok(k) = keys.try_recv() {
                let msg = s.key(k);
                writeln!(out, "{clear}{msg}")?;
            }
            if s.teleop.quit() {
                break;
            }
            match s.tick() {
                Ok(()) => {}
                Err(hilo_sim::SimError::Diverged { .. }) => {
                    writeln!(out, "{clear}the simulation diverged")?;
                    break;
                }
                Err(e) => return Err(e.into()),
            }
            ticks += 1;
            // a terminal gets one status line rewritten at 10 Hz, a pipe a plain line a second
            if ticks.is_multiple_of(40) && stdout_tty {
                write!(out, "\r\x1b[K{}", s.status())?;
                out.flush()?;
            } else if ticks.is_multiple_of(400) && !stdout_tty {
                writeln!(out, "{}", s.status())?;
            }
            let ahead = s.sim.time() - wall.elapsed().as_secs_f64();
            if ahead > 0.002 {
                std::thread::sleep(Duration::from_secs_f64(ahead));
            } else {
                behind = behind.max(-ahead);
            }
        }
        Ok(())
    })();
    drop(raw);
    writeln!(out)?;
    result?;
    if behind > 0.1 {
        eprintln!("note: the simulation fell up to {behind:.2} s behind real time on this machine");
    }
    Ok(s.finish()?)
}

/// Torso and right-gripper traces of the session, `DIR/teleop.png`.
fn write_plot(r: &TeleopReport, dir: &Path) -> Result<PathBuf> {
    use hilo_viz::plot::{LinePlot, Series};
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let p = dir.join("teleop.png");
    let s = |k: usize| r.trace.iter().map(|t| (t[0], t[k])).collect::<Vec<_>>();
    LinePlot::new("LocoMan teleoperation (truth)", "t [s]", "position [m]")
        .with(Series::line("torso x", s(1)))
        .with(Series::line("torso y", s(2)))
        .with(Series::line("torso z", s(3)))
        .with(Series::line("right gripper z", s(6)))
        .save(&p)
        .with_context(|| format!("writing {}", p.display()))?;
    Ok(p)
}
