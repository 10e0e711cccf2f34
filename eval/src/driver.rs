//! What turns sensor readings into wheel speeds during a trial: an evolved
//! brain ([`BrainDriver`]) or a hand-written baseline ([`Braitenberg`]).

use cambrain_brain::io::grow_for;
use cambrain_brain::oracle::initial_activations;
use cambrain_brain::{BrainConfig, Chromosome, Controller, FastNet, Grown, SignalParams};
use cambrain_khepera::SensorReadings;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::{EvalError, ModuleInputs};

/// A controller for one robot.
pub trait Driver {
    /// A trial starts: clear any state, drawing from the trial's brain stream.
    fn start_trial(&mut self, rng: &mut Pcg64Mcg);
    /// Wheel speeds `(left, right)` for these readings.
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Mcg) -> (i32, i32);
}

/// A grown CAM-Brain at the wheel.
pub struct BrainDriver {
    ctl: Controller<FastNet>,
    grown: Grown,
    signal: SignalParams,
    inputs: ModuleInputs,
    thresholds: Vec<u64>,
}

impl BrainDriver {
    /// Grows `chromo` for `inputs`; `prune` compiles only the cells that can
    /// reach an output (the same wheel speeds, faster).
    pub fn new(brain: &BrainConfig, chromo: &Chromosome, inputs: ModuleInputs, prune: bool) -> Result<Self, EvalError> {
        let n = inputs.count();
        let grown = grow_for(brain, chromo, n)?;
        let net = if prune {
            FastNet::for_outputs(&grown, brain.signal)
        } else {
            FastNet::new(&grown, brain.signal)
        };
        Ok(Self {
            ctl: Controller::new(net, brain.io, n),
            grown,
            signal: brain.signal,
            inputs,
            thresholds: Vec::with_capacity(n),
        })
    }
}

impl Driver for BrainDriver {
    fn start_trial(&mut self, rng: &mut Pcg64Mcg) {
        self.ctl.reset(&initial_activations(&self.grown, &self.signal, rng));
    }

    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Mcg) -> (i32, i32) {
        self.inputs.probabilities(s, &mut self.thresholds);
        self.ctl.robot_step(&self.thresholds, rng)
    }
}

/// The hand-written baseline: Braitenberg-style reflexes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Braitenberg {
    /// Drive at speed 8; an obstacle on one side speeds the wheel on that
    /// side and slows the other, turning the robot away; a wall ahead turns
    /// it on the spot, away from the nearer side.
    AvoidObstacle,
    /// The same reflexes, and when no obstacle is near, crossed excitation
    /// from the light sensors (brighter on the left speeds the right wheel):
    /// the robot turns towards the light; with no lamp in sight it wanders in
    /// wide curves.
    FollowLight,
}

/// IR value above which the front reflex turns the robot on the spot.
const FRONT_IR: u16 = 300;

impl Braitenberg {
    fn avoid(s: &SensorReadings) -> Option<(i32, i32)> {
        let ir = |i: usize| s.ir[i] as i32;
        let left = ir(0) + 2 * ir(1) + 3 * ir(2);
        let right = ir(5) + 2 * ir(4) + 3 * ir(3);
        if s.ir[1..=4].iter().any(|&v| v > FRONT_IR) {
            return Some(if left >= right { (6, -6) } else { (-6, 6) });
        }
        if left + right > 60 {
            // Obstacle on the left: speed the left wheel, slow the right.
            let turn = ((left - right) / 150).clamp(-6, 6);
            return Some((8 + turn, 8 - turn));
        }
        None
    }

    fn light(s: &SensorReadings) -> (i32, i32) {
        let bright = |r: std::ops::Range<usize>| r.map(|i| 500 - s.light[i] as i32).max().unwrap_or(0).max(0);
        let (bl, br) = (bright(0..3), bright(3..6));
        if bl + br < 40 {
            // No lamp in sight: wander in wide curves.
            return (8, 6);
        }
        // Crossed excitation: light on the left drives the right wheel.
        let turn = ((bl - br) / 40).clamp(-6, 6);
        (8 - turn, 8 + turn)
    }
}

impl Driver for Braitenberg {
    fn start_trial(&mut self, _: &mut Pcg64Mcg) {}

    fn drive(&mut self, s: &SensorReadings, _: &mut Pcg64Mcg) -> (i32, i32) {
        match (self, Self::avoid(s)) {
            (_, Some(v)) => v,
            (Braitenberg::AvoidObstacle, None) => (8, 8),
            (Braitenberg::FollowLight, None) => Self::light(s),
        }
    }
}
