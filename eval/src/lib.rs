//! The evaluator: a chromosome, a task and a seed give a fitness, bit for bit.
//!
//! A [`Task`] names an arena, how start poses are chosen, which sensors feed
//! the module, the fitness function, and how many steps and trials to run.
//! [`evaluate`] grows the chromosome once, then runs each trial: the robot
//! reads its sensors, the brain turns them into wheel speeds over K CA steps,
//! the robot moves, and the step is scored (spec 5.8).
//!
//! # The one design decision
//! Every random draw comes from a stream derived from `(seed, trial, purpose)`
//! ([`stream`]): start pose, brain (initial activations and input spikes) and
//! simulator noise each have their own. So a trial's result depends on nothing
//! but its inputs: not on which worker runs it, nor on what ran before.

use std::sync::Arc;

use cambrain_brain::io::spike_threshold;
use cambrain_brain::{BrainConfig, BrainError, Chromosome, Pcg64Fast};
use cambrain_khepera::robot::MAX_SPEED;
use cambrain_khepera::world::CELL_MM;
use cambrain_khepera::{Pose, Robot, SensorReadings, World};
use libm::sqrt;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub mod arenas;
pub mod artifact;
pub mod driver;
pub mod generate;
pub mod spec;

pub use driver::{BrainDriver, Braitenberg, Driver};

/// Changes whenever the same inputs could give a different fitness, or a
/// task could name something an older evaluator cannot run. Workers refuse a
/// run whose evaluator version differs from theirs.
///
/// 2: the `reach_light` fitness (the fitness of every task /1 could run is
/// unchanged).
/// 3: a task holds several worlds (trial `t` runs in world `t % n`), random
/// start poses may keep away from the lamps, and `reach_light` raises its
/// collision-free share to the power [`REACH_COLLISION_POWER`].
/// 4: a module's inputs may be ordered by side
/// ([`ModuleInputs::LightAndIrBySide`] and its variants, of which one reads
/// a 17th cell, [`SensorReadings::stalled`]). Every task /3 could run scores
/// the same. (The by-side orders came on 2026-12-21 without this bump, so
/// until now a coordinator could hand a /3 worker of before a task it
/// cannot decode, where it now refuses that worker's ready message.)
pub const EVALUATOR_VERSION: &str = "cambrain-eval/4";

/// What went wrong in an evaluation.
#[derive(Debug, Error)]
pub enum EvalError {
    /// The brain could not be built.
    #[error(transparent)]
    Brain(#[from] BrainError),
    /// No start pose could be found.
    #[error("no collision-free start pose in region {region:?} of world {world} after {tries} tries")]
    NoStartPose {
        /// The world.
        world: String,
        /// The region searched, `[x0, y0, x1, y1]` mm.
        region: [f64; 4],
        /// Attempts made.
        tries: u32,
    },
    /// A task field is out of range.
    #[error("invalid task: {0}")]
    BadTask(String),
}

/// Which sensors feed the module's input cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModuleInputs {
    /// The 8 IR values, p = IR / 1023.
    Ir,
    /// The 8 light values, p = (500 - light) / 450.
    Light,
    /// The 8 light values, then the 8 IR values.
    LightAndIr,
    /// The same 16 values, ordered by the wheel they should steer
    /// ([`BY_SIDE`]): first the eight that call for a left turn (light on the
    /// left, IR on the right; the input cells next to the left wheel's output
    /// on the border), then their mirror images. Input cells sit on the west
    /// border in this order and the left wheel's output above the right
    /// one's, so in a 2-D space the two-sided reflex (light to the wheel on
    /// its side, IR to the other one) needs no paths that cross, where
    /// `LightAndIr`'s order needs two that do (EXPERIMENTS.md section 5).
    LightAndIrBySide,
    /// [`ModuleInputs::LightAndIrBySide`] with the two front IR sensors (2
    /// and 3) side by side in the middle of the border
    /// ([`BY_SIDE_FRONT_MIDDLE`]), where the back ones were: each still in
    /// its half, but an obstacle dead ahead lights two neighbouring cells
    /// that one grown path can take to one wheel, where in
    /// `LightAndIrBySide`'s order its two signals start next to opposite
    /// outputs and can cancel (EXPERIMENTS.md section 5, "Where the
    /// collisions on the way come from").
    LightAndIrBySideFrontMiddle,
    /// [`ModuleInputs::LightAndIrBySide`]'s 16 cells with a 17th in the
    /// middle of the border, between the two halves: it spikes at every CA
    /// step of a robot step whose last move was blocked
    /// ([`SensorReadings::stalled`]), and never otherwise. A departure from
    /// the paper, whose modules see only the 16 sensors: the collisions
    /// Following Light's champions make are a robot pinned against an
    /// obstacle for the rest of a trial, and a pinned robot's 16 readings
    /// barely change (EXPERIMENTS.md section 5, "Where the collisions on the
    /// way come from"). The cell lies as far from one wheel's output as from
    /// the other's, so neither side is favoured.
    LightAndIrBySideStall,
    /// The 8 IR values ordered by the wheel they should steer
    /// ([`IR_BY_SIDE`]), as [`ModuleInputs::LightAndIrBySide`] orders its
    /// IR half: first the four on the robot's right (an obstacle there calls
    /// for a left turn; the cells next to the left wheel's output), then
    /// their mirror images, read from the far end. In sensor order (`Ir`)
    /// IR 0-2 and 3-5 each lie in one run down the border, and evolved
    /// avoiders turn one way only (EXPERIMENTS.md section 3, "Which module
    /// limits survival").
    IrBySide,
}

/// [`ModuleInputs::LightAndIrBySide`]'s order: input cell `k` gets
/// `LightAndIr`'s value `BY_SIDE[k]` (light `0..8`, IR `8..16`). Light 0, 1,
/// 2 and 7 lie on the robot's left, IR 3, 4, 5 and 6 on its right; the
/// second half is the first's mirror image (sensor `i` and `5 - i`, and 6
/// and 7, swap sides), read from the far end.
pub const BY_SIDE: [usize; 16] = [0, 1, 2, 13, 12, 11, 7, 14, 15, 6, 10, 9, 8, 3, 4, 5];

