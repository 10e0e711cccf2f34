//! The run engine: the coordinator's decision logic with no I/O.
//!
//! It walks the experiment's modules one after the other, each through its
//! stages, generation by generation. It says which evaluations are
//! outstanding ([`Engine::pending`]), takes fitness values in any order
//! ([`Engine::record`]), and when a generation is complete
//! ([`Engine::advance`]) breeds the next one, moves to the next stage, or
//! finishes a module (an [`Artifact`]) and finally the run ([`Summary`]).
//! Its whole state is a [`Checkpoint`]: restoring one continues the run
//! exactly where it was.
//!
//! Every result is a function of the experiment and the seed alone: genomes
//! and evaluation seeds are fixed before any evaluation starts, and fitness
//! values are stored by genome index, so neither the number of evaluators nor
//! the order results arrive in can change anything.
//!
//! # Fair comparison and validation
//! Every genome of a generation meets the same arenas and start poses: they
//! all get the generation's one evaluation seed (common random numbers), and
//! a generated family of arenas is drawn from the run seed and the
//! generation. No fitness is cached: elites are scored again each
//! generation. A generation whose best reaches the stage's target is not
//! taken at its word: its best candidates ([`ga::candidates`]) go through a
//! *validation round* on arenas and poses the training never uses, and the
//! target counts only if one of them clears it there. The last stage's
//! validation round also chooses the module's champion. On the wire a
//! validation round is generation `g | VALIDATION_ROUND`.

use std::collections::BTreeMap;

use cambrain_brain::{BrainConfig, Chromosome};
use cambrain_eval::artifact::{Artifact, StageResult, Validation};
use cambrain_eval::{Task, EVALUATOR_VERSION};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::experiment::{family_arenas, stage_key, validation_family, Arenas, Experiment};
use crate::ga;

pub use cambrain_protocol::VALIDATION_ROUND;

/// The generation number under which validation evaluation seeds are drawn
/// (no stage runs this many generations).
pub const VALIDATION_SEED_GENERATION: u32 = u32::MAX - 1;

/// One evaluation to do.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Job {
    /// Module index in the experiment.
    pub module: usize,
    /// Stage index within the module.
    pub stage: usize,
    /// Generation within the stage (`| VALIDATION_ROUND` in a validation
    /// round).
    pub generation: u32,
    /// Genome index within the generation (within the candidates, in a
    /// validation round).
    pub index: usize,
    /// The evaluation seed.
    pub seed: u64,
    /// The genome.
    pub chromosome: Chromosome,
}

/// What finishing a generation led to.
#[derive(Clone, Debug, PartialEq)]
pub enum Advance {
    /// The next generation (of the same or the next stage) is ready.
    Generation(GenerationReport),
    /// A module is finished; the run goes on with the next one.
    Module(GenerationReport, Box<Artifact>),
    /// The run is finished.
    Finished(GenerationReport, Box<Artifact>, Summary),
}

/// The generation just completed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationReport {
    /// Module name.
    pub module: String,
    /// Stage index and name.
    pub stage: usize,
    /// Stage name.
    pub stage_name: String,
    /// Generation within the stage.
    pub generation: u32,
    /// Best fitness.
    pub best: f64,
    /// Mean fitness.
    pub mean: f64,
    /// Worst fitness (absent in files from before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst: Option<f64>,
    /// Standard deviation of the fitness over the population.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
    /// The stage's target fitness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Evaluations so far in the run.
    pub evaluations: u64,
    /// After a validation round: the best validation fitness of its
    /// candidates (best and mean are then those of the generation it
    /// validated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<f64>,
}

/// A finished module in the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModuleSummary {
    /// SHA-256 of the champion's artifact JSON.
    pub champion_hash: String,
    /// The champion's fitness: on validation if it was chosen there, else
    /// in its last generation (JSON numbers written by serde_json read back
    /// to the same bits).
    pub fitness: f64,
}

