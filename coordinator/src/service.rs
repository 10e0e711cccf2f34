//! The coordinator over zenoh: the loop that turns messages into engine and
//! dispatch events, and their decisions into messages and files.
//!
//! Keys (see `cambrain_protocol::keys`): it holds the liveliness token of the
//! run, watches worker tokens, takes `ready` and `fitness` messages, puts
//! batches, answers `task`, `status` and `artifact` queries and puts progress.
//! Files under the output folder: `checkpoint.json` after every generation
//! (temporary file, fsync, rename), `progress.jsonl`, `artifacts/*.json`,
//! `summary.json` at the end.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use cambrain_eval::spec::TaskSpec;
use cambrain_eval::EVALUATOR_VERSION;
use cambrain_protocol::report::Progress;
use cambrain_protocol::{decode, encode, hex, keys, round_order, Batch, Genome, Message};
use thiserror::Error;
use tokio::time::Instant;
use tracing::{debug, error, info, warn};
use zenoh::bytes::Encoding;
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;
use zenoh::Session;

use crate::dispatch::{CheckFailure, Dispatch, DispatchParams, Outcome};
use crate::engine::{Advance, Checkpoint, Engine, Job, Summary};

/// What can stop the coordinator.
#[derive(Debug, Error)]
pub enum ServiceError {
    /// A zenoh call failed.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A file could not be written or read.
    #[error("{file}: {why}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        why: String,
    },
}

fn z(e: impl std::fmt::Display) -> ServiceError {
    ServiceError::Zenoh(e.to_string())
}

/// Coordinator settings.
#[derive(Clone, Debug)]
pub struct ServiceOptions {
    /// The run id (a key segment).
    pub run: String,
    /// Where checkpoint, artifacts, progress and summary go.
    pub out: PathBuf,
    /// Batching and leases.
    pub dispatch: DispatchParams,
}

/// The checkpoint file in an output folder.
pub fn checkpoint_path(out: &Path) -> PathBuf {
    out.join("checkpoint.json")
}

/// Writes `bytes` to `path` atomically: a temporary file, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ServiceError> {
    let err = |e: std::io::Error| ServiceError::File {
        file: path.display().to_string(),
        why: e.to_string(),
    };
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(err)?;
    let tmp = path.with_extension("tmp");
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        // A full disk, say: leave the file as it was, not a torn copy.
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    std::fs::rename(&tmp, path).map_err(err)?;
    // The rename is durable once the folder is.
    sync_dir(dir).map_err(err)
}

/// fsync on a folder, so the names in it (a rename, a new file) survive a
/// power cut.
pub fn sync_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

/// Writes the checkpoint, keeping the one before as `checkpoint.prev` to
/// fall back on (see [`read_checkpoint`]).
pub fn write_checkpoint(out: &Path, cp: &Checkpoint) -> Result<(), ServiceError> {
    let path = checkpoint_path(out);
    let hint = |e: ServiceError| {
        match e {
        ServiceError::File { file, why } => ServiceError::File {
            file,
            why: format!("{why}; the run stops here, with the checkpoint before this generation intact: make room and continue with --resume"),
        },
        other => other,
    }
    };
    if path.exists() {
        let prev = previous_checkpoint_path(out);
        if let Err(e) = std::fs::copy(&path, &prev) {
            let _ = std::fs::remove_file(&prev);
            return Err(hint(ServiceError::File {
                file: prev.display().to_string(),
                why: e.to_string(),
            }));
        }
    }
    write_atomic(&path, &serde_json::to_vec_pretty(cp).expect("checkpoints serialise")).map_err(hint)
}

/// `<out>/checkpoint.prev`: the checkpoint before the latest.
pub fn previous_checkpoint_path(out: &Path) -> PathBuf {
    out.join("checkpoint.prev")
}