/// [`ModuleInputs::IrBySide`]'s order: input cell `k` gets IR `IR_BY_SIDE[k]`.
/// It is [`BY_SIDE`] with the light cells left out (IR 5, 4, 3, 6, then the
/// mirror images 7, 2, 1, 0): cells `k` and `7 - k` hold mirror-image
/// sensors.
pub const IR_BY_SIDE: [usize; 8] = [5, 4, 3, 6, 7, 2, 1, 0];

/// [`ModuleInputs::LightAndIrBySideFrontMiddle`]'s order: [`BY_SIDE`] with
/// IR 3 and IR 6 swapped, and IR 2 and IR 7 (their mirror images), so that
/// IR 3 and IR 2 take cells 7 and 8.
pub const BY_SIDE_FRONT_MIDDLE: [usize; 16] = [0, 1, 2, 13, 12, 14, 7, 11, 10, 6, 15, 9, 8, 3, 4, 5];

impl ModuleInputs {
    /// Every kind of input, for what must list them all (the artifact's
    /// JSON schema, checked by a test against this list).
    pub const ALL: [ModuleInputs; 7] = [
        ModuleInputs::Ir,
        ModuleInputs::Light,
        ModuleInputs::LightAndIr,
        ModuleInputs::LightAndIrBySide,
        ModuleInputs::LightAndIrBySideFrontMiddle,
        ModuleInputs::LightAndIrBySideStall,
        ModuleInputs::IrBySide,
    ];

    /// Number of sensor input cells.
    pub fn count(&self) -> usize {
        match self {
            ModuleInputs::Ir | ModuleInputs::Light | ModuleInputs::IrBySide => 8,
            ModuleInputs::LightAndIr | ModuleInputs::LightAndIrBySide | ModuleInputs::LightAndIrBySideFrontMiddle => 16,
            ModuleInputs::LightAndIrBySideStall => 17,
        }
    }

    /// For the inputs by side, the order of the 16 sensor values on the
    /// border, as indices into `LightAndIr`'s (light `0..8`, IR `8..16`);
    /// `None` for the inputs in sensor order.
    fn by_side_order(&self) -> Option<&'static [usize; 16]> {
        match self {
            ModuleInputs::LightAndIrBySide | ModuleInputs::LightAndIrBySideStall => Some(&BY_SIDE),
            ModuleInputs::LightAndIrBySideFrontMiddle => Some(&BY_SIDE_FRONT_MIDDLE),
            ModuleInputs::Ir | ModuleInputs::Light | ModuleInputs::LightAndIr | ModuleInputs::IrBySide => None,
        }
    }

    pub(crate) fn probabilities(&self, s: &SensorReadings, out: &mut Vec<u64>) {
        out.clear();
        let (ir_table, light_table) = threshold_tables();
        let ir =
            s.ir.iter()
                .map(|&v| ir_table.get(v as usize).copied().unwrap_or_else(|| ir_threshold(v)));
        let light = s.light.iter().map(|&v| {
            light_table
                .get(v as usize)
                .copied()
                .unwrap_or_else(|| light_threshold(v))
        });
        let Some(order) = self.by_side_order() else {
            match self {
                ModuleInputs::Ir => out.extend(ir),
                ModuleInputs::Light => out.extend(light),
                ModuleInputs::LightAndIr => out.extend(light.chain(ir)),
                ModuleInputs::IrBySide => {
                    let mut all = [0u64; 8];
                    all.iter_mut().zip(ir).for_each(|(a, t)| *a = t);
                    out.extend(IR_BY_SIDE.iter().map(|&k| all[k]));
                }
                // `by_side_order` gave these an order.
                ModuleInputs::LightAndIrBySide
                | ModuleInputs::LightAndIrBySideFrontMiddle
                | ModuleInputs::LightAndIrBySideStall => {
                    unreachable!("{self:?} has an order by side")
                }
            }
            return;
        };
        let mut all = [0u64; 16];
        all.iter_mut().zip(light.chain(ir)).for_each(|(a, t)| *a = t);
        out.extend(order.iter().map(|&k| all[k]));
        if *self == ModuleInputs::LightAndIrBySideStall {
            out.insert(8, spike_threshold(if s.stalled { 1.0 } else { 0.0 }));
        }
    }
}

/// An IR reading's spike threshold: its share of 1023.
fn ir_threshold(v: u16) -> u64 {
    spike_threshold(v as f64 / 1023.0)
}

/// A light reading's spike threshold: brightness (500 dark, 50 brightest).
fn light_threshold(v: u16) -> u64 {
    spike_threshold((500.0 - v as f64) / 450.0)
}

/// The thresholds of the readings 0..1024, IR then light, worked out once
/// by the functions above (readings beyond go through them directly).
fn threshold_tables() -> &'static ([u64; 1024], [u64; 1024]) {
    static TABLES: std::sync::OnceLock<([u64; 1024], [u64; 1024])> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        (
            std::array::from_fn(|v| ir_threshold(v as u16)),
            std::array::from_fn(|v| light_threshold(v as u16)),
        )
    })
}

