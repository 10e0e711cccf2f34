//! The cambrain coordinator: GA population, incremental task schedule,
//! dispatch of genome batches to workers.
//!
//! Not yet written (next piece of work). It is empty on purpose; the
//! evaluator it will dispatch is `cambrain-eval`.
