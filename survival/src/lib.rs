//! The paper's survival experiment (section 4.2): a Khepera on a battery,
//! four behaviour modules (two evolved CAM-Brains, two programmed) and an
//! action-selection policy that picks one module per robot step.
//!
//! [`run`] steps the robot until its battery is empty or the step cap is
//! reached and returns a [`Trace`] (one [`Row`] per step) and a
//! [`Summary`]. [`write_outputs`] writes `trace.csv`, `summary.json`, the
//! figures (PNG and SVG) and `replay.html`.
//!
//! Choices where the paper is silent (spec 5.15-5.18):
//! - Battery: m = 2500, start 2500, drain 1 per step; a step of Recharging
//!   Battery inside the area adds 200 (capped at m). The run ends when the
//!   battery reaches 0.
//! - The recharge area is a disc of 150 mm around the world's first lit lamp.
//! - A module that is not selected does not run; an evolved brain keeps its
//!   signal state while idle.
//! - When no node is selected (nothing executable, e.g. the IR maximum is
//!   exactly 700), the robot stands still for that step.
//! - `recharges` counts executions of Recharging Battery, as the paper does;
//!   `recharge_visits` counts separate stays in the area with at least one.

use cambrain_action::{Network, Situation, StepRecord};
use cambrain_eval::{stream, Driver, Stream};
use cambrain_khepera::{Pose, Robot, SensorReadings, World};
use rand::Rng;
use serde::{Deserialize, Serialize};

pub mod figures;
pub mod plot;
pub mod replay;
pub mod setup;

/// Node order of the paper's network, the trace and the figures.
pub const BEHAVIOURS: [&str; 4] = [
    "recharging_battery",
    "following_light",
    "avoiding_obstacle",
    "going_straight",
];
/// The paper's Figure 10 action codes are index + 1.
pub const RB: usize = 0;
/// Following Light.
pub const FL: usize = 1;
/// Avoiding Obstacle.
pub const AO: usize = 2;
/// Going Straight.
pub const GS: usize = 3;

/// The five propositions, in the network file's order.
pub const PROPOSITIONS: [&str; 5] = [
    "in_recharge_area",
    "obstacles_close",
    "near_recharge_area",
    "light_low",
    "nothing_around",
];
/// The two goals.
pub const GOALS: [&str; 2] = ["full_battery", "not_zero_battery"];

/// The experiment's settings (spec 5.15-5.17 and paper section 4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurvivalConfig {
    /// m, the battery's capacity.
    pub battery_max: f64,
    /// The battery at step 0.
    pub battery_start: f64,
    /// Units used per robot step.
    pub drain: f64,
    /// Units added per step of Recharging Battery inside the area.
    pub recharge: f64,
    /// Radius of the recharge area around the lamp, mm.
    pub recharge_radius_mm: f64,
    /// "Obstacles are close": max IR above this; "Nothing around": below.
    pub ir_close: u16,
    /// "Near battery recharge area": distance to the lamp below this, mm.
    pub near_mm: f64,
    /// "Light is low": min light sensor above this.
    pub light_low: u16,
    /// Step cap.
    pub max_steps: u32,
    /// Sensor and motor noise.
    pub noise: bool,
    /// "Not zero battery" as (m/2 - n)/(m/2) clamped to [0, 1] instead of 0/1.
    pub continuous_not_zero: bool,
    /// Count a move that KSim's collision rule blocked as "Obstacles are
    /// close" (and not "Nothing around the robot") at the next step. The
    /// paper defines both by the IR maximum alone (`false`): a cork that
    /// touches the robot between two sensors' rays then reads below 700,
    /// only Going Straight is executable far from the lamp, and it drives
    /// into the cork until the battery is empty (EXPERIMENTS.md section 3,
    /// "A blocked move as an obstacle close").
    pub blocked_is_close: bool,
    /// Where the robot starts (x mm, y mm, heading degrees); `None` uses the
    /// world's start: the corner farthest from the lamp, facing the centre.
    pub start: Option<[f64; 3]>,
}

impl Default for SurvivalConfig {
    fn default() -> Self {
        SurvivalConfig {
            battery_max: 2500.0,
            battery_start: 2500.0,
            drain: 1.0,
            recharge: 200.0,
            recharge_radius_mm: 150.0,
            ir_close: 700,
            near_mm: 800.0,
            light_low: 400,
            max_steps: 20_000,
            noise: true,
            continuous_not_zero: false,
            blocked_is_close: false,
            start: None,
        }
    }
}

/// How a behaviour is chosen each step.
pub enum Policy {
    /// Maes's activation network (the paper).
    Maes(Box<Network>),
    /// Uniformly at random among the executable behaviours.
    Random,
    /// The first executable of Recharging Battery, Avoiding Obstacle,
    /// Following Light, Going Straight.
    Priority,
}