/// The per-step score (spec 5.8); a step with a collision scores 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fitness {
    /// Floreano-Mondada: V * (1 - sqrt(dv)) * (1 - i), V = mean signed wheel
    /// speed / 10 clipped at 0, dv = |L - R| / 20, i = max IR / 1023.
    AvoidObstacle,
    /// The same times lambda = (500 - min light) / 450.
    FollowLight,
    /// [`Fitness::AvoidObstacle`] per step, and the trial's mean multiplied
    /// by its share of collision-free steps to the power
    /// [`REACH_COLLISION_POWER`], as [`Fitness::ReachLight`] does: at 5 %
    /// collisions a fifth of the score is lost, where the per-step score
    /// alone loses 5 %.
    AvoidObstacleSafe,
    /// [`Fitness::AvoidObstacleSafe`] with V capped at [`CAUTIOUS_SPEED`]
    /// of full speed (and scaled so the cap scores 1): speed beyond what
    /// the IR sensors' short reach can brake for earns nothing more.
    AvoidObstacleCautious,
    /// Reaching a lamp, scored per trial (spec 1.6's alternative for
    /// Following Light: reward the approach, and a bonus for arriving). A
    /// trial that comes within [`REACH_MM`] of a lamp at step t of T scores
    /// 1 - t / 2T; one that never does scores half the fraction of the start
    /// distance it closed at best. Either is multiplied by the fraction of
    /// steps before arriving (or of all steps) without a collision, to the
    /// power [`REACH_COLLISION_POWER`]. What the
    /// robot does once it has arrived is not scored: the lamp is an obstacle,
    /// and staying at it is the next behaviour's business (in the survival
    /// run, Recharging Battery's).
    ///
    /// The per-step product above is zero wherever the lamp is out of the
    /// light sensors' 250 mm reach, so it says nothing about finding a lamp
    /// the robot cannot yet see; this fitness does.
    ReachLight,
    /// [`Fitness::ReachLight`], with a trial that never arrives scored for
    /// its search as well as its approach: half the mean of the share of
    /// the start distance it closed at best and its coverage, the share of
    /// the arena's open squares (a tenth of a side each, [`SQUARES`]) it
    /// drove through. A robot that keeps to the walls crosses the ring of
    /// squares along them; one that crosses the room crosses more, and
    /// finds a lamp in the middle, which `reach_light` rewards only once
    /// the robot comes near it. Arriving scores as in `reach_light`.
    ReachLightExplore,
    /// [`Fitness::ReachLight`] with the collision-free share on the way
    /// raised to [`STRICT_COLLISION_POWER`] instead: at 5 % collisions a
    /// third of the score is lost, at 10 % more than half, so a trial that
    /// pushes through obstacles to the lamp scores less than a clean one
    /// that closes most of the distance without arriving.
    ReachLightStrict,
    /// Following Light's bar in one score, made to choose between finished
    /// modules on validation rather than to train by: 1 for a trial that
    /// reaches the lamp and 0 for one that does not, less
    /// [`BAR_COLLISION_WEIGHT`] times the share of its steps on the way
    /// (before arriving, or all of them) that collided. Its mean over the
    /// trials is the reach rate less twice the mean collision rate on the
    /// way, so it can be negative. Over 110 tuning runs (EXPERIMENTS.md
    /// section 5, "The best of several runs") it ranked runs by what they
    /// do on other arenas far better than `reach_light` did.
    ReachLightBar,
    /// Avoiding Obstacle's bar in one score, made to choose between finished
    /// modules on validation as [`Fitness::ReachLightBar`] is for Following
    /// Light: a trial's mean per-step speed capped at [`CAUTIOUS_SPEED`]
    /// (scaled so the cap scores 1; a collided step scores 0, as every step
    /// score does), less [`AVOID_BAR_COLLISION_WEIGHT`] times its share of
    /// collided steps. Neither turning nor nearness to a wall costs
    /// anything: the bar asks only speed and no collisions. It can be
    /// negative.
    AvoidObstacleBar,
}

impl Fitness {
    /// Every fitness, as [`ModuleInputs::ALL`] lists every input.
    pub const ALL: [Fitness; 9] = [
        Fitness::AvoidObstacle,
        Fitness::FollowLight,
        Fitness::AvoidObstacleSafe,
        Fitness::AvoidObstacleCautious,
        Fitness::ReachLight,
        Fitness::ReachLightExplore,
        Fitness::ReachLightStrict,
        Fitness::ReachLightBar,
        Fitness::AvoidObstacleBar,
    ];
}

/// Squares along each side of the arena for [`Fitness::ReachLightExplore`]'s
/// coverage: 10, of 100 mm in KSim's 1000 mm arena.
pub const SQUARES: usize = 10;

/// The square the robot's centre is in, as a bit of a 100-bit mask.
fn square_bit(p: &Pose) -> u128 {
    let side = cambrain_khepera::world::BITMAP_SIDE as f64 * CELL_MM / SQUARES as f64;
    let (i, j) = ((p.x / side) as i64, (p.y / side) as i64);
    let (i, j) = (
        i.clamp(0, SQUARES as i64 - 1) as usize,
        j.clamp(0, SQUARES as i64 - 1) as usize,
    );
    1u128 << (j * SQUARES + i)
}

/// The squares whose centre the robot could stand at (as a start pose
/// needs): what coverage is a share of.
fn open_squares(world: &World) -> u128 {
    let side = cambrain_khepera::world::BITMAP_SIDE as f64 * CELL_MM / SQUARES as f64;
    let mut open = 0u128;
    for j in 0..SQUARES {
        for i in 0..SQUARES {
            let (x, y) = ((i as f64 + 0.5) * side, (j as f64 + 0.5) * side);
            if world.clearance((x / CELL_MM) as i32, (y / CELL_MM) as i32) >= START_CLEARANCE_CELLS {
                open |= 1u128 << (j * SQUARES + i);
            }
        }
    }
    open
}

impl Fitness {
    /// The score of one step with wheel speeds `l`, `r` and readings `s`
    /// (0 for [`Fitness::ReachLight`], which scores whole trials).
    pub fn step_score(&self, l: i32, r: i32, s: &SensorReadings) -> f64 {
        let max = MAX_SPEED as f64;
        let v = ((l + r) as f64 / 2.0 / max).max(0.0);
        let dv = (l - r).abs() as f64 / (2.0 * max);
        let i = s.max_ir() as f64 / 1023.0;
        let base = v * (1.0 - sqrt(dv)) * (1.0 - i);
        match self {
            Fitness::AvoidObstacle | Fitness::AvoidObstacleSafe => base,
            Fitness::AvoidObstacleCautious => v.min(CAUTIOUS_SPEED) / CAUTIOUS_SPEED * (1.0 - sqrt(dv)) * (1.0 - i),
            Fitness::AvoidObstacleBar => v.min(CAUTIOUS_SPEED) / CAUTIOUS_SPEED,
            Fitness::FollowLight => base * ((500.0 - s.min_light() as f64) / 450.0).clamp(0.0, 1.0),
            Fitness::ReachLight | Fitness::ReachLightExplore | Fitness::ReachLightStrict | Fitness::ReachLightBar => {
                0.0
            }
        }
    }

