//! Signalling on bit planes: the evaluation path.
//!
//! After growth the structure is fixed, so each rule becomes a mask. A plane
//! is one bit per cell (`u64` words, cell index order). Per active slot `j` the
//! network keeps the plane of values that arrived in that slot (`s1`, and `s2`
//! for the value 2 that only `codi` dendrites produce). Neuron activations are
//! bit-sliced counters: plane `b` holds bit `b` of every neuron's counter,
//! and a counter starts at `2^(B-1) - 1 - threshold`, so its top bit is set
//! exactly when the neuron fires; no comparison is needed.
//!
//! One step:
//! 1. word by word (this phase is cell-local): axons take their gate slot,
//!    dendrites OR (or saturate-add to 2) their slots, blank cells (`codi`)
//!    keep what arrived, neurons add their off-axis slots (and the gain) into
//!    their counters and fire; each cell's outgoing value per slot is written
//!    to a zero-padded plane;
//! 2. the kick: every slot's plane is shifted by its neighbour offset into the
//!    next step's `s1`.
//!
//! [`FastNet::for_outputs`] compiles only the cells that can change an output
//! spike and skips the words without any; the evaluator uses it.

use crate::grow::{CellType, Grown, Role};
use crate::oracle::threshold_of;
use crate::params::{Gating, SignalParams};
use crate::space::{opposite, SLOTS};
use crate::Network;

/// Counter planes available; enough for thresholds up to 1000.
const MAX_BITS: usize = 11;

/// The masks of one word (64 cells), per slot.
#[derive(Clone, Debug, Default)]
struct Masks {
    /// Cells that write slot `j`: axons (all, or per direction bit with
    /// signal gating), neurons and input cells on their axis, dendrites on
    /// their gate. Cell types are disjoint, so one mask serves all three.
    emit: [u64; SLOTS],
    /// Dendrites writing slot `j` (for the value 2 of `codi`).
    emit_dend: [u64; SLOTS],
    recv_axon: [u64; SLOTS],
    recv_dend: [u64; SLOTS],
    /// `recv_axon | recv_dend`: under `paper` an axon takes its gate slot and a
    /// dendrite ORs all its slots, so one pass serves both.
    recv_wire: [u64; SLOTS],
    recv_blank: [u64; SLOTS],
    recv_neuron: [u64; SLOTS],
    gain: u64,
    neurons: u64,
    /// Plane `b` marks the neurons whose counter bias has bit `b` set: what
    /// their counter holds at activation 0.
    rest: [u64; MAX_BITS],
}

/// The neuron state of one word.
#[derive(Clone, Debug, Default)]
struct Neurons {
    /// Bit-sliced neuron activations.
    activ: [u64; MAX_BITS],
    /// Neurons that fired this step.
    fire: u64,
    /// Input cells told to spike this step.
    input_fire: u64,
}

/// The bit-plane network.
#[derive(Clone, Debug)]
pub struct FastNet {
    n: usize,
    /// Words per plane.
    words: usize,
    slots: usize,
    /// Counter width: the smallest `B` with `2^(B-1)` above every threshold
    /// and at least one step's largest input.
    bits: usize,
    /// `2^(bits-1)`: a neuron's counter holds `activation + half - 1 -
    /// threshold`, so its top bit is set exactly when it fires.
    half: u32,
    /// Each cell's firing threshold (0 for cells that are not neurons).
    thresholds: Vec<u32>,
    codi: bool,
    masks: Vec<Masks>,
    /// Whether each word holds at least one compiled cell; the others stay
    /// silent.
    live: Vec<bool>,
    neurons_of: Vec<Neurons>,
    /// What arrived in each slot, `[word][slot]`: value 1 (any non-zero
    /// value in `paper`), and value 2 (`codi` only).
    s1: Vec<[u64; SLOTS]>,
    s2: Vec<[u64; SLOTS]>,
    /// Outgoing values before the kick, `[pad + word + pad][slot]`; the
    /// padding words stay zero, so the kick needs no bounds tests.
    out1: Vec<[u64; SLOTS]>,
    out2: Vec<[u64; SLOTS]>,
    pad: usize,
    /// Per slot: word offset and bit offset of the kick (`slot` even: towards
    /// higher indices, odd: lower; E, N, T are +, W, S, B are -).
    shifts: [(usize, u32); SLOTS],
    /// Word and bit of each input and output cell.
    inputs: Vec<(usize, u64)>,
    outputs: Vec<(usize, u64)>,
    /// No signal is in flight: the last step sent nothing (or the net was
    /// just reset). With no input spike and no gain, a step then changes
    /// nothing and fires no output, so [`Network::step`] skips it.
    quiet: bool,
    /// Some neuron adds a gain every step (`codi`): it is never quiet.
    gain: bool,
    /// The bits of [`Network::step`]'s inputs that name an input cell.
    input_mask: u32,
    /// Per word: its out planes or fire plane may be non-zero (it acted in
    /// its last step).
    busy: Vec<bool>,
}

