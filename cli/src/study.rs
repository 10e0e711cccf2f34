//! `cambrain study`: the flags into a [`StudyConfig`], one call to
//! [`cambrain_report::study::study`], and the table printed.

use std::path::PathBuf;

use anyhow::{Context, Result};
use cambrain_core::experiment::Experiment;
use cambrain_report::study::{study, Material, Note, StudyConfig};
use clap::Args as ClapArgs;

use crate::run::Preset;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Run seeds: a range `1-10`, a list `1,4,7`, or both `101,111-120`.
    #[arg(long, default_value = "1-10")]
    seeds: String,
    /// The experiment file [default: the paper's, built in].
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// `quick` scales the experiment down (seconds a seed; for trying the study out).
    #[arg(long, value_enum, default_value_t = Preset::Full)]
    preset: Preset,
    /// Output folder: a folder per seed (artifacts, summary, progress) and the tables.
    #[arg(long, default_value = "out/study")]
    out: PathBuf,
    /// Where the champions are measured: `test` arenas (seeds 0..N, for
    /// reporting) or `tuning` arenas (training-space seeds no run draws,
    /// for choosing a setting without looking at a test number).
    #[arg(long, value_enum, default_value_t = MaterialArg::Test)]
    material: MaterialArg,
    /// Arenas of each kind (N rooms, N corridors, N mazes, 3N lamp arenas).
    #[arg(long, default_value_t = 4)]
    arenas: u32,
    /// Trials in each test arena, each from its own random start pose.
    #[arg(long, default_value_t = 10)]
    trials: u32,
    /// Steps per test trial.
    #[arg(long, default_value_t = 1000)]
    steps: u32,
    /// Survival seeds in each survival arena.
    #[arg(long, default_value_t = 5)]
    survival_seeds: u64,
    /// Step cap of a survival run (the paper's robot lived 4690 steps).
    #[arg(long, default_value_t = 5000)]
    survival_steps: u32,
    /// Evaluator threads [default: one per core].
    #[arg(long)]
    threads: Option<usize>,
    /// Measure the champions kept in DIR/seed-N/artifacts (any run's, a
    /// kept tuning run's say) instead of evolving: nothing is evolved, the
    /// seed folders are only read, and the tables go to --out.
    #[arg(long, value_name = "DIR")]
    champions: Option<PathBuf>,
}

/// The arenas a study measures in (the flag's values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MaterialArg {
    /// Test arenas: report these.
    Test,
    /// Tuning arenas: choose settings on these.
    Tuning,
}

/// Parses `1-10`, `1,4,7`, or a list of both (`101,111-120`).
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("{s:?}: expected a range like 1-10, a list like 1,4,7, or both (1,5-9)");
    let mut seeds = Vec::new();
    for part in s.split(',') {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a, b),
            None => (part, part),
        };
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b || b - a >= 1000 || seeds.len() as u64 + (b - a) >= 1000 {
            return Err(format!(
                "{s:?}: a range must run upwards, and there may be at most 1000 seeds"
            ));
        }
        for seed in a..=b {
            if seeds.contains(&seed) {
                return Err(format!("{s:?}: seed {seed} is named twice"));
            }
            seeds.push(seed);
        }
    }
    Ok(seeds)
}

pub fn run(args: Args) -> Result<()> {
    let seeds = parse_seeds(&args.seeds).map_err(anyhow::Error::msg)?;
    let experiment = match &args.experiment {
        Some(p) => Experiment::load(p)?,
        None => Experiment::default_experiment(),
    };
    let cfg = StudyConfig {
        seeds,
        seeds_label: args.seeds.clone(),
        experiment,
        quick: args.preset == Preset::Quick,
        out: args.out.clone(),
        material: match args.material {
            MaterialArg::Test => Material::Test,
            MaterialArg::Tuning => Material::Tuning,
        },
        arenas: args.arenas,
        trials: args.trials,
        steps: args.steps,
        survival_seeds: args.survival_seeds,
        survival_steps: args.survival_steps,
        threads: args.threads.unwrap_or_else(crate::run::cores).max(1),
        champions: args.champions.clone(),
    };
    let mut transient = false;
    let tables = study(&cfg, |n| match n {
        Note::Progress(line) => {
            eprint!("\r{line}   ");
            transient = true;
        }
        Note::Line(line) => {
            if std::mem::take(&mut transient) {
                eprintln!();
            }
            eprintln!("{line}");
        }
    })
    .with_context(|| format!("the study into {}", args.out.display()))?;
    print!("{}", tables.markdown);
    eprintln!(
        "wrote {}, {} and {}",
        args.out.join("study.md").display(),
        args.out.join("study.csv").display(),
        args.out.join("study.svg").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_parse_as_ranges_and_lists() {
        assert_eq!(parse_seeds("1-3"), Ok(vec![1, 2, 3]));
        assert_eq!(parse_seeds("4, 7,9"), Ok(vec![4, 7, 9]));
        assert!(parse_seeds("3-1").is_err());
        assert!(parse_seeds("a").unwrap_err().contains("1-10"));
        assert_eq!(parse_seeds("101,111-113"), Ok(vec![101, 111, 112, 113]));
        assert!(parse_seeds("1-3,2").unwrap_err().contains("seed 2 is named twice"));
        assert!(parse_seeds("1,").is_err());
        assert!(parse_seeds("0-999").is_ok() && parse_seeds("0-999,1000").is_err());
    }
}
