//! What the I/O encoding allows: an idealised rate-coded reflex, no CA.
//!
//! Both forward outputs spike at every CA step (the bias cell wired straight
//! to them); each side's IR sensors drive the opposite wheel's backward
//! output (a spike when any of them spikes). This is the simplest reflex a
//! grown network could implement with the spec's encoding (p = gain * IR /
//! 1023, K = 32, wheel = round(10 (n_fwd - n_bwd) / K)). It reports the
//! collision rate and speed in KSim worlds, per input gain.
//!
//! `cargo run --release -p cambrain-eval --example ideal -- WORLD...`

use std::sync::Arc;

use cambrain_eval::{run_trials, Driver, Fitness, ModuleInputs, StartPoses, Task};
use cambrain_khepera::{worldfile, SensorReadings};
use rand::Rng;
use rand_pcg::Pcg64Mcg;

struct Reflex {
    gain: f64,
}

impl Driver for Reflex {
    fn start_trial(&mut self, _: &mut Pcg64Mcg) {}
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Mcg) -> (i32, i32) {
        let p = |i: usize| (self.gain * s.ir[i] as f64 / 1023.0).min(1.0);
        let (mut bl, mut br) = (0, 0);
        for _ in 0..32 {
            // Sensors on the left and in front (0-4) slow the right wheel,
            // so the robot always turns right at a wall ahead; the right
            // side sensor (5) slows the left wheel.
            if (0..5).any(|i| rng.random::<f64>() < p(i)) {
                br += 1;
            }
            if rng.random::<f64>() < p(5) {
                bl += 1;
            }
        }
        let wheel = |b: i32| ((10.0 * (32 - b) as f64 / 32.0).round() as i32).clamp(-10, 10);
        (wheel(bl), wheel(br))
    }
}

fn main() {
    for path in std::env::args().skip(1) {
        let world = Arc::new(worldfile::load(std::path::Path::new(&path)).expect("a world file"));
        for gain in [1.0, 2.0, 4.0, 8.0] {
            let task = Task {
                world: world.clone(),
                starts: StartPoses::Random {
                    region: [60.0, 60.0, 940.0, 940.0],
                },
                inputs: ModuleInputs::Ir,
                fitness: Fitness::AvoidObstacle,
                steps: 1000,
                trials: 10,
                noise: true,
            };
            let e = run_trials(&mut Reflex { gain }, &task, 0, false).expect("trials run");
            let coll: u32 = e.trials.iter().map(|t| t.collisions).sum();
            let speed = e.trials.iter().map(|t| t.mean_speed).sum::<f64>() / 10.0;
            println!(
                "{path} gain {gain}: collisions {:.3}, speed {speed:.3}, fitness {:.3}",
                coll as f64 / 10000.0,
                e.fitness
            );
        }
    }
}