/// Word and bit of cell `i`.
fn bit(i: usize) -> (usize, u64) {
    (i >> 6, 1u64 << (i & 63))
}

/// Adds the 1-bit planes `carry` at bit `from` into the `B`-bit sliced counter `a`.
#[inline(always)]
fn add<const B: usize>(a: &mut [u64; MAX_BITS], mut carry: u64, from: usize) {
    for plane in &mut a[from..B] {
        let c = *plane & carry;
        *plane ^= carry;
        carry = c;
    }
}

/// Phase 1 and the outgoing values of word `k`, for `NS` slots and `B`-bit
/// counters.
#[inline(always)]
// The slot loops index several parallel per-slot arrays at once.
#[allow(clippy::needless_range_loop)]
fn word<const NS: usize, const CODI: bool, const B: usize>(
    m: &Masks,
    c: &mut Neurons,
    s1: &[u64; SLOTS],
    s2: &[u64; SLOTS],
    out1: &mut [u64; SLOTS],
    out2: &mut [u64; SLOTS],
) -> u64 {
    let s: [u64; NS] = std::array::from_fn(|j| s1[j]);
    let t: [u64; NS] = std::array::from_fn(|j| if CODI { s2[j] } else { 0 });
    let mut heard = if CODI { m.gain } else { 0 };
    for ((s, t), rn) in s.iter().zip(&t).zip(&m.recv_neuron) {
        heard |= (s | t) & rn;
    }
    // A neuron with no input this step cannot fire: its activation is at most
    // the threshold since its last step.
    let mut fire = 0;
    if heard != 0 {
        let a = &mut c.activ;
        for j in 0..NS {
            add::<B>(a, s[j] & m.recv_neuron[j], 0);
            if CODI {
                add::<B>(a, t[j] & m.recv_neuron[j], 1);
            }
        }
        if CODI {
            add::<B>(a, m.gain, 0);
        }
        // Counters hold activation + bias: the top bit is set exactly when the
        // activation exceeds the threshold. A neuron that fires goes back to
        // the bias (activation 0).
        fire = a[B - 1] & m.neurons;
        for (plane, r) in a.iter_mut().zip(&m.rest).take(B) {
            *plane = (*plane & !fire) | (fire & r);
        }
    }
    let (mut wire, mut ge1, mut ge2) = (0u64, 0u64, 0u64);
    for j in 0..NS {
        if CODI {
            wire |= s[j] & m.recv_axon[j];
            let v1 = s[j] & m.recv_dend[j];
            let v2 = t[j] & m.recv_dend[j];
            ge2 |= v2 | (ge1 & v1);
            ge1 |= v1 | v2;
        } else {
            wire |= s[j] & m.recv_wire[j];
        }
    }
    c.fire = fire;
    // Axon, neuron and dendrite bits are at cells of different types.
    let act = wire | fire | c.input_fire | (ge1 & !ge2);
    let mut sent = 0;
    for j in 0..NS {
        let o = act & m.emit[j];
        if CODI {
            // A blank cell passes on what arrived (values 0 or 1).
            out1[j] = o | (s[j] & m.recv_blank[j]);
            out2[j] = ge2 & m.emit_dend[j];
            sent |= out1[j] | out2[j];
        } else {
            out1[j] = o;
            sent |= o;
        }
    }
    sent
}

