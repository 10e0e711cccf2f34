//! Determinism of a run: the same experiment and seed give the same summary
//! whatever the number of evaluators, the order results arrive in, or a
//! restart from a checkpoint.

use cambrain_core::engine::{Advance, Checkpoint, Engine, Genomes, Summary, VALIDATION_ROUND};
use cambrain_core::experiment::Experiment;
use cambrain_core::ga::Selection;
use cambrain_core::local::run_local;
use cambrain_eval::evaluate;

/// Two small modules of two stages each, on a 12x12 brain: seconds, not minutes.
fn quick(seed: u64) -> Experiment {
    let text = format!(
        r#"
name = "quick"
seed = {seed}
[brain]
dims = [12, 12, 1]
[ga]
population = 8
[[module]]
name = "avoid_obstacle"
inputs = "ir"
fitness = "avoid_obstacle"
[[module.stage]]
name = "straight"
world = "corridor-straight.world"
start = {{ kind = "fixed", poses = [[500, 860, 90]], jitter_mm = 10, jitter_deg = 15 }}
steps = 40
trials = 1
target = 0.9
max_generations = 3
[[module.stage]]
name = "arena"
world = "obstacle-arena.world"
start = {{ kind = "random", region = [60, 60, 940, 940] }}
steps = 40
trials = 1
target = 0.9
max_generations = 2
[[module]]
name = "follow_light"
inputs = "light"
fitness = "follow_light"
[[module.stage]]
name = "lamp ahead"
world = "lamp-ahead.world"
start = {{ kind = "fixed", poses = [[500, 430, 90]], jitter_mm = 30, jitter_deg = 20 }}
steps = 40
trials = 1
target = 0.9
max_generations = 2
"#
    );
    Experiment::parse(&text, "quick.toml", None).unwrap()
}

fn summary_of(adv: Advance) -> Summary {
    match adv {
        Advance::Finished(_, _, s) => s,
        other => panic!("not finished: {other:?}"),
    }
}

fn run_with(threads: usize) -> Summary {
    let mut e = Engine::new(quick(5), "r");
    summary_of(run_local(&mut e, threads, |_, _| {}).unwrap())
}

#[test]
fn one_and_three_evaluators_give_the_same_summary() {
    let one = run_with(1);
    assert_eq!(one, run_with(3));
    assert_eq!(one.modules.len(), 2);
    // Seven generations of 8, and each module's last stage ends with a
    // validation round of its 5 best candidates, which chooses the champion.
    assert_eq!(one.evaluations, 8 * (3 + 2 + 2) + 2 * 5);
    assert_ne!(
        one,
        summary_of(run_local(&mut Engine::new(quick(6), "r"), 2, |_, _| {}).unwrap()),
        "the seed matters"
    );
}

#[test]
fn results_in_any_order_give_the_same_summary() {
    // Feed every generation's results in reverse, then rotated, order.
    let reference = run_with(1);
    for rotate in [0usize, 3] {
        let mut e = Engine::new(quick(5), "r");
        let summary = loop {
            let mut jobs = e.pending();
            jobs.reverse();
            let n = jobs.len().max(1);
            jobs.rotate_left(rotate % n);
            for j in jobs {
                let f = evaluate(e.brain(), &j.chromosome, e.task(), j.seed).unwrap().fitness;
                assert!(e.record(j.module, j.stage, j.generation, j.index, f));
                // A duplicate is refused and changes nothing.
                assert!(!e.record(j.module, j.stage, j.generation, j.index, 0.5));
            }
            if let Advance::Finished(_, _, s) = e.advance() {
                break s;
            }
        };
        assert_eq!(summary, reference);
    }
}

#[test]
fn a_restart_from_any_checkpoint_gives_the_same_summary() {
    let reference = run_with(2);
    for stop_after in [1usize, 3, 5] {
        let mut e = Engine::new(quick(5), "r");
        let mut generations = 0;
        let mut saved: Option<String> = None;
        let _ = run_local(&mut e, 2, |eng, _| {
            generations += 1;
            if generations == stop_after {
                saved = Some(serde_json::to_string(eng.checkpoint()).unwrap());
            }
        });
        let cp: Checkpoint = serde_json::from_str(&saved.unwrap()).unwrap();
        let mut resumed = Engine::restore(quick(5), cp).unwrap();
        let summary = summary_of(run_local(&mut resumed, 1, |_, _| {}).unwrap());
        assert_eq!(summary, reference, "restart after generation {stop_after}");
    }
}

