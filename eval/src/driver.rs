//! What turns sensor readings into wheel speeds during a trial: an evolved
//! brain ([`BrainDriver`]) or a hand-written baseline ([`Braitenberg`]).

use cambrain_brain::io::grow_for;
use cambrain_brain::oracle::initial_activations;
use cambrain_brain::Pcg64Fast;
use cambrain_brain::{BrainConfig, Chromosome, Controller, FastNet, Grown, SignalParams};
use cambrain_khepera::SensorReadings;
use serde::{Deserialize, Serialize};

use crate::{EvalError, ModuleInputs};

/// A controller for one robot.
pub trait Driver {
    /// A trial starts: clear any state, drawing from the trial's brain stream.
    fn start_trial(&mut self, rng: &mut Pcg64Fast);
    /// Wheel speeds `(left, right)` for these readings.
    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Fast) -> (i32, i32);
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
    fn start_trial(&mut self, rng: &mut Pcg64Fast) {
        self.ctl.reset(&initial_activations(&self.grown, &self.signal, rng));
    }

    fn drive(&mut self, s: &SensorReadings, rng: &mut Pcg64Fast) -> (i32, i32) {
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
    /// circles about 185 mm in radius (wheels 8 and 6), which a wall or an
    /// obstacle bends. It searches poorly: driving straight instead reaches
    /// more lamps (`--example search`, EXPERIMENTS.md section 5), but the
    /// baseline is kept as it was measured.
    FollowLight,
    /// Following Light that searches: the same, but with no lamp in sight
    /// ahead it drives straight at full speed, and it turns on the spot when
    /// only its rear sensors see a lamp. A stronger baseline, reported beside
    /// [`Braitenberg::FollowLight`] by `cambrain study`.
    FollowLightStraight,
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

    fn light(s: &SensorReadings, straight: bool) -> (i32, i32) {
        let bright = |r: std::ops::Range<usize>| r.map(|i| 500 - s.light[i] as i32).max().unwrap_or(0).max(0);
        let (bl, br) = (bright(0..3), bright(3..6));
        if bl + br < 40 {
            if !straight {
                // No lamp in sight: circle (about 185 mm in radius).
                return (8, 6);
            }
            // A lamp behind: turn to it; none in sight: search straight ahead.
            return if bright(6..8) >= 40 { (6, -6) } else { (10, 10) };
        }
        // Crossed excitation: light on the left drives the right wheel.
        let turn = ((bl - br) / 40).clamp(-6, 6);
        (8 - turn, 8 + turn)
    }
}

impl Driver for Braitenberg {
    fn start_trial(&mut self, _: &mut Pcg64Fast) {}

    fn drive(&mut self, s: &SensorReadings, _: &mut Pcg64Fast) -> (i32, i32) {
        match (self, Self::avoid(s)) {
            (_, Some(v)) => v,
            (Braitenberg::AvoidObstacle, None) => (8, 8),
            (Braitenberg::FollowLight, None) => Self::light(s, false),
            (Braitenberg::FollowLightStraight, None) => Self::light(s, true),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn drive(b: Braitenberg, ir: [u16; 8], light: [u16; 8]) -> (i32, i32) {
        let mut b = b;
        b.drive(
            &SensorReadings {
                ir,
                light,
                ..SensorReadings::default()
            },
            &mut Pcg64Fast::seed_from_u64(0),
        )
    }

    #[test]
    fn the_light_followers_differ_only_where_no_lamp_is_in_sight_ahead() {
        let dark = [500; 8];
        assert_eq!(drive(Braitenberg::FollowLight, [0; 8], dark), (8, 6), "circles");
        assert_eq!(
            drive(Braitenberg::FollowLightStraight, [0; 8], dark),
            (10, 10),
            "straight on"
        );
        let mut behind = dark;
        behind[6] = 200;
        assert_eq!(
            drive(Braitenberg::FollowLightStraight, [0; 8], behind),
            (6, -6),
            "turns to it"
        );
        // A lamp ahead on the left, or a wall ahead: the same reflexes.
        let mut left = dark;
        left[0] = 100;
        let mut wall = [0; 8];
        wall[2] = 900;
        for (ir, light) in [([0; 8], left), (wall, dark)] {
            assert_eq!(
                drive(Braitenberg::FollowLight, ir, light),
                drive(Braitenberg::FollowLightStraight, ir, light)
            );
        }
        assert!(
            drive(Braitenberg::FollowLightStraight, [0; 8], left).1 > 8,
            "towards the light on the left"
        );
    }
}
