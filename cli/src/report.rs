//! `cambrain report DIR`: rebuild a run's report and print its per-stage table.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args as ClapArgs;

/// `cambrain report`.
#[derive(ClapArgs, Debug)]
pub struct Args {
    /// A run's output folder (holding progress.jsonl); works while the run
    /// is still going.
    dir: PathBuf,
    /// Print the per-stage table as JSON (one object per stage) instead.
    #[arg(long)]
    json: bool,
}

/// Writes the report files into a run folder and says where they are.
pub fn write_into(dir: &Path) -> Result<cambrain_report::Written> {
    let w = cambrain_report::write_all(dir).with_context(|| format!("writing the report of {}", dir.display()))?;
    eprintln!("report: {}", dir.join("report.html").display());
    Ok(w)
}

pub fn run(args: Args) -> Result<()> {
    let w = write_into(&args.dir)?;
    let rows = w.data.stage_table();
    if args.json {
        for r in &rows {
            println!("{}", serde_json::to_string(r)?);
        }
    } else {
        print!("{}", cambrain_report::table_text(&rows));
    }
    Ok(())
}
