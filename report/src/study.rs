//! A study: the experiment for many run seeds, each run's champions
//! measured on test arenas (or, for choosing settings, tuning arenas)
//! beside the hand-written baselines, then the survival experiment with
//! each run's modules; a table in markdown and CSV (`cambrain study`).
//!
//! Test arenas are generated from small seeds (`0..N`), which training and
//! validation never draw (their seeds all have the top bit set), and the
//! test trials use their own evaluation seeds. Nothing here feeds back into
//! evolution: the study only measures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use cambrain_core::engine::{Advance, Engine, RunIdentity};
use cambrain_core::experiment::Experiment;
use cambrain_core::local::run_local;
use cambrain_eval::artifact::{find_module, Artifact, ArtifactError};
use cambrain_eval::generate::{generate, survival_with_corner, ArenaKind, TRAINING_SEED_BIT};
use cambrain_eval::{run_trials, Braitenberg, Driver, EvalError, Fitness, Metrics, ModuleInputs, StartPoses, Task};
use cambrain_khepera::World;
use cambrain_survival::setup::{self as survival, PolicyKind, SetupError, PAPER_STEPS};
use serde::Serialize;

/// Following Light test trials start at least this far from the lamp (mm).
pub const AWAY_FROM_LAMP_MM: f64 = 250.0;
/// Added to a test arena's index to give its trials' evaluation seed.
const TEST_EVAL_SEED: u64 = 0x7e57_0000;

/// What a study is asked to do.
#[derive(Clone, Debug)]
pub struct StudyConfig {
    /// The run seeds.
    pub seeds: Vec<u64>,
    /// The seeds as the user gave them (`1-10`), for the table's heading.
    pub seeds_label: String,
    /// The experiment (its seed is replaced by each run seed).
    pub experiment: Experiment,
    /// Scale the experiment down (`--preset quick`).
    pub quick: bool,
    /// A folder per seed (artifacts, summary, progress, report) and the tables.
    pub out: PathBuf,
    /// Which arenas the champions are measured in.
    pub material: Material,
    /// Arenas of each kind.
    pub arenas: u32,
    /// Trials in each test arena, each from its own random start pose.
    pub trials: u32,
    /// Steps per test trial.
    pub steps: u32,
    /// Survival seeds in each survival arena.
    pub survival_seeds: u64,
    /// Step cap of a survival run.
    pub survival_steps: u32,
    /// Evaluator threads.
    pub threads: usize,
    /// Measure the champions kept in `DIR/seed-N/artifacts`, whatever run
    /// made them (a kept tuning run, say), instead of evolving or reusing
    /// runs in `out`; the seed folders are only read.
    pub champions: Option<PathBuf>,
}

/// The arenas a study measures in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Material {
    /// Test arenas, from seeds `0..N` that no training or validation ever
    /// draws: for reporting, never for choosing a setting.
    Test,
    /// Tuning arenas, from training-space seeds (2^63 + 701.. for rooms,
    /// corridors and mazes, + 801.. for lamps, + 901.. for survival) that
    /// no run draws either (runs derive theirs from the run seed): for
    /// choosing settings without looking at a test number.
    Tuning,
}

