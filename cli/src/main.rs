//! `cambrain`: evolve CAM-Brain behaviour modules for a simulated Khepera robot.
//!
//! One binary, one subcommand per job. Each subcommand lives in its own module
//! with an `Args` struct (its flags) and a `run(args)` function; `main` only
//! parses, sets up logging and prints the error chain.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod brain;
mod experiment;
mod module;
mod report;
mod run;
mod study;
mod survive;
mod world;

/// Parses `what` as comma-separated values: `X,Y,Z` and the like.
fn comma_list<T: std::str::FromStr>(s: &str, n: usize, what: &str) -> Result<Vec<T>, String> {
    let v: Vec<T> = s
        .split(',')
        .map(|p| p.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{s:?}: expected {what}"))?;
    if v.len() == n {
        Ok(v)
    } else {
        Err(format!("{s:?}: expected {what}"))
    }
}

/// Evolve CAM-Brain behaviour modules for a simulated Khepera robot.
#[derive(Parser, Debug)]
#[command(name = "cambrain", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evolve the experiment's modules: a coordinator and workers in one process, over zenoh.
    Run(run::Run),
    /// Run the coordinator alone, as a zenoh router that workers connect to.
    Coordinator(run::Coordinator),
    /// Evaluate batches for a coordinator on this or another machine.
    Worker(run::Worker),
    /// Print a running coordinator's latest progress (JSON).
    Status(run::Observe),
    /// Follow a running coordinator's progress, a line per generation.
    Watch(run::Observe),
    /// Finished behaviour modules: list them, print one.
    #[command(subcommand)]
    Artifacts(run::Artifacts),
    /// Khepera Simulator worlds: show one, with the sensor readings at a pose.
    #[command(subcommand)]
    World(world::Command),
    /// CAM-Brain networks: grow a chromosome and show its cells.
    #[command(subcommand)]
    Brain(brain::Command),
    /// Behaviour modules: test one alone in a world.
    #[command(subcommand)]
    Module(module::Command),
    /// The paper's survival experiment: modules, a battery and Maes action selection.
    Survive(survive::Args),
    /// Survival over many seeds against the baselines, and a parameter sweep.
    SurvivalStudy(survive::StudyArgs),
    /// Measure CA, robot and evaluation speed on this machine.
    Bench(bench::Args),
    /// Run the experiment for many run seeds and test every champion on unseen arenas.
    Study(study::Args),
    /// A run's report: report.html, fitness.png/svg, generations.csv, and the per-stage table.
    Report(report::Args),
    /// Experiment files: check one without running it.
    #[command(subcommand)]
    Experiment(experiment::Command),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()))
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Coordinator(a) => run::coordinator(a),
        Command::Worker(a) => run::worker(a),
        Command::Status(a) => run::status(a),
        Command::Watch(a) => run::watch(a),
        Command::Artifacts(c) => run::artifacts(c),
        Command::World(c) => world::run(c),
        Command::Brain(c) => brain::run(c),
        Command::Module(c) => module::run(c),
        Command::Survive(a) => survive::run(a),
        Command::SurvivalStudy(a) => survive::study(a),
        Command::Bench(a) => bench::run(a),
        Command::Study(a) => study::run(a),
        Command::Report(a) => report::run(a),
        Command::Experiment(c) => experiment::run(c),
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
