//! The coordinator over zenoh: the loop that turns samples into the core's
//! events (`cambrain_core::coordinator::Event`) and its effects into puts
//! and files. It decides nothing itself. Two effects run off the loop: a
//! disputed spot check is evaluated on a blocking thread, and the checkpoint
//! is written on one (one at a time; the progress line, artifact puts and
//! summary wait for it).
//!
//! Keys (see `cambrain_protocol::keys`): it holds the liveliness token of the
//! run, watches worker tokens, takes `ready` and `fitness` messages, puts
//! batches, answers `task`, `status` and `artifact` queries and puts progress.
//! Files under the output folder: `checkpoint.json` after every generation
//! (temporary file, fsync, rename), `progress.jsonl`, `artifacts/*.json`,
//! `summary.json` at the end.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use cambrain_core::coordinator::{Coordinator, Effect, Event, Limits, Options, Truth};
use cambrain_core::dispatch::DispatchParams;
use cambrain_core::engine::{Checkpoint, Engine, Summary};
use cambrain_protocol::keys;
use cambrain_protocol::report::Progress;
use thiserror::Error;
use tokio::time::Instant;
use tracing::{debug, info, warn};
use zenoh::bytes::Encoding;
use zenoh::qos::CongestionControl;
use zenoh::sample::{Locality, SampleKind};
use zenoh::Session;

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
    /// The coordinator's router session could not listen.
    #[error("cannot listen on {endpoints}: {why}\n  try: {hint}")]
    Listen {
        /// The endpoints asked for.
        endpoints: String,
        /// zenoh's reason.
        why: String,
        /// What to try.
        hint: &'static str,
    },
    /// A run folder cannot be started or resumed as asked.
    #[error("{out}: {why}")]
    Refused {
        /// The output folder.
        out: String,
        /// Why, and what to do.
        why: String,
    },
    /// The process could not start what a run needs (its async runtime, a
    /// free port).
    #[error("{0}")]
    Runtime(String),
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
    /// Bounds on worker tables.
    pub limits: Limits,
    /// Checkpoints at most this often, in ms (0: after every generation);
    /// see [`cambrain_core::coordinator::DEFAULT_CHECKPOINT_MS`].
    pub checkpoint_ms: u64,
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

/// The engine of run `run` of `exp` with its output in `out`: a new one,
/// or with `resume` the one `out`'s checkpoint holds. Refused, saying why,
/// where `out` holds an earlier run's checkpoint without `resume`, where
/// the checkpoint is of another run (another experiment or seed), and where
/// the experiment no longer fits it ([`Engine::restore`] checks its
/// settings).
pub fn open_run(
    exp: cambrain_core::experiment::Experiment,
    run: &str,
    out: &Path,
    resume: bool,
) -> Result<Engine, ServiceError> {
    let refused = |why: String| ServiceError::Refused {
        out: out.display().to_string(),
        why,
    };
    if !resume {
        if checkpoint_path(out).exists() {
            return Err(refused(
                "it holds a checkpoint of an earlier run: add --resume to continue it, or choose another --out".into(),
            ));
        }
        return Ok(Engine::new(exp, run));
    }
    let cp = read_checkpoint(out)?;
    if cp.run != run {
        return Err(refused(format!(
            "it holds a checkpoint of run {}, and these flags make run {run}: resume with the --seed and --preset it was started with",
            cp.run
        )));
    }
    Engine::restore(exp, cp).map_err(|e| refused(format!("resuming: {e}")))
}

