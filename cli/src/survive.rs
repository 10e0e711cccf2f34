//! `cambrain survive` (one run of the paper's survival experiment, with its
//! trace, figures and replay page) and `cambrain survival-study` (many seeds,
//! the baselines and the parameter sweep, as a table).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use cambrain_action::{Network, NetworkSpec, PAPER_NETWORK};
use cambrain_eval::artifact::Artifact;
use cambrain_eval::{BrainDriver, Braitenberg};
use cambrain_khepera::{worldfile, World};
use cambrain_survival::{Modules, Policy, Summary, SurvivalConfig};
use clap::{Args as ClapArgs, ValueEnum};
use serde_json::json;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PolicyKind {
    /// Maes's activation network (the paper).
    Maes,
    /// Uniform random choice among the executable behaviours.
    Random,
    /// The first executable of Recharging, Avoiding, Following, Going straight.
    Priority,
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
    #[arg(long, value_enum, default_value_t = PolicyKind::Maes)]
    policy: PolicyKind,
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

/// Everything a run needs, loaded once.
pub struct Loaded {
    world: World,
    spec: NetworkSpec,
    avoid: Option<Artifact>,
    follow: Option<Artifact>,
    /// The hand-written light-follower when there are no artifacts.
    light: Braitenberg,
    cfg: SurvivalConfig,
}

/// The shipped survival arena's file, found beside the binary's repository or
/// built in.
fn default_world() -> World {
    cambrain_eval::arenas::survival_arena()
}

/// One avoid_obstacle and one follow_light artifact from `dir`.
pub fn find_modules(dir: &Path) -> Result<(Artifact, Artifact)> {
    let mut found: [Vec<(PathBuf, Artifact)>; 2] = [vec![], vec![]];
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading the modules folder {}", dir.display()))?;
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        if p.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let a = Artifact::load(&p)?;
        match a.module.as_str() {
            "avoid_obstacle" => found[0].push((p, a)),
            "follow_light" => found[1].push((p, a)),
            _ => {}
        }
    }
    let mut pick = |i: usize, name: &str| -> Result<Artifact> {
        match found[i].len() {
            0 => bail!(
                "{}: no {name} artifact (a run's artifacts/ folder has one; or use --controllers braitenberg)",
                dir.display()
            ),
            1 => Ok(found[i].pop().expect("one").1),
            _ => bail!(
                "{}: {} {name} artifacts ({}); keep one in the folder",
                dir.display(),
                found[i].len(),
                found[i]
                    .iter()
                    .map(|(p, _)| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    };
    Ok((pick(0, "avoid_obstacle")?, pick(1, "follow_light")?))
}

impl Setup {
    /// The defaults, with the modules of the run in `out`.
    pub fn for_run(out: &Path) -> Self {
        Setup {
            modules: Some(out.join("artifacts")),
            world: None,
            network: None,
            controllers: Controllers::Evolved,
            steps: 20_000,
            start: None,
            no_noise: false,
        }
    }

    pub fn load(&self) -> Result<Loaded> {
        let world = match &self.world {
            Some(p) => worldfile::load(p)?,
            None => default_world(),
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
        Network::new(spec.clone()).with_context(|| format!("in {where_}"))?;
        let (avoid, follow) = match (self.controllers, &self.modules) {
            (Controllers::Braitenberg | Controllers::BraitenbergStraight, _) => (None, None),
            (Controllers::Evolved, Some(dir)) => {
                let (a, f) = find_modules(dir)?;
                (Some(a), Some(f))
            }
            (Controllers::Evolved, None) => {
                bail!("give --modules DIR (a run's artifacts/ folder), or --controllers braitenberg")
            }
        };
        let cfg = SurvivalConfig {
            max_steps: self.steps,
            noise: !self.no_noise,
            start: self.start,
            ..SurvivalConfig::default()
        };
        let light = match self.controllers {
            Controllers::BraitenbergStraight => Braitenberg::FollowLightStraight,
            _ => Braitenberg::FollowLight,
        };
        Ok(Loaded {
            world,
            spec,
            avoid,
            follow,
            light,
            cfg,
        })
    }
}

impl Loaded {
    /// The paper's network in `world` with these modules (`None`: the
    /// Braitenberg baselines, `light` following the light), capped at `steps`.
    pub fn with(world: World, modules: Option<(Artifact, Artifact)>, light: Braitenberg, steps: u32) -> Result<Self> {
        let spec = NetworkSpec::from_toml(PAPER_NETWORK).context("in the built-in network")?;
        let (avoid, follow) = match modules {
            Some((a, f)) => (Some(a), Some(f)),
            None => (None, None),
        };
        Ok(Self {
            world,
            spec,
            avoid,
            follow,
            light,
            cfg: SurvivalConfig {
                max_steps: steps,
                ..SurvivalConfig::default()
            },
        })
    }

    /// One run with the loaded network.
    pub fn run_default(&self, kind: PolicyKind, seed: u64) -> Result<cambrain_survival::Trace> {
        self.run(kind, &self.spec, seed)
    }

    fn modules(&self) -> Result<Modules> {
        let brain = |a: &Artifact| -> Result<BrainDriver> {
            let chromo = a.chromosome().map_err(anyhow::Error::msg)?;
            Ok(BrainDriver::new(&a.brain, &chromo, a.inputs, true)?)
        };
        Ok(match (&self.avoid, &self.follow) {
            (Some(a), Some(f)) => Modules {
                avoid: Box::new(brain(a)?),
                follow: Box::new(brain(f)?),
            },
            _ => Modules {
                avoid: Box::new(Braitenberg::AvoidObstacle),
                follow: Box::new(self.light),
            },
        })
    }

    fn policy(&self, kind: PolicyKind, spec: &NetworkSpec) -> Result<Policy> {
        Ok(match kind {
            PolicyKind::Maes => Policy::Maes(Box::new(Network::new(spec.clone())?)),
            PolicyKind::Random => Policy::Random,
            PolicyKind::Priority => Policy::Priority,
        })
    }

    /// One run.
    pub fn run(&self, kind: PolicyKind, spec: &NetworkSpec, seed: u64) -> Result<cambrain_survival::Trace> {
        let mut m = self.modules()?;
        Ok(cambrain_survival::run(
            &self.world,
            &mut m,
            self.policy(kind, spec)?,
            &self.cfg,
            seed,
        )?)
    }
}

/// Runs one survival experiment and writes its files into `out`.
pub fn survive_into(setup: &Setup, policy: PolicyKind, seed: u64, out: &Path) -> Result<Summary> {
    let l = setup.load()?;
    let trace = l.run(policy, &l.spec, seed)?;
    cambrain_survival::write_outputs(&trace, &l.world, out)
        .with_context(|| format!("writing into {}", out.display()))?;
    Ok(trace.summary)
}

pub fn run(a: Args) -> Result<()> {
    let s = survive_into(&a.setup, a.policy, a.seed, &a.out)?;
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

fn quantiles(v: &mut [u32]) -> (u32, u32, u32, u32, u32) {
    v.sort_unstable();
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (q(0.0), q(0.25), q(0.5), q(0.75), q(1.0))
}

/// Runs every seed of one setting on all cores; summaries in seed order.
fn many(l: &Loaded, kind: PolicyKind, spec: &NetworkSpec, seeds: u64) -> Result<Vec<Summary>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let results: Vec<Result<Vec<(u64, Summary)>>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                sc.spawn(move || {
                    (1..=seeds)
                        .filter(|s| s % threads == t)
                        .map(|s| Ok((s, l.run(kind, spec, s)?.summary)))
                        .collect::<Result<Vec<_>>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a survival thread panicked"))
            .collect()
    });
    let mut all = Vec::new();
    for r in results {
        all.extend(r?);
    }
    all.sort_by_key(|(s, _)| *s);
    Ok(all.into_iter().map(|(_, s)| s).collect())
}

fn row(label: &str, runs: &[Summary], target: u32) -> String {
    let mut steps: Vec<u32> = runs.iter().map(|s| s.steps_survived).collect();
    let (min, q1, med, q3, max) = quantiles(&mut steps);
    let ok = runs.iter().filter(|s| s.steps_survived >= target).count();
    let rech = runs.iter().map(|s| s.recharges as f64).sum::<f64>() / runs.len() as f64;
    let capped = runs.iter().filter(|s| s.capped).count();
    format!(
        "| {label} | {min} | {q1} | {med} | {q3} | {max} | {ok}/{n} | {capped}/{n} | {rech:.1} |",
        n = runs.len()
    )
}

pub fn study(a: StudyArgs) -> Result<()> {
    if a.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let l = a.setup.load()?;
    let mut log = Vec::new();
    println!("| policy | min | q1 | median | q3 | max | >= 4690 | at cap | mean recharges |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for kind in [PolicyKind::Maes, PolicyKind::Random, PolicyKind::Priority] {
        let runs = many(&l, kind, &l.spec, a.seeds)?;
        println!("{}", row(&format!("{kind:?}").to_lowercase(), &runs, 4690));
        log.extend(
            runs.into_iter()
                .map(|s| json!({"setting": format!("{kind:?}").to_lowercase(), "summary": s})),
        );
    }
    if a.sweep {
        println!();
        println!("| parameter (Maes) | min | q1 | median | q3 | max | >= 4690 | at cap | mean recharges |");
        println!("|---|---|---|---|---|---|---|---|---|");
        let base = l.spec.params.clone();
        let sweeps: [(&str, [f64; 4]); 5] = [
            ("pi", [5.0, 10.0, 40.0, 80.0]),
            ("theta", [10.0, 25.0, 70.0, 120.0]),
            ("phi", [5.0, 10.0, 40.0, 80.0]),
            ("gamma", [10.0, 35.0, 140.0, 280.0]),
            ("delta", [0.0, 25.0, 100.0, 200.0]),
        ];
        for (name, values) in sweeps {
            for v in values {
                let mut spec = l.spec.clone();
                let p = &mut spec.params;
                *p = base.clone();
                match name {
                    "pi" => p.pi = v,
                    "theta" => p.theta = v,
                    "phi" => p.phi = v,
                    "gamma" => p.gamma = v,
                    _ => p.delta = v,
                }
                let runs = many(&l, PolicyKind::Maes, &spec, a.seeds)?;
                let label = format!("{name} = {v}");
                println!("{}", row(&label, &runs, 4690));
                log.extend(runs.into_iter().map(|s| json!({"setting": label, "summary": s})));
            }
        }
    }
    if let Some(p) = &a.jsonl {
        let text: String = log.iter().map(|v| v.to_string() + "\n").collect();
        std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