#[test]
fn stale_results_and_foreign_checkpoints_are_refused() {
    let mut e = Engine::new(quick(5), "r");
    let j = e.pending().remove(0);
    assert!(
        !e.record(j.module, j.stage, j.generation + 1, j.index, 0.1),
        "a result for another generation"
    );
    assert!(
        !e.record(j.module, j.stage, j.generation, 999, 0.1),
        "an unknown genome"
    );
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(!e.record(j.module, j.stage, j.generation, j.index, bad), "{bad}");
    }
    assert!(
        e.record(j.module, j.stage, j.generation, j.index, 0.1),
        "the slot is still open"
    );
    let other = quick(5).with_spec(|s| s.name = "other".into()).unwrap();
    assert!(Engine::restore(other, e.checkpoint().clone())
        .unwrap_err()
        .contains("quick"));
}

/// One module: a file stage, then a generated family of rooms, corridors and
/// mazes redrawn every 2 generations; 2 islands.
fn generated(seed: u64, validation: &str) -> Experiment {
    Experiment::parse(&generated_text(seed, validation), "gen.toml", None).unwrap()
}

/// [`generated`]'s file.
fn generated_text(seed: u64, validation: &str) -> String {
    format!(
        r#"
name = "gen"
seed = {seed}
[brain]
dims = [12, 12, 1]
[ga]
population = 8
islands = 2
migration_interval = 2
validate_top = 3
[[module]]
name = "avoid_obstacle"
inputs = "ir"
fitness = "avoid_obstacle"
[[module.stage]]
name = "straight"
world = "corridor-straight.world"
start = {{ kind = "fixed", poses = [[500, 860, 90]], jitter_mm = 10, jitter_deg = 15 }}
steps = 30
trials = 1
target = 0.9
max_generations = 2
[[module.stage]]
name = "family"
generate = {{ kinds = ["room", "corridor", "maze"], count = 3, every = 2 }}
start = {{ kind = "random", region = [60, 60, 940, 940] }}
steps = 30
trials = 3
target = 0.9
max_generations = 5
{validation}
"#
    )
}

/// Feeds every pending job of the current round `f(job)` and advances.
fn feed(e: &mut Engine, f: impl Fn(&cambrain_core::engine::Job) -> f64) -> Advance {
    for j in e.pending() {
        assert!(e.record(j.module, j.stage, j.generation, j.index, f(&j)));
    }
    e.advance()
}

fn names(e: &Engine) -> Vec<String> {
    e.task().worlds.iter().map(|w| w.name.clone()).collect()
}

#[test]
fn every_genome_of_a_generation_meets_the_same_arenas_and_poses() {
    let mut e = Engine::new(generated(3, ""), "r");
    feed(&mut e, |_| 0.0);
    feed(&mut e, |_| 0.0);
    assert_eq!(e.checkpoint().stage, 1, "on to the generated family");
    let mut seen = Vec::new();
    for g in 0..4 {
        let jobs = e.pending();
        assert_eq!(jobs.len(), 8);
        assert!(
            jobs.iter().all(|j| j.seed == jobs[0].seed),
            "one evaluation seed for the generation"
        );
        // Fair to the bit: a genome scored as genome 0 or as genome 7 scores the same.
        let (a, b) = (&jobs[0], &jobs[7]);
        let fa = evaluate(e.brain(), &a.chromosome, e.task(), a.seed).unwrap().fitness;
        let fa7 = evaluate(e.brain(), &a.chromosome, e.task(), b.seed).unwrap().fitness;
        assert_eq!(fa.to_bits(), fa7.to_bits());
        let w = names(&e);
        assert_eq!(w.len(), 3);
        assert!(w[0].starts_with("room-") && w[1].starts_with("corridor-") && w[2].starts_with("maze-"));
        seen.push((w, jobs[0].seed));
        assert_eq!(e.checkpoint().generation, g);
        feed(&mut e, |_| 0.0);
    }
    // Arenas are redrawn every 2 generations; start poses every generation.
    assert_eq!(seen[0].0, seen[1].0);
    assert_ne!(seen[1].0, seen[2].0);
    assert_eq!(seen[2].0, seen[3].0);
    assert!(seen.windows(2).all(|w| w[0].1 != w[1].1));
    // The same run seed draws the same arenas; another seed, others.
    let mut again = Engine::new(generated(3, ""), "r");
    feed(&mut again, |_| 0.0);
    feed(&mut again, |_| 0.0);
    assert_eq!(names(&again), seen[0].0);
    let mut other = Engine::new(generated(4, ""), "r");
    feed(&mut other, |_| 0.0);
    feed(&mut other, |_| 0.0);
    assert_ne!(names(&other), seen[0].0);
}

