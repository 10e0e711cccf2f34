//! The growth phase: CodiCA's rules, run until no cell changes type.
//!
//! Every step each cell applies its rule to the growth signals in its six
//! buffer slots, then all buffers are "kicked": slot `d` of a cell receives
//! what its neighbour on side `d` wrote into that neighbour's own slot `d`
//! (borders receive nothing). Rules, as in CodiCA:
//! - a blank neuron seed becomes a neuron whose gate is `dirs % 6`; it sends
//!   axon growth on its gate and the opposite slot, dendrite growth on the rest;
//! - a blank cell with exactly one axon signal becomes an axon (gate: the slot
//!   the signal came in), with more than one it stays blank; with no axon
//!   signal and exactly one dendrite signal it becomes a dendrite (gate: the
//!   opposite of that slot), with more than one it stays blank;
//! - neurons, axons and dendrites re-emit every step, axons and dendrites on
//!   the slots whose direction bit is set.
//!
//! Input cells (neurons on the west border) only grow axons; output cells
//! only grow dendrites. Their chromosome segments are ignored.

use std::cell::RefCell;
use std::sync::Arc;

use crate::space::{opposite, Dims, E, SLOTS};
use crate::{BrainError, Chromosome};

/// The type of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CellType {
    /// Empty space.
    Blank,
    /// A neuron body (also the type of input and output cells).
    Neuron,
    /// Carries its parent's spikes to all its neighbours.
    Axon,
    /// Collects spikes and passes them towards its neuron.
    Dendrite,
}

impl CellType {
    /// Lower-case name, as in the JSON output.
    pub fn name(&self) -> &'static str {
        match self {
            CellType::Blank => "blank",
            CellType::Neuron => "neuron",
            CellType::Axon => "axon",
            CellType::Dendrite => "dendrite",
        }
    }
}

/// What a neuron cell is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// Grown from the chromosome (or not a neuron).
    Plain,
    /// Input cell `k`: spikes when told to, grows axons only.
    Input(u8),
    /// Output neuron `k`: counted, grows dendrites only, drives no axon.
    Output(u8),
}

/// Where the fixed input and output cells are.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct IoLayout {
    /// Cell index of each input cell, in input order.
    pub inputs: Vec<usize>,
    /// Cell index of each output cell, in output order.
    pub outputs: Vec<usize>,
}

impl IoLayout {
    /// No input or output cells (a bare CodiCA space).
    pub fn none() -> Self {
        Self::default()
    }

    /// `inputs` cells on the west border (x = 0) and `outputs` cells on the east
    /// border (x = X-1), spread evenly along y, in the middle z layer.
    pub fn border(dims: Dims, inputs: usize, outputs: usize) -> Result<Self, BrainError> {
        let fail = |why: &str| BrainError::IoDoesNotFit {
            inputs,
            outputs,
            dims: dims.to_string(),
            why: why.into(),
        };
        if inputs > 32 || outputs > 32 {
            return Err(fail("at most 32 inputs and 32 outputs"));
        }
        if dims.x() < 3 {
            return Err(fail("x must be at least 3 so inputs and outputs are apart"));
        }
        if inputs.max(outputs) > dims.y() {
            return Err(fail("y must be at least the number of inputs and of outputs"));
        }
        let z = dims.z() / 2;
        let spread = |n: usize, x: usize| -> Vec<usize> {
            (0..n)
                .map(|k| dims.index(x, (2 * k + 1) * dims.y() / (2 * n), z))
                .collect()
        };
        Ok(Self {
            inputs: spread(inputs, 0),
            outputs: spread(outputs, dims.x() - 1),
        })
    }
}

/// The gate of every input cell: its axon axis is E-W, into the space.
pub const INPUT_GATE: u8 = E as u8;

/// A grown network structure.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grown {
    /// The space.
    pub dims: Dims,
    /// Type of every cell.
    pub types: Vec<CellType>,
    /// Gate of every cell (meaningless for blank cells): a neuron's axon axis,
    /// an axon's input slot, a dendrite's output slot.
    pub gates: Vec<u8>,
    /// Direction mask of every cell (from the chromosome).
    pub dirs: Vec<u8>,
    /// Role of every cell.
    pub roles: Vec<Role>,
    /// The input and output cells.
    pub io: IoLayout,
    /// Growth steps run, the last one being the first in which nothing changed.
    pub growth_steps: u32,
}