/// What the current round of evaluations is.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Phase {
    /// The whole population on the generation's training arenas.
    #[default]
    Train,
    /// Candidates of the generation on the validation arenas.
    Validate {
        /// Genome indices of the candidates, best (on training) first.
        candidates: Vec<usize>,
        /// The generation's training fitness (bits), kept to breed from.
        training: Vec<u64>,
        /// Its trial scores (bits), kept to breed from when the module
        /// selects by them (lexicase, diversity); empty otherwise.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        training_trials: Vec<Vec<u64>>,
    },
}

/// See [`Engine::task_key`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskKey {
    /// The module.
    pub module: usize,
    /// The stage.
    pub stage: usize,
    /// A validation round.
    pub validation: bool,
    /// The generated family's epoch (0 without one, and when validating).
    pub epoch: u32,
}

/// The run's summary (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Each module by name.
    pub modules: BTreeMap<String, ModuleSummary>,
    /// Evaluations in the run.
    pub evaluations: u64,
    /// SHA-256 chained over every fitness of every generation.
    pub history_hash: String,
}

/// The engine's whole state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The experiment's name (checked on restore).
    pub experiment: String,
    /// The run seed (checked on restore; absent in older checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// SHA-256 of the experiment's settings as run, preset applied (checked
    /// on restore; absent in older checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<String>,
    /// The run id.
    pub run: String,
    /// Current module, stage, generation.
    pub module: usize,
    /// Current stage.
    pub stage: usize,
    /// Current generation.
    pub generation: u32,
    /// The current generation's genomes (hex strings in JSON).
    pub population: Genomes,
    /// Training or validation round.
    #[serde(default)]
    pub phase: Phase,
    /// Fitness received so far for the current round (bits): one per genome
    /// in training, one per candidate in validation.
    pub fitness: Vec<Option<u64>>,
    /// Trial scores received so far (bits), beside `fitness`, when the
    /// module selects parents by them (lexicase, diversity) in a training
    /// round: an empty
    /// list for a genome not yet evaluated. Empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trials: Vec<Vec<u64>>,
    /// Evaluations so far.
    pub evaluations: u64,
    /// The history hash so far, hex.
    pub history: String,
    /// The current module's stage results so far.
    pub stage_results: Vec<StageResult>,
    /// Finished modules.
    pub finished: BTreeMap<String, ModuleSummary>,
    /// Whether the run is over.
    pub done: bool,
}

/// A generation's genomes as a checkpoint holds them: each one's segments,
/// shared between the engine and the checkpoints it hands out, and hexed
/// only when a checkpoint is written (on the service's writer thread, not
/// on the coordinator's loop, where hexing 4,096 genomes every generation
/// cost half of breeding them). In JSON, a list of hex strings.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Genomes(std::sync::Arc<Vec<Vec<u8>>>);

impl Genomes {
    /// The genomes' segments.
    pub fn new(segments: Vec<Vec<u8>>) -> Self {
        Self(std::sync::Arc::new(segments))
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// None.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Genome `i`'s segments.
    pub fn get(&self, i: usize) -> Option<&[u8]> {
        self.0.get(i).map(Vec::as_slice)
    }

    /// Every genome's segments, in order.
    pub fn iter(&self) -> impl Iterator<Item = &[u8]> {
        self.0.iter().map(Vec::as_slice)
    }
}

impl Serialize for Genomes {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(|g| hex(g)))
    }
}

impl<'de> Deserialize<'de> for Genomes {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let hexed = Vec::<String>::deserialize(d)?;
        let segments = hexed
            .iter()
            .enumerate()
            .map(|(i, h)| unhex(h).ok_or_else(|| serde::de::Error::custom(format!("genome {i} is not hex"))))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self::new(segments))
    }
}

/// The run engine.
#[derive(Clone, Debug)]
pub struct Engine {
    exp: Experiment,
    state: Checkpoint,
    population: Vec<Chromosome>,
    /// The current round's task, and the key it was made for (`None`
    /// before the first).
    task: Task,
    task_made_for: Option<TaskKey>,
}

/// Which run something holds: a checkpoint, or a study's seed folder. Its
/// JSON fields are a checkpoint's own, so a checkpoint reads as one.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunIdentity {
    /// The experiment's name.
    pub experiment: String,
    /// The run seed (absent in older checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// [`settings_hash`] (absent in older checkpoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<String>,
}

