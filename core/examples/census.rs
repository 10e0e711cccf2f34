//! Evolvability census: how many random genomes move the robot at all, and
//! how fast, under a few brain settings (straight corridor, no jitter).
//!
//! `cargo run --release -p cambrain-core --example census -- [N]`

use std::sync::Arc;

use cambrain_brain::{BrainConfig, Chromosome};
use cambrain_eval::{arenas, evaluate, Fitness, ModuleInputs, StartPoses, Task};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

fn main() {
    let n: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let task = Task {
        worlds: vec![Arc::new(arenas::straight_corridor())],
        starts: StartPoses::Fixed {
            poses: vec![[500.0, 860.0, 90.0]],
            jitter_mm: 0.0,
            jitter_deg: 0.0,
        },
        inputs: ModuleInputs::Ir,
        fitness: Fitness::AvoidObstacle,
        steps: 150,
        trials: 1,
        noise: true,
    };
    println!(
        "{:<34} {:>8} {:>8} {:>8} {:>8}",
        "setting", "moving", "fwd>0.3", "best", "mean"
    );
    for (name, dims, t, ot, density) in [
        ("24x24 T=2 (spec)", [24, 24, 1], 2, None, 0.08),
        ("24x24 T=2 out T=0", [24, 24, 1], 2, Some(0), 0.08),
        ("24x24 T=0", [24, 24, 1], 0, None, 0.08),
        ("24x24 T=2 out T=0 dens 0.15", [24, 24, 1], 2, Some(0), 0.15),
        ("24x24 T=2 out T=0 dens 0.03", [24, 24, 1], 2, Some(0), 0.03),
        ("12x12 T=2 out T=0", [12, 12, 1], 2, Some(0), 0.08),
        ("16x16 T=1 out T=0", [16, 16, 1], 1, Some(0), 0.08),
    ] {
        let mut cfg = BrainConfig {
            dims,
            ..BrainConfig::default()
        };
        cfg.signal.threshold = t;
        cfg.signal.output_threshold = ot;
        let space = cfg.space().expect("valid");
        let (mut moving, mut fast, mut best, mut sum) = (0, 0, 0.0f64, 0.0);
        for s in 0..n {
            let c = Chromosome::random(space, density, &mut Pcg64Mcg::seed_from_u64(s));
            let e = evaluate(&cfg, &c, &task, s).expect("evaluates");
            let v = e.trials[0].mean_speed;
            moving += (v.abs() > 0.01) as u32;
            fast += (v > 0.3) as u32;
            best = best.max(e.fitness);
            sum += e.fitness;
        }
        println!(
            "{name:<34} {:>7.0}% {:>7.0}% {best:>8.3} {:>8.4}",
            100.0 * moving as f64 / n as f64,
            100.0 * fast as f64 / n as f64,
            sum / n as f64
        );
    }
}