impl Grown {
    /// Number of cells of each type: blank, neuron, axon, dendrite.
    pub fn counts(&self) -> [usize; 4] {
        let mut c = [0; 4];
        for t in &self.types {
            c[*t as usize] += 1;
        }
        c
    }
    /// The gate of cell `i`, or `None` for a blank cell.
    pub fn gate(&self, i: usize) -> Option<u8> {
        (self.types[i] != CellType::Blank).then_some(self.gates[i])
    }
}

const AXON_SIG: u8 = 2;
const DEND_SIG: u8 = 4;

/// Grows `chromo` with the input and output cells of `io`.
pub fn grow(chromo: &Chromosome, io: &IoLayout) -> Result<Grown, BrainError> {
    let dims = chromo.dims();
    let n = dims.cells();
    if let Some(&bad) = io.inputs.iter().chain(&io.outputs).find(|&&i| i >= n) {
        return Err(BrainError::IoDoesNotFit {
            inputs: io.inputs.len(),
            outputs: io.outputs.len(),
            dims: dims.to_string(),
            why: format!("cell {bad} is outside the space"),
        });
    }
    let mut g = Grown {
        dims,
        types: vec![CellType::Blank; n],
        gates: vec![0; n],
        dirs: (0..n).map(|i| chromo.dirs(i)).collect(),
        roles: vec![Role::Plain; n],
        io: io.clone(),
        growth_steps: 0,
    };
    // Input and output cells are seeds that the chromosome cannot remove: they
    // become neurons in the first step, like the chromosome's own seeds.
    for (k, &i) in io.inputs.iter().enumerate() {
        g.gates[i] = INPUT_GATE;
        g.roles[i] = Role::Input(k as u8);
    }
    for (k, &i) in io.outputs.iter().enumerate() {
        g.roles[i] = Role::Output(k as u8);
    }
    let mut buf = vec![[0u8; SLOTS]; n];
    let mut next = buf.clone();
    let nbrs = neighbours(dims);
    // Each step either fills a cell or ends growth, so n + 1 steps always suffice.
    loop {
        g.growth_steps += 1;
        let changed = growth_rules(&mut g, chromo, &mut buf);
        kick(&nbrs, &buf, &mut next);
        std::mem::swap(&mut buf, &mut next);
        if !changed {
            break;
        }
    }
    Ok(g)
}

/// Applies the growth rule to every cell; returns whether any cell changed type.
fn growth_rules(g: &mut Grown, chromo: &Chromosome, buf: &mut [[u8; SLOTS]]) -> bool {
    let mut changed = false;
    for (i, b) in buf.iter_mut().enumerate() {
        match g.types[i] {
            CellType::Blank if g.roles[i] != Role::Plain => {
                g.types[i] = CellType::Neuron;
                emit_io(b, g.roles[i], g.gates[i] as usize);
                changed = true;
            }
            CellType::Blank if chromo.is_seed(i) => {
                g.types[i] = CellType::Neuron;
                g.gates[i] = chromo.dirs(i) % 6;
                emit_neuron(b, g.gates[i] as usize);
                changed = true;
            }
            CellType::Blank => changed |= blank_rule(g, i, b),
            CellType::Neuron => emit_io(b, g.roles[i], g.gates[i] as usize),
            CellType::Axon => emit_masked(b, g.dirs[i], AXON_SIG),
            CellType::Dendrite => emit_masked(b, g.dirs[i], DEND_SIG),
        }
    }
    changed
}

fn blank_rule(g: &mut Grown, i: usize, b: &mut [u8; SLOTS]) -> bool {
    let axons = b.iter().filter(|&&s| s == AXON_SIG).count();
    let dends = b.iter().filter(|&&s| s == DEND_SIG).count();
    if axons == 1 {
        g.types[i] = CellType::Axon;
        g.gates[i] = b.iter().position(|&s| s == AXON_SIG).expect("one axon signal") as u8;
        emit_masked(b, g.dirs[i], AXON_SIG);
        true
    } else if axons == 0 && dends == 1 {
        g.types[i] = CellType::Dendrite;
        let from = b.iter().position(|&s| s == DEND_SIG).expect("one dendrite signal");
        g.gates[i] = opposite(from) as u8;
        emit_masked(b, g.dirs[i], DEND_SIG);
        true
    } else {
        *b = [0; SLOTS];
        false
    }
}

/// Growth signals of a neuron: input cells grow axons only, output cells
/// dendrites only, plain neurons both.
fn emit_io(b: &mut [u8; SLOTS], role: Role, gate: usize) {
    match role {
        Role::Input(_) => {
            *b = [0; SLOTS];
            b[gate] = AXON_SIG;
            b[opposite(gate)] = AXON_SIG;
        }
        Role::Output(_) => *b = [DEND_SIG; SLOTS],
        Role::Plain => emit_neuron(b, gate),
    }
}