/// Reads a checkpoint written by [`serve`]; when `checkpoint.json` is
/// missing or unreadable but `checkpoint.prev` reads, that one (a
/// generation earlier), with a warning that says why.
pub fn read_checkpoint(out: &Path) -> Result<Checkpoint, ServiceError> {
    let read = |path: PathBuf| -> Result<Checkpoint, ServiceError> {
        let err = |why: String| ServiceError::File {
            file: path.display().to_string(),
            why,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| err(e.to_string()))?;
        serde_json::from_str(&text).map_err(|e| err(format!("not a cambrain checkpoint: {e}")))
    };
    match read(checkpoint_path(out)) {
        Ok(cp) => Ok(cp),
        Err(first) => match read(previous_checkpoint_path(out)) {
            Ok(cp) => {
                warn!(error = %first, "the latest checkpoint cannot be used; resuming from checkpoint.prev, a generation earlier");
                Ok(cp)
            }
            Err(_) => Err(first),
        },
    }
}

struct Generation {
    jobs: BTreeMap<u32, Job>,
    task_hash: [u8; 32],
    started: Instant,
}

struct State {
    engine: Engine,
    dispatch: Dispatch,
    generation: Generation,
    tasks: BTreeMap<[u8; 32], Vec<u8>>,
    artifacts: BTreeMap<String, String>,
    /// Workers holding a liveliness token (at most [`MAX_WORKERS`]).
    alive: BTreeSet<String>,
    /// Ready messages of workers whose token has not been seen yet (it may
    /// travel slower than the message): capacity and arrival, served when
    /// the token comes, forgotten after [`PENDING_FOR`]; at most
    /// [`MAX_PENDING`].
    pending: BTreeMap<String, (usize, Instant)>,
    latest: Progress,
    /// Messages refused by the service itself (before dispatch), by reason.
    rejected: BTreeMap<&'static str, u64>,
    clock: Instant,
    /// Seconds the run had taken before this process took it over (from
    /// the last line of `progress.jsonl`, on resume).
    elapsed_before: f64,
}

impl State {
    fn reject(&mut self, reason: &'static str) {
        *self.rejected.entry(reason).or_default() += 1;
    }

    /// Whether `(stage, generation)` on a result is the round being run.
    fn is_current_round(&self, stage: u32, generation: u32) -> bool {
        let cp = self.engine.checkpoint();
        (stage, generation) == (crate::experiment::stage_key(cp.module, cp.stage), self.engine.round())
    }

    /// Every refusal so far, by reason (the service's and dispatch's).
    fn rejections(&self) -> BTreeMap<String, u64> {
        let mut all: BTreeMap<String, u64> = BTreeMap::new();
        for (k, v) in self.rejected.iter().chain(&self.dispatch.rejected) {
            *all.entry(k.to_string()).or_default() += v;
        }
        all
    }

    fn now(&self) -> u64 {
        self.clock.elapsed().as_millis() as u64
    }

    fn begin_generation(&mut self) {
        let jobs: BTreeMap<u32, Job> = self.engine.pending().into_iter().map(|j| (j.index as u32, j)).collect();
        let spec = TaskSpec::of(self.engine.brain(), self.engine.task());
        let hash = spec.hash();
        // Keep the task of this round and of the one before (a straggler
        // may still fetch it); generated arenas make a new task every few
        // generations, and old ones are of no use.
        let previous = self.generation.task_hash;
        self.tasks.retain(|h, _| *h == previous || *h == hash);
        self.tasks.entry(hash).or_insert_with(|| spec.to_bytes());
        let cp = self.engine.checkpoint();
        let key = crate::experiment::stage_key(cp.module, cp.stage);
        let indices: Vec<u32> = jobs.keys().copied().collect();
        self.dispatch.start_with(key, self.engine.round(), &indices);
        self.generation = Generation {
            jobs,
            task_hash: hash,
            started: Instant::now(),
        };
    }

