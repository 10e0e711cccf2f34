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

use std::collections::BTreeMap;

use cambrain_brain::{BrainConfig, Chromosome};
use cambrain_eval::artifact::{Artifact, StageResult};
use cambrain_eval::EVALUATOR_VERSION;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::experiment::Experiment;
use crate::ga;

/// One evaluation to do.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Job {
    /// Module index in the experiment.
    pub module: usize,
    /// Stage index within the module.
    pub stage: usize,
    /// Generation within the stage.
    pub generation: u32,
    /// Genome index within the generation.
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
    /// Evaluations so far in the run.
    pub evaluations: u64,
}

/// A finished module in the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModuleSummary {
    /// SHA-256 of the champion's artifact JSON.
    pub champion_hash: String,
    /// The champion's fitness in its last generation (JSON numbers written by
    /// serde_json read back to the same bits).
    pub fitness: f64,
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
    /// The run id.
    pub run: String,
    /// Current module, stage, generation.
    pub module: usize,
    /// Current stage.
    pub stage: usize,
    /// Current generation.
    pub generation: u32,
    /// The current generation's genomes, hex.
    pub population: Vec<String>,
    /// Fitness received so far for the current generation (bits).
    pub fitness: Vec<Option<u64>>,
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

/// The run engine.
#[derive(Clone, Debug)]
pub struct Engine {
    exp: Experiment,
    state: Checkpoint,
    population: Vec<Chromosome>,
}

fn hex(bytes: &[u8]) -> String {
    cambrain_protocol::hex_bytes(bytes)
}

fn unhex(s: &str) -> Option<Vec<u8>> {
    (s.len() % 2 == 0).then_some(())?;
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).ok())
        .collect()
}

/// The stage key used in random streams: unique per (module, stage).
fn stage_key(module: usize, stage: usize) -> u32 {
    (module as u32) << 16 | stage as u32
}

impl Engine {
    /// A fresh run of `exp` named `run`.
    pub fn new(exp: Experiment, run: &str) -> Self {
        let mut e = Self {
            state: Checkpoint {
                experiment: exp.spec.name.clone(),
                run: run.to_string(),
                module: 0,
                stage: 0,
                generation: 0,
                population: Vec::new(),
                fitness: Vec::new(),
                evaluations: 0,
                history: hex(&[0; 32]),
                stage_results: Vec::new(),
                finished: BTreeMap::new(),
                done: false,
            },
            exp,
            population: Vec::new(),
        };
        e.start_module(0);
        e
    }