/// What stops a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The settings cannot make a study.
    #[error("{0}")]
    Config(String),
    /// A run failed.
    #[error("seed {seed}: {why}")]
    Run {
        /// The run seed.
        seed: u64,
        /// Why.
        why: String,
    },
    /// A seed's folder holds a finished run of another experiment, seed or
    /// settings, or one whose experiment cannot be told.
    #[error("seed {seed}: {folder} holds {what}: remove it or give another --out")]
    Stale {
        /// The run seed.
        seed: u64,
        /// The seed's folder.
        folder: String,
        /// What it holds instead.
        what: String,
    },
    /// A champion could not be built or tested.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// An artifact could not be read or written.
    #[error(transparent)]
    Artifact(#[from] ArtifactError),
    /// A survival run could not start.
    #[error(transparent)]
    Survival(#[from] SetupError),
    /// A run's report could not be written.
    #[error(transparent)]
    Report(#[from] crate::ReportError),
    /// A file could not be written.
    #[error("{file}: {source}")]
    Io {
        /// The file or folder.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        file: path.display().to_string(),
        source,
    }
}

/// What the study tells as it goes.
pub enum Note<'a> {
    /// A run's progress, one line that the next replaces.
    Progress(&'a str),
    /// A line to keep.
    Line(&'a str),
}

/// The study's outcome: the tables as written into `out`.
#[derive(Clone, Debug)]
pub struct Tables {
    /// `study.md`.
    pub markdown: String,
    /// `study.csv`.
    pub csv: String,
    /// The seeds' rows, in seed order.
    pub rows: Vec<Row>,
}

/// Avoiding Obstacle in the study's arenas of one kind.
#[derive(Clone, Debug, Default, Serialize)]
pub struct AvoidFigures {
    /// Collisions per step.
    pub collision_rate: f64,
    /// Mean speed, a fraction of full speed.
    pub mean_speed: f64,
}

/// Following Light in the study's lamp arenas.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct FollowFigures {
    /// Trials that reached the lamp.
    pub reach_rate: f64,
    /// Collisions per step before reaching it.
    pub collision_rate_before_reach: f64,
}

impl FollowFigures {
    /// At least 80 % reach with under 5 % collisions on the way.
    pub fn ok(&self) -> bool {
        self.reach_rate >= 0.8 && self.collision_rate_before_reach < 0.05
    }
}

/// Survival over every arena and seed.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SurvivalFigures {
    /// Runs that lived at least the paper's 4690 steps.
    pub reached_paper: f64,
    /// Median steps survived.
    pub median_steps: f64,
    /// The same for the random baseline.
    pub random_reached_paper: f64,
    /// Median steps of the random baseline.
    pub random_median_steps: f64,
    /// By survival arena, in the study's order: its name and the share of
    /// its runs that lived the paper's steps with the Maes network.
    pub by_arena: Vec<(String, f64)>,
}

/// One row of the table: a run seed's champions (or the baseline).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Row {
    /// The run seed (`None`: the Braitenberg baseline).
    pub seed: Option<u64>,
    /// By arena kind: room, corridor, maze (empty: the run has no Avoiding
    /// Obstacle module).
    pub avoid: Vec<(String, AvoidFigures)>,
    /// Following Light (`None`: the run has no Following Light module).
    pub follow: Option<FollowFigures>,
    /// Survival (`None`: the run lacks one of the two modules).
    pub survival: Option<SurvivalFigures>,
    /// Validation fitness of the champions (avoid, follow).
    pub validation: (Option<f64>, Option<f64>),
}

impl Row {
    /// Under 5 % collisions at over half speed in every kind.
    pub fn avoid_ok(&self) -> bool {
        !self.avoid.is_empty()
            && self
                .avoid
                .iter()
                .all(|(_, f)| f.collision_rate < 0.05 && f.mean_speed > 0.5)
    }
    /// At least 80 % reach with under 5 % collisions on the way.
    pub fn follow_ok(&self) -> bool {
        self.follow.as_ref().is_some_and(FollowFigures::ok)
    }
}

fn test_task(worlds: Vec<Arc<World>>, starts: StartPoses, trials: u32, steps: u32) -> Task {
    Task {
        worlds,
        starts,
        inputs: ModuleInputs::Ir,
        fitness: Fitness::AvoidObstacle,
        steps,
        trials,
        noise: true,
    }
}

/// Runs `driver` in each arena for `trials` trials; the metrics pooled.
fn pooled(
    driver: &mut dyn Driver,
    arenas: &[World],
    starts: &StartPoses,
    trials: u32,
    steps: u32,
) -> Result<Metrics, StudyError> {
    let mut all = cambrain_eval::Evaluation::default();
    for (i, w) in arenas.iter().enumerate() {
        let task = test_task(vec![Arc::new(w.clone())], starts.clone(), trials, steps);
        let e = run_trials(driver, &task, TEST_EVAL_SEED + i as u64, false)?;
        all.trials.extend(e.trials);
    }
    Ok(Metrics::of(&all, steps))
}

/// The study's fixed arenas: test or tuning material.
struct TestSet {
    avoid: Vec<(ArenaKind, Vec<World>)>,
    lamps: Vec<World>,
    survival: Vec<World>,
}

impl TestSet {
    fn new(n: u32, material: Material) -> Self {
        let kinds = [ArenaKind::Room, ArenaKind::Corridor, ArenaKind::Maze];
        let from = |base: u64| match material {
            Material::Test => 0,
            Material::Tuning => TRAINING_SEED_BIT + base,
        };
        Self {
            avoid: kinds
                .iter()
                .map(|&k| (k, (0..n as u64).map(|i| generate(k, from(701) + i)).collect()))
                .collect(),
            // As many lamp arenas as avoid arenas of all kinds together.
            lamps: (0..3 * n as u64)
                .map(|i| generate(ArenaKind::Lamp, from(801) + i))
                .collect(),
            survival: match material {
                // The repository's survival arena (lamp top right), and two
                // with the lamp in other corners.
                Material::Test => vec![
                    cambrain_eval::arenas::survival_arena(),
                    survival_with_corner(3, 0),
                    survival_with_corner(0, 1),
                ],
                Material::Tuning => (0..3).map(|i| generate(ArenaKind::Survival, from(901) + i)).collect(),
            },
        }
    }
}