/// The kick on bit planes: slot `j` of cell `c` receives what cell `c + off_j`
/// wrote into slot `j`. `(x << 1) << (63 - r)` is `x << (64 - r)` for `r` in
/// `1..=63` and 0 for `r = 0`, so no shift amount needs a test.
#[inline(always)]
fn kick<const NS: usize>(
    s: &mut [[u64; SLOTS]],
    out: &[[u64; SLOTS]],
    shifts: &[(usize, u32); SLOTS],
    words: usize,
    pad: usize,
) {
    let s = &mut s[..words];
    for j in 0..NS {
        let (q, r) = shifts[j];
        // Even slots take from higher indices (word w + q and the next one),
        // odd slots from lower (word w - q and the one before).
        let start = if j % 2 == 0 { pad + q } else { pad - q - 1 };
        let (a, b) = (&out[start..start + words], &out[start + 1..start + 1 + words]);
        for ((d, x), y) in s.iter_mut().zip(a).zip(b) {
            d[j] = if j % 2 == 0 {
                x[j] >> r | (y[j] << 1) << (63 - r)
            } else {
                y[j] << r | (x[j] >> 1) >> (63 - r)
            };
        }
    }
}

/// Which slots a cell writes and which it reads (only slots with a neighbour).
#[derive(Clone, Copy, Debug, Default)]
struct Wiring {
    emits: u8,
    hears: u8,
}

fn wiring(grown: &Grown, params: &SignalParams, active: &[usize], i: usize) -> Wiring {
    let gate = grown.gates[i] as usize;
    let mut w = Wiring::default();
    for &j in active {
        let valid = grown.dims.neighbour(i, j).is_some();
        let on_axis = j == gate || j == opposite(gate);
        let (emits, hears) = match grown.types[i] {
            CellType::Blank => (params.blank_relay(), params.blank_relay()),
            CellType::Axon => (
                params.gating == Gating::Growth || grown.dirs[i] >> j & 1 == 1,
                j == gate,
            ),
            CellType::Dendrite => (j == gate, true),
            CellType::Neuron => match grown.roles[i] {
                Role::Input(_) => (on_axis, false),
                Role::Output(_) => (false, true),
                Role::Plain => (on_axis, !on_axis),
            },
        };
        w.emits |= (emits as u8) << j;
        w.hears |= ((hears && valid) as u8) << j;
    }
    w
}

/// Cells reachable from a spontaneous source and able to reach an output.
fn relevant(grown: &Grown, params: &SignalParams, wiring: &[Wiring]) -> Vec<bool> {
    let n = wiring.len();
    let dims = grown.dims;
    // Edge sender -> receiver when the receiver hears slot j and its
    // neighbour on side j writes slot j.
    let mut fwd: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut back: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (c, w) in wiring.iter().enumerate() {
        for j in 0..SLOTS {
            if w.hears >> j & 1 == 1 {
                if let Some(s) = dims.neighbour(c, j) {
                    if wiring[s].emits >> j & 1 == 1 {
                        fwd[s].push(c as u32);
                        back[c].push(s as u32);
                    }
                }
            }
        }
    }
    let spontaneous = |i: usize| match (grown.types[i], grown.roles[i]) {
        (CellType::Neuron, Role::Input(_)) => true,
        (CellType::Neuron, _) => params.gain() > 0,
        _ => false,
    };
    let reach = |starts: Vec<usize>, edges: &[Vec<u32>]| {
        let mut seen = vec![false; n];
        let mut stack = starts;
        for &s in &stack {
            seen[s] = true;
        }
        while let Some(u) = stack.pop() {
            for &v in &edges[u] {
                if !seen[v as usize] {
                    seen[v as usize] = true;
                    stack.push(v as usize);
                }
            }
        }
        seen
    };
    let from_sources = reach((0..n).filter(|&i| spontaneous(i)).collect(), &fwd);
    let to_outputs = reach(grown.io.outputs.clone(), &back);
    (0..n).map(|i| from_sources[i] && to_outputs[i]).collect()
}

impl FastNet {
    /// Compiles `grown` for `params`, every cell included.
    pub fn new(grown: &Grown, params: SignalParams) -> Self {
        Self::compile(grown, params, false)
    }

