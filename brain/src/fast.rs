//! Signalling on bit planes: the evaluation path.
//!
//! After growth the structure is fixed, so each rule becomes a mask. A plane
//! is one bit per cell (`u64` words, cell index order). Per active slot `d` the
//! network keeps the plane of values that arrived in slot `d` (`s1`, and `s2`
//! for the value 2 that only `codi` dendrites produce). One step:
//! 1. axons take their gate slot, dendrites OR (or saturate-add) their slots,
//!    blank cells (`codi`) keep what arrived, neurons add their off-axis slots;
//! 2. every cell's outgoing value for slot `d` is built from those planes and
//!    shifted by the neighbour offset of `d` into the next step's `s1[d]`.
//!
//! Neurons are few, so their counters are plain integers; under the `paper`
//! preset only neurons with an input this step are visited.

use crate::grow::{CellType, Grown, Role};
use crate::params::{Gating, SignalParams};
use crate::space::{opposite, Dims};
use crate::Network;

#[derive(Clone, Debug)]
struct Neuron {
    cell: u32,
    /// Bit j set: active slot number j is one of this neuron's inputs.
    in_slots: u8,
    /// Output number, for output neurons.
    output: Option<u8>,
}

/// The bit-plane network.
#[derive(Clone, Debug)]
pub struct FastNet {
    words: usize,
    /// Active slots (those along which the space has neighbours).
    slots: Vec<usize>,
    /// Neighbour offset of each active slot.
    offsets: Vec<isize>,
    gain: i32,
    threshold: i32,
    codi: bool,
    // Masks, `[slot j][word]`.
    emit_axon: Vec<u64>,
    emit_neuron: Vec<u64>,
    emit_dend: Vec<u64>,
    recv_axon: Vec<u64>,
    recv_dend: Vec<u64>,
    recv_blank: Vec<u64>,
    recv_neuron: Vec<u64>,
    // State.
    s1: Vec<u64>,
    s2: Vec<u64>,
    out1: Vec<u64>,
    relay: Vec<u64>,
    axon: Vec<u64>,
    dend1: Vec<u64>,
    dend2: Vec<u64>,
    fire: Vec<u64>,
    neurons: Vec<Neuron>,
    neuron_of_cell: Vec<u32>,
    activ: Vec<i32>,
    inputs: Vec<u32>,
    n: usize,
}

fn set(plane: &mut [u64], i: usize) {
    plane[i >> 6] |= 1 << (i & 63);
}

fn get(plane: &[u64], i: usize) -> u64 {
    plane[i >> 6] >> (i & 63) & 1
}

/// `dst[c] = src[c + off]`, zero where `c + off` is outside.
fn shift(dst: &mut [u64], src: &[u64], off: isize) {
    let words = src.len();
    let k = off.unsigned_abs();
    let (q, r) = (k / 64, (k % 64) as u32);
    if off > 0 {
        for w in 0..words {
            let lo = src.get(w + q).copied().unwrap_or(0);
            let hi = src.get(w + q + 1).copied().unwrap_or(0);
            dst[w] = if r == 0 { lo } else { lo >> r | hi << (64 - r) };
        }
    } else {
        for w in 0..words {
            let lo = w.checked_sub(q).map_or(0, |i| src[i]);
            let below = w.checked_sub(q + 1).map_or(0, |i| src[i]);
            dst[w] = if r == 0 { lo } else { lo << r | below >> (64 - r) };
        }
    }
}

