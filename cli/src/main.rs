//! `cambrain`: evolve CAM-Brain behaviour modules for a simulated Khepera robot.
//!
//! One binary, one subcommand per job. Each subcommand lives in its own module
//! with an `Args` struct (its flags) and a `run(args)` function; `main` only
//! parses, sets up logging and prints the error chain.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod brain;
mod world;

/// Evolve CAM-Brain behaviour modules for a simulated Khepera robot.
#[derive(Parser, Debug)]
#[command(name = "cambrain", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Khepera Simulator worlds: show one, with the sensor readings at a pose.
    #[command(subcommand)]
    World(world::Command),
    /// CAM-Brain networks: grow a chromosome and show its cells.
    #[command(subcommand)]
    Brain(brain::Command),
    /// Measure CA, robot and evaluation speed on this machine.
    Bench(bench::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()))
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::World(c) => world::run(c),
        Command::Brain(c) => brain::run(c),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
