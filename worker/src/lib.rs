//! The cambrain worker: receives genome batches, evaluates them with
//! `cambrain-eval`, publishes fitness back.
//!
//! Not yet written (next piece of work). It is empty on purpose.
