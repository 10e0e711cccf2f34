//! Evolvability probe of the incremental schedule: straight corridor ->
//! right turn -> left and right turns -> obstacle arena, run locally on two
//! threads (no zenoh). Prints best and mean per generation, then the
//! champion's collision rate and speed in held-out KSim worlds.
//!
//! `cargo run --release -p cambrain-core --example schedule -- [POP] [GENS_PER_STAGE] [SEED]`
//! Environment: `PROBE_T` (neuron threshold), `PROBE_OT` (output neuron threshold),
//! `PROBE_DIMS` (X,Y,Z), `PROBE_DENSITY` (seed density), `PROBE_TARGET` (stage target fitness).

use std::sync::Arc;

use cambrain_brain::{BrainConfig, Chromosome};
use cambrain_core::ga::{self, GaParams};
use cambrain_eval::arenas;
use cambrain_eval::{evaluate, evaluate_traced, Fitness, ModuleInputs, StartPoses, Task};
use cambrain_khepera::{worldfile, World};

fn task(world: World, starts: StartPoses, steps: u32) -> Task {
    Task {
        worlds: vec![Arc::new(world)],
        starts,
        inputs: ModuleInputs::Ir,
        fitness: Fitness::AvoidObstacle,
        steps,
        trials: 2,
        noise: true,
    }
}

fn fixed(x: f64, y: f64, deg: f64) -> StartPoses {
    StartPoses::Fixed {
        poses: vec![[x, y, deg]],
        jitter_mm: 10.0,
        jitter_deg: 15.0,
    }
}

fn evaluate_all(cfg: &BrainConfig, pop: &[Chromosome], t: &Task, seed: u64, stage: u32, g: u32) -> Vec<f64> {
    let mut fitness = vec![0.0; pop.len()];
    let parts: Vec<(usize, f64)> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2)
            .map(|th| {
                s.spawn(move || {
                    (th..pop.len())
                        .step_by(2)
                        .map(|i| {
                            (
                                i,
                                evaluate(cfg, &pop[i], t, ga::eval_seed(seed, stage, g, i))
                                    .expect("evaluates")
                                    .fitness,
                            )
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().expect("thread")).collect()
    });
    for (i, f) in parts {
        fitness[i] = f;
    }
    fitness
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let pop_n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60);
    let gens: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let target: f64 = std::env::var("PROBE_TARGET")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.6);
    let mut cfg = BrainConfig::default();
    if let Some(t) = std::env::var("PROBE_T").ok().and_then(|s| s.parse().ok()) {
        cfg.signal.threshold = t;
    }
    cfg.signal.output_threshold = std::env::var("PROBE_OT").ok().and_then(|s| s.parse().ok());
    if let Ok(d) = std::env::var("PROBE_DIMS") {
        let v: Vec<u32> = d.split(',').map(|x| x.parse().expect("PROBE_DIMS=X,Y,Z")).collect();
        cfg.dims = [v[0], v[1], v[2]];
    }
    let stages = [
        (
            "straight",
            task(arenas::straight_corridor(), fixed(500.0, 860.0, 90.0), 300),
        ),
        (
            "right",
            task(arenas::right_turn_corridor(), fixed(300.0, 860.0, 90.0), 400),
        ),
        (
            "left-right",
            task(arenas::left_right_corridor(), fixed(200.0, 860.0, 90.0), 600),
        ),
        ("arena", arenas::default_avoid_task()),
    ];
    let params = GaParams {
        population: pop_n,
        ..GaParams::default()
    };
    let mut pop = ga::initial(cfg.space().expect("valid"), &params, seed);
    let mut fitness = vec![0.0; pop_n];
    let start = std::time::Instant::now();
    for (s, (name, t)) in stages.iter().enumerate() {
        let s = s as u32;
        if s > 0 {
            pop = ga::carry_over(&pop, &fitness, &params, seed, s);
        }
        for g in 0..gens {
            fitness = evaluate_all(&cfg, &pop, t, seed, s, g);
            let best = fitness.iter().cloned().fold(f64::MIN, f64::max);
            let mean = fitness.iter().sum::<f64>() / pop_n as f64;
            println!(
                "{name:<10} gen {g:3}  best {best:.4}  mean {mean:.4}  t {:.0}s",
                start.elapsed().as_secs_f64()
            );
            if best >= target || g + 1 == gens {
                break;
            }
            pop = ga::next_generation(&pop, &fitness, &params, seed, s, g);
        }
    }
    let champ = &pop[ga::ranking(&fitness)[0]];
    for world in ["chaos", "maze", "lamps"] {
        // The KSim 2.0 world files (README: where they come from).
        let dir = std::env::var("CAMBRAIN_KSIM_WORLDS").unwrap_or_else(|_| "../shared/ksim/worlds".into());
        let path = format!("{dir}/{world}.world");
        let w = worldfile::load(std::path::Path::new(&path)).expect("world loads");
        let t = Task {
            worlds: vec![Arc::new(w)],
            starts: StartPoses::Random {
                region: [60.0, 60.0, 940.0, 940.0],
                away_from_lamp_mm: 0.0,
            },
            trials: 10,
            ..arenas::default_avoid_task()
        };
        let e = evaluate_traced(&cfg, champ, &t, 999).expect("evaluates");
        let steps = e.trials.len() as f64 * t.steps as f64;
        let coll: u32 = e.trials.iter().map(|t| t.collisions).sum();
        let speed = e.trials.iter().map(|t| t.mean_speed).sum::<f64>() / e.trials.len() as f64;
        println!(
            "champion in {world}: fitness {:.4}, collisions {:.1} % of steps, mean speed {:.2} of max",
            e.fitness,
            100.0 * coll as f64 / steps,
            speed
        );
    }
}