fn emit_neuron(b: &mut [u8; SLOTS], gate: usize) {
    *b = [DEND_SIG; SLOTS];
    b[gate] = AXON_SIG;
    b[opposite(gate)] = AXON_SIG;
}

fn emit_masked(b: &mut [u8; SLOTS], dirs: u8, sig: u8) {
    for (s, v) in b.iter_mut().enumerate() {
        *v = if dirs >> s & 1 == 1 { sig } else { 0 };
    }
}

/// Marks a missing neighbour in a [`neighbours`] table.
pub(crate) const NONE: u32 = u32::MAX;

/// A [`neighbours`] table, shared.
pub(crate) type Neighbours = Arc<[[u32; SLOTS]]>;

/// Every cell's neighbour on each side, [`NONE`] at the borders. A worker
/// grows brain after brain of one space, so each thread keeps the table of
/// the last space it was asked for.
pub(crate) fn neighbours(dims: Dims) -> Neighbours {
    thread_local! {
        static LAST: RefCell<Option<(Dims, Neighbours)>> = const { RefCell::new(None) };
    }
    LAST.with(|last| {
        let mut last = last.borrow_mut();
        match &*last {
            Some((d, table)) if *d == dims => table.clone(),
            _ => {
                let table: Neighbours = (0..dims.cells())
                    .map(|i| std::array::from_fn(|d| dims.neighbour(i, d).map_or(NONE, |n| n as u32)))
                    .collect();
                *last = Some((dims, table.clone()));
                table
            }
        }
    })
}