/// `follow` in the study's lamp arenas, from start poses at least
/// [`AWAY_FROM_LAMP_MM`] from the lamp.
fn follow_figures(cfg: &StudyConfig, set: &TestSet, follow: &mut dyn Driver) -> Result<FollowFigures, StudyError> {
    let away = StartPoses::Random {
        region: [60.0, 60.0, 940.0, 940.0],
        away_from_lamp_mm: AWAY_FROM_LAMP_MM,
    };
    let m = pooled(follow, &set.lamps, &away, cfg.trials, cfg.steps)?;
    Ok(FollowFigures {
        reach_rate: m.reach_rate,
        collision_rate_before_reach: m.collision_rate_before_reach,
    })
}

/// The figures of one row: Avoiding Obstacle and Following Light in their
/// arenas, each if given, then the survival runs, if asked (with these
/// evolved modules, or `None`: the Braitenberg ones with `light`).
fn measure(
    cfg: &StudyConfig,
    set: &TestSet,
    avoid: Option<&mut dyn Driver>,
    follow: Option<&mut dyn Driver>,
    survive: Option<(Option<(Artifact, Artifact)>, Braitenberg)>,
) -> Result<Row, StudyError> {
    let random = StartPoses::Random {
        region: [60.0, 60.0, 940.0, 940.0],
        away_from_lamp_mm: 0.0,
    };
    let mut row = Row::default();
    if let Some(avoid) = avoid {
        for (kind, worlds) in &set.avoid {
            let m = pooled(avoid, worlds, &random, cfg.trials, cfg.steps)?;
            row.avoid.push((
                kind.name().to_string(),
                AvoidFigures {
                    collision_rate: m.collision_rate,
                    mean_speed: m.mean_speed,
                },
            ));
        }
    }
    if let Some(follow) = follow {
        row.follow = Some(follow_figures(cfg, set, follow)?);
    }
    let Some((modules, light)) = survive else {
        return Ok(row);
    };
    let mut maes = Vec::new();
    let mut rand = Vec::new();
    let share = |v: &[u32]| v.iter().filter(|&&s| s >= PAPER_STEPS).count() as f64 / v.len().max(1) as f64;
    let mut by_arena = Vec::new();
    for w in &set.survival {
        let l = survival::Setup::paper(
            w.clone(),
            survival::Controller::pair(modules.clone(), light),
            cfg.survival_steps,
        )?;
        let first = maes.len();
        for s in 1..=cfg.survival_seeds {
            maes.push(l.run(PolicyKind::Maes, s)?.summary.steps_survived);
            rand.push(l.run(PolicyKind::Random, s)?.summary.steps_survived);
        }
        by_arena.push((w.name.clone(), share(&maes[first..])));
    }
    row.survival = Some(SurvivalFigures {
        reached_paper: share(&maes),
        median_steps: median(&mut maes),
        random_reached_paper: share(&rand),
        random_median_steps: median(&mut rand),
        by_arena,
    });
    Ok(row)
}

fn median(v: &mut [u32]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_unstable();
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2] as f64
    } else {
        (v[n / 2 - 1] as f64 + v[n / 2] as f64) / 2.0
    }
}

/// A run's two champions, either of which an experiment may lack.
type Champions = (Option<Artifact>, Option<Artifact>);

fn champions(artifacts: &Path) -> Result<Champions, StudyError> {
    let found = (
        find_module(artifacts, "avoid_obstacle")?,
        find_module(artifacts, "follow_light")?,
    );
    if let (None, None) = found {
        return Err(ArtifactError::Invalid {
            file: artifacts.display().to_string(),
            why: "neither an avoid_obstacle nor a follow_light artifact".into(),
        }
        .into());
    }
    Ok(found)
}

