//! The cambrain coordinator's core: everything the coordinator decides, with
//! no network, no files, no clock and no threads of its own.
//!
//! # Layout
//! - [`ga`]: the genetic algorithm, a pure engine: a population in, fitness
//!   values in, the next population out.
//! - [`experiment`]: the experiment file (TOML): brain, GA, and each
//!   module's schedule of stages; the paper's experiment is built in.
//! - [`engine`]: the run itself: modules, stages, generations, pending
//!   evaluations, artifacts, summary and checkpoint.
//! - [`dispatch`]: batches, leases, credits, straggler copies, duplicate
//!   results, spot checks: a state machine driven by events and a time
//!   passed in.
//! - [`coordinator`]: every decision of the coordinator service in one
//!   event-driven struct, `handle(Event, now) -> Vec<Effect>`: worker
//!   membership, leases, spot-check settling, the generation gate and
//!   progress. The zenoh service (`cambrain-coordinator`) only turns
//!   messages into events and effects into puts and files.
//! - [`local`]: drives the engine with threads in this process (tests and
//!   research tools).
//!
//! # The one design decision
//! Every random draw of the GA comes from a stream named by
//! `(run seed, stage, generation, purpose)`, every generated arena from
//! `(run seed, stage, generation / every, index)`, and the evaluation seed
//! of a generation, shared by all its genomes so that they meet the same
//! start poses, from `(run seed, stage, generation)`. So the run's history
//! is a function of the config and the seed alone, whatever evaluates it.

pub mod coordinator;
pub mod dispatch;
pub mod engine;
pub mod experiment;
pub mod ga;
pub mod local;
