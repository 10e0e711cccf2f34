//! How much does the choice of champion matter? For a finished run of one
//! module, this takes its final population (from `checkpoint.prev`, the
//! checkpoint of the last validation round), scores every genome on the
//! run's validation arenas with the run's own validation trials and with
//! many more, and measures each on the *tuning* lamp arenas (training-space
//! seeds 2^63 + 801.., the study's `--material tuning`, 10 trials of 1000
//! steps from at least 250 mm away). It prints, per run, the tuning reach of
//! the champion the run chose and of the champions other rules would choose.
//!
//! `cargo run --release -p cambrain-core --example rechoose -- EXPERIMENT TRIALS RUN_DIR...`
//!
//! For Following Light runs (the tuning figures are reach rates). Nothing
//! here touches test arenas.

use std::path::Path;
use std::sync::Arc;

use cambrain_brain::Chromosome;
use cambrain_core::engine::{Checkpoint, Phase, VALIDATION_SEED_GENERATION};
use cambrain_core::experiment::{family_arenas, stage_key, Arenas, Experiment};
use cambrain_core::ga;
use cambrain_eval::generate::{generate, ArenaKind, TRAINING_SEED_BIT};
use cambrain_eval::{evaluate, run_trials, BrainDriver, Evaluation, Metrics, StartPoses, Task};

/// The share of the tuning lamp arenas' start poses a genome reaches.
fn tuning_reach(brain: &cambrain_brain::BrainConfig, c: &Chromosome, task: &Task) -> f64 {
    let mut d = BrainDriver::new(brain, c, task.inputs, true).expect("a brain");
    let mut all = Evaluation::default();
    for i in 0..12u64 {
        let t = Task {
            worlds: vec![Arc::new(generate(ArenaKind::Lamp, TRAINING_SEED_BIT + 801 + i))],
            starts: StartPoses::Random {
                region: [60.0, 60.0, 940.0, 940.0],
                away_from_lamp_mm: 250.0,
            },
            steps: 1000,
            trials: 10,
            noise: true,
            ..task.clone()
        };
        all.trials
            .extend(run_trials(&mut d, &t, 0x7e57_0000 + i, false).expect("trials").trials);
    }
    Metrics::of(&all, 1000).reach_rate
}

fn main() {
    let mut args = std::env::args().skip(1);
    let exp_path = args.next().expect("EXPERIMENT");
    let many: u32 = args.next().and_then(|s| s.parse().ok()).expect("TRIALS");
    let base = Experiment::load(Path::new(&exp_path)).expect("an experiment");
    println!("run | chosen | best of 5 on {many} trials | best of 20 on {many} | best of 100 on {many} | best on training | top-20 oracle");
    for dir in args {
        let cp: Checkpoint = serde_json::from_str(
            &std::fs::read_to_string(Path::new(&dir).join("checkpoint.prev")).expect("checkpoint.prev"),
        )
        .expect("a checkpoint");
        let Phase::Validate {
            candidates, training, ..
        } = &cp.phase
        else {
            panic!("{dir}: checkpoint.prev is not of a validation round");
        };
        let seed = cp.seed.expect("a seed");
        let exp = base.with_seed(seed);
        let (m, st) = (cp.module, cp.stage);
        let module = &exp.modules()[m];
        let stage = &module.stages[st];
        let Arenas::Generated(f) = &stage.arenas else {
            panic!("the last stage has no generated family")
        };
        let pop: Vec<Chromosome> = cp
            .population
            .iter()
            .map(|g| Chromosome::from_segments(module.brain.space().expect("a space"), g.to_vec()).expect("a genome"))
            .collect();
        let train: Vec<f64> = training.iter().map(|&b| f64::from_bits(b)).collect();
        let mut task = stage.task.clone();
        task.worlds = family_arenas(seed, m, st, f, None);
        let vseed = ga::eval_seed(seed, stage_key(m, st), VALIDATION_SEED_GENERATION, 0);
        let score = |trials: u32, i: usize| {
            let t = Task { trials, ..task.clone() };
            evaluate(&module.brain, &pop[i], &t, vseed).expect("evaluates").fitness
        };
        // Every genome on the run's own validation trials (the run scored its
        // candidates so) and on many more.
        let own: Vec<f64> = (0..pop.len()).map(|i| score(stage.validation_trials, i)).collect();
        let more: Vec<f64> = (0..pop.len()).map(|i| score(many, i)).collect();
        let reach: Vec<f64> = (0..pop.len())
            .map(|i| tuning_reach(&module.brain, &pop[i], &task))
            .collect();
        let best = |among: &[usize], by: &[f64]| -> usize {
            *among
                .iter()
                .max_by(|&&a, &&b| by[a].total_cmp(&by[b]).then(b.cmp(&a)))
                .expect("some")
        };
        let mut by_train: Vec<usize> = (0..pop.len()).collect();
        by_train.sort_by(|&a, &b| train[b].total_cmp(&train[a]).then(a.cmp(&b)));
        let chosen = best(candidates, &own);
        let top = |n: usize| by_train[..n.min(pop.len())].to_vec();
        let all: Vec<usize> = (0..pop.len()).collect();
        let picks = [
            chosen,
            best(candidates, &more),
            best(&top(20), &more),
            best(&all, &more),
            by_train[0],
            best(&top(20), &reach),
        ];
        let cells: Vec<String> = picks.iter().map(|&i| format!("{:.1} %", 100.0 * reach[i])).collect();
        // The run's own choice, found again: the artifact's genome.
        let artifact = cambrain_eval::artifact::find_module(&Path::new(&dir).join("artifacts"), &module.name)
            .expect("the artifacts folder")
            .expect("the module's artifact");
        let same = cp.population.get(chosen).map(cambrain_protocol::hex_bytes).as_deref()
            == Some(artifact.chromosome.as_str());
        println!(
            "{dir} | {} | {}",
            cells.join(" | "),
            if same {
                "(the artifact's genome)"
            } else {
                "MISMATCH with the artifact"
            }
        );
    }
}
