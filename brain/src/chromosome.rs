//! The chromosome: one segment per cell.
//!
//! A segment is one byte: bits 0-5 are the direction mask in slot order
//! E, W, N, S, T, B (2-D spaces ignore T and B, whose neighbours do not exist),
//! bit 6 is the NS bit that turns a blank cell into a neuron seed. CodiCA's
//! byte-per-cell layout has the same direction bits and marks a seed with
//! `byte >> 6 == 1`; [`Chromosome::from_codi_bytes`] and
//! [`Chromosome::to_codi_bytes`] convert.

use rand::Rng;

use crate::{BrainError, Dims};

/// The six direction bits of a segment.
pub const DIR_MASK: u8 = 0x3f;
/// The neuron-seed (NS) bit of a segment.
pub const NS_BIT: u8 = 0x40;

/// A CAM-Brain chromosome: one segment per cell of its space, index
/// `x + X*(y + Y*z)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Chromosome {
    dims: Dims,
    segments: Vec<u8>,
}

impl Chromosome {
    /// A chromosome from segments in our layout (bits 0-5 directions, bit 6 NS).
    pub fn from_segments(dims: Dims, segments: Vec<u8>) -> Result<Self, BrainError> {
        check_len(dims, segments.len())?;
        // The OR of all bytes first (the compiler vectorises it); only a bad
        // chromosome is searched for its first bad byte.
        if segments.iter().fold(0, |a, &s| a | s) & 0x80 != 0 {
            if let Some((index, &value)) = segments.iter().enumerate().find(|(_, &s)| s & 0x80 != 0) {
                return Err(BrainError::BadSegment { index, value });
            }
        }
        Ok(Self { dims, segments })
    }

    /// A chromosome from CodiCA bytes: bits 0-5 directions, `byte >> 6 == 1` a
    /// neuron seed (values 2 and 3 of the top field are not seeds, as in CodiCA).
    pub fn from_codi_bytes(dims: Dims, bytes: &[u8]) -> Result<Self, BrainError> {
        check_len(dims, bytes.len())?;
        let segments = bytes
            .iter()
            .map(|&b| (b & DIR_MASK) | if b >> 6 == 1 { NS_BIT } else { 0 })
            .collect();
        Ok(Self { dims, segments })
    }

    /// The chromosome as CodiCA bytes.
    pub fn to_codi_bytes(&self) -> Vec<u8> {
        self.segments.clone()
    }

    /// A random chromosome: each cell is a neuron seed with probability
    /// `seed_density`, direction bits uniform.
    pub fn random<R: Rng>(dims: Dims, seed_density: f64, rng: &mut R) -> Self {
        let segments = (0..dims.cells())
            .map(|_| {
                let dirs = rng.random::<u8>() & DIR_MASK;
                let seed = rng.random_bool(seed_density.clamp(0.0, 1.0));
                dirs | if seed { NS_BIT } else { 0 }
            })
            .collect();
        Self { dims, segments }
    }

    /// The segments, taken out (no copy).
    pub fn into_segments(self) -> Vec<u8> {
        self.segments
    }

    /// The space this chromosome fills.
    pub fn dims(&self) -> Dims {
        self.dims
    }
    /// The segments, one per cell.
    pub fn segments(&self) -> &[u8] {
        &self.segments
    }
    /// Direction mask of cell `i`.
    pub fn dirs(&self, i: usize) -> u8 {
        self.segments[i] & DIR_MASK
    }
    /// Whether cell `i` is a neuron seed.
    pub fn is_seed(&self, i: usize) -> bool {
        self.segments[i] & NS_BIT != 0
    }
}

fn check_len(dims: Dims, got: usize) -> Result<(), BrainError> {
    if got == dims.cells() {
        Ok(())
    } else {
        Err(BrainError::WrongLength {
            got,
            want: dims.cells(),
            dims: dims.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codi_bytes_round_trip_keeps_meaning() {
        let dims = Dims::new(2, 2, 1).unwrap();
        let c = Chromosome::from_codi_bytes(dims, &[0x41, 0x81, 0xc3, 0x3f]).unwrap();
        assert!(c.is_seed(0));
        assert!(!c.is_seed(1), "top field 2 is not a seed in CodiCA");
        assert!(!c.is_seed(2), "top field 3 is not a seed in CodiCA");
        assert_eq!(c.dirs(3), 0x3f);
        assert_eq!(c.to_codi_bytes(), vec![0x41, 0x01, 0x03, 0x3f]);
        let back = Chromosome::from_codi_bytes(dims, &c.to_codi_bytes()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn wrong_length_is_an_error_not_a_panic() {
        let dims = Dims::new(3, 3, 1).unwrap();
        let e = Chromosome::from_codi_bytes(dims, &[0; 8]).unwrap_err();
        assert!(e.to_string().contains("8 segments"), "{e}");
        assert!(e.to_string().contains("9 cells"), "{e}");
        assert!(Chromosome::from_segments(dims, vec![0x80; 9]).is_err());
    }
}