    /// Continues a run from `cp`.
    pub fn restore(exp: Experiment, cp: Checkpoint) -> Result<Self, String> {
        if cp.experiment != exp.spec.name {
            return Err(format!(
                "the checkpoint is of experiment {:?}, not {:?}",
                cp.experiment, exp.spec.name
            ));
        }
        let module = exp
            .modules
            .get(cp.module)
            .ok_or("the checkpoint names a module the experiment lacks")?;
        let dims = module.brain.space().map_err(|e| e.to_string())?;
        let population = cp
            .population
            .iter()
            .map(|h| {
                let bytes = unhex(h).ok_or("a genome in the checkpoint is not hex")?;
                Chromosome::from_segments(dims, bytes).map_err(|e| e.to_string())
            })
            .collect::<Result<Vec<_>, String>>()?;
        if population.len() != cp.fitness.len() {
            return Err("the checkpoint's population and fitness lists differ in length".into());
        }
        Ok(Self {
            exp,
            state: cp,
            population,
        })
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

    fn start_module(&mut self, module: usize) {
        let dims = self.exp.modules[module].brain.space().expect("validated experiment");
        let seed = ga::eval_seed(self.exp.spec.seed, stage_key(module, 0), u32::MAX, 0);
        self.set_population(ga::initial(dims, &self.exp.spec.ga, seed));
        self.state.module = module;
        self.state.stage = 0;
        self.state.generation = 0;
        self.state.stage_results.clear();
    }

    fn set_population(&mut self, pop: Vec<Chromosome>) {
        self.state.population = pop.iter().map(|c| hex(c.segments())).collect();
        self.state.fitness = vec![None; pop.len()];
        self.population = pop;
    }

    /// The evaluations of the current generation still without a fitness.
    pub fn pending(&self) -> Vec<Job> {
        if self.state.done {
            return Vec::new();
        }
        let key = stage_key(self.state.module, self.state.stage);
        (0..self.population.len())
            .filter(|&i| self.state.fitness[i].is_none())
            .map(|i| Job {
                module: self.state.module,
                stage: self.state.stage,
                generation: self.state.generation,
                index: i,
                seed: ga::eval_seed(self.exp.spec.seed, key, self.state.generation, i),
                chromosome: self.population[i].clone(),
            })
            .collect()
    }

    /// The CA and I/O settings of the current module.
    pub fn brain(&self) -> &BrainConfig {
        &self.exp.modules[self.state.module].brain
    }

    /// The evaluation task of the current stage.
    pub fn task(&self) -> &cambrain_eval::Task {
        &self.exp.modules[self.state.module].stages[self.state.stage].task
    }

    /// Takes the fitness of genome `index` of `(module, stage, generation)`.
    /// A result for another generation, or a second result for a genome, is
    /// refused (`false`) and changes nothing.
    pub fn record(&mut self, module: usize, stage: usize, generation: u32, index: usize, fitness: f64) -> bool {
        let s = &mut self.state;
        if s.done || (module, stage, generation) != (s.module, s.stage, s.generation) {
            return false;
        }
        match s.fitness.get_mut(index) {
            Some(slot @ None) => {
                *slot = Some(fitness.to_bits());
                s.evaluations += 1;
                true
            }
            _ => false,
        }
    }

    /// Forgets the fitness of genome `index` of the current generation (its
    /// worker was caught reporting wrong values; it is evaluated again).
    pub fn forget(&mut self, module: usize, stage: usize, generation: u32, index: usize) -> bool {
        let s = &mut self.state;
        if s.done || (module, stage, generation) != (s.module, s.stage, s.generation) {
            return false;
        }
        match s.fitness.get_mut(index) {
            Some(slot @ Some(_)) => {
                *slot = None;
                s.evaluations -= 1;
                true
            }
            _ => false,
        }
    }

    /// Whether every genome of the current generation has a fitness.
    pub fn generation_complete(&self) -> bool {
        !self.state.done && self.state.fitness.iter().all(Option::is_some)
    }

    /// Closes a complete generation. Panics if it is not complete.
    pub fn advance(&mut self) -> Advance {
        assert!(
            self.generation_complete(),
            "advance() before the generation is complete"
        );
        let fitness: Vec<f64> = self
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
        h.update(g.to_le_bytes());
        for f in &fitness {
            h.update(f.to_bits().to_le_bytes());
        }
        self.state.history = hex(&h.finalize());
        let best = fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let report = GenerationReport {
            module: self.exp.modules[m].name.clone(),
            stage: st,
            stage_name: self.exp.modules[m].stages[st].name.clone(),
            generation: g,
            best,
            mean: fitness.iter().sum::<f64>() / fitness.len() as f64,
            evaluations: self.state.evaluations,
        };
        let stage = &self.exp.modules[m].stages[st];
        let stage_over = best >= stage.target || g + 1 >= stage.max_generations;
        let params = self.exp.spec.ga;
        let seed = self.exp.spec.seed;
        if !stage_over {
            let next = ga::next_generation(&self.population, &fitness, &params, seed, stage_key(m, st), g);
            self.set_population(next);
            self.state.generation += 1;
            return Advance::Generation(report);
        }
        self.state.stage_results.push(StageResult {
            stage: stage.name.clone(),
            best,
            generations: g + 1,
        });
        if st + 1 < self.exp.modules[m].stages.len() {
            let next = ga::carry_over(&self.population, &fitness, &params, seed, stage_key(m, st + 1));
            self.set_population(next);
            self.state.stage += 1;
            self.state.generation = 0;
            return Advance::Generation(report);
        }
        // The module's champion: the best genome of its last generation.
        let champ = ga::ranking(&fitness)[0];
        let spec = &self.exp.spec;
        let ms = &spec.modules[m];
        let artifact = Artifact::new(
            &ms.name,
            &self.state.run,
            spec.seed,
            g,
            self.exp.modules[m].brain,
            ms.inputs,
            ms.fitness,
            self.state.stage_results.clone(),
            &self.population[champ],
        );
        self.state.finished.insert(
            ms.name.clone(),
            ModuleSummary {
                champion_hash: artifact.hash(),
                fitness: fitness[champ],
            },
        );
        if m + 1 < self.exp.modules.len() {
            self.start_module(m + 1);
            return Advance::Module(report, Box::new(artifact));
        }
        self.state.done = true;
        self.state.fitness.clear();
        self.state.population.clear();
        self.population.clear();
        let summary = self.summary().expect("the run is over");
        Advance::Finished(report, Box::new(artifact), summary)
    }

    /// The evaluator version every result must come from.
    pub fn evaluator(&self) -> &'static str {
        EVALUATOR_VERSION
    }
}
