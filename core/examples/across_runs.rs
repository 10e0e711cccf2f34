//! Would a choice between independent runs pick good modules? For the kept
//! champions of tuning runs (`docs/tuning/VARIANT/seed-N/`) of one module
//! (Following Light's, or the one `ACROSS_RUNS_MODULE` names),
//! this measures each on one common set of validation arenas (the last
//! stage's fixed validation arenas of run seeds 1-3 or those that
//! `ACROSS_RUNS_ARENA_SEEDS` names, from seeds with the
//! training bit set: none of them a test or a tuning lamp arena),
//! `TRIALS` trials in all, and prints a CSV row per champion: the variant,
//! the run seed, and the validation fitness, reach rate, collisions on
//! the way, collisions and mean speed. `docs/tuning/across_runs.py`
//! (Following Light) and `docs/tuning/ao-choice/sizing.py` (Avoiding
//! Obstacle) set them beside the tuning rows.
//!
//! `cargo run --release -p cambrain-core --example across_runs -- TRIALS VARIANT...`
//!
//! Nothing here touches test arenas.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use cambrain_core::experiment::{family_arenas, Arenas, Experiment};
use cambrain_eval::{run_trials, Metrics, Task};

/// The run seeds whose validation arenas, together, are the common set
/// (`ACROSS_RUNS_ARENA_SEEDS=1,2,3` by default).
fn arena_seeds() -> Vec<u64> {
    std::env::var("ACROSS_RUNS_ARENA_SEEDS")
        .unwrap_or_else(|_| "1,2,3".into())
        .split(',')
        .map(|s| {
            s.trim()
                .parse()
                .expect("ACROSS_RUNS_ARENA_SEEDS: run seeds, comma-separated")
        })
        .collect()
}
/// The evaluation seed of every champion's trials: the same start poses
/// and noise for all.
const EVAL_SEED: u64 = 0xac05_5000;

/// The module measured: `ACROSS_RUNS_MODULE`, `follow_light` by default.
fn module_name() -> String {
    std::env::var("ACROSS_RUNS_MODULE").unwrap_or_else(|_| "follow_light".into())
}

fn main() {
    let mut args = std::env::args().skip(1);
    let trials: u32 = args.next().and_then(|s| s.parse().ok()).expect("TRIALS");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let name = module_name();
    let mut jobs: Vec<(String, u64, PathBuf, Task)> = Vec::new();
    for variant in args {
        let exp = Experiment::load(&root.join(format!("experiments/variants/{variant}.toml"))).expect("the variant");
        let (m, module) = exp
            .modules()
            .iter()
            .enumerate()
            .find(|(_, m)| m.name == name)
            .expect("the module in the variant");
        let st = module.stages.len() - 1;
        let stage = &module.stages[st];
        let Arenas::Generated(f) = &stage.arenas else {
            panic!("the last stage has no generated family")
        };
        let mut task = stage.task.clone();
        task.worlds = arena_seeds()
            .iter()
            .flat_map(|&s| family_arenas(s, m, st, f, None))
            .collect::<Vec<Arc<_>>>();
        task.trials = trials;
        let kept = root.join("docs/tuning").join(&variant);
        for entry in std::fs::read_dir(&kept).expect("the variant's kept runs") {
            let dir = entry.expect("an entry").path();
            let Some(seed) = dir
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.strip_prefix("seed-"))
                .and_then(|n| n.parse::<u64>().ok())
            else {
                continue;
            };
            if dir.is_dir() {
                jobs.push((variant.clone(), seed, dir.join("artifacts"), task.clone()));
            }
        }
    }
    jobs.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunks: Vec<Vec<(String, u64, PathBuf, Task)>> = (0..threads)
        .map(|k| jobs.iter().skip(k).step_by(threads).cloned().collect())
        .collect();
    let mut rows: Vec<(String, u64, Metrics)> = std::thread::scope(|s| {
        let hs: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let name = &name;
                s.spawn(move || {
                    chunk
                        .into_iter()
                        .map(|(v, seed, dir, task)| {
                            let a = cambrain_eval::artifact::find_module(&dir, name)
                                .expect("the artifacts folder")
                                .expect("the module's artifact");
                            let mut d = a.driver().expect("a brain");
                            let e = run_trials(&mut d, &task, EVAL_SEED, false).expect("trials");
                            (v, seed, Metrics::of(&e, task.steps))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().expect("a thread")).collect()
    });
    rows.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
    println!(
        "variant,seed,validation_fitness,validation_reach,validation_collisions_on_way,\
         validation_collisions,validation_speed"
    );
    for (v, seed, m) in rows {
        println!(
            "{v},{seed},{:.6},{:.6},{:.6},{:.6},{:.6}",
            m.fitness, m.reach_rate, m.collision_rate_before_reach, m.collision_rate, m.mean_speed
        );
    }
}
