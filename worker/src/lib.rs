//! The cambrain worker: receives genome batches over zenoh, evaluates them
//! with `cambrain-eval`, publishes fitness back.
//!
//! # Layout
//! - [`run`]: the worker loop. It holds a liveliness token
//!   (`cambrain/workers/<id>`), subscribes to its batch key, and says it is
//!   ready (capacity, evaluator version) every half second, so a coordinator
//!   that starts or restarts later still finds it. Each batch's task is
//!   fetched once by content hash from the coordinator and cached.
//!
//! # The one design decision
//! The worker is stateless: a batch carries the genomes and their seeds, and
//! names its task by hash, so any worker can evaluate any batch, and one that
//! dies loses nothing the coordinator cannot send again. Evaluation runs on
//! threads of its own, never on zenoh's: each takes the next batch from a
//! queue as soon as it finishes one.

pub mod affinity;
pub mod session;

use std::collections::HashMap;
use std::future::Future;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use cambrain_brain::{BrainConfig, Chromosome};
use cambrain_eval::spec::TaskSpec;
use cambrain_eval::{evaluate_until, Task, EVALUATOR_VERSION};
use cambrain_protocol::{decode, encode, hex, keys, Batch, Hash, Message, Ready, Results};
use thiserror::Error;
use tokio::sync::Semaphore;
use tracing::{debug, error, info, warn};
use zenoh::key_expr::KeyExpr;
use zenoh::qos::CongestionControl;
use zenoh::Session;

/// How often a worker says it is ready.
pub const READY_EVERY: Duration = Duration::from_millis(500);

/// What can stop a worker.
#[derive(Debug, Error)]
pub enum WorkerError {
    /// A zenoh call failed.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A bad option.
    #[error("{0}")]
    Config(String),
}

fn z(e: impl std::fmt::Display) -> WorkerError {
    WorkerError::Zenoh(e.to_string())
}

/// Worker settings.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// The worker's id (a key segment).
    pub id: String,
    /// The run to serve.
    pub run: String,
    /// Evaluation threads, and batches held at once.
    pub threads: usize,
    /// Fault injection for testing the coordinator's spot checks: report
    /// every fitness plus this amount. Never set it in a real run.
    pub lie_by: Option<f64>,
    /// Skip evaluation and report 0 for every genome: the dispatch
    /// benchmarks measure the path without the work.
    pub null_eval: bool,
    /// Testing only: hold each batch's evaluation slot this long more
    /// before answering, so that a test run lasts a known time whatever
    /// the machine's speed (results are unchanged). Zero in a real run.
    pub pace: Duration,
    /// What one batch may cost this worker.
    pub limits: Limits,
    /// CPUs to pin the evaluation threads to, thread k on `cpus[k % len]`
    /// ([`affinity`]); empty: the scheduler places them.
    pub cpus: Vec<usize>,
    /// Built tasks, by content hash. Worker sessions in one process (as
    /// `cambrain run` has them) share one, so a task is built once per
    /// process, not once per worker; a worker process has its own.
    pub tasks: TaskCache,
}

/// What a worker accepts: anything over these is refused with a log line
/// and counted, never evaluated (a batch can come from anyone who reaches
/// the batch key).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// CA cell updates one genome may take: cells x K x steps x trials.
    /// Default 3e9, a fifth over the shipped experiment's largest
    /// (Following Light's last validation round: 204 x 32 x 1000 x 384 =
    /// 2.5e9, about a second of one core a genome).
    pub max_work: u64,
    /// Genomes in one batch. Default 4096.
    pub max_genomes: usize,
    /// Bytes of one task (its JSON, worlds included). Default 32 MiB.
    pub max_task_bytes: usize,
    /// Batches held at once, waiting or running, per evaluation thread;
    /// more are dropped (the coordinator sends them again). Default 8.
    pub queue_per_thread: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_work: 3_000_000_000,
            max_genomes: 4096,
            max_task_bytes: 32 << 20,
            queue_per_thread: 8,
        }
    }
}

/// The work of one genome of `task` on `brain`, in CA cell updates.
pub fn work_of(brain: &BrainConfig, task: &Task) -> u64 {
    let cells = brain.space().map_or(u64::MAX, |d| d.cells() as u64);
    cells
        .saturating_mul(brain.io.ca_steps_per_robot_step as u64)
        .saturating_mul(task.steps as u64)
        .saturating_mul(task.trials as u64)
}

