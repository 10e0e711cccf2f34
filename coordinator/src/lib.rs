//! The cambrain coordinator over zenoh.
//!
//! Every decision lives in `cambrain_core::coordinator::Coordinator`, a
//! struct with no I/O; [`service`] declares the zenoh subscribers and
//! queryables, turns what arrives into the core's events, and carries out
//! the effects it returns (puts, files, a spot check's evaluation on a
//! blocking thread). [`cluster`] starts whole runs: a coordinator with
//! worker sessions in this process, or a coordinator alone; [`observe`]
//! finds a run and asks its coordinator; [`pool`] is a worker process's
//! life, run after run.

pub mod cluster;
pub mod observe;
pub mod pool;
pub mod service;