    /// The score of a whole trial of `steps` steps, from the mean step score
    /// and what [`run_trials`] saw of the lamps.
    fn trial_score(&self, mean_step_score: f64, steps: u32, lamp: &LampTrack) -> f64 {
        match self {
            Fitness::AvoidObstacle | Fitness::FollowLight => mean_step_score,
            Fitness::AvoidObstacleSafe | Fitness::AvoidObstacleCautious => {
                let free = (1.0 - lamp.collisions as f64 / steps.max(1) as f64).clamp(0.0, 1.0);
                mean_step_score * libm::pow(free, REACH_COLLISION_POWER)
            }
            Fitness::AvoidObstacleBar => {
                let share = (lamp.collisions as f64 / steps.max(1) as f64).min(1.0);
                mean_step_score - AVOID_BAR_COLLISION_WEIGHT * share
            }
            Fitness::ReachLightBar => {
                let window = lamp.reached.map_or(steps, |at| at.max(1)).max(1) as f64;
                let reached = if lamp.reached.is_some() { 1.0 } else { 0.0 };
                reached - BAR_COLLISION_WEIGHT * (lamp.collisions_before as f64 / window).min(1.0)
            }
            Fitness::ReachLight | Fitness::ReachLightExplore | Fitness::ReachLightStrict => {
                let t = steps as f64;
                let (score, window) = match lamp.reached {
                    Some(at) => (1.0 - at as f64 / (2.0 * t), at.max(1) as f64),
                    None if lamp.start.is_finite() && lamp.start > 0.0 => {
                        let closed = ((lamp.start - lamp.closest) / lamp.start).clamp(0.0, 1.0);
                        let found = match self {
                            Fitness::ReachLightExplore => 0.5 * (closed + lamp.coverage),
                            Fitness::ReachLight | Fitness::ReachLightStrict => closed,
                            not_reach => unreachable!("{not_reach:?} scores per step"),
                        };
                        (0.5 * found, t)
                    }
                    None => (0.0, t),
                };
                let free = (1.0 - lamp.collisions_before as f64 / window).clamp(0.0, 1.0);
                let power = match self {
                    Fitness::ReachLightStrict => STRICT_COLLISION_POWER,
                    Fitness::ReachLight | Fitness::ReachLightExplore => REACH_COLLISION_POWER,
                    not_reach => unreachable!("{not_reach:?} scores per step"),
                };
                score * libm::pow(free, power)
            }
        }
    }
}

/// What a trial saw of the lamps, for [`Fitness::ReachLight`].
struct LampTrack {
    /// Distance to the nearest lamp at the start, mm (infinite with none on).
    start: f64,
    /// The closest the robot came, mm.
    closest: f64,
    /// The step it came within [`REACH_MM`], if it did.
    reached: Option<u32>,
    /// Collisions before that step (or in the whole trial).
    collisions_before: u32,
    /// Collisions over the whole trial.
    collisions: u32,
    /// The share of the open squares driven through before arriving, for
    /// [`Fitness::ReachLightExplore`] (0 for the others).
    coverage: f64,
}

/// How a trial's start pose is chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum StartPoses {
    /// Uniform over a region `[x0, y0, x1, y1]` mm, any heading, collision-free.
    Random {
        /// The region, mm.
        region: [f64; 4],
        /// Keep at least this far (mm, centre to centre) from every lit lamp,
        /// so a Following Light trial does not start at its goal. Default 0.
        #[serde(default, skip_serializing_if = "is_zero")]
        away_from_lamp_mm: f64,
    },
    /// Trial `t` starts at `poses[t % len]` (`[x mm, y mm, heading deg]`),
    /// moved by up to `jitter_mm` and turned by up to `jitter_deg`.
    Fixed {
        /// The poses.
        poses: Vec<[f64; 3]>,
        /// Position jitter, mm.
        jitter_mm: f64,
        /// Heading jitter, degrees.
        jitter_deg: f64,
    },
}

/// Cells of clearance a start pose needs around the robot's centre (KSim's
/// collision points are 15 cells out).
const START_CLEARANCE_CELLS: u8 = 17;
const START_TRIES: u32 = 10_000;