    fn batch_message(&self, run: &str, batch: u64, genomes: &[u32]) -> Vec<u8> {
        let cp = self.engine.checkpoint();
        let genomes = genomes
            .iter()
            .map(|i| {
                let j = &self.generation.jobs[i];
                Genome {
                    index: *i,
                    seed: j.seed,
                    segments: j.chromosome.segments().to_vec(),
                }
            })
            .collect();
        encode(&Message::Batch(Batch {
            run: run.to_string(),
            batch,
            stage: crate::experiment::stage_key(cp.module, cp.stage),
            generation: self.engine.round(),
            evaluator: EVALUATOR_VERSION.into(),
            task: self.generation.task_hash,
            genomes,
        }))
    }
}

/// The most workers the coordinator serves at once; more liveliness tokens
/// are ignored (and counted), so a flood of tokens cannot grow its tables.
pub const MAX_WORKERS: usize = 4096;
/// The most ready messages held for workers whose token has not arrived.
pub const MAX_PENDING: usize = 256;
/// How long such a message is held (workers say ready every 0.5 s).
pub const PENDING_FOR: Duration = Duration::from_secs(5);

/// Runs `engine` to the end over `session`, calling `on_progress` after every
/// generation; returns the summary.
pub async fn serve(
    session: Session,
    engine: Engine,
    opts: ServiceOptions,
    mut on_progress: impl FnMut(&Progress),
) -> Result<Summary, ServiceError> {
    let run = opts.run.clone();
    if let Some(summary) = engine.summary() {
        // Resumed from the checkpoint of a finished run: nothing to evolve;
        // write the summary again (it may be the file that was lost).
        info!(run = %run, "the run is already finished");
        let json = serde_json::to_vec_pretty(&summary).expect("summaries serialise");
        write_atomic(&opts.out.join("summary.json"), &json)?;
        return Ok(summary);
    }
    let live = session
        .liveliness()
        .declare_subscriber(keys::workers())
        .history(true)
        .await
        .map_err(z)?;
    let ready = session
        .declare_subscriber(format!("cambrain/{run}/ready/*"))
        .await
        .map_err(z)?;
    let fitness = session
        .declare_subscriber(format!("cambrain/{run}/fitness/*"))
        .await
        .map_err(z)?;
    let task_q = session
        .declare_queryable(format!("cambrain/{run}/task/*"))
        .await
        .map_err(z)?;
    let status_q = session.declare_queryable(keys::status(&run)).await.map_err(z)?;
    let artifact_q = session
        .declare_queryable(format!("cambrain/{run}/artifact/*"))
        .await
        .map_err(z)?;
    // The token last: it tells workers and observers that this run is
    // here, so everything they then ask of it must already be declared.
    // zenoh keeps a link's declarations in order, so whoever sees the token
    // (through any number of routers) already knows the queryables and
    // subscribers; declared first, a worker's first task query could find
    // no queryable yet and go unanswered (seen through zenohd).
    let _token = session
        .liveliness()
        .declare_token(keys::coordinator(&run))
        .await
        .map_err(z)?;
    let mut st = State {
        engine,
        dispatch: Dispatch::starting_at(
            DispatchParams {
                check_key: check_key(opts.dispatch.check_key),
                ..opts.dispatch
            },
            first_batch_id(),
        ),
        generation: Generation {
            jobs: BTreeMap::new(),
            task_hash: [0; 32],
            started: Instant::now(),
        },
        tasks: BTreeMap::new(),
        artifacts: BTreeMap::new(),
        alive: BTreeSet::new(),
        pending: BTreeMap::new(),
        latest: Progress {
            run: run.clone(),
            ..Progress::default()
        },
        rejected: BTreeMap::new(),
        clock: Instant::now(),
        elapsed_before: elapsed_so_far(&opts.out),
    };
    load_artifacts(&opts.out, &mut st.artifacts);
    st.begin_generation();
    let mut tick = tokio::time::interval(Duration::from_millis(100));
    let mut seen = look_at_tokens(session.clone());
    info!(run = %run, out = %opts.out.display(), "coordinator started");
    loop {
        tokio::select! {
            Some(ids) = seen.recv() => {
                // A worker that says it is ready and whose token is there,
                // though the subscriber never reported it: served.
                for id in ids {
                    if st.alive.contains(&id) || st.alive.len() >= MAX_WORKERS {
                        continue;
                    }
                    if let Some((capacity, _)) = st.pending.remove(&id) {
                        info!(worker = %id, "a worker's token found by query, not by the subscriber; serving it");
                        st.dispatch.worker_ready(&id, capacity);
                        st.alive.insert(id);
                    }
                }
            }
            s = live.recv_async() => {
                let Ok(s) = s else { break };
                let id = s.key_expr().as_str().rsplit('/').next().unwrap_or_default().to_string();
                match s.kind() {
                    SampleKind::Put if st.alive.len() >= MAX_WORKERS && !st.alive.contains(&id) => {
                        warn!(worker = %id, max = MAX_WORKERS, reason = "too_many_workers", "a worker token beyond the worker table's bound; ignored");
                        st.reject("too_many_workers");
                    }
                    SampleKind::Put => {
                        debug!(worker = %id, "worker token");
                        if let Some((capacity, _)) = st.pending.remove(&id) {
                            st.dispatch.worker_ready(&id, capacity);
                        }
                        st.alive.insert(id);
                    }
                    SampleKind::Delete => {
                        info!(worker = %id, "worker gone: its batches go back to the queue");
                        st.alive.remove(&id);
                        st.pending.remove(&id);
                        st.dispatch.worker_left(&id);
                    }
                }
            }
            s = ready.recv_async() => {
                let Ok(s) = s else { break };
                let sender = s.key_expr().as_str().rsplit('/').next().unwrap_or_default().to_string();
                match decode(&s.payload().to_bytes()) {
                    Ok(Message::Ready(r)) if r.evaluator == EVALUATOR_VERSION => {
                        if keys::check_id("worker", &r.worker).is_err() {
                            warn!(worker = ?r.worker, reason = "bad_worker_id", "a ready message with an unusable worker id; dropped");
                            st.reject("bad_worker_id");
                        } else if r.worker != sender {
                            warn!(key = %s.key_expr(), claimed = %r.worker, reason = "impersonation",
                                "a ready message whose payload names another worker than its key; dropped");
                            st.reject("impersonation");
                        } else if st.alive.contains(&r.worker) {
                            st.dispatch.worker_ready(&r.worker, r.capacity as usize);
                        } else if st.pending.len() < MAX_PENDING || st.pending.contains_key(&r.worker) {
                            // Served once its liveliness token arrives.
                            if !st.pending.contains_key(&r.worker) {
                                debug!(worker = %r.worker, "ready before its token: held");
                            }
                            st.pending.insert(r.worker, (r.capacity as usize, Instant::now()));
                        } else {
                            debug!(worker = %r.worker, reason = "no_token", "a ready message from a worker without a liveliness token; dropped");
                            st.reject("no_token");
                        }
                    }
                    Ok(Message::Ready(r)) => {
                        error!(worker = %r.worker, theirs = %r.evaluator, ours = EVALUATOR_VERSION,
                            "refusing a worker with another evaluator version: run the same cambrain version everywhere");
                        st.reject("wrong_evaluator");
                    }
                    Ok(_) => { warn!(key = %s.key_expr(), reason = "wrong_kind", "not a ready message on a ready key; dropped"); st.reject("wrong_kind"); }
                    Err(e) => { warn!(key = %s.key_expr(), error = %e, reason = "malformed", "malformed ready message; dropped"); st.reject("malformed"); }
                }
            }
            s = fitness.recv_async() => {
                let Ok(s) = s else { break };
                // Who sent it is what its key says (`.../fitness/<worker>`),
                // and the payload must say the same.
                let sender = s.key_expr().as_str().rsplit('/').next().unwrap_or_default().to_string();
                match decode(&s.payload().to_bytes()) {
                    Ok(Message::Results(r)) if r.run == run && r.worker != sender => {
                        warn!(key = %s.key_expr(), claimed = %r.worker, reason = "impersonation",
                            "a result whose payload names another worker than its key; dropped");
                        st.reject("impersonation");
                    }
                    Ok(Message::Results(r)) if r.run == run && !st.is_current_round(r.stage, r.generation) => {
                        // An earlier round's late copy is normal; a round
                        // not yet started is made up.
                        let cp = st.engine.checkpoint();
                        let now = round_order(crate::experiment::stage_key(cp.module, cp.stage), st.engine.round());
                        if round_order(r.stage, r.generation) < now {
                            debug!(worker = %r.worker, batch = r.batch, "a result of an earlier round; dropped");
                        } else {
                            warn!(worker = %r.worker, batch = r.batch, stage = r.stage, generation = r.generation,
                                reason = "future_round", "a result for a round not yet sent; dropped");
                            st.reject("future_round");
                        }
                    }
                    Ok(Message::Results(r)) if r.run == run => {
                        match st.dispatch.complete(&r.worker, r.batch, &r.fitness) {
                            Outcome::Accepted => {
                                let cp = st.engine.checkpoint();
                                let (m, stage, g) = (cp.module, cp.stage, st.engine.round());
                                for &(i, f) in &r.fitness {
                                    st.engine.record(m, stage, g, i as usize, f);
                                }
                            }
                            Outcome::Stale | Outcome::Duplicate => {
                                debug!(worker = %r.worker, batch = r.batch, "late copy of a finished batch; dropped");
                            }
                            Outcome::CheckPassed => debug!(worker = %r.worker, batch = r.batch, "spot check agreed"),
                            Outcome::CheckFailed(f) => settle_check(&mut st, f),
                            Outcome::Excluded => debug!(worker = %r.worker, "result from an excluded worker; dropped"),
                            Outcome::NotSent => warn!(worker = %r.worker, batch = r.batch, reason = "not sent to it",
                                "a result for a batch this worker was never sent; dropped"),
                            other => warn!(worker = %r.worker, batch = r.batch, outcome = ?other, "result dropped"),
                        }
                    }
                    Ok(Message::Results(r)) => {
                        warn!(key = %s.key_expr(), theirs = %r.run, reason = "other_run", "a result of another run on this run's key; dropped");
                        st.reject("other_run");
                    }
                    Ok(_) => { warn!(key = %s.key_expr(), reason = "wrong_kind", "not a result on a fitness key; dropped"); st.reject("wrong_kind"); }
                    Err(e) => { warn!(key = %s.key_expr(), error = %e, reason = "malformed", "malformed result; dropped"); st.reject("malformed"); }
                }
            }
            q = task_q.recv_async() => {
                let Ok(q) = q else { break };
                let want = q.key_expr().as_str().rsplit('/').next().unwrap_or_default().to_string();
                // Tasks go to workers that name one; a wildcard query (an
                // observer's `cambrain/**`) gets no tasks and no error.
                match st.tasks.iter().find(|(h, _)| hex(h) == want) {
                    Some((_, bytes)) => { let _ = q.reply(q.key_expr().clone(), bytes.clone()).encoding(Encoding::APPLICATION_JSON).await; }
                    None if q.key_expr().as_str().contains('*') => {}
                    None => { let _ = q.reply_err(format!("no task {want}")).await; }
                }
            }
            q = status_q.recv_async() => {
                let Ok(q) = q else { break };
                // On its own key, whatever the query's (`cambrain/*/status`,
                // `cambrain/**`), so the asker learns the run.
                let _ = q.reply(keys::status(&run), st.latest.to_json()).encoding(Encoding::APPLICATION_JSON).await;
            }
            q = artifact_q.recv_async() => {
                let Ok(q) = q else { break };
                // Every finished module the query's key covers, each on its
                // own key; an error only when a module named outright is not
                // finished.
                let mut any = false;
                for (module, json) in &st.artifacts {
                    let key = keys::artifact(&run, module);
                    let covered = zenoh::key_expr::KeyExpr::new(key.as_str()).is_ok_and(|k| q.key_expr().intersects(&k));
                    if covered {
                        any = true;
                        let _ = q.reply(key, json.clone()).encoding(Encoding::APPLICATION_JSON).await;
                    }
                }
                let asked = q.key_expr().as_str();
                if !any && !asked.contains('*') {
                    let module = asked.rsplit('/').next().unwrap_or_default();
                    let _ = q.reply_err(format!("no finished module {module:?} in run {run}")).await;
                }
            }
            _ = tick.tick() => {
                st.pending.retain(|_, (_, at)| at.elapsed() < PENDING_FOR);
                let now = st.now();
                for b in st.dispatch.tick(now) {
                    warn!(batch = b, "lease expired: sending the batch again");
                }
            }
        }
        if st.engine.generation_complete() && st.dispatch.settled() {
            if let Some(summary) = finish_generation(&session, &mut st, &opts, &mut on_progress).await? {
                return Ok(summary);
            }
        }
        let now = st.now();
        for a in st.dispatch.assign(now) {
            let bytes = st.batch_message(&run, a.batch, &a.genomes);
            // Drop, not Block: anyone who may subscribe to a worker's batch
            // key and then stops reading would otherwise hold this loop
            // (and every worker) for zenoh's `wait_before_close`, 5 s, each
            // time it connects. With Drop only the congested link loses its
            // copy; a worker's own link congested means the worker is not
            // reading, and its lease sends the batch elsewhere.
            if let Err(e) = session
                .put(keys::batch(&run, &a.worker), bytes)
                .congestion_control(CongestionControl::Drop)
                .await
            {
                warn!(worker = %a.worker, error = %e, "could not send a batch; its lease will bring it back");
            }
        }
    }
    Err(ServiceError::Zenoh("the session closed before the run finished".into()))
}

