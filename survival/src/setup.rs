//! A survival experiment ready to run (world, network, modules, settings),
//! many runs of it at once, and a survival study's table: what `cambrain
//! survive`, `cambrain survival-study`, `cambrain run` and `cambrain study`
//! share. The command line only turns its flags into a [`Setup`].

use std::path::Path;

use cambrain_action::{Network, NetworkError, NetworkSpec, PAPER_NETWORK};
use cambrain_eval::artifact::Artifact;
use cambrain_eval::{Braitenberg, Driver};
use cambrain_khepera::World;
use serde::{Deserialize, Serialize};

use crate::{Modules, Policy, Summary, SurvivalConfig, SurvivalError, Trace};

/// How a behaviour is chosen (a [`Policy`] without its network).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolicyKind {
    /// Maes's activation network (the paper).
    Maes,
    /// Uniform random choice among the executable behaviours.
    Random,
    /// The first executable of Recharging, Avoiding, Following, Going straight.
    Priority,
}

impl PolicyKind {
    /// Every kind, in the order a study reports them.
    pub const ALL: [PolicyKind; 3] = [PolicyKind::Maes, PolicyKind::Random, PolicyKind::Priority];

    /// Its name in reports.
    pub fn name(&self) -> &'static str {
        match self {
            PolicyKind::Maes => "maes",
            PolicyKind::Random => "random",
            PolicyKind::Priority => "priority",
        }
    }
}

/// What stops a survival run.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The network file is not a valid network.
    #[error("{0}")]
    Network(#[from] NetworkError),
    /// An evolved module cannot be built.
    #[error("the {module} module: {why}")]
    Module {
        /// Which module.
        module: String,
        /// Why.
        why: String,
    },
    /// The world or the start pose does not allow a run.
    #[error(transparent)]
    Survival(#[from] SurvivalError),
    /// The output files could not be written.
    #[error("writing into {folder}: {source}")]
    Write {
        /// The output folder.
        folder: String,
        /// The operating system's error.
        source: std::io::Error,
    },
}

/// One of the two behaviour modules a survival run drives with: an evolved
/// brain or a hand-written controller. The two are chosen apart, so that a
/// study can tell which of them limits survival (an evolved Avoiding
/// Obstacle with a hand-written Following Light, say).
#[derive(Clone, Debug)]
pub enum Controller {
    /// An evolved module (a run's artifact).
    Evolved(Box<Artifact>),
    /// A hand-written Braitenberg controller.
    Hand(Braitenberg),
}

impl Controller {
    /// Both modules: the evolved pair, or without one the Braitenberg
    /// baselines with `light` following the light.
    pub fn pair(modules: Option<(Artifact, Artifact)>, light: Braitenberg) -> (Controller, Controller) {
        match modules {
            Some((a, f)) => (Controller::Evolved(Box::new(a)), Controller::Evolved(Box::new(f))),
            None => (Controller::Hand(Braitenberg::AvoidObstacle), Controller::Hand(light)),
        }
    }

    fn driver(&self) -> Result<Box<dyn Driver>, SetupError> {
        Ok(match self {
            Controller::Evolved(a) => Box::new(a.driver().map_err(|e| SetupError::Module {
                module: a.module.clone(),
                why: e.to_string(),
            })?),
            Controller::Hand(b) => Box::new(*b),
        })
    }
}

/// Everything a survival run needs, checked once.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The arena; its first lit lamp is the recharge area.
    pub world: World,
    /// The action-selection network.
    pub spec: NetworkSpec,
    /// The Avoiding Obstacle module.
    pub avoid: Controller,
    /// The Following Light module.
    pub follow: Controller,
    /// Battery, propositions, step cap, noise, start.
    pub cfg: SurvivalConfig,
}

impl Setup {
    /// A setup, its network and modules checked.
    pub fn new(
        world: World,
        spec: NetworkSpec,
        (avoid, follow): (Controller, Controller),
        cfg: SurvivalConfig,
    ) -> Result<Self, SetupError> {
        let s = Setup {
            world,
            spec,
            avoid,
            follow,
            cfg,
        };
        Network::new(s.spec.clone())?;
        s.modules()?;
        Ok(s)
    }

    /// The paper's network in `world` with these modules (Avoiding
    /// Obstacle, Following Light), capped at `steps`, the other settings the
    /// defaults.
    pub fn paper(world: World, modules: (Controller, Controller), steps: u32) -> Result<Self, SetupError> {
        let spec = NetworkSpec::from_toml(PAPER_NETWORK)?;
        let cfg = SurvivalConfig {
            max_steps: steps,
            ..SurvivalConfig::default()
        };
        Self::new(world, spec, modules, cfg)
    }

