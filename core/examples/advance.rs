//! The coordinator's decision at a generation's end, alone: how long the
//! engine takes to close a round of `POP` genomes (breeding the next one,
//! hexing it for the checkpoint) and list its jobs, without zenoh. The
//! bench's 64-worker figure (`cambrain bench --only null64`) pays this once
//! a generation on the coordinator's event loop.
//!
//! `cargo run --release -p cambrain-core --example advance -- [POP] [GENERATIONS]`
//! (defaults 4096 and 30, as the bench's experiment).
//!
//! `... --example advance -- paper` runs the shipped experiment's every round
//! instead, with made-up fitness that reaches no target (so every stage runs
//! to its cap, as in the main job), and gives the coordinator's decisions
//! of a whole default run.

use std::time::{Duration, Instant};

use cambrain_core::engine::Engine;
use cambrain_core::experiment::Experiment;

fn main() {
    if std::env::args().nth(1).as_deref() == Some("paper") {
        return paper();
    }
    let arg = |k: usize, default: usize| std::env::args().nth(k).and_then(|s| s.parse().ok()).unwrap_or(default);
    let (pop, gens) = (arg(1, 4096), arg(2, 30));
    let exp = Experiment::bench(pop, gens as u32 + 1, 10, 1);
    let mut engine = Engine::new(exp, "advance");
    let spent: Duration = (0..gens).map(|_| close_round(&mut engine)).sum();
    println!(
        "{pop} genomes: {:.2} ms a generation to advance and list the jobs ({gens} generations)",
        spent.as_secs_f64() * 1e3 / gens as f64
    );
}

fn paper() {
    let mut engine = Engine::new(Experiment::default_experiment(), "advance");
    let (mut spent, mut rounds) = (Duration::ZERO, 0);
    while !engine.done() {
        spent += close_round(&mut engine);
        rounds += 1;
    }
    println!(
        "the shipped experiment: {rounds} rounds, {:.1} ms to advance and list the jobs ({:.3} ms a round)",
        spent.as_secs_f64() * 1e3,
        spent.as_secs_f64() * 1e3 / rounds as f64
    );
}

/// Gives every genome of the current round a fitness, then closes the
/// round and lists the next one's jobs: how long the closing took.
fn close_round(engine: &mut Engine) -> Duration {
    let (m, s, g) = {
        let c = engine.checkpoint();
        (c.module, c.stage, engine.round())
    };
    for i in 0..engine.checkpoint().fitness.len() {
        // Any finite fitness with ties: the decision's cost does not depend
        // on the values, and these reach no stage's target.
        engine.record(m, s, g, i, (i % 7) as f64 * 0.01);
    }
    let start = Instant::now();
    engine.advance();
    std::hint::black_box(engine.pending());
    start.elapsed()
}
