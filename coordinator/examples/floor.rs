//! The transport's own ceiling for `cambrain bench`'s 64-worker figure:
//! the same sessions, keys, messages and credit flow as the service, with
//! no decisions at all.
//!
//! ```sh
//! cargo run --release -p cambrain-coordinator --example floor -- [WORKERS [GENOMES [GENERATIONS [BATCH [DEPTH]]]]]
//! ```
//!
//! Defaults: 64 workers, 4,096 genomes a generation, 30 generations,
//! batches of 16, 2 batches held by each worker (a null worker's
//! `capacity`). One router session listens on a free loopback port; each
//! worker is a session of its own in this process that connects to it,
//! as in the bench. A "coordinator" sends every worker `DEPTH` real
//! `Batch` messages (postcard, 144-byte chromosomes: the bench
//! experiment's 12x12 brain), and each worker answers each one at once
//! with a real `Results` (one trial a genome) on its declared key; every
//! result decoded sends that worker the next batch, and a generation
//! starts when all its results are in. Nothing is bred, checked, leased
//! or recorded, so what this prints is what zenoh and the sessions alone
//! allow on this machine: no coordinator can feed these workers faster.
//!
//! `FLOOR_COORDINATOR=service` puts the service's own coordinator
//! (`service::serve`, the bench's experiment and dispatch settings) in
//! place of the one above, fed by the same workers (each with a liveliness
//! token and a ready message), and times its training generations: what
//! the coordinator costs over the transport. `FLOOR_WORKER=task` answers
//! in a task that awaits each sample and put, as `cambrain worker` does,
//! instead of in zenoh's callback.
//!
//! Prints one JSON line: genomes a second between the end of the first
//! generation and the end of the last (start-up left out, as the bench).

use std::time::{Duration, Instant};

use cambrain_protocol::{decode, encode, keys, Batch, Genome, Message, Results, Round};
use cambrain_worker::session::{Role, SessionConfig};
use zenoh::qos::CongestionControl;
use zenoh::sample::Locality;
use zenoh::Wait;

const RUN: &str = "floor";
const CELLS: usize = 144;

fn arg(k: usize, default: usize) -> usize {
    std::env::args().nth(k).and_then(|a| a.parse().ok()).unwrap_or(default)
}

