//! Run reports, rebuilt at any time from what a run leaves in its output
//! folder (`progress.jsonl`, `artifacts/`, `survival/`):
//!
//! - `report.html`: one self-contained page (no server, no network) with
//!   best, mean and worst fitness per generation, stage boundaries and
//!   targets, validation rounds, evaluations per second, the champions'
//!   validation figures, a drawing of each champion's grown network, and
//!   links to the survival replay and figures;
//! - `fitness.png` and `fitness.svg`: the fitness curves;
//! - `generations.csv`: one row per progress line;
//! - the per-stage table [`stage_table`] that `cambrain report` prints.
//!
//! Progress files from before `worst`, `std`, `target` and `elapsed_s`
//! were recorded still load; what they lack is left out.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use cambrain_eval::artifact::Artifact;
use cambrain_protocol::report::Progress;
use serde::Serialize;
use thiserror::Error;

mod figure;
mod page;
pub mod study;

pub use figure::{fitness_figure, study_figure};
pub use page::html;

/// A run folder that cannot be reported on.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A progress line is not one.
    #[error("{file}, line {line}: not a progress line ({why})")]
    BadLine {
        /// The file.
        file: String,
        /// Line number, from 1.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// Nothing to report yet.
    #[error("{0}: no progress lines yet (is this a run's output folder?)")]
    Empty(String),
}

fn io(file: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        file: file.display().to_string(),
        source,
    }
}

/// One generation of one module, as drawn: its training figures and, when
/// a validation round followed it, the validation figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Position along the module's schedule: 0 for its first generation,
    /// counting on through its stages.
    pub x: usize,
    /// Stage index.
    pub stage: u32,
    /// Generation within the stage.
    pub generation: u32,
    /// Best training fitness.
    pub best: f64,
    /// Mean training fitness.
    pub mean: f64,
    /// Worst training fitness (older files: absent).
    pub worst: Option<f64>,
    /// Standard deviation of the training fitness (older files: absent).
    pub std: Option<f64>,
    /// The validation round's best, if one followed this generation.
    pub validation: Option<f64>,
    /// Evaluations in the run so far.
    pub evaluations: u64,
    /// Evaluations per second over the generation.
    pub evaluations_per_s: f64,
    /// Seconds since the run started (older files: absent).
    pub elapsed_s: Option<f64>,
}

/// How a stage ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ended {
    /// Its target was reached (on validation when the stage validates).
    Target,
    /// It ran to its generation cap.
    Cap,
    /// The run is still in it.
    Running,
    /// Not known: the progress file predates recorded targets.
    Unknown,
}

impl Ended {
    fn word(self) -> &'static str {
        match self {
            Ended::Target => "target",
            Ended::Cap => "cap",
            Ended::Running => "running",
            Ended::Unknown => "-",
        }
    }
}

/// One stage of a module: a row of the per-stage table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StageRow {
    /// The module.
    pub module: String,
    /// Stage index.
    pub stage: u32,
    /// Stage name.
    pub name: String,
    /// Generations run.
    pub generations: u32,
    /// Best training fitness of the last generation.
    pub best: f64,
    /// Mean training fitness of the last generation.
    pub mean: f64,
    /// Worst training fitness of the last generation.
    pub worst: Option<f64>,
    /// The last validation round's best.
    pub validation: Option<f64>,
    /// The stage's target (older files: absent).
    pub target: Option<f64>,
    /// Evaluations in the run at the stage's end.
    pub evaluations: u64,
    /// Seconds since the run started at the stage's end.
    pub elapsed_s: Option<f64>,
    /// How it ended.
    pub ended: Ended,
    /// The first and last [`Point::x`] of the stage.
    pub span: (usize, usize),
}

/// A module's curves.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Curve {
    /// The module.
    pub module: String,
    /// Its generations in order.
    pub points: Vec<Point>,
    /// Its stages in order.
    pub stages: Vec<StageRow>,
}

/// Everything a report shows, read from a run folder.
#[derive(Clone, Debug)]
pub struct RunData {
    /// The folder.
    pub dir: PathBuf,
    /// The run id (from the progress lines).
    pub run: String,
    /// Every progress line, in order.
    pub lines: Vec<Progress>,
    /// Each module's curves, in the order the run evolved them.
    pub curves: Vec<Curve>,
    /// The finished modules' artifacts (the newest file per module).
    pub artifacts: Vec<(PathBuf, Artifact)>,
    /// Whether `summary.json` exists (the run is finished).
    pub finished: bool,
}