impl StartPoses {
    /// The start pose of a trial, drawn from `rng`.
    pub fn draw<R: Rng>(&self, world: &World, trial: u32, rng: &mut R) -> Result<Pose, EvalError> {
        match self {
            StartPoses::Random {
                region,
                away_from_lamp_mm,
            } => {
                let lamps: Vec<(f64, f64)> = world.lamps().iter().filter(|l| l.on).map(|l| (l.x, l.y)).collect();
                for _ in 0..START_TRIES {
                    let x = rng.random_range(region[0]..region[2]);
                    let y = rng.random_range(region[1]..region[3]);
                    let deg = rng.random_range(-180.0..180.0);
                    let p = Pose::from_degrees(x, y, deg);
                    if world.clearance((x / CELL_MM) as i32, (y / CELL_MM) as i32) >= START_CLEARANCE_CELLS
                        && lamp_distance(&p, &lamps) >= *away_from_lamp_mm
                    {
                        return Ok(p);
                    }
                }
                Err(EvalError::NoStartPose {
                    world: world.name.clone(),
                    region: *region,
                    tries: START_TRIES,
                })
            }
            StartPoses::Fixed {
                poses,
                jitter_mm,
                jitter_deg,
            } => {
                let [x, y, deg] = poses[trial as usize % poses.len()];
                let j = |r: &mut R, w: f64| if w > 0.0 { r.random_range(-w..w) } else { 0.0 };
                let (dx, dy, da) = (j(rng, *jitter_mm), j(rng, *jitter_mm), j(rng, *jitter_deg));
                Ok(Pose::from_degrees(x + dx, y + dy, deg + da))
            }
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// An evaluation task.
#[derive(Clone, Debug)]
pub struct Task {
    /// The arenas: trial `t` runs in `worlds[t % worlds.len()]`.
    pub worlds: Vec<Arc<World>>,
    /// Start poses.
    pub starts: StartPoses,
    /// Sensors feeding the module.
    pub inputs: ModuleInputs,
    /// The per-step score.
    pub fitness: Fitness,
    /// Robot steps per trial.
    pub steps: u32,
    /// Trials; the fitness is their mean.
    pub trials: u32,
    /// KSim sensor and motor noise on or off.
    pub noise: bool,
}

impl Task {
    /// Following Light's trials as the study measures them: `trials` of
    /// 1000 steps in `world`, with noise, each from a random start pose at
    /// least 250 mm from the lamp, scored by [`Fitness::ReachLight`]. (A
    /// module's own inputs come from its artifact: [`run_trials`] does not
    /// read `inputs`.)
    pub fn lamp_search(world: Arc<World>, trials: u32) -> Task {
        Task {
            worlds: vec![world],
            starts: StartPoses::Random {
                region: [60.0, 60.0, 940.0, 940.0],
                away_from_lamp_mm: 250.0,
            },
            inputs: ModuleInputs::LightAndIr,
            fitness: Fitness::ReachLight,
            steps: 1000,
            trials,
            noise: true,
        }
    }

    /// The world trial `t` runs in.
    pub fn world_of(&self, t: u32) -> &World {
        &self.worlds[t as usize % self.worlds.len()]
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), EvalError> {
        if self.worlds.is_empty() {
            return Err(EvalError::BadTask("no worlds: a task needs at least one".into()));
        }
        if self.steps == 0 || self.trials == 0 {
            return Err(EvalError::BadTask(format!(
                "steps ({}) and trials ({}) must be at least 1",
                self.steps, self.trials
            )));
        }
        match &self.starts {
            StartPoses::Fixed { poses, .. } if poses.is_empty() => {
                Err(EvalError::BadTask("fixed start poses: the list is empty".into()))
            }
            StartPoses::Random { region, .. } if !(region[0] < region[2] && region[1] < region[3]) => {
                Err(EvalError::BadTask(format!(
                    "random start region {region:?} is empty (want [x0, y0, x1, y1] with x0 < x1, y0 < y1)"
                )))
            }
            _ => Ok(()),
        }
    }
}

/// What one trial did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrialReport {
    /// Mean step score.
    pub fitness: f64,
    /// Steps that ended in a collision.
    pub collisions: u32,
    /// Mean of (L + R) / 2 / 10 over the steps (signed).
    pub mean_speed: f64,
    /// The pose before every step and after the last one, if recorded.
    pub poses: Vec<Pose>,
    /// The first step at which the robot was within [`REACH_MM`] of a lamp
    /// that is on (the step count if only after the last step), if ever.
    pub reached_lamp: Option<u32>,
    /// Steps that ended in a collision before that step (of all steps, if
    /// the robot never arrived).
    pub collisions_on_the_way: u32,
}

/// The result of an evaluation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Evaluation {
    /// Mean fitness over the trials.
    pub fitness: f64,
    /// Each trial.
    pub trials: Vec<TrialReport>,
}

impl Evaluation {
    /// Each trial's score, in trial order ([`mean_of_trials`] of them is
    /// the fitness).
    pub fn trial_scores(&self) -> Vec<f64> {
        self.trials.iter().map(|t| t.fitness).collect()
    }
}

/// What a module did over the trials of an evaluation, as `module test` and
/// `study` report it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Steps that ended in a collision, per step.
    pub collision_rate: f64,
    /// Collisions before first reaching a lamp, per step before it (a
    /// light-follower that arrives then pushes against the lamp, an
    /// obstacle, which the overall rate mixes in).
    pub collision_rate_before_reach: f64,
    /// Mean of (L + R) / 2 as a fraction of full speed (signed).
    pub mean_speed: f64,
    /// Trials that came within [`REACH_MM`] of a lit lamp.
    pub reach_rate: f64,
    /// Mean steps to get there, over the trials that did.
    pub mean_steps_to_reach: Option<f64>,
    /// The evaluation's fitness.
    pub fitness: f64,
}

impl Metrics {
    /// The metrics of `e`, whose trials ran `steps` steps each.
    pub fn of(e: &Evaluation, steps: u32) -> Self {
        let n = e.trials.len().max(1) as f64;
        let collisions: u32 = e.trials.iter().map(|t| t.collisions).sum();
        let reached: Vec<u32> = e.trials.iter().filter_map(|t| t.reached_lamp).collect();
        let on_the_way: u32 = e.trials.iter().map(|t| t.collisions_on_the_way).sum();
        let way_steps: u32 = e.trials.iter().map(|t| t.reached_lamp.unwrap_or(steps)).sum();
        Self {
            collision_rate: collisions as f64 / (n * steps as f64),
            collision_rate_before_reach: on_the_way as f64 / way_steps.max(1) as f64,
            mean_speed: e.trials.iter().map(|t| t.mean_speed).sum::<f64>() / n,
            reach_rate: reached.len() as f64 / n,
            mean_steps_to_reach: (!reached.is_empty())
                .then(|| reached.iter().sum::<u32>() as f64 / reached.len() as f64),
            fitness: e.fitness,
        }
    }
}

/// Purposes of the random streams of a trial.
#[derive(Clone, Copy, Debug)]
pub enum Stream {
    /// The start pose.
    Pose = 1,
    /// Initial activations and input spikes.
    Brain = 2,
    /// Sensor and motor noise.
    Sim = 3,
}

/// The RNG of stream `purpose` of trial `trial` under `seed` (SplitMix64 mixing).
pub fn stream(seed: u64, trial: u32, purpose: Stream) -> Pcg64Fast {
    let mut z = seed;
    for v in [trial as u64, purpose as u64] {
        z = splitmix(z ^ splitmix(v.wrapping_add(0x632b_e59b_d9b4_e019)));
    }
    Pcg64Fast::seed_from_u64(z)
}

/// SplitMix64's finaliser.
pub fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Evaluates `chromo` under `brain` on `task` with `seed`.
pub fn evaluate(brain: &BrainConfig, chromo: &Chromosome, task: &Task, seed: u64) -> Result<Evaluation, EvalError> {
    evaluate_with(brain, chromo, task, seed, Options::default())
}

/// As [`evaluate`], also recording every trial's poses.
pub fn evaluate_traced(
    brain: &BrainConfig,
    chromo: &Chromosome,
    task: &Task,
    seed: u64,
) -> Result<Evaluation, EvalError> {
    evaluate_with(
        brain,
        chromo,
        task,
        seed,
        Options {
            record: true,
            ..Options::default()
        },
    )
}

