//! How often can a hand-written controller find a lamp it cannot see yet?
//!
//! The light sensors see a lamp only within 250 mm, so from a start farther
//! away a light-follower must search. This runs a few hand-written searchers
//! on the *tuning* lamp arenas (generated from training-space seeds
//! 2^63 + 801 ..), never the test ones, with the study's trial rules (random
//! start poses at least 250 mm from the lamp, 1000 steps), and prints each
//! one's reach rate and collisions on the way.
//!
//! `cargo run --release -p cambrain-eval --example search -- [ARENAS] [TRIALS] [ARTIFACT.json...]`
//!
//! Artifacts (evolved Following Light modules) are measured the same way,
//! after the hand-written controllers.

use std::sync::Arc;

use cambrain_eval::artifact::Artifact;
use cambrain_eval::generate::{generate, ArenaKind, TRAINING_SEED_BIT};
use cambrain_eval::{
    run_trials, BrainDriver, Braitenberg, Driver, Evaluation, Fitness, Metrics, ModuleInputs, StartPoses, Task,
};
use cambrain_khepera::SensorReadings;
use rand_pcg::Pcg64Mcg;

/// Obstacle reflexes as the Braitenberg baseline's, then, with no lamp in
/// sight, drive at `(left, right)`; with a lamp in sight turn towards it.
struct Searcher {
    dark: (i32, i32),
}

fn avoid(s: &SensorReadings) -> Option<(i32, i32)> {
    let ir = |i: usize| s.ir[i] as i32;
    let left = ir(0) + 2 * ir(1) + 3 * ir(2);
    let right = ir(5) + 2 * ir(4) + 3 * ir(3);
    if s.ir[1..=4].iter().any(|&v| v > 300) {
        return Some(if left >= right { (6, -6) } else { (-6, 6) });
    }
    if left + right > 60 {
        let turn = ((left - right) / 150).clamp(-6, 6);
        return Some((8 + turn, 8 - turn));
    }
    None
}

impl Driver for Searcher {
    fn start_trial(&mut self, _: &mut Pcg64Mcg) {}
    fn drive(&mut self, s: &SensorReadings, _: &mut Pcg64Mcg) -> (i32, i32) {
        if let Some(v) = avoid(s) {
            return v;
        }
        let bright = |r: std::ops::Range<usize>| r.map(|i| 500 - s.light[i] as i32).max().unwrap_or(0).max(0);
        let (bl, br) = (bright(0..3), bright(3..6));
        let back = bright(6..8);
        if bl + br < 40 {
            if back >= 40 {
                return (6, -6);
            }
            return self.dark;
        }
        let turn = ((bl - br) / 40).clamp(-6, 6);
        (8 - turn, 8 + turn)
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let arenas: u64 = args.next().map(|a| a.parse().expect("a count")).unwrap_or(9);
    let trials: u32 = args.next().map(|a| a.parse().expect("a count")).unwrap_or(10);
    let worlds: Vec<_> = (0..arenas)
        .map(|i| Arc::new(generate(ArenaKind::Lamp, TRAINING_SEED_BIT + 801 + i)))
        .collect();
    let mut drivers: Vec<(String, Box<dyn Driver>)> = vec![("braitenberg".into(), Box::new(Braitenberg::FollowLight))];
    for dark in [(8, 6), (9, 8), (10, 10), (10, 9)] {
        drivers.push((format!("search {dark:?}"), Box::new(Searcher { dark })));
    }
    for path in args {
        let a = Artifact::load(std::path::Path::new(&path)).expect("an artifact");
        let c = a.chromosome().expect("its chromosome");
        let d = BrainDriver::new(&a.brain, &c, a.inputs, true).expect("a brain");
        drivers.push((path, Box::new(d)));
    }
    for (name, d) in drivers.iter_mut() {
        let mut all = Evaluation::default();
        for (i, w) in worlds.iter().enumerate() {
            let task = Task {
                worlds: vec![w.clone()],
                starts: StartPoses::Random {
                    region: [60.0, 60.0, 940.0, 940.0],
                    away_from_lamp_mm: 250.0,
                },
                inputs: ModuleInputs::LightAndIr,
                fitness: Fitness::ReachLight,
                steps: 1000,
                trials,
                noise: true,
            };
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