/// Reads progress lines (JSON, one per line; blank lines are skipped).
pub fn parse_progress(text: &str, file: &str) -> Result<Vec<Progress>, ReportError> {
    let mut lines = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let p: Progress = serde_json::from_str(l).map_err(|e| ReportError::BadLine {
            file: file.to_string(),
            line: i + 1,
            why: e.to_string(),
        })?;
        lines.push(p);
    }
    Ok(lines)
}

/// Groups progress lines into curves and stage rows. A validation line
/// (one with `validation`) belongs to the generation before it; a repeated
/// training line (a generation logged twice around a restart) replaces the
/// earlier one.
pub fn curves(lines: &[Progress], finished: bool) -> Vec<Curve> {
    let mut out: Vec<Curve> = Vec::new();
    for p in lines {
        if out.last().map_or(true, |c| c.module != p.module) {
            // A module appears once in a run; if it comes back, go on with it.
            match out.iter().position(|c| c.module == p.module) {
                Some(k) => {
                    let c = out.remove(k);
                    out.push(c);
                }
                None => out.push(Curve {
                    module: p.module.clone(),
                    points: Vec::new(),
                    stages: Vec::new(),
                }),
            }
        }
        let c = out.last_mut().expect("pushed above");
        let same = c
            .points
            .last()
            .is_some_and(|q| (q.stage, q.generation) == (p.stage, p.generation));
        if let Some(v) = p.validation {
            if same {
                let q = c.points.last_mut().expect("checked");
                q.validation = Some(v);
                q.evaluations = p.evaluations;
                q.elapsed_s = p.elapsed_s.or(q.elapsed_s);
                continue;
            }
        }
        let point = Point {
            x: 0,
            stage: p.stage,
            generation: p.generation,
            best: p.best,
            mean: p.mean,
            worst: p.worst,
            std: p.std,
            validation: p.validation,
            evaluations: p.evaluations,
            evaluations_per_s: p.evaluations_per_s,
            elapsed_s: p.elapsed_s,
        };
        if same && p.validation.is_none() {
            *c.points.last_mut().expect("checked") = point;
        } else {
            c.points.push(point);
        }
        if c.stages.last().map_or(true, |s| s.stage != p.stage) {
            c.stages.push(StageRow {
                module: p.module.clone(),
                stage: p.stage,
                name: p.stage_name.clone(),
                generations: 0,
                best: 0.0,
                mean: 0.0,
                worst: None,
                validation: None,
                target: p.target,
                evaluations: 0,
                elapsed_s: None,
                ended: Ended::Cap,
                span: (0, 0),
            });
        }
    }
    for c in &mut out {
        for (x, p) in c.points.iter_mut().enumerate() {
            p.x = x;
        }
        for s in &mut c.stages {
            let pts: Vec<&Point> = c.points.iter().filter(|p| p.stage == s.stage).collect();
            let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
                continue;
            };
            s.generations = pts.len() as u32;
            s.best = last.best;
            s.mean = last.mean;
            s.worst = last.worst;
            s.validation = pts.iter().rev().find_map(|p| p.validation);
            s.evaluations = last.evaluations;
            s.elapsed_s = last.elapsed_s;
            s.span = (first.x, last.x);
            let validated = pts.iter().any(|p| p.validation.is_some());
            let score = if validated { last.validation } else { Some(last.best) };
            s.ended = match (score, s.target) {
                (_, None) => Ended::Unknown,
                (Some(v), Some(t)) if v >= t => Ended::Target,
                _ => Ended::Cap,
            };
        }
    }
    if !finished {
        if let Some(s) = out.last_mut().and_then(|c| c.stages.last_mut()) {
            if s.ended == Ended::Cap {
                s.ended = Ended::Running;
            }
        }
    }
    out
}

impl RunData {
    /// Reads a run folder.
    pub fn load(dir: &Path) -> Result<Self, ReportError> {
        let file = dir.join("progress.jsonl");
        let text = std::fs::read_to_string(&file).map_err(io(&file))?;
        let lines = parse_progress(&text, &file.display().to_string())?;
        if lines.is_empty() {
            return Err(ReportError::Empty(file.display().to_string()));
        }
        let finished = dir.join("summary.json").is_file();
        let mut artifacts: Vec<(PathBuf, Artifact)> = Vec::new();
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("artifacts"))
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        files.sort();
        for f in files {
            // A file that is not an artifact is left out of the report (the
            // coordinator says so on resume), not a reason to refuse it.
            let Ok(a) = Artifact::load(&f) else { continue };
            let newer = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
            match artifacts.iter_mut().find(|(_, b)| b.module == a.module) {
                Some(slot) if newer(&f) >= newer(&slot.0) => *slot = (f, a),
                Some(_) => {}
                None => artifacts.push((f, a)),
            }
        }
        Ok(RunData {
            dir: dir.to_path_buf(),
            // Reports written by `cambrain study` before 2026-12-15 name no
            // run: the folder's name stands in.
            run: match lines[0].run.as_str() {
                "" => dir
                    .file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                r => r.to_string(),
            },
            curves: curves(&lines, finished),
            lines,
            artifacts,
            finished,
        })
    }

    /// Every stage of every module, in order.
    pub fn stage_table(&self) -> Vec<StageRow> {
        stage_table(&self.curves)
    }
}

