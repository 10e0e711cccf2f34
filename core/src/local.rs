//! Drives an [`Engine`] with evaluator threads in this process: the same
//! engine the zenoh service drives, with the transport left out. Used by
//! tests and research tools; results reach the engine in whatever order the
//! threads finish.

use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use cambrain_eval::evaluate;

use crate::engine::{Advance, Engine, Job};

/// Runs `engine` to the end with `threads` evaluator threads, calling
/// `on_advance` after every generation; returns the last advance.
pub fn run_local(
    engine: &mut Engine,
    threads: usize,
    mut on_advance: impl FnMut(&Engine, &Advance),
) -> Result<Advance, String> {
    let threads = threads.max(1);
    loop {
        let jobs: Arc<Mutex<Vec<Job>>> = Arc::new(Mutex::new(engine.pending()));
        let task = engine.task().clone();
        let brain = *engine.brain();
        let (tx, rx) = mpsc::channel();
        std::thread::scope(|s| {
            for _ in 0..threads {
                let (jobs, tx, task) = (jobs.clone(), tx.clone(), &task);
                s.spawn(move || loop {
                    let job = jobs.lock().expect("job queue").pop();
                    let Some(job) = job else { break };
                    let out = evaluate(&brain, &job.chromosome, task, job.seed);
                    if tx.send((job, out)).is_err() {
                        break;
                    }
                });
            }
        });
        drop(tx);
        for (job, out) in rx {
            let e = out.map_err(|e| e.to_string())?;
            engine.record_trials(
                job.module,
                job.stage,
                job.generation,
                job.index,
                e.fitness,
                &e.trial_scores(),
            );
        }
        let adv = engine.advance();
        on_advance(engine, &adv);
        if let Advance::Finished(..) = adv {
            return Ok(adv);
        }
    }
}
