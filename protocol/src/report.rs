//! What people and other programs read: progress, status (JSON).

use serde::{Deserialize, Serialize};

/// One generation's progress, put on `cambrain/<run>/progress` and kept as
/// the latest status snapshot. Missing fields read as their defaults, so
/// older `progress.jsonl` files (and the bare generation reports that
/// `cambrain study` wrote before 2026-12-15) still load.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Progress {
    /// The run.
    pub run: String,
    /// The module being evolved.
    pub module: String,
    /// Stage index within the module's schedule.
    pub stage: u32,
    /// The stage's name.
    pub stage_name: String,
    /// Generation within the stage.
    pub generation: u32,
    /// Best fitness of the generation.
    pub best: f64,
    /// Mean fitness of the generation.
    pub mean: f64,
    /// Worst fitness of the generation (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst: Option<f64>,
    /// Standard deviation of the generation's fitness (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
    /// The stage's target fitness (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<f64>,
    /// Seconds since the run started, over every process that worked on it
    /// (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elapsed_s: Option<f64>,
    /// Evaluations so far in the run.
    pub evaluations: u64,
    /// Evaluations per second over the last generation.
    pub evaluations_per_s: f64,
    /// Workers alive.
    pub workers: u32,
    /// Spot checks that disagreed.
    pub spot_check_failures: u32,
    /// Messages refused over the run: malformed, of another kind, run or
    /// evaluator version, impersonating another worker, for a batch not
    /// sent to the sender, or with wrong genomes or non-finite fitness.
    /// Late copies of finished batches, which healthy runs make, are not
    /// counted.
    pub rejected_messages: u64,
    /// [`Progress::rejected_messages`] by reason.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub rejected_by_reason: std::collections::BTreeMap<String, u64>,
    /// Where the run is on its schedule: the generation caps of every
    /// earlier stage plus this generation's number within its stage, plus
    /// one. Stages that reach their target early make it jump.
    #[serde(default)]
    pub schedule_position: u32,
    /// The schedule's length: the sum of every stage's generation cap.
    #[serde(default)]
    pub schedule_length: u32,
    /// Present after a validation round: the best fitness of the
    /// generation's candidates re-evaluated on the validation arenas (the
    /// line's best and mean are those of the generation it validated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<f64>,
}

impl Progress {
    /// The JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("progress always serialises")
    }
}