impl FastNet {
    /// Compiles `grown` for `params`.
    pub fn new(grown: &Grown, params: SignalParams) -> Self {
        let dims: Dims = grown.dims;
        let n = dims.cells();
        let words = n.div_ceil(64);
        let slots = dims.active_slots();
        let ns = slots.len();
        let plane = || vec![0u64; words];
        let planes = || vec![0u64; words * ns];
        let mut net = FastNet {
            words,
            offsets: slots.iter().map(|&s| dims.offset(s)).collect(),
            slots: slots.clone(),
            gain: params.gain(),
            threshold: params.fire_threshold(),
            codi: params.dendrite_cap() > 1,
            emit_axon: planes(),
            emit_neuron: planes(),
            emit_dend: planes(),
            recv_axon: planes(),
            recv_dend: planes(),
            recv_blank: planes(),
            recv_neuron: planes(),
            s1: planes(),
            s2: planes(),
            out1: plane(),
            relay: planes(),
            axon: plane(),
            dend1: plane(),
            dend2: plane(),
            fire: plane(),
            neurons: Vec::new(),
            neuron_of_cell: vec![u32::MAX; n],
            activ: Vec::new(),
            inputs: grown.io.inputs.iter().map(|&i| i as u32).collect(),
            n,
        };
        for i in 0..n {
            let gate = grown.gates[i] as usize;
            let mut in_slots = 0u8;
            for (j, &s) in slots.iter().enumerate() {
                let at = j * words;
                let valid = dims.neighbour(i, s).is_some();
                match grown.types[i] {
                    CellType::Blank => {
                        if valid && params.blank_relay() {
                            set(&mut net.recv_blank[at..], i);
                        }
                    }
                    CellType::Axon => {
                        if params.gating == Gating::Growth || grown.dirs[i] >> s & 1 == 1 {
                            set(&mut net.emit_axon[at..], i);
                        }
                        if valid && s == gate {
                            set(&mut net.recv_axon[at..], i);
                        }
                    }
                    CellType::Dendrite => {
                        if s == gate {
                            set(&mut net.emit_dend[at..], i);
                        }
                        if valid {
                            set(&mut net.recv_dend[at..], i);
                        }
                    }
                    CellType::Neuron => {
                        let on_axis = s == gate || s == opposite(gate);
                        match grown.roles[i] {
                            Role::Input(_) | Role::Plain if on_axis => set(&mut net.emit_neuron[at..], i),
                            _ => {}
                        }
                        let listens = match grown.roles[i] {
                            Role::Input(_) => false,
                            Role::Output(_) => true,
                            Role::Plain => !on_axis,
                        };
                        if valid && listens {
                            set(&mut net.recv_neuron[at..], i);
                            in_slots |= 1 << j;
                        }
                    }
                }
            }
            if grown.types[i] == CellType::Neuron && !matches!(grown.roles[i], Role::Input(_)) {
                net.neuron_of_cell[i] = net.neurons.len() as u32;
                net.neurons.push(Neuron {
                    cell: i as u32,
                    in_slots,
                    output: match grown.roles[i] {
                        Role::Output(k) => Some(k),
                        _ => None,
                    },
                });
            }
        }
        net.activ = vec![0; net.neurons.len()];
        net
    }

    /// Number of neurons, output neurons included.
    pub fn neuron_count(&self) -> usize {
        self.neurons.len()
    }

    fn update_neuron(&mut self, id: usize, fired: &mut u32) {
        let (words, codi) = (self.words, self.codi);
        let nr = &self.neurons[id];
        let c = nr.cell as usize;
        let mut sum = self.gain;
        let mut m = nr.in_slots;
        while m != 0 {
            let j = m.trailing_zeros() as usize;
            m &= m - 1;
            sum += get(&self.s1[j * words..], c) as i32;
            if codi {
                sum += 2 * get(&self.s2[j * words..], c) as i32;
            }
        }
        let a = &mut self.activ[id];
        *a += sum;
        if *a > self.threshold {
            *a = 0;
            match nr.output {
                Some(k) => *fired |= 1 << k,
                None => set(&mut self.fire, c),
            }
        }
    }

