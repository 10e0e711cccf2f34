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
//!
//! `IDEAL_INVERTED=1` runs the same reflex with inverted single outputs
//! (`outputs = "inverted"`: wheel = 10 - 20 n / K, so spikes can reverse a
//! wheel); `IDEAL_LIGHT=1` runs light-seeking instead (each side's light
//! sensors slow their own wheel) and also reports how often a lamp is reached.

use std::sync::Arc;

use cambrain_brain::Pcg64Fast;
use cambrain_eval::{run_trials, Driver, Fitness, ModuleInputs, StartPoses, Task};
use cambrain_khepera::{worldfile, SensorReadings};
use rand::Rng;

struct Reflex {
    gain: f64,
}

/// The same for light: each side's light sensors slow the wheel on their own
/// side, so the robot turns towards the light (p = gain (500 - light) / 450).
struct Phototaxis {
    gain: f64,
}

impl Driver for Phototaxis {
    fn start_trial(&mut self, _: &mut Pcg64Fast) {}
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Fast) -> (i32, i32) {
        let p = |i: usize| (self.gain * (500.0 - s.light[i] as f64) / 450.0).clamp(0.0, 1.0);
        let (mut bl, mut br) = (0, 0);
        for _ in 0..32 {
            if (0..3).any(|i| rng.random::<f64>() < p(i)) {
                bl += 1;
            }
            if (3..6).any(|i| rng.random::<f64>() < p(i)) {
                br += 1;
            }
        }
        let wheel = |b: i32| ((10.0 * (32 - b) as f64 / 32.0).round() as i32).clamp(-10, 10);
        (wheel(bl), wheel(br))
    }
}

impl Driver for Reflex {
    fn start_trial(&mut self, _: &mut Pcg64Fast) {}
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Fast) -> (i32, i32) {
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

/// Inverted single outputs: a wheel runs at 10 - 20 n / K, so silence is
/// full speed ahead and spikes slow and then reverse it. Left sensors (0-2)
/// drive the right wheel's output, right sensors (3-5) the left one's.
struct Inverted {
    gain: f64,
}

impl Driver for Inverted {
    fn start_trial(&mut self, _: &mut Pcg64Fast) {}
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Fast) -> (i32, i32) {
        let p = |i: usize| (self.gain * s.ir[i] as f64 / 1023.0).min(1.0);
        let (mut nl, mut nr) = (0, 0);
        for _ in 0..32 {
            if (0..3).any(|i| rng.random::<f64>() < p(i)) {
                nr += 1;
            }
            if (3..6).any(|i| rng.random::<f64>() < p(i)) {
                nl += 1;
            }
        }
        let wheel = |n: i32| ((10.0 - 20.0 * n as f64 / 32.0).round() as i32).clamp(-10, 10);
        (wheel(nl), wheel(nr))
    }
}

fn main() {
    let light = std::env::var("IDEAL_LIGHT").is_ok();
    for path in std::env::args().skip(1) {
        let world = Arc::new(worldfile::load(std::path::Path::new(&path)).expect("a world file"));
        for gain in [1.0, 2.0, 4.0, 8.0] {
            let task = Task {
                worlds: vec![world.clone()],
                starts: StartPoses::Random {
                    region: [60.0, 60.0, 940.0, 940.0],
                    away_from_lamp_mm: 0.0,
                },
                inputs: ModuleInputs::Ir,
                fitness: Fitness::AvoidObstacle,
                steps: 1000,
                trials: 10,
                noise: true,
            };
            let mut d: Box<dyn Driver> = if light {
                Box::new(Phototaxis { gain })
            } else if std::env::var("IDEAL_INVERTED").is_ok() {
                Box::new(Inverted { gain })
            } else {
                Box::new(Reflex { gain })
            };
            let e = run_trials(d.as_mut(), &task, 0, false).expect("trials run");
            let reached = e.trials.iter().filter(|t| t.reached_lamp.is_some()).count();
            if light {
                println!("{path} gain {gain}: reached a lamp in {reached} of 10 trials");
            }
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
