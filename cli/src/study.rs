//! `cambrain study`: the experiment for many run seeds, each run's champions
//! measured on test arenas beside the hand-written baselines, then the
//! survival experiment with each run's modules; a table in markdown and CSV.
//!
//! Test arenas are generated from small seeds (`0..N`), which training and
//! validation never draw (their seeds all have the top bit set), and the
//! test trials use their own evaluation seeds. Nothing here feeds back into
//! evolution: the study only measures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use cambrain_core::engine::{Advance, Engine};
use cambrain_core::experiment::Experiment;
use cambrain_core::local::run_local;
use cambrain_eval::artifact::Artifact;
use cambrain_eval::generate::{generate, survival_with_corner, ArenaKind};
use cambrain_eval::{run_trials, BrainDriver, Braitenberg, Driver, Fitness, Metrics, ModuleInputs, StartPoses, Task};
use cambrain_khepera::World;
use clap::Args as ClapArgs;
use serde::Serialize;

use crate::run::Preset;
use crate::survive::{Loaded, PolicyKind};

#[derive(ClapArgs, Debug)]
#[command(after_help = "Example: cambrain study --seeds 1-10 --out out/study\n\n\
Runs the experiment once per run seed (in this process, one evaluator thread per core: the same \
modules as `cambrain run --seed S`), then tests each run's champions on generated test arenas \
that no training ever draws, beside the Braitenberg baselines, and runs the survival experiment \
with them. Writes study.md and study.csv into --out; a seed whose folder already holds a \
finished run is measured again without evolving it again.")]
pub struct Args {
    /// Run seeds: a range `1-10` or a list `1,4,7`.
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
    /// Test arenas of each kind (generated from seeds 0..N).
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
}

/// The paper's survival figure.
const PAPER_STEPS: u32 = 4690;
/// Following Light test trials start at least this far from the lamp (mm).
const AWAY_FROM_LAMP_MM: f64 = 250.0;
/// Added to a test arena's index to give its trials' evaluation seed.
const TEST_EVAL_SEED: u64 = 0x7e57_0000;

/// Parses `1-10` or `1,4,7`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("{s:?}: expected a range like 1-10 or a list like 1,4,7");
    if let Some((a, b)) = s.split_once('-') {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b || b - a >= 1000 {
            return Err(format!("{s:?}: the range must run upwards over at most 1000 seeds"));
        }
        return Ok((a..=b).collect());
    }
    let v: Vec<u64> = s
        .split(',')
        .map(|p| p.trim().parse())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if v.is_empty() {
        return Err(bad());
    }
    Ok(v)
}

/// Avoiding Obstacle in the test arenas of one kind.
#[derive(Clone, Debug, Default, Serialize)]
pub struct AvoidFigures {
    /// Collisions per step.
    pub collision_rate: f64,
    /// Mean speed, a fraction of full speed.
    pub mean_speed: f64,
}

/// Following Light in the lamp test arenas.
#[derive(Clone, Debug, Default, Serialize)]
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
}

/// One row of the table: a run seed's champions (or the baseline).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Row {
    /// The run seed (`None`: the Braitenberg baseline).
    pub seed: Option<u64>,
    /// By arena kind: room, corridor, maze.
    pub avoid: Vec<(String, AvoidFigures)>,
    /// Following Light.
    pub follow: FollowFigures,
    /// Survival.
    pub survival: SurvivalFigures,
    /// Validation fitness of the champions (avoid, follow).
    pub validation: (Option<f64>, Option<f64>),
}

