//! Determinism of a run: the same experiment and seed give the same summary
//! whatever the number of evaluators, the order results arrive in, or a
//! restart from a checkpoint.

use cambrain_coordinator::engine::{Advance, Checkpoint, Engine, Summary};
use cambrain_coordinator::experiment::Experiment;
use cambrain_coordinator::local::run_local;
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
    assert_eq!(one.evaluations, 8 * (3 + 2 + 2));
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
    let mut other = quick(5);
    other.spec.name = "other".into();
    assert!(Engine::restore(other, e.checkpoint().clone())
        .unwrap_err()
        .contains("quick"));
}