impl Policy {
    /// The name used in reports.
    pub fn name(&self) -> &'static str {
        match self {
            Policy::Maes(_) => "maes",
            Policy::Random => "random",
            Policy::Priority => "priority",
        }
    }
}

/// The two evolved (or baseline) modules.
pub struct Modules {
    /// Avoiding Obstacle.
    pub avoid: Box<dyn Driver>,
    /// Following Light.
    pub follow: Box<dyn Driver>,
}

/// One robot step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Step number from 0.
    pub step: u32,
    /// Pose before the step.
    pub x: f64,
    /// Pose before the step (y down).
    pub y: f64,
    /// Heading, degrees.
    pub heading_deg: f64,
    /// Battery before the step.
    pub battery: f64,
    /// The five propositions.
    pub props: [bool; 5],
    /// The two goals.
    pub goals: [f64; 2],
    /// Each node's activation (0 for the baselines).
    pub activation: [f64; 4],
    /// What each link of the network carried (empty for the baselines).
    pub link_flow: Vec<f64>,
    /// The threshold at selection.
    pub theta: f64,
    /// The behaviour run, if any.
    pub selected: Option<usize>,
    /// Wheel speeds commanded.
    pub motors: (i32, i32),
    /// The robot hit something.
    pub collided: bool,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The policy.
    pub policy: String,
    /// The seed.
    pub seed: u64,
    /// Steps until the battery was empty (or the cap).
    pub steps_survived: u32,
    /// The run reached the step cap with charge left.
    pub capped: bool,
    /// Executions of Recharging Battery (the paper's count).
    pub recharges: u32,
    /// Separate stays in the area with at least one recharge.
    pub recharge_visits: u32,
    /// Steps per behaviour, by name.
    pub selections: std::collections::BTreeMap<String, u32>,
    /// Steps with no behaviour selected.
    pub idle_steps: u32,
    /// Steps with a collision.
    pub collisions: u32,
    /// Battery at the end.
    pub final_battery: f64,
    /// The paper's numbers, for comparison.
    pub paper: PaperNumbers,
}

/// The paper's result (section 4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperNumbers {
    /// "moves 4690 times".
    pub steps_survived: u32,
    /// "Recharging Battery is executed 13 times".
    pub recharges: u32,
}

/// A run: its rows, the network's link list, the world and the lamp.
pub struct Trace {
    /// One row per step.
    pub rows: Vec<Row>,
    /// `(kind, from, to)` per link, in the order of [`Row::link_flow`].
    pub links: Vec<(String, usize, usize)>,
    /// The recharge area's centre and radius, mm.
    pub area: (f64, f64, f64),
    /// The summary.
    pub summary: Summary,
}

/// What stops a run from starting.
#[derive(Debug, thiserror::Error)]
pub enum SurvivalError {
    /// The world has no lamp that is on.
    #[error("world '{0}': no lit lamp, so no recharge area (add a lamp object, code 3)")]
    NoLamp(String),
    /// The network is not the paper's shape.
    #[error("network: {0}")]
    Network(String),
    /// The start pose is inside an obstacle.
    #[error("start pose ({0:.0}, {1:.0}) mm is inside or touching an obstacle")]
    BadStart(f64, f64),
}

/// The default start: the arena corner region farthest from the lamp,
/// 120 mm in from both walls, facing the arena's centre.
pub fn default_start(lamp: (f64, f64)) -> Pose {
    let corners = [(120.0, 120.0), (880.0, 120.0), (120.0, 880.0), (880.0, 880.0)];
    let (x, y) = corners
        .iter()
        .copied()
        .max_by(|a, b| {
            let d = |p: (f64, f64)| (p.0 - lamp.0).powi(2) + (p.1 - lamp.1).powi(2);
            d(*a).total_cmp(&d(*b))
        })
        .unwrap_or((120.0, 120.0));
    // Heading: counter-clockwise from +x with y down, so "up" is 90 degrees.
    let deg = libm::atan2(-(500.0 - y), 500.0 - x).to_degrees();
    Pose::from_degrees(x, y, deg)
}

fn check_network(net: &Network) -> Result<(), SurvivalError> {
    let names = net.node_names();
    if names != BEHAVIOURS {
        return Err(SurvivalError::Network(format!(
            "nodes must be {BEHAVIOURS:?} in that order, found {names:?}"
        )));
    }
    if net.proposition_names() != PROPOSITIONS {
        return Err(SurvivalError::Network(format!(
            "propositions must be {PROPOSITIONS:?} in that order, found {:?}",
            net.proposition_names()
        )));
    }
    if net.goal_names() != GOALS {
        return Err(SurvivalError::Network(format!(
            "goals must be {GOALS:?} in that order, found {:?}",
            net.goal_names()
        )));
    }
    if !net.protected_goal_names().is_empty() {
        return Err(SurvivalError::Network(
            "the survival experiment supplies no protected goals".into(),
        ));
    }
    Ok(())
}

