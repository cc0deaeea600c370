//! `reppo`: train and evaluate RE-PPO UAV navigation policies; inspect the simulator.
//!
//! This binary only parses arguments and wires the crates together; the work lives in
//! `reppo-sim` (the world), `reppo-viz` (pictures) and `reppo-ppo` (the learner).

mod bench_cmd;
mod bench_train;
mod env_cmd;
mod eval_cmd;
mod export_cmd;
mod help;
mod models_cmd;
mod render_cmd;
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
    /// Evaluate a trained policy, a pretrained model or a pilot on held-out episodes;
    /// writes eval.json.
    Eval(eval_cmd::EvalArgs),
    /// List the pretrained models (`models/`: `reppo eval --model NAME`), with their cards.
    Models,
    /// Export a trained policy's actor as an ONNX model (for onnxruntime, game engines,
    /// robots).
    Export(export_cmd::ExportArgs),
    /// Draw flown episodes of a trained policy or a pilot (4-frame figures, GIFs, traces, viewer.html).
    Render(render_cmd::RenderArgs),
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
        Command::Eval(a) => eval_cmd::eval(a),
        Command::Models => models_cmd::run(),
        Command::Render(a) => render_cmd::render(a),
        Command::Export(a) => export_cmd::run(a),
        Command::View(a) => view_cmd::run(a),
        Command::Bench(c) => bench_cmd::run(c),
        Command::Reproduce(a) => reproduce_cmd::run(a),
        Command::Study(a) => study_cmd::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {}", error_text(&e));
        std::process::exit(1);
    }
}

/// The error and its causes, each cause left out when the message before it already says
/// it: the library errors name their cause in their own message *and* expose it as
/// `source()`, and `{:#}` printed such reasons twice ("no such folder: no such folder").
fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.is_empty() {
            text = part;
        } else if !text.contains(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::error_text;

    #[derive(Debug, thiserror::Error)]
    #[error("cannot write into nodir: {source}")]
    struct Outer {
        #[source]
        source: std::io::Error,
    }

    /// Regression (issue 20.2): a reason was printed twice, once in the error's message
    /// and once as its source ("...: no such folder: no such folder").
    #[test]
    fn a_reason_in_the_message_and_the_source_was_printed_twice() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such folder");
        let e = anyhow::Error::new(Outer { source: io }).context("writing the trace");
        assert_eq!(
            error_text(&e),
            "writing the trace: cannot write into nodir: no such folder"
        );
        let plain = anyhow::anyhow!("first").context("second");
        assert_eq!(error_text(&plain), "second: first");
    }
}
