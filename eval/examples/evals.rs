//! Evaluations in a loop, for a profiler and for side-by-side timing against
//! another build: `cargo run --release -p cambrain-eval --example evals --
//! default 400` (what `cambrain bench` calls the default evaluation: the
//! spec's 24x24 brain on the obstacle arena) or `-- shipped 400` (the
//! shipped experiment's Avoiding Obstacle brain, 12x12 with inverted
//! outputs and no bias cell, 500 steps in KSim's walled arena with clutter),
//! or `-- follow 400` (the shipped Following Light brain, 12x16 with light
//! and IR inputs by side, 1000 steps of `reach_light` in a lamp arena with obstacles,
//! from anywhere at least 250 mm from the lamp).

use std::sync::Arc;

use cambrain_brain::{BrainConfig, Chromosome, OutputMode};
use cambrain_eval::arenas::{default_avoid_task, lamp_obstacles, obstacle_arena};
use cambrain_eval::{evaluate, Fitness, ModuleInputs, StartPoses};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The shipped experiment's brain settings in a space of `dims`.
fn shipped_brain(dims: [u32; 3]) -> BrainConfig {
    let mut c = BrainConfig {
        dims,
        ..BrainConfig::default()
    };
    c.signal.output_threshold = Some(0);
    c.io.bias = false;
    c.io.outputs = OutputMode::Inverted;
    c
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "default".into());
    let n: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(400);
    let mut task = default_avoid_task();
    let (cfg, density) = match mode.as_str() {
        "default" => (BrainConfig::default(), 0.08),
        "shipped" => {
            task.worlds = vec![Arc::new(obstacle_arena())];
            task.steps = 500;
            (shipped_brain([12, 12, 1]), 0.02)
        }
        "follow" => {
            task.worlds = vec![Arc::new(lamp_obstacles())];
            task.inputs = ModuleInputs::LightAndIrBySide;
            task.fitness = Fitness::ReachLight;
            task.starts = StartPoses::Random {
                region: [60.0, 60.0, 940.0, 940.0],
                away_from_lamp_mm: 250.0,
            };
            task.steps = 1000;
            (shipped_brain([12, 16, 1]), 0.02)
        }
        other => panic!("{other:?}: default, shipped or follow"),
    };
    let dims = cfg.space().expect("a valid space");
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let chromos: Vec<Chromosome> = (0..16).map(|_| Chromosome::random(dims, density, &mut rng)).collect();
    let start = std::time::Instant::now();
    let mut sum = 0.0;
    for k in 0..n {
        sum += evaluate(&cfg, &chromos[k % chromos.len()], &task, k as u64)
            .expect("evaluates")
            .fitness;
    }
    let s = start.elapsed().as_secs_f64();
    println!(
        "{mode}: {n} evaluations in {s:.2} s: {:.1}/s (checksum {sum:.9})",
        n as f64 / s
    );
}