    /// Compiles only the cells that can change an output spike: those both
    /// reachable from a cell that can fire on its own (input cells; every
    /// neuron under `codi`, whose gain makes it fire) and able to reach an
    /// output neuron. The output spikes are the same as [`FastNet::new`]'s;
    /// the activations of the neurons left out are not tracked (reported 0).
    pub fn for_outputs(grown: &Grown, params: SignalParams) -> Self {
        Self::compile(grown, params, true)
    }

    fn compile(grown: &Grown, params: SignalParams, prune: bool) -> Self {
        let dims = grown.dims;
        let n = dims.cells();
        let words = n.div_ceil(64);
        let active = dims.active_slots();
        let thresholds: Vec<u32> = (0..n)
            .map(|i| match grown.types[i] {
                CellType::Neuron => threshold_of(grown.roles[i], &params).max(0) as u32,
                _ => 0,
            })
            .collect();
        let top = thresholds.iter().copied().max().unwrap_or(0);
        // A counter holds activation + bias with bias = 2^(B-1) - 1 - threshold,
        // so it reaches 2^(B-1) exactly when the activation exceeds the
        // threshold, and never 2^B: activation <= threshold + one step's input.
        let max_step = params.gain() as u32 + active.len() as u32 * params.dendrite_cap() as u32;
        let half = (top + 1).max(max_step).next_power_of_two();
        let bits = half.trailing_zeros() as usize + 1;
        assert!(
            bits <= MAX_BITS,
            "threshold {top} is beyond what SignalParams::validate allows"
        );
        // Slots run in the order E, W, N, S, T, B with inactive pairs left
        // empty, so even slots shift towards higher indices and odd ones lower.
        let mut shifts = [(0usize, 0u32); SLOTS];
        for &s in &active {
            let k = dims.offset(s).unsigned_abs();
            shifts[s] = (k / 64, (k % 64) as u32);
        }
        let pad = shifts.iter().map(|&(q, _)| q + 1).max().unwrap_or(1);
        let wiring: Vec<Wiring> = (0..n).map(|i| wiring(grown, &params, &active, i)).collect();
        let keep = if prune {
            relevant(grown, &params, &wiring)
        } else {
            vec![true; n]
        };
        let mut masks = vec![Masks::default(); words];
        for (i, wi) in wiring.iter().enumerate().filter(|(i, _)| keep[*i]) {
            let (w, b) = bit(i);
            let m = &mut masks[w];
            let role = grown.roles[i];
            if grown.types[i] == CellType::Neuron && !matches!(role, Role::Input(_)) {
                m.neurons |= b;
                if params.gain() > 0 {
                    m.gain |= b;
                }
                let bias = half - 1 - thresholds[i];
                for (p, plane) in m.rest.iter_mut().enumerate() {
                    if bias >> p & 1 == 1 {
                        *plane |= b;
                    }
                }
            }
            for &j in &active {
                let (emits, hears) = (wi.emits >> j & 1 == 1, wi.hears >> j & 1 == 1);
                let mark = |p: &mut [u64; SLOTS], yes: bool| {
                    if yes {
                        p[j] |= b;
                    }
                };
                match grown.types[i] {
                    CellType::Blank => mark(&mut m.recv_blank, hears),
                    CellType::Axon => {
                        mark(&mut m.emit, emits);
                        mark(&mut m.recv_axon, hears);
                    }
                    CellType::Dendrite => {
                        mark(&mut m.emit, emits);
                        mark(&mut m.emit_dend, emits);
                        mark(&mut m.recv_dend, hears);
                    }
                    CellType::Neuron => {
                        mark(&mut m.emit, emits);
                        mark(&mut m.recv_neuron, hears);
                    }
                }
            }
        }
        let live: Vec<bool> = (0..words)
            .map(|w| (0..64).any(|k| w * 64 + k < n && keep[w * 64 + k]))
            .collect();
        for m in &mut masks {
            m.recv_wire = std::array::from_fn(|j| m.recv_axon[j] | m.recv_dend[j]);
        }
        let gain = masks.iter().any(|m| m.gain != 0);
        FastNet {
            quiet: true,
            gain,
            input_mask: (0..grown.io.inputs.len().min(32)).fold(0, |m, k| m | 1 << k),
            busy: vec![false; words],
            n,
            words,
            slots: if dims.z() > 1 { 6 } else { 4 },
            bits,
            half,
            thresholds,
            codi: params.dendrite_cap() > 1,
            masks,
            live,
            neurons_of: vec![Neurons::default(); words],
            s1: vec![[0; SLOTS]; words],
            s2: vec![[0; SLOTS]; words],
            out1: vec![[0; SLOTS]; words + 2 * pad],
            out2: vec![[0; SLOTS]; words + 2 * pad],
            pad,
            shifts,
            inputs: grown.io.inputs.iter().map(|&i| bit(i)).collect(),
            outputs: grown.io.outputs.iter().map(|&i| bit(i)).collect(),
        }
    }