/// Every worker token there is, asked for once a second; the ids go to the
/// returned channel.
///
/// The liveliness subscriber alone was not enough: under load, with links
/// to zenohd flapping (3 s leases on a starved machine), a coordinator
/// once missed the token of workers that came back, and with their ready
/// messages held for a token that never arrived it waited for ever. The
/// query's answer only admits workers whose ready message is pending, so
/// a stale answer cannot bring back a worker that has gone: it must still
/// be saying it is ready.
fn look_at_tokens(session: Session) -> tokio::sync::mpsc::Receiver<Vec<String>> {
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    tokio::spawn(async move {
        let mut every = tokio::time::interval(Duration::from_secs(1));
        loop {
            every.tick().await;
            if tx.is_closed() {
                break;
            }
            let Ok(replies) = session
                .liveliness()
                .get(keys::workers())
                .timeout(Duration::from_secs(2))
                .await
            else {
                continue;
            };
            let mut ids = Vec::new();
            while let Ok(reply) = replies.recv_async().await {
                if let Ok(sample) = reply.result() {
                    if ids.len() < MAX_WORKERS {
                        ids.push(
                            sample
                                .key_expr()
                                .as_str()
                                .rsplit('/')
                                .next()
                                .unwrap_or_default()
                                .to_string(),
                        );
                    }
                }
            }
            if tx.send(ids).await.is_err() {
                break;
            }
        }
    });
    rx
}