/// The first way one [`RunIdentity`] differs from the one wanted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum IdentityDiff {
    /// Another experiment.
    Experiment {
        /// The one found.
        found: String,
        /// The one wanted.
        want: String,
    },
    /// Another run seed (`None`: not recorded).
    Seed {
        /// The one found.
        found: Option<u64>,
        /// The one wanted.
        want: Option<u64>,
    },
    /// Other settings (`None`: not recorded).
    Settings {
        /// The hash found.
        found: Option<String>,
        /// The hash wanted.
        want: Option<String>,
    },
}

impl RunIdentity {
    /// The identity of a run of `exp`.
    pub fn of(exp: &Experiment) -> Self {
        Self {
            experiment: exp.spec().name.clone(),
            seed: Some(exp.spec().seed),
            settings: Some(settings_hash(exp)),
        }
    }

    /// How `self` (what was found) differs from `want`, if it does. With
    /// `lenient`, a seed or settings hash that `self` does not record (a
    /// checkpoint older than the field) matches any.
    pub fn differs(&self, want: &Self, lenient: bool) -> Option<IdentityDiff> {
        let differ = |found: bool, same: bool| !same && (found || !lenient);
        if self.experiment != want.experiment {
            Some(IdentityDiff::Experiment {
                found: self.experiment.clone(),
                want: want.experiment.clone(),
            })
        } else if differ(self.seed.is_some(), self.seed == want.seed) {
            Some(IdentityDiff::Seed {
                found: self.seed,
                want: want.seed,
            })
        } else if differ(self.settings.is_some(), self.settings == want.settings) {
            Some(IdentityDiff::Settings {
                found: self.settings.clone(),
                want: want.settings.clone(),
            })
        } else {
            None
        }
    }
}

/// The first 12 digits of a hash, or "none".
fn short_hash(h: &Option<String>) -> String {
    h.as_deref().map_or("none".into(), |h| h.chars().take(12).collect())
}

impl std::fmt::Display for IdentityDiff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let seed = |s: &Option<u64>| s.map_or("none".to_string(), |s| s.to_string());
        match self {
            IdentityDiff::Experiment { found, want } => write!(f, "a run of experiment {found:?}, not {want:?}"),
            IdentityDiff::Seed { found, want } => write!(f, "a run of seed {}, not {}", seed(found), seed(want)),
            IdentityDiff::Settings { found, want } => write!(
                f,
                "a run with other settings (hash {}, now {})",
                short_hash(found),
                short_hash(want)
            ),
        }
    }
}

/// SHA-256 of the experiment's settings (its spec as JSON, preset
/// applied), hex: what a checkpoint records to refuse a resume with other
/// settings, and what a study records to refuse measuring another
/// experiment's run.
pub fn settings_hash(exp: &Experiment) -> String {
    hex(&Sha256::digest(
        serde_json::to_vec(&exp.spec()).expect("specs serialise"),
    ))
}

fn hex(bytes: &[u8]) -> String {
    cambrain_protocol::hex_bytes(bytes)
}

fn unhex(s: &str) -> Option<Vec<u8>> {
    (s.len() % 2 == 0 && s.is_ascii()).then_some(())?;
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).ok())
        .collect()
}

impl Engine {
    /// A fresh run of `exp` named `run`.
    pub fn new(exp: Experiment, run: &str) -> Self {
        let task = exp.modules()[0].stages[0].task.clone();
        let mut e = Self {
            state: Checkpoint {
                experiment: exp.spec().name.clone(),
                seed: Some(exp.spec().seed),
                settings: Some(settings_hash(&exp)),
                run: run.to_string(),
                module: 0,
                stage: 0,
                generation: 0,
                population: Genomes::default(),
                phase: Phase::Train,
                fitness: Vec::new(),
                trials: Vec::new(),
                evaluations: 0,
                history: hex(&[0; 32]),
                stage_results: Vec::new(),
                finished: BTreeMap::new(),
                done: false,
            },
            exp,
            population: Vec::new(),
            task,
            task_made_for: None,
        };
        e.start_module(0, None);
        e
    }

