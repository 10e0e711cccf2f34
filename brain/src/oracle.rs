//! Signalling cell by cell, exactly as CodiCA's `SignalStep`: the test oracle.
//!
//! Per step every cell applies its rule to its six buffer slots, then the
//! buffers are kicked as in growth. Rules (see [`SignalParams`] for the preset
//! values):
//! - neuron: `sum = gain + inputs on the slots off its axon axis`;
//!   `activ += sum`; if `activ > threshold` it writes 1 into both axis slots
//!   and `activ = 0`;
//! - input cell: writes 1 into both axis slots when told to spike;
//! - output neuron: like a neuron over all six slots, but drives no axon;
//! - axon: copies the value in its gate slot into all six slots (with
//!   `gating = signal`, only into the slots whose direction bit is set);
//! - dendrite: sums its slots, capped at the preset's cap, into its gate slot;
//! - blank: `codi` leaves the buffer alone (so a signal passes straight on, as in
//!   CodiCA); `paper` clears it.

use rand::Rng;

use crate::grow::{kick, neighbours, CellType, Grown, Role};
use crate::params::{Gating, SignalParams};
use crate::space::{opposite, SLOTS};
use crate::Network;

/// Initial activations for every cell (0 for cells that are not plain or
/// output neurons), drawn from `rng` in cell order: uniform in
/// `0..=threshold` (`0..=31` for `codi`), or all 0 without `random_init`.
pub fn initial_activations<R: Rng>(grown: &Grown, params: &SignalParams, rng: &mut R) -> Vec<i32> {
    (0..grown.types.len())
        .map(|i| {
            let neuron = grown.types[i] == CellType::Neuron && !matches!(grown.roles[i], Role::Input(_));
            let top = threshold_of(grown.roles[i], params);
            if neuron && params.random_init && top > 0 {
                rng.random_range(0..=top)
            } else {
                0
            }
        })
        .collect()
}

/// The firing threshold of a neuron with `role`.
pub fn threshold_of(role: Role, params: &SignalParams) -> i32 {
    match role {
        Role::Output(_) => params.output_fire_threshold(),
        _ => params.fire_threshold(),
    }
}

/// The cell-by-cell network.
#[derive(Clone, Debug)]
pub struct OracleNet {
    grown: Grown,
    nbrs: crate::grow::Neighbours,
    params: SignalParams,
    activ: Vec<i32>,
    buf: Vec<[u8; SLOTS]>,
    next: Vec<[u8; SLOTS]>,
}

impl OracleNet {
    /// A network over `grown`, with all activations 0.
    pub fn new(grown: &Grown, params: SignalParams) -> Self {
        let n = grown.types.len();
        Self {
            grown: grown.clone(),
            nbrs: neighbours(grown.dims),
            params,
            activ: vec![0; n],
            buf: vec![[0; SLOTS]; n],
            next: vec![[0; SLOTS]; n],
        }
    }

    fn cell_rule(&mut self, i: usize, inputs: u32, fired: &mut u32) {
        let p = &self.params;
        let gate = self.grown.gates[i] as usize;
        let b = &mut self.buf[i];
        match self.grown.types[i] {
            CellType::Blank => {
                if !p.blank_relay() {
                    *b = [0; SLOTS];
                }
            }
            CellType::Axon => {
                let v = b[gate];
                for (s, o) in b.iter_mut().enumerate() {
                    let open = p.gating == Gating::Growth || self.grown.dirs[i] >> s & 1 == 1;
                    *o = if open { v } else { 0 };
                }
            }
            CellType::Dendrite => {
                let sum = b.iter().map(|&v| v as u32).sum::<u32>().min(p.dendrite_cap() as u32);
                *b = [0; SLOTS];
                b[gate] = sum as u8;
            }
            CellType::Neuron => match self.grown.roles[i] {
                Role::Input(k) => {
                    *b = [0; SLOTS];
                    if inputs >> k & 1 == 1 {
                        b[gate] = 1;
                        b[opposite(gate)] = 1;
                    }
                }
                Role::Output(k) => {
                    let sum = p.gain() + b.iter().map(|&v| v as i32).sum::<i32>();
                    *b = [0; SLOTS];
                    self.activ[i] += sum;
                    if self.activ[i] > p.output_fire_threshold() {
                        self.activ[i] = 0;
                        *fired |= 1 << k;
                    }
                }
                Role::Plain => {
                    let all: i32 = b.iter().map(|&v| v as i32).sum();
                    let sum = p.gain() + all - b[gate] as i32 - b[opposite(gate)] as i32;
                    *b = [0; SLOTS];
                    self.activ[i] += sum;
                    if self.activ[i] > p.fire_threshold() {
                        self.activ[i] = 0;
                        b[gate] = 1;
                        b[opposite(gate)] = 1;
                    }
                }
            },
        }
    }
}

impl Network for OracleNet {
    fn reset(&mut self, init: &[i32]) {
        self.activ.copy_from_slice(init);
        self.buf.iter_mut().for_each(|b| *b = [0; SLOTS]);
    }

    fn step(&mut self, inputs: u32) -> u32 {
        let mut fired = 0;
        for i in 0..self.buf.len() {
            self.cell_rule(i, inputs, &mut fired);
        }
        kick(&self.nbrs, &self.buf, &mut self.next);
        std::mem::swap(&mut self.buf, &mut self.next);
        fired
    }

    fn activations(&self) -> Vec<i32> {
        self.activ.clone()
    }
}
