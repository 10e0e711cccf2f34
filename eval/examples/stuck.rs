//! Where a light-follower's collisions on the way to the lamp come from.
//!
//! Runs each artifact on the *tuning* lamp arenas (training-space seeds
//! 2^63 + 801 .., as `--example search` has them; never the test ones) with
//! the study's trials (`Task::lamp_search`; its own seeds), and
//! looks at every step before the robot first reaches the lamp in which its
//! move was blocked (it touched an obstacle: KSim restores the pose). It
//! prints, per artifact and over all of them:
//! - the share of those steps that were blocked, and of the blocked ones,
//!   how many had a lamp in sight (some light reading at most 450; the
//!   sensor noise alone reaches about 475) and how many saw the obstacle
//!   (some IR reading above 800) while both wheels drove forward at 8 or more;
//! - the trials that end pinned (blocked for their last 100 steps, never
//!   having arrived);
//! - the commonest blocked steps: which IR sensors read above 800, and the
//!   wheel speeds asked for.
//!
//! `cargo run --release -p cambrain-eval --example stuck -- ARENAS TRIALS ARTIFACT.json ...`

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;

use cambrain_brain::Pcg64Fast;
use cambrain_eval::artifact::Artifact;
use cambrain_eval::generate::{generate, ArenaKind, TRAINING_SEED_BIT};
use cambrain_eval::{run_trials, Driver, Task};
use cambrain_khepera::SensorReadings;

/// A light reading at or below this sees a lamp (500 is dark; the noise on a
/// dark reading stays above about 475).
const LAMP_IN_SIGHT: u16 = 450;
/// An IR reading above this sees an obstacle close by.
const IR_NEAR: u16 = 800;

/// What the driver saw and asked for at one step.
#[derive(Clone, Copy)]
struct Step {
    lamp_in_sight: bool,
    /// Bit i: IR sensor i reads above [`IR_NEAR`].
    ir_near: u8,
    wheels: (i32, i32),
}

/// The driver under test, noting every step.
struct Noting<D> {
    inner: D,
    steps: Rc<RefCell<Vec<Step>>>,
}

impl<D: Driver> Driver for Noting<D> {
    fn start_trial(&mut self, rng: &mut Pcg64Fast) {
        self.steps.borrow_mut().clear();
        self.inner.start_trial(rng);
    }
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Fast) -> (i32, i32) {
        let wheels = self.inner.drive(s, rng);
        let ir_near =
            s.ir.iter()
                .enumerate()
                .fold(0u8, |m, (i, &v)| m | (u8::from(v > IR_NEAR) << i));
        self.steps.borrow_mut().push(Step {
            lamp_in_sight: s.min_light() <= LAMP_IN_SIGHT,
            ir_near,
            wheels,
        });
        wheels
    }
}

#[derive(Default)]
struct Tally {
    before: u64,
    blocked: u64,
    blocked_in_sight: u64,
    driving_on: u64,
    pinned: u32,
    trials: u32,
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.before += o.before;
        self.blocked += o.blocked;
        self.blocked_in_sight += o.blocked_in_sight;
        self.driving_on += o.driving_on;
        self.pinned += o.pinned;
        self.trials += o.trials;
    }
    fn line(&self) -> String {
        let of = |n: u64, d: u64| 100.0 * n as f64 / d.max(1) as f64;
        format!(
            "blocked {:.1} % of the steps before arriving; of those, lamp in sight {:.1} %, \
             an obstacle seen and both wheels >= 8 {:.1} %; trials ending pinned {} of {}",
            of(self.blocked, self.before),
            of(self.blocked_in_sight, self.blocked),
            of(self.driving_on, self.blocked),
            self.pinned,
            self.trials
        )
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let arenas: u64 = args.next().map(|a| a.parse().expect("a count")).unwrap_or(12);
    let trials: u32 = args.next().map(|a| a.parse().expect("a count")).unwrap_or(10);
    let worlds: Vec<_> = (0..arenas)
        .map(|i| Arc::new(generate(ArenaKind::Lamp, TRAINING_SEED_BIT + 801 + i)))
        .collect();
    let mut total = Tally::default();
    for path in args {
        let a = Artifact::load(std::path::Path::new(&path)).expect("an artifact");
        let steps = Rc::new(RefCell::new(Vec::new()));
        let mut d = Noting {
            inner: a.driver().expect("a brain"),
            steps: steps.clone(),
        };
        let mut tally = Tally::default();
        let mut patterns: HashMap<(u8, (i32, i32)), u64> = HashMap::new();
        for (i, w) in worlds.iter().enumerate() {
            // One trial a task, so `steps` holds that trial's alone.
            let task = Task::lamp_search(w.clone(), 1);
            for t in 0..trials {
                let e = run_trials(&mut d, &task, 0x5eed_0000 + i as u64 * 1000 + t as u64, true).expect("trials run");
                let rep = &e.trials[0];
                let steps = steps.borrow();
                // A blocked move restores the heading and slides the robot at
                // most 1 mm; a free one with these wheels would have turned
                // it or moved it farther.
                let blocked: Vec<bool> = rep
                    .poses
                    .windows(2)
                    .zip(steps.iter())
                    .map(|(p, s)| {
                        let (l, r) = s.wheels;
                        let shows = l != r || (l + r).abs() as f64 * 0.9 / 4.0 > 1.01;
                        shows && p[1].alpha == p[0].alpha && (p[1].x - p[0].x).hypot(p[1].y - p[0].y) <= 1.01
                    })
                    .collect();
                let end = (rep.reached_lamp.unwrap_or(u32::MAX) as usize).min(blocked.len());
                for (s, _) in steps[..end].iter().zip(&blocked).filter(|(_, &b)| b) {
                    tally.blocked += 1;
                    tally.blocked_in_sight += u64::from(s.lamp_in_sight);
                    tally.driving_on += u64::from(s.ir_near != 0 && s.wheels.0 >= 8 && s.wheels.1 >= 8);
                    *patterns.entry((s.ir_near, s.wheels)).or_default() += 1;
                }
                tally.before += end as u64;
                tally.trials += 1;
                if rep.reached_lamp.is_none() && blocked[blocked.len() - 100..].iter().all(|&b| b) {
                    tally.pinned += 1;
                }
            }
        }
        println!("{path}\n  {}", tally.line());
        let mut p: Vec<_> = patterns.into_iter().collect();
        p.sort_by_key(|&(k, n)| (std::cmp::Reverse(n), k));
        for ((near, (l, r)), n) in p.into_iter().take(2) {
            println!(
                "  {n} blocked steps: IR above {IR_NEAR} at sensors {near:08b} (bit i: sensor i), wheels ({l}, {r})"
            );
        }
        total.add(&tally);
    }
    println!("all: {}", total.line());
}
