//! The experiment file (TOML): the brain, the GA, and each module's schedule
//! of stages from easy to hard (spec 5.10).
//!
//! A stage names a world file. It is looked up beside the experiment file
//! first, then among the arenas built into cambrain (`worlds/` in the
//! repository), so the embedded default experiment needs no files at all.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use cambrain_brain::BrainConfig;
use cambrain_eval::generate::{self, ArenaKind};
use cambrain_eval::{arenas, Fitness, ModuleInputs, StartPoses, Task};
use cambrain_khepera::{worldfile, World};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::ga::{self, GaOverrides, GaParams};

/// The paper's experiment, as shipped (`experiments/paper.toml`).
pub const DEFAULT_EXPERIMENT: &str = include_str!("../../experiments/paper.toml");

/// An experiment that cannot be used.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Not valid TOML for an experiment.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A value out of range.
    #[error("{file}: {field}: {why}")]
    Invalid {
        /// The file.
        file: String,
        /// Where in the file, e.g. `module[0].stage[2].steps`.
        field: String,
        /// What is wrong and what would be right.
        why: String,
    },
}

/// A family of generated arenas (`generate = { kinds = [...], count = N,
/// every = G }` in a stage).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Family {
    /// The kinds of arena; arena `i` is of kind `kinds[i % kinds.len()]`.
    pub kinds: Vec<ArenaKind>,
    /// Arenas per generation (trial `t` runs in arena `t % count`).
    pub count: u32,
    /// Generations between redraws of the arenas (start poses are new every
    /// generation). Default 1.
    #[serde(default = "one")]
    pub every: u32,
}

fn one() -> u32 {
    1
}

/// A stage as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSpec {
    /// A name for people.
    pub name: String,
    /// The world file (or built-in arena). Give one of `world`, `worlds` or
    /// `generate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<String>,
    /// Several world files: trial `t` runs in `worlds[t % n]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub worlds: Vec<String>,
    /// Generated arenas, drawn anew from the run seed every `every`
    /// generations; validation uses a fixed family of the same kinds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generate: Option<Family>,
    /// Start poses.
    pub start: StartPoses,
    /// Robot steps per trial.
    pub steps: u32,
    /// Trials per evaluation.
    pub trials: u32,
    /// The stage ends when the best fitness reaches this...
    pub target: f64,
    /// ...or after this many generations.
    pub max_generations: u32,
    /// The target counts only from this many generations on (default 0:
    /// from the first). A stage that reaches its target sooner goes on
    /// breeding, without validation rounds, until its generation
    /// `min_generations - 1` closes; a last stage then still ends on its
    /// first validated crossing, or at `max_generations`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub min_generations: u32,
    /// Sensor and motor noise. Default true.
    #[serde(default = "yes")]
    pub noise: bool,
    /// Trials of the re-evaluation that a generation's best candidates
    /// (`ga.validate_top` of them) go through before the target counts, and
    /// that chooses the module's champion in its last stage; 0 turns it off
    /// (the target then counts on the training score, and the champion is
    /// the best of the last generation). Default: twice `trials`, at least 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_trials: Option<u32>,
    /// For a generated family: the number of fixed validation arenas its
    /// validation rounds use, of the family's kinds (default: the family's
    /// `count`; the first `count` are the same either way). A run's own 8
    /// arenas rank finished modules badly; 24 rank them as other arenas do
    /// (EXPERIMENTS.md section 5, "The best of several runs").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_arenas: Option<u32>,
    /// The fitness validation rounds score by, and so the one that chooses
    /// the module's champion in its last stage and that the target is
    /// judged on there (default: the stage's own). Training is scored as
    /// before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_fitness: Option<Fitness>,
    /// This stage's fitness, over the module's: an early stage can teach a
    /// part of the behaviour (Following Light's "wander without hitting
    /// anything" before it sees a lamp) with the score made for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fitness: Option<Fitness>,
}

impl StageSpec {
    /// The validation trials in force.
    pub fn validation_trials(&self) -> u32 {
        self.validation_trials.unwrap_or((2 * self.trials).max(20))
    }
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

fn yes() -> bool {
    true
}

/// A module as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModuleSpec {
    /// Its name (a key segment: letters, digits, `-`, `_`).
    pub name: String,
    /// Which sensors feed it.
    pub inputs: ModuleInputs,
    /// Its own CA and I/O settings, key by key over the experiment's
    /// `[brain]` (a `[module.brain]` table; nested tables such as
    /// `[module.brain.io]` merge too). Absent: the experiment's `[brain]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub brain: Option<toml::Table>,
    /// Its fitness function.
    pub fitness: Fitness,
    /// The module just before this one, whose final population this one
    /// starts from (the best fifth and mutated copies, as between stages) instead of random
    /// genomes: incremental evolution across modules, so Following Light can
    /// begin from robots that already wander without hitting anything. The
    /// two must have the same brain space and inputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_from: Option<String>,
    /// Its own breeding settings over the experiment's `[ga]`, key by key
    /// (a `[module.ga]` table: population, islands, tournament, elitism,
    /// crossover, mutation, seed_density, carry, migration_interval,
    /// migrants, validate_top, selection). A module that starts from the
    /// one before keeps that one's population and islands.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ga: Option<GaOverrides>,
    /// Its stages, easiest first.
    #[serde(rename = "stage")]
    pub stages: Vec<StageSpec>,
}

