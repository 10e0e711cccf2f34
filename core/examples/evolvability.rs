//! Evolvability probe: runs the GA locally (threads, no zenoh) on the default
//! Avoiding Obstacle task and prints best and mean fitness per generation,
//! then the champion's collision rate and speed in a KSim world.
//!
//! `cargo run --release -p cambrain-core --example evolvability -- [POP] [GENS] [SEED] [WORLD]`

use std::sync::Arc;

use cambrain_brain::BrainConfig;
use cambrain_core::ga::{self, GaParams};
use cambrain_eval::arenas::default_avoid_task;
use cambrain_eval::{evaluate, evaluate_traced, StartPoses, Task};
use cambrain_khepera::worldfile;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let pop: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60);
    let gens: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut cfg = BrainConfig::default();
    if let Some(t) = std::env::var("PROBE_T").ok().and_then(|s| s.parse().ok()) {
        cfg.signal.threshold = t;
    }
    if let Ok(d) = std::env::var("PROBE_DIMS") {
        let v: Vec<u32> = d.split(',').map(|x| x.parse().expect("dims")).collect();
        cfg.dims = [v[0], v[1], v[2]];
    }
    let task = default_avoid_task();
    let params = GaParams {
        population: pop,
        ..GaParams::default()
    };
    let mut population = ga::initial(cfg.space().expect("valid"), &params, seed);
    let mut fitness = vec![0.0; pop];
    let start = std::time::Instant::now();
    for g in 0..gens {
        let chunks: Vec<(usize, f64)> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..2)
                .map(|t| {
                    let (population, task) = (&population, &task);
                    s.spawn(move || {
                        (t..pop)
                            .step_by(2)
                            .map(|i| {
                                let e = evaluate(&cfg, &population[i], task, ga::eval_seed(seed, 0, g, i))
                                    .expect("evaluates");
                                (i, e.fitness)
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().expect("worker thread"))
                .collect()
        });
        for (i, f) in chunks {
            fitness[i] = f;
        }
        let best = fitness.iter().cloned().fold(f64::MIN, f64::max);
        let mean = fitness.iter().sum::<f64>() / pop as f64;
        println!(
            "gen {g:3}  best {best:.4}  mean {mean:.4}  t {:.0}s",
            start.elapsed().as_secs_f64()
        );
        if g + 1 < gens {
            population = ga::next_generation(&population, &fitness, &params, seed, 0, g);
        }
    }
    let champ = &population[ga::ranking(&fitness)[0]];
    let world = args.get(4).cloned().unwrap_or_else(|| {
        // The KSim 2.0 world files (README: where they come from).
        let dir = std::env::var("CAMBRAIN_KSIM_WORLDS").unwrap_or_else(|_| "../shared/ksim/worlds".into());
        format!("{dir}/chaos.world")
    });
    let w = Arc::new(worldfile::load(std::path::Path::new(&world)).expect("world loads"));
    let test = Task {
        worlds: vec![w],
        starts: StartPoses::Random {
            region: [60.0, 60.0, 940.0, 940.0],
            away_from_lamp_mm: 0.0,
        },
        trials: 10,
        ..task
    };
    let e = evaluate_traced(&cfg, champ, &test, 999).expect("evaluates");
    let steps: u32 = e.trials.len() as u32 * test.steps;
    let coll: u32 = e.trials.iter().map(|t| t.collisions).sum();
    let speed = e.trials.iter().map(|t| t.mean_speed).sum::<f64>() / e.trials.len() as f64;
    println!(
        "champion in {world}: fitness {:.4}, collisions {:.1} % of steps, mean speed {:.2} of max",
        e.fitness,
        100.0 * coll as f64 / steps as f64,
        speed
    );
}