/// Why `batch` on `task` is over `limits`, if it is.
pub fn over_limits(limits: &Limits, brain: &BrainConfig, task: &Task, genomes: usize) -> Option<String> {
    let work = work_of(brain, task);
    if work > limits.max_work {
        return Some(format!(
            "a genome would take {work} CA cell updates, over this worker's budget of {} (--max-work)",
            limits.max_work
        ));
    }
    if genomes > limits.max_genomes {
        return Some(format!("{genomes} genomes in one batch, over {}", limits.max_genomes));
    }
    None
}

/// What a worker did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct WorkerStats {
    /// Batches evaluated and answered.
    pub batches: u64,
    /// Messages refused (malformed, wrong version, wrong run or evaluator).
    pub rejected: u64,
}

/// Built tasks by content hash (at most `MAX_CACHED_TASKS`), shareable by
/// worker sessions of one process.
pub type TaskCache = Arc<Mutex<HashMap<Hash, Arc<(BrainConfig, Task)>>>>;
type Cache = TaskCache;

/// Tasks a worker keeps built at once.
const MAX_CACHED_TASKS: usize = 8;

/// Serves `opts.run` on `session` until `shutdown` resolves.
pub async fn run(
    session: Session,
    opts: WorkerOptions,
    shutdown: impl Future<Output = ()>,
) -> Result<WorkerStats, WorkerError> {
    keys::check_id("worker id", &opts.id).map_err(WorkerError::Config)?;
    keys::check_id("run id", &opts.run).map_err(WorkerError::Config)?;
    let threads = opts.threads.max(1);
    let _token = session
        .liveliness()
        .declare_token(keys::worker(&opts.id))
        .await
        .map_err(z)?;
    let batches = session
        .declare_subscriber(keys::batch(&opts.run, &opts.id))
        .await
        .map_err(z)?;
    // Declared once: zenoh then routes every result by a numeric id and a
    // route it has cached, where a plain key is parsed and matched against
    // every subscription on each put.
    let fitness_key = session
        .declare_keyexpr(keys::fitness(&opts.run, &opts.id))
        .await
        .map_err(z)?;
    let ready = encode(&Message::Ready(Ready {
        worker: opts.id.clone(),
        // One batch queued behind each running one: the next is already here
        // when a thread finishes, so no thread waits for a round trip.
        capacity: 2 * threads as u32,
        evaluator: EVALUATOR_VERSION.into(),
    }));
    let ready_key = keys::ready(&opts.run, &opts.id);
    let cache: Cache = opts.tasks.clone();
    // The null evaluator answers on zenoh's side, `threads` at a time; real
    // evaluations go to threads of their own.
    let pool = Arc::new(Semaphore::new(threads));
    let evaluators = Evaluators::start(threads, &opts.id, &opts.cpus);
    let stats = Arc::new(Mutex::new(WorkerStats::default()));
    let mut tick = tokio::time::interval(READY_EVERY);
    // The round of the batch that arrived last among those whose task came
    // from the coordinator, with its arrival number (see below).
    let newest = Arc::new(Mutex::new((0u64, 0u64)));
    let mut arrivals = 0u64;
    // Batches being evaluated; on shutdown they are dropped unanswered (the
    // coordinator sends unanswered batches again), so nothing is published
    // on a session that is closing.
    let mut running = tokio::task::JoinSet::new();
    tokio::pin!(shutdown);
    info!(worker = %opts.id, run = %opts.run, threads, "worker ready");
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(_) = running.join_next(), if !running.is_empty() => {}
            _ = tick.tick() => {
                // Drop (as for results): said again in half a second anyway.
                if let Err(e) = session.put(&ready_key, ready.clone()).congestion_control(CongestionControl::Drop).await {
                    warn!(error = %e, "could not say ready; will try again");
                }
            }
            sample = batches.recv_async() => {
                let Ok(sample) = sample else { break };
                let bytes = sample.payload().to_bytes();
                let batch = match decode(&bytes) {
                    Ok(Message::Batch(b)) => b,
                    Ok(other) => {
                        warn!(kind = ?std::mem::discriminant(&other), "not a batch on the batch key; dropped");
                        stats.lock().expect("stats").rejected += 1;
                        continue;
                    }
                    Err(e) => {
                        warn!(error = %e, "malformed batch; dropped");
                        stats.lock().expect("stats").rejected += 1;
                        continue;
                    }
                };
                if batch.run != opts.run || batch.evaluator != EVALUATOR_VERSION {
                    error!(run = %batch.run, evaluator = %batch.evaluator, ours = EVALUATOR_VERSION,
                        "refusing a batch of another run or evaluator version: run the same cambrain version everywhere");
                    stats.lock().expect("stats").rejected += 1;
                    continue;
                }
                if running.len() >= threads * opts.limits.queue_per_thread.max(1) {
                    warn!(batch = batch.batch, held = running.len(), "too many batches held; dropping one (the coordinator sends it again)");
                    stats.lock().expect("stats").rejected += 1;
                    continue;
                }
                if batch.genomes.len() > opts.limits.max_genomes {
                    error!(batch = batch.batch, genomes = batch.genomes.len(), max = opts.limits.max_genomes,
                        "refusing a batch with too many genomes");
                    stats.lock().expect("stats").rejected += 1;
                    continue;
                }
                // A queued batch of an earlier round than the batch that
                // arrived after it is finished business (the coordinator has
                // moved on), so it is dropped instead of evaluated. The
                // round that counts is the last to *arrive*, not the
                // highest seen: a coordinator resumed from its checkpoint
                // goes back a generation or two (the next generation's
                // batches go out before the checkpoint that starts it is
                // written), and its batches must not be taken for stale ones
                // because the killed process had sent later rounds. And a
                // batch counts only once its task came from the coordinator,
                // so a forged batch can flush the queue of the moment at
                // most (its batches are sent again), never every batch after.
                arrivals += 1;
                let (arrival, key) = (arrivals, batch.round.order());
                let (session, cache, stats, id, fitness_key) =
                    (session.clone(), cache.clone(), stats.clone(), opts.id.clone(), fitness_key.clone());
                let (lie_by, null_eval, pace, pool, newest) = (opts.lie_by, opts.null_eval, opts.pace, pool.clone(), newest.clone());
                let evaluators = evaluators.clone();
                let limits = opts.limits;
                running.spawn(async move {
                    let mut batch = batch;
                    // The task first, without holding a thread: a batch whose
                    // task no coordinator answers holds no evaluation slot.
                    let task = match fetch_task(&session, &cache, &batch.run, batch.task, limits.max_task_bytes).await {
                        Ok(t) => t,
                        Err(e) => {
                            warn!(batch = batch.batch, error = %e, "batch not answered: no task");
                            return;
                        }
                    };
                    if let Some(why) = over_limits(&limits, &task.0, &task.1, batch.genomes.len()) {
                        error!(batch = batch.batch, "refusing a batch: {why}");
                        stats.lock().expect("stats").rejected += 1;
                        return;
                    }
                    {
                        let mut n = newest.lock().expect("newest");
                        if arrival > n.0 {
                            *n = (arrival, key);
                        }
                    }
                    let scores = if null_eval {
                        let _permit = pool.acquire_owned().await.expect("the pool is never closed");
                        if newest.lock().expect("newest").1 > key {
                            debug!(batch = batch.batch, "skipping a batch of a finished generation");
                            return;
                        }
                        if !pace.is_zero() {
                            tokio::time::sleep(pace).await;
                        }
                        let n = task.1.trials as usize;
                        Ok((batch.genomes.iter().map(|g| (g.index, 0.0)).collect(), vec![0.0; n * batch.genomes.len()]))
                    } else {
                        // The answer needs only the batch's ids: the genomes move.
                        let genomes = std::mem::take(&mut batch.genomes);
                        let job = Job { batch: batch.batch, genomes, task, lie_by, pace, newest, key };
                        match evaluators.run(job).await {
                            Some(scores) => scores,
                            None => {
                                debug!(batch = batch.batch, "skipping a batch of a finished generation");
                                return;
                            }
                        }
                    };
                    let answered = match scores {
                        Ok(scores) => answer(&session, &fitness_key, &id, batch, scores).await,
                        Err(e) => Err(e),
                    };
                    match answered {
                        Ok(()) => stats.lock().expect("stats").batches += 1,
                        Err(e) => warn!(error = %e, "batch not answered; the coordinator will send it again"),
                    }
                });
            }
        }
    }
    running.abort_all();
    let out = stats.lock().expect("stats").clone();
    Ok(out)
}