/// Two workers disagree on a genome: the coordinator evaluates it itself
/// (the same evaluator, so the truth to the bit), and whoever reported
/// something else is excluded; what they reported this generation is redone.
fn settle_check(st: &mut State, f: CheckFailure) {
    let Some(job) = st.generation.jobs.get(&f.genome) else {
        return;
    };
    let brain = st.engine.brain();
    let truth = match cambrain_eval::evaluate(brain, &job.chromosome, st.engine.task(), job.seed) {
        Ok(e) => e.fitness,
        Err(e) => {
            error!(genome = f.genome, error = %e, "cannot settle a spot check: the coordinator's own evaluation failed");
            return;
        }
    };
    error!(genome = f.genome, first_worker = %f.first.0, first_value = f.first.1, second_worker = %f.second.0,
        second_value = f.second.1, coordinator_value = truth, "spot check failed: two workers disagree");
    let res = st.dispatch.resolve(f.check, truth);
    let cp = st.engine.checkpoint();
    let (m, stage, g) = (cp.module, cp.stage, st.engine.round());
    for &i in &res.redo {
        st.engine.forget(m, stage, g, i as usize);
    }
    for w in &res.excluded {
        error!(worker = %w, genomes_redone = res.redo.len(),
            "worker excluded from the run: it reported fitness that the coordinator's own evaluation contradicts");
    }
}