    /// Counter widths other than the common ones.
    fn step_any<const NS: usize>(&mut self, codi: bool, bits: usize) {
        match (codi, bits) {
            (false, ..=2) => self.step_with::<NS, false, 2>(),
            (false, 3) => self.step_with::<NS, false, 3>(),
            (false, 4) => self.step_with::<NS, false, 4>(),
            (false, 5) => self.step_with::<NS, false, 5>(),
            (false, 6) => self.step_with::<NS, false, 6>(),
            (false, 7) => self.step_with::<NS, false, 7>(),
            (false, 8) => self.step_with::<NS, false, 8>(),
            (false, 9) => self.step_with::<NS, false, 9>(),
            (false, 10) => self.step_with::<NS, false, 10>(),
            (false, _) => self.step_with::<NS, false, MAX_BITS>(),
            (true, 6) => self.step_with::<NS, true, 6>(),
            (true, _) => self.step_with::<NS, true, MAX_BITS>(),
        }
    }

    fn step_with<const NS: usize, const CODI: bool, const B: usize>(&mut self) {
        let (words, pad) = (self.words, self.pad);
        let out1 = &mut self.out1[pad..pad + words];
        let out2 = &mut self.out2[pad..pad + words];
        let cells = self.masks.iter().zip(&self.live).zip(self.neurons_of.iter_mut());
        let planes = self.s1.iter().zip(&self.s2).zip(out1.iter_mut().zip(out2.iter_mut()));
        let mut sent = 0;
        let gain = self.gain;
        for ((((m, &live), c), ((s1, s2), (o1, o2))), busy) in cells.zip(planes).zip(self.busy.iter_mut()) {
            // A word without compiled cells writes nothing, ever (its out
            // planes stay 0 from the start).
            if !live {
                continue;
            }
            // Nothing arrived and no input spikes: no cell of the word acts,
            // so it sends nothing and fires nothing. If it was idle the step
            // before too, its planes already say so.
            let arrived = (0..NS).fold(0, |a, j| a | s1[j] | if CODI { s2[j] } else { 0 });
            if arrived | c.input_fire == 0 && !gain {
                if *busy {
                    o1[..NS].fill(0);
                    o2[..NS].fill(0);
                    c.fire = 0;
                    *busy = false;
                }
                continue;
            }
            let w = word::<NS, CODI, B>(m, c, s1, s2, o1, o2);
            *busy = w | c.fire != 0;
            sent |= w;
        }
        self.quiet = sent == 0;
        kick::<NS>(&mut self.s1, &self.out1, &self.shifts, words, pad);
        if CODI {
            kick::<NS>(&mut self.s2, &self.out2, &self.shifts, words, pad);
        }
    }
}

impl Network for FastNet {
    fn reset(&mut self, init: &[i32]) {
        for c in &mut self.neurons_of {
            *c = Neurons::default();
        }
        self.s1.fill([0; SLOTS]);
        self.s2.fill([0; SLOTS]);
        self.quiet = true;
        for w in 0..self.words {
            if self.busy[w] {
                self.out1[self.pad + w] = [0; SLOTS];
                self.out2[self.pad + w] = [0; SLOTS];
                self.busy[w] = false;
            }
        }
        for (i, &v) in init.iter().enumerate().take(self.n) {
            let (w, b) = bit(i);
            if self.masks[w].neurons & b != 0 {
                let t = self.thresholds[i];
                let v = v.clamp(0, t as i32) as u32 + self.half - 1 - t;
                for (p, plane) in self.neurons_of[w].activ.iter_mut().enumerate().take(self.bits) {
                    if v >> p & 1 == 1 {
                        *plane |= b;
                    }
                }
            }
        }
    }