    /// Phase 1: every cell's new value from what arrived.
    fn absorb(&mut self, inputs: u32) -> u32 {
        let w = self.words;
        let ns = self.slots.len();
        self.axon.fill(0);
        self.dend1.fill(0);
        self.dend2.fill(0);
        self.fire.fill(0);
        for j in 0..ns {
            let r = j * w..(j + 1) * w;
            let (s1, s2) = (&self.s1[r.clone()], &self.s2[r.clone()]);
            let (ra, rd) = (&self.recv_axon[r.clone()], &self.recv_dend[r.clone()]);
            for k in 0..w {
                self.axon[k] |= s1[k] & ra[k];
                let v1 = s1[k] & rd[k];
                if self.codi {
                    // Saturating add to 2: dend2 = "at least 2", dend1 = "at least 1".
                    let v2 = s2[k] & rd[k];
                    self.dend2[k] |= v2 | (self.dend1[k] & v1);
                    self.dend1[k] |= v1 | v2;
                } else {
                    self.dend1[k] |= v1;
                }
            }
            if self.codi {
                for k in 0..w {
                    self.relay[j * w + k] = self.s1[j * w + k] & self.recv_blank[j * w + k];
                }
            }
        }
        if self.codi {
            for k in 0..w {
                self.dend1[k] &= !self.dend2[k];
            }
        }
        let mut fired = 0;
        if self.gain != 0 {
            for id in 0..self.neurons.len() {
                self.update_neuron(id, &mut fired);
            }
        } else {
            for k in 0..w {
                let mut any = 0;
                for j in 0..ns {
                    any |= (self.s1[j * w + k] | self.s2[j * w + k]) & self.recv_neuron[j * w + k];
                }
                while any != 0 {
                    let c = k * 64 + any.trailing_zeros() as usize;
                    any &= any - 1;
                    let id = self.neuron_of_cell[c] as usize;
                    self.update_neuron(id, &mut fired);
                }
            }
        }
        for (k, &cell) in self.inputs.iter().enumerate() {
            if inputs >> k & 1 == 1 {
                set(&mut self.fire, cell as usize);
            }
        }
        fired
    }

    /// Phase 2: outgoing values, kicked into the next step's slots.
    fn emit(&mut self) {
        let w = self.words;
        for j in 0..self.slots.len() {
            let r = j * w..(j + 1) * w;
            let (ea, en, ed) = (&self.emit_axon[r.clone()], &self.emit_neuron[r.clone()], &self.emit_dend[r.clone()]);
            let relay = &self.relay[r.clone()];
            for k in 0..w {
                let mut o = (self.axon[k] & ea[k]) | (self.fire[k] & en[k]) | (self.dend1[k] & ed[k]);
                if self.codi {
                    o |= relay[k];
                }
                self.out1[k] = o;
            }
            shift(&mut self.s1[r.clone()], &self.out1, self.offsets[j]);
            if self.codi {
                for k in 0..w {
                    self.out1[k] = self.dend2[k] & ed[k];
                }
                shift(&mut self.s2[r], &self.out1, self.offsets[j]);
            }
        }
    }
}

impl Network for FastNet {
    fn reset(&mut self, init: &[i32]) {
        for (a, nr) in self.activ.iter_mut().zip(&self.neurons) {
            *a = init[nr.cell as usize];
        }
        for p in [&mut self.s1, &mut self.s2, &mut self.relay] {
            p.fill(0);
        }
    }

    fn step(&mut self, inputs: u32) -> u32 {
        let fired = self.absorb(inputs);
        self.emit();
        fired
    }

    fn activations(&self) -> Vec<i32> {
        let mut v = vec![0; self.n];
        for (a, nr) in self.activ.iter().zip(&self.neurons) {
            v[nr.cell as usize] = *a;
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shift_moves_bits_across_words_both_ways() {
        let mut src = vec![0u64; 3];
        set(&mut src, 70);
        set(&mut src, 130);
        let mut dst = vec![0u64; 3];
        shift(&mut dst, &src, 5);
        assert_eq!((get(&dst, 65), get(&dst, 125), dst.iter().map(|w| w.count_ones()).sum::<u32>()), (1, 1, 2));
        shift(&mut dst, &src, -64);
        assert_eq!((get(&dst, 134), dst.iter().map(|w| w.count_ones()).sum::<u32>()), (1, 1));
        shift(&mut dst, &src, 71);
        assert_eq!((get(&dst, 59), dst.iter().map(|w| w.count_ones()).sum::<u32>()), (1, 1));
    }
}
