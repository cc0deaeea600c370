//! `reppo`: train and evaluate RE-PPO UAV navigation policies; inspect the simulator.
//!
//! This binary only parses arguments and wires the crates together; the work lives in
//! `reppo-sim` (the world), `reppo-viz` (pictures) and `reppo-ppo` (the learner).

mod bench_cmd;
mod env_cmd;
mod export_cmd;
mod reproduce_cmd;
mod scene_cmd;
mod study_cmd;
mod train_cmd;
mod util;
mod view_cmd;

use clap::{Parser, Subcommand};

/// RE-PPO: UAV path planning and obstacle avoidance with representation-enhanced PPO.
#[derive(Parser)]
#[command(name = "reppo", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect the simulator: print configs, render scenes, trace episodes, benchmark.
    #[command(subcommand)]
    Env(env_cmd::EnvCommand),
    /// Scene files (your own worlds, docs/SCENES.md): check one, or import real building
    /// footprints from GeoJSON.
    #[command(subcommand)]
    Scene(scene_cmd::SceneCommand),
    /// Train a policy; writes a run folder (config, metrics, episodes, checkpoints,
    /// curves, evaluation, report).
    Train(train_cmd::TrainArgs),
    /// Evaluate a trained policy on held-out episodes; writes eval.json.
    Eval(train_cmd::EvalArgs),
    /// Export a trained policy's actor as an ONNX model (for onnxruntime, game engines,
    /// robots).
    Export(export_cmd::ExportArgs),
    /// Draw flown episodes of a trained policy or a pilot (4-frame figures, GIFs, traces, viewer.html).
    Render(train_cmd::RenderArgs),
    /// Write one self-contained HTML page that replays episodes in a browser.
    View(view_cmd::ViewArgs),
    /// Regenerate the paper's section 4 (Tables 4-7, Figures 7-10 and 12) with
    /// statistics over seeds; parallel and resumable.
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// Where does representation enhancement matter? The difficulty ladder with the
    /// statistics of Agarwal et al. 2021 (IQM, probability of improvement, profiles).
    Study(study_cmd::StudyArgs),
    /// Benchmarks: the network engine (W1, W2) and end-to-end training throughput.
    #[command(subcommand)]
    Bench(bench_cmd::BenchCommand),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Env(c) => env_cmd::run(c),
        Command::Scene(c) => scene_cmd::run(c),
        Command::Train(a) => train_cmd::train(a),
        Command::Eval(a) => train_cmd::eval(a),
        Command::Render(a) => train_cmd::render(a),
        Command::Export(a) => export_cmd::run(a),
        Command::View(a) => view_cmd::run(a),
        Command::Bench(c) => bench_cmd::run(c),
        Command::Reproduce(a) => reproduce_cmd::run(a),
        Command::Study(a) => study_cmd::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
