//! `hilo`: the command-line entry point of the hilo framework.

mod cmd;
mod timing;

use clap::{Parser, Subcommand};

/// hilo — learned high-level policies over optimal low-level controllers for legged robots.
#[derive(Parser, Debug)]
#[command(
    name = "hilo",
    version,
    about,
    after_help = "Examples:\n  hilo list\n  hilo demo --robot go1\n  hilo walk --speed 1.0 --gif walk.gif\n  hilo train pendulum --out runs/pendulum\n  hilo plot runs/pendulum\n  hilo export urdf --robot go1 -o go1.urdf\n  hilo bench dynamics --robot go1 --json\n  hilo bench control --json\n  hilo bench learn --json\n  hilo bench sim --scenario trot --threads 2 --json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List the built-in robots with their mass, joint count and standing height.
    #[command(after_help = "Example:\n  hilo list")]
    List,
    /// Rigid-body dynamics demo: standing torques and a free-floating swing with momentum check.
    #[command(after_help = "Example:\n  hilo demo --robot a1 --seconds 2")]
    Demo(cmd::demo::DemoArgs),
    /// Write a built-in robot as URDF or MJCF, or a checkpoint's policy as ONNX.
    #[command(after_help = "Examples:\n  hilo export urdf --robot go1 -o go1.urdf\n  hilo export mjcf --robot a1 -o a1.xml\n  hilo export onnx --checkpoint checkpoints/cajun/pronk -o pronk.onnx")]
    Export(cmd::export::ExportArgs),
    /// Run a trained policy and render it.
    #[command(after_help = "Example:\n  hilo play --task gait-transition --checkpoint checkpoints/gait_transition --gif play.gif")]
    Play(cmd::play::PlayArgs),
    /// Run the low-level controller alone in the simulator (metrics, GIF, plots).
    #[command(after_help = "Examples:\n  hilo walk --robot go1 --gait slow-trot --speed 1.0 --seconds 10 --gif walk.gif\n  hilo walk --gait fly-trot --solver mpc --speed 2.0 --plots out/")]
    Walk(cmd::walk::WalkArgs),
    /// Train a policy (writes metrics.jsonl, checkpoints and plots).
    #[command(after_help = "Example:\n  hilo train pendulum --iterations 100 --out runs/pendulum")]
    Train(cmd::train::TrainArgs),
    /// Evaluate a trained policy (metrics, plots).
    #[command(after_help = "Examples:\n  hilo eval gait-transition --set plots=out/\n  hilo eval velocity-tracking --checkpoint checkpoints/velocity_tracking/rough --set terrain=rough")]
    Eval(cmd::eval::EvalArgs),
    /// Print a task's full run config as commented TOML (defaults, or layered with --config/--set).
    #[command(after_help = "Examples:\n  hilo config velocity-tracking > vt.toml\n  hilo train velocity-tracking --config vt.toml --set train.num_envs=512")]
    Config(ConfigArgs),
    /// Learning curves of a run as PNG (DIR/plots/*.png).
    #[command(after_help = "Example:\n  hilo plot runs/pendulum")]
    Plot(cmd::plot::PlotArgs),
    /// Benchmarks (release build recommended: cargo run --release -p hilo-cli -- bench ...).
    #[command(after_help = "Example:\n  hilo bench dynamics --robot go1 --json\n  hilo bench control --json\n  hilo bench learn --json\n  hilo bench sim --scenario trot --threads 2 --json")]
    Bench(cmd::bench::BenchArgs),
}

/// Arguments of `hilo config`.
#[derive(clap::Args, Debug)]
struct ConfigArgs {
    /// Registered task.
    task: String,
    /// Config file to layer over the defaults.
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Override one key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::List => cmd::list::run(),
        Command::Demo(a) => cmd::demo::run(&a),
        Command::Export(a) => cmd::export::run(&a),
        Command::Bench(a) => cmd::bench::run(&a),
        Command::Train(a) => cmd::train::run(&a),
        Command::Walk(a) => cmd::walk::run(&a),
        Command::Play(a) => cmd::play::run(&a),
        Command::Eval(a) => cmd::eval::run(&a),
        Command::Plot(a) => cmd::plot::run(&a),
        Command::Config(a) => cmd::task::config(&a.task, a.config.as_deref(), &a.sets),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
