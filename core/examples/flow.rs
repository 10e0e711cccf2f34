//! The coordinator's side of the bench's 64-worker figure, alone: the
//! sans-IO core fed by `WORKERS` simulated workers that answer every batch
//! at once with fitness 0, without zenoh, sockets or threads. It gives the
//! most genomes a second one coordinator thread can decide on (decode,
//! check, record, assign, encode, breed), the ceiling that `cambrain bench
//! --only null64` approaches when its 64 worker sessions and zenoh cost
//! nothing. With `json`, each checkpoint is also written to JSON in memory,
//! as the service's writer thread does on the other core.
//!
//! `cargo run --release -p cambrain-core --example flow -- [WORKERS] [POP] [GENERATIONS] [BATCH] [json]`
//! (defaults 64, 4096, 30 and 16, as the bench's figure).

use std::collections::VecDeque;
use std::time::Instant;

use cambrain_core::coordinator::{Coordinator, Effect, Event, Limits, Options};
use cambrain_core::dispatch::DispatchParams;
use cambrain_core::engine::Engine;
use cambrain_core::experiment::Experiment;
use cambrain_eval::spec::TaskSpec;
use cambrain_eval::EVALUATOR_VERSION;
use cambrain_protocol::{decode, encode, hex, Message, Ready, Results};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, default: usize| args.get(k).and_then(|s| s.parse().ok()).unwrap_or(default);
    let (workers, pop, gens, batch) = (arg(0, 64), arg(1, 4096), arg(2, 30), arg(3, 16));
    let json = args.iter().any(|a| a == "json");
    let exp = Experiment::bench(pop, gens as u32 + 1, 10, 1);
    let mut core = Coordinator::new(
        Engine::new(exp, "flow"),
        Options {
            run: "flow".into(),
            dispatch: DispatchParams {
                batch_size: batch,
                lease_ms: 120_000,
                max_copies: 2,
                spot_check: 0.0,
                ..DispatchParams::default()
            },
            first_batch: 1 << 32,
            elapsed_before: 0.0,
            checkpoint_ms: 0,
            limits: Limits::default(),
        },
    );
    let ids: Vec<String> = (0..workers).map(|k| format!("w{k}")).collect();
    let mut effects: VecDeque<Effect> = core.start(0).into();
    for id in &ids {
        effects.extend(core.handle(
            Event::Token {
                worker: id.clone(),
                present: true,
            },
            0,
        ));
        let ready = encode(&Message::Ready(Ready {
            worker: id.clone(),
            capacity: 2,
            evaluator: EVALUATOR_VERSION.into(),
        }));
        effects.extend(core.handle(
            Event::Ready {
                sender: id.clone(),
                payload: ready,
            },
            0,
        ));
    }
    // Batches sent and not yet answered, answered in the order sent, as
    // equally fast workers would.
    let mut inbox: VecDeque<(String, Vec<u8>)> = VecDeque::new();
    let (mut generations, mut evaluations, mut answered, mut checkpoint_bytes) = (0usize, 0u64, 0u64, 0usize);
    let mut started = None;
    let mut now = 0u64;
    let mut trials_of = std::collections::HashMap::new();
    loop {
        while let Some(e) = effects.pop_front() {
            match e {
                Effect::SendBatch { worker, bytes } => inbox.push_back((worker, bytes)),
                Effect::WriteCheckpoint(cp) if json => {
                    let n = serde_json::to_vec(&*cp).expect("a checkpoint encodes").len();
                    checkpoint_bytes = checkpoint_bytes.max(n);
                }
                Effect::Progress(p) => {
                    generations += 1;
                    // Evaluations as the bench counts them (each genome
                    // once, copies not), from the first generation's close.
                    evaluations = p.evaluations;
                    if started.is_none() {
                        started = Some((Instant::now(), evaluations));
                    }
                }
                Effect::Finished(_) => {
                    let (t0, g0) = started.expect("a generation closed before the end");
                    let secs = t0.elapsed().as_secs_f64();
                    let n = (evaluations - g0) as f64;
                    println!(
                        "{workers} workers, {pop} genomes a generation, batches of {batch}{}: {:.0} genomes/s, {:.3} us a genome, {:.2} answers a genome ({generations} generations{})",
                        if json { ", checkpoint JSON" } else { "" },
                        n / secs,
                        secs / n * 1e6,
                        answered as f64 / evaluations as f64,
                        if json { format!(", checkpoints of up to {checkpoint_bytes} bytes") } else { String::new() },
                    );
                    return;
                }
                _ => {}
            }
        }
        let Some((worker, bytes)) = inbox.pop_front() else {
            panic!("nothing in flight and the run not finished")
        };
        let Ok(Message::Batch(b)) = decode(&bytes) else {
            panic!("a batch effect holds a batch")
        };
        answered += b.genomes.len() as u64;
        // The round's trials, from the task the batch names (a validation
        // round has more than training), read once a task as a worker would.
        let trials = *trials_of.entry(b.task).or_insert_with(|| {
            let task = core.task(&hex(&b.task)).expect("the batch's task is served");
            TaskSpec::from_bytes(task, &b.task)
                .and_then(|t| t.build())
                .expect("the coordinator's own task")
                .1
                .trials as usize
        });
        let answer = encode(&Message::Results(Results {
            run: b.run,
            batch: b.batch,
            round: b.round,
            worker: worker.clone(),
            fitness: b.genomes.iter().map(|g| (g.index, 0.0)).collect(),
            trials: vec![0.0; b.genomes.len() * trials],
        }));
        now += 1;
        effects.extend(core.handle(
            Event::Results {
                sender: worker,
                payload: answer,
            },
            now,
        ));
    }
}