/// How [`evaluate_with`] runs; neither option changes the fitness.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Record every trial's poses. Default false.
    pub record: bool,
    /// Simulate only the cells that can reach an output
    /// (`FastNet::for_outputs`). Default true; false is for benchmarks.
    pub prune: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            record: false,
            prune: true,
        }
    }
}

/// Evaluates with explicit [`Options`].
pub fn evaluate_with(
    brain: &BrainConfig,
    chromo: &Chromosome,
    task: &Task,
    seed: u64,
    opts: Options,
) -> Result<Evaluation, EvalError> {
    task.validate()?;
    let mut driver = BrainDriver::new(brain, chromo, task.inputs, opts.prune)?;
    run_trials(&mut driver, task, seed, opts.record)
}

/// As [`evaluate`], but `stop` is asked before each trial and every
/// [`STOP_EVERY_STEPS`] steps within one, and once it says yes the
/// evaluation ends with `None` (its result is no longer wanted: a worker's
/// batch whose generation has closed). Until then every draw and sum is
/// [`evaluate`]'s, so an evaluation that runs to its end gives the same
/// result to the bit.
pub fn evaluate_until(
    brain: &BrainConfig,
    chromo: &Chromosome,
    task: &Task,
    seed: u64,
    stop: &dyn Fn() -> bool,
) -> Result<Option<Evaluation>, EvalError> {
    task.validate()?;
    let mut driver = BrainDriver::new(brain, chromo, task.inputs, Options::default().prune)?;
    run_trials_until(&mut driver, task, seed, false, stop)
}

/// Runs every trial of `task` with `driver` at the wheel.
pub fn run_trials(driver: &mut dyn Driver, task: &Task, seed: u64, record: bool) -> Result<Evaluation, EvalError> {
    Ok(run_trials_until(driver, task, seed, record, &|| false)?.expect("never stopped"))
}

/// How often [`evaluate_until`] asks whether to stop, in steps of a trial
/// (at its first step, then every this many). Asked only once a trial, a
/// stopped straggler copy ran on for up to a whole trial (a quarter of the
/// bench's batch); 64 of 800 steps bound that to under a tenth, and the
/// asking costs nothing measurable beside a step's sensing, brain and
/// motion.
pub const STOP_EVERY_STEPS: u32 = 64;

/// [`run_trials`], asking `stop` before each trial and every
/// [`STOP_EVERY_STEPS`] steps (see [`evaluate_until`]).
fn run_trials_until(
    driver: &mut dyn Driver,
    task: &Task,
    seed: u64,
    record: bool,
    stop: &dyn Fn() -> bool,
) -> Result<Option<Evaluation>, EvalError> {
    task.validate()?;
    let mut out = Evaluation::default();
    for t in 0..task.trials {
        let world = task.world_of(t);
        let lamps: Vec<(f64, f64)> = world.lamps().iter().filter(|l| l.on).map(|l| (l.x, l.y)).collect();
        let pose = task.starts.draw(world, t, &mut stream(seed, t, Stream::Pose))?;
        let mut brain_rng = stream(seed, t, Stream::Brain);
        let mut sim_rng = stream(seed, t, Stream::Sim);
        driver.start_trial(&mut brain_rng);
        let mut robot = Robot::new(pose);
        let mut rep = TrialReport::default();
        let (mut score, mut speed) = (0.0, 0.0);
        let d0 = lamp_distance(&robot.pose, &lamps);
        let mut track = LampTrack {
            start: d0,
            closest: d0,
            reached: None,
            collisions_before: 0,
            collisions: 0,
            coverage: 0.0,
        };
        let explore = task.fitness == Fitness::ReachLightExplore;
        let mut visited = if explore { square_bit(&robot.pose) } else { 0 };
        for step in 0..task.steps {
            // At step 0 too: before each trial, and every interval in it.
            if step % STOP_EVERY_STEPS == 0 && stop() {
                return Ok(None);
            }
            if record {
                rep.poses.push(robot.pose);
            }
            if rep.reached_lamp.is_none() && near_lamp(&robot.pose, &lamps) {
                rep.reached_lamp = Some(step);
            }
            let s = robot.sense(world, &mut sim_rng, task.noise);
            let (l, r) = driver.drive(&s, &mut brain_rng);
            let bumped = robot.act(world, l, r, &mut sim_rng, task.noise);
            speed += (l + r) as f64 / 2.0 / MAX_SPEED as f64;
            if bumped {
                rep.collisions += 1;
            } else {
                score += task.fitness.step_score(l, r, &s);
            }
            if rep.reached_lamp.is_none() {
                track.collisions_before += bumped as u32;
                track.closest = track.closest.min(lamp_distance(&robot.pose, &lamps));
                if explore {
                    visited |= square_bit(&robot.pose);
                }
            }
        }
        if record {
            rep.poses.push(robot.pose);
        }
        if rep.reached_lamp.is_none() && near_lamp(&robot.pose, &lamps) {
            rep.reached_lamp = Some(task.steps);
        }
        track.reached = rep.reached_lamp;
        track.collisions = rep.collisions;
        if explore {
            let open = open_squares(world);
            track.coverage = ((visited & open).count_ones() as f64 / open.count_ones().max(1) as f64).min(1.0);
        }
        rep.collisions_on_the_way = track.collisions_before;
        rep.fitness = task.fitness.trial_score(score / task.steps as f64, task.steps, &track);
        rep.mean_speed = speed / task.steps as f64;
        out.trials.push(rep);
    }
    out.fitness = mean_of_trials(&out.trial_scores());
    Ok(Some(out))
}

/// An evaluation's fitness from its trials' scores: their mean, summed in
/// trial order. The coordinator checks a worker's fitness against the
/// trial scores it sent with this same function, so the two agree to the
/// bit when the worker is honest.
pub fn mean_of_trials(scores: &[f64]) -> f64 {
    scores.iter().sum::<f64>() / scores.len() as f64
}