/// An experiment as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSpec {
    /// Its name.
    pub name: String,
    /// The run seed.
    pub seed: u64,
    /// CA and I/O settings.
    #[serde(default)]
    pub brain: BrainConfig,
    /// GA settings.
    #[serde(default)]
    pub ga: GaParams,
    /// The modules, evolved one after the other.
    #[serde(rename = "module")]
    pub modules: Vec<ModuleSpec>,
}

/// Where a stage's arenas come from.
#[derive(Clone, Debug)]
pub enum Arenas {
    /// The same world files every generation.
    Files,
    /// Generated arenas.
    Generated(Family),
}

/// A stage ready to run.
#[derive(Clone, Debug)]
pub struct Stage {
    /// Its name.
    pub name: String,
    /// The evaluation task (its worlds: the files, or for a generated
    /// family the validation arenas; the engine sets a generation's own).
    pub task: Task,
    /// Where its arenas come from.
    pub arenas: Arenas,
    /// Re-evaluation trials (0: none).
    pub validation_trials: u32,
    /// The number of a generated family's validation arenas, if not its
    /// `count`.
    pub validation_arenas: Option<u32>,
    /// The fitness of its validation rounds.
    pub validation_fitness: Fitness,
    /// Target fitness.
    pub target: f64,
    /// Generation cap.
    pub max_generations: u32,
    /// Generations before the target counts.
    pub min_generations: u32,
}

/// A module ready to run.
#[derive(Clone, Debug)]
pub struct Module {
    /// Its name.
    pub name: String,
    /// Its CA and I/O settings: the experiment's `[brain]` with the
    /// module's overrides.
    pub brain: BrainConfig,
    /// Its GA settings: the experiment's `[ga]` with the module's overrides.
    pub ga: GaParams,
    /// Its stages.
    pub stages: Vec<Stage>,
}

/// An experiment ready to run: its spec, the one thing that defines it,
/// and the modules built from it (worlds loaded, brains merged, tasks
/// checked). The modules are never edited on their own: a changed
/// experiment is a new spec, built again ([`Experiment::with_spec`]), so
/// the two cannot disagree.
#[derive(Clone, Debug)]
pub struct Experiment {
    spec: ExperimentSpec,
    modules: Vec<Module>,
    /// The file it came from (for errors), and the folder its world files
    /// are looked up in.
    file: String,
    dir: Option<PathBuf>,
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && s.len() <= 64 && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

impl Experiment {
    /// Reads an experiment file.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file, path.parent())
    }

    /// The paper's experiment as shipped.
    pub fn default_experiment() -> Self {
        Self::parse(DEFAULT_EXPERIMENT, "experiments/paper.toml (built in)", None)
            .expect("the shipped experiment is valid")
    }

