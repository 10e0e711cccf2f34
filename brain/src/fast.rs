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
//! 1. block by block (this phase is cell-local): axons take their gate slot,
//!    dendrites OR (or saturate-add to 2) their slots, blank cells (`codi`)
//!    keep what arrived, neurons add their off-axis slots (and the gain) into
//!    their counters and fire; each cell's outgoing value per slot is written
//!    to a zero-padded plane;
//! 2. the kick: every slot's plane is shifted by its neighbour offset into
//!    what the next step receives.
//!
//! The kick is not a pass of its own: the outgoing planes are kept for two
//! steps (written to one buffer, read from the other), and each block reads
//! what it receives straight from its neighbours' outgoing planes of the
//! step before. Blocks are four words ([`V`]), so the compiler emits 256-bit
//! operations where the CPU has AVX2 (chosen at run time; the results are
//! the same bits either way) and 128-bit ones elsewhere.
//! [`Network::run`] takes a robot step's K CA steps in one call, so the
//! kernel for the space's slot count, rule set and counter width is chosen
//! once per robot step, not per CA step.
//!
//! [`FastNet::for_outputs`] compiles only the cells that can change an output
//! spike and skips the blocks without any; the evaluator uses it.

use std::ops::{BitAnd, BitOr, BitOrAssign, BitXor, BitXorAssign, Not};

use crate::grow::{neighbours, CellType, Grown, Role, NONE};
use crate::oracle::threshold_of;
use crate::params::{Gating, SignalParams};
use crate::space::{opposite, SLOTS};
use crate::Network;

/// Counter planes available; enough for thresholds up to 1000.
const MAX_BITS: usize = 11;

/// Words per block.
const LANES: usize = 4;

/// Four words (256 cells) handled as one value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
struct V([u64; LANES]);

macro_rules! lanewise {
    ($($tr:ident $f:ident $op:tt;)*) => {$(
        impl $tr for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: V) -> V {
                V(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
    )*};
}
lanewise! {
    BitAnd bitand &;
    BitOr bitor |;
    BitXor bitxor ^;
}

impl BitOrAssign for V {
    #[inline(always)]
    fn bitor_assign(&mut self, o: V) {
        *self = *self | o;
    }
}

impl BitXorAssign for V {
    #[inline(always)]
    fn bitxor_assign(&mut self, o: V) {
        *self = *self ^ o;
    }
}

impl Not for V {
    type Output = V;
    #[inline(always)]
    fn not(self) -> V {
        V(self.0.map(|x| !x))
    }
}

impl V {
    const ZERO: V = V([0; LANES]);

    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &x| a | x) != 0
    }

    #[inline(always)]
    fn store(self, p: &mut [u64]) {
        p[..LANES].copy_from_slice(&self.0);
    }

    #[inline(always)]
    fn shr(self, r: u32) -> V {
        V(self.0.map(|x| x >> r))
    }

    #[inline(always)]
    fn shl(self, r: u32) -> V {
        V(self.0.map(|x| x << r))
    }
}

/// The masks of one block (256 cells), per slot.
#[derive(Clone, Debug, Default)]
struct Masks {
    /// Cells that write slot `j`: axons (all, or per direction bit with
    /// signal gating), neurons and input cells on their axis, dendrites on
    /// their gate. Cell types are disjoint, so one mask serves all three.
    emit: [V; SLOTS],
    /// Dendrites writing slot `j` (for the value 2 of `codi`).
    emit_dend: [V; SLOTS],
    recv_axon: [V; SLOTS],
    recv_dend: [V; SLOTS],
    /// `recv_axon | recv_dend`: under `paper` an axon takes its gate slot and a
    /// dendrite ORs all its slots, so one pass serves both.
    recv_wire: [V; SLOTS],
    recv_blank: [V; SLOTS],
    recv_neuron: [V; SLOTS],
    gain: V,
    neurons: V,
    /// Plane `b` marks the neurons whose counter bias has bit `b` set: what
    /// their counter holds at activation 0.
    rest: [V; MAX_BITS],
}

/// The neuron state of one block.
#[derive(Clone, Debug, Default)]
struct Neurons {
    /// Bit-sliced neuron activations.
    activ: [V; MAX_BITS],
    /// Neurons that fired this step.
    fire: V,
    /// Input cells told to spike this step.
    input_fire: V,
}