#[test]
fn a_target_counts_only_after_validation_confirms_it() {
    let mut e = Engine::new(generated(3, "validation_trials = 7"), "r");
    // Generation 0 of the first stage: genome 5 scores above the target on
    // its training trials.
    let adv = feed(&mut e, |j| if j.index == 5 { 0.95 } else { 0.1 });
    assert!(matches!(adv, Advance::Generation(ref r) if r.best == 0.95 && r.validation.is_none()));
    // So its best candidates are re-evaluated on the validation trials.
    let jobs = e.pending();
    assert_eq!(jobs.len(), 3, "validate_top");
    assert!(jobs.iter().all(|j| j.generation == VALIDATION_ROUND));
    assert_eq!(
        jobs[0].chromosome,
        Engine::new(generated(3, "validation_trials = 7"), "r").pending()[5].chromosome
    );
    assert_eq!(
        e.task().trials,
        20,
        "the straight stage's default: twice its trials, at least 20"
    );
    // There it falls short: the stage goes on, generation 1.
    let adv = feed(&mut e, |_| 0.5);
    assert!(matches!(adv, Advance::Generation(ref r) if r.validation == Some(0.5) && r.generation == 0));
    assert_eq!((e.checkpoint().stage, e.checkpoint().generation), (0, 1));
    assert_eq!(e.task().trials, 1);
    assert_eq!(e.pending().len(), 8);
    // Generation 1 crosses again, and validation confirms it: next stage.
    feed(&mut e, |j| if j.index == 2 { 0.92 } else { 0.1 });
    feed(&mut e, |j| if j.index == 0 { 0.91 } else { 0.2 });
    assert_eq!((e.checkpoint().stage, e.checkpoint().generation), (1, 0));
    assert_eq!(e.checkpoint().stage_results[0].validation, Some(0.91));
    // The generated stage's validation arenas are fixed and not the
    // training ones.
    let training = names(&e);
    feed(&mut e, |j| if j.index == 1 { 0.99 } else { 0.0 });
    assert_eq!(e.task().trials, 7);
    let validation = names(&e);
    assert!(
        validation.iter().all(|v| !training.contains(v)),
        "{validation:?} {training:?}"
    );
    feed(&mut e, |_| 0.0);
    feed(&mut e, |j| if j.index == 1 { 0.99 } else { 0.0 });
    assert_eq!(names(&e), validation);
}

#[test]
fn the_champion_is_the_best_on_validation_not_on_training() {
    let mut e = Engine::new(generated(3, ""), "r");
    feed(&mut e, |_| 0.0);
    feed(&mut e, |_| 0.0);
    for _ in 0..4 {
        feed(&mut e, |j| j.index as f64 / 100.0);
    }
    // The last generation of the last stage: genome 7 is best on training,
    // and the candidates go to validation (the best of each island first).
    feed(&mut e, |j| j.index as f64 / 100.0);
    let jobs = e.pending();
    assert_eq!(jobs.len(), 3);
    let population: Vec<_> = {
        let cp = e.checkpoint();
        match &cp.phase {
            cambrain_core::engine::Phase::Validate { candidates, .. } => candidates.clone(),
            other => panic!("not validating: {other:?}"),
        }
    };
    assert_eq!(population, vec![7, 6, 3], "islands 0..4 and 4..8: 7 and 3, then 6");
    // Candidate 2 (genome 3, third on training) is best on validation.
    let champion = jobs[2].chromosome.clone();
    let adv = feed(&mut e, |j| [0.3, 0.2, 0.6][j.index]);
    let Advance::Finished(_, artifact, summary) = adv else {
        panic!("not finished")
    };
    assert_eq!(artifact.chromosome().unwrap(), champion);
    let v = artifact.validation.as_ref().expect("validation figures");
    assert_eq!(v.trials, 20);
    assert_eq!(v.candidates, vec![(0.03, 0.6), (0.07, 0.3), (0.06, 0.2)]);
    assert_eq!(v.worlds.len(), 3);
    assert_eq!(summary.modules["avoid_obstacle"].fitness, 0.6);
}

