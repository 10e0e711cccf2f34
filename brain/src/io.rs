//! From sensor values to wheel commands (spec 5.5).
//!
//! Per robot step the controller runs K CA steps. At each CA step sensor input
//! cell `k` spikes with probability `p_k` (its normalised sensor value), drawn
//! from the caller's RNG, and the bias cell (if any) always spikes. Output
//! spikes are counted over the K steps and turned into wheel speeds.

pub use crate::params::OutputMode;
use crate::params::{BrainConfig, IoConfig};
use crate::rng::SpikeSource;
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
    /// The draws of a CA step that decide something.
    live: Vec<LiveDraw>,
}

/// A threshold at or above which a 32-bit draw always spikes.
const SURE: u64 = 1 << 32;

/// The most draws a CA step makes: two inputs a draw, in a `u32` of input
/// bits.
const MAX_DRAWS: usize = 16;

/// A draw of a CA step whose spikes depend on it: draw `at` of the step,
/// serving inputs `2 at` (bit `lo_bit`, low half, threshold `lo`) and
/// `2 at + 1` (`hi`; 0 past the last input, so its bit stays clear).
#[derive(Clone, Copy, Debug)]
struct LiveDraw {
    lo: u64,
    hi: u64,
    lo_bit: u32,
    at: usize,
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
            live: Vec::with_capacity(sensors.div_ceil(2)),
        }
    }

    /// Clears the network's signals and sets its activations (start of a trial).
    pub fn reset(&mut self, init: &[i32]) {
        self.net.reset(init);
    }

    /// One robot step: K CA steps with sensor spikes drawn against
    /// `thresholds` (see [`spike_threshold`]); returns `(left, right)`.
    ///
    /// The K steps' input spikes are drawn first, in the order the steps take
    /// them (nothing else draws from `rng` in between): at each CA step one
    /// 64-bit draw for each pair of inputs (the low half for the first), and
    /// one for a last odd input. A draw whose inputs each have probability 0
    /// or 1 decides nothing, so it is skipped ([`SpikeSource::jump`]): the
    /// spikes, and every later draw, are those the draw would have given.
    pub fn robot_step<R: SpikeSource>(&mut self, thresholds: &[u64], rng: &mut R) -> (i32, i32) {
        debug_assert_eq!(thresholds.len(), self.sensors);
        self.counts.iter_mut().for_each(|c| *c = 0);
        let per_step = thresholds.len().div_ceil(2);
        debug_assert!(
            per_step <= MAX_DRAWS,
            "{} inputs do not fit a u32 of input bits",
            thresholds.len()
        );
        let decided = |t: u64| t == 0 || t >= SURE;
        let mut fixed = if self.io.bias { 1u32 << self.sensors } else { 0 };
        self.live.clear();
        for (d, ts) in thresholds.chunks(2).enumerate() {
            let (lo, hi) = (ts[0], ts.get(1).copied().unwrap_or(0));
            if decided(lo) && decided(hi) {
                fixed |= ((lo >= SURE) as u32) << (2 * d) | ((hi >= SURE) as u32) << (2 * d + 1);
            } else {
                self.live.push(LiveDraw {
                    lo,
                    hi,
                    lo_bit: 2 * d as u32,
                    at: d,
                });
            }
        }
        let k = self.io.ca_steps_per_robot_step as usize;
        self.steps.clear();
        self.steps.resize(k, fixed);
        if self.live.is_empty() || k == 0 {
            rng.skip(k as u64 * per_step as u64);
        } else {
            // Each CA step's live draws are peeks from the state at the
            // step's start, so they do not wait on each other; then the
            // state leaps over the step's draws, to the next step's start
            // (after the last step: where drawing them all would leave it).
            let mut jumps = [R::jump(0); MAX_DRAWS];
            for (j, l) in jumps.iter_mut().zip(&self.live) {
                *j = R::jump(l.at as u64);
            }
            let leap = R::jump(per_step as u64 - 1);
            let live = &self.live;
            for bits in self.steps.iter_mut() {
                let mut b = *bits;
                for (l, &j) in live.iter().zip(&jumps) {
                    let r = rng.peek(j);
                    b |=
                        (((r & 0xffff_ffff) < l.lo) as u32) << l.lo_bit | (((r >> 32) < l.hi) as u32) << (l.lo_bit + 1);
                }
                *bits = b;
                rng.draw_after(leap);
            }
        }
        self.net.run(&self.steps, &mut self.counts);
        motor_commands(self.io.outputs, &self.counts, k as u32)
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

    /// The input spikes and draws as robot_step made them before it skipped
    /// draws: every draw taken, every input compared.
    fn robot_step_drawing_all<R: rand::RngCore>(c: &mut Controller, thresholds: &[u64], rng: &mut R) -> (i32, i32) {
        c.counts.iter_mut().for_each(|n| *n = 0);
        let bias = if c.io.bias { 1u32 << c.sensors } else { 0 };
        let mut steps = Vec::new();
        for _ in 0..c.io.ca_steps_per_robot_step {
            let mut bits = bias;
            for (d, ts) in thresholds.chunks(2).enumerate() {
                let r = rng.next_u64();
                bits |= (((r & 0xffff_ffff) < ts[0]) as u32) << (2 * d);
                if let Some(&hi) = ts.get(1) {
                    bits |= (((r >> 32) < hi) as u32) << (2 * d + 1);
                }
            }
            steps.push(bits);
        }
        c.net.run(&steps, &mut c.counts);
        motor_commands(c.io.outputs, &c.counts, c.io.ca_steps_per_robot_step)
    }

    #[test]
    fn skipped_draws_give_the_spikes_and_stream_of_drawing_them_all() {
        use crate::{Chromosome, Pcg64Fast};
        use rand::{Rng, RngCore, SeedableRng};
        let mut r = Pcg64Fast::seed_from_u64(5);
        let mut fired = 0;
        for case in 0..40u64 {
            let sensors = 1 + (case % 16) as usize;
            let mut cfg = BrainConfig {
                dims: [16, 18, 1],
                ..BrainConfig::default()
            };
            cfg.io.bias = case % 3 != 0;
            let chromo = Chromosome::random(cfg.space().unwrap(), 0.1, &mut r);
            let grown = grow_for(&cfg, &chromo, sensors).unwrap();
            let mut fast = Controller::new(FastNet::new(&grown, cfg.signal), cfg.io, sensors);
            let mut all = fast.clone();
            let (mut a, mut b) = (Pcg64Fast::seed_from_u64(case), rand_pcg::Pcg64Mcg::seed_from_u64(case));
            for step in 0..30 {
                // Mostly decided inputs (0 or saturated), as a robot far from
                // walls and lamps sees, with some in between.
                let thresholds: Vec<u64> = (0..sensors)
                    .map(|_| match r.random_range(0..4) {
                        0 | 1 => 0,
                        2 => SURE + r.random_range(0..2),
                        _ => r.random_range(1..SURE),
                    })
                    .collect();
                let want = robot_step_drawing_all(&mut all, &thresholds, &mut b);
                assert_eq!(fast.robot_step(&thresholds, &mut a), want, "case {case}, step {step}");
                assert_eq!(fast.counts(), all.counts(), "case {case}, step {step}");
                fired += fast.counts().iter().sum::<u32>();
            }
            assert_eq!(a.next_u64(), b.next_u64(), "case {case}: the stream moved on as far");
        }
        assert!(
            fired > 1000,
            "the networks hardly fired ({fired} spikes): the test would say little"
        );
    }

    #[test]
    fn thresholds_cover_the_unit_interval() {
        assert_eq!(spike_threshold(0.0), 0);
        assert_eq!(spike_threshold(1.0), 1 << 32);
        assert_eq!(spike_threshold(-3.0), 0);
        assert_eq!(spike_threshold(0.5), 1 << 31);
    }
}