/// The spot-check key: `given` unless it is all zeros, else 32 bytes from
/// the operating system's random source (this process's own secret).
fn check_key(given: [u8; 32]) -> [u8; 32] {
    if given != [0; 32] {
        return given;
    }
    let mut k = [0u8; 32];
    if getrandom::getrandom(&mut k).is_err() {
        // No OS randomness: the clock and process id, hashed (weaker, but
        // still not known to workers in advance).
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        k = <sha2::Sha256 as sha2::Digest>::digest(format!("{t}-{}", std::process::id()).as_bytes()).into();
    }
    k
}

/// Where this process's batch ids start: the wall-clock second in the high
/// 32 bits. A coordinator resumed after a restart starts above every id the
/// one before it used (which made fewer than 2^32 batches a second), so a
/// straggler answering an old batch cannot pass for one of the new
/// process's; the ids do not enter any result.
fn first_batch_id() -> u64 {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    secs << 32
}

/// The elapsed time on the last line of `<out>/progress.jsonl` (0 without
/// one): a resumed run's clock goes on from there.
fn elapsed_so_far(out: &Path) -> f64 {
    let Ok(text) = std::fs::read_to_string(out.join("progress.jsonl")) else {
        return 0.0;
    };
    text.lines()
        .rev()
        .find_map(|l| serde_json::from_str::<Progress>(l).ok())
        .and_then(|p| p.elapsed_s)
        .unwrap_or(0.0)
}