/// `min_generations`: a stage whose best crosses its target sooner goes on
/// breeding, with no validation round, until that many generations have
/// run; from then on the target counts as before.
#[test]
fn a_target_counts_only_from_min_generations_on() {
    let mut e = Engine::new(generated(3, "min_generations = 3"), "r");
    feed(&mut e, |_| 0.0);
    feed(&mut e, |_| 0.0);
    assert_eq!(e.checkpoint().stage, 1, "on to the generated family");
    // Generations 0 and 1 cross the target on training: no validation.
    for g in 0..2 {
        let adv = feed(&mut e, |j| if j.index == 4 { 0.99 } else { 0.1 });
        assert!(matches!(adv, Advance::Generation(ref r) if r.best == 0.99 && r.validation.is_none()));
        assert_eq!((e.checkpoint().stage, e.checkpoint().generation), (1, g + 1));
        assert!(
            e.pending().iter().all(|j| j.generation == g + 1),
            "training, not validating"
        );
    }
    // Generation 2, the third: the crossing is validated, and holds.
    feed(&mut e, |j| if j.index == 4 { 0.99 } else { 0.1 });
    let jobs = e.pending();
    assert_eq!(jobs.len(), 3, "validate_top");
    assert!(jobs.iter().all(|j| j.generation == 2 | VALIDATION_ROUND));
    let adv = feed(&mut e, |_| 0.95);
    let Advance::Finished(_, artifact, _) = adv else {
        panic!("not finished")
    };
    assert_eq!(artifact.stages[1].generations, 3);
    // Without it the same run validates, and ends, at the first crossing.
    let mut e = Engine::new(generated(3, ""), "r");
    feed(&mut e, |_| 0.0);
    feed(&mut e, |_| 0.0);
    feed(&mut e, |j| if j.index == 4 { 0.99 } else { 0.1 });
    assert!(e.pending().iter().all(|j| j.generation == VALIDATION_ROUND));
    let Advance::Finished(_, artifact, _) = feed(&mut e, |_| 0.95) else {
        panic!("not finished")
    };
    assert_eq!(artifact.stages[1].generations, 1);
    // More than max_generations is refused, naming the key.
    let msg = Experiment::parse(&generated_text(3, "min_generations = 6"), "gen.toml", None)
        .expect_err("refused")
        .to_string();
    assert!(
        msg.contains("module[0].stage[1].min_generations") && msg.contains("at most max_generations (5)"),
        "{msg}"
    );
}

/// `validation_arenas` and `validation_fitness`: the validation rounds
/// (and so the champion's choice) run on more fixed arenas, the first of
/// them the default's, and score by their own fitness; training keeps the
/// stage's arenas and fitness.
#[test]
fn validation_can_score_by_its_own_fitness_on_more_arenas() {
    use cambrain_eval::Fitness;
    let more = "validation_arenas = 7\nvalidation_fitness = \"avoid_obstacle_cautious\"";
    let to_validation = |e: &mut Engine| {
        feed(e, |_| 0.0);
        feed(e, |_| 0.0);
        for _ in 0..4 {
            feed(e, |j| j.index as f64 / 100.0);
            assert_eq!(e.task().fitness, Fitness::AvoidObstacle, "training");
            assert_eq!(e.task().worlds.len(), 3, "training");
        }
        feed(e, |j| j.index as f64 / 100.0);
        assert!(e.pending().iter().all(|j| j.generation & VALIDATION_ROUND != 0));
    };
    let (mut plain, mut wide) = (Engine::new(generated(3, ""), "r"), Engine::new(generated(3, more), "r"));
    to_validation(&mut plain);
    to_validation(&mut wide);
    assert_eq!(plain.task().fitness, Fitness::AvoidObstacle);
    assert_eq!(wide.task().fitness, Fitness::AvoidObstacleCautious);
    let (p, w) = (names(&plain), names(&wide));
    assert_eq!((p.len(), w.len()), (3, 7));
    assert_eq!(w[..3], p[..], "the first three are the default's");
    assert!(w[3..].iter().all(|n| !p.contains(n)));
    assert_eq!(plain.task().trials, wide.task().trials);
    let Advance::Finished(_, artifact, _) = feed(&mut wide, |j| [0.3, 0.2, 0.6][j.index]) else {
        panic!("not finished")
    };
    assert_eq!(artifact.validation.expect("validation figures").worlds, w);
}

