//! `reppo`: train and evaluate RE-PPO UAV navigation policies; inspect the simulator.
//!
//! This binary only parses arguments and wires the crates together; the work lives in
//! `reppo-sim` (the world), `reppo-viz` (pictures) and `reppo-ppo` (the learner).

mod env_cmd;
mod util;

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
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Env(c) => env_cmd::run(c),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