    /// Parses experiment text; `file` names it in errors, `dir` is where its
    /// world files may be.
    pub fn parse(text: &str, file: &str, dir: Option<&Path>) -> Result<Self, ExperimentError> {
        let spec: ExperimentSpec = toml::from_str(text).map_err(|e| ExperimentError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        Self::from_spec(spec, file, dir)
    }

    /// The most CA cell updates one genome's evaluation takes in any round
    /// of any stage, training or validation (cells x K x steps x trials, as
    /// a worker's budget counts them): what a worker must accept to serve
    /// this experiment.
    pub fn largest_genome_work(&self) -> u64 {
        self.modules
            .iter()
            .flat_map(|m| {
                let per_step = m
                    .brain
                    .space()
                    .map_or(u64::MAX, |d| d.cells() as u64)
                    .saturating_mul(m.brain.io.ca_steps_per_robot_step as u64);
                m.stages.iter().map(move |s| {
                    per_step
                        .saturating_mul(s.task.steps as u64)
                        .saturating_mul(s.task.trials.max(s.validation_trials) as u64)
                })
            })
            .max()
            .unwrap_or(0)
    }

    /// What the file says (with any preset or seed applied).
    pub fn spec(&self) -> &ExperimentSpec {
        &self.spec
    }

    /// The modules, built from the spec.
    pub fn modules(&self) -> &[Module] {
        &self.modules
    }

    /// The same experiment with its spec changed by `edit`, checked and
    /// built again (world files are looked up where the original's were).
    pub fn with_spec(&self, edit: impl FnOnce(&mut ExperimentSpec)) -> Result<Self, ExperimentError> {
        let mut spec = self.spec.clone();
        edit(&mut spec);
        Self::from_spec(spec, &self.file, self.dir.as_deref())
    }

    /// The same experiment under run seed `seed`.
    pub fn with_seed(&self, seed: u64) -> Self {
        self.with_spec(|s| s.seed = seed)
            .expect("the seed does not make a valid experiment invalid")
    }

    /// The benches' experiment: the shipped one cut to its first module's
    /// first stage, `population` genomes for `generations` generations of
    /// `trials` trials of `steps` steps. Its target is out of reach, so
    /// every generation runs (`cambrain bench`, the `advance` example).
    pub fn bench(population: usize, generations: u32, steps: u32, trials: u32) -> Self {
        Self::default_experiment()
            .with_spec(|e| {
                e.name = "bench".into();
                e.ga.population = population;
                e.modules.truncate(1);
                if let Some(o) = e.modules[0].ga.as_mut() {
                    o.population = None;
                }
                e.modules[0].stages.truncate(1);
                let s = &mut e.modules[0].stages[0];
                (s.max_generations, s.target, s.steps, s.trials) = (generations, 2.0, steps, trials);
            })
            .expect("the bench experiment is valid")
    }

    /// The `quick` preset: a population of 12, at most 2 generations a
    /// stage, at most 120 steps, 1 trial and 2 validation trials: the whole
    /// pipeline in seconds, to try things (not a result).
    pub fn quick(&self) -> Self {
        self.with_spec(|e| {
            e.ga.population = 12;
            e.ga.elitism = e.ga.elitism.min(2);
            for o in e.modules.iter_mut().filter_map(|m| m.ga.as_mut()) {
                o.population = None;
                o.elitism = o.elitism.map(|x| x.min(2));
            }
            for ss in e.modules.iter_mut().flat_map(|m| m.stages.iter_mut()) {
                ss.max_generations = ss.max_generations.min(2);
                ss.min_generations = ss.min_generations.min(ss.max_generations);
                ss.steps = ss.steps.min(120);
                ss.trials = 1;
                ss.validation_trials = Some(2);
            }
        })
        .expect("the quick preset keeps a valid experiment valid")
    }

    /// Checks `spec` and builds its modules; `file` names it in errors,
    /// `dir` is where its world files may be.
    pub fn from_spec(spec: ExperimentSpec, file: &str, dir: Option<&Path>) -> Result<Self, ExperimentError> {
        let bad = |field: String, why: String| ExperimentError::Invalid {
            file: file.to_string(),
            field,
            why,
        };
        validate(&spec).map_err(|(f, w)| bad(f, w))?;
        let mut modules: Vec<Module> = Vec::new();
        for (m, ms) in spec.modules.iter().enumerate() {
            let brain = module_brain(&spec.brain, ms.brain.as_ref())
                .and_then(|b| {
                    // The module's inputs must fit its space.
                    cambrain_brain::io::layout(&b, ms.inputs.count()).map_err(|e| e.to_string())?;
                    Ok(b)
                })
                .map_err(|why| bad(format!("module[{m}].brain"), why))?;
            let mut stages = Vec::new();
            for (s, ss) in ms.stages.iter().enumerate() {
                let at = |x: &str| format!("module[{m}].stage[{s}]{x}");
                let (worlds, arenas) = match (&ss.world, ss.worlds.is_empty(), &ss.generate) {
                    (Some(w), true, None) => (vec![w.clone()], Arenas::Files),
                    (None, false, None) => (ss.worlds.clone(), Arenas::Files),
                    (None, true, Some(f)) => (Vec::new(), Arenas::Generated(f.clone())),
                    _ => {
                        return Err(bad(
                            at(""),
                            "give exactly one of world = \"FILE\", worlds = [\"FILE\", ...] or generate = { kinds = [...], count = N }".into(),
                        ))
                    }
                };
                let mut loaded = Vec::new();
                for (k, w) in worlds.iter().enumerate() {
                    let field = if ss.world.is_some() {
                        at(".world")
                    } else {
                        at(&format!(".worlds[{k}]"))
                    };
                    loaded.push(Arc::new(find_world(w, dir).map_err(|why| bad(field, why))?));
                }
                if let Some(n) = ss.validation_arenas {
                    if ss.generate.is_none() {
                        return Err(bad(
                            at(".validation_arenas"),
                            "only a generated family (generate = { ... }) has validation arenas to count".into(),
                        ));
                    }
                    if n == 0 {
                        return Err(bad(at(".validation_arenas"), "must be at least 1".into()));
                    }
                }
                if let Arenas::Generated(f) = &arenas {
                    loaded = validation_arenas(spec.seed, m, s, &validation_family(f, ss.validation_arenas));
                }
                let task = Task {
                    worlds: loaded,
                    starts: ss.start.clone(),
                    inputs: ms.inputs,
                    fitness: ss.fitness.unwrap_or(ms.fitness),
                    steps: ss.steps,
                    trials: ss.trials,
                    noise: ss.noise,
                };
                task.validate()
                    .map_err(|e| bad(format!("module[{m}].stage[{s}]"), e.to_string()))?;
                stages.push(Stage {
                    name: ss.name.clone(),
                    task,
                    arenas,
                    validation_trials: ss.validation_trials(),
                    validation_arenas: ss.validation_arenas,
                    validation_fitness: ss.validation_fitness.or(ss.fitness).unwrap_or(ms.fitness),
                    target: ss.target,
                    max_generations: ss.max_generations,
                    min_generations: ss.min_generations,
                });
            }
            if let Some(from) = &ms.start_from {
                let field = format!("module[{m}].start_from");
                // The engine carries the population that has just finished,
                // so only the module just before this one can be named.
                let Some(k) = spec.modules[..m].iter().position(|e| &e.name == from) else {
                    return Err(bad(field, format!("{from:?} is not an earlier module")));
                };
                if k + 1 != m {
                    return Err(bad(
                        field,
                        format!(
                            "{from:?} is not the module just before this one ({:?}): a module can start only from the population that has just finished",
                            spec.modules[m - 1].name
                        ),
                    ));
                }
                let (a, b) = (modules[k].brain.space(), brain.space());
                if a != b || spec.modules[k].inputs != ms.inputs {
                    return Err(bad(
                        field,
                        format!(
                            "{from:?} has another brain space or other inputs, so its genomes do not fit this module"
                        ),
                    ));
                }
                let (a, b) = (&modules[k].ga, module_ga(&spec, m));
                if (a.population, a.islands) != (b.population, b.islands) {
                    return Err(bad(
                        field,
                        format!(
                            "{from:?} has a population of {} in {} island(s), this module {} in {}: a module that starts from another takes over its population as it is, so give both the same sizes",
                            a.population, a.islands, b.population, b.islands
                        ),
                    ));
                }
            }
            modules.push(Module {
                name: ms.name.clone(),
                brain,
                ga: module_ga(&spec, m),
                stages,
            });
        }
        Ok(Self {
            spec,
            modules,
            file: file.to_string(),
            dir: dir.map(Path::to_path_buf),
        })
    }
}

/// The key of `(module, stage)` in random streams and on the wire.
pub fn stage_key(module: usize, stage: usize) -> u32 {
    cambrain_protocol::Round::of(module, stage, 0).stage
}

/// The arenas of a generated family for `epoch` (training), or the fixed
/// validation arenas with `epoch = None`. Their seeds all have
/// [`generate::TRAINING_SEED_BIT`] set, so no test arena is among them.
pub fn family_arenas(seed: u64, module: usize, stage: usize, family: &Family, epoch: Option<u32>) -> Vec<Arc<World>> {
    (0..family.count)
        .map(|i| {
            let kind = family.kinds[i as usize % family.kinds.len()];
            let s = ga::arena_seed(seed, stage_key(module, stage), epoch.unwrap_or(u32::MAX), i);
            Arc::new(generate::generate(kind, s | generate::TRAINING_SEED_BIT))
        })
        .collect()
}

fn validation_arenas(seed: u64, module: usize, stage: usize, family: &Family) -> Vec<Arc<World>> {
    family_arenas(seed, module, stage, family, None)
}

/// `family` with `count` arenas if given: what a stage with
/// `validation_arenas = count` validates on (arena `i` is the same arena
/// whatever the count).
pub fn validation_family(family: &Family, count: Option<u32>) -> Family {
    Family {
        count: count.unwrap_or(family.count),
        ..family.clone()
    }
}

/// The experiment's brain with a module's overrides merged in, key by key.
fn module_brain(base: &BrainConfig, over: Option<&toml::Table>) -> Result<BrainConfig, String> {
    let Some(over) = over else {
        return Ok(*base);
    };
    fn merge(into: &mut toml::Table, over: &toml::Table) {
        for (k, v) in over {
            match (into.get_mut(k), v) {
                (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
                _ => {
                    into.insert(k.clone(), v.clone());
                }
            }
        }
    }
    let mut table = toml::Table::try_from(base).map_err(|e| e.to_string())?;
    merge(&mut table, over);
    let brain: BrainConfig = table.try_into().map_err(|e: toml::de::Error| e.message().to_string())?;
    brain.validate().map_err(|e| e.to_string())?;
    Ok(brain)
}

/// The GA settings of module `m`: the experiment's with its overrides.
fn module_ga(e: &ExperimentSpec, m: usize) -> GaParams {
    e.modules[m].ga.map_or(e.ga, |o| o.over(&e.ga))
}

/// Checks GA settings; `at` prefixes the field names in errors.
fn validate_ga(g: &GaParams, at: &str) -> Result<(), (String, String)> {
    let f = |field: &str, why: String| Err((format!("{at}.{field}"), why));
    if g.population < 2 {
        return f("population", format!("{}: at least 2", g.population));
    }
    if g.elitism >= g.population {
        return f(
            "elitism",
            format!("{}: must be below the population ({})", g.elitism, g.population),
        );
    }
    if g.tournament == 0 {
        return f("tournament", "0: at least 1".into());
    }
    for (name, p) in [
        ("crossover", g.crossover),
        ("mutation", g.mutation),
        ("seed_density", g.seed_density),
    ] {
        if !(0.0..=1.0).contains(&p) {
            return f(name, format!("{p}: a probability, between 0 and 1"));
        }
    }
    if !(g.carry > 0.0 && g.carry <= 1.0) {
        return f("carry", format!("{}: a fraction, above 0 and at most 1", g.carry));
    }
    Ok(())
}

fn validate(e: &ExperimentSpec) -> Result<(), (String, String)> {
    let f = |field: &str, why: String| Err((field.to_string(), why));
    if !valid_name(&e.name) {
        return f("name", format!("{:?}: use 1 to 64 letters, digits, - or _", e.name));
    }
    e.brain
        .validate()
        .map_err(|err| ("brain".to_string(), err.to_string()))?;
    validate_ga(&e.ga, "ga")?;
    if e.modules.is_empty() {
        return f("module", "no modules: add at least one [[module]]".into());
    }
    for (m, ms) in e.modules.iter().enumerate() {
        if !valid_name(&ms.name) {
            return f(
                &format!("module[{m}].name"),
                format!("{:?}: use 1 to 64 letters, digits, - or _", ms.name),
            );
        }
        if e.modules[..m].iter().any(|o| o.name == ms.name) {
            return f(&format!("module[{m}].name"), format!("{:?} appears twice", ms.name));
        }
        if ms.ga.is_some() {
            validate_ga(&module_ga(e, m), &format!("module[{m}].ga"))?;
        }
        if ms.stages.is_empty() {
            return f(
                &format!("module[{m}].stage"),
                "no stages: add at least one [[module.stage]]".into(),
            );
        }
        for (s, ss) in ms.stages.iter().enumerate() {
            let at = |x: &str| format!("module[{m}].stage[{s}].{x}");
            if ss.max_generations == 0 {
                return f(&at("max_generations"), "0: at least 1".into());
            }
            if ss.min_generations > ss.max_generations {
                return f(
                    &at("min_generations"),
                    format!(
                        "{}: at most max_generations ({})",
                        ss.min_generations, ss.max_generations
                    ),
                );
            }
            if !(ss.target.is_finite()) {
                return f(&at("target"), format!("{}: a number", ss.target));
            }
            if let Some(fam) = &ss.generate {
                if fam.kinds.is_empty() || fam.count == 0 || fam.every == 0 {
                    return f(
                        &at("generate"),
                        "kinds must name at least one kind, count and every must be at least 1".into(),
                    );
                }
                if fam.count > 64 {
                    return f(&at("generate.count"), format!("{}: at most 64 arenas", fam.count));
                }
            }
        }
    }
    Ok(())
}

fn find_world(name: &str, dir: Option<&Path>) -> Result<World, String> {
    let candidates: Vec<PathBuf> = dir
        .map(|d| d.join(name))
        .into_iter()
        .chain(Some(PathBuf::from(name)))
        .collect();
    if let Some(p) = candidates.iter().find(|p| p.is_file()) {
        return worldfile::load(p).map_err(|e| e.to_string());
    }
    if let Some((_, w)) = arenas::all().into_iter().find(|(n, _)| *n == name) {
        return Ok(w);
    }
    let builtin: Vec<&str> = arenas::all().iter().map(|(n, _)| *n).collect();
    Err(format!(
        "{name:?}: no such file (looked in {candidates:?}) and no built-in arena of that name ({})",
        builtin.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every experiment file in the repository loads, variants included,
    /// so a user can run any of them as EXPERIMENTS.md does.
    #[test]
    fn every_shipped_experiment_file_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let mut files: Vec<_> = std::fs::read_dir(dir.join("variants"))
            .unwrap()
            .chain(std::fs::read_dir(&dir).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        assert!(files.len() > 10, "{files:?}");
        for f in &files {
            if let Err(e) = Experiment::load(f) {
                panic!("{}: {e}", f.display());
            }
        }
    }

    #[test]
    fn the_shipped_experiment_is_the_papers_schedule() {
        let e = Experiment::default_experiment();
        let names: Vec<Vec<&str>> = e
            .modules
            .iter()
            .map(|m| m.stages.iter().map(|s| s.name.as_str()).collect())
            .collect();
        assert_eq!(names[0], ["straight", "turns", "rooms, corridors and mazes"]);
        assert_eq!(
            names[1],
            ["lamp ahead", "lamp anywhere, open room", "lamp anywhere, obstacles"]
        );
        // The last stage of each module trains on a generated family, and
        // every stage's target is checked on validation trials.
        for m in &e.modules {
            assert!(matches!(m.stages.last().unwrap().arenas, Arenas::Generated(_)));
            assert!(m.stages.iter().all(|s| s.validation_trials >= 20));
        }
        assert_eq!(e.modules[0].name, "avoid_obstacle");
        // The shipped file departs from spec section 5 in exactly the five
        // settings its comments give the evidence for.
        assert_eq!(
            e.spec.ga,
            GaParams {
                seed_density: 0.02,
                islands: 4,
                ..GaParams::default()
            }
        );
        let mut want = BrainConfig {
            dims: [12, 12, 1],
            ..BrainConfig::default()
        };
        want.signal.output_threshold = Some(0);
        want.io.bias = false;
        want.io.outputs = cambrain_brain::OutputMode::Inverted;
        assert_eq!(e.spec.brain, want);
        assert_eq!(e.modules[0].brain, want);
        assert_eq!(
            (e.spec.modules[0].inputs, e.spec.modules[0].fitness),
            (ModuleInputs::IrBySide, Fitness::AvoidObstacle)
        );
        // Following Light departs in more: it sees the IR sensors too
        // (ordered by side) and a cell for a blocked move, in a 12x17 space
        // so the 17 inputs fit, and is scored by reaching the lamp.
        assert_eq!(
            e.modules[1].brain,
            BrainConfig {
                dims: [12, 17, 1],
                ..want
            }
        );
        assert_eq!(
            (e.spec.modules[1].inputs, e.spec.modules[1].fitness),
            (ModuleInputs::LightAndIrBySideStall, Fitness::ReachLight)
        );
        assert!(e.modules[1].stages[0].task.worlds[0].lamps().len() == 1);
    }

    /// The shipped file's own GA table for Avoiding Obstacle: eight
    /// searches of 100 apart.
    const AVOID_GA: &str = "[module.ga]\npopulation = 800\nislands = 8\nmigrants = 0\n\n";

    /// The shipped file without Avoiding Obstacle's GA table, with `extra`
    /// lines added to that module (which has no brain of its own), before
    /// its stages.
    fn with_module_lines(extra: &str) -> String {
        assert!(
            DEFAULT_EXPERIMENT.contains(AVOID_GA),
            "the shipped Avoiding Obstacle's GA table"
        );
        let text = DEFAULT_EXPERIMENT.replacen(AVOID_GA, "", 1);
        let at = text.find("name = \"avoid_obstacle\"").expect("the module");
        let stage = at + text[at..].find("[[module.stage]]").expect("its stages");
        format!("{}{extra}\n\n{}", &text[..stage], &text[stage..])
    }

    #[test]
    fn validation_arenas_and_fitness_are_checked_and_default_to_the_stages() {
        // The shipped file's last Following Light stage sets both; without
        // them it validates on its family's 8 arenas by its own fitness.
        let e = Experiment::parse(DEFAULT_EXPERIMENT, "x.toml", None).unwrap();
        let bare = DEFAULT_EXPERIMENT
            .replace("validation_arenas = 24\n", "")
            .replace("validation_fitness = \"reach_light_bar\"\n", "");
        let last = bare.rfind("max_generations").expect("the last stage");
        let with = |lines: &str| format!("{}{lines}\n{}", &bare[..last], &bare[last..]);
        let d = Experiment::parse(&bare, "x.toml", None).unwrap();
        let (s, plain) = (e.modules[1].stages.last().unwrap(), d.modules[1].stages.last().unwrap());
        assert_eq!(
            (s.validation_fitness, plain.validation_fitness),
            (Fitness::ReachLightBar, Fitness::ReachLight)
        );
        assert_eq!(
            s.task.fitness,
            Fitness::ReachLight,
            "training keeps the stage's fitness"
        );
        assert_eq!((s.task.worlds.len(), plain.task.worlds.len()), (24, 8));
        let names = |w: &[Arc<World>]| w.iter().map(|w| w.name.clone()).collect::<Vec<_>>();
        assert_eq!(names(&s.task.worlds[..8]), names(&plain.task.worlds));
        // Avoiding Obstacle's last stage chooses by its own bar, on 24
        // arenas too; every other stage validates as it trains.
        let ao = &e.modules[0].stages[2];
        assert_eq!(
            (
                ao.validation_fitness,
                ao.task.fitness,
                ao.validation_arenas,
                ao.validation_trials
            ),
            (Fitness::AvoidObstacleBar, Fitness::AvoidObstacleCautious, Some(24), 384)
        );
        assert_eq!(e.modules[0].stages[1].validation_fitness, Fitness::AvoidObstacle);
        assert_eq!(e.modules[1].stages[0].validation_arenas, None);
        // The largest round a worker must take: Following Light's last
        // validation round, 204 cells x 32 CA steps x 1000 steps x 384
        // trials as shipped.
        assert_eq!(e.largest_genome_work(), 204 * 32 * 1000 * 384);
        for (lines, field) in [
            ("validation_arenas = 0", "module[1].stage[2].validation_arenas"),
            ("validation_fitness = \"fast\"", "validation_fitness"),
        ] {
            let err = Experiment::parse(&with(lines), "x.toml", None).unwrap_err().to_string();
            assert!(err.contains(field), "{lines}: {err}");
        }
        // A stage of world files has no family to draw more arenas from.
        let first = DEFAULT_EXPERIMENT.find("max_generations").unwrap();
        let text = format!(
            "{}validation_arenas = 4\n{}",
            &DEFAULT_EXPERIMENT[..first],
            &DEFAULT_EXPERIMENT[first..]
        );
        let err = Experiment::parse(&text, "x.toml", None).unwrap_err().to_string();
        assert!(
            err.contains("module[0].stage[0].validation_arenas") && err.contains("generated"),
            "{err}"
        );
    }

    #[test]
    fn a_generated_familys_validation_arenas_are_fixed_and_of_its_kinds() {
        let f = Family {
            kinds: vec![ArenaKind::Room, ArenaKind::Maze],
            count: 3,
            every: 2,
        };
        let v = family_arenas(7, 0, 2, &f, None);
        let names: Vec<&str> = v.iter().map(|w| w.name.as_str()).collect();
        assert!(names[0].starts_with("room-") && names[1].starts_with("maze-") && names[2].starts_with("room-"));
        let again = family_arenas(7, 0, 2, &f, None);
        assert_eq!(names, again.iter().map(|w| w.name.as_str()).collect::<Vec<_>>());
        let train = family_arenas(7, 0, 2, &f, Some(0));
        assert!(train.iter().all(|t| !names.contains(&t.name.as_str())));
        // Every seed training or validation draws has the top bit set: no
        // test arena (small seeds) is among them.
        for w in v.iter().chain(&train) {
            let seed: u64 = w.name.rsplit('-').next().unwrap().parse().unwrap();
            assert!(seed >= generate::TRAINING_SEED_BIT, "{}", w.name);
        }
    }

    #[test]
    fn a_module_brain_overrides_the_experiments_key_by_key() {
        let text = with_module_lines("[module.brain]\ndims = [12, 20, 1]\n[module.brain.signal]\nthreshold = 3");
        let e = Experiment::parse(&text, "x.toml", None).unwrap();
        let base = e.spec.brain;
        let ao = &e.modules[0];
        assert_eq!(ao.name, "avoid_obstacle");
        // The two keys given change; every other key is the experiment's.
        let mut want = base;
        want.dims = [12, 20, 1];
        want.signal.threshold = 3;
        assert_eq!(ao.brain, want);
        assert_eq!(want.signal.output_threshold, base.signal.output_threshold);
        assert_eq!(want.io, base.io);
        // The engine grows each module's genomes for its own space.
        let fl_dims = e.modules[1].brain.dims;
        assert_ne!(fl_dims, want.dims);
        let mut engine = crate::engine::Engine::new(e, "t");
        assert_eq!(engine.brain().dims, [12, 20, 1]);
        assert_eq!(engine.pending()[0].chromosome.dims(), want.space().unwrap());
        while engine.checkpoint().module == 0 {
            for j in engine.pending() {
                engine.record(j.module, j.stage, j.generation, j.index, 0.0);
            }
            engine.advance();
        }
        assert_eq!(engine.brain().dims, fl_dims);
        assert_eq!(engine.pending()[0].chromosome.dims(), engine.brain().space().unwrap());
    }

    #[test]
    fn a_bad_module_brain_names_the_module() {
        let e = err(&with_module_lines("[module.brain.signal]\nthreshold = 5000"));
        assert!(e.contains("x.toml: module[0].brain") && e.contains("threshold"), "{e}");
        let e = err(&with_module_lines("[module.brain]\ncolour = 1"));
        assert!(e.contains("module[0].brain") && e.contains("colour"), "{e}");
        // Eight IR inputs do not fit four rows; the file says so at once,
        // not when a worker first grows a brain.
        let e = err(&with_module_lines("[module.brain]\ndims = [12, 4, 1]\n"));
        assert!(e.contains("module[0].brain") && e.contains("inputs"), "{e}");
        // Nor do Following Light's seventeen fit the experiment's 12x12.
        let e = err(&DEFAULT_EXPERIMENT.replace("[module.brain]\ndims = [12, 17, 1]", "[module.brain]"));
        assert!(e.contains("module[1].brain"), "{e}");
    }

    #[test]
    fn a_module_ga_overrides_the_experiments_breeding_key_by_key() {
        let text = with_module_lines("[module.ga]\ntournament = 4\nmutation = 0.001");
        let e = Experiment::parse(&text, "x.toml", None).unwrap();
        let base = e.spec.ga;
        let want = GaParams {
            tournament: 4,
            mutation: 0.001,
            ..base
        };
        assert_eq!(e.modules[0].ga, want);
        // A population and islands of its own, the experiment's staying as
        // they are.
        let text = with_module_lines("[module.ga]\npopulation = 50\nislands = 2");
        let own = Experiment::parse(&text, "x.toml", None).unwrap();
        assert_eq!((own.modules[0].ga.population, own.modules[0].ga.islands), (50, 2));
        assert_eq!((own.spec.ga.population, own.spec.ga.islands), (100, 4));
        // The quick preset's 12 is every module's.
        assert!(own.quick().modules().iter().all(|m| m.ga.population == 12));
        // The shipped file's own table for Following Light: its mutation
        // rate, and a population of 400 in the experiment's 4 islands with
        // no migrants: four searches apart.
        let follow = GaParams {
            population: 400,
            migrants: 0,
            mutation: 0.001,
            ..base
        };
        assert_eq!(e.modules[1].ga, follow);
        assert_eq!(Experiment::default_experiment().modules[1].ga, follow);
        // And for Avoiding Obstacle: eight searches of 100, the experiment's
        // rates.
        let avoid = GaParams {
            population: 800,
            islands: 8,
            migrants: 0,
            ..base
        };
        assert_eq!(Experiment::default_experiment().modules[0].ga, avoid);
        // A file without the tables reads as before, and writes no such key.
        let text = DEFAULT_EXPERIMENT
            .replace("[module.ga]\npopulation = 400\nmigrants = 0\nmutation = 0.001\n", "")
            .replacen(AVOID_GA, "", 1);
        let plain = Experiment::parse(&text, "x.toml", None).unwrap();
        assert!(plain.spec.modules.iter().all(|m| m.ga.is_none()));
        assert!(!toml::to_string(&plain.spec).unwrap().contains("module.ga"));
        assert_eq!(plain.modules[1].ga, base);
    }

    #[test]
    fn a_bad_module_ga_names_the_module_and_the_key() {
        let e = err(&with_module_lines("[module.ga]\nmutation = 1.5"));
        assert!(e.contains("x.toml: module[0].ga.mutation") && e.contains("1.5"), "{e}");
        let e = err(&with_module_lines("[module.ga]\nelitism = 100"));
        assert!(
            e.contains("module[0].ga.elitism") && e.contains("below the population"),
            "{e}"
        );
        let e = err(&with_module_lines("[module.ga]\npopulation = 1"));
        assert!(e.contains("module[0].ga.population") && e.contains("at least 2"), "{e}");
        let e = err(&with_module_lines("[module.ga]\nelitism = 20\npopulation = 20"));
        assert!(e.contains("module[0].ga.elitism") && e.contains("(20)"), "{e}");
        let e = err(&with_module_lines("[module.ga]\npopulations = 50"));
        assert!(e.contains("unknown field"), "{e}");
    }

    #[test]
    fn the_engine_breeds_each_module_with_its_own_ga() {
        use cambrain_brain::Chromosome;
        // Avoiding Obstacle breeds without crossover or mutation, so every
        // child of its first generation is a copy of a genome of generation
        // 0; Following Light keeps the experiment's mutation, so its
        // children are new genomes.
        let text = with_module_lines("[module.ga]\ncrossover = 0.0\nmutation = 0.0");
        let e = Experiment::parse(&text, "x.toml", None).unwrap().quick();
        let mut engine = crate::engine::Engine::new(e, "t");
        let mut new_children = Vec::new();
        for module in 0..2 {
            while engine.checkpoint().module < module {
                for j in engine.pending() {
                    engine.record(j.module, j.stage, j.generation, j.index, 0.0);
                }
                engine.advance();
            }
            let first: Vec<Chromosome> = engine.pending().iter().map(|j| j.chromosome.clone()).collect();
            for j in engine.pending() {
                engine.record(j.module, j.stage, j.generation, j.index, j.index as f64 / 1000.0);
            }
            engine.advance();
            let next = engine.pending();
            assert_eq!((next[0].module, next[0].generation), (module, 1));
            new_children.push(next.iter().filter(|j| !first.contains(&j.chromosome)).count());
        }
        assert_eq!(
            new_children[0], 0,
            "Avoiding Obstacle bred new genomes without crossover or mutation"
        );
        assert!(new_children[1] > 0, "Following Light bred no new genome");
    }

    fn err(text: &str) -> String {
        match Experiment::parse(text, "x.toml", None) {
            Ok(_) => panic!("the experiment was accepted"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn bad_experiments_name_the_file_and_the_field() {
        let good = DEFAULT_EXPERIMENT;
        assert!(err("name = ").starts_with("x.toml: "), "{}", err("name = "));
        let e = err(&good.replace("population = 100", "population = 1"));
        assert!(e.contains("x.toml: ga.population: 1"), "{e}");
        let e = err(&good.replace("mutation = 0.005", "mutation = 1.5"));
        assert!(e.contains("ga.mutation"), "{e}");
        let e = err(&good.replace("\"corridor-straight.world\"", "\"nowhere.world\""));
        assert!(
            e.contains("module[0].stage[0].world") && e.contains("nowhere.world"),
            "{e}"
        );
        let e = err(&good.replace("\"corridor-right.world\"", "\"nowhere.world\""));
        assert!(
            e.contains("module[0].stage[1].worlds[0]") && e.contains("nowhere.world"),
            "{e}"
        );
        let e = err(&good.replace("worlds = [", "world = \"lamp-ahead.world\"\nworlds = ["));
        assert!(e.contains("module[0].stage[1]") && e.contains("exactly one of"), "{e}");
        let e = err(&good.replace("count = 6, every = 5", "count = 0, every = 5"));
        assert!(e.contains("generate") && e.contains("at least 1"), "{e}");
        let e = err(&good.replace("kinds = [\"room\"", "kinds = [\"cave\""));
        assert!(e.contains("cave"), "{e}");
        let e = err(&good.replace(
            "steps = 300\ntrials = 2\ntarget = 0.6",
            "steps = 0\ntrials = 2\ntarget = 0.6",
        ));
        assert!(e.contains("module[0].stage[0]") && e.contains("steps"), "{e}");
        let e = err(&good.replace("name = \"follow_light\"", "name = \"avoid_obstacle\""));
        assert!(e.contains("appears twice"), "{e}");
        let e = err(&good.replace(
            "trials = 2\ntarget = 0.6\nmax_generations = 30\n",
            "trials = 2\ntarget = 0.6\nmax_generations = 30\ncolour = 3\n",
        ));
        assert!(e.contains("colour"), "{e}");
        let e = err(&good.replace("threshold = 2", "threshold = 5000"));
        assert!(e.contains("brain") && e.contains("threshold"), "{e}");
    }
}