fn load_artifacts(out: &Path, into: &mut BTreeMap<String, String>) {
    let Ok(dir) = std::fs::read_dir(out.join("artifacts")) else {
        return;
    };
    for e in dir.flatten() {
        if let Ok(a) = cambrain_eval::artifact::Artifact::load(&e.path()) {
            into.insert(a.module.clone(), a.to_json());
        }
    }
}

async fn finish_generation(
    session: &Session,
    st: &mut State,
    opts: &ServiceOptions,
    on_progress: &mut impl FnMut(&Progress),
) -> Result<Option<Summary>, ServiceError> {
    let secs = st.generation.started.elapsed().as_secs_f64().max(1e-6);
    let n = st.generation.jobs.len() as f64;
    let t0 = Instant::now();
    let adv = st.engine.advance();
    let bred = t0.elapsed();
    let (report, artifact, summary) = match adv {
        Advance::Generation(r) => (r, None, None),
        Advance::Module(r, a) => (r, Some(a), None),
        Advance::Finished(r, a, s) => (r, Some(a), Some(s)),
    };
    if let Some(a) = &artifact {
        let path = a.save(&opts.out.join("artifacts")).map_err(|e| ServiceError::File {
            file: opts.out.display().to_string(),
            why: e.to_string(),
        })?;
        info!(module = %a.module, path = %path.display(), "module finished");
        let json = a.to_json();
        let _ = session
            .put(keys::artifact(&opts.run, &a.module), json.clone())
            .encoding(Encoding::APPLICATION_JSON)
            .await;
        st.artifacts.insert(a.module.clone(), json);
    }
    write_checkpoint(&opts.out, st.engine.checkpoint())?;
    debug!(
        breed_ms = bred.as_secs_f64() * 1e3,
        checkpoint_ms = (t0.elapsed() - bred).as_secs_f64() * 1e3,
        generation_ms = secs * 1e3,
        "generation closed"
    );
    st.latest = Progress {
        evaluations_per_s: n / secs,
        workers: st.alive.iter().filter(|w| !st.dispatch.excluded().contains(*w)).count() as u32,
        spot_check_failures: st.dispatch.checks_failed as u32,
        rejected_messages: st.rejections().values().sum(),
        rejected_by_reason: st.rejections(),
        elapsed_s: Some(st.elapsed_before + st.clock.elapsed().as_secs_f64()),
        ..progress_of(&opts.run, st.engine.experiment(), &report)
    };
    let line = st.latest.to_json();
    let _ = session
        .put(keys::progress(&opts.run), line.clone())
        .encoding(Encoding::APPLICATION_JSON)
        .congestion_control(CongestionControl::Drop)
        .await;
    let log = opts.out.join("progress.jsonl");
    let appended = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log)
        .and_then(|mut f| writeln!(f, "{line}"));
    if let Err(e) = appended {
        warn!(file = %log.display(), error = %e, "could not append progress");
    }
    on_progress(&st.latest);
    if let Some(s) = summary {
        // A router storage (deploy/router) that restarted mid-run holds only
        // the modules published since: publish the earlier ones once more,
        // so that it has every module when this process is gone.
        let last = artifact.as_ref().map(|a| a.module.as_str());
        for (module, json) in st.artifacts.iter().filter(|(m, _)| Some(m.as_str()) != last) {
            let _ = session
                .put(keys::artifact(&opts.run, module), json.clone())
                .encoding(Encoding::APPLICATION_JSON)
                .await;
        }
        let json = serde_json::to_vec_pretty(&s).expect("summaries serialise");
        write_atomic(&opts.out.join("summary.json"), &json)?;
        return Ok(Some(s));
    }
    st.begin_generation();
    Ok(None)
}