#[test]
fn islands_and_generated_arenas_give_the_same_summary_for_1_and_3_evaluators_and_after_restarts() {
    let run = |threads| {
        let mut e = Engine::new(generated(8, ""), "r");
        summary_of(run_local(&mut e, threads, |_, _| {}).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(3));
    for stop_after in [2usize, 4, 7] {
        let mut e = Engine::new(generated(8, ""), "r");
        let mut rounds = 0;
        let mut saved = None;
        let _ = run_local(&mut e, 2, |eng, _| {
            rounds += 1;
            if rounds == stop_after {
                saved = Some(serde_json::to_string(eng.checkpoint()).unwrap());
            }
        });
        let cp: Checkpoint = serde_json::from_str(&saved.unwrap()).unwrap();
        let mut resumed = Engine::restore(generated(8, ""), cp).unwrap();
        assert_eq!(
            summary_of(run_local(&mut resumed, 1, |_, _| {}).unwrap()),
            one,
            "after {stop_after}"
        );
    }
}

#[test]
fn a_checkpoint_is_refused_under_another_seed_or_other_settings() {
    let e = Engine::new(quick(5), "r");
    let cp = e.checkpoint().clone();
    let err = Engine::restore(quick(6), cp.clone()).unwrap_err();
    assert!(
        err.contains("seed 5") && err.contains("not 6") && err.contains("--seed 5"),
        "{err}"
    );
    let other = quick(5).with_spec(|s| s.ga.population = 9).unwrap();
    let err = Engine::restore(other, cp.clone()).unwrap_err();
    assert!(err.contains("other settings"), "{err}");
    assert!(Engine::restore(quick(5), cp.clone()).is_ok());
    // A checkpoint from before these fields existed still restores.
    let mut old = cp;
    old.seed = None;
    old.settings = None;
    assert!(Engine::restore(quick(6), old).is_ok());
}

/// Runs `e` for up to `rounds` rounds with a made-up fitness.
fn drive(mut e: Engine, rounds: usize) {
    for _ in 0..rounds {
        if e.checkpoint().done {
            return;
        }
        let jobs = e.pending();
        for j in &jobs {
            e.record(j.module, j.stage, j.generation, j.index, (j.index % 7) as f64 / 7.0);
        }
        if let Advance::Finished(..) = e.advance() {
            return;
        }
    }
}

#[test]
fn a_hand_edited_checkpoint_is_refused_or_runs_but_never_panics() {
    let mut e = Engine::new(quick(5), "r");
    drive(e.clone(), 0);
    for _ in 0..2 {
        let jobs = e.pending();
        for j in &jobs {
            e.record(j.module, j.stage, j.generation, j.index, 0.5);
        }
        e.advance();
    }
    let good = serde_json::to_value(e.checkpoint()).unwrap();
    let genome = good["population"][0].as_str().unwrap().to_string();
    let values: Vec<(&str, serde_json::Value)> = vec![
        ("module", 1.into()),
        ("module", 2.into()),
        ("module", 99.into()),
        ("module", u32::MAX.into()),
        ("stage", 1.into()),
        ("stage", 2.into()),
        ("stage", 99.into()),
        ("generation", 2.into()),
        ("generation", 50.into()),
        ("generation", u32::MAX.into()),
        ("generation", (VALIDATION_ROUND | 1).into()),
        ("population", serde_json::json!([])),
        ("population", serde_json::json!([genome.clone()])),
        ("population", serde_json::json!([&genome[..10]])),
        ("population", serde_json::json!(["zz"])),
        ("population", serde_json::json!(["é0"])),
        ("fitness", serde_json::json!([])),
        ("fitness", serde_json::json!([null])),
        ("fitness", serde_json::json!(vec![Some(u64::MAX); 8])),
        ("fitness", serde_json::json!(vec![Some(f64::NAN.to_bits()); 8])),
        ("history", "".into()),
        ("history", "zz".into()),
        ("history", "é".repeat(32).into()),
        ("settings", "é".repeat(20).into()),
        ("evaluations", u64::MAX.into()),
        (
            "phase",
            serde_json::json!({"kind": "validate", "candidates": [99], "training": []}),
        ),
        (
            "phase",
            serde_json::json!({"kind": "validate", "candidates": [], "training": [0, 0, 0, 0, 0, 0, 0, 0]}),
        ),
        ("stage_results", serde_json::json!([])),
        ("done", true.into()),
        (
            "finished",
            serde_json::json!({"avoid_obstacle": {"champion_hash": "x", "fitness": 0.5}}),
        ),
    ];
    let (mut refused, mut ran) = (0, 0);
    for (field, v) in values {
        let mut cp = good.clone();
        cp[field] = v.clone();
        let Ok(cp) = serde_json::from_value::<Checkpoint>(cp) else {
            refused += 1;
            continue;
        };
        let outcome = std::panic::catch_unwind(|| match Engine::restore(quick(5), cp) {
            Ok(e) => {
                drive(e, 12);
                true
            }
            Err(_) => false,
        });
        match outcome {
            Ok(true) => ran += 1,
            Ok(false) => refused += 1,
            Err(_) => panic!("{field} = {v}: the engine panicked"),
        }
    }
    assert!(refused > 10 && ran > 0, "{refused} refused, {ran} ran");
}

/// Two modules on the same brain and inputs, one stage each; the second
/// starts from the first's final population when `start_from` is set.
fn chained(start_from: &str) -> Experiment {
    let stage = r#"
[[module.stage]]
name = "arena"
world = "obstacle-arena.world"
start = { kind = "random", region = [60, 60, 940, 940] }
steps = 20
trials = 1
target = 0.99
max_generations = 2
"#;
    let text = format!(
        r#"
name = "chained"
seed = 9
[brain]
dims = [12, 12, 1]
[ga]
population = 8
[[module]]
name = "first"
inputs = "ir"
fitness = "avoid_obstacle"
{stage}
[[module]]
name = "second"
inputs = "ir"
fitness = "avoid_obstacle"
{start_from}
{stage}
"#
    );
    Experiment::parse(&text, "chained.toml", None).unwrap()
}

/// Runs module 0 to its end, every genome scoring its index / 100; returns
/// its last training generation's genomes and module 1's first.
fn across_modules(exp: Experiment) -> (Vec<cambrain_brain::Chromosome>, Vec<cambrain_brain::Chromosome>) {
    let mut e = Engine::new(exp, "r");
    let mut last = Vec::new();
    while e.checkpoint().module == 0 {
        let jobs = e.pending();
        if jobs[0].generation & VALIDATION_ROUND == 0 {
            last = jobs.iter().map(|j| j.chromosome.clone()).collect();
        }
        feed(&mut e, |j| j.index as f64 / 100.0);
    }
    (last, e.pending().into_iter().map(|j| j.chromosome).collect())
}

#[test]
fn a_module_that_starts_from_another_begins_with_its_best_genomes() {
    let (last, next) = across_modules(chained(r#"start_from = "first""#));
    assert_eq!(next.len(), 8);
    // The best fifth (2 of 8: genomes 7 and 6), then mutated copies of them.
    assert_eq!(next[0], last[7]);
    assert_eq!(next[1], last[6]);
    assert!(next[2..].iter().all(|c| !last.contains(c)), "the rest are mutants");
    // Without it the second module starts from random genomes.
    let (last, next) = across_modules(chained(""));
    assert!(next.iter().all(|c| !last.contains(c)));
}

#[test]
fn a_module_may_have_a_population_of_its_own() {
    let own = "[module.ga]\npopulation = 6\nislands = 2";
    let (last, next) = across_modules(chained(own));
    assert_eq!(
        (last.len(), next.len()),
        (8, 6),
        "the first module's 8, the second's own 6"
    );
    // A restart inside either module gives the uninterrupted run's summary.
    let reference = summary_of(run_local(&mut Engine::new(chained(own), "r"), 2, |_, _| {}).unwrap());
    let mut sizes = Vec::new();
    for stop_after in 1..=5usize {
        let mut e = Engine::new(chained(own), "r");
        let (mut generations, mut saved) = (0, None);
        let _ = run_local(&mut e, 2, |eng, _| {
            generations += 1;
            if generations == stop_after {
                saved = Some(eng.checkpoint().clone());
            }
        });
        let cp = saved.unwrap();
        sizes.push(cp.population.len());
        if stop_after == 4 {
            // A checkpoint whose population does not fit its module is refused.
            let mut wrong = cp.clone();
            wrong.population = Genomes::new(cp.population.iter().take(5).map(<[u8]>::to_vec).collect());
            let err = Engine::restore(chained(own), wrong).unwrap_err();
            assert!(err.contains("5 genomes") && err.contains("\"second\" is 6"), "{err}");
        }
        let mut resumed = Engine::restore(chained(own), cp).unwrap();
        let summary = summary_of(run_local(&mut resumed, 1, |_, _| {}).unwrap());
        assert_eq!(summary, reference, "restart after generation {stop_after}");
    }
    assert!(
        sizes.contains(&8) && sizes.contains(&6),
        "checkpoints in both modules: {sizes:?}"
    );
    // A module that starts from another takes over its population, so the
    // sizes must agree.
    let text = toml::to_string(chained(own).spec()).unwrap();
    let text = text.replacen("name = \"second\"\n", "name = \"second\"\nstart_from = \"first\"\n", 1);
    let e = Experiment::parse(&text, "chained.toml", None).unwrap_err().to_string();
    assert!(
        e.contains("module[1].start_from") && e.contains("population of 8 in 1") && e.contains("6 in 2"),
        "{e}"
    );
}

#[test]
fn start_from_must_name_an_earlier_module_with_the_same_brain() {
    let text = toml::to_string(chained("").spec()).unwrap();
    let err = |t: &str| Experiment::parse(t, "chained.toml", None).unwrap_err().to_string();
    let later = text.replacen("name = \"first\"\n", "name = \"first\"\nstart_from = \"second\"\n", 1);
    let e = err(&later);
    assert!(
        e.contains("module[0].start_from") && e.contains("not an earlier module"),
        "{e}"
    );
    let other = text.replacen(
        "name = \"second\"\ninputs = \"ir\"\n",
        "name = \"second\"\ninputs = \"light\"\nstart_from = \"first\"\n",
        1,
    );
    let e = err(&other);
    assert!(e.contains("module[1].start_from") && e.contains("do not fit"), "{e}");
    // A third module may start from the second, not skip it to the first.
    let third = |from: &str| {
        let mut spec = chained(r#"start_from = "first""#).spec().clone();
        let mut m = spec.modules[1].clone();
        m.name = "third".into();
        m.start_from = Some(from.into());
        spec.modules.push(m);
        toml::to_string(&spec).unwrap()
    };
    assert!(Experiment::parse(&third("second"), "chained.toml", None).is_ok());
    let e = err(&third("first"));
    assert!(e.contains("module[2].start_from") && e.contains("just before"), "{e}");
}

#[test]
fn a_stage_can_score_with_its_own_fitness() {
    let text = toml::to_string(chained("").spec()).unwrap();
    let over = text.replacen(
        "name = \"arena\"\n",
        "name = \"arena\"\nfitness = \"follow_light\"\n",
        1,
    );
    let exp = Experiment::parse(&over, "chained.toml", None).unwrap();
    assert_eq!(
        exp.modules()[0].stages[0].task.fitness,
        cambrain_eval::Fitness::FollowLight
    );
    assert_eq!(
        exp.modules()[1].stages[0].task.fitness,
        cambrain_eval::Fitness::AvoidObstacle
    );
    let e = Experiment::parse(
        &text.replacen("name = \"arena\"\n", "name = \"arena\"\nfitness = \"speed\"\n", 1),
        "chained.toml",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("speed"), "{e}");
}

#[test]
fn a_module_started_from_another_gives_the_same_summary_for_1_and_3_evaluators_and_after_restarts() {
    let exp = || chained(r#"start_from = "first""#);
    let reference = summary_of(run_local(&mut Engine::new(exp(), "r"), 1, |_, _| {}).unwrap());
    assert_eq!(
        reference,
        summary_of(run_local(&mut Engine::new(exp(), "r"), 3, |_, _| {}).unwrap())
    );
    // Every checkpoint, those on either side of the module change included.
    let mut saved = Vec::new();
    let _ = run_local(&mut Engine::new(exp(), "r"), 2, |eng, _| {
        saved.push(serde_json::to_string(eng.checkpoint()).unwrap());
    });
    assert!(saved.len() >= 4, "{} checkpoints", saved.len());
    for (k, text) in saved.iter().enumerate() {
        let cp: Checkpoint = serde_json::from_str(text).unwrap();
        if cp.done {
            continue; // the last: the run is over, nothing to resume
        }
        let mut resumed = Engine::restore(exp(), cp).unwrap();
        let summary = summary_of(run_local(&mut resumed, 1, |_, _| {}).unwrap());
        assert_eq!(summary, reference, "restart from checkpoint {k}");
    }
    assert_ne!(
        reference,
        summary_of(run_local(&mut Engine::new(chained(""), "r"), 1, |_, _| {}).unwrap())
    );
}

#[test]
fn rounds_with_equal_task_keys_have_equal_tasks() {
    use cambrain_eval::spec::TaskSpec;
    let mut e = Engine::new(generated(3, ""), "r");
    // Stage 0 clears its target at once (a validation round); stage 1
    // trains through three epochs of its family (every 2 generations), then
    // clears its target and validates.
    let mut seen = Vec::new();
    while !e.done() {
        let task = TaskSpec::of(e.brain(), e.task()).hash();
        // The task in hand, kept from round to round while its key stays,
        // is the one a fresh engine makes for this round.
        let fresh = Engine::restore(generated(3, ""), e.checkpoint().clone()).unwrap();
        assert_eq!(
            task,
            TaskSpec::of(fresh.brain(), fresh.task()).hash(),
            "{:?}",
            e.task_key()
        );
        seen.push((e.task_key(), task));
        feed(&mut e, |j| {
            let train = j.generation & VALIDATION_ROUND == 0;
            if j.stage == 1 && train && j.generation < 4 {
                0.0
            } else {
                0.95
            }
        });
        assert!(seen.len() < 50, "the run ends");
    }
    for (i, a) in seen.iter().enumerate() {
        for b in &seen[i + 1..] {
            if a.0 == b.0 {
                assert_eq!(a.1, b.1, "equal keys {:?}, different tasks", a.0);
            }
        }
    }
    let keys: std::collections::BTreeSet<String> = seen.iter().map(|s| format!("{:?}", s.0)).collect();
    let tasks: std::collections::BTreeSet<[u8; 32]> = seen.iter().map(|s| s.1).collect();
    assert!(seen.iter().any(|s| s.0.validation) && seen.iter().any(|s| s.0.epoch == 2));
    assert_eq!(keys.len(), tasks.len(), "every key of this run has a task of its own");
}

#[test]
fn a_checkpoint_writes_its_genomes_as_hex_and_reads_them_back() {
    let mut e = Engine::new(quick(5), "r");
    feed(&mut e, |_| 0.5);
    let json = serde_json::to_value(e.checkpoint()).unwrap();
    let mut jobs = e.pending();
    jobs.sort_by_key(|j| j.index);
    assert_eq!(jobs.len(), 8);
    let hexed: Vec<String> = jobs
        .iter()
        .map(|j| cambrain_protocol::hex_bytes(j.chromosome.segments()))
        .collect();
    assert_eq!(json["population"], serde_json::json!(hexed));
    let back: Checkpoint = serde_json::from_value(json.clone()).unwrap();
    assert_eq!(&back, e.checkpoint());
    let mut bad = json;
    bad["population"][3] = "0g".into();
    let err = serde_json::from_value::<Checkpoint>(bad).unwrap_err().to_string();
    assert!(err.contains("genome 3 is not hex"), "{err}");
}

/// [`generated`] with parents chosen by lexicase over the family's 3 trials.
fn lexicase(seed: u64) -> Experiment {
    selecting(seed, Selection::Lexicase)
}

/// [`generated`] with parents chosen by `how`.
fn selecting(seed: u64, how: Selection) -> Experiment {
    generated(seed, "").with_spec(|s| s.ga.selection = how).unwrap()
}

/// Runs `exp` on this thread, recording the first half of every round's
/// results, then the rest; returns the summary and the checkpoint JSON taken
/// between the halves of every round.
fn halves(exp: Experiment) -> (Summary, Vec<String>) {
    let mut e = Engine::new(exp, "r");
    let mut saved = Vec::new();
    loop {
        let jobs = e.pending();
        let evals: Vec<_> = jobs
            .iter()
            .map(|j| evaluate(e.brain(), &j.chromosome, e.task(), j.seed).unwrap())
            .collect();
        for (k, (j, ev)) in jobs.iter().zip(&evals).enumerate() {
            if k == jobs.len() / 2 {
                saved.push(serde_json::to_string(e.checkpoint()).unwrap());
            }
            assert!(e.record_trials(j.module, j.stage, j.generation, j.index, ev.fitness, &ev.trial_scores()));
        }
        if let Advance::Finished(_, _, s) = e.advance() {
            return (s, saved);
        }
    }
}

/// Lexicase and diversity selection, which breed from every genome's trial
/// scores: the same summary on 1 and 3 evaluators and after a restart from
/// any checkpoint, even one taken halfway through a round.
#[test]
fn selection_by_trial_scores_gives_the_same_summary_for_1_and_3_evaluators_and_after_restarts_mid_generation() {
    let run = |exp: Experiment, threads| summary_of(run_local(&mut Engine::new(exp, "r"), threads, |_, _| {}).unwrap());
    let tournaments = run(generated(8, ""), 1);
    for how in [Selection::Lexicase, Selection::Diversity] {
        let one = run(selecting(8, how), 1);
        assert_eq!(one, run(selecting(8, how), 3), "{how:?}");
        assert_ne!(one, tournaments, "{how:?} chose other parents than tournaments");
        let (same, saved) = halves(selecting(8, how));
        assert_eq!(same, one, "{how:?}");
        // Checkpoints taken halfway through a training round hold the trial
        // scores so far, and resume to the same run.
        let mut with_trials = 0;
        for (k, text) in saved.iter().enumerate() {
            let cp: Checkpoint = serde_json::from_str(text).unwrap();
            with_trials += cp.trials.iter().any(|t| !t.is_empty()) as usize;
            let mut resumed = Engine::restore(selecting(8, how), cp).unwrap();
            assert_eq!(
                summary_of(run_local(&mut resumed, 2, |_, _| {}).unwrap()),
                one,
                "{how:?}: restart from checkpoint {k}"
            );
        }
        assert!(with_trials >= 3, "{how:?}: {with_trials} checkpoints hold trial scores");
    }
    // Tournaments keep no trial scores: their checkpoints are as before.
    let (_, plain) = halves(generated(8, ""));
    assert!(plain.iter().all(|t| !t.contains("\"trials\"")));
}

#[test]
fn a_lexicase_round_takes_a_fitness_only_with_trial_scores_that_fit_it() {
    let mut e = Engine::new(lexicase(3), "r");
    let j = e.pending().remove(0);
    let f = evaluate(e.brain(), &j.chromosome, e.task(), j.seed).unwrap();
    let (m, s, g, i) = (j.module, j.stage, j.generation, j.index);
    assert!(!e.record(m, s, g, i, f.fitness), "no trial scores");
    assert!(
        !e.record_trials(m, s, g, i, f.fitness, &[f.fitness, f.fitness]),
        "one trial in this stage, not two"
    );
    assert!(
        !e.record_trials(m, s, g, i, f.fitness + 0.5, &f.trial_scores()),
        "not their mean"
    );
    assert!(!e.record_trials(m, s, g, i, f64::NAN, &[f64::NAN]));
    assert!(e.record_trials(m, s, g, i, f.fitness, &f.trial_scores()));
    // A hand-edited checkpoint whose trial scores do not fit is refused,
    // and says why.
    let mut cp = e.checkpoint().clone();
    cp.trials[i] = vec![(f.fitness + 1.0).to_bits()];
    let err = Engine::restore(lexicase(3), cp.clone()).unwrap_err();
    assert!(err.contains("trial scores"), "{err}");
    cp.trials.pop();
    assert!(Engine::restore(lexicase(3), cp).is_err());
    assert!(Engine::restore(lexicase(3), e.checkpoint().clone()).is_ok());
}
