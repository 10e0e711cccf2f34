//! Parameters of growth, signalling and I/O (spec section 5, items 1-5).

use serde::{Deserialize, Serialize};

use crate::{BrainError, Dims};

/// Which signalling rules to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// CodiCA exactly: neuron gain +1 per step, fires when its sum exceeds 31,
    /// dendrites sum their inputs capped at 2, blank cells pass a signal straight
    /// on (CodiCA never clears a blank cell's buffer).
    Codi,
    /// The paper's reading: a neuron accumulates its inputs and fires when the sum
    /// exceeds [`SignalParams::threshold`], dendrites OR their 1-bit inputs, blank
    /// cells transmit nothing.
    #[default]
    Paper,
}

/// What the chromosome's direction bits gate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Gating {
    /// CoDi: the bits gate growth only.
    #[default]
    Growth,
    /// The paper's literal reading: the bits also gate where an axon sends signals.
    Signal,
}

/// Signalling parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SignalParams {
    /// The rule set. Default: `paper`.
    pub preset: Preset,
    /// Firing threshold of the `paper` preset: a neuron fires when its
    /// accumulated input exceeds it (spikes). Default 2, as on the CBM.
    /// The `codi` preset always uses 31.
    pub threshold: u32,
    /// Firing threshold of the output neurons under `paper`, if it differs
    /// from `threshold`. Default: none (the same). With 0 an output fires at
    /// every CA step in which any input reaches it, so a wheel can reach full
    /// speed from a single incoming spike train.
    pub output_threshold: Option<u32>,
    /// What the direction bits gate. Default: `growth`.
    pub gating: Gating,
    /// Draw initial neuron activations from the evaluation RNG (true) or start
    /// every neuron at 0 (false). Default true.
    pub random_init: bool,
}

impl Default for SignalParams {
    fn default() -> Self {
        Self {
            preset: Preset::Paper,
            threshold: 2,
            output_threshold: None,
            gating: Gating::Growth,
            random_init: true,
        }
    }
}

impl SignalParams {
    /// The `codi` preset with CodiCA's settings.
    pub fn codi() -> Self {
        Self {
            preset: Preset::Codi,
            ..Self::default()
        }
    }
    /// The firing threshold of output neurons.
    pub fn output_fire_threshold(&self) -> i32 {
        match (self.preset, self.output_threshold) {
            (Preset::Paper, Some(t)) => t as i32,
            _ => self.fire_threshold(),
        }
    }
    /// Activation added to every neuron at every step (CodiCA's default gain).
    pub fn gain(&self) -> i32 {
        match self.preset {
            Preset::Codi => 1,
            Preset::Paper => 0,
        }
    }
    /// A neuron fires when its activation exceeds this.
    pub fn fire_threshold(&self) -> i32 {
        match self.preset {
            Preset::Codi => 31,
            Preset::Paper => self.threshold as i32,
        }
    }
    /// The largest value a dendrite passes on.
    pub fn dendrite_cap(&self) -> u8 {
        match self.preset {
            Preset::Codi => 2,
            Preset::Paper => 1,
        }
    }
    /// Whether blank cells pass signals straight through (CodiCA's behaviour).
    pub fn blank_relay(&self) -> bool {
        self.preset == Preset::Codi
    }
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), BrainError> {
        for (name, v) in [
            ("signal.threshold", Some(self.threshold)),
            ("signal.output_threshold", self.output_threshold),
        ] {
            if let Some(v) = v.filter(|&v| v > 1000) {
                return Err(BrainError::BadParam {
                    name,
                    value: v.to_string(),
                    why: "must be at most 1000 spikes".into(),
                });
            }
        }
        Ok(())
    }
}

/// How output neurons become wheel commands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OutputMode {
    /// Four outputs (left-forward, left-backward, right-forward, right-backward);
    /// wheel = round(10 * (n_fwd - n_bwd) / K). A silent network stands still.
    #[default]
    Paired,
    /// Two outputs (left, right); wheel = round(20 * n / K - 10).
    Single,
    /// Two outputs (left, right); wheel = round(10 - 20 * n / K): a silent
    /// network drives straight ahead at full speed and spikes slow a wheel,
    /// then reverse it. CoDi signals only excite, so this is the one coding
    /// here in which a stimulus can reverse a wheel (see EXPERIMENTS.md).
    Inverted,
}

impl OutputMode {
    /// Number of output cells.
    pub fn outputs(&self) -> usize {
        match self {
            OutputMode::Paired => 4,
            OutputMode::Single | OutputMode::Inverted => 2,
        }
    }
}

/// Input and output coding (spec 5.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IoConfig {
    /// CA signalling steps per robot step (K). Default 32.
    pub ca_steps_per_robot_step: u32,
    /// Add a bias input cell that spikes at every CA step. Default true.
    pub bias: bool,
    /// Output coding. Default `paired`.
    pub outputs: OutputMode,
}

impl Default for IoConfig {
    fn default() -> Self {
        Self {
            ca_steps_per_robot_step: 32,
            bias: true,
            outputs: OutputMode::Paired,
        }
    }
}

/// Everything that defines a brain apart from its chromosome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BrainConfig {
    /// Space size `[x, y, z]` in cells. Default `[24, 24, 1]`.
    pub dims: [u32; 3],
    /// Signalling rules.
    pub signal: SignalParams,
    /// Input and output coding.
    pub io: IoConfig,
}

impl Default for BrainConfig {
    fn default() -> Self {
        Self {
            dims: [24, 24, 1],
            signal: SignalParams::default(),
            io: IoConfig::default(),
        }
    }
}

impl BrainConfig {
    /// The validated space.
    pub fn space(&self) -> Result<Dims, BrainError> {
        Dims::new(self.dims[0], self.dims[1], self.dims[2])
    }
    /// Checks every field.
    pub fn validate(&self) -> Result<(), BrainError> {
        self.space()?;
        self.signal.validate()?;
        let k = self.io.ca_steps_per_robot_step;
        if !(1..=4096).contains(&k) {
            return Err(BrainError::BadParam {
                name: "io.ca_steps_per_robot_step",
                value: k.to_string(),
                why: "must be between 1 and 4096".into(),
            });
        }
        Ok(())
    }
}
