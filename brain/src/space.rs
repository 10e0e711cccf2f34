//! The CA space: dimensions, cell indices and direction slots.

use crate::BrainError;

/// Number of direction slots of a cell (von Neumann neighbourhood in 3-D).
pub const SLOTS: usize = 6;
/// East, +x.
pub const E: usize = 0;
/// West, -x.
pub const W: usize = 1;
/// North, +y.
pub const N: usize = 2;
/// South, -y.
pub const S: usize = 3;
/// Top, +z.
pub const T: usize = 4;
/// Bottom, -z.
pub const B: usize = 5;
/// Slot names, indexed by slot.
pub const SLOT_NAMES: [&str; SLOTS] = ["E", "W", "N", "S", "T", "B"];

/// The slot on the other side: E<->W, N<->S, T<->B.
pub const fn opposite(slot: usize) -> usize {
    slot ^ 1
}

/// The largest side of a space, in cells.
pub const MAX_SIDE: u32 = 64;

/// The size of a CA space in cells. `z == 1` is a 2-D space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dims {
    x: u32,
    y: u32,
    z: u32,
}

impl Dims {
    /// A space of `x * y * z` cells; every side must be in `1..=MAX_SIDE`.
    pub fn new(x: u32, y: u32, z: u32) -> Result<Self, BrainError> {
        let ok = |s: u32| (1..=MAX_SIDE).contains(&s);
        if ok(x) && ok(y) && ok(z) {
            Ok(Self { x, y, z })
        } else {
            Err(BrainError::BadDims { x, y, z, max: MAX_SIDE })
        }
    }

    /// Size along x.
    pub fn x(&self) -> usize {
        self.x as usize
    }
    /// Size along y.
    pub fn y(&self) -> usize {
        self.y as usize
    }
    /// Size along z.
    pub fn z(&self) -> usize {
        self.z as usize
    }
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.x() * self.y() * self.z()
    }
    /// True for a 2-D space (`z == 1`).
    pub fn is_2d(&self) -> bool {
        self.z == 1
    }
    /// Cell index of `(x, y, z)`: `x + X*(y + Y*z)`, as in CodiCA.
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.x() * (y + self.y() * z)
    }
    /// Coordinates of a cell index.
    pub fn coords(&self, i: usize) -> (usize, usize, usize) {
        let x = i % self.x();
        let y = (i / self.x()) % self.y();
        let z = i / (self.x() * self.y());
        (x, y, z)
    }
    /// The neighbour of cell `i` on side `slot`, if it is inside the space.
    pub fn neighbour(&self, i: usize, slot: usize) -> Option<usize> {
        let (x, y, z) = self.coords(i);
        let (dx, dy, dz): (isize, isize, isize) = match slot {
            E => (1, 0, 0),
            W => (-1, 0, 0),
            N => (0, 1, 0),
            S => (0, -1, 0),
            T => (0, 0, 1),
            _ => (0, 0, -1),
        };
        let nx = x.checked_add_signed(dx).filter(|&v| v < self.x())?;
        let ny = y.checked_add_signed(dy).filter(|&v| v < self.y())?;
        let nz = z.checked_add_signed(dz).filter(|&v| v < self.z())?;
        Some(self.index(nx, ny, nz))
    }
    /// Index offset of the neighbour on side `slot` (valid only where
    /// [`Dims::neighbour`] is `Some`).
    pub fn offset(&self, slot: usize) -> isize {
        let (x, xy) = (self.x() as isize, (self.x() * self.y()) as isize);
        [1, -1, x, -x, xy, -xy][slot]
    }
    /// The slots along which this space has neighbours (E, W, N, S, and T, B in 3-D).
    pub fn active_slots(&self) -> Vec<usize> {
        let mut v = Vec::new();
        if self.x > 1 {
            v.extend([E, W]);
        }
        if self.y > 1 {
            v.extend([N, S]);
        }
        if self.z > 1 {
            v.extend([T, B]);
        }
        v
    }
}

impl std::fmt::Display for Dims {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}x{}", self.x, self.y, self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_or_huge_sides_are_rejected() {
        assert!(Dims::new(0, 4, 1).is_err());
        assert!(Dims::new(4, 4, 0).is_err());
        assert!(Dims::new(65, 4, 1).is_err());
        assert!(Dims::new(32, 32, 32).is_ok());
    }

    #[test]
    fn neighbours_match_offsets_and_stop_at_borders() {
        let d = Dims::new(3, 4, 5).unwrap();
        for i in 0..d.cells() {
            for s in 0..SLOTS {
                if let Some(n) = d.neighbour(i, s) {
                    assert_eq!(n as isize, i as isize + d.offset(s));
                    assert_eq!(d.neighbour(n, opposite(s)), Some(i));
                }
            }
        }
        assert_eq!(d.neighbour(d.index(2, 0, 0), E), None);
        assert_eq!(d.neighbour(d.index(0, 0, 4), T), None);
        assert_eq!(d.coords(d.index(1, 2, 3)), (1, 2, 3));
    }
}
