//! `cambrain world ...`

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use cambrain_eval::generate::{self, ArenaKind};
use cambrain_khepera::render::{write_png, write_svg, Scene};
use cambrain_khepera::{worldfile, ObjectKind, Pose, Robot, SensorReadings};
use clap::Subcommand;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Load a KSim .world file, print the 8 IR and 8 light readings at a pose,
    /// and optionally render it.
    #[command(
        after_help = "Examples:\n  cambrain world show worlds/lamp-centre.world\n  cambrain world show worlds/lamp-centre.world --pose 500,500,90 --png lamp.png --json"
    )]
    Show {
        /// The .world file.
        file: PathBuf,
        /// Robot pose X,Y,DEG: mm and degrees in the file's frame (Y grows
        /// downwards, headings counter-clockwise on screen, 90 faces up).
        #[arg(long, default_value = "500,500,90", value_parser = parse_pose, allow_hyphen_values = true)]
        pose: Pose,
        /// Read the sensors without KSim's noise.
        #[arg(long)]
        no_noise: bool,
        /// Seed of the sensor noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write a PNG of the world and the robot.
        #[arg(long, value_name = "OUT")]
        png: Option<PathBuf>,
        /// Write an SVG of the world and the robot.
        #[arg(long, value_name = "OUT")]
        svg: Option<PathBuf>,
        /// PNG pixels per 2 mm bitmap cell.
        #[arg(long, default_value_t = 1)]
        scale: usize,
        /// Print `{"ir":[...],"light":[...]}` instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Generate an arena from a seed and write it as a KSim .world file.
    ///
    /// Example: cambrain world generate --kind maze --seed 3 --out maze-3.world --png maze-3.png
    ///
    /// The same kind and seed always give the same file. Training and
    /// validation draw seeds with the top bit set; use small seeds (below
    /// 2^63) for test arenas, and no run will ever have trained on them.
    #[command(
        after_help = "Examples:\n  cambrain world generate --kind maze --seed 3 --out maze.world --png maze.png\n  cambrain world generate --kind lamp --seed 12 --out lamp12.world"
    )]
    Generate {
        /// What kind of arena: room (cluttered), corridor (with turns),
        /// maze, lamp (a lamp anywhere, corners and walls included, among
        /// obstacles), open_lamp (the same in an empty room), middle_lamp
        /// (a lamp at least 250 mm from every wall, in an empty room),
        /// survival (a lamp near a corner, its recharge area clear).
        #[arg(long, value_parser = parse_kind)]
        kind: ArenaKind,
        /// The seed.
        #[arg(long)]
        seed: u64,
        /// The .world file to write.
        #[arg(long)]
        out: PathBuf,
        /// Also write a PNG picture of it.
        #[arg(long, value_name = "OUT")]
        png: Option<PathBuf>,
    },
}

fn parse_kind(s: &str) -> Result<ArenaKind, String> {
    s.parse()
}

fn parse_pose(s: &str) -> Result<Pose, String> {
    let what = "X,Y,DEG (three numbers: mm, mm, degrees)";
    let v: Vec<f64> = crate::comma_list(s, 3, what)?;
    if v.iter().all(|n| n.is_finite()) {
        Ok(Pose::from_degrees(v[0], v[1], v[2]))
    } else {
        Err(format!("{s:?}: expected {what}"))
    }
}

pub fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::Show {
            file,
            pose,
            no_noise,
            seed,
            png,
            svg,
            scale,
            json,
        } => show(file, pose, no_noise, seed, png, svg, scale, json),
        Command::Generate { kind, seed, out, png } => {
            let world = generate::generate(kind, seed);
            worldfile::save(&world, &out)?;
            if let Some(p) = &png {
                let scene = Scene {
                    robot: None,
                    trail: &[],
                };
                write_png(&world, &scene, 1, p).with_context(|| format!("rendering {}", p.display()))?;
            }
            let lamps = world.lamps().iter().filter(|l| l.on).count();
            println!(
                "{}: {kind} arena, seed {seed}, {} objects, {lamps} lamp(s) on",
                out.display(),
                world.objects.len()
            );
            Ok(())
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn show(
    file: PathBuf,
    pose: Pose,
    no_noise: bool,
    seed: u64,
    png: Option<PathBuf>,
    svg: Option<PathBuf>,
    scale: usize,
    json: bool,
) -> Result<()> {
    if !(1..=8).contains(&scale) {
        bail!("--scale {scale}: must be between 1 and 8");
    }
    let world = worldfile::load(&file)?;
    let robot = Robot::new(pose);
    let s = robot.sense(&world, &mut Pcg64Mcg::seed_from_u64(seed), !no_noise);
    let scene = Scene {
        robot: Some(pose),
        trail: &[],
    };
    if let Some(out) = &png {
        write_png(&world, &scene, scale, out).with_context(|| format!("rendering {}", file.display()))?;
    }
    if let Some(out) = &svg {
        write_svg(&world, &scene, out).with_context(|| format!("rendering {}", file.display()))?;
    }
    if json {
        println!("{}", serde_json::json!({ "ir": s.ir, "light": s.light }));
    } else {
        print_table(&world, &pose, &s, !no_noise);
    }
    Ok(())
}

fn print_table(world: &cambrain_khepera::World, pose: &Pose, s: &SensorReadings, noise: bool) {
    let count = |k: ObjectKind| world.objects.iter().filter(|o| o.kind == k).count();
    println!("world   {}", world.name);
    println!(
        "objects {} bricks, {} corks, {} lamps on, {} lamps off; {} obstacle cells of 2 mm",
        count(ObjectKind::Brick),
        count(ObjectKind::Cork),
        count(ObjectKind::LampOn),
        count(ObjectKind::LampOff),
        world.bitmap.count()
    );
    println!(
        "pose    x {:.1} mm, y {:.1} mm, heading {:.1} deg; noise {}",
        pose.x,
        pose.y,
        pose.alpha.to_degrees(),
        if noise { "on" } else { "off" }
    );
    println!("sensor      0     1     2     3     4     5     6     7");
    let row = |name: &str, v: &[u16; 8]| {
        let cells: String = v.iter().map(|x| format!("{x:>6}")).collect();
        println!("{name:<6}{cells}");
    };
    row("ir", &s.ir);
    row("light", &s.light);
}