impl Row {
    /// Under 5 % collisions at over half speed in every kind.
    pub fn avoid_ok(&self) -> bool {
        self.avoid
            .iter()
            .all(|(_, f)| f.collision_rate < 0.05 && f.mean_speed > 0.5)
    }
    /// At least 80 % reach with under 5 % collisions on the way.
    pub fn follow_ok(&self) -> bool {
        self.follow.ok()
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
fn pooled(driver: &mut dyn Driver, arenas: &[World], starts: &StartPoses, trials: u32, steps: u32) -> Result<Metrics> {
    let mut all = cambrain_eval::Evaluation::default();
    for (i, w) in arenas.iter().enumerate() {
        let task = test_task(vec![Arc::new(w.clone())], starts.clone(), trials, steps);
        let e = run_trials(driver, &task, TEST_EVAL_SEED + i as u64, false)?;
        all.trials.extend(e.trials);
    }
    Ok(Metrics::of(&all, steps))
}

fn brain(a: &Artifact) -> Result<BrainDriver> {
    let c = a.chromosome().map_err(anyhow::Error::msg)?;
    Ok(BrainDriver::new(&a.brain, &c, a.inputs, true)?)
}

/// The study's fixed test material.
struct TestSet {
    avoid: Vec<(ArenaKind, Vec<World>)>,
    lamps: Vec<World>,
    survival: Vec<World>,
}

impl TestSet {
    fn new(n: u32) -> Self {
        let kinds = [ArenaKind::Room, ArenaKind::Corridor, ArenaKind::Maze];
        Self {
            avoid: kinds
                .iter()
                .map(|&k| (k, (0..n as u64).map(|i| generate(k, i)).collect()))
                .collect(),
            // As many lamp arenas as avoid arenas of all kinds together.
            lamps: (0..3 * n as u64).map(|i| generate(ArenaKind::Lamp, i)).collect(),
            // The repository's survival arena (lamp top right), and two with
            // the lamp in other corners.
            survival: vec![
                cambrain_eval::arenas::survival_arena(),
                survival_with_corner(3, 0),
                survival_with_corner(0, 1),
            ],
        }
    }
}

/// `follow` in the lamp test arenas, from start poses at least
/// [`AWAY_FROM_LAMP_MM`] from the lamp.
fn follow_figures(args: &Args, set: &TestSet, follow: &mut dyn Driver) -> Result<FollowFigures> {
    let away = StartPoses::Random {
        region: [60.0, 60.0, 940.0, 940.0],
        away_from_lamp_mm: AWAY_FROM_LAMP_MM,
    };
    let m = pooled(follow, &set.lamps, &away, args.trials, args.steps)?;
    Ok(FollowFigures {
        reach_rate: m.reach_rate,
        collision_rate_before_reach: m.collision_rate_before_reach,
    })
}

fn measure(
    args: &Args,
    set: &TestSet,
    avoid: &mut dyn Driver,
    follow: &mut dyn Driver,
    modules: Option<(Artifact, Artifact)>,
    light: Braitenberg,
) -> Result<Row> {
    let random = StartPoses::Random {
        region: [60.0, 60.0, 940.0, 940.0],
        away_from_lamp_mm: 0.0,
    };
    let mut row = Row::default();
    for (kind, worlds) in &set.avoid {
        let m = pooled(avoid, worlds, &random, args.trials, args.steps)?;
        row.avoid.push((
            kind.name().to_string(),
            AvoidFigures {
                collision_rate: m.collision_rate,
                mean_speed: m.mean_speed,
            },
        ));
    }
    row.follow = follow_figures(args, set, follow)?;
    let mut maes = Vec::new();
    let mut rand = Vec::new();
    for w in &set.survival {
        let l = Loaded::with(w.clone(), modules.clone(), light, args.survival_steps)?;
        for s in 1..=args.survival_seeds {
            maes.push(l.run_default(PolicyKind::Maes, s)?.summary.steps_survived);
            rand.push(l.run_default(PolicyKind::Random, s)?.summary.steps_survived);
        }
    }
    let share = |v: &[u32]| v.iter().filter(|&&s| s >= PAPER_STEPS).count() as f64 / v.len().max(1) as f64;
    row.survival = SurvivalFigures {
        reached_paper: share(&maes),
        median_steps: median(&mut maes),
        random_reached_paper: share(&rand),
        random_median_steps: median(&mut rand),
    };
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

/// Evolves seed `seed` into `dir` (or finds it there, finished); returns the
/// two champions.
fn evolve(args: &Args, seed: u64, dir: &Path) -> Result<(Artifact, Artifact)> {
    let summary = dir.join("summary.json");
    let artifacts = dir.join("artifacts");
    if summary.is_file() {
        eprintln!("seed {seed}: {} holds a finished run; measuring it", dir.display());
        return crate::survive::find_modules(&artifacts);
    }
    let mut exp = match &args.experiment {
        Some(p) => Experiment::load(p)?,
        None => Experiment::default_experiment(),
    };
    exp = exp.with_seed(seed);
    if args.preset == Preset::Quick {
        exp = exp.quick();
    }
    let suffix = if args.preset == Preset::Quick { "-quick" } else { "" };
    let run = format!("{}{suffix}-{seed}", exp.spec().name);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let threads = args.threads.unwrap_or_else(crate::run::cores).max(1);
    let started = std::time::Instant::now();
    let mut engine = Engine::new(exp, &run);
    let mut found: Vec<Artifact> = Vec::new();
    let mut log = String::new();
    let last = run_local(&mut engine, threads, |e, adv| {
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
        eprint!(
            "\rseed {seed}: {} stage {} generation {:>3}, best {:.3}{}   ",
            r.module,
            r.stage,
            cp.generation,
            r.best,
            r.validation.map(|v| format!(", validation {v:.3}")).unwrap_or_default()
        );
    })
    .map_err(anyhow::Error::msg)?;
    eprintln!();
    let Advance::Finished(_, _, s) = last else {
        bail!("seed {seed}: the run ended without a summary");
    };
    for a in &found {
        a.save(&artifacts)?;
    }
    std::fs::write(dir.join("progress.jsonl"), log)?;
    std::fs::write(&summary, serde_json::to_vec_pretty(&s)?)?;
    eprintln!(
        "seed {seed}: evolved in {:.0} s, {} evaluations",
        started.elapsed().as_secs_f64(),
        s.evaluations
    );
    crate::report::write_into(dir)?;
    crate::survive::find_modules(&artifacts)
}

pub fn run(args: Args) -> Result<()> {
    let seeds = parse_seeds(&args.seeds).map_err(anyhow::Error::msg)?;
    if args.arenas == 0 || args.trials == 0 || args.steps == 0 || args.survival_seeds == 0 {
        bail!("--arenas, --trials, --steps and --survival-seeds must be at least 1");
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let set = TestSet::new(args.arenas);
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    for &seed in &seeds {
        let dir = args.out.join(format!("seed-{seed}"));
        let (a, f) = evolve(&args, seed, &dir)?;
        let mut row = measure(
            &args,
            &set,
            &mut brain(&a)?,
            &mut brain(&f)?,
            Some((a.clone(), f.clone())),
            Braitenberg::FollowLight,
        )?;
        row.seed = Some(seed);
        let v = |x: &Artifact| x.validation.as_ref().map(|v| v.candidates[0].1);
        row.validation = (v(&a), v(&f));
        eprintln!(
            "seed {seed}: avoid {} follow {} survival {:.0} % >= {PAPER_STEPS}",
            if row.avoid_ok() { "ok" } else { "short" },
            if row.follow_ok() { "ok" } else { "short" },
            100.0 * row.survival.reached_paper
        );
        rows.push(row);
    }
    let mut base = measure(
        &args,
        &set,
        &mut Braitenberg::AvoidObstacle,
        &mut Braitenberg::FollowLight,
        None,
        Braitenberg::FollowLight,
    )?;
    base.seed = None;
    // A stronger hand-written light-follower, which searches straight ahead
    // instead of circling.
    let straight = measure(
        &args,
        &set,
        &mut Braitenberg::AvoidObstacle,
        &mut Braitenberg::FollowLightStraight,
        None,
        Braitenberg::FollowLightStraight,
    )?;
    let md = markdown(&args, &rows, &base, &straight, started.elapsed().as_secs_f64());
    std::fs::write(args.out.join("study.md"), &md)?;
    std::fs::write(args.out.join("study.csv"), csv(&rows, &base, &straight))?;
    print!("{md}");
    eprintln!(
        "wrote {} and {}",
        args.out.join("study.md").display(),
        args.out.join("study.csv").display()
    );
    Ok(())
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

fn markdown(args: &Args, rows: &[Row], base: &Row, straight: &Row, secs: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# cambrain study\n");
    let _ = writeln!(
        s,
        "Run seeds {}; test arenas (never drawn in training or validation): rooms, corridors and mazes from seeds 0..{} each, lamp arenas from seeds 0..{}; {} trials of {} steps in each from random start poses (Following Light at least {AWAY_FROM_LAMP_MM} mm from the lamp); survival: 3 arenas x {} seeds, cap {} steps. This invocation took {:.0} s (seeds already evolved in --out are measured, not evolved again).\n",
        args.seeds,
        args.arenas,
        3 * args.arenas,
        args.trials,
        args.steps,
        args.survival_seeds,
        args.survival_steps,
        secs
    );
    let _ = writeln!(s, "## Avoiding Obstacle (collisions per step @ mean speed)\n");
    let _ = writeln!(s, "| run seed | room | corridor | maze | validation | ok |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            r.seed.expect("a seed"),
            avoid_cells(r),
            r.validation.0.map(|v| format!("{v:.3}")).unwrap_or("-".into()),
            if r.avoid_ok() { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        s,
        "| Braitenberg | {} | | {} |",
        avoid_cells(base),
        if base.avoid_ok() { "yes" } else { "no" }
    );
    let ok = rows.iter().filter(|r| r.avoid_ok()).count();
    let _ = writeln!(
        s,
        "\n{ok} of {} seeds under 5 % collisions above half speed in every kind.\n",
        rows.len()
    );
    let _ = writeln!(s, "## Following Light\n");
    let _ = writeln!(
        s,
        "| run seed | reached the lamp | collisions on the way | validation | ok |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} % | {} % | {} | {} |",
            r.seed.expect("a seed"),
            pct(r.follow.reach_rate),
            pct(r.follow.collision_rate_before_reach),
            r.validation.1.map(|v| format!("{v:.3}")).unwrap_or("-".into()),
            if r.follow_ok() { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        s,
        "| Braitenberg | {} % | {} % | | {} |",
        pct(base.follow.reach_rate),
        pct(base.follow.collision_rate_before_reach),
        if base.follow_ok() { "yes" } else { "no" }
    );
    let _ = writeln!(
        s,
        "| Braitenberg, searching straight ahead | {} % | {} % | | {} |",
        pct(straight.follow.reach_rate),
        pct(straight.follow.collision_rate_before_reach),
        if straight.follow_ok() { "yes" } else { "no" }
    );
    let mut reach: Vec<f64> = rows.iter().map(|r| r.follow.reach_rate).collect();
    reach.sort_by(f64::total_cmp);
    let ok = rows.iter().filter(|r| r.follow_ok()).count();
    let _ = writeln!(
        s,
        "\n{ok} of {} seeds reach the lamp from at least 80 % of start poses with under 5 % collisions on the way; median reach {} % (Braitenberg {} %, searching straight ahead {} %).\n",
        rows.len(),
        pct(reach.get(reach.len() / 2).copied().unwrap_or(0.0)),
        pct(base.follow.reach_rate),
        pct(straight.follow.reach_rate)
    );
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
        let f = &r.survival;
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
    let n = rows.len().max(1) as f64;
    let all: f64 = rows.iter().map(|r| r.survival.reached_paper).sum::<f64>() / n;
    let random: f64 = rows.iter().map(|r| r.survival.random_reached_paper).sum::<f64>() / n;
    let _ = writeln!(
        s,
        "\nEvolved modules: {} % of all survival runs reach {PAPER_STEPS} steps (the random policy: {} %).",
        pct(all),
        pct(random)
    );
    s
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
    for (seed, r) in labelled(rows, [("braitenberg", base), ("braitenberg_straight", straight)]) {
        let av: Vec<String> = r
            .avoid
            .iter()
            .flat_map(|(_, f)| [f.collision_rate.to_string(), f.mean_speed.to_string()])
            .collect();
        let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        let _ = writeln!(
            s,
            "{seed},{},{},{},{},{},{},{},{},{},{},{}",
            av.join(","),
            r.avoid_ok(),
            r.follow.reach_rate,
            r.follow.collision_rate_before_reach,
            r.follow_ok(),
            r.survival.reached_paper,
            r.survival.median_steps,
            r.survival.random_reached_paper,
            r.survival.random_median_steps,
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
    fn seeds_parse_as_ranges_and_lists() {
        assert_eq!(parse_seeds("1-3"), Ok(vec![1, 2, 3]));
        assert_eq!(parse_seeds("4, 7,9"), Ok(vec![4, 7, 9]));
        assert!(parse_seeds("3-1").is_err());
        assert!(parse_seeds("a").unwrap_err().contains("1-10"));
    }

    #[test]
    fn medians() {
        assert_eq!(median(&mut [3, 1, 2]), 2.0);
        assert_eq!(median(&mut [4, 1, 2, 3]), 2.5);
    }
}