    /// Continues a run from `cp`, refusing one written by another
    /// experiment, seed or set of settings.
    pub fn restore(exp: Experiment, cp: Checkpoint) -> Result<Self, String> {
        let found = RunIdentity {
            experiment: cp.experiment.clone(),
            seed: cp.seed,
            settings: cp.settings.clone(),
        };
        match found.differs(&RunIdentity::of(&exp), true) {
            None => {}
            Some(IdentityDiff::Experiment { found, want }) => {
                return Err(format!("the checkpoint is of experiment {found:?}, not {want:?}"))
            }
            Some(IdentityDiff::Seed { found, want }) => {
                let (found, want) = (found.unwrap_or_default(), want.unwrap_or_default());
                return Err(format!(
                    "the checkpoint is of run seed {found}, not {want}: resume with --seed {found}"
                ));
            }
            Some(IdentityDiff::Settings { found, want }) => {
                return Err(format!(
                    "the checkpoint was written with other settings (hash {}, now {}): resume with the same experiment file and --preset",
                    short_hash(&found),
                    short_hash(&want)
                ))
            }
        }
        let module = exp
            .modules()
            .get(cp.module)
            .ok_or("the checkpoint names a module the experiment lacks")?;
        let dims = module.brain.space().map_err(|e| e.to_string())?;
        let population = cp
            .population
            .iter()
            .map(|g| Chromosome::from_segments(dims, g.to_vec()).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, String>>()?;
        let stage = module
            .stages
            .get(cp.stage)
            .ok_or("the checkpoint names a stage the module lacks")?;
        if !cp.done {
            if population.len() != module.ga.population {
                return Err(format!(
                    "the checkpoint holds {} genomes, the population of module {:?} is {}",
                    population.len(),
                    module.name,
                    module.ga.population
                ));
            }
            if cp.generation >= stage.max_generations {
                return Err(format!(
                    "the checkpoint is at generation {} of stage {:?}, which stops after {}",
                    cp.generation, stage.name, stage.max_generations
                ));
            }
            if cp.stage_results.len() != cp.stage {
                return Err(format!(
                    "the checkpoint has {} stage results at stage {}",
                    cp.stage_results.len(),
                    cp.stage
                ));
            }
        }
        if unhex(&cp.history).map_or(true, |h| h.len() != 32) {
            return Err("the checkpoint's history hash is not 64 hex digits".into());
        }
        if let Some(bad) = cp.fitness.iter().flatten().find(|b| !f64::from_bits(**b).is_finite()) {
            return Err(format!(
                "the checkpoint holds a fitness that is not a finite number ({})",
                f64::from_bits(*bad)
            ));
        }
        let by_trials = module.ga.selection.needs_trials();
        let per = stage.task.trials as usize;
        let trials_fit = |trials: &[Vec<u64>], fitness: &[Option<u64>]| {
            trials.len() == fitness.len()
                && trials.iter().zip(fitness).all(|(t, f)| match f {
                    Some(f) => {
                        let scores: Vec<f64> = t.iter().map(|b| f64::from_bits(*b)).collect();
                        cambrain_eval::trials_misfit(f64::from_bits(*f), &scores, per).is_none()
                    }
                    None => t.is_empty(),
                })
        };
        let want = match &cp.phase {
            Phase::Train => population.len(),
            Phase::Validate {
                candidates,
                training,
                training_trials,
            } => {
                if training.len() != population.len() || candidates.iter().any(|&c| c >= population.len()) {
                    return Err("the checkpoint's validation round does not fit its population".into());
                }
                let fitness: Vec<Option<u64>> = training.iter().copied().map(Some).collect();
                if !cp.done && by_trials && !trials_fit(training_trials, &fitness) {
                    return Err("the checkpoint's trial scores for breeding do not fit its training fitness".into());
                }
                candidates.len()
            }
        };
        if !cp.done && want != cp.fitness.len() {
            return Err("the checkpoint's population and fitness lists differ in length".into());
        }
        let train = matches!(cp.phase, Phase::Train);
        if !cp.done && by_trials && train && !trials_fit(&cp.trials, &cp.fitness) {
            return Err(format!(
                "the checkpoint's trial scores do not fit its fitness (the module selects by its trial scores, {per} a genome)"
            ));
        }
        let mut e = Self {
            task: stage.task.clone(),
            task_made_for: None,
            exp,
            state: cp,
            population,
        };
        if !e.state.done {
            e.set_task();
        }
        if !by_trials {
            // Trial scores in a hand-edited checkpoint of a module that
            // selects by tournament would make every result need them.
            e.state.trials.clear();
        }
        Ok(e)
    }

    /// The whole state.
    pub fn checkpoint(&self) -> &Checkpoint {
        &self.state
    }

    /// The experiment.
    pub fn experiment(&self) -> &Experiment {
        &self.exp
    }

    /// Whether the run is over.
    pub fn done(&self) -> bool {
        self.state.done
    }

    /// The summary, once the run is over.
    pub fn summary(&self) -> Option<Summary> {
        self.state.done.then(|| Summary {
            modules: self.state.finished.clone(),
            evaluations: self.state.evaluations,
            history_hash: self.state.history.clone(),
        })
    }

    /// Starts `module` with random genomes, or, when it starts from an
    /// earlier module (`start_from`, checked when the experiment loaded),
    /// from `previous`: the population that just finished and its fitness.
    fn start_module(&mut self, module: usize, previous: Option<&[f64]>) {
        let spec = &self.exp.spec();
        let pop = match (&spec.modules[module].start_from, previous) {
            (Some(_), Some(fitness)) => ga::carry_over(
                &self.population,
                fitness,
                &self.exp.modules()[module].ga,
                spec.seed,
                stage_key(module, 0),
            ),
            _ => {
                let dims = self.exp.modules()[module].brain.space().expect("validated experiment");
                let seed = ga::eval_seed(spec.seed, stage_key(module, 0), u32::MAX, 0);
                ga::initial(dims, &self.exp.modules()[module].ga, seed)
            }
        };
        self.state.module = module;
        self.set_population(pop);
        self.state.stage = 0;
        self.state.generation = 0;
        self.state.stage_results.clear();
        self.set_task();
    }

    fn set_population(&mut self, pop: Vec<Chromosome>) {
        self.state.population = Genomes::new(pop.iter().map(|c| c.segments().to_vec()).collect());
        self.state.fitness = vec![None; pop.len()];
        self.state.trials = if self.keeps_trials(self.state.module) {
            vec![Vec::new(); pop.len()]
        } else {
            Vec::new()
        };
        self.state.phase = Phase::Train;
        self.population = pop;
    }

    /// Whether module `m` selects by its trial scores (lexicase, or
    /// diversity), so that training rounds keep every genome's.
    fn keeps_trials(&self, m: usize) -> bool {
        self.exp.modules()[m].ga.selection.needs_trials()
    }

    /// Makes the current round's task, unless the task in hand was made
    /// for the same key (equal keys, equal tasks). A generated family
    /// changes its arenas every `every` generations; generating them again
    /// in between (six or eight arenas, each rasterised and checked) was
    /// most of the engine's time at a default run's round ends (EXPERIMENTS
    /// section 4: 5.8-8.1 s a run before, 1.3-1.7 s after).
    fn set_task(&mut self) {
        let key = self.task_key();
        if self.task_made_for != Some(key) {
            self.task = self.round_task();
            self.task_made_for = Some(key);
        }
    }

    /// The task of the current round: the stage's, with a generated
    /// family's arenas for this generation (training) or its fixed
    /// validation arenas and trials (validation).
    fn round_task(&self) -> Task {
        let (m, st, g) = (self.state.module, self.state.stage, self.state.generation);
        let stage = &self.exp.modules()[m].stages[st];
        let mut task = stage.task.clone();
        match &self.state.phase {
            Phase::Train => {
                if let Arenas::Generated(f) = &stage.arenas {
                    task.worlds = family_arenas(self.exp.spec().seed, m, st, f, Some(g / f.every));
                }
            }
            Phase::Validate { .. } => {
                task.trials = stage.validation_trials;
                task.fitness = stage.validation_fitness;
                // From the run's seed as it is now (a command line may have
                // changed the file's).
                if let Arenas::Generated(f) = &stage.arenas {
                    let f = validation_family(f, stage.validation_arenas);
                    task.worlds = family_arenas(self.exp.spec().seed, m, st, &f, None);
                }
            }
        }
        task
    }

    /// The generation number of the current round as it goes on the wire.
    pub fn round(&self) -> u32 {
        match self.state.phase {
            Phase::Train => self.state.generation,
            Phase::Validate { .. } => self.state.generation | VALIDATION_ROUND,
        }
    }

    /// The evaluations of the current generation still without a fitness.
    pub fn pending(&self) -> Vec<Job> {
        if self.state.done {
            return Vec::new();
        }
        let key = stage_key(self.state.module, self.state.stage);
        // One seed for the whole round: every genome meets the same start
        // poses and noise (common random numbers).
        let (seed, genomes): (u64, Vec<usize>) = match &self.state.phase {
            Phase::Train => (
                ga::eval_seed(self.exp.spec().seed, key, self.state.generation, 0),
                (0..self.population.len()).collect(),
            ),
            Phase::Validate { candidates, .. } => (
                ga::eval_seed(self.exp.spec().seed, key, VALIDATION_SEED_GENERATION, 0),
                candidates.clone(),
            ),
        };
        let round = self.round();
        genomes
            .into_iter()
            .enumerate()
            .filter(|&(k, _)| self.state.fitness[k].is_none())
            .map(|(k, i)| Job {
                module: self.state.module,
                stage: self.state.stage,
                generation: round,
                index: k,
                seed,
                chromosome: self.population[i].clone(),
            })
            .collect()
    }

    /// The CA and I/O settings of the current module.
    pub fn brain(&self) -> &BrainConfig {
        &self.exp.modules()[self.state.module].brain
    }

    /// The evaluation task of the current round.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// What the current round's task is made from besides the experiment
    /// (see `round_task`): its module, its stage, whether it validates, and
    /// for training on a generated family, the family's epoch. Rounds with
    /// equal keys have equal tasks, so a caller may encode and hash a task
    /// once per key; a changed key does not promise a changed task.
    pub fn task_key(&self) -> TaskKey {
        let (m, st, g) = (self.state.module, self.state.stage, self.state.generation);
        let stage = &self.exp.modules()[m].stages[st];
        let (validation, epoch) = match (&self.state.phase, &stage.arenas) {
            (Phase::Validate { .. }, _) => (true, 0),
            (Phase::Train, Arenas::Generated(f)) => (false, g / f.every),
            (Phase::Train, Arenas::Files) => (false, 0),
        };
        TaskKey {
            module: m,
            stage: st,
            validation,
            epoch,
        }
    }

    /// Takes the fitness of genome `index` of `(module, stage, generation)`
    /// (`generation` as in [`Engine::round`]). A result for another round,
    /// a second result for a genome, or a value that is not finite is
    /// refused (`false`) and changes nothing. For a module that selects by
    /// trial scores use [`Engine::record_trials`]: a training round refuses a
    /// fitness without its trial scores.
    pub fn record(&mut self, module: usize, stage: usize, generation: u32, index: usize, fitness: f64) -> bool {
        self.record_trials(module, stage, generation, index, fitness, &[])
    }

    /// [`Engine::record`] with the scores of the evaluation's trials, of
    /// which `fitness` is the mean ([`cambrain_eval::mean_of_trials`]). They
    /// are kept, and must be there, in number the task's trials and each
    /// finite, when the module selects by them and the round trains;
    /// otherwise they are not looked at.
    pub fn record_trials(
        &mut self,
        module: usize,
        stage: usize,
        generation: u32,
        index: usize,
        fitness: f64,
        trials: &[f64],
    ) -> bool {
        let round = self.round();
        let per = self.task.trials as usize;
        let s = &mut self.state;
        // NaN would rank best and +inf end a stage; neither is a fitness.
        if s.done || !fitness.is_finite() || (module, stage, generation) != (s.module, s.stage, round) {
            return false;
        }
        let keep = !s.trials.is_empty() && matches!(s.phase, Phase::Train);
        if keep && cambrain_eval::trials_misfit(fitness, trials, per).is_some() {
            return false;
        }
        match s.fitness.get_mut(index) {
            Some(slot @ None) => {
                *slot = Some(fitness.to_bits());
                if keep {
                    s.trials[index] = trials.iter().map(|t| t.to_bits()).collect();
                }
                s.evaluations = s.evaluations.saturating_add(1);
                true
            }
            _ => false,
        }
    }

    /// Forgets the fitness of genome `index` of the current generation (its
    /// worker was caught reporting wrong values; it is evaluated again).
    pub fn forget(&mut self, module: usize, stage: usize, generation: u32, index: usize) -> bool {
        let round = self.round();
        let s = &mut self.state;
        if s.done || (module, stage, generation) != (s.module, s.stage, round) {
            return false;
        }
        match s.fitness.get_mut(index) {
            Some(slot @ Some(_)) => {
                *slot = None;
                if let Some(t) = s.trials.get_mut(index) {
                    t.clear();
                }
                s.evaluations = s.evaluations.saturating_sub(1);
                true
            }
            _ => false,
        }
    }

    /// Whether every genome of the current generation has a fitness.
    pub fn generation_complete(&self) -> bool {
        !self.state.done && self.state.fitness.iter().all(Option::is_some)
    }

    /// Closes a complete round. Panics if it is not complete.
    pub fn advance(&mut self) -> Advance {
        assert!(
            self.generation_complete(),
            "advance() before the generation is complete"
        );
        let values: Vec<f64> = self
            .state
            .fitness
            .iter()
            .map(|f| f64::from_bits(f.expect("complete")))
            .collect();
        let (m, st, g) = (self.state.module, self.state.stage, self.state.generation);
        let mut h = Sha256::new();
        h.update(unhex(&self.state.history).expect("our own hex"));
        h.update((m as u64).to_le_bytes());
        h.update((st as u64).to_le_bytes());
        h.update(self.round().to_le_bytes());
        for f in &values {
            h.update(f.to_bits().to_le_bytes());
        }
        self.state.history = hex(&h.finalize());
        let stage = &self.exp.modules()[m].stages[st];
        let (target, capped) = (stage.target, g + 1 >= stage.max_generations);
        let last_stage = st + 1 == self.exp.modules()[m].stages.len();
        let validation_trials = stage.validation_trials;
        let trials: Vec<Vec<f64>> = std::mem::take(&mut self.state.trials)
            .into_iter()
            .map(|t| t.into_iter().map(f64::from_bits).collect())
            .collect();
        match std::mem::take(&mut self.state.phase) {
            Phase::Train => {
                let report = self.report(&values, None);
                // Not before the stage's `min_generations` have run.
                let reached = report.best >= target && g + 1 >= stage.min_generations;
                if validation_trials > 0 && (reached || (capped && last_stage)) {
                    // Re-evaluate before believing the target, or to choose
                    // the champion.
                    let candidates = ga::candidates(&values, &self.exp.modules()[m].ga);
                    self.state.fitness = vec![None; candidates.len()];
                    self.state.phase = Phase::Validate {
                        candidates,
                        training: values.iter().map(|f| f.to_bits()).collect(),
                        training_trials: trials.iter().map(|t| t.iter().map(|v| v.to_bits()).collect()).collect(),
                    };
                    self.set_task();
                    return Advance::Generation(report);
                }
                if reached || capped {
                    let champion = ga::ranking(&values)[0];
                    return self.end_stage(report, &values, champion, None);
                }
                self.breed(&values, &trials);
                Advance::Generation(report)
            }
            Phase::Validate {
                candidates,
                training,
                training_trials,
            } => {
                let training: Vec<f64> = training.into_iter().map(f64::from_bits).collect();
                // The best on validation (ties: the better on training).
                let k = ga::ranking(&values)[0];
                let report = self.report(&training, Some(values[k]));
                if values[k] >= target || capped {
                    let mut order = vec![k];
                    order.extend((0..candidates.len()).filter(|&j| j != k));
                    let validation = Validation {
                        trials: validation_trials,
                        worlds: self.task.worlds.iter().map(|w| w.name.clone()).collect(),
                        candidates: order.iter().map(|&j| (training[candidates[j]], values[j])).collect(),
                    };
                    return self.end_stage(report, &training, candidates[k], Some(validation));
                }
                let trials: Vec<Vec<f64>> = training_trials
                    .into_iter()
                    .map(|t| t.into_iter().map(f64::from_bits).collect())
                    .collect();
                self.breed(&training, &trials);
                Advance::Generation(report)
            }
        }
    }

    fn report(&self, fitness: &[f64], validation: Option<f64>) -> GenerationReport {
        let (m, st) = (self.state.module, self.state.stage);
        let n = fitness.len() as f64;
        let mean = fitness.iter().sum::<f64>() / n;
        GenerationReport {
            module: self.exp.modules()[m].name.clone(),
            stage: st,
            stage_name: self.exp.modules()[m].stages[st].name.clone(),
            generation: self.state.generation,
            best: fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean,
            worst: Some(fitness.iter().copied().fold(f64::INFINITY, f64::min)),
            std: Some((fitness.iter().map(|f| (f - mean) * (f - mean)).sum::<f64>() / n).sqrt()),
            target: Some(self.exp.modules()[m].stages[st].target),
            evaluations: self.state.evaluations,
            validation,
        }
    }

    /// The next generation of the same stage (`trials`: each genome's trial
    /// scores, for lexicase or diversity, or empty).
    fn breed(&mut self, fitness: &[f64], trials: &[Vec<f64>]) {
        let (m, st, g) = (self.state.module, self.state.stage, self.state.generation);
        let next = ga::next_generation_by(
            &self.population,
            fitness,
            trials,
            &self.exp.modules()[m].ga,
            self.exp.spec().seed,
            stage_key(m, st),
            g,
        );
        self.set_population(next);
        self.state.generation += 1;
        self.set_task();
    }

    /// The stage is over: on to the next, or the module is finished with
    /// genome `champion` (and how validation chose it).
    fn end_stage(
        &mut self,
        report: GenerationReport,
        fitness: &[f64],
        champion: usize,
        validation: Option<Validation>,
    ) -> Advance {
        let (m, st, g) = (self.state.module, self.state.stage, self.state.generation);
        let stage = &self.exp.modules()[m].stages[st];
        self.state.stage_results.push(StageResult {
            stage: stage.name.clone(),
            best: report.best,
            generations: g + 1,
            validation: report.validation,
        });
        let params = self.exp.modules()[m].ga;
        let seed = self.exp.spec().seed;
        if st + 1 < self.exp.modules()[m].stages.len() {
            let next = ga::carry_over(&self.population, fitness, &params, seed, stage_key(m, st + 1));
            self.set_population(next);
            self.state.stage += 1;
            self.state.generation = 0;
            self.set_task();
            return Advance::Generation(report);
        }
        let spec = &self.exp.spec();
        let ms = &spec.modules[m];
        let mut artifact = Artifact::new(
            &ms.name,
            &self.state.run,
            spec.seed,
            g,
            self.exp.modules()[m].brain,
            ms.inputs,
            // The last stage's: a stage may score with its own.
            self.exp.modules()[m].stages[st].task.fitness,
            self.state.stage_results.clone(),
            &self.population[champion],
        );
        let score = validation
            .as_ref()
            .map(|v| v.candidates[0].1)
            .unwrap_or(fitness[champion]);
        artifact.validation = validation;
        self.state.finished.insert(
            ms.name.clone(),
            ModuleSummary {
                champion_hash: artifact.hash(),
                fitness: score,
            },
        );
        if m + 1 < self.exp.modules().len() {
            self.start_module(m + 1, Some(fitness));
            return Advance::Module(report, Box::new(artifact));
        }
        self.state.done = true;
        self.state.fitness.clear();
        self.state.trials.clear();
        self.state.population = Genomes::default();
        self.population.clear();
        let summary = self.summary().expect("the run is over");
        Advance::Finished(report, Box::new(artifact), summary)
    }

    /// The evaluator version every result must come from.
    pub fn evaluator(&self) -> &'static str {
        EVALUATOR_VERSION
    }
}