/// Where a cell's bit is: block, word in the block, bit in the word.
#[derive(Clone, Copy, Debug)]
struct At {
    block: usize,
    lane: usize,
    bit: u64,
}

/// The bit of cell `i`.
fn at(i: usize) -> At {
    At {
        block: i / (64 * LANES),
        lane: (i / 64) % LANES,
        bit: 1u64 << (i & 63),
    }
}

/// The bit-plane network.
#[derive(Clone, Debug)]
pub struct FastNet {
    n: usize,
    /// Words per outgoing plane: `blocks * LANES + 2 * pad`.
    ostride: usize,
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
    /// Whether each block holds at least one compiled cell; the others stay
    /// silent.
    live: Vec<bool>,
    neurons_of: Vec<Neurons>,
    /// Outgoing values before the kick, slot-major with `pad` zero words on
    /// either side of each slot's plane, so the kick needs no bounds tests:
    /// value 1 (any non-zero value in `paper`), and value 2 (`codi` only).
    /// Buffer `cur` holds the last step's, the other the step's before.
    out1: [Vec<u64>; 2],
    out2: [Vec<u64>; 2],
    cur: usize,
    pad: usize,
    /// Per slot: where its received words start in an outgoing buffer (the
    /// kick's word offset, and the pad), the kick's bit offset, and whether
    /// it takes from higher indices (even slots: E, N, T) or lower.
    from: [(usize, u32, bool); SLOTS],
    /// Each input and output cell's bit.
    inputs: Vec<At>,
    outputs: Vec<At>,
    /// No signal is in flight: the last step sent nothing (or the net was
    /// just reset). With no input spike and no gain, a step then changes
    /// nothing and fires no output, so it is skipped.
    quiet: bool,
    /// Some neuron adds a gain every step (`codi`): it is never quiet.
    gain: bool,
    /// The bits of [`Network::step`]'s inputs that name an input cell.
    input_mask: u32,
    /// Per buffer and block: its out planes there may be non-zero.
    busy: [Vec<bool>; 2],
    /// The CPU has AVX2: the kernel compiled for it is used.
    avx2: bool,
}

/// Adds the 1-bit planes `carry` at bit `from` into the `B`-bit sliced counter `a`.
#[inline(always)]
fn add<const B: usize>(a: &mut [V; MAX_BITS], mut carry: V, from: usize) {
    for plane in &mut a[from..B] {
        let c = *plane & carry;
        *plane ^= carry;
        carry = c;
    }
}

/// Phase 1 of one block for `NS` slots and `B`-bit counters: updates its
/// neurons and returns each slot's outgoing values (value 1, value 2).
#[inline(always)]
// The slot loops index several parallel per-slot arrays at once.
#[allow(clippy::needless_range_loop)]
fn block<const NS: usize, const CODI: bool, const B: usize>(
    m: &Masks,
    c: &mut Neurons,
    s: [V; NS],
    t: [V; NS],
) -> ([V; NS], [V; NS]) {
    let mut heard = if CODI { m.gain } else { V::ZERO };
    for j in 0..NS {
        heard |= (s[j] | t[j]) & m.recv_neuron[j];
    }
    // A neuron with no input this step cannot fire: its activation is at most
    // the threshold since its last step.
    let mut fire = V::ZERO;
    if heard.any() {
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
        let keep = !fire;
        for (plane, &r) in a.iter_mut().zip(&m.rest).take(B) {
            *plane = (*plane & keep) | (fire & r);
        }
    }
    let (mut wire, mut ge1, mut ge2) = (V::ZERO, V::ZERO, V::ZERO);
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
    let mut o1 = [V::ZERO; NS];
    let mut o2 = [V::ZERO; NS];
    for j in 0..NS {
        o1[j] = act & m.emit[j];
        if CODI {
            // A blank cell passes on what arrived (values 0 or 1).
            o1[j] |= s[j] & m.recv_blank[j];
            o2[j] = ge2 & m.emit_dend[j];
        }
    }
    (o1, o2)
}

