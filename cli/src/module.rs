//! `cambrain module ...`

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use cambrain_eval::artifact::Artifact;
use cambrain_eval::{run_trials, Braitenberg, Driver, Fitness, Metrics, ModuleInputs, StartPoses, Task};
use cambrain_khepera::render::{write_png, Scene};
use cambrain_khepera::worldfile;
use clap::{Subcommand, ValueEnum};
use serde_json::json;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerKind {
    /// The evolved module in ARTIFACT.
    Artifact,
    /// The hand-written Braitenberg-style baseline.
    Braitenberg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModuleKind {
    /// Avoiding Obstacle.
    #[value(alias = "avoid_obstacle")]
    AvoidObstacle,
    /// Following Light.
    #[value(alias = "follow_light")]
    FollowLight,
    /// Following Light that searches straight ahead when it sees no lamp
    /// (the plain one circles).
    #[value(alias = "follow_light_straight")]
    FollowLightStraight,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a module alone in a world from random start poses and report its
    /// collision rate, mean speed, and how often and how fast it reaches a lamp.
    #[command(
        after_help = "Examples:\n  cambrain module test out/paper-2001/artifacts/avoid_obstacle-7aa54ff413dc9cd6.json --world maze.world --trials 20\n  cambrain module test --controller braitenberg --module follow-light --world worlds/lamp-centre.world --json"
    )]
    Test {
        /// The module's artifact (a JSON file under a run's artifacts/ folder).
        artifact: Option<PathBuf>,
        /// The KSim .world file to test in.
        #[arg(long)]
        world: PathBuf,
        /// Trials, each from its own random start pose.
        #[arg(long, default_value_t = 20)]
        trials: u32,
        /// Robot steps per trial.
        #[arg(long, default_value_t = 1000)]
        steps: u32,
        /// Seed of start poses and noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// What drives the robot.
        #[arg(long, value_enum, default_value_t = ControllerKind::Artifact)]
        controller: ControllerKind,
        /// Which baseline to run with `--controller braitenberg` (otherwise the
        /// artifact says).
        #[arg(long, value_enum, default_value_t = ModuleKind::AvoidObstacle)]
        module: ModuleKind,
        /// Write a PNG of the world with the first trial's trajectory.
        #[arg(long, value_name = "OUT")]
        png: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: Command) -> Result<()> {
    let Command::Test {
        artifact,
        world,
        trials,
        steps,
        seed,
        controller,
        module,
        png,
        json,
    } = cmd;
    if trials == 0 || steps == 0 {
        bail!("--trials and --steps must be at least 1");
    }
    let w = Arc::new(worldfile::load(&world)?);
    let (mut driver, inputs, fitness, name): (Box<dyn Driver>, ModuleInputs, Fitness, String) = match controller {
        ControllerKind::Artifact => {
            let path = artifact.context("give the ARTIFACT to test, or --controller braitenberg")?;
            let a = Artifact::load(&path)?;
            let d = a.driver().with_context(|| format!("building {}", path.display()))?;
            (
                Box::new(d),
                a.inputs,
                a.fitness,
                format!("{} ({})", a.module, path.display()),
            )
        }
        ControllerKind::Braitenberg => match module {
            ModuleKind::AvoidObstacle => (
                Box::new(Braitenberg::AvoidObstacle),
                ModuleInputs::Ir,
                Fitness::AvoidObstacle,
                "braitenberg avoid_obstacle".into(),
            ),
            ModuleKind::FollowLight => (
                Box::new(Braitenberg::FollowLight),
                ModuleInputs::Light,
                Fitness::FollowLight,
                "braitenberg follow_light".into(),
            ),
            ModuleKind::FollowLightStraight => (
                Box::new(Braitenberg::FollowLightStraight),
                ModuleInputs::Light,
                Fitness::FollowLight,
                "braitenberg follow_light_straight".into(),
            ),
        },
    };
    let task = Task {
        worlds: vec![w.clone()],
        starts: StartPoses::Random {
            region: [60.0, 60.0, 940.0, 940.0],
            away_from_lamp_mm: 0.0,
        },
        inputs,
        fitness,
        steps,
        trials,
        noise: true,
    };
    let e = run_trials(driver.as_mut(), &task, seed, png.is_some())?;
    let Metrics {
        collision_rate,
        collision_rate_before_reach,
        mean_speed,
        reach_rate,
        mean_steps_to_reach,
        ..
    } = Metrics::of(&e, steps);
    if let Some(out) = &png {
        let first = e.trials.first().map(|t| t.poses.clone()).unwrap_or_default();
        write_png(
            &w,
            &Scene {
                robot: first.last().copied(),
                trail: &first,
            },
            1,
            out,
        )?;
    }
    if json {
        println!(
            "{}",
            json!({
                "controller": name,
                "world": world.display().to_string(),
                "trials": trials,
                "steps": steps,
                "collision_rate": collision_rate,
                "collision_rate_before_reach": collision_rate_before_reach,
                "mean_speed": mean_speed,
                "reach_rate": reach_rate,
                "mean_steps_to_reach": mean_steps_to_reach,
                "fitness": e.fitness,
            })
        );
    } else {
        println!("controller          {name}");
        println!(
            "world               {} ({trials} trials of {steps} steps from random start poses)",
            world.display()
        );
        println!("collision rate      {:.2} % of steps", 100.0 * collision_rate);
        if mean_steps_to_reach.is_some() {
            println!(
                "  before a lamp     {:.2} % of the steps before reaching one",
                100.0 * collision_rate_before_reach
            );
        }
        println!("mean speed          {mean_speed:.3} of the maximum");
        println!(
            "reached a lamp      {:.0} % of trials (within {} mm)",
            100.0 * reach_rate,
            cambrain_eval::REACH_MM
        );
        match mean_steps_to_reach {
            Some(s) => println!("mean steps to reach {s:.0}"),
            None => println!("mean steps to reach -"),
        }
        println!("fitness             {:.4}", e.fitness);
    }
    Ok(())
}