#[tokio::main(flavor = "multi_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let (workers, genomes, gens, batch, depth) = (arg(1, 64), arg(2, 4096), arg(3, 30), arg(4, 16), arg(5, 2));
    let listen = cambrain_coordinator::cluster::free_endpoint()?;
    let ep = std::slice::from_ref(&listen);
    let router = zenoh::open(SessionConfig::endpoints(Role::Coordinator, ep).build(Role::Coordinator)?).await?;
    let mut sessions = Vec::new();
    for k in 0..workers {
        let s = zenoh::open(SessionConfig::endpoints(Role::Worker, ep).build(Role::Worker)?).await?;
        let id = format!("w{k}");
        let out = s.declare_keyexpr(keys::fitness(RUN, &id)).await?;
        let session = s.clone();
        // A null worker: decode, answer 0.5 a genome, encode, put; in
        // zenoh's callback, or (`FLOOR_WORKER=task`) in a task of its own
        // that awaits each sample and each put, as `cambrain worker` does.
        let answer = move |payload: &[u8]| {
            let Ok(Message::Batch(b)) = decode(payload) else {
                return None;
            };
            Some(encode(&Message::Results(Results {
                run: b.run,
                batch: b.batch,
                round: b.round,
                worker: id.clone(),
                fitness: b.genomes.iter().map(|g| (g.index, 0.5)).collect(),
                trials: vec![0.5; b.genomes.len()],
            })))
        };
        if std::env::var("FLOOR_WORKER").is_ok_and(|w| w == "task") {
            let sub = s.declare_subscriber(keys::batch(RUN, &format!("w{k}"))).await?;
            tokio::spawn(async move {
                while let Ok(sample) = sub.recv_async().await {
                    if let Some(bytes) = answer(&sample.payload().to_bytes()) {
                        let _ = session
                            .put(&out, bytes)
                            .congestion_control(CongestionControl::Drop)
                            .await;
                    }
                }
            });
        } else {
            s.declare_subscriber(keys::batch(RUN, &format!("w{k}")))
                .callback(move |sample| {
                    if let Some(bytes) = answer(&sample.payload().to_bytes()) {
                        let _ = session
                            .put(&out, bytes)
                            .congestion_control(CongestionControl::Drop)
                            .wait();
                    }
                })
                .background()
                .await?;
        }
        sessions.push(s);
    }
    // Let every worker's subscription reach the router.
    tokio::time::sleep(Duration::from_millis(500)).await;
    if std::env::var("FLOOR_COORDINATOR").is_ok_and(|c| c == "service") {
        // The service's own coordinator, fed by these workers: each says
        // it is here (a token) and ready for 2 batches.
        let mut tokens = Vec::new();
        for (k, s) in sessions.iter().enumerate() {
            let id = format!("w{k}");
            tokens.push(s.liveliness().declare_token(keys::worker(&id)).await?);
            let ready = encode(&Message::Ready(cambrain_protocol::Ready {
                worker: id.clone(),
                capacity: depth as u32,
                evaluator: cambrain_eval::EVALUATOR_VERSION.into(),
            }));
            let (s, key) = (s.clone(), keys::ready(RUN, &id));
            tokio::spawn(async move {
                loop {
                    let _ = s.put(&key, ready.clone()).await;
                    tokio::time::sleep(Duration::from_millis(500)).await;
                }
            });
        }
        let out = std::env::temp_dir().join(format!("cambrain-floor-{}", std::process::id()));
        let opts = cambrain_coordinator::service::ServiceOptions {
            run: RUN.into(),
            out: out.clone(),
            dispatch: cambrain_core::dispatch::DispatchParams {
                batch_size: batch,
                lease_ms: 120_000,
                max_copies: 2,
                spot_check: 0.0,
                ..Default::default()
            },
            limits: Default::default(),
            checkpoint_ms: cambrain_core::coordinator::DEFAULT_CHECKPOINT_MS,
        };
        let exp = cambrain_core::experiment::Experiment::bench(genomes, gens as u32, 10, 1);
        let engine = cambrain_core::engine::Engine::new(exp, RUN);
        // The training generations only: these workers answer one trial a
        // genome, so the validation round after them (more trials) would
        // never be answered in full.
        let mut marks = Vec::new();
        let (done_tx, done) = tokio::sync::oneshot::channel();
        let mut done_tx = Some(done_tx);
        let serve = cambrain_coordinator::service::serve(router.clone(), engine, opts, |p| {
            marks.push((Instant::now(), p.evaluations));
            if marks.len() == gens {
                done_tx.take().map(|t| t.send(()));
            }
        });
        tokio::select! {
            r = serve => { r?; }
            _ = done => {}
        }
        let _ = std::fs::remove_dir_all(&out);
        let (a, b) = (marks[0], marks[marks.len() - 1]);
        println!(
            "{{\"coordinator\": \"service\", \"workers\": {workers}, \"genomes_per_s\": {:.0}}}",
            (b.1 - a.1) as f64 / (b.0 - a.0).as_secs_f64()
        );
        return Ok(());
    }
    // Declared only now: a subscriber nobody reads fills its channel and
    // then holds zenoh's receiving threads.
    let results = router.declare_subscriber(format!("cambrain/{RUN}/fitness/*")).await?;
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let chromosomes: Vec<Vec<u8>> = (0..genomes)
        .map(|_| {
            (0..CELLS)
                .map(|_| {
                    rng ^= rng << 13;
                    rng ^= rng >> 7;
                    rng ^= rng << 17;
                    (rng & 0xff) as u8
                })
                .collect()
        })
        .collect();
    let mut next_id = 0u64;
    let mut marks = Vec::new();
    for g in 0..gens as u32 {
        let round = Round {
            stage: 0,
            generation: g,
        };
        let mut ids = (0..genomes)
            .step_by(batch)
            .map(|first| first..(first + batch).min(genomes));
        let send = |range: std::ops::Range<usize>, id: u64, to: usize| {
            let b = Batch {
                run: RUN.into(),
                batch: id,
                round,
                evaluator: cambrain_eval::EVALUATOR_VERSION.into(),
                task: [7; 32],
                genomes: range
                    .map(|i| Genome {
                        index: i as u32,
                        seed: i as u64,
                        segments: chromosomes[i].clone(),
                    })
                    .collect(),
            };
            router
                .put(keys::batch(RUN, &format!("w{to}")), encode(&Message::Batch(b)))
                .congestion_control(CongestionControl::Drop)
                .allowed_destination(Locality::Remote)
        };
        let mut out = 0usize;
        'fill: for _ in 0..depth {
            for w in 0..workers {
                let Some(r) = ids.next() else { break 'fill };
                send(r, next_id, w).await?;
                next_id += 1;
                out += 1;
            }
        }
        while out > 0 {
            // A put dropped on a congested link never comes back (the
            // service's lease would send it again): say so, and stop.
            let s = tokio::time::timeout(Duration::from_secs(10), results.recv_async())
                .await
                .map_err(|_| format!("generation {g}: {out} results still missing after 10 s"))??;
            out -= 1;
            let Ok(Message::Results(r)) = decode(&s.payload().to_bytes()) else {
                continue;
            };
            let w: usize = r.worker[1..].parse()?;
            if let Some(range) = ids.next() {
                send(range, next_id, w).await?;
                next_id += 1;
                out += 1;
            }
        }
        marks.push(Instant::now());
    }
    let secs = (marks[marks.len() - 1] - marks[0]).as_secs_f64();
    let n = genomes * (gens - 1);
    println!(
        "{{\"workers\": {workers}, \"genomes\": {genomes}, \"batch\": {batch}, \"depth\": {depth}, \"genomes_per_s\": {:.0}}}",
        n as f64 / secs
    );
    for s in sessions {
        let _ = s.close().await;
    }
    Ok(())
}