/// The kick on bit planes, for one block: slot `j` of cell `c` receives what
/// cell `c + off_j` wrote into slot `j`, with `off_j = 64 q + r`. `src` starts
/// at the first of the two words that feed the block's first word: word
/// `q` past it for even slots (towards higher indices), `q + 1` before it for
/// odd ones. `(x << 1) << (63 - r)` is `x << (64 - r)` for `r` in `1..=63`
/// and 0 for `r = 0`, so no shift amount needs a test.
#[inline(always)]
fn gather(src: &[u64], r: u32, even: bool) -> V {
    // One bounds check for the five words, and no panic (the planes' padding
    // makes the check always pass): a closure that cannot panic lets the
    // compiler keep what it returns in registers.
    let Some(w) = src.first_chunk::<{ LANES + 1 }>() else {
        return V::ZERO;
    };
    let x = V(std::array::from_fn(|i| w[i]));
    let y = V(std::array::from_fn(|i| w[i + 1]));
    if even {
        x.shr(r) | y.shl(1).shl(63 - r)
    } else {
        y.shl(r) | x.shr(1).shr(63 - r)
    }
}

/// Which slots a cell writes and which it reads (only slots with a neighbour).
#[derive(Clone, Copy, Debug, Default)]
struct Wiring {
    emits: u8,
    hears: u8,
}

