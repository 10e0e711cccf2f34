//! A task as it travels to workers: everything needed to rebuild the
//! [`Task`] and the brain, the world included as KSim file text, in JSON.
//! Its content hash names it, so a worker fetches each task once and caches it.

use std::sync::Arc;

use cambrain_brain::BrainConfig;
use cambrain_khepera::worldfile;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{Fitness, ModuleInputs, StartPoses, Task};

/// A task with its brain settings, self-contained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// CA and I/O settings.
    pub brain: BrainConfig,
    /// The worlds as `(name, KSim .world file text)`: trial `t` runs in
    /// world `t % n`.
    pub worlds: Vec<(String, String)>,
    /// Start poses.
    pub starts: StartPoses,
    /// Module inputs.
    pub inputs: ModuleInputs,
    /// Fitness function.
    pub fitness: Fitness,
    /// Steps per trial.
    pub steps: u32,
    /// Trials.
    pub trials: u32,
    /// Noise on or off.
    pub noise: bool,
}

impl TaskSpec {
    /// The spec of `task` under `brain`.
    pub fn of(brain: &BrainConfig, task: &Task) -> Self {
        Self {
            brain: *brain,
            worlds: task
                .worlds
                .iter()
                .map(|w| (w.name.clone(), worldfile::write(w)))
                .collect(),
            starts: task.starts.clone(),
            inputs: task.inputs,
            fitness: task.fitness,
            steps: task.steps,
            trials: task.trials,
            noise: task.noise,
        }
    }

    /// The JSON bytes (what is hashed and sent).
    pub fn to_bytes(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("task specs always serialise")
    }

    /// SHA-256 of [`TaskSpec::to_bytes`].
    pub fn hash(&self) -> [u8; 32] {
        self.encoded().1
    }

    /// [`TaskSpec::to_bytes`] and [`TaskSpec::hash`], encoding once.
    pub fn encoded(&self) -> (Vec<u8>, [u8; 32]) {
        let bytes = self.to_bytes();
        let hash = Sha256::digest(&bytes).into();
        (bytes, hash)
    }

    /// Reads spec bytes, checking them against `hash`.
    pub fn from_bytes(bytes: &[u8], hash: &[u8; 32]) -> Result<Self, String> {
        let got: [u8; 32] = Sha256::digest(bytes).into();
        if &got != hash {
            return Err("task bytes do not match their hash".into());
        }
        serde_json::from_slice(bytes).map_err(|e| format!("malformed task: {e}"))
    }

    /// The brain settings and the task, world parsed.
    pub fn build(&self) -> Result<(BrainConfig, Task), String> {
        self.brain.validate().map_err(|e| e.to_string())?;
        let worlds = self
            .worlds
            .iter()
            .map(|(name, text)| worldfile::parse(text, name).map(Arc::new))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())?;
        let task = Task {
            worlds,
            starts: self.starts.clone(),
            inputs: self.inputs,
            fitness: self.fitness,
            steps: self.steps,
            trials: self.trials,
            noise: self.noise,
        };
        task.validate().map_err(|e| e.to_string())?;
        Ok((self.brain, task))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arenas::default_avoid_task;
    use crate::evaluate;
    use cambrain_brain::Chromosome;
    use rand::SeedableRng;

    #[test]
    fn a_rebuilt_task_evaluates_bit_for_bit_like_the_original() {
        let brain = BrainConfig::default();
        let task = default_avoid_task();
        let spec = TaskSpec::of(&brain, &task);
        let bytes = spec.to_bytes();
        let back = TaskSpec::from_bytes(&bytes, &spec.hash()).unwrap();
        let (b2, t2) = back.build().unwrap();
        let c = Chromosome::random(brain.space().unwrap(), 0.08, &mut rand_pcg::Pcg64Mcg::seed_from_u64(3));
        let a = evaluate(&brain, &c, &task, 11).unwrap();
        let b = evaluate(&b2, &c, &t2, 11).unwrap();
        assert_eq!(a.fitness.to_bits(), b.fitness.to_bits());
        assert!(TaskSpec::from_bytes(&bytes[1..], &spec.hash()).is_err());
    }
}