/// Which run a seed's folder holds: the study's `run.json`, or the
/// checkpoint of a `cambrain run --out` folder (whose other fields are
/// ignored here); `Err` says why it cannot be told.
fn read_identity(dir: &Path) -> Result<RunIdentity, String> {
    for name in ["run.json", "checkpoint.json"] {
        let p = dir.join(name);
        let Ok(bytes) = std::fs::read(&p) else { continue };
        return serde_json::from_slice(&bytes).map_err(|e| format!("{name}, which does not say its experiment ({e})"));
    }
    Err("a finished run without run.json or checkpoint.json, so its experiment cannot be told".into())
}

/// Evolves seed `seed` into `dir` (or finds it there, finished, of the
/// same experiment, seed and settings), as `cambrain run --seed S` would;
/// returns the two champions.
fn evolve(cfg: &StudyConfig, seed: u64, dir: &Path, note: &mut dyn FnMut(Note)) -> Result<Champions, StudyError> {
    let summary = dir.join("summary.json");
    let artifacts = dir.join("artifacts");
    let mut exp = cfg.experiment.with_seed(seed);
    if cfg.quick {
        exp = exp.quick();
    }
    let want = RunIdentity::of(&exp);
    if summary.is_file() {
        let stale = |what: String| StudyError::Stale {
            seed,
            folder: dir.display().to_string(),
            what,
        };
        let found = read_identity(dir).map_err(stale)?;
        if let Some(what) = found.differs(&want, false) {
            return Err(stale(what.to_string()));
        }
        note(Note::Line(&format!(
            "seed {seed}: {} holds a finished run of this experiment; measuring it",
            dir.display()
        )));
        return champions(&artifacts);
    }
    let suffix = if cfg.quick { "-quick" } else { "" };
    let run = format!("{}{suffix}-{seed}", exp.spec().name);
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let started = std::time::Instant::now();
    let mut engine = Engine::new(exp, &run);
    let mut found: Vec<Artifact> = Vec::new();
    let mut log = String::new();
    let last = run_local(&mut engine, cfg.threads.max(1), |e, adv| {
        let r = match adv {
            Advance::Generation(r) | Advance::Module(r, _) | Advance::Finished(r, _, _) => r,
        };
        let line = cambrain_protocol::report::Progress {
            elapsed_s: Some(started.elapsed().as_secs_f64()),
            ..cambrain_core::coordinator::progress_of(&e.checkpoint().run, e.experiment(), r)
        };
        let _ = writeln!(log, "{}", line.to_json());
        if let Advance::Module(_, a) | Advance::Finished(_, a, _) = adv {
            found.push((**a).clone());
        }
        let cp = e.checkpoint();
        note(Note::Progress(&format!(
            "seed {seed}: {} stage {} generation {:>3}, best {:.3}{}",
            r.module,
            r.stage,
            cp.generation,
            r.best,
            r.validation.map(|v| format!(", validation {v:.3}")).unwrap_or_default()
        )));
    })
    .map_err(|why| StudyError::Run { seed, why })?;
    let Advance::Finished(_, _, s) = last else {
        return Err(StudyError::Run {
            seed,
            why: "the run ended without a summary".into(),
        });
    };
    for a in &found {
        a.save(&artifacts)?;
    }
    let progress = dir.join("progress.jsonl");
    std::fs::write(&progress, log).map_err(io(&progress))?;
    // The record first: a folder with a summary always says whose it is.
    let id = dir.join("run.json");
    std::fs::write(&id, serde_json::to_vec_pretty(&want).expect("identities serialise")).map_err(io(&id))?;
    std::fs::write(&summary, serde_json::to_vec_pretty(&s).expect("summaries serialise")).map_err(io(&summary))?;
    note(Note::Line(&format!(
        "seed {seed}: evolved in {:.0} s, {} evaluations",
        started.elapsed().as_secs_f64(),
        s.evaluations
    )));
    crate::write_all(dir)?;
    note(Note::Line(&format!("report: {}", dir.join("report.html").display())));
    champions(&artifacts)
}

/// Seed `seed`'s champions kept in `dir/artifacts` (`--champions`).
fn kept(dir: &Path, seed: u64, note: &mut dyn FnMut(Note)) -> Result<Champions, StudyError> {
    let artifacts = dir.join("artifacts");
    if !artifacts.is_dir() {
        return Err(StudyError::Config(format!(
            "seed {seed}: no champions to measure: {} is not a folder",
            artifacts.display()
        )));
    }
    note(Note::Line(&format!(
        "seed {seed}: measuring the champions in {}",
        artifacts.display()
    )));
    champions(&artifacts)
}

