//! The cambrain coordinator: GA population, incremental task schedule,
//! dispatch of genome batches to workers.
//!
//! # Layout
//! - [`ga`]: the genetic algorithm, a pure engine: a population in, fitness
//!   values in, the next population out. No I/O, no clock, no threads.
//! - [`experiment`]: the experiment file (TOML): brain, GA, and each
//!   module's schedule of stages; the paper's experiment is built in.
//! - [`engine`]: the run itself: modules, stages, generations, pending
//!   evaluations, artifacts, summary and checkpoint, with no I/O.
//! - [`dispatch`]: batches, leases, credits, straggler copies, duplicate
//!   results: a state machine driven by events and a time passed in.
//!
//! - [`local`]: drives the engine with threads in this process (tests and
//!   research tools).
//!
//! - [`service`]: the zenoh loop around the engine and the dispatcher: it only
//!   translates messages into events and decisions into messages and files.
//!
//! # The one design decision
//! Every random draw of the GA comes from a stream named by
//! `(run seed, stage, generation, purpose)`, every generated arena from
//! `(run seed, stage, generation / every, index)`, and the evaluation seed
//! of a generation, shared by all its genomes so that they meet the same
//! start poses, from `(run seed, stage, generation)`. So the run's history
//! is a function of the config and the seed alone, whatever evaluates it.

pub mod dispatch;
pub mod engine;
pub mod experiment;
pub mod ga;
pub mod local;
pub mod service;