/// The states of section 4.2 from the readings, the pose and the battery.
pub fn situation(
    cfg: &SurvivalConfig,
    s: &SensorReadings,
    pose: &Pose,
    lamp: (f64, f64),
    battery: f64,
) -> ([bool; 5], [f64; 2]) {
    let d = ((pose.x - lamp.0).powi(2) + (pose.y - lamp.1).powi(2)).sqrt();
    let max_ir = s.max_ir();
    let blocked = cfg.blocked_is_close && s.stalled;
    let props = [
        d <= cfg.recharge_radius_mm,
        max_ir > cfg.ir_close || blocked,
        d < cfg.near_mm,
        s.min_light() > cfg.light_low,
        max_ir < cfg.ir_close && !blocked,
    ];
    let m = cfg.battery_max;
    let full = ((m - battery) / m).clamp(0.0, 1.0);
    let not_zero = if cfg.continuous_not_zero {
        ((m / 2.0 - battery) / (m / 2.0)).clamp(0.0, 1.0)
    } else if battery < m / 2.0 {
        1.0
    } else {
        0.0
    };
    (props, [full, not_zero])
}

/// Runs the experiment from `seed`.
///
/// Random streams (spec 5.11): simulator noise from `(seed, 0, Sim)`; each
/// evolved module's brain from `(seed, 1 + module, Brain)`; the random
/// baseline's choices from `(seed, 0, Pose)`.
pub fn run(
    world: &World,
    modules: &mut Modules,
    mut policy: Policy,
    cfg: &SurvivalConfig,
    seed: u64,
) -> Result<Trace, SurvivalError> {
    let lamp = world
        .lamps()
        .iter()
        .find(|l| l.on)
        .map(|l| (l.x, l.y))
        .ok_or_else(|| SurvivalError::NoLamp(world.name.clone()))?;
    let links = match &policy {
        Policy::Maes(net) => {
            check_network(net)?;
            net.links().iter().map(|l| (l.kind.to_string(), l.from, l.to)).collect()
        }
        _ => Vec::new(),
    };
    let start = match cfg.start {
        Some([x, y, deg]) => Pose::from_degrees(x, y, deg),
        None => default_start(lamp),
    };
    let mut robot = Robot::new(start);
    // 16 cells (32 mm) of clearance: the robot's radius is 27.5 mm.
    if world.clearance((start.x / 2.0) as i32, (start.y / 2.0) as i32) < 16 {
        return Err(SurvivalError::BadStart(start.x, start.y));
    }
    let mut sim_rng = stream(seed, 0, Stream::Sim);
    let mut brain_rng = [stream(seed, 1, Stream::Brain), stream(seed, 2, Stream::Brain)];
    let mut choice_rng = stream(seed, 0, Stream::Pose);
    modules.avoid.start_trial(&mut brain_rng[0]);
    modules.follow.start_trial(&mut brain_rng[1]);
    if let Policy::Maes(net) = &mut policy {
        net.reset();
    }
    let mut battery = cfg.battery_start.min(cfg.battery_max);
    let mut rows = Vec::new();
    let mut step = 0;
    while battery > 0.0 && step < cfg.max_steps {
        let s = robot.sense(world, &mut sim_rng, cfg.noise);
        let (props, goals) = situation(cfg, &s, &robot.pose, lamp, battery);
        let executable = [props[0], props[3] && props[2], props[1], props[4]];
        let (rec, selected): (Option<StepRecord>, Option<usize>) = match &mut policy {
            Policy::Maes(net) => {
                let sit = Situation {
                    propositions: props.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect(),
                    goals: goals.to_vec(),
                    protected: vec![],
                };
                let r = net.step(&sit);
                let sel = r.selected;
                (Some(r), sel)
            }
            Policy::Random => {
                let ex: Vec<usize> = (0..4).filter(|&i| executable[i]).collect();
                let sel = (!ex.is_empty()).then(|| ex[choice_rng.random_range(0..ex.len())]);
                (None, sel)
            }
            Policy::Priority => (None, [RB, AO, FL, GS].into_iter().find(|&i| executable[i])),
        };
        let motors = match selected {
            Some(AO) => modules.avoid.drive(&s, &mut brain_rng[0]),
            Some(FL) => modules.follow.drive(&s, &mut brain_rng[1]),
            Some(GS) => (5, 5),
            _ => (0, 0),
        };
        let row = Row {
            step,
            x: robot.pose.x,
            y: robot.pose.y,
            heading_deg: robot.pose.alpha.to_degrees(),
            battery,
            props,
            goals,
            activation: rec.as_ref().map_or([0.0; 4], |r| {
                [r.activation[0], r.activation[1], r.activation[2], r.activation[3]]
            }),
            link_flow: rec.as_ref().map_or(Vec::new(), |r| r.link_flow.clone()),
            theta: rec.as_ref().map_or(0.0, |r| r.theta),
            selected,
            motors,
            collided: robot.act(world, motors.0, motors.1, &mut sim_rng, cfg.noise),
        };
        battery -= cfg.drain;
        if selected == Some(RB) && props[0] {
            battery = (battery + cfg.recharge).min(cfg.battery_max);
        }
        rows.push(row);
        step += 1;
    }
    let summary = summarise(
        &rows,
        policy.name(),
        seed,
        battery,
        step >= cfg.max_steps && battery > 0.0,
    );
    Ok(Trace {
        rows,
        links,
        area: (lamp.0, lamp.1, cfg.recharge_radius_mm),
        summary,
    })
}