/// Why `scores` cannot be the trial scores of an evaluation of `per`
/// trials and fitness `fitness`, if they cannot: too many or too few, one
/// not finite, or a [`mean_of_trials`] that is not `fitness` to the bit.
/// The one rule for it: the dispatcher refuses results by it, the engine
/// records and restores by it, and they must agree.
pub fn trials_misfit(fitness: f64, scores: &[f64], per: usize) -> Option<String> {
    if scores.len() != per {
        return Some(format!("{} trial scores, not {per}", scores.len()));
    }
    if let Some(t) = scores.iter().position(|s| !s.is_finite()) {
        return Some(format!("trial {t} has score {}, not a finite number", scores[t]));
    }
    let mean = mean_of_trials(scores);
    (mean.to_bits() != fitness.to_bits())
        .then(|| format!("fitness {fitness} is not the mean of its trial scores ({mean})"))
}

/// [`Fitness::ReachLight`] multiplies a trial's score by the share of
/// collision-free steps on the way raised to this power. With the share
/// itself (power 1), champions reached lamps while colliding in 10-35 % of
/// their steps (EXPERIMENTS.md section 5); at power 4, 5 % collisions cost
/// a fifth of the score.
pub const REACH_COLLISION_POWER: f64 = 4.0;

/// [`Fitness::ReachLightStrict`]'s power of the collision-free share: twice
/// [`REACH_COLLISION_POWER`], chosen before any run with it. The champions
/// of today's default that miss the bar mostly reach the lamp but collide
/// on the way in 9-20 % of their steps (EXPERIMENTS.md section 5).
pub const STRICT_COLLISION_POWER: f64 = 8.0;

/// What a share of collisions on the way costs in [`Fitness::ReachLightBar`]
/// against reaching the lamp: at 5 % collisions (the bar's limit) a trial
/// that arrives loses a tenth of its score. A first guess, not tuned.
pub const BAR_COLLISION_WEIGHT: f64 = 2.0;

/// What a share of collided steps costs in [`Fitness::AvoidObstacleBar`]
/// against speed: at 5 % collisions (the bar's limit) a trial loses half
/// of what driving at the cap earns. Chosen on tuning material
/// (EXPERIMENTS.md section 5, "Avoiding Obstacle: the best of four
/// searches"): over 32 tuning champions, weights 2 and 5 chose runs
/// worse for their room collisions than 10 did.
pub const AVOID_BAR_COLLISION_WEIGHT: f64 = 10.0;

/// The share of full speed above which [`Fitness::AvoidObstacleCautious`]
/// (and [`Fitness::AvoidObstacleBar`]) rewards no more speed.
pub const CAUTIOUS_SPEED: f64 = 0.75;

/// A robot within this distance of a lamp (centre to centre, mm) has reached it.
pub const REACH_MM: f64 = 100.0;

/// Distance from `p` to the nearest lamp, mm (infinite with no lamp on).
fn lamp_distance(p: &Pose, lamps: &[(f64, f64)]) -> f64 {
    lamps
        .iter()
        .map(|&(x, y)| sqrt((p.x - x) * (p.x - x) + (p.y - y) * (p.y - y)))
        .fold(f64::INFINITY, f64::min)
}