/// Runs the study: evolves (or finds, finished, in `out`) each seed's run,
/// measures its champions and the baselines on the test material, and
/// writes `study.md`, `study.csv` and the figure `study.png` / `study.svg`
/// ([`crate::study_figure`]) into `out`.
pub fn study(cfg: &StudyConfig, mut note: impl FnMut(Note)) -> Result<Tables, StudyError> {
    if cfg.seeds.is_empty() {
        return Err(StudyError::Config("no run seeds".into()));
    }
    if cfg.arenas == 0 || cfg.trials == 0 || cfg.steps == 0 || cfg.survival_seeds == 0 {
        return Err(StudyError::Config(
            "--arenas, --trials, --steps and --survival-seeds must be at least 1".into(),
        ));
    }
    std::fs::create_dir_all(&cfg.out).map_err(io(&cfg.out))?;
    let set = TestSet::new(cfg.arenas, cfg.material);
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    for &seed in &cfg.seeds {
        let (a, f) = match &cfg.champions {
            Some(from) => kept(&from.join(format!("seed-{seed}")), seed, &mut note)?,
            None => evolve(cfg, seed, &cfg.out.join(format!("seed-{seed}")), &mut note)?,
        };
        let (mut da, mut df) = (
            a.as_ref().map(Artifact::driver).transpose()?,
            f.as_ref().map(Artifact::driver).transpose()?,
        );
        let both = a.clone().zip(f.clone());
        let survive = both.is_some().then_some((both, Braitenberg::FollowLight));
        let mut row = measure(
            cfg,
            &set,
            da.as_mut().map(|d| d as &mut dyn Driver),
            df.as_mut().map(|d| d as &mut dyn Driver),
            survive,
        )?;
        row.seed = Some(seed);
        let v = |x: &Option<Artifact>| {
            x.as_ref()
                .and_then(|x| x.validation.as_ref())
                .map(|v| v.candidates[0].1)
        };
        row.validation = (v(&a), v(&f));
        let ok = |has: bool, ok: bool| match (has, ok) {
            (false, _) => "-",
            (true, true) => "ok",
            (true, false) => "short",
        };
        note(Note::Line(&format!(
            "seed {seed}: avoid {} follow {} survival {}",
            ok(a.is_some(), row.avoid_ok()),
            ok(f.is_some(), row.follow_ok()),
            row.survival.as_ref().map_or("-".to_string(), |v| format!(
                "{:.0} % >= {PAPER_STEPS}",
                100.0 * v.reached_paper
            ))
        )));
        rows.push(row);
    }
    let mut base = measure(
        cfg,
        &set,
        Some(&mut Braitenberg::AvoidObstacle),
        Some(&mut Braitenberg::FollowLight),
        Some((None, Braitenberg::FollowLight)),
    )?;
    base.seed = None;
    // A stronger hand-written light-follower, which searches straight ahead
    // instead of circling.
    let straight = measure(
        cfg,
        &set,
        None,
        Some(&mut Braitenberg::FollowLightStraight),
        Some((None, Braitenberg::FollowLightStraight)),
    )?;
    let markdown = markdown(cfg, &rows, &base, &straight, started.elapsed().as_secs_f64());
    let csv = csv(&rows, &base, &straight);
    for (name, text) in [("study.md", &markdown), ("study.csv", &csv)] {
        let p = cfg.out.join(name);
        std::fs::write(&p, text).map_err(io(&p))?;
    }
    let stem = cfg.out.join("study");
    crate::study_figure(&rows, &base, &straight)
        .write(&stem)
        .map_err(io(&stem))?;
    Ok(Tables { markdown, csv, rows })
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn avoid_cells(r: &Row) -> String {
    r.avoid
        .iter()
        .map(|(_, f)| format!("{} % @ {:.2}", pct(f.collision_rate), f.mean_speed))
        .collect::<Vec<_>>()
        .join(" | ")
}

fn markdown(cfg: &StudyConfig, rows: &[Row], base: &Row, straight: &Row, secs: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# cambrain study\n");
    let (material, seeds) = match cfg.material {
        Material::Test => ("test arenas (never drawn in training or validation)", "seeds"),
        Material::Tuning => (
            "tuning arenas (training-space seeds no run draws; for choosing settings, not for reporting)",
            "seeds 2^63 +",
        ),
    };
    let from = |base: u32| if cfg.material == Material::Tuning { base } else { 0 };
    let _ = writeln!(
        s,
        "Run seeds {}; {material}: rooms, corridors and mazes from {seeds} {}..{} each, lamp arenas from {seeds} {}..{}; {} trials of {} steps in each from random start poses (Following Light at least {AWAY_FROM_LAMP_MM} mm from the lamp); survival: 3 arenas x {} seeds, cap {} steps. This invocation took {:.0} s ({}).\n",
        cfg.seeds_label,
        from(701),
        from(701) + cfg.arenas,
        from(801),
        from(801) + 3 * cfg.arenas,
        cfg.trials,
        cfg.steps,
        cfg.survival_seeds,
        cfg.survival_steps,
        secs,
        match &cfg.champions {
            Some(dir) => format!(
                "the champions kept in {}/seed-N/artifacts, measured; nothing evolved",
                dir.display()
            ),
            None => "seeds already evolved in --out are measured, not evolved again".into(),
        }
    );
    let yes = |b: bool| if b { "yes" } else { "no" };
    let val = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or("-".into());
    let avoiders: Vec<&Row> = rows.iter().filter(|r| !r.avoid.is_empty()).collect();
    if !avoiders.is_empty() {
        let _ = writeln!(s, "## Avoiding Obstacle (collisions per step @ mean speed)\n");
        let _ = writeln!(s, "| run seed | room | corridor | maze | validation | ok |");
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for r in &avoiders {
            let seed = r.seed.expect("a seed");
            let _ = writeln!(
                s,
                "| {seed} | {} | {} | {} |",
                avoid_cells(r),
                val(r.validation.0),
                yes(r.avoid_ok())
            );
        }
        let _ = writeln!(
            s,
            "| Braitenberg | {} | | {} |",
            avoid_cells(base),
            yes(base.avoid_ok())
        );
        let ok = avoiders.iter().filter(|r| r.avoid_ok()).count();
        let _ = writeln!(
            s,
            "\n{ok} of {} seeds under 5 % collisions above half speed in every kind.\n",
            avoiders.len()
        );
    }
    let followers: Vec<(&Row, FollowFigures)> = rows.iter().filter_map(|r| Some((r, r.follow?))).collect();
    let (bf, sf) = (base.follow.unwrap_or_default(), straight.follow.unwrap_or_default());
    if !followers.is_empty() {
        let _ = writeln!(s, "## Following Light\n");
        let _ = writeln!(
            s,
            "| run seed | reached the lamp | collisions on the way | validation | ok |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        let line = |label: String, f: &FollowFigures, v: String| {
            format!(
                "| {label} | {} % | {} % | {v} | {} |",
                pct(f.reach_rate),
                pct(f.collision_rate_before_reach),
                yes(f.ok())
            )
        };
        for (r, f) in &followers {
            let _ = writeln!(
                s,
                "{}",
                line(r.seed.expect("a seed").to_string(), f, val(r.validation.1))
            );
        }
        let _ = writeln!(s, "{}", line("Braitenberg".into(), &bf, String::new()));
        let _ = writeln!(
            s,
            "{}",
            line("Braitenberg, searching straight ahead".into(), &sf, String::new())
        );
        let mut reach: Vec<f64> = followers.iter().map(|(_, f)| f.reach_rate).collect();
        reach.sort_by(f64::total_cmp);
        let ok = followers.iter().filter(|(_, f)| f.ok()).count();
        let _ = writeln!(
            s,
            "\n{ok} of {} seeds reach the lamp from at least 80 % of start poses with under 5 % collisions on the way; median reach {} % (Braitenberg {} %, searching straight ahead {} %).\n",
            followers.len(),
            pct(reach.get(reach.len() / 2).copied().unwrap_or(0.0)),
            pct(bf.reach_rate),
            pct(sf.reach_rate)
        );
    }
    let p = cambrain_action::Network::paper().params().clone();
    let _ = writeln!(
        s,
        "## Survival (Maes network of `action/networks/paper.toml`: pi {}, theta {}, phi {}, gamma {}, delta {})\n",
        p.pi, p.theta, p.phi, p.gamma, p.delta
    );
    let _ = writeln!(
        s,
        "| run seed | runs >= {PAPER_STEPS} steps | median steps | random: >= {PAPER_STEPS} | random: median |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    let bases = [
        ("Braitenberg modules", base),
        ("Braitenberg modules, searching straight ahead", straight),
    ];
    for (label, r) in labelled(rows, bases) {
        let Some(f) = &r.survival else { continue };
        let _ = writeln!(
            s,
            "| {} | {} % | {:.0} | {} % | {:.0} |",
            label,
            pct(f.reached_paper),
            f.median_steps,
            pct(f.random_reached_paper),
            f.random_median_steps
        );
    }
    if let Some((all, random)) = pooled_survival(rows) {
        let _ = writeln!(
            s,
            "\nEvolved modules: {} % of all survival runs reach {PAPER_STEPS} steps (the random policy: {} %).",
            pct(all),
            pct(random)
        );
        let arenas: Vec<String> = pooled_by_arena(rows)
            .iter()
            .map(|(name, v)| format!("`{name}` {} %", pct(*v)))
            .collect();
        let _ = writeln!(s, "By survival arena, all seeds: {}.", arenas.join(", "));
    } else {
        let _ = writeln!(s, "\nNo run has both modules, so none is in the survival experiment.");
    }
    s
}

/// The share of all the seeds' survival runs that lived the paper's steps,
/// with the Maes network and with the random policy: the figure issue 9
/// judges (every seed has as many runs, so it is the mean of the seeds'
/// shares). `None` when no run has both modules.
pub fn pooled_survival(rows: &[Row]) -> Option<(f64, f64)> {
    let survived: Vec<&SurvivalFigures> = rows.iter().filter_map(|r| r.survival.as_ref()).collect();
    let n = survived.len() as f64;
    (!survived.is_empty()).then(|| {
        (
            survived.iter().map(|f| f.reached_paper).sum::<f64>() / n,
            survived.iter().map(|f| f.random_reached_paper).sum::<f64>() / n,
        )
    })
}

/// The share of the seeds' survival runs in each survival arena that lived
/// the paper's steps with the Maes network (every seed has as many runs in
/// each, so it is the mean of the seeds' shares there), named as the first
/// surviving row names them.
pub fn pooled_by_arena(rows: &[Row]) -> Vec<(String, f64)> {
    let survived: Vec<&SurvivalFigures> = rows.iter().filter_map(|r| r.survival.as_ref()).collect();
    let Some(first) = survived.first() else {
        return Vec::new();
    };
    let n = survived.len() as f64;
    (0..first.by_arena.len())
        .map(|i| {
            let sum: f64 = survived.iter().filter_map(|f| f.by_arena.get(i)).map(|(_, v)| v).sum();
            (first.by_arena[i].0.clone(), sum / n)
        })
        .collect()
}

/// The seeds' rows, each named by its seed, then the baselines' under their names.
fn labelled<'a>(rows: &'a [Row], bases: [(&str, &'a Row); 2]) -> impl Iterator<Item = (String, &'a Row)> {
    let seeds = rows
        .iter()
        .map(|r| (r.seed.map(|x| x.to_string()).unwrap_or_default(), r));
    seeds.chain(bases.map(|(name, r)| (name.to_string(), r)))
}

fn csv(rows: &[Row], base: &Row, straight: &Row) -> String {
    let mut s = String::from(
        "seed,room_collisions,room_speed,corridor_collisions,corridor_speed,maze_collisions,maze_speed,avoid_ok,follow_reach,follow_collisions_on_way,follow_ok,survival_reached_4690,survival_median_steps,random_reached_4690,random_median_steps,avoid_validation,follow_validation\n",
    );
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for (seed, r) in labelled(rows, [("braitenberg", base), ("braitenberg_straight", straight)]) {
        let mut av: Vec<String> = r
            .avoid
            .iter()
            .flat_map(|(_, f)| [f.collision_rate.to_string(), f.mean_speed.to_string()])
            .collect();
        av.resize(6, String::new());
        let (f, v) = (r.follow.as_ref(), r.survival.as_ref());
        let _ = writeln!(
            s,
            "{seed},{},{},{},{},{},{},{},{},{},{},{}",
            av.join(","),
            if r.avoid.is_empty() {
                String::new()
            } else {
                r.avoid_ok().to_string()
            },
            opt(f.map(|f| f.reach_rate)),
            opt(f.map(|f| f.collision_rate_before_reach)),
            f.map(|f| f.ok().to_string()).unwrap_or_default(),
            opt(v.map(|v| v.reached_paper)),
            opt(v.map(|v| v.median_steps)),
            opt(v.map(|v| v.random_reached_paper)),
            opt(v.map(|v| v.random_median_steps)),
            opt(r.validation.0),
            opt(r.validation.1)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tuning_and_test_arenas_are_apart_and_tuning_ones_are_training_space_seeds() {
        let names = |set: &TestSet| -> Vec<String> {
            set.avoid
                .iter()
                .flat_map(|(_, w)| w.iter())
                .chain(&set.lamps)
                .chain(&set.survival)
                .map(|w| w.name.clone())
                .collect()
        };
        let (test, tuning) = (TestSet::new(2, Material::Test), TestSet::new(2, Material::Tuning));
        let (a, b) = (names(&test), names(&tuning));
        assert_eq!(a.len(), b.len());
        assert!(a.iter().all(|n| !b.contains(n)), "{a:?} {b:?}");
        assert_eq!(tuning.lamps[0].name, format!("lamp-{}", TRAINING_SEED_BIT + 801));
        assert_eq!(tuning.avoid[0].1[1].name, format!("room-{}", TRAINING_SEED_BIT + 702));
        assert_eq!(test.lamps[5].name, "lamp-5");
        assert!(tuning.survival.iter().all(|w| w.lamps().iter().any(|l| l.on)));
    }

    #[test]
    fn a_seed_folder_is_reused_only_for_its_own_experiment_seed_and_settings() {
        let dir = std::env::temp_dir().join(format!("cambrain-study-identity-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let exp = Experiment::default_experiment().with_seed(7);
        let want = RunIdentity::of(&exp);
        assert!(read_identity(&dir).unwrap_err().contains("cannot be told"));
        std::fs::write(dir.join("run.json"), serde_json::to_vec(&want).unwrap()).unwrap();
        assert_eq!(read_identity(&dir).unwrap().differs(&want, false), None);
        let other = |e: &Experiment| RunIdentity::of(e).differs(&want, false).unwrap().to_string();
        assert_eq!(other(&exp.with_seed(8)), "a run of seed 8, not 7");
        assert!(
            other(&exp.quick()).contains("other settings (hash "),
            "{}",
            other(&exp.quick())
        );
        // A `cambrain run --out` folder says it in its checkpoint.
        std::fs::remove_file(dir.join("run.json")).unwrap();
        let cp = serde_json::json!({ "experiment": "paper", "seed": 7, "settings": want.settings, "population": [] });
        std::fs::write(dir.join("checkpoint.json"), cp.to_string()).unwrap();
        assert_eq!(read_identity(&dir).unwrap().differs(&want, false), None);
        // One that does not record its seed is not taken for any (a resume
        // would be lenient; a study is not).
        let cp = serde_json::json!({ "experiment": "paper", "settings": want.settings });
        std::fs::write(dir.join("checkpoint.json"), cp.to_string()).unwrap();
        assert_eq!(
            read_identity(&dir).unwrap().differs(&want, false).unwrap().to_string(),
            "a run of seed none, not 7"
        );
        assert_eq!(read_identity(&dir).unwrap().differs(&want, true), None);
        std::fs::write(dir.join("checkpoint.json"), "{}").unwrap();
        assert!(read_identity(&dir).unwrap_err().contains("does not say its experiment"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn survival_is_pooled_by_arena_over_the_seeds() {
        let row = |seed, shares: [f64; 2]| Row {
            seed: Some(seed),
            survival: Some(SurvivalFigures {
                reached_paper: (shares[0] + shares[1]) / 2.0,
                by_arena: vec![("survival".into(), shares[0]), ("survival-0-corner3".into(), shares[1])],
                ..SurvivalFigures::default()
            }),
            ..Row::default()
        };
        let rows = [row(1, [1.0, 0.6]), row(2, [0.8, 0.2]), Row::default()];
        let by = pooled_by_arena(&rows);
        assert_eq!(by.len(), 2);
        assert_eq!(by[0].0, "survival");
        assert_eq!(by[1].0, "survival-0-corner3");
        assert!((by[0].1 - 0.9).abs() < 1e-12 && (by[1].1 - 0.4).abs() < 1e-12, "{by:?}");
        assert!(pooled_by_arena(&[Row::default()]).is_empty());
        let cfg = StudyConfig {
            seeds: vec![1, 2],
            seeds_label: "1-2".into(),
            experiment: Experiment::default_experiment(),
            quick: false,
            out: PathBuf::new(),
            material: Material::Test,
            arenas: 1,
            trials: 1,
            steps: 1,
            survival_seeds: 1,
            survival_steps: 1,
            threads: 1,
            champions: None,
        };
        let text = markdown(&cfg, &rows[..2], &Row::default(), &Row::default(), 1.0);
        assert!(
            text.contains("By survival arena, all seeds: `survival` 90.0 %, `survival-0-corner3` 40.0 %."),
            "{text}"
        );
    }

    #[test]
    fn medians() {
        assert_eq!(median(&mut [3, 1, 2]), 2.0);
        assert_eq!(median(&mut [4, 1, 2, 3]), 2.5);
    }
}