/// Runs `engine` to the end over `session`, calling `on_progress` after every
/// generation; returns the summary.
///
/// Every decision is the core's ([`Coordinator`]); this loop turns samples
/// into its events and carries out the effects it returns.
pub async fn serve(
    session: Session,
    engine: Engine,
    opts: ServiceOptions,
    mut on_progress: impl FnMut(&Progress),
) -> Result<Summary, ServiceError> {
    let run = opts.run.clone();
    let clock = Instant::now();
    let now = || clock.elapsed().as_millis() as u64;
    let mut core = Coordinator::new(
        engine,
        Options {
            run: run.clone(),
            dispatch: DispatchParams {
                check_key: check_key(opts.dispatch.check_key),
                ..opts.dispatch
            },
            first_batch: first_batch_id(),
            elapsed_before: elapsed_so_far(&opts.out),
            limits: opts.limits,
            checkpoint_ms: opts.checkpoint_ms,
        },
    );
    for (module, json) in load_artifacts(&opts.out) {
        core.add_artifact(&module, json);
    }
    let first = core.start(now());
    let mut writing = Writing::default();
    if let Some(summary) = carry_out(&session, &opts, first, &mut on_progress, None, &mut writing).await? {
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
    let mut tick = tokio::time::interval(Duration::from_millis(100));
    let mut seen = look_at_tokens(session.clone(), opts.limits.max_workers);
    // Spot-check truths, evaluated on blocking threads off this loop.
    let (truth_tx, mut truths) = tokio::sync::mpsc::unbounded_channel::<Event>();
    info!(run = %run, out = %opts.out.display(), "coordinator started");
    loop {
        let event = tokio::select! {
            Some(ids) = seen.recv() => Event::TokensFound(ids),
            Some(e) = truths.recv() => e,
            s = live.recv_async() => {
                let Ok(s) = s else { break };
                Event::Token { worker: last_segment(s.key_expr()), present: s.kind() == SampleKind::Put }
            }
            s = ready.recv_async() => {
                let Ok(s) = s else { break };
                Event::Ready { sender: last_segment(s.key_expr()), payload: s.payload().to_bytes().into_owned() }
            }
            s = fitness.recv_async() => {
                let Ok(s) = s else { break };
                Event::Results { sender: last_segment(s.key_expr()), payload: s.payload().to_bytes().into_owned() }
            }
            q = task_q.recv_async() => {
                let Ok(q) = q else { break };
                let want = last_segment(q.key_expr());
                // Tasks go to workers that name one; a wildcard query (an
                // observer's `cambrain/**`) gets no tasks and no error.
                match core.task(&want) {
                    Some(bytes) => { let _ = q.reply(q.key_expr().clone(), bytes.to_vec()).encoding(Encoding::APPLICATION_JSON).await; }
                    None if q.key_expr().as_str().contains('*') => {}
                    None => { let _ = q.reply_err(format!("no task {want}")).await; }
                }
                continue;
            }
            q = status_q.recv_async() => {
                let Ok(q) = q else { break };
                // On its own key, whatever the query's (`cambrain/*/status`,
                // `cambrain/**`), so the asker learns the run.
                let _ = q.reply(keys::status(&run), core.live_status().to_json()).encoding(Encoding::APPLICATION_JSON).await;
                continue;
            }
            q = artifact_q.recv_async() => {
                let Ok(q) = q else { break };
                // Every finished module the query's key covers, each on its
                // own key; an error only when a module named outright is not
                // finished.
                let mut any = false;
                for (module, json) in core.artifacts() {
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
                continue;
            }
            _ = tick.tick() => Event::Tick,
            done = async { writing.job.as_mut().expect("guarded").await }, if writing.job.is_some() => {
                writing.job = None;
                written(done)?;
                settle(&session, &opts, &mut on_progress, &mut writing).await?;
                continue;
            }
        };
        let t0 = Instant::now();
        let before = core.status().evaluations;
        let effects = core.handle(event, now());
        let decided = t0.elapsed();
        // A generation closed (its checkpoint and line may be held).
        let closed = core.status().evaluations != before;
        let sent = effects.iter().filter(|e| matches!(e, Effect::SendBatch { .. })).count();
        if let Some(summary) = carry_out(
            &session,
            &opts,
            effects,
            &mut on_progress,
            Some(&truth_tx),
            &mut writing,
        )
        .await?
        {
            return Ok(summary);
        }
        if closed {
            // Where a generation's change-over goes: the core's decision
            // (breeding the next generation among it), then the files and
            // the first batches of the next.
            debug!(
                decide_ms = decided.as_secs_f64() * 1e3,
                carry_out_ms = (t0.elapsed() - decided).as_secs_f64() * 1e3,
                batches_sent = sent,
                "generation closed"
            );
        }
    }
    Err(ServiceError::Zenoh("the session closed before the run finished".into()))
}

/// Carries out the core's effects, in order; the summary once the run is
/// over. A file that cannot be written stops the run (the checkpoint before
/// it is intact).
async fn carry_out(
    session: &Session,
    opts: &ServiceOptions,
    effects: Vec<Effect>,
    on_progress: &mut impl FnMut(&Progress),
    truths: Option<&tokio::sync::mpsc::UnboundedSender<Event>>,
    writing: &mut Writing,
) -> Result<Option<Summary>, ServiceError> {
    for effect in effects {
        match effect {
            Effect::SendBatch { worker, bytes } => {
                // Drop, not Block: anyone who may subscribe to a worker's
                // batch key and then stops reading would otherwise hold this
                // loop (and every worker) for zenoh's `wait_before_close`,
                // 5 s, each time it connects. With Drop only the congested
                // link loses its copy; a worker's own link congested means
                // the worker is not reading, and its lease sends the batch
                // elsewhere.
                if let Err(e) = session
                    .put(keys::batch(&opts.run, &worker), bytes)
                    .congestion_control(CongestionControl::Drop)
                    // Workers are other sessions: this session's own
                    // subscriptions need not be matched against each batch.
                    .allowed_destination(Locality::Remote)
                    .await
                {
                    warn!(worker = %worker, error = %e, "could not send a batch; its lease will bring it back");
                }
            }
            Effect::Evaluate(d) => {
                let Some(tx) = truths.cloned() else { continue };
                tokio::task::spawn_blocking(move || {
                    let truth = cambrain_eval::evaluate(&d.brain, &d.chromosome, &d.task, d.seed)
                        .map(|e| Truth::of(&e))
                        .map_err(|e| e.to_string());
                    let _ = tx.send(Event::CheckTruth { check: d.check, truth });
                });
            }
            Effect::SaveArtifact(a) => {
                let path = a.save(&opts.out.join("artifacts")).map_err(|e| ServiceError::File {
                    file: opts.out.display().to_string(),
                    why: e.to_string(),
                })?;
                info!(module = %a.module, path = %path.display(), "module finished");
                let _ = session
                    .put(keys::artifact(&opts.run, &a.module), a.to_json())
                    .encoding(Encoding::APPLICATION_JSON)
                    .await;
            }
            Effect::WriteCheckpoint(cp) => {
                // One checkpoint at a time, in order.
                settle(session, opts, on_progress, writing).await?;
                let out = opts.out.clone();
                writing.job = Some(tokio::task::spawn_blocking(move || {
                    let t = std::time::Instant::now();
                    write_checkpoint(&out, &cp)?;
                    debug!(checkpoint_ms = t.elapsed().as_secs_f64() * 1e3, "checkpoint written");
                    Ok(())
                }));
            }
            // A progress line says a generation is closed: it waits for the
            // checkpoint that makes it so.
            e @ (Effect::Progress(_) | Effect::PublishArtifact { .. }) if writing.job.is_some() => {
                writing.after.push(e)
            }
            e @ (Effect::Progress(_) | Effect::PublishArtifact { .. }) => publish(session, opts, on_progress, e).await,
            Effect::Finished(s) => {
                settle(session, opts, on_progress, writing).await?;
                let json = serde_json::to_vec_pretty(&*s).expect("summaries serialise");
                write_atomic(&opts.out.join("summary.json"), &json)?;
                return Ok(Some(*s));
            }
        }
    }
    Ok(None)
}

/// A checkpoint being written on a blocking thread (the event loop goes on
/// meanwhile: the next generation's batches are already out), and the
/// effects that wait for it.
#[derive(Default)]
struct Writing {
    job: Option<tokio::task::JoinHandle<Result<(), ServiceError>>>,
    after: Vec<Effect>,
}

/// Waits for the checkpoint being written, if any, then carries out what
/// waited for it. A checkpoint that could not be written stops the run.
async fn settle(
    session: &Session,
    opts: &ServiceOptions,
    on_progress: &mut impl FnMut(&Progress),
    writing: &mut Writing,
) -> Result<(), ServiceError> {
    if let Some(job) = writing.job.take() {
        written(job.await)?;
    }
    for e in std::mem::take(&mut writing.after) {
        publish(session, opts, on_progress, e).await;
    }
    Ok(())
}

/// A checkpoint writer's outcome as the run's.
fn written(r: Result<Result<(), ServiceError>, tokio::task::JoinError>) -> Result<(), ServiceError> {
    r.map_err(|e| ServiceError::Runtime(format!("the checkpoint writer failed: {e}")))?
}

/// A progress line (put, appended to `progress.jsonl`, told to the
/// caller) or an artifact put once more.
async fn publish(session: &Session, opts: &ServiceOptions, on_progress: &mut impl FnMut(&Progress), effect: Effect) {
    match effect {
        Effect::PublishArtifact { module, json } => {
            let _ = session
                .put(keys::artifact(&opts.run, &module), json)
                .encoding(Encoding::APPLICATION_JSON)
                .await;
        }
        Effect::Progress(p) => {
            let line = p.to_json();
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
            on_progress(&p);
        }
        _ => unreachable!("only progress and artifact puts are published"),
    }
}

fn last_segment(key: &zenoh::key_expr::KeyExpr<'_>) -> String {
    key.as_str().rsplit('/').next().unwrap_or_default().to_string()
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
fn look_at_tokens(session: Session, max_workers: usize) -> tokio::sync::mpsc::Receiver<Vec<String>> {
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
                    if ids.len() < max_workers {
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

/// The finished modules in `<out>/artifacts`: name and JSON.
fn load_artifacts(out: &Path) -> Vec<(String, String)> {
    let Ok(dir) = std::fs::read_dir(out.join("artifacts")) else {
        return Vec::new();
    };
    dir.flatten()
        .filter_map(|e| cambrain_eval::artifact::Artifact::load(&e.path()).ok())
        .map(|a| (a.module.clone(), a.to_json()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use cambrain_core::experiment::Experiment;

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

    #[test]
    fn a_run_folder_opens_new_or_resumes_its_own_run_only() {
        let out = scratch("open");
        let exp = Experiment::default_experiment().quick();
        let fresh = open_run(exp.clone(), "r-1", &out, false).unwrap();
        write_checkpoint(&out, fresh.checkpoint()).unwrap();
        // The folder now holds a run: not started over without --resume.
        let err = open_run(exp.clone(), "r-1", &out, false).unwrap_err().to_string();
        assert!(
            err.contains(&out.display().to_string()) && err.contains("--resume"),
            "{err}"
        );
        // Resumed: the same engine.
        let resumed = open_run(exp.clone(), "r-1", &out, true).unwrap();
        assert_eq!(resumed.checkpoint(), fresh.checkpoint());
        // Another run's flags: refused, naming both runs.
        let err = open_run(exp.clone(), "r-2", &out, true).unwrap_err().to_string();
        assert!(err.contains("run r-1") && err.contains("run r-2"), "{err}");
        // Another seed under the same run id: the engine's own check.
        let err = open_run(exp.with_seed(9), "r-1", &out, true).unwrap_err().to_string();
        assert!(err.contains("resuming") && err.contains("seed"), "{err}");
        // Nothing to resume.
        let err = open_run(exp, "r-1", &scratch("empty"), true).unwrap_err().to_string();
        assert!(err.contains("checkpoint.json"), "{err}");
        let _ = std::fs::remove_dir_all(&out);
    }
}
