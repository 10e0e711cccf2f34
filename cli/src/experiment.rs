//! `cambrain experiment check FILE`: reads an experiment the way a run
//! would (world files, generated families, brain overrides) and says what it
//! will do, or what is wrong and where, without running anything.

use std::path::PathBuf;

use anyhow::Result;
use cambrain_core::experiment::{Arenas, Experiment};
use clap::Subcommand;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check an experiment file and print its schedule.
    #[command(after_help = "Examples:\n  cambrain experiment check experiments/paper.toml")]
    Check {
        /// The experiment file (TOML).
        file: PathBuf,
    },
}

pub fn run(cmd: Command) -> Result<()> {
    let Command::Check { file } = cmd;
    let e = Experiment::load(&file)?;
    let g = &e.spec().ga;
    println!(
        "{}: experiment {:?}, seed {}; population {} in {} island(s), {} candidates validated",
        file.display(),
        e.spec().name,
        e.spec().seed,
        g.population,
        g.islands.max(1),
        // Every island's best is validated, then the next best overall.
        g.validate_top.max(g.islands.clamp(1, g.population.max(1)))
    );
    let mut most = 0u64;
    for (m, spec) in e.modules().iter().zip(&e.spec().modules) {
        println!(
            "module {} ({:?} space; inputs {}, fitness {})",
            m.name,
            m.brain.dims,
            spelled(&spec.inputs),
            spelled(&spec.fitness)
        );
        if m.ga != *g {
            let o = &m.ga;
            println!(
                "  its own GA: population {} in {} island(s), tournament {}, elitism {}, crossover {}, mutation {}, seed density {}, carry {}, migration every {} ({} migrants), {} validated",
                o.population, o.islands.max(1), o.tournament, o.elitism, o.crossover, o.mutation, o.seed_density, o.carry, o.migration_interval, o.migrants, o.validate_top
            );
        }
        for (k, s) in m.stages.iter().enumerate() {
            let arenas = match &s.arenas {
                Arenas::Files => s
                    .task
                    .worlds
                    .iter()
                    .map(|w| w.name.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
                Arenas::Generated(f) => {
                    let kinds: Vec<&str> = f.kinds.iter().map(|k| k.name()).collect();
                    format!(
                        "{} generated ({}), new every {} generations",
                        f.count,
                        kinds.join(", "),
                        f.every
                    )
                }
            };
            // A stage scored otherwise than its module says so.
            let scored = if s.task.fitness == spec.fitness {
                String::new()
            } else {
                format!("; fitness {}", spelled(&s.task.fitness))
            };
            let from = match s.min_generations {
                0 => String::new(),
                n => format!(", counted from generation {n}"),
            };
            println!(
                "  stage {k} {:?}: {} trials x {} steps in {arenas}; target {} (validated over {} trials{from}), at most {} generations{scored}",
                s.name, s.task.trials, s.task.steps, s.target, s.validation_trials, s.max_generations
            );
            most += s.max_generations as u64 * m.ga.population as u64;
        }
    }
    println!("at most {most} training evaluations (plus validation rounds); the file is valid");
    Ok(())
}

/// A unit enum's name as an experiment file spells it (its serde name).
fn spelled<T: serde::Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => "?".into(),
    }
}
