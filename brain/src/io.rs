//! From sensor values to wheel commands (spec 5.5).
//!
//! Per robot step the controller runs K CA steps. At each CA step sensor input
//! cell `k` spikes with probability `p_k` (its normalised sensor value), drawn
//! from the caller's RNG, and the bias cell (if any) always spikes. Output
//! spikes are counted over the K steps and turned into wheel speeds.

use rand::RngCore;

pub use crate::params::OutputMode;
use crate::params::{BrainConfig, IoConfig};
use crate::{grow, BrainError, Chromosome, FastNet, Grown, IoLayout, Network};

/// Wheel speeds `(left, right)` from output spike counts over a window of `k`
/// CA steps, in KSim units `-10..=10`.
pub fn motor_commands(mode: OutputMode, counts: &[u32], k: u32) -> (i32, i32) {
    let wheel = |num: i64| -> i32 {
        // round(num / k), halves away from zero, in integers.
        let k = k as i64;
        let q = (2 * num.abs() + k) / (2 * k);
        (num.signum() * q).clamp(-10, 10) as i32
    };
    match mode {
        OutputMode::Paired => (
            wheel(10 * (counts[0] as i64 - counts[1] as i64)),
            wheel(10 * (counts[2] as i64 - counts[3] as i64)),
        ),
        OutputMode::Single => (
            wheel(20 * counts[0] as i64 - 10 * k as i64),
            wheel(20 * counts[1] as i64 - 10 * k as i64),
        ),
        OutputMode::Inverted => (
            wheel(10 * k as i64 - 20 * counts[0] as i64),
            wheel(10 * k as i64 - 20 * counts[1] as i64),
        ),
    }
}

/// Spike thresholds for [`Controller::robot_step`]: `p` in `[0, 1]` becomes a
/// 32-bit threshold, so a draw `r < threshold` spikes with probability `p`.
pub fn spike_threshold(p: f64) -> u64 {
    (p.clamp(0.0, 1.0) * 4_294_967_296.0) as u64
}

/// A grown brain wired to sensors and wheels.
#[derive(Clone, Debug)]
pub struct Controller<N: Network = FastNet> {
    net: N,
    io: IoConfig,
    sensors: usize,
    counts: Vec<u32>,
    /// The input spikes of the K CA steps of a robot step.
    steps: Vec<u32>,
}

/// The input and output layout a config gives for `sensors` sensor inputs.
pub fn layout(cfg: &BrainConfig, sensors: usize) -> Result<IoLayout, BrainError> {
    IoLayout::border(cfg.space()?, sensors + cfg.io.bias as usize, cfg.io.outputs.outputs())
}

/// Grows `chromo` with the input and output cells `cfg` gives for `sensors` inputs.
pub fn grow_for(cfg: &BrainConfig, chromo: &Chromosome, sensors: usize) -> Result<Grown, BrainError> {
    cfg.validate()?;
    if chromo.dims() != cfg.space()? {
        return Err(BrainError::WrongLength {
            got: chromo.segments().len(),
            want: cfg.space()?.cells(),
            dims: cfg.space()?.to_string(),
        });
    }
    grow(chromo, &layout(cfg, sensors)?)
}

impl<N: Network> Controller<N> {
    /// A controller around `net`, with `sensors` sensor inputs.
    pub fn new(net: N, io: IoConfig, sensors: usize) -> Self {
        Self {
            net,
            io,
            sensors,
            counts: vec![0; io.outputs.outputs()],
            steps: Vec::with_capacity(io.ca_steps_per_robot_step as usize),
        }
    }

    /// Clears the network's signals and sets its activations (start of a trial).
    pub fn reset(&mut self, init: &[i32]) {
        self.net.reset(init);
    }

    /// One robot step: K CA steps with sensor spikes drawn against
    /// `thresholds` (see [`spike_threshold`]); returns `(left, right)`.
    pub fn robot_step<R: RngCore>(&mut self, thresholds: &[u64], rng: &mut R) -> (i32, i32) {
        debug_assert_eq!(thresholds.len(), self.sensors);
        self.counts.iter_mut().for_each(|c| *c = 0);
        let bias = if self.io.bias { 1u32 << self.sensors } else { 0 };
        let (pairs, odd) = (thresholds.chunks_exact(2), thresholds.len() % 2 == 1);
        let last = thresholds.last().copied().unwrap_or(0);
        // The K steps' input spikes are drawn first, in the order the steps
        // take them (nothing else draws from `rng` in between), then the
        // network runs the K steps in one call.
        self.steps.clear();
        let k = self.io.ca_steps_per_robot_step;
        for _ in 0..k {
            // One 64-bit draw serves two inputs (low half first).
            let mut bits = bias;
            for (pair, ts) in pairs.clone().enumerate() {
                let r = rng.next_u64();
                bits |=
                    (((r & 0xffff_ffff) < ts[0]) as u32) << (2 * pair) | (((r >> 32) < ts[1]) as u32) << (2 * pair + 1);
            }
            if odd {
                bits |= (((rng.next_u64() & 0xffff_ffff) < last) as u32) << (thresholds.len() - 1);
            }
            self.steps.push(bits);
        }
        self.net.run(&self.steps, &mut self.counts);
        motor_commands(self.io.outputs, &self.counts, k)
    }

    /// The spike counts of the last robot step, one per output neuron.
    pub fn counts(&self) -> &[u32] {
        &self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silence_stands_still_in_paired_mode_and_reverses_in_single_mode() {
        assert_eq!(motor_commands(OutputMode::Paired, &[0, 0, 0, 0], 32), (0, 0));
        assert_eq!(motor_commands(OutputMode::Single, &[0, 0], 32), (-10, -10));
        assert_eq!(motor_commands(OutputMode::Single, &[16, 32], 32), (0, 10));
        assert_eq!(
            motor_commands(OutputMode::Inverted, &[0, 0], 32),
            (10, 10),
            "silence is full ahead"
        );
        assert_eq!(motor_commands(OutputMode::Inverted, &[16, 32], 32), (0, -10));
        assert_eq!(motor_commands(OutputMode::Inverted, &[8, 24], 32), (5, -5));
    }

    #[test]
    fn paired_rounds_half_away_from_zero_and_clamps() {
        // 10 * 8 / 32 = 2.5 -> 3; 10 * (-8) / 32 -> -3.
        assert_eq!(motor_commands(OutputMode::Paired, &[8, 0, 0, 8], 32), (3, -3));
        assert_eq!(motor_commands(OutputMode::Paired, &[32, 0, 5, 0], 32), (10, 2));
        assert_eq!(motor_commands(OutputMode::Paired, &[90, 0, 0, 0], 32), (10, 0));
    }

    #[test]
    fn thresholds_cover_the_unit_interval() {
        assert_eq!(spike_threshold(0.0), 0);
        assert_eq!(spike_threshold(1.0), 1 << 32);
        assert_eq!(spike_threshold(-3.0), 0);
        assert_eq!(spike_threshold(0.5), 1 << 31);
    }
}