fn near_lamp(p: &Pose, lamps: &[(f64, f64)]) -> bool {
    lamps
        .iter()
        .any(|&(x, y)| (p.x - x) * (p.x - x) + (p.y - y) * (p.y - y) <= REACH_MM * REACH_MM)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_tables_give_what_the_formulas_give_for_every_reading() {
        let mut out = Vec::new();
        for v in 0..=u16::MAX {
            let s = SensorReadings {
                ir: [v; 8],
                light: [v; 8],
                ..SensorReadings::default()
            };
            ModuleInputs::LightAndIr.probabilities(&s, &mut out);
            let (light, ir) = (
                spike_threshold((500.0 - v as f64) / 450.0),
                spike_threshold(v as f64 / 1023.0),
            );
            assert!(out[..8].iter().all(|&t| t == light), "light reading {v}");
            assert!(out[8..].iter().all(|&t| t == ir), "IR reading {v}");
        }
    }

    #[test]
    fn by_side_puts_the_left_turn_inputs_first_and_mirrors_them() {
        // Each reading marks its sensor: light i reads 100 + i, IR i reads
        // 10 * (i + 1), so every threshold names the value it came from.
        let s = SensorReadings {
            ir: std::array::from_fn(|i| 10 * (i as u16 + 1)),
            light: std::array::from_fn(|i| 100 + i as u16),
            ..SensorReadings::default()
        };
        let mut plain = Vec::new();
        ModuleInputs::LightAndIr.probabilities(&s, &mut plain);
        for (inputs, order) in [
            (ModuleInputs::LightAndIrBySide, BY_SIDE),
            (ModuleInputs::LightAndIrBySideFrontMiddle, BY_SIDE_FRONT_MIDDLE),
        ] {
            let mut sided = Vec::new();
            inputs.probabilities(&s, &mut sided);
            assert_eq!(sided.len(), 16);
            assert_eq!(inputs.count(), 16);
            let mut seen: Vec<usize> = order.to_vec();
            seen.sort();
            assert_eq!(seen, (0..16).collect::<Vec<_>>(), "{inputs:?}: a permutation");
            for (k, &from) in order.iter().enumerate() {
                assert_eq!(sided[k], plain[from], "{inputs:?}: input cell {k}");
            }
            // A left turn's inputs: light on the left (0, 1, 2, back-left 7),
            // IR on the right (3, 4, 5, back-right 6).
            let mut first: Vec<usize> = order[..8].to_vec();
            first.sort();
            assert_eq!(first, vec![0, 1, 2, 7, 8 + 3, 8 + 4, 8 + 5, 8 + 6], "{inputs:?}");
            // The far end mirrors the near one: sensor i and 5 - i, 6 and 7.
            let mirror = |k: usize| {
                let (base, i) = (k / 8 * 8, k % 8);
                base + if i < 6 { 5 - i } else { 13 - i }
            };
            for k in 0..8 {
                assert_eq!(order[15 - k], mirror(order[k]), "{inputs:?}: cell {k} and {}", 15 - k);
            }
        }
        // In BY_SIDE the front IR sensors start next to opposite outputs
        // (cells 5 and 10); in the other order they are neighbours in the
        // middle (IR 3 at cell 7, IR 2 at 8), and it differs from BY_SIDE
        // in those two and the back IR sensors alone.
        let cell = |order: &[usize; 16], v: usize| order.iter().position(|&k| k == v).unwrap();
        assert_eq!((cell(&BY_SIDE, 8 + 3), cell(&BY_SIDE, 8 + 2)), (5, 10));
        assert_eq!(
            (cell(&BY_SIDE_FRONT_MIDDLE, 8 + 3), cell(&BY_SIDE_FRONT_MIDDLE, 8 + 2)),
            (7, 8)
        );
        let moved: Vec<usize> = (0..16)
            .filter(|&v| cell(&BY_SIDE, v) != cell(&BY_SIDE_FRONT_MIDDLE, v))
            .collect();
        assert_eq!(moved, vec![8 + 2, 8 + 3, 8 + 6, 8 + 7]);
    }

    #[test]
    fn ir_by_side_is_by_sides_ir_half_right_side_first_and_mirrored() {
        let s = SensorReadings {
            ir: std::array::from_fn(|i| 10 * (i as u16 + 1)),
            light: std::array::from_fn(|i| 100 + i as u16),
            ..SensorReadings::default()
        };
        let (mut plain, mut sided) = (Vec::new(), Vec::new());
        ModuleInputs::Ir.probabilities(&s, &mut plain);
        ModuleInputs::IrBySide.probabilities(&s, &mut sided);
        assert_eq!((sided.len(), ModuleInputs::IrBySide.count()), (8, 8));
        for (k, &from) in IR_BY_SIDE.iter().enumerate() {
            assert_eq!(sided[k], plain[from], "input cell {k}");
        }
        // BY_SIDE's IR entries, in its order, light left out.
        let ir_half: Vec<usize> = BY_SIDE.iter().filter(|&&k| k >= 8).map(|&k| k - 8).collect();
        assert_eq!(ir_half, IR_BY_SIDE.to_vec());
        // The right side first (an obstacle there calls for a left turn),
        // and cell 7 - k the mirror image of cell k.
        let mut first = IR_BY_SIDE[..4].to_vec();
        first.sort();
        assert_eq!(first, vec![3, 4, 5, 6]);
        let mirror = |i: usize| if i < 6 { 5 - i } else { 13 - i };
        for k in 0..4 {
            assert_eq!(IR_BY_SIDE[7 - k], mirror(IR_BY_SIDE[k]), "cells {k} and {}", 7 - k);
        }
    }

    #[test]
    fn the_stall_input_sits_between_the_halves_and_spikes_only_after_a_blocked_move() {
        let mut s = SensorReadings {
            ir: std::array::from_fn(|i| 10 * (i as u16 + 1)),
            light: std::array::from_fn(|i| 100 + i as u16),
            ..SensorReadings::default()
        };
        let (mut sided, mut stall) = (Vec::new(), Vec::new());
        ModuleInputs::LightAndIrBySide.probabilities(&s, &mut sided);
        let inputs = ModuleInputs::LightAndIrBySideStall;
        assert_eq!(inputs.count(), 17);
        for (stalled, threshold) in [(false, 0), (true, 1u64 << 32)] {
            s.stalled = stalled;
            inputs.probabilities(&s, &mut stall);
            assert_eq!(stall.len(), 17);
            assert_eq!(stall[..8], sided[..8]);
            assert_eq!(stall[9..], sided[8..]);
            assert_eq!(stall[8], threshold, "stalled {stalled}");
        }
        // In a 12x17 space the stall cell is as far from one wheel's output
        // as from the other's.
        let dims = cambrain_brain::Dims::new(12, 17, 1).unwrap();
        let io = cambrain_brain::IoLayout::border(dims, 17, 2).unwrap();
        let y = |cell: usize| dims.coords(cell).1 as i64;
        assert_eq!(y(io.inputs[8]) - y(io.outputs[0]), y(io.outputs[1]) - y(io.inputs[8]));
    }

    #[test]
    fn fitness_rewards_fast_straight_motion_away_from_obstacles() {
        let open = SensorReadings::default();
        assert_eq!(Fitness::AvoidObstacle.step_score(10, 10, &open), 1.0);
        assert_eq!(Fitness::AvoidObstacle.step_score(-10, -10, &open), 0.0);
        assert_eq!(Fitness::AvoidObstacle.step_score(10, -10, &open), 0.0);
        assert!((Fitness::AvoidObstacle.step_score(10, 0, &open) - 0.5 * (1.0 - sqrt(0.5))).abs() < 1e-15);
        let near = SensorReadings {
            ir: [0, 0, 1023, 0, 0, 0, 0, 0],
            light: [500; 8],
            ..SensorReadings::default()
        };
        assert_eq!(Fitness::AvoidObstacle.step_score(10, 10, &near), 0.0);
        let dark = SensorReadings {
            ir: [0; 8],
            light: [500; 8],
            ..SensorReadings::default()
        };
        assert_eq!(Fitness::FollowLight.step_score(10, 10, &dark), 0.0);
        let bright = SensorReadings {
            ir: [0; 8],
            light: [500, 500, 50, 500, 500, 500, 500, 500],
            ..SensorReadings::default()
        };
        assert_eq!(Fitness::FollowLight.step_score(10, 10, &bright), 1.0);
        // The cautious score stops rewarding speed at 3/4 of full speed.
        let c = Fitness::AvoidObstacleCautious;
        assert_eq!(c.step_score(10, 10, &open), 1.0);
        assert_eq!(c.step_score(8, 8, &open), 1.0);
        assert!((c.step_score(6, 6, &open) - 0.6 / CAUTIOUS_SPEED).abs() < 1e-15);
        assert_eq!(c.step_score(10, 10, &near), 0.0);
    }

    #[test]
    fn streams_differ_by_trial_and_purpose() {
        let a = stream(1, 0, Stream::Pose).random::<u64>();
        assert_eq!(a, stream(1, 0, Stream::Pose).random::<u64>());
        assert_ne!(a, stream(1, 1, Stream::Pose).random::<u64>());
        assert_ne!(a, stream(1, 0, Stream::Sim).random::<u64>());
        assert_ne!(a, stream(2, 0, Stream::Pose).random::<u64>());
    }
}