    fn step(&mut self, inputs: u32) -> u32 {
        // Nothing in flight, nothing coming in: every cell keeps its state,
        // no neuron hears anything, so none fires (the outputs included).
        // The fire planes are only read in the step that sets them.
        if self.quiet && !self.gain && inputs & self.input_mask == 0 {
            return 0;
        }
        let mut rest = inputs;
        while rest != 0 {
            let k = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if let Some(&(w, b)) = self.inputs.get(k) {
                self.neurons_of[w].input_fire |= b;
            }
        }
        // 2-D spaces run the four in-plane slots, others all six (slots without
        // neighbours have empty masks); counters run at the smallest width
        // that holds them.
        match (self.slots == 4, self.codi, self.bits) {
            (true, false, 3) => self.step_with::<4, false, 3>(),
            (true, false, 4) => self.step_with::<4, false, 4>(),
            (true, true, 6) => self.step_with::<4, true, 6>(),
            (false, false, 4) => self.step_with::<6, false, 4>(),
            (false, true, 6) => self.step_with::<6, true, 6>(),
            (true, codi, b) => self.step_any::<4>(codi, b),
            (false, codi, b) => self.step_any::<6>(codi, b),
        }
        let mut rest = inputs;
        while rest != 0 {
            let k = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if let Some(&(w, _)) = self.inputs.get(k) {
                self.neurons_of[w].input_fire = 0;
            }
        }
        let mut fired = 0;
        for (k, &(w, b)) in self.outputs.iter().enumerate() {
            fired |= ((self.neurons_of[w].fire & b != 0) as u32) << k;
        }
        fired
    }

    fn activations(&self) -> Vec<i32> {
        (0..self.n)
            .map(|i| {
                let (w, b) = bit(i);
                if self.masks[w].neurons & b == 0 {
                    return 0;
                }
                let a = &self.neurons_of[w].activ;
                let v: i32 = (0..self.bits).map(|p| ((a[p] & b != 0) as i32) << p).sum();
                v - (self.half - 1 - self.thresholds[i]) as i32
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(bits_at: &[usize], words: usize) -> Vec<u64> {
        let mut p = vec![0; words];
        for &i in bits_at {
            p[i / 64] |= 1 << (i % 64);
        }
        p
    }

    fn ones(p: &[u64]) -> Vec<usize> {
        (0..p.len() * 64).filter(|&i| p[i / 64] >> (i % 64) & 1 == 1).collect()
    }

    #[test]
    fn kick_moves_bits_across_words_both_ways() {
        // Slot 0 shifts by +off (receives from higher indices), slot 1 by -off.
        for (off, slot, want) in [
            (5, 0, vec![65, 125]),
            (64, 1, vec![134]),
            (71, 0, vec![59]),
            (1, 1, vec![71, 131]),
            (65, 1, vec![135]),
            (64, 0, vec![6, 66]),
            (128, 0, vec![2]),
        ] {
            let (words, pad) = (3, 3);
            let mut out = vec![[0u64; SLOTS]; words + 2 * pad];
            for (w, v) in plane(&[70, 130], words).into_iter().enumerate() {
                out[pad + w][slot] = v;
            }
            let mut shifts = [(0usize, 0u32); SLOTS];
            shifts[slot] = (off / 64, (off % 64) as u32);
            let mut s = vec![[!0u64; SLOTS]; words];
            kick::<2>(&mut s, &out, &shifts, words, pad);
            let got: Vec<u64> = s.iter().map(|x| x[slot]).collect();
            assert_eq!(ones(&got), want, "offset {off} slot {slot}");
        }
    }

    #[test]
    fn bit_sliced_counters_add() {
        let mut a = [0u64; MAX_BITS];
        for _ in 0..5 {
            add::<4>(&mut a, 0b01, 0);
        }
        add::<4>(&mut a, 0b11, 1);
        // Cell 0: 5 + 2 = 7 (bits 1, 1, 1); cell 1: 2 (bits 0, 1, 0).
        assert_eq!((a[0] & 1, a[1] & 1, a[2] & 1), (1, 1, 1));
        assert_eq!((a[0] >> 1 & 1, a[1] >> 1 & 1, a[2] >> 1 & 1), (0, 1, 0));
    }
}