/// The progress line of a generation's report: what the report and the
/// experiment say (the rates, worker counts and time are left at zero).
pub fn progress_of(
    run: &str,
    exp: &crate::experiment::Experiment,
    report: &crate::engine::GenerationReport,
) -> Progress {
    Progress {
        run: run.to_string(),
        module: report.module.clone(),
        stage: report.stage as u32,
        stage_name: report.stage_name.clone(),
        generation: report.generation,
        best: report.best,
        mean: report.mean,
        worst: report.worst,
        std: report.std,
        target: report.target,
        evaluations: report.evaluations,
        schedule_position: schedule_position(exp, report),
        schedule_length: exp
            .modules
            .iter()
            .flat_map(|m| &m.stages)
            .map(|s| s.max_generations)
            .sum(),
        validation: report.validation,
        ..Progress::default()
    }
}

/// Generation caps of the stages before `r`'s, plus `r`'s generation + 1.
fn schedule_position(exp: &crate::experiment::Experiment, r: &crate::engine::GenerationReport) -> u32 {
    let mut pos = 0;
    for m in &exp.modules {
        for (k, s) in m.stages.iter().enumerate() {
            if m.name == r.module && k == r.stage {
                return pos + r.generation + 1;
            }
            pos += s.max_generations;
        }
    }
    pos
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Experiment;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cambrain-service-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_broken_checkpoint_falls_back_to_the_one_before() {
        let out = scratch("prev");
        let mut e = Engine::new(Experiment::default_experiment(), "r");
        write_checkpoint(&out, e.checkpoint()).unwrap();
        let first = e.checkpoint().clone();
        for j in e.pending() {
            e.record(j.module, j.stage, j.generation, j.index, 0.25);
        }
        e.advance();
        write_checkpoint(&out, e.checkpoint()).unwrap();
        assert_eq!(&read_checkpoint(&out).unwrap(), e.checkpoint());
        // Torn by a crash (or edited by hand): the one before is used.
        std::fs::write(checkpoint_path(&out), "{\"experiment\": ").unwrap();
        assert_eq!(read_checkpoint(&out).unwrap(), first);
        // Both gone: the error names the latest.
        std::fs::remove_file(previous_checkpoint_path(&out)).unwrap();
        let err = read_checkpoint(&out).unwrap_err().to_string();
        assert!(
            err.contains("checkpoint.json") && err.contains("not a cambrain checkpoint"),
            "{err}"
        );
        assert!(!out.join("checkpoint.tmp").exists(), "no temporary file left");
        let _ = std::fs::remove_dir_all(&out);
    }
}
