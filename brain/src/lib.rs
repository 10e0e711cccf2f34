//! CAM-Brain: CoDi cellular-automata neural networks grown from a chromosome.
//!
//! A network lives in a 2-D or 3-D cellular-automata space with a von Neumann
//! neighbourhood. A [`Chromosome`] holds one segment per cell: a neuron-seed
//! bit and six direction bits. [`grow`] runs the CoDi growth phase (the rules
//! of Gers's CodiCA applet) until no cell changes type, giving a [`Grown`]
//! structure of blank, neuron, axon and dendrite cells. The structure is then
//! signalled: spikes enter through fixed input cells, travel one cell per CA
//! step along axons and dendrites, and are counted at fixed output cells.
//!
//! # Layout (in the order data moves)
//! - [`space`]: dimensions, cell indices and the six direction slots.
//! - [`chromosome`]: segments, CodiCA's byte-per-cell import and export.
//! - [`grow`]: the growth phase, with the input and output cells of an [`IoLayout`].
//! - [`oracle`]: signalling cell by cell, exactly as CodiCA does it; the test oracle.
//! - [`fast`]: the same signalling on bit planes, for evaluation.
//! - [`io`]: rate-coded sensor input, K CA steps per robot step, motor commands.
//!
//! # The one design decision
//! Growth and signalling keep CodiCA's buffer convention: slot `d` of a cell
//! holds what came *from* its neighbour on side `d`, and a value a cell writes
//! into its slot `d` travels to the neighbour on the opposite side. Chromosome
//! direction bits and gates are numbered in that convention (E=0, W=1, N=2,
//! S=3, T=4, B=5), so a chromosome and its grown structure compare one to one
//! with the CoDi reference. The fast path is checked against the oracle spike
//! for spike by property tests (`tests/fast_vs_oracle.rs`).

pub mod chromosome;
pub mod error;
pub mod fast;
pub mod grow;
pub mod io;
pub mod oracle;
pub mod params;
pub mod rng;
pub mod space;

pub use chromosome::Chromosome;
pub use error::BrainError;
pub use fast::FastNet;
pub use grow::{grow, CellType, Grown, IoLayout, Role};
pub use io::{Controller, OutputMode};
pub use oracle::OracleNet;
pub use params::{BrainConfig, Gating, IoConfig, Preset, SignalParams};
pub use rng::{Pcg64Fast, SpikeSource};
pub use space::Dims;

/// A signalling network: the grown structure driven one CA step at a time.
///
/// Both implementations ([`OracleNet`], [`FastNet`]) give the same output
/// spikes and neuron activations for the same inputs.
pub trait Network {
    /// Clears every signal and sets each neuron's activation from `init`
    /// (indexed by cell; see [`oracle::initial_activations`]).
    fn reset(&mut self, init: &[i32]);
    /// Runs one CA step. Bit `k` of `inputs` makes input cell `k` spike in this
    /// step; bit `k` of the result says output neuron `k` fired in this step.
    fn step(&mut self, inputs: u32) -> u32;
    /// Runs one CA step per entry of `inputs` (as [`Network::step`] takes
    /// them) and adds each output neuron's spikes into `counts` (entry `k`
    /// for output `k`; outputs past its end are not counted).
    fn run(&mut self, inputs: &[u32], counts: &mut [u32]) {
        for &step in inputs {
            let fired = self.step(step);
            for (k, c) in counts.iter_mut().enumerate().take(32) {
                *c += fired >> k & 1;
            }
        }
    }
    /// Every cell's neuron activation (0 for cells that are not neurons).
    fn activations(&self) -> Vec<i32>;
}
