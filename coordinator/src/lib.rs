//! The cambrain coordinator over zenoh.
//!
//! Every decision lives in `cambrain_core::coordinator::Coordinator`, a
//! struct with no I/O; [`service`] declares the zenoh subscribers and
//! queryables, turns what arrives into the core's events, and carries out
//! the effects it returns (puts, files, a spot check's evaluation on a
//! blocking thread).

pub mod service;
