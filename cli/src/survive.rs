//! `cambrain survive` (one run of the paper's survival experiment, with its
//! trace, figures and replay page) and `cambrain survival-study` (many seeds,
//! the baselines and the parameter sweep, as a table).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use cambrain_action::{NetworkSpec, PAPER_NETWORK};
use cambrain_eval::artifact::find_modules;
use cambrain_eval::Braitenberg;
use cambrain_khepera::worldfile;
use cambrain_survival::setup::{self as survival, study_header, Controller, PolicyKind};
use cambrain_survival::{Summary, SurvivalConfig};
use clap::{Args as ClapArgs, ValueEnum};
use serde_json::json;

/// How a behaviour is chosen (the flag's values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PolicyArg {
    /// Maes's activation network (the paper).
    Maes,
    /// Uniform random choice among the executable behaviours.
    Random,
    /// The first executable of Recharging, Avoiding, Following, Going straight.
    Priority,
}

impl From<PolicyArg> for PolicyKind {
    fn from(p: PolicyArg) -> Self {
        match p {
            PolicyArg::Maes => PolicyKind::Maes,
            PolicyArg::Random => PolicyKind::Random,
            PolicyArg::Priority => PolicyKind::Priority,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Controllers {
    /// The evolved modules in --modules.
    Evolved,
    /// The hand-written Braitenberg baselines instead.
    Braitenberg,
    /// The same, with the light-follower that searches straight ahead when
    /// it sees no lamp (the plain one circles).
    BraitenbergStraight,
}

/// The flag's values for Avoiding Obstacle alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AvoidArg {
    /// The evolved module in --modules.
    Evolved,
    /// The hand-written Braitenberg obstacle avoider.
    Braitenberg,
}

/// Where the modules, world and network come from (shared by both commands).
#[derive(ClapArgs, Debug, Clone)]
pub struct Setup {
    /// A run's artifacts/ folder holding one avoid_obstacle and one
    /// follow_light artifact.
    #[arg(long, value_name = "DIR")]
    modules: Option<PathBuf>,
    /// The arena: a KSim .world file with a lit lamp [default: the shipped
    /// survival arena, worlds/survival.world].
    #[arg(long)]
    world: Option<PathBuf>,
    /// The action-selection network file (TOML) [default: the paper's].
    #[arg(long)]
    network: Option<PathBuf>,
    /// Use the hand-written modules instead of evolved ones.
    #[arg(long, value_enum, default_value_t = Controllers::Evolved)]
    controllers: Controllers,
    /// Avoiding Obstacle alone: evolved or hand-written, whatever
    /// --controllers says (to tell which module limits survival).
    #[arg(long, value_enum, value_name = "CONTROLLER")]
    avoid: Option<AvoidArg>,
    /// Following Light alone, the same way.
    #[arg(long, value_enum, value_name = "CONTROLLER")]
    follow: Option<Controllers>,
    /// Step cap.
    #[arg(long, default_value_t = 20_000)]
    steps: u32,
    /// Start pose X,Y,DEG in mm and degrees [default: the corner farthest
    /// from the lamp, facing the centre].
    #[arg(long, value_parser = start_pose)]
    start: Option<[f64; 3]>,
    /// Switch sensor and motor noise off.
    #[arg(long)]
    no_noise: bool,
    /// What "Obstacles are close" and "Nothing around the robot" read.
    #[arg(long, value_enum, default_value_t = Obstacles::Ir)]
    obstacles: Obstacles,
}

/// The flag's values: how the two obstacle states are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Obstacles {
    /// The paper's text: the IR maximum alone (above 700: close; below: nothing around).
    Ir,
    /// The same, and a move that KSim's collision rule blocked counts as an
    /// obstacle close at the next step.
    IrOrBlocked,
}

fn start_pose(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = crate::comma_list(s, 3, "X,Y,DEG")?;
    Ok([v[0], v[1], v[2]])
}

#[derive(ClapArgs, Debug)]
pub struct Args {
    #[command(flatten)]
    setup: Setup,
    /// Seed of noise and brains.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// How a behaviour is chosen.
    #[arg(long, value_enum, default_value_t = PolicyArg::Maes)]
    policy: PolicyArg,
    /// Output folder for trace.csv, summary.json, figures and replay.html.
    #[arg(long, default_value = "out/survival")]
    out: PathBuf,
    /// Print the summary as JSON only.
    #[arg(long)]
    json: bool,
}

#[derive(ClapArgs, Debug)]
pub struct StudyArgs {
    #[command(flatten)]
    setup: Setup,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
    /// Also sweep pi, theta, phi, gamma and delta one at a time.
    #[arg(long)]
    sweep: bool,
    /// Write every run's summary as JSON lines here.
    #[arg(long)]
    jsonl: Option<PathBuf>,
}

impl Setup {
    /// The defaults, with the modules of the run in `out`.
    pub fn for_run(out: &Path) -> Self {
        Setup {
            modules: Some(out.join("artifacts")),
            world: None,
            network: None,
            controllers: Controllers::Evolved,
            avoid: None,
            follow: None,
            steps: 20_000,
            start: None,
            no_noise: false,
            obstacles: Obstacles::Ir,
        }
    }