/// Every stage of every curve, in order.
pub fn stage_table(curves: &[Curve]) -> Vec<StageRow> {
    curves.iter().flat_map(|c| c.stages.iter().cloned()).collect()
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.4}"))
}

/// The per-stage table as text, a row per stage.
pub fn table_text(rows: &[StageRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<16} {:>5}  {:<28} {:>5}  {:>7} {:>7} {:>7}  {:>10} {:>7}  {:<7} {:>9} {:>8}",
        "module", "stage", "name", "gens", "best", "mean", "worst", "validation", "target", "ended", "evals", "time"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<16} {:>5}  {:<28} {:>5}  {:>7.4} {:>7.4} {:>7}  {:>10} {:>7}  {:<7} {:>9} {:>8}",
            r.module,
            r.stage,
            r.name,
            r.generations,
            r.best,
            r.mean,
            opt(r.worst),
            opt(r.validation),
            opt(r.target),
            r.ended.word(),
            r.evaluations,
            r.elapsed_s.map_or_else(|| "-".to_string(), |t| format!("{t:.0} s")),
        );
    }
    s
}

fn csv_opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

/// `generations.csv`: one row per progress line; a validation round's row
/// says `validation` in `round` and carries its figure in `validation`.
pub fn generations_csv(lines: &[Progress]) -> String {
    let mut s = String::from(
        "module,stage,stage_name,generation,round,best,mean,worst,std,validation,target,evaluations,evaluations_per_s,elapsed_s,workers\n",
    );
    for p in lines {
        let name = if p.stage_name.contains([',', '"', '\n']) {
            format!("\"{}\"", p.stage_name.replace('"', "\"\""))
        } else {
            p.stage_name.clone()
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.module,
            p.stage,
            name,
            p.generation,
            if p.validation.is_some() { "validation" } else { "train" },
            p.best,
            p.mean,
            csv_opt(p.worst),
            csv_opt(p.std),
            csv_opt(p.validation),
            csv_opt(p.target),
            p.evaluations,
            p.evaluations_per_s,
            csv_opt(p.elapsed_s),
            p.workers
        );
    }
    s
}

/// The last `width` values as a sparkline of block characters, scaled
/// between their own minimum and maximum (all equal: a flat middle line).
pub fn sparkline(values: &[f64], width: usize) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let v = &values[values.len().saturating_sub(width)..];
    let finite = v.iter().copied().filter(|x| x.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    v.iter()
        .map(|&x| {
            if !x.is_finite() {
                ' '
            } else if hi - lo < 1e-12 {
                BARS[3]
            } else {
                BARS[(((x - lo) / (hi - lo)) * 7.0).round() as usize]
            }
        })
        .collect()
}

/// What [`write_all`] wrote.
#[derive(Clone, Debug)]
pub struct Written {
    /// The files, in the order written.
    pub files: Vec<PathBuf>,
    /// The data they show.
    pub data: RunData,
}

/// Writes `report.html`, `fitness.png`, `fitness.svg` and
/// `generations.csv` into the run folder `dir`.
pub fn write_all(dir: &Path) -> Result<Written, ReportError> {
    let data = RunData::load(dir)?;
    let mut files = Vec::new();
    let csv = dir.join("generations.csv");
    std::fs::write(&csv, generations_csv(&data.lines)).map_err(io(&csv))?;
    files.push(csv);
    let stem = dir.join("fitness");
    fitness_figure(&data.curves).write(&stem).map_err(io(&stem))?;
    files.push(stem.with_extension("png"));
    files.push(stem.with_extension("svg"));
    let page = dir.join("report.html");
    std::fs::write(&page, html(&data)).map_err(io(&page))?;
    files.push(page);
    Ok(Written { files, data })
}

#[cfg(test)]
mod tests;
