//! Errors of the brain crate.

use thiserror::Error;

/// What can go wrong when building or growing a CAM-Brain.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum BrainError {
    /// A space side is zero or too large.
    #[error("invalid CA space {x}x{y}x{z}: every side must be between 1 and {max} cells")]
    BadDims {
        /// Requested size along x.
        x: u32,
        /// Requested size along y.
        y: u32,
        /// Requested size along z.
        z: u32,
        /// The largest side allowed.
        max: u32,
    },
    /// A chromosome does not have one segment per cell.
    #[error("chromosome has {got} segments but the {dims} space has {want} cells (one segment per cell, index x + X*(y + Y*z))")]
    WrongLength {
        /// Segments given.
        got: usize,
        /// Cells in the space.
        want: usize,
        /// The space, as `XxYxZ`.
        dims: String,
    },
    /// A segment uses bit 7, which our layout does not define.
    #[error("chromosome segment {index} is {value:#04x}: only bits 0-6 are defined (6 direction bits, then the neuron-seed bit)")]
    BadSegment {
        /// Cell index of the segment.
        index: usize,
        /// The offending value.
        value: u8,
    },
    /// The input and output cells do not fit in the space.
    #[error("cannot place {inputs} input and {outputs} output cells in a {dims} space: {why}")]
    IoDoesNotFit {
        /// Input cells requested.
        inputs: usize,
        /// Output cells requested.
        outputs: usize,
        /// The space, as `XxYxZ`.
        dims: String,
        /// What is missing.
        why: String,
    },
    /// A parameter is out of its range.
    #[error("invalid brain parameter {name} = {value}: {why}")]
    BadParam {
        /// The parameter's name as in the config.
        name: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        why: String,
    },
}