fn summarise(rows: &[Row], policy: &str, seed: u64, battery: f64, capped: bool) -> Summary {
    let mut selections: std::collections::BTreeMap<String, u32> =
        BEHAVIOURS.iter().map(|b| (b.to_string(), 0)).collect();
    let mut visits = 0;
    let mut counted_this_stay = false;
    for r in rows {
        if let Some(i) = r.selected {
            *selections.entry(BEHAVIOURS[i].to_string()).or_default() += 1;
        }
        if !r.props[0] {
            counted_this_stay = false;
        } else if r.selected == Some(RB) && !counted_this_stay {
            visits += 1;
            counted_this_stay = true;
        }
    }
    Summary {
        policy: policy.to_string(),
        seed,
        steps_survived: rows.len() as u32,
        capped,
        recharges: selections[BEHAVIOURS[RB]],
        recharge_visits: visits,
        idle_steps: rows.iter().filter(|r| r.selected.is_none()).count() as u32,
        collisions: rows.iter().filter(|r| r.collided).count() as u32,
        selections,
        final_battery: battery,
        paper: PaperNumbers {
            steps_survived: 4690,
            recharges: 13,
        },
    }
}

/// The trace as CSV: step, pose, battery, the five states, the two goals,
/// each node's activation, the threshold, the selected node and the motors.
pub fn trace_csv(trace: &Trace) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("step,x_mm,y_mm,heading_deg,battery");
    for p in PROPOSITIONS {
        s.push(',');
        s.push_str(p);
    }
    for g in GOALS {
        s.push(',');
        s.push_str(g);
    }
    for b in BEHAVIOURS {
        let _ = write!(s, ",activation_{b}");
    }
    s.push_str(",theta,selected,action_code,left,right,collided\n");
    for r in &trace.rows {
        let _ = write!(s, "{},{:.3},{:.3},{:.3},{}", r.step, r.x, r.y, r.heading_deg, r.battery);
        for p in r.props {
            let _ = write!(s, ",{}", p as u8);
        }
        for g in r.goals {
            let _ = write!(s, ",{g:.6}");
        }
        for a in r.activation {
            let _ = write!(s, ",{a:.6}");
        }
        let (name, code) = r.selected.map_or(("none", 0), |i| (BEHAVIOURS[i], i + 1));
        let _ = writeln!(
            s,
            ",{:.6},{name},{code},{},{},{}",
            r.theta, r.motors.0, r.motors.1, r.collided as u8
        );
    }
    s
}

/// Every file [`write_outputs`] writes, as the issue lists them (what users
/// and the tests can expect in an output folder).
pub const OUTPUT_FILES: [&str; 11] = [
    "trace.csv",
    "summary.json",
    "trajectory.png",
    "trajectory.svg",
    "actions.png",
    "actions.svg",
    "activation.png",
    "activation.svg",
    "zoom.png",
    "zoom.svg",
    "replay.html",
];

/// Writes `trace.csv`, `summary.json`, the figures and `replay.html` into
/// `out`.
pub fn write_outputs(trace: &Trace, world: &World, out: &std::path::Path) -> std::io::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(out)?;
    let mut written = Vec::new();
    let p = out.join("trace.csv");
    std::fs::write(&p, trace_csv(trace))?;
    written.push(p);
    let p = out.join("summary.json");
    let json = serde_json::to_string_pretty(&trace.summary).map_err(std::io::Error::other)? + "\n";
    std::fs::write(&p, json)?;
    written.push(p);
    written.extend(figures::write_all(trace, world, out)?);
    let p = out.join("replay.html");
    std::fs::write(&p, replay::html(trace, world))?;
    written.push(p);
    Ok(written)
}

#[cfg(test)]
mod tests;