/// Moves every buffer one cell: slot `d` of a cell takes slot `d` of its
/// neighbour on side `d`; slots facing a border get 0.
pub(crate) fn kick<V: Copy + Default>(nbrs: &[[u32; SLOTS]], from: &[[V; SLOTS]], to: &mut [[V; SLOTS]]) {
    for (slots, nb) in to.iter_mut().zip(nbrs) {
        for (d, v) in slots.iter_mut().enumerate() {
            *v = if nb[d] == NONE {
                V::default()
            } else {
                from[nb[d] as usize][d]
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chromosome::NS_BIT;

    #[test]
    fn the_kept_neighbour_table_is_the_spaces_own() {
        let fresh = |d: Dims| -> Vec<[u32; SLOTS]> {
            (0..d.cells())
                .map(|i| std::array::from_fn(|k| d.neighbour(i, k).map_or(NONE, |n| n as u32)))
                .collect()
        };
        let (a, b) = (Dims::new(5, 4, 1).unwrap(), Dims::new(4, 5, 1).unwrap());
        for d in [a, a, b, a, Dims::new(3, 3, 3).unwrap(), b] {
            assert_eq!(*neighbours(d), *fresh(d), "{d:?}");
        }
    }
    use crate::space::{N, S, W};
    use CellType::*;

    fn grow_bytes(x: u32, y: u32, z: u32, set: &[(usize, u8)]) -> Grown {
        let dims = Dims::new(x, y, z).unwrap();
        let mut bytes = vec![0u8; dims.cells()];
        for &(i, b) in set {
            bytes[i] = b;
        }
        grow(&Chromosome::from_segments(dims, bytes).unwrap(), &IoLayout::none()).unwrap()
    }

    #[test]
    fn lone_seed_grows_axons_on_its_axis_and_dendrites_elsewhere() {
        // 3x3 space, seed in the centre with gate (dirs % 6) = 0: axis E-W.
        // Neighbours have no direction bits, so growth stops one cell out.
        let g = grow_bytes(3, 3, 1, &[(4, NS_BIT)]);
        let d = g.dims;
        assert_eq!(g.types[4], Neuron);
        assert_eq!(g.gates[4], 0);
        // The axon signal written into slot E travels west and vice versa; the
        // receiving cell's gate is the slot it came in: the neuron's side.
        assert_eq!(g.types[d.index(0, 1, 0)], Axon);
        assert_eq!(g.gates[d.index(0, 1, 0)], E as u8);
        assert_eq!(g.types[d.index(2, 1, 0)], Axon);
        assert_eq!(g.gates[d.index(2, 1, 0)], W as u8);
        // Dendrites north and south; their gate points back at the neuron.
        // Their gate is the slot whose output travels back to the neuron: the
        // north dendrite writes slot N, which moves south.
        assert_eq!(g.types[d.index(1, 2, 0)], Dendrite);
        assert_eq!(g.gates[d.index(1, 2, 0)], N as u8);
        assert_eq!(g.types[d.index(1, 0, 0)], Dendrite);
        assert_eq!(g.gates[d.index(1, 0, 0)], S as u8);
        assert_eq!(g.counts(), [4, 1, 2, 2]);
        // Step 1 seeds, step 2 grows the four neighbours, step 3 changes nothing.
        assert_eq!(g.growth_steps, 3);
    }

    #[test]
    fn axon_bit_e_grows_westward_as_in_codica() {
        // 5x1: seed at x=4, gate 0 (E-W axis); the axon at x=3 has bit E set, so
        // it writes slot E, which travels west: the trail grows to x=0.
        let g = grow_bytes(5, 1, 1, &[(4, NS_BIT), (3, 1 << E), (2, 1 << E), (1, 1 << E)]);
        assert_eq!(&g.types, &[Axon, Axon, Axon, Axon, Neuron]);
        assert!(g.gates[..4].iter().all(|&gt| gt == E as u8));
        // Bit W on the same trail does not grow it.
        let g = grow_bytes(5, 1, 1, &[(4, NS_BIT), (3, 1 << W)]);
        assert_eq!(&g.types, &[Blank, Blank, Blank, Axon, Neuron]);
    }

    #[test]
    fn two_axon_signals_collide_and_leave_the_cell_blank() {
        // Seeds at x=0 and x=2 on a 3x1 line, both with an E-W axis: the middle
        // cell gets an axon signal from each side and stays blank.
        let g = grow_bytes(3, 1, 1, &[(0, NS_BIT), (2, NS_BIT)]);
        assert_eq!(&g.types, &[Neuron, Blank, Neuron]);
    }

    #[test]
    fn axon_signal_beats_dendrite_signal() {
        // 3x2 space, seed A at (0,0) and seed B at (1,1), both with an E-W axis:
        // A sends axon growth east into (1,0), B sends dendrite growth south into
        // (1,0). The axon wins; its gate is the west slot, where A is.
        let d = Dims::new(3, 2, 1).unwrap();
        let g = grow_bytes(3, 2, 1, &[(d.index(0, 0, 0), NS_BIT), (d.index(1, 1, 0), NS_BIT)]);
        assert_eq!(g.types[d.index(1, 0, 0)], Axon);
        assert_eq!(g.gates[d.index(1, 0, 0)], W as u8);
    }

    #[test]
    fn two_dendrite_signals_leave_the_cell_blank() {
        // Seeds at (0,1) and (2,1) with a N-S axis (gate 2): each sends dendrite
        // growth east/west into (1,1), which stays blank.
        let d = Dims::new(3, 3, 1).unwrap();
        let g = grow_bytes(
            3,
            3,
            1,
            &[(d.index(0, 1, 0), NS_BIT | 2), (d.index(2, 1, 0), NS_BIT | 2)],
        );
        assert_eq!(g.types[d.index(1, 1, 0)], Blank);
        assert_eq!(g.types[d.index(0, 2, 0)], Axon);
        assert_eq!(g.types[d.index(0, 0, 0)], Axon);
    }

    #[test]
    fn three_d_seed_grows_along_z() {
        // 3x3x3, centre seed with gate 4 (T-B axis): axons above and below, four
        // dendrites in the plane.
        let d = Dims::new(3, 3, 3).unwrap();
        let g = grow_bytes(3, 3, 3, &[(d.index(1, 1, 1), NS_BIT | 4)]);
        assert_eq!(g.types[d.index(1, 1, 2)], Axon);
        assert_eq!(g.types[d.index(1, 1, 0)], Axon);
        assert_eq!(g.counts(), [27 - 7, 1, 2, 4]);
    }

    #[test]
    fn io_cells_grow_only_their_kind() {
        let dims = Dims::new(5, 3, 1).unwrap();
        let io = IoLayout {
            inputs: vec![dims.index(0, 1, 0)],
            outputs: vec![dims.index(4, 1, 0)],
        };
        let g = grow(&Chromosome::from_segments(dims, vec![0; 15]).unwrap(), &io).unwrap();
        assert_eq!(g.types[dims.index(1, 1, 0)], Axon);
        assert_eq!(g.types[dims.index(0, 0, 0)], Blank);
        assert_eq!(g.types[dims.index(3, 1, 0)], Dendrite);
        assert_eq!(g.types[dims.index(4, 0, 0)], Dendrite);
        assert_eq!(g.roles[dims.index(4, 1, 0)], Role::Output(0));
    }
}
