//! How often can a hand-written controller find a lamp it cannot see yet?
//!
//! The light sensors see a lamp only within 250 mm, so from a start farther
//! away a light-follower must search. This runs the hand-written baselines
//! on the *tuning* lamp arenas (generated from training-space seeds
//! 2^63 + 801 ..), never the test ones, with the study's trial rules (random
//! start poses at least 250 mm from the lamp, 1000 steps), and prints each
//! one's reach rate and collisions on the way.
//!
//! `cargo run --release -p cambrain-eval --example search -- [ARENAS] [TRIALS] [ARTIFACT.json...]`
//!
//! Artifacts (evolved Following Light modules) are measured the same way,
//! after the two hand-written baselines (`Braitenberg::FollowLight`, which
//! circles when it sees no lamp, and `FollowLightStraight`, which drives
//! straight).

use std::sync::Arc;

use cambrain_eval::artifact::Artifact;
use cambrain_eval::generate::{generate, ArenaKind, TRAINING_SEED_BIT};
use cambrain_eval::{run_trials, Braitenberg, Driver, Evaluation, Metrics, Task};

fn main() {
    let mut args = std::env::args().skip(1);
    let arenas: u64 = args.next().map(|a| a.parse().expect("a count")).unwrap_or(9);
    let trials: u32 = args.next().map(|a| a.parse().expect("a count")).unwrap_or(10);
    let worlds: Vec<_> = (0..arenas)
        .map(|i| Arc::new(generate(ArenaKind::Lamp, TRAINING_SEED_BIT + 801 + i)))
        .collect();
    let mut drivers: Vec<(String, Box<dyn Driver>)> = vec![
        ("braitenberg".into(), Box::new(Braitenberg::FollowLight)),
        ("straight search".into(), Box::new(Braitenberg::FollowLightStraight)),
    ];
    for path in args {
        let a = Artifact::load(std::path::Path::new(&path)).expect("an artifact");
        let d = a.driver().expect("a brain");
        drivers.push((path, Box::new(d)));
    }
    for (name, d) in drivers.iter_mut() {
        let mut all = Evaluation::default();
        for (i, w) in worlds.iter().enumerate() {
            let task = Task::lamp_search(w.clone(), trials);
            all.trials.extend(
                run_trials(d.as_mut(), &task, 0x5eed_0000 + i as u64, false)
                    .expect("trials run")
                    .trials,
            );
        }
        let m = Metrics::of(&all, 1000);
        println!(
            "{name:>16}: reach {:5.1} %, collisions on the way {:5.2} %, mean steps to reach {:?}",
            100.0 * m.reach_rate,
            100.0 * m.collision_rate_before_reach,
            m.mean_steps_to_reach.map(|s| s.round())
        );
    }
}