    fn modules(&self) -> Result<Modules, SetupError> {
        Ok(Modules {
            avoid: self.avoid.driver()?,
            follow: self.follow.driver()?,
        })
    }

    /// One run with `kind` and the network `spec` (of the same shape as
    /// this setup's).
    pub fn run_with(&self, kind: PolicyKind, spec: &NetworkSpec, seed: u64) -> Result<Trace, SetupError> {
        let policy = match kind {
            PolicyKind::Maes => Policy::Maes(Box::new(Network::new(spec.clone())?)),
            PolicyKind::Random => Policy::Random,
            PolicyKind::Priority => Policy::Priority,
        };
        Ok(crate::run(&self.world, &mut self.modules()?, policy, &self.cfg, seed)?)
    }

    /// One run with this setup's network.
    pub fn run(&self, kind: PolicyKind, seed: u64) -> Result<Trace, SetupError> {
        self.run_with(kind, &self.spec, seed)
    }

    /// One run, its trace, figures and replay page written into `out`.
    pub fn run_into(&self, kind: PolicyKind, seed: u64, out: &Path) -> Result<Summary, SetupError> {
        let trace = self.run(kind, seed)?;
        crate::write_outputs(&trace, &self.world, out).map_err(|source| SetupError::Write {
            folder: out.display().to_string(),
            source,
        })?;
        Ok(trace.summary)
    }

    /// Runs seeds `1..=seeds` of one setting on all cores; the summaries in
    /// seed order (the same whatever the number of cores).
    pub fn many(&self, kind: PolicyKind, spec: &NetworkSpec, seeds: u64) -> Result<Vec<Summary>, SetupError> {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
        let results: Vec<Result<Vec<(u64, Summary)>, SetupError>> = std::thread::scope(|sc| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    sc.spawn(move || {
                        (1..=seeds)
                            .filter(|s| s % threads == t)
                            .map(|s| Ok((s, self.run_with(kind, spec, s)?.summary)))
                            .collect()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("a survival thread panicked"))
                .collect()
        });
        let mut all = Vec::new();
        for r in results {
            all.extend(r?);
        }
        all.sort_by_key(|(s, _)| *s);
        Ok(all.into_iter().map(|(_, s)| s).collect())
    }

    /// A survival study: seeds `1..=seeds` of each policy, then, with
    /// `sweep`, of Maes's network with pi, theta, phi, gamma and delta
    /// changed one at a time. `on_row` sees each row as it is done (a sweep
    /// takes minutes).
    pub fn study(&self, seeds: u64, sweep: bool, mut on_row: impl FnMut(&StudyRow)) -> Result<(), SetupError> {
        for kind in PolicyKind::ALL {
            let runs = self.many(kind, &self.spec, seeds)?;
            on_row(&StudyRow {
                label: kind.name().to_string(),
                sweep: false,
                runs,
            });
        }
        if !sweep {
            return Ok(());
        }
        const SWEEPS: [(&str, [f64; 4]); 5] = [
            ("pi", [5.0, 10.0, 40.0, 80.0]),
            ("theta", [10.0, 25.0, 70.0, 120.0]),
            ("phi", [5.0, 10.0, 40.0, 80.0]),
            ("gamma", [10.0, 35.0, 140.0, 280.0]),
            ("delta", [0.0, 25.0, 100.0, 200.0]),
        ];
        for (name, values) in SWEEPS {
            for v in values {
                let mut spec = self.spec.clone();
                let p = &mut spec.params;
                match name {
                    "pi" => p.pi = v,
                    "theta" => p.theta = v,
                    "phi" => p.phi = v,
                    "gamma" => p.gamma = v,
                    _ => p.delta = v,
                }
                let runs = self.many(PolicyKind::Maes, &spec, seeds)?;
                on_row(&StudyRow {
                    label: format!("{name} = {v}"),
                    sweep: true,
                    runs,
                });
            }
        }
        Ok(())
    }
}

/// One row of a survival study: a setting and its runs.
#[derive(Clone, Debug)]
pub struct StudyRow {
    /// The policy, or the parameter changed (`theta = 70`).
    pub label: String,
    /// A row of the parameter sweep (Maes's network, one parameter changed).
    pub sweep: bool,
    /// The runs, in seed order.
    pub runs: Vec<Summary>,
}

/// The head of a study's markdown table (`first` names the first column).
pub fn study_header(first: &str) -> String {
    format!(
        "| {first} | min | q1 | median | q3 | max | >= {t} | at cap | mean recharges |\n|---|---|---|---|---|---|---|---|---|",
        t = PAPER_STEPS
    )
}

/// The paper's survival figure, steps.
pub const PAPER_STEPS: u32 = 4690;