fn wiring(grown: &Grown, params: &SignalParams, active: &[usize], nb: &[u32; SLOTS], i: usize) -> Wiring {
    let gate = grown.gates[i] as usize;
    let mut w = Wiring::default();
    for &j in active {
        let valid = nb[j] != NONE;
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
fn relevant(grown: &Grown, params: &SignalParams, wiring: &[Wiring], nbrs: &[[u32; SLOTS]]) -> Vec<bool> {
    let n = wiring.len();
    // Edge sender -> receiver when the receiver hears slot j and its
    // neighbour on side j writes slot j. A cell hears each slot from one
    // neighbour and writes each slot to one, so the edges fit a cell's row
    // of SLOTS ([`NONE`]: no edge).
    let mut fwd = vec![[NONE; SLOTS]; n];
    let mut back = vec![[NONE; SLOTS]; n];
    for (c, (w, nb)) in wiring.iter().zip(nbrs).enumerate() {
        for (j, &s) in nb.iter().enumerate() {
            if w.hears >> j & 1 == 1 && s != NONE && wiring[s as usize].emits >> j & 1 == 1 {
                fwd[s as usize][j] = c as u32;
                back[c][j] = s;
            }
        }
    }
    let spontaneous = |i: usize| match (grown.types[i], grown.roles[i]) {
        (CellType::Neuron, Role::Input(_)) => true,
        (CellType::Neuron, _) => params.gain() > 0,
        _ => false,
    };
    let reach = |starts: Vec<usize>, edges: &[[u32; SLOTS]]| {
        let mut seen = vec![false; n];
        let mut stack = starts;
        for &s in &stack {
            seen[s] = true;
        }
        while let Some(u) = stack.pop() {
            for &v in &edges[u] {
                if v != NONE && !seen[v as usize] {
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
        let blocks = n.div_ceil(64 * LANES);
        let active = dims.active_slots();
        let slots = if dims.z() > 1 { 6 } else { 4 };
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
        let ostride = blocks * LANES + 2 * pad;
        let from = std::array::from_fn(|j| {
            let (q, r) = shifts[j];
            let start = if j % 2 == 0 { pad + q } else { pad - q - 1 };
            (j * ostride + start, r, j % 2 == 0)
        });
        let nbrs = neighbours(dims);
        let wiring: Vec<Wiring> = (0..n).map(|i| wiring(grown, &params, &active, &nbrs[i], i)).collect();
        let keep = if prune {
            relevant(grown, &params, &wiring, &nbrs)
        } else {
            vec![true; n]
        };
        let mut masks = vec![Masks::default(); blocks];
        let mut live = vec![false; blocks];
        for (i, wi) in wiring.iter().enumerate().filter(|(i, _)| keep[*i]) {
            let At { block, lane, bit: b } = at(i);
            live[block] = true;
            let m = &mut masks[block];
            let role = grown.roles[i];
            if grown.types[i] == CellType::Neuron && !matches!(role, Role::Input(_)) {
                m.neurons.0[lane] |= b;
                if params.gain() > 0 {
                    m.gain.0[lane] |= b;
                }
                let bias = half - 1 - thresholds[i];
                for (p, plane) in m.rest.iter_mut().enumerate() {
                    if bias >> p & 1 == 1 {
                        plane.0[lane] |= b;
                    }
                }
            }
            for &j in &active {
                let (emits, hears) = (wi.emits >> j & 1 == 1, wi.hears >> j & 1 == 1);
                let mark = |p: &mut [V; SLOTS], yes: bool| {
                    if yes {
                        p[j].0[lane] |= b;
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
        for m in &mut masks {
            m.recv_wire = std::array::from_fn(|j| m.recv_axon[j] | m.recv_dend[j]);
        }
        let gain = masks.iter().any(|m| m.gain.any());
        let codi = params.dendrite_cap() > 1;
        FastNet {
            quiet: true,
            gain,
            input_mask: (0..grown.io.inputs.len().min(32)).fold(0, |m, k| m | 1 << k),
            busy: [vec![false; blocks], vec![false; blocks]],
            n,
            ostride,
            slots,
            bits,
            half,
            thresholds,
            codi,
            masks,
            live,
            neurons_of: vec![Neurons::default(); blocks],
            out1: [vec![0; slots * ostride], vec![0; slots * ostride]],
            out2: if codi {
                [vec![0; slots * ostride], vec![0; slots * ostride]]
            } else {
                [Vec::new(), Vec::new()]
            },
            cur: 0,
            pad,
            from,
            inputs: grown.io.inputs.iter().map(|&i| at(i)).collect(),
            outputs: grown.io.outputs.iter().map(|&i| at(i)).collect(),
            avx2: has_avx2(),
        }
    }

    /// The same network run by the portable kernel even where the CPU has
    /// AVX2 (for tests that check both give the same bits).
    #[doc(hidden)]
    pub fn portable(mut self) -> Self {
        self.avx2 = false;
        self
    }

    /// Picks the kernel for the space's slot count, rule set and counter
    /// width, and runs it over `inputs`. 2-D spaces run the four in-plane
    /// slots, others all six (slots without neighbours have empty masks).
    #[inline(always)]
    fn run_in(&mut self, inputs: &[u32], counts: &mut [u32]) {
        match (self.slots == 4, self.codi, self.bits) {
            (true, false, ..=2) => self.run_with::<4, false, 2>(inputs, counts),
            (true, false, 3) => self.run_with::<4, false, 3>(inputs, counts),
            (true, false, 4) => self.run_with::<4, false, 4>(inputs, counts),
            (true, false, 5) => self.run_with::<4, false, 5>(inputs, counts),
            (true, true, 6) => self.run_with::<4, true, 6>(inputs, counts),
            (false, false, ..=4) => self.run_with::<6, false, 4>(inputs, counts),
            (false, false, 5) => self.run_with::<6, false, 5>(inputs, counts),
            (false, true, 6) => self.run_with::<6, true, 6>(inputs, counts),
            // Wider counters (higher thresholds) are rare: one kernel each
            // for the widest.
            (true, codi, _) => self.run_wide::<4>(codi, inputs, counts),
            (false, codi, _) => self.run_wide::<6>(codi, inputs, counts),
        }
    }

    #[inline(always)]
    fn run_wide<const NS: usize>(&mut self, codi: bool, inputs: &[u32], counts: &mut [u32]) {
        if codi {
            self.run_with::<NS, true, MAX_BITS>(inputs, counts);
        } else {
            self.run_with::<NS, false, MAX_BITS>(inputs, counts);
        }
    }

    /// AVX2 build of [`FastNet::run_in`].
    ///
    /// # Safety
    /// Only on a CPU with AVX2 (`self.avx2`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    unsafe fn run_avx2(&mut self, inputs: &[u32], counts: &mut [u32]) {
        self.run_in(inputs, counts);
    }

    #[inline(always)]
    fn run_with<const NS: usize, const CODI: bool, const B: usize>(&mut self, inputs: &[u32], counts: &mut [u32]) {
        // What the CA steps read and write, borrowed once a robot step.
        let FastNet {
            ostride,
            pad,
            gain,
            from,
            input_mask,
            inputs: ref cells,
            ref outputs,
            ref masks,
            ref live,
            ref mut neurons_of,
            ref mut out1,
            ref mut out2,
            ref mut busy,
            ref mut cur,
            ref mut quiet,
            ..
        } = *self;
        let k = Kernel {
            ostride,
            pad,
            gain,
            from,
            masks,
            live,
        };
        for &step in inputs {
            // Nothing in flight, nothing coming in: every cell keeps its
            // state, no neuron hears anything, so none fires (the outputs
            // included). The fire planes are only read in the step that sets
            // them.
            if *quiet && !gain && step & input_mask == 0 {
                continue;
            }
            // Mark the input cells named by the bits of `step`.
            let mut rest = step & input_mask;
            while rest != 0 {
                let k = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let At { block, lane, bit } = cells[k];
                neurons_of[block].input_fire.0[lane] |= bit;
            }
            let (sent, fired) = k.step::<NS, CODI, B>(neurons_of, out1, out2, &mut busy[..], cur);
            *quiet = !sent;
            // Only the loop above sets these planes: clearing them all is
            // clearing the words it set.
            for n in neurons_of.iter_mut() {
                n.input_fire = V::ZERO;
            }
            if fired {
                for (c, o) in counts.iter_mut().zip(outputs) {
                    *c += (neurons_of[o.block].fire.0[o.lane] & o.bit != 0) as u32;
                }
            }
        }
    }
}

/// What one CA step reads but does not change.
struct Kernel<'a> {
    ostride: usize,
    pad: usize,
    gain: bool,
    from: [(usize, u32, bool); SLOTS],
    masks: &'a [Masks],
    live: &'a [bool],
}

impl Kernel<'_> {
    /// One CA step; says whether it sent anything and whether any neuron fired.
    #[inline(always)]
    // Indexing by a constant-bounded `j` lets the slot loops unroll into
    // registers.
    #[allow(clippy::needless_range_loop)]
    fn step<const NS: usize, const CODI: bool, const B: usize>(
        &self,
        neurons_of: &mut [Neurons],
        out1: &mut [Vec<u64>; 2],
        out2: &mut [Vec<u64>; 2],
        busy: &mut [Vec<bool>],
        turn: &mut usize,
    ) -> (bool, bool) {
        let (ostride, pad, gain, from) = (self.ostride, self.pad, self.gain, self.from);
        let prev = *turn;
        let cur = 1 - prev;
        *turn = cur;
        let [a1, b1] = out1;
        let (src1, dst1) = if prev == 0 { (&*a1, b1) } else { (&*b1, a1) };
        let [a2, b2] = out2;
        let (src2, dst2) = if prev == 0 { (&*a2, b2) } else { (&*b2, a2) };
        let busy = &mut busy[cur];
        let (mut sent, mut fired) = (false, false);
        for (b, ((m, c), &live)) in self.masks.iter().zip(neurons_of.iter_mut()).zip(self.live).enumerate() {
            // A block without compiled cells writes nothing, ever (its out
            // planes stay 0 from the start).
            if !live {
                continue;
            }
            let at = b * LANES;
            // What each slot received: value 1, value 2 (`codi` only).
            let take = |src: &[u64], j: usize| {
                let (start, r, even) = from[j];
                src.get(start + at..).map_or(V::ZERO, |p| gather(p, r, even))
            };
            let s: [V; NS] = std::array::from_fn(|j| take(src1, j));
            let t: [V; NS] = std::array::from_fn(|j| if CODI { take(src2, j) } else { V::ZERO });
            let arrived = s.iter().chain(&t).fold(c.input_fire, |a, &v| a | v);
            // Nothing arrived and no input spikes: no cell of the block acts,
            // so it sends nothing and fires nothing.
            if !arrived.any() && !gain {
                c.fire = V::ZERO;
                if busy[b] {
                    for j in 0..NS {
                        V::ZERO.store(&mut dst1[j * ostride + pad + at..]);
                        if CODI {
                            V::ZERO.store(&mut dst2[j * ostride + pad + at..]);
                        }
                    }
                    busy[b] = false;
                }
                continue;
            }
            let (o1, o2) = block::<NS, CODI, B>(m, c, s, t);
            let mut out = V::ZERO;
            for j in 0..NS {
                o1[j].store(&mut dst1[j * ostride + pad + at..]);
                out |= o1[j];
                if CODI {
                    o2[j].store(&mut dst2[j * ostride + pad + at..]);
                    out |= o2[j];
                }
            }
            busy[b] = out.any();
            sent |= busy[b];
            fired |= c.fire.any();
        }
        (sent, fired)
    }
}

/// Whether the CPU runs AVX2 code.
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl Network for FastNet {
    fn reset(&mut self, init: &[i32]) {
        for c in &mut self.neurons_of {
            *c = Neurons::default();
        }
        for k in 0..2 {
            self.out1[k].fill(0);
            self.out2[k].fill(0);
            self.busy[k].fill(false);
        }
        self.quiet = true;
        for (i, &v) in init.iter().enumerate().take(self.n) {
            let At { block, lane, bit } = at(i);
            if self.masks[block].neurons.0[lane] & bit != 0 {
                let t = self.thresholds[i];
                let v = v.clamp(0, t as i32) as u32 + self.half - 1 - t;
                for (p, plane) in self.neurons_of[block].activ.iter_mut().enumerate().take(self.bits) {
                    if v >> p & 1 == 1 {
                        plane.0[lane] |= bit;
                    }
                }
            }
        }
    }

    fn step(&mut self, inputs: u32) -> u32 {
        let mut counts = [0u32; 32];
        let k = self.outputs.len().min(32);
        self.run(&[inputs], &mut counts[..k]);
        counts[..k].iter().enumerate().fold(0, |m, (k, &c)| m | c << k)
    }

    fn run(&mut self, inputs: &[u32], counts: &mut [u32]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only where the CPU reports AVX2.
            #[allow(unsafe_code)]
            unsafe {
                self.run_avx2(inputs, counts)
            };
            return;
        }
        self.run_in(inputs, counts);
    }

    fn activations(&self) -> Vec<i32> {
        (0..self.n)
            .map(|i| {
                let At { block, lane, bit } = at(i);
                if self.masks[block].neurons.0[lane] & bit == 0 {
                    return 0;
                }
                let a = &self.neurons_of[block].activ;
                let v: i32 = (0..self.bits).map(|p| ((a[p].0[lane] & bit != 0) as i32) << p).sum();
                v - (self.half - 1 - self.thresholds[i]) as i32
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_of(bits_at: &[usize], words: usize) -> Vec<u64> {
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
            // Three words of cells in a plane of one block.
            let pad = 3;
            let mut out = vec![0u64; LANES + 2 * pad];
            for (w, v) in plane_of(&[70, 130], 3).into_iter().enumerate() {
                out[pad + w] = v;
            }
            let (q, r) = (off / 64, (off % 64) as u32);
            let even = slot % 2 == 0;
            let start = if even { pad + q } else { pad - q - 1 };
            let got = &gather(&out[start..], r, even).0[..3];
            assert_eq!(ones(got), want, "offset {off} slot {slot}");
        }
    }

    #[test]
    fn bit_sliced_counters_add() {
        let lanes = |x: u64| V([x, 0, 0, x << 2]);
        let mut a = [V::ZERO; MAX_BITS];
        for _ in 0..5 {
            add::<4>(&mut a, lanes(0b01), 0);
        }
        add::<4>(&mut a, lanes(0b11), 1);
        // Cell 0: 5 + 2 = 7 (bits 1, 1, 1); cell 1: 2 (bits 0, 1, 0); the
        // same two cells two bits up in the last word.
        for (lane, shift) in [(0, 0), (3, 2)] {
            let bit = |p: usize, cell: usize| a[p].0[lane] >> (cell + shift) & 1;
            assert_eq!((bit(0, 0), bit(1, 0), bit(2, 0)), (1, 1, 1));
            assert_eq!((bit(0, 1), bit(1, 1), bit(2, 1)), (0, 1, 0));
        }
        assert_eq!((a[0].0[1], a[0].0[2]), (0, 0), "empty lanes stay empty");
    }
}