/// How long a task query that nobody answers is asked again.
const TASK_DISCOVERY: Duration = Duration::from_secs(3);

async fn fetch_task(
    session: &Session,
    cache: &Cache,
    run: &str,
    hash: Hash,
    max_bytes: usize,
) -> Result<Arc<(BrainConfig, Task)>, String> {
    if let Some(t) = cache.lock().expect("cache").get(&hash) {
        return Ok(t.clone());
    }
    // A query that nobody answers is asked again for a few seconds: the
    // batch came from the coordinator, but this session may not yet have
    // heard of its task queryable (seen through zenohd with the first
    // batches of a run). An answer, even an error, ends the asking.
    let until = tokio::time::Instant::now() + TASK_DISCOVERY;
    let mut error = None;
    loop {
        let replies = session
            .get(keys::task(run, &hex(&hash)))
            .timeout(Duration::from_secs(10))
            .await
            .map_err(|e| format!("asking for task {}: {e}", hex(&hash)))?;
        while let Ok(reply) = replies.recv_async().await {
            let sample = match reply.result() {
                Ok(sample) => sample,
                Err(e) => {
                    error = Some(String::from_utf8_lossy(&e.payload().to_bytes()).into_owned());
                    continue;
                }
            };
            let size = sample.payload().len();
            if size > max_bytes {
                return Err(format!(
                    "task {} is {size} bytes, over this worker's {max_bytes}",
                    hex(&hash)
                ));
            }
            let spec = TaskSpec::from_bytes(&sample.payload().to_bytes(), &hash)?;
            let built = Arc::new(spec.build()?);
            let mut c = cache.lock().expect("cache");
            // Generated arenas make a new task every few generations: keep
            // the last few, not every task of the run (a dropped one is
            // fetched again if a batch still names it).
            if c.len() >= MAX_CACHED_TASKS {
                c.clear();
            }
            c.insert(hash, built.clone());
            return Ok(built);
        }
        if let Some(e) = error {
            return Err(format!("task {}: the coordinator answered: {e}", hex(&hash)));
        }
        if tokio::time::Instant::now() >= until {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    Err(format!("no coordinator answered for task {}", hex(&hash)))
}

async fn answer(
    session: &Session,
    key: &KeyExpr<'static>,
    id: &str,
    batch: Batch,
    scores: Scores,
) -> Result<(), String> {
    let (fitness, trials) = scores;
    let results = Results {
        run: batch.run.clone(),
        batch: batch.batch,
        round: batch.round,
        worker: id.to_string(),
        fitness,
        trials,
    };
    // Drop, not Block: a router forwards a put with its sender's congestion
    // control, so with Block anyone subscribed to `cambrain/**` who stops
    // reading would stall the coordinator's routing of every result for
    // zenoh's `wait_before_close` (5 s) each time it connects. Only the
    // congested link loses its copy; were it the coordinator's, the
    // batch's lease sends it again.
    session
        .put(key, encode(&Message::Results(results)))
        .congestion_control(CongestionControl::Drop)
        .await
        .map_err(|e| format!("publishing results: {e}"))
}

/// A batch's fitness, `(genome index, fitness)`, and all its trial scores.
type Scores = (Vec<(u32, f64)>, Vec<f64>);

/// One batch for an evaluation thread.
struct Job {
    batch: u64,
    genomes: Vec<cambrain_protocol::Genome>,
    task: Arc<(BrainConfig, Task)>,
    lie_by: Option<f64>,
    pace: Duration,
    /// The worker's newest round (see `run`), and this batch's: a batch of
    /// an earlier round than the newest is skipped when its turn comes.
    newest: Arc<Mutex<(u64, u64)>>,
    key: u64,
}

/// The worker's evaluation threads, fed from one queue in arrival order.
///
/// Each takes its next batch the moment it finishes one, with no hand-over
/// through the async runtime: a batch went from a blocking thread to a
/// runtime thread (to answer), to another (to take the freed slot) and to
/// a blocking thread again, three wake-ups in turn during which the core
/// could sit idle. `cambrain bench --only two-workers` found each of two
/// worker processes evaluating 99 % of the time by the clock but on a CPU
/// only 85-90 % of it, the machine 10-17 % idle (EXPERIMENTS, section 4).
#[derive(Clone)]
struct Evaluators {
    queue: std::sync::mpsc::Sender<(Job, Reply)>,
}

/// Where an evaluation thread sends a batch's scores, `None` if skipped.
type Reply = tokio::sync::oneshot::Sender<Option<Result<Scores, String>>>;

impl Evaluators {
    fn start(threads: usize, id: &str, cpus: &[usize]) -> Self {
        let (queue, rx) = std::sync::mpsc::channel::<(Job, Reply)>();
        let rx = Arc::new(Mutex::new(rx));
        for k in 0..threads {
            let rx = rx.clone();
            let mut cpu = (!cpus.is_empty()).then(|| cpus[k % cpus.len()]);
            let who = id.to_string();
            std::thread::Builder::new()
                .name(format!("eval-{k}"))
                .spawn(move || loop {
                    if let Some(cpu) = cpu.take() {
                        match affinity::pin_current_thread(cpu) {
                            Ok(()) => debug!(worker = %who, thread = k, cpu, "evaluation thread pinned"),
                            Err(e) => warn!(worker = %who, thread = k, cpu, error = %e,
                                "could not pin an evaluation thread; it runs unpinned"),
                        }
                    }
                    // Ends when the worker has stopped and the queue is empty.
                    let Ok((job, reply)) = rx.lock().expect("queue").recv() else {
                        return;
                    };
                    // A panic is one batch's error, as on tokio's blocking
                    // pool before: the thread goes on with the next batch.
                    let scores = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Self::evaluate(job, &reply)))
                        .unwrap_or_else(|_| Some(Err("the evaluation panicked".into())));
                    let _ = reply.send(scores);
                })
                .unwrap_or_else(|e| panic!("worker {id}: starting an evaluation thread: {e}"));
        }
        Evaluators { queue }
    }

    /// Evaluates `job` in its turn: `None` if it was skipped (a finished
    /// generation's, or no longer waited for).
    async fn run(&self, job: Job) -> Option<Result<Scores, String>> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        if self.queue.send((job, tx)).is_err() {
            return Some(Err("the evaluation threads have stopped".into()));
        }
        rx.await
            .unwrap_or_else(|_| Some(Err("an evaluation thread stopped".into())))
    }

    /// A batch's fitness and trial scores. A liar (`lie_by`, for tests)
    /// adds to every trial score and reports their mean, so only a spot
    /// check can tell.
    fn evaluate(job: Job, reply: &Reply) -> Option<Result<Scores, String>> {
        // A batch whose worker stopped, or of an earlier round than one that
        // arrived after it, is not evaluated; and one that becomes so while
        // it is evaluated ends there, within `STOP_EVERY_STEPS`. That is a straggler
        // copy whose original came back first, caught in the act: the
        // generation closed and the next one's batches are here. Run to its
        // end it held this thread for up to a whole batch, at every
        // generation's start (EXPERIMENTS, section 4). Only a newer round
        // arriving can stop it, so no wanted result is ever dropped: the
        // coordinator starts a round only when the one before is done.
        let stale = || reply.is_closed() || job.newest.lock().expect("newest").1 > job.key;
        if stale() {
            return None;
        }
        if !job.pace.is_zero() {
            std::thread::sleep(job.pace);
        }
        // With RUST_LOG=cambrain_worker=debug, when each batch starts and
        // ends on its thread: where a worker's time goes.
        debug!(batch = job.batch, genomes = job.genomes.len(), "evaluating");
        let (brain, task) = &*job.task;
        let scores = (|| {
            let dims = brain.space().map_err(|e| e.to_string())?;
            let mut fitness = Vec::with_capacity(job.genomes.len());
            let mut trials = Vec::with_capacity(job.genomes.len() * task.trials as usize);
            for g in job.genomes {
                let c = Chromosome::from_segments(dims, g.segments).map_err(|e| e.to_string())?;
                let Some(e) = evaluate_until(brain, &c, task, g.seed, &stale).map_err(|e| e.to_string())? else {
                    return Ok(None);
                };
                let mut scores = e.trial_scores();
                if let Some(d) = job.lie_by {
                    scores.iter_mut().for_each(|s| *s += d);
                }
                fitness.push((g.index, cambrain_eval::mean_of_trials(&scores)));
                trials.extend(scores);
            }
            Ok(Some((fitness, trials)))
        })();
        match scores {
            Ok(None) => {
                debug!(batch = job.batch, "stopped: its generation closed");
                None
            }
            Ok(Some(s)) => {
                debug!(batch = job.batch, "evaluated");
                Some(Ok(s))
            }
            Err(e) => Some(Err(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job of one genome (index 4, all cells alike) of round `key`, the
    /// avoid task cut to `steps` and `trials`.
    fn one_genome_job(steps: u32, trials: u32, newest: Arc<Mutex<(u64, u64)>>, key: u64) -> Job {
        let brain = BrainConfig::default();
        let mut task = cambrain_eval::arenas::default_avoid_task();
        (task.steps, task.trials) = (steps, trials);
        let cells = brain.space().unwrap().cells();
        Job {
            batch: 1,
            genomes: vec![cambrain_protocol::Genome {
                index: 4,
                seed: 7,
                segments: vec![0x41; cells],
            }],
            task: Arc::new((brain, task)),
            lie_by: None,
            pace: Duration::ZERO,
            newest,
            key,
        }
    }

    /// A panic in an evaluation answers that batch with an error, and the
    /// thread takes the next batch (the worker goes on serving). Without the
    /// guard the one thread dies with the panic: the first batch's answer
    /// would be "an evaluation thread stopped" and the second could not run.
    #[tokio::test]
    async fn an_evaluation_that_panics_is_its_batchs_error_and_the_thread_goes_on() {
        let evaluators = Evaluators::start(1, "t", &[]);
        let job = |newest| one_genome_job(3, 1, newest, 0);
        // A lock that a thread poisoned by panicking while it held it: the
        // evaluation panics when it reads the newest round from it.
        let poisoned = Arc::new(Mutex::new((0, 0)));
        let p = poisoned.clone();
        let _ = std::thread::spawn(move || {
            let _held = p.lock().unwrap();
            panic!("poisoning the lock, for the test");
        })
        .join();
        assert!(poisoned.is_poisoned());
        match evaluators.run(job(poisoned)).await {
            Some(Err(e)) => assert_eq!(e, "the evaluation panicked"),
            other => panic!("expected the batch's error, got {other:?}"),
        }
        match evaluators.run(job(Arc::new(Mutex::new((0, 0))))).await {
            Some(Ok((fitness, trials))) => {
                assert_eq!(fitness.len(), 1);
                assert_eq!(fitness[0].0, 4);
                assert!(fitness[0].1.is_finite());
                assert_eq!(trials.len(), 1);
            }
            other => panic!("expected the next batch's scores, got {other:?}"),
        }
    }

    /// A batch stops within `STOP_EVERY_STEPS` steps once a batch of a later round has
    /// arrived (its generation closed while it ran: a straggler copy whose
    /// original came back first), and is not answered.
    #[tokio::test]
    async fn a_batch_being_evaluated_stops_when_a_later_round_arrives() {
        let evaluators = Evaluators::start(1, "t", &[]);
        // Far more work than the test waits for: run to its end it would
        // take minutes.
        let newest = Arc::new(Mutex::new((1, 5)));
        let job = one_genome_job(1000, 100_000, newest.clone(), 5);
        let running = tokio::spawn(async move { evaluators.run(job).await });
        tokio::time::sleep(Duration::from_millis(100)).await;
        assert!(!running.is_finished(), "still evaluating");
        *newest.lock().unwrap() = (2, 6);
        let got = tokio::time::timeout(Duration::from_secs(30), running).await;
        assert!(matches!(got, Ok(Ok(None))), "{got:?}");
    }

    #[test]
    fn a_task_over_the_budget_or_a_batch_too_large_is_refused_and_says_why() {
        let brain = BrainConfig::default();
        let mut task = cambrain_eval::arenas::default_avoid_task();
        let limits = Limits::default();
        let work = work_of(&brain, &task);
        assert_eq!(
            work,
            brain.space().unwrap().cells() as u64
                * brain.io.ca_steps_per_robot_step as u64
                * task.steps as u64
                * task.trials as u64
        );
        assert_eq!(over_limits(&limits, &brain, &task, 10), None);
        task.steps = u32::MAX;
        task.trials = u32::MAX;
        let why = over_limits(&limits, &brain, &task, 10).unwrap();
        assert!(why.contains("--max-work"), "{why}");
        task.steps = 1;
        task.trials = 1;
        let why = over_limits(&limits, &brain, &task, 5000).unwrap();
        assert!(why.contains("5000 genomes"), "{why}");
    }
}