impl StudyRow {
    /// The row in markdown: the quartiles of steps survived, the runs
    /// reaching the paper's 4690 steps and the cap, the mean recharges.
    pub fn markdown(&self) -> String {
        let runs = &self.runs;
        let mut steps: Vec<u32> = runs.iter().map(|s| s.steps_survived).collect();
        let (min, q1, med, q3, max) = quantiles(&mut steps);
        let ok = runs.iter().filter(|s| s.steps_survived >= PAPER_STEPS).count();
        let rech = runs.iter().map(|s| s.recharges as f64).sum::<f64>() / runs.len().max(1) as f64;
        let capped = runs.iter().filter(|s| s.capped).count();
        format!(
            "| {} | {min} | {q1} | {med} | {q3} | {max} | {ok}/{n} | {capped}/{n} | {rech:.1} |",
            self.label,
            n = runs.len()
        )
    }
}

/// Minimum, quartiles and maximum (nearest rank); zeros for no values.
fn quantiles(v: &mut [u32]) -> (u32, u32, u32, u32, u32) {
    if v.is_empty() {
        return (0, 0, 0, 0, 0);
    }
    v.sort_unstable();
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (q(0.0), q(0.25), q(0.5), q(0.75), q(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn many_runs_are_in_seed_order_and_the_same_as_one_by_one() {
        let mut s = Setup::paper(
            cambrain_eval::arenas::survival_arena(),
            Controller::pair(None, Braitenberg::FollowLight),
            600,
        )
        .unwrap();
        s.cfg.battery_start = 300.0;
        let all = s.many(PolicyKind::Random, &s.spec, 5).unwrap();
        let json = |x: &Summary| serde_json::to_string(x).unwrap();
        let one: Vec<String> = (1..=5)
            .map(|k| json(&s.run(PolicyKind::Random, k).unwrap().summary))
            .collect();
        assert_eq!(all.iter().map(json).collect::<Vec<_>>(), one);
        assert!(
            one.iter().any(|j| *j != one[0]),
            "the seeds give different runs, so the order is checked"
        );
        let row = StudyRow {
            label: "random".into(),
            sweep: false,
            runs: all,
        };
        let md = row.markdown();
        assert!(md.starts_with("| random | "), "{md}");
        assert!(md.contains("/5 |"), "{md}");
        assert_eq!(quantiles(&mut [5, 1, 3, 2, 4]), (1, 2, 3, 4, 5));
    }

    /// A random brain as an Avoiding Obstacle artifact: it drives unlike the
    /// Braitenberg avoider, which is all the test below needs.
    fn random_avoider() -> Artifact {
        use cambrain_brain::{BrainConfig, Chromosome, Pcg64Fast};
        use cambrain_eval::{Fitness, ModuleInputs};
        use rand::SeedableRng;
        let cfg = BrainConfig::default();
        let c = Chromosome::random(cfg.space().unwrap(), 0.08, &mut Pcg64Fast::seed_from_u64(3));
        Artifact::new(
            "avoid_obstacle",
            "test",
            3,
            0,
            cfg,
            ModuleInputs::Ir,
            Fitness::AvoidObstacle,
            vec![],
            &c,
        )
    }

    #[test]
    fn each_module_slot_drives_only_its_own_behaviour() {
        use crate::{AO, FL};
        let arena = cambrain_eval::arenas::survival_arena();
        let setup = |m| Setup::paper(arena.clone(), m, 3000).unwrap();
        let hand = setup(Controller::pair(None, Braitenberg::FollowLight));
        let other_avoid = setup((
            Controller::Evolved(Box::new(random_avoider())),
            Controller::Hand(Braitenberg::FollowLight),
        ));
        let other_follow = setup((
            Controller::Hand(Braitenberg::AvoidObstacle),
            Controller::Hand(Braitenberg::FollowLightStraight),
        ));
        let base = hand.run(PolicyKind::Random, 4).unwrap().rows;
        for (swapped, slot) in [(&other_avoid, AO), (&other_follow, FL)] {
            let first = base
                .iter()
                .position(|r| r.selected == Some(slot))
                .expect("the baseline run selects both modules, so each slot is tried");
            let rows = swapped.run(PolicyKind::Random, 4).unwrap().rows;
            // Until the swapped module first drives, nothing differs: the
            // other slot, the policy and the simulator are untouched.
            for (a, b) in base[..first].iter().zip(&rows[..first]) {
                assert_eq!((a.x, a.y, a.motors, a.selected), (b.x, b.y, b.motors, b.selected));
            }
            assert_eq!(rows[first].selected, Some(slot));
            // From there on the swapped module's own commands show.
            let differs = base[first..]
                .iter()
                .zip(&rows[first..])
                .take_while(|(a, b)| a.selected == b.selected)
                .any(|(a, b)| a.motors != b.motors);
            assert!(differs, "slot {slot}: the swapped module never drove differently");
        }
    }
}