    /// Reads the files the flags name into a checked setup.
    pub fn load(&self) -> Result<survival::Setup> {
        let world = match &self.world {
            Some(p) => worldfile::load(p)?,
            None => cambrain_eval::arenas::survival_arena(),
        };
        let text = match &self.network {
            Some(p) => std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            None => PAPER_NETWORK.to_string(),
        };
        let where_ = self
            .network
            .as_ref()
            .map_or("the built-in network".to_string(), |p| p.display().to_string());
        let spec = NetworkSpec::from_toml(&text).with_context(|| format!("in {where_}"))?;
        // --avoid and --follow each override what --controllers says for
        // their module.
        let avoid_evolved = self
            .avoid
            .map_or(self.controllers == Controllers::Evolved, |a| a == AvoidArg::Evolved);
        let follow = self.follow.unwrap_or(self.controllers);
        let (a, f) = if avoid_evolved || follow == Controllers::Evolved {
            let Some(dir) = &self.modules else {
                bail!("an evolved module needs --modules DIR (a run's artifacts/ folder); or use --controllers braitenberg");
            };
            let (a, f) =
                find_modules(dir).context("give a run's artifacts/ folder, or use --controllers braitenberg")?;
            (Some(a), Some(f))
        } else {
            (None, None)
        };
        let modules = (
            match a {
                Some(a) if avoid_evolved => Controller::Evolved(Box::new(a)),
                _ => Controller::Hand(Braitenberg::AvoidObstacle),
            },
            match f {
                Some(f) if follow == Controllers::Evolved => Controller::Evolved(Box::new(f)),
                _ if follow == Controllers::BraitenbergStraight => Controller::Hand(Braitenberg::FollowLightStraight),
                _ => Controller::Hand(Braitenberg::FollowLight),
            },
        );
        let cfg = SurvivalConfig {
            max_steps: self.steps,
            noise: !self.no_noise,
            start: self.start,
            blocked_is_close: self.obstacles == Obstacles::IrOrBlocked,
            ..SurvivalConfig::default()
        };
        survival::Setup::new(world, spec, modules, cfg).with_context(|| format!("in {where_}"))
    }
}

pub fn run(a: Args) -> Result<()> {
    let s = a.setup.load()?.run_into(a.policy.into(), a.seed, &a.out)?;
    if a.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        print_summary(&s, &a.out);
    }
    Ok(())
}

pub fn print_summary(s: &Summary, out: &Path) {
    print_summary_to(&mut std::io::stdout(), s, out);
}

pub fn print_summary_to(w: &mut dyn std::io::Write, s: &Summary, out: &Path) {
    let _ = writeln!(
        w,
        "survived {} steps{} with {} recharges ({} visits to the area); the paper: {} steps, {} recharges",
        s.steps_survived,
        if s.capped { " (the cap)" } else { "" },
        s.recharges,
        s.recharge_visits,
        s.paper.steps_survived,
        s.paper.recharges
    );
    let sel: Vec<String> = s.selections.iter().map(|(k, v)| format!("{k} {v}")).collect();
    let _ = writeln!(
        w,
        "selections: {}; idle {}; collisions {}",
        sel.join(", "),
        s.idle_steps,
        s.collisions
    );
    let _ = writeln!(
        w,
        "wrote {}/trace.csv, summary.json, trajectory/actions/activation/zoom .png and .svg, replay.html",
        out.display()
    );
}

pub fn study(a: StudyArgs) -> Result<()> {
    if a.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let mut log = Vec::new();
    println!("{}", study_header("policy"));
    let mut in_sweep = false;
    a.setup.load()?.study(a.seeds, a.sweep, |row| {
        if row.sweep && !in_sweep {
            in_sweep = true;
            println!("\n{}", study_header("parameter (Maes)"));
        }
        println!("{}", row.markdown());
        log.extend(row.runs.iter().map(|s| json!({"setting": row.label, "summary": s})));
    })?;
    if let Some(p) = &a.jsonl {
        let text: String = log.iter().map(|v| v.to_string() + "\n").collect();
        std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
