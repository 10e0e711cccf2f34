//! Every decision of the coordinator service, with no I/O: one struct,
//! [`Coordinator`], driven by [`Coordinator::handle`]`(Event, now)`, which
//! returns the [`Effect`]s to carry out, in order.
//!
//! It owns the engine (the run), the dispatcher (batches, leases, spot
//! checks), worker membership (liveliness tokens, ready messages, eviction
//! of silent workers), the generation gate (a generation closes when its
//! batches are done and its checks settled), the check and refusal of
//! whatever arrives, and the progress line. The zenoh service turns samples
//! into events, effects into puts and files, and runs a failed spot check's
//! evaluation on a blocking thread, off its event loop, handing the truth
//! back as [`Event::CheckTruth`].
//!
//! Time is a number of milliseconds passed in by the caller, so leases,
//! held ready messages and eviction are unit tests with no clock.
//!
//! Queries (task, status, artifacts) change nothing; they are `&self`
//! methods, not events.

use std::collections::{BTreeMap, BTreeSet};

use cambrain_brain::{BrainConfig, Chromosome};
use cambrain_eval::artifact::Artifact;
use cambrain_eval::spec::TaskSpec;
use cambrain_eval::{Task, EVALUATOR_VERSION};
use cambrain_protocol::report::Progress;
use cambrain_protocol::{decode, encode, hex, keys, Batch, Genome, Hash, Message, Round};
use tracing::{debug, error, info, warn};

use crate::dispatch::{CheckFailure, Dispatch, DispatchParams, Outcome};
use crate::engine::{Advance, Checkpoint, Engine, GenerationReport, Job, Summary, TaskKey};
use crate::experiment::Experiment;

/// Bounds on what workers (or anyone posing as one) can make the
/// coordinator hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// The most workers served at once; more liveliness tokens are ignored
    /// and counted (`too_many_workers`). Default 4096.
    pub max_workers: usize,
    /// The most ready messages held for workers whose token has not arrived
    /// yet (it may travel slower than the message). Default 256.
    pub max_pending: usize,
    /// How long such a message is held, in ms. Default 5000 (workers say
    /// ready every 0.5 s).
    pub pending_ms: u64,
    /// A served worker that has said nothing (no ready, no result) for this
    /// long, in ms, is no longer served; its batches go back to the queue.
    /// It is served again when it next says ready. Default 60 000.
    pub silent_ms: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_workers: 4096,
            max_pending: 256,
            pending_ms: 5000,
            silent_ms: 60_000,
        }
    }
}

/// What the coordinator needs to know besides the run.
#[derive(Clone, Debug)]
pub struct Options {
    /// The run id (a key segment).
    pub run: String,
    /// Batching, leases, spot checks (with the secret check key).
    pub dispatch: DispatchParams,
    /// The first batch id: above every id an earlier process of this run
    /// used (the service takes the wall-clock second << 32).
    pub first_batch: u64,
    /// Seconds the run had taken before this process took it over.
    pub elapsed_before: f64,
    /// Bounds on worker tables.
    pub limits: Limits,
    /// Checkpoints at most this often, in ms; 0 writes one after every
    /// generation. See [`DEFAULT_CHECKPOINT_MS`].
    pub checkpoint_ms: u64,
}

/// How often a coordinator writes its checkpoint at most, in ms, unless told
/// otherwise. A generation that closes sooner after the last checkpoint is
/// written with the next one that is due (at a later generation's close or
/// at a tick), and its progress line waits for it, so that `progress.jsonl`
/// never runs ahead of the checkpoint; a module's end and the run's end are
/// always written at once. Why: a checkpoint of a 4096-genome generation
/// takes 4-8 ms to write and fsync here, as long as a whole generation of
/// the bench's null evaluations, and writing one per generation held the
/// 64-worker figure to 0.84 of what it is without (EXPERIMENTS section 4). Generations of
/// real evaluations take longer than this (0.5-2 s in the default run), so
/// each still gets its checkpoint; a crash loses at most this much work.
pub const DEFAULT_CHECKPOINT_MS: u64 = 250;

/// Something that happened.
#[derive(Clone, Debug)]
pub enum Event {
    /// A worker's liveliness token appeared (`present`) or went away; the
    /// worker id is the token key's last segment.
    Token {
        /// The worker id.
        worker: String,
        /// Put (true) or delete (false).
        present: bool,
    },
    /// The worker tokens a liveliness query found (the subscriber alone can
    /// miss a token when links flap).
    TokensFound(Vec<String>),
    /// A message on `cambrain/<run>/ready/<sender>`.
    Ready {
        /// The key's last segment.
        sender: String,
        /// The payload, undecoded.
        payload: Vec<u8>,
    },
    /// A message on `cambrain/<run>/fitness/<sender>`.
    Results {
        /// The key's last segment.
        sender: String,
        /// The payload, undecoded.
        payload: Vec<u8>,
    },
    /// Time passed: leases, held ready messages, silent workers.
    Tick,
    /// The coordinator's own evaluation of a disputed genome, asked for by
    /// [`Effect::Evaluate`].
    CheckTruth {
        /// The check id.
        check: u64,
        /// Its fitness and trial scores, or why the evaluation failed.
        truth: Result<Truth, String>,
    },
}

/// A genome's fitness and its trial scores, as the coordinator's own
/// evaluation finds them.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// The fitness.
    pub fitness: f64,
    /// Each trial's score.
    pub trials: Vec<f64>,
}

impl Truth {
    /// The truth of an evaluation.
    pub fn of(e: &cambrain_eval::Evaluation) -> Self {
        Self {
            fitness: e.fitness,
            trials: e.trial_scores(),
        }
    }
}

/// A spot check two workers disagree on, to evaluate off the event loop.
#[derive(Clone, Debug)]
pub struct Dispute {
    /// The check id (give it back in [`Event::CheckTruth`]).
    pub check: u64,
    /// The genome index.
    pub genome: u32,
    /// The brain.
    pub brain: BrainConfig,
    /// The genome's chromosome.
    pub chromosome: Chromosome,
    /// The task of the round.
    pub task: Task,
    /// The genome's evaluation seed.
    pub seed: u64,
}

/// Something to do, in the order given.
#[derive(Clone, Debug)]
pub enum Effect {
    /// Put `bytes` (a [`Message::Batch`]) on the worker's batch key.
    SendBatch {
        /// The worker.
        worker: String,
        /// The encoded batch.
        bytes: Vec<u8>,
    },
    /// Evaluate a disputed genome and answer with [`Event::CheckTruth`].
    Evaluate(Box<Dispute>),
    /// A module finished: save its artifact and put it on its key.
    SaveArtifact(Box<Artifact>),
    /// Put an artifact on its key once more (at the end of the run, for a
    /// router storage that restarted mid-run).
    PublishArtifact {
        /// The module.
        module: String,
        /// The artifact's JSON.
        json: String,
    },
    /// Write the checkpoint (durably; a failure stops the run).
    WriteCheckpoint(Box<Checkpoint>),
    /// A generation closed: put the progress line, append it to
    /// `progress.jsonl`, tell the caller.
    Progress(Box<Progress>),
    /// The run is over: write `summary.json`, and stop.
    Finished(Box<Summary>),
}

/// A closed generation whose checkpoint is not yet due, and the progress
/// lines that wait for it (the latest closed generation's checkpoint covers
/// every earlier one's).
struct Held {
    checkpoint: Box<Checkpoint>,
    progress: Vec<Progress>,
}

struct Generation {
    jobs: BTreeMap<u32, Job>,
    task_hash: Hash,
    started_ms: u64,
}

/// The coordinator's state and decisions.
pub struct Coordinator {
    run: String,
    engine: Engine,
    dispatch: Dispatch,
    limits: Limits,
    generation: Generation,
    tasks: BTreeMap<Hash, Vec<u8>>,
    /// The key of the task last encoded (see [`Engine::task_key`]).
    task_key: Option<TaskKey>,
    artifacts: BTreeMap<String, String>,
    /// Workers holding a liveliness token (at most `max_workers`).
    alive: BTreeSet<String>,
    /// Ready messages of workers whose token has not been seen: capacity
    /// and arrival (ms).
    pending: BTreeMap<String, (usize, u64)>,
    /// When each served worker was last heard from (ms).
    heard: BTreeMap<String, u64>,
    latest: Progress,
    /// Messages refused before dispatch, by reason.
    rejected: BTreeMap<&'static str, u64>,
    elapsed_before: f64,
    finished: bool,
    checkpoint_ms: u64,
    /// When the last checkpoint was handed out (ms), if one was.
    last_checkpoint: Option<u64>,
    held: Option<Held>,
}

impl Coordinator {
    /// A coordinator for `engine`, its first generation not started: call
    /// [`Coordinator::start`].
    pub fn new(engine: Engine, opts: Options) -> Self {
        Self {
            latest: Progress {
                run: opts.run.clone(),
                ..Progress::default()
            },
            run: opts.run,
            engine,
            dispatch: Dispatch::starting_at(opts.dispatch, opts.first_batch),
            limits: opts.limits,
            generation: Generation {
                jobs: BTreeMap::new(),
                task_hash: [0; 32],
                started_ms: 0,
            },
            tasks: BTreeMap::new(),
            task_key: None,
            artifacts: BTreeMap::new(),
            alive: BTreeSet::new(),
            pending: BTreeMap::new(),
            heard: BTreeMap::new(),
            rejected: BTreeMap::new(),
            elapsed_before: opts.elapsed_before,
            finished: false,
            checkpoint_ms: opts.checkpoint_ms,
            last_checkpoint: None,
            held: None,
        }
    }

    /// Modules finished before this process (their artifacts, as JSON),
    /// served to artifact queries.
    pub fn add_artifact(&mut self, module: &str, json: String) {
        self.artifacts.insert(module.to_string(), json);
    }

    /// Starts the first generation at `now`; a run already finished (a
    /// resumed checkpoint) gives [`Effect::Finished`] at once, so its
    /// `summary.json` is written again (it may be the file that was lost).
    pub fn start(&mut self, now: u64) -> Vec<Effect> {
        if let Some(summary) = self.engine.summary() {
            info!(run = %self.run, "the run is already finished");
            self.finished = true;
            return vec![Effect::Finished(Box::new(summary))];
        }
        self.begin_generation(now);
        Vec::new()
    }

    /// Takes `event` at time `now` (ms) and returns what to do.
    pub fn handle(&mut self, event: Event, now: u64) -> Vec<Effect> {
        if self.finished {
            return Vec::new();
        }
        let mut out = Vec::new();
        match event {
            Event::Token { worker, present } => self.on_token(worker, present, now),
            Event::TokensFound(ids) => {
                // A worker that says it is ready and whose token is there,
                // though the subscriber never reported it: served.
                for id in ids {
                    if self.alive.contains(&id) || self.alive.len() >= self.limits.max_workers {
                        continue;
                    }
                    if let Some((capacity, _)) = self.pending.remove(&id) {
                        info!(worker = %id, "a worker's token found by query, not by the subscriber; serving it");
                        self.serve(&id, capacity, now);
                        self.alive.insert(id);
                    }
                }
            }
            Event::Ready { sender, payload } => self.on_ready(&sender, &payload, now),
            Event::Results { sender, payload } => self.on_results(&sender, &payload, now, &mut out),
            Event::Tick => {
                let held_for = self.limits.pending_ms;
                self.pending.retain(|_, (_, at)| now.saturating_sub(*at) < held_for);
                for b in self.dispatch.tick(now) {
                    warn!(batch = b, "lease expired: sending the batch again");
                }
                let silent_for = self.limits.silent_ms;
                let silent: Vec<String> = self
                    .heard
                    .iter()
                    .filter(|(_, &at)| now.saturating_sub(at) >= silent_for)
                    .map(|(w, _)| w.clone())
                    .collect();
                for w in silent {
                    warn!(worker = %w, silent_s = silent_for / 1000, "a worker silent too long: no longer served, its batches go back to the queue");
                    self.heard.remove(&w);
                    self.dispatch.worker_left(&w);
                }
                if self.held.is_some() && self.checkpoint_due(now) {
                    self.write_held(now, &mut out);
                }
            }
            Event::CheckTruth { check, truth } => self.on_truth(check, truth),
        }
        // Dispatch first: its check is O(1) until the last batch is in;
        // the engine's looks at every genome.
        let mut closing = Vec::new();
        if self.dispatch.settled() && self.engine.generation_complete() {
            self.finish_generation(now, &mut closing);
            if self.finished {
                out.append(&mut closing);
                return out;
            }
        }
        // The next generation's first batches go out before the closed
        // generation's checkpoint and progress: the workers evaluate while
        // the coordinator writes its files. A crash before the checkpoint
        // is written resumes from the one before, whose generation is run
        // again under new batch ids, so nothing changes but the time. (Its
        // workers have seen a later round by then; they still answer,
        // since a worker drops a batch only for a round that arrived after
        // it, not for the highest round it has seen: `cambrain_worker::run`.)
        for a in self.dispatch.assign(now) {
            let bytes = self.batch_message(a.batch, &a.genomes);
            out.push(Effect::SendBatch {
                worker: a.worker,
                bytes,
            });
        }
        out.append(&mut closing);
        out
    }

    /// The task with content hash `hex_hash`, encoded, if it is this
    /// round's or the one before's.
    pub fn task(&self, hex_hash: &str) -> Option<&[u8]> {
        self.tasks
            .iter()
            .find(|(h, _)| hex(h) == hex_hash)
            .map(|(_, b)| b.as_slice())
    }

    /// The latest progress line.
    pub fn status(&self) -> &Progress {
        &self.latest
    }

    /// The latest progress line with the messages refused so far, by
    /// reason, as they stand now: what a status query answers. A run that
    /// no generation closes in (no honest worker left, say, under a flood)
    /// still shows what it is refusing.
    pub fn live_status(&self) -> Progress {
        let rejected_by_reason = self.rejections();
        Progress {
            rejected_messages: rejected_by_reason.values().sum(),
            rejected_by_reason,
            ..self.latest.clone()
        }
    }

    /// Finished modules: name and artifact JSON.
    pub fn artifacts(&self) -> &BTreeMap<String, String> {
        &self.artifacts
    }

    /// The run.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Workers served now (holding a token, ready, not excluded, not silent).
    pub fn workers(&self) -> usize {
        self.dispatch.workers()
    }

    /// Workers whose tokens are held (at most `max_workers`).
    pub fn tokens(&self) -> usize {
        self.alive.len()
    }

    /// Ready messages held for a token (at most `max_pending`).
    pub fn held(&self) -> usize {
        self.pending.len()
    }

    /// Every refusal so far, by reason (the coordinator's and dispatch's).
    pub fn rejections(&self) -> BTreeMap<String, u64> {
        let mut all: BTreeMap<String, u64> = BTreeMap::new();
        for (k, v) in self.rejected.iter().chain(&self.dispatch.rejected) {
            *all.entry(k.to_string()).or_default() += v;
        }
        all
    }

    /// Workers excluded by failed spot checks.
    pub fn excluded(&self) -> &BTreeSet<String> {
        self.dispatch.excluded()
    }

    fn reject(&mut self, reason: &'static str) {
        *self.rejected.entry(reason).or_default() += 1;
    }

    fn serve(&mut self, worker: &str, capacity: usize, now: u64) {
        if self.dispatch.excluded().contains(worker) {
            return;
        }
        self.dispatch.worker_ready(worker, capacity);
        self.heard.insert(worker.to_string(), now);
    }

    fn round(&self) -> Round {
        let cp = self.engine.checkpoint();
        Round::of(cp.module, cp.stage, self.engine.round())
    }

    fn on_token(&mut self, id: String, present: bool, now: u64) {
        if !present {
            info!(worker = %id, "worker gone: its batches go back to the queue");
            self.alive.remove(&id);
            self.pending.remove(&id);
            self.heard.remove(&id);
            self.dispatch.worker_left(&id);
        } else if self.alive.len() >= self.limits.max_workers && !self.alive.contains(&id) {
            warn!(worker = %id, max = self.limits.max_workers, reason = "too_many_workers", "a worker token beyond the worker table's bound; ignored");
            self.reject("too_many_workers");
        } else {
            debug!(worker = %id, "worker token");
            if let Some((capacity, _)) = self.pending.remove(&id) {
                self.serve(&id, capacity, now);
            }
            self.alive.insert(id);
        }
    }

    fn on_ready(&mut self, sender: &str, payload: &[u8], now: u64) {
        match decode(payload) {
            Ok(Message::Ready(r)) if r.evaluator == EVALUATOR_VERSION => {
                if keys::check_id("worker", &r.worker).is_err() {
                    warn!(worker = ?r.worker, reason = "bad_worker_id", "a ready message with an unusable worker id; dropped");
                    self.reject("bad_worker_id");
                } else if r.worker != sender {
                    warn!(sender, claimed = %r.worker, reason = "impersonation",
                        "a ready message whose payload names another worker than its key; dropped");
                    self.reject("impersonation");
                } else if self.alive.contains(&r.worker) {
                    self.serve(&r.worker, r.capacity as usize, now);
                } else if self.pending.len() < self.limits.max_pending || self.pending.contains_key(&r.worker) {
                    // Served once its liveliness token arrives.
                    if !self.pending.contains_key(&r.worker) {
                        debug!(worker = %r.worker, "ready before its token: held");
                    }
                    self.pending.insert(r.worker, (r.capacity as usize, now));
                } else {
                    debug!(worker = %r.worker, reason = "no_token", "a ready message from a worker without a liveliness token; dropped");
                    self.reject("no_token");
                }
            }
            Ok(Message::Ready(r)) => {
                error!(worker = %r.worker, theirs = %r.evaluator, ours = EVALUATOR_VERSION,
                    "refusing a worker with another evaluator version: run the same cambrain version everywhere");
                self.reject("wrong_evaluator");
            }
            Ok(_) => {
                warn!(
                    sender,
                    reason = "wrong_kind",
                    "not a ready message on a ready key; dropped"
                );
                self.reject("wrong_kind");
            }
            Err(e) => {
                warn!(sender, error = %e, reason = "malformed", "malformed ready message; dropped");
                self.reject("malformed");
            }
        }
    }

    fn on_results(&mut self, sender: &str, payload: &[u8], now: u64, out: &mut Vec<Effect>) {
        // Who sent it is what its key says (`.../fitness/<worker>`), and the
        // payload must say the same.
        let r = match decode(payload) {
            Ok(Message::Results(r)) => r,
            Ok(_) => {
                warn!(sender, reason = "wrong_kind", "not a result on a fitness key; dropped");
                return self.reject("wrong_kind");
            }
            Err(e) => {
                warn!(sender, error = %e, reason = "malformed", "malformed result; dropped");
                return self.reject("malformed");
            }
        };
        if r.run != self.run {
            warn!(sender, theirs = %r.run, reason = "other_run", "a result of another run on this run's key; dropped");
            return self.reject("other_run");
        }
        if r.worker != sender {
            warn!(sender, claimed = %r.worker, reason = "impersonation",
                "a result whose payload names another worker than its key; dropped");
            return self.reject("impersonation");
        }
        let round = self.round();
        if r.round != round {
            // An earlier round's late copy is normal; a round not yet
            // started is made up.
            if r.round < round {
                debug!(worker = %r.worker, batch = r.batch, "a result of an earlier round; dropped");
            } else {
                warn!(worker = %r.worker, batch = r.batch, stage = r.round.stage, generation = r.round.generation,
                    reason = "future_round", "a result for a round not yet sent; dropped");
                self.reject("future_round");
            }
            return;
        }
        if self.heard.contains_key(&r.worker) {
            self.heard.insert(r.worker.clone(), now);
        }
        let per = self.engine.task().trials as usize;
        match self
            .dispatch
            .complete_trials(&r.worker, r.batch, &r.fitness, &r.trials, per)
        {
            Outcome::Accepted => {
                let cp = self.engine.checkpoint();
                let (m, stage, g) = (cp.module, cp.stage, self.engine.round());
                for (&(i, f), trials) in r.fitness.iter().zip(r.trials.chunks_exact(per)) {
                    self.engine.record_trials(m, stage, g, i as usize, f, trials);
                }
            }
            Outcome::Stale | Outcome::Duplicate => {
                debug!(worker = %r.worker, batch = r.batch, "late copy of a finished batch; dropped");
            }
            Outcome::CheckPassed => debug!(worker = %r.worker, batch = r.batch, "spot check agreed"),
            Outcome::CheckFailed(f) => self.dispute(f, out),
            Outcome::Excluded => debug!(worker = %r.worker, "result from an excluded worker; dropped"),
            Outcome::NotSent => warn!(worker = %r.worker, batch = r.batch, reason = "not_sent",
                "a result for a batch this worker was never sent; dropped"),
            Outcome::Mismatch(why) => warn!(worker = %r.worker, batch = r.batch, %why,
                "a result that does not fit its batch; dropped, and the batch goes out again"),
            other => warn!(worker = %r.worker, batch = r.batch, outcome = ?other, "result dropped"),
        }
    }

    /// Two workers disagree on a genome: the coordinator evaluates it
    /// itself (the same evaluator, so the truth to the bit), off the event
    /// loop; the generation waits for it.
    fn dispute(&mut self, f: CheckFailure, out: &mut Vec<Effect>) {
        error!(genome = f.genome, first_worker = %f.first.0, first_value = f.first.1, second_worker = %f.second.0,
            second_value = f.second.1, "spot check failed: two workers disagree; the coordinator evaluates the genome");
        let Some(job) = self.generation.jobs.get(&f.genome) else {
            self.dispatch.skip_check(f.check);
            return;
        };
        out.push(Effect::Evaluate(Box::new(Dispute {
            check: f.check,
            genome: f.genome,
            brain: *self.engine.brain(),
            chromosome: job.chromosome.clone(),
            task: self.engine.task().clone(),
            seed: job.seed,
        })));
    }

    /// Whoever reported something other than the truth is excluded; what
    /// they reported this generation is redone.
    fn on_truth(&mut self, check: u64, truth: Result<Truth, String>) {
        let truth = match truth {
            Ok(t) => t,
            Err(e) => {
                error!(check, error = %e, "cannot settle a spot check: the coordinator's own evaluation failed; the check is skipped");
                self.dispatch.skip_check(check);
                return;
            }
        };
        let res = self.dispatch.resolve_trials(check, truth.fitness, &truth.trials);
        let cp = self.engine.checkpoint();
        let (m, stage, g) = (cp.module, cp.stage, self.engine.round());
        for &i in &res.redo {
            self.engine.forget(m, stage, g, i as usize);
        }
        for w in &res.excluded {
            self.heard.remove(w);
            error!(worker = %w, coordinator_value = truth.fitness, genomes_redone = res.redo.len(),
                "worker excluded from the run: it reported fitness that the coordinator's own evaluation contradicts");
        }
    }

    fn begin_generation(&mut self, now: u64) {
        let jobs: BTreeMap<u32, Job> = self.engine.pending().into_iter().map(|j| (j.index as u32, j)).collect();
        // The task is encoded and hashed only when it may have changed
        // (writing its worlds out cost as much as the rest of a
        // generation's start with a one-step evaluator).
        let key = self.engine.task_key();
        let previous = self.generation.task_hash;
        let hash = match self.task_key {
            Some(k) if k == key => previous,
            _ => {
                let (bytes, hash) = TaskSpec::of(self.engine.brain(), self.engine.task()).encoded();
                // Keep the task of this round and of the one before (a
                // straggler may still fetch it); generated arenas make a new
                // task every few generations, and old ones are of no use.
                self.tasks.retain(|h, _| *h == previous || *h == hash);
                self.tasks.entry(hash).or_insert(bytes);
                self.task_key = Some(key);
                hash
            }
        };
        let indices: Vec<u32> = jobs.keys().copied().collect();
        self.dispatch.start_with(self.round(), &indices);
        self.generation = Generation {
            jobs,
            task_hash: hash,
            started_ms: now,
        };
    }

    /// Whether a checkpoint may be written at `now`.
    fn checkpoint_due(&self, now: u64) -> bool {
        self.last_checkpoint
            .map_or(true, |t| now.saturating_sub(t) >= self.checkpoint_ms)
    }

    /// Hands out the held checkpoint, then the progress lines it covers.
    fn write_held(&mut self, now: u64, out: &mut Vec<Effect>) {
        let Some(held) = self.held.take() else { return };
        out.push(Effect::WriteCheckpoint(held.checkpoint));
        out.extend(held.progress.into_iter().map(|p| Effect::Progress(Box::new(p))));
        self.last_checkpoint = Some(now);
    }

    fn batch_message(&self, batch: u64, genomes: &[u32]) -> Vec<u8> {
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
            run: self.run.clone(),
            batch,
            round: self.round(),
            evaluator: EVALUATOR_VERSION.into(),
            task: self.generation.task_hash,
            genomes,
        }))
    }

    fn finish_generation(&mut self, now: u64, out: &mut Vec<Effect>) {
        let secs = (now.saturating_sub(self.generation.started_ms) as f64 / 1e3).max(1e-6);
        let n = self.generation.jobs.len() as f64;
        let (report, artifact, summary) = match self.engine.advance() {
            Advance::Generation(r) => (r, None, None),
            Advance::Module(r, a) => (r, Some(a), None),
            Advance::Finished(r, a, s) => (r, Some(a), Some(s)),
        };
        if let Some(a) = &artifact {
            self.artifacts.insert(a.module.clone(), a.to_json());
            out.push(Effect::SaveArtifact(a.clone()));
        }
        let rejections = self.rejections();
        self.latest = Progress {
            evaluations_per_s: n / secs,
            workers: self
                .alive
                .iter()
                .filter(|w| !self.dispatch.excluded().contains(*w))
                .count() as u32,
            spot_check_failures: self.dispatch.checks_failed as u32,
            rejected_messages: rejections.values().sum(),
            rejected_by_reason: rejections,
            elapsed_s: Some(self.elapsed_before + now as f64 / 1e3),
            ..progress_of(&self.run, self.engine.experiment(), &report)
        };
        // The newest checkpoint covers the lines held before it.
        let mut progress = self.held.take().map_or_else(Vec::new, |h| h.progress);
        progress.push(self.latest.clone());
        self.held = Some(Held {
            checkpoint: Box::new(self.engine.checkpoint().clone()),
            progress,
        });
        if artifact.is_some() || summary.is_some() || self.checkpoint_due(now) {
            self.write_held(now, out);
        }
        if let Some(s) = summary {
            // A router storage (deploy/router) that restarted mid-run holds
            // only the modules published since: publish the earlier ones
            // once more, so that it has every module when this process is
            // gone.
            let last = artifact.as_ref().map(|a| a.module.as_str());
            for (module, json) in self.artifacts.iter().filter(|(m, _)| Some(m.as_str()) != last) {
                out.push(Effect::PublishArtifact {
                    module: module.clone(),
                    json: json.clone(),
                });
            }
            out.push(Effect::Finished(Box::new(s)));
            self.finished = true;
            return;
        }
        self.begin_generation(now);
    }
}

/// The progress line of a generation's report: what the report and the
/// experiment say (the rates, worker counts and time are left at zero).
pub fn progress_of(run: &str, exp: &Experiment, report: &GenerationReport) -> Progress {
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
            .modules()
            .iter()
            .flat_map(|m| &m.stages)
            .map(|s| s.max_generations)
            .sum(),
        validation: report.validation,
        ..Progress::default()
    }
}

/// Generation caps of the stages before `r`'s, plus `r`'s generation + 1.
fn schedule_position(exp: &Experiment, r: &GenerationReport) -> u32 {
    let mut pos = 0;
    for m in exp.modules() {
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
    use std::collections::VecDeque;

    use cambrain_brain::Chromosome;
    use cambrain_protocol::{Ready, Results};

    use super::*;
    use crate::local::run_local;

    fn tiny(seed: u64) -> Experiment {
        Experiment::parse(&tiny_text(seed), "tiny.toml", None).unwrap()
    }

    /// [`tiny`] of 3 trials a genome, parents chosen by lexicase.
    fn tiny_lexicase(seed: u64) -> Experiment {
        let text = tiny_text(seed)
            .replace("population = 8", "population = 8\nselection = \"lexicase\"")
            .replace("trials = 1", "trials = 3");
        Experiment::parse(&text, "tiny.toml", None).unwrap()
    }

    fn tiny_text(seed: u64) -> String {
        format!(
            r#"
name = "tiny"
seed = {seed}
[brain]
dims = [12, 12, 1]
[ga]
population = 8
[[module]]
name = "avoid_obstacle"
inputs = "ir"
fitness = "avoid_obstacle"
[[module.stage]]
name = "straight"
world = "corridor-straight.world"
start = {{ kind = "fixed", poses = [[500, 860, 90]], jitter_mm = 10, jitter_deg = 15 }}
steps = 30
trials = 1
target = 2.0
max_generations = 3
[[module]]
name = "follow_light"
inputs = "light"
fitness = "follow_light"
[[module.stage]]
name = "lamp ahead"
world = "lamp-ahead.world"
start = {{ kind = "fixed", poses = [[500, 430, 90]], jitter_mm = 30, jitter_deg = 20 }}
steps = 30
trials = 1
target = 2.0
max_generations = 2
"#
        )
    }

    fn reference(exp: &Experiment) -> Summary {
        reference_and_rounds(exp).0
    }

    /// The engine run alone, and its number of rounds.
    fn reference_and_rounds(exp: &Experiment) -> (Summary, usize) {
        let mut e = Engine::new(exp.clone(), "r");
        let mut rounds = 0;
        match run_local(&mut e, 1, |_, _| rounds += 1).unwrap() {
            Advance::Finished(_, _, s) => (s, rounds),
            other => panic!("{other:?}"),
        }
    }

    fn coordinator(exp: &Experiment, spot_check: f64) -> Coordinator {
        Coordinator::new(
            Engine::new(exp.clone(), "r"),
            Options {
                run: "r".into(),
                dispatch: DispatchParams {
                    batch_size: 2,
                    lease_ms: 10_000,
                    spot_check,
                    check_key: [9; 32],
                    ..DispatchParams::default()
                },
                first_batch: 1 << 32,
                elapsed_before: 0.0,
                checkpoint_ms: 0,
                limits: Limits::default(),
            },
        )
    }

    /// [`coordinator`] of `tiny(8)`, started, worker `a` holding its token
    /// (not yet ready).
    fn started_with_a_token() -> Coordinator {
        let mut core = coordinator(&tiny(8), 0.0);
        core.start(0);
        let token = Event::Token {
            worker: "a".into(),
            present: true,
        };
        assert!(core.handle(token, 0).is_empty(), "a token alone sends nothing");
        core
    }

    fn ready(worker: &str) -> Vec<u8> {
        encode(&Message::Ready(Ready {
            worker: worker.into(),
            capacity: 2,
            evaluator: EVALUATOR_VERSION.into(),
        }))
    }

    /// A batch's answer: each genome's fitness, and each genome's trial
    /// scores.
    type Answer = Vec<((u32, f64), Vec<f64>)>;

    fn results(b: &Batch, worker: &str, answer: Answer) -> Vec<u8> {
        encode(&Message::Results(Results {
            run: b.run.clone(),
            batch: b.batch,
            round: b.round,
            worker: worker.into(),
            fitness: answer.iter().map(|a| a.0).collect(),
            trials: answer.into_iter().flat_map(|a| a.1).collect(),
        }))
    }

    /// An answer of `per` trials a genome, each trial scoring what
    /// `score(genome index)` says, the fitness their mean: what a liar that
    /// knows the protocol sends.
    fn forged(genomes: &[u32], per: usize, score: impl Fn(u32) -> f64) -> Answer {
        genomes
            .iter()
            .map(|&i| {
                let t = vec![score(i); per];
                ((i, cambrain_eval::mean_of_trials(&t)), t)
            })
            .collect()
    }

    /// The trials a genome of `b` is evaluated over.
    fn trials_of(core: &Coordinator, b: &Batch) -> usize {
        let bytes = core.task(&hex(&b.task)).expect("the batch's task is served");
        let (_, task) = TaskSpec::from_bytes(bytes, &b.task).unwrap().build().unwrap();
        task.trials as usize
    }

    /// What an honest worker answers to `b`, from the task the coordinator
    /// serves.
    fn evaluate_batch(core: &Coordinator, b: &Batch) -> Answer {
        let bytes = core.task(&hex(&b.task)).expect("the batch's task is served");
        let (brain, task) = TaskSpec::from_bytes(bytes, &b.task).unwrap().build().unwrap();
        let dims = brain.space().unwrap();
        b.genomes
            .iter()
            .map(|g| {
                let c = Chromosome::from_segments(dims, g.segments.clone()).unwrap();
                let e = cambrain_eval::evaluate(&brain, &c, &task, g.seed).unwrap();
                ((g.index, e.fitness), e.trial_scores())
            })
            .collect()
    }

    /// `a` with `by` added to every trial score, the fitness their mean.
    fn inflate(a: &mut Answer, by: f64) {
        for ((_, f), t) in a.iter_mut() {
            t.iter_mut().for_each(|s| *s += by);
            *f = cambrain_eval::mean_of_trials(t);
        }
    }

    /// Who answers batches, and how.
    struct Cluster<'a> {
        /// Honest workers (token, ready).
        honest: &'a [&'a str],
        /// A worker that adds this much to every trial score it reports (0:
        /// it swaps each genome's first two trial scores instead, which
        /// leaves their mean as it was).
        liar: Option<(&'a str, f64)>,
        /// Before each honest answer, forged messages of every kind.
        attack: bool,
        /// Hold disputes until the batches of the round are all in, to show
        /// that the generation waits for the truth.
        hold_truth: bool,
    }

    struct Outcome {
        summary: Summary,
        core: Coordinator,
        progress: Vec<Progress>,
        disputes: usize,
        /// The files' effects in the order handed out.
        files: Vec<File>,
    }

    /// A checkpoint (when handed out, its evaluations) or a progress line
    /// (its evaluations).
    #[derive(Debug, PartialEq)]
    enum File {
        Checkpoint { at: u64, evaluations: u64 },
        Progress { evaluations: u64 },
    }

    /// Drives `core` to the end with `cluster`, a millisecond per event.
    fn drive(mut core: Coordinator, cluster: Cluster) -> Outcome {
        let mut now = 0;
        let mut effects: VecDeque<Effect> = core.start(now).into();
        let mut workers: Vec<&str> = cluster.honest.to_vec();
        workers.extend(cluster.liar.map(|l| l.0));
        for w in &workers {
            effects.extend(core.handle(
                Event::Token {
                    worker: w.to_string(),
                    present: true,
                },
                now,
            ));
            effects.extend(core.handle(
                Event::Ready {
                    sender: w.to_string(),
                    payload: ready(w),
                },
                now,
            ));
        }
        let (mut progress, mut disputes, mut held, mut files) = (Vec::new(), 0, Vec::new(), Vec::new());
        let mut inbox: VecDeque<(String, Batch)> = VecDeque::new();
        for _ in 0..1_000_000 {
            now += 1;
            match effects.pop_front() {
                Some(Effect::SendBatch { worker, bytes }) => {
                    let Ok(Message::Batch(b)) = decode(&bytes) else {
                        panic!("a batch")
                    };
                    inbox.push_back((worker, b));
                }
                Some(Effect::Evaluate(d)) => {
                    disputes += 1;
                    let truth = cambrain_eval::evaluate(&d.brain, &d.chromosome, &d.task, d.seed)
                        .map(|e| Truth::of(&e))
                        .map_err(|e| e.to_string());
                    if cluster.hold_truth {
                        held.push(Event::CheckTruth { check: d.check, truth });
                    } else {
                        effects.extend(core.handle(Event::CheckTruth { check: d.check, truth }, now));
                    }
                }
                Some(Effect::Progress(p)) => {
                    files.push(File::Progress {
                        evaluations: p.evaluations,
                    });
                    progress.push(*p)
                }
                Some(Effect::WriteCheckpoint(cp)) => files.push(File::Checkpoint {
                    at: now,
                    evaluations: cp.evaluations,
                }),
                Some(Effect::Finished(s)) => {
                    return Outcome {
                        summary: *s,
                        core,
                        progress,
                        disputes,
                        files,
                    }
                }
                Some(_) => {}
                None => {
                    if let Some((to, b)) = inbox.pop_front() {
                        if cluster.attack {
                            for (sender, bytes) in forgeries(&b, &to, trials_of(&core, &b)) {
                                effects.extend(core.handle(Event::Results { sender, payload: bytes }, now));
                            }
                        }
                        let mut f = evaluate_batch(&core, &b);
                        if let Some((liar, by)) = cluster.liar {
                            if to == liar && by != 0.0 {
                                inflate(&mut f, by);
                            } else if to == liar {
                                // a + b is b + a to the bit: the mean, and so
                                // the fitness, stay the truth's.
                                for ((_, fit), t) in f.iter_mut() {
                                    t.swap(0, 1);
                                    assert_eq!(fit.to_bits(), cambrain_eval::mean_of_trials(t).to_bits());
                                }
                            }
                        }
                        let payload = results(&b, &to, f);
                        effects.extend(core.handle(Event::Results { sender: to, payload }, now));
                    } else if !held.is_empty() {
                        for e in std::mem::take(&mut held) {
                            effects.extend(core.handle(e, now));
                        }
                    } else {
                        effects.extend(core.handle(Event::Tick, now));
                    }
                }
            }
        }
        panic!("the run did not finish");
    }

    /// Forged answers to batch `b`, sent to `to`, of `per` trials a genome:
    /// (key sender, payload).
    fn forgeries(b: &Batch, to: &str, per: usize) -> Vec<(String, Vec<u8>)> {
        let indices: Vec<u32> = b.genomes.iter().map(|g| g.index).collect();
        let with = |v: f64| forged(&indices, per, |_| v);
        let ones = with(1.0);
        // A fitness that is not its trials' mean, and a trial too few.
        let mut misfit = with(0.5);
        misfit.iter_mut().for_each(|a| a.0 .1 = 0.75);
        let mut short = with(0.5);
        short.iter_mut().for_each(|a| {
            a.1.pop();
        });
        let mut later = b.clone();
        later.round.generation += 1;
        let mut other_run = b.clone();
        other_run.run = "another".into();
        let mut unknown = b.clone();
        unknown.batch = 1 << 60;
        vec![
            // Inflated, from someone it was not sent to.
            ("evil".into(), results(b, "evil", ones.clone())),
            // Impersonation: another worker's name in the payload.
            ("evil".into(), results(b, to, ones.clone())),
            // Non-finite, under the addressee's own key.
            (to.into(), results(b, to, with(f64::NAN))),
            (to.into(), results(b, to, with(f64::INFINITY))),
            // A round not yet sent, another run, a batch never made.
            (to.into(), results(&later, to, ones.clone())),
            (to.into(), results(&other_run, to, ones.clone())),
            (to.into(), results(&unknown, to, ones.clone())),
            // Not even a message, and a ready message on a fitness key.
            (to.into(), vec![0xff, 0, 0x13]),
            (to.into(), ready(to)),
            // The wrong genomes.
            (to.into(), results(b, to, forged(&[9999], per, |_| 0.5))),
            // Trial scores that do not fit the fitness.
            (to.into(), results(b, to, misfit)),
            (to.into(), results(b, to, short)),
        ]
    }

    #[test]
    fn honest_workers_reproduce_the_engine_alone() {
        honest_clusters_reproduce(&tiny(3));
    }

    /// One honest worker and three give the engine's own summary, refuse
    /// nothing, and publish a progress line a round.
    fn honest_clusters_reproduce(exp: &Experiment) {
        let (want, rounds) = reference_and_rounds(exp);
        for honest in [&["a"][..], &["a", "b", "c"]] {
            let got = drive(
                coordinator(exp, 0.0),
                Cluster {
                    honest,
                    liar: None,
                    attack: false,
                    hold_truth: false,
                },
            );
            assert_eq!(got.summary, want, "{honest:?}");
            assert_eq!(
                got.core.rejections().values().sum::<u64>(),
                0,
                "a healthy run refuses nothing"
            );
            assert_eq!(got.progress.len(), rounds, "one line per round");
        }
    }

    #[test]
    fn forged_results_of_every_kind_change_nothing_and_are_counted_by_reason() {
        let exp = tiny(4);
        let want = reference(&exp);
        let got = drive(
            coordinator(&exp, 0.2),
            Cluster {
                honest: &["a", "b"],
                liar: None,
                attack: true,
                hold_truth: false,
            },
        );
        assert_eq!(got.summary, want);
        assert!(
            got.core.excluded().is_empty(),
            "no honest worker excluded: {:?}",
            got.core.excluded()
        );
        let r = got.core.rejections();
        for reason in [
            "not_sent",
            "impersonation",
            "non_finite",
            "future_round",
            "other_run",
            "unknown_batch",
            "malformed",
            "wrong_kind",
            "wrong_genomes",
            "trials_mismatch",
        ] {
            assert!(r.get(reason).copied().unwrap_or(0) > 0, "{reason} in {r:?}");
        }
        let last = got.progress.last().unwrap();
        assert_eq!(last.rejected_messages, r.values().sum::<u64>());
        assert_eq!(last.rejected_by_reason, r);
        assert_eq!(last.spot_check_failures, 0);
    }

    #[test]
    fn a_liar_is_settled_off_the_loop_excluded_and_its_work_redone() {
        let exp = tiny(5);
        let want = reference(&exp);
        let got = drive(
            coordinator(&exp, 0.5),
            Cluster {
                honest: &["a", "b"],
                liar: Some(("liar", 0.25)),
                attack: false,
                hold_truth: true,
            },
        );
        assert_eq!(got.summary, want, "the liar's values were all redone");
        assert!(got.disputes >= 1);
        assert_eq!(got.core.excluded().iter().collect::<Vec<_>>(), ["liar"]);
        assert!(got.progress.last().unwrap().spot_check_failures >= 1);
    }

    /// Lexicase selection over the trial scores workers send: any number of
    /// honest workers reproduce the engine alone, and a worker that moves a
    /// genome's trial scores about (their mean as good as the truth's) is
    /// caught by a spot check and excluded, its work redone.
    #[test]
    fn trial_scores_reach_lexicase_unchanged_and_a_worker_that_moves_them_is_excluded() {
        let exp = tiny_lexicase(3);
        let want = reference(&exp);
        assert_ne!(want, reference(&tiny(3)), "lexicase chose other parents");
        honest_clusters_reproduce(&exp);
        let got = drive(
            coordinator(&exp, 0.5),
            Cluster {
                honest: &["a", "b"],
                liar: Some(("liar", 0.0)),
                attack: false,
                hold_truth: false,
            },
        );
        assert_eq!(got.summary, want, "the liar's values were all redone");
        assert_eq!(got.core.excluded().iter().collect::<Vec<_>>(), ["liar"]);
    }

    #[test]
    fn a_generation_waits_for_the_truth_of_a_dispute() {
        let exp = tiny(5);
        let mut core = coordinator(&exp, 1.0);
        let mut sent: VecDeque<(String, Batch)> = VecDeque::new();
        let take = |effects: Vec<Effect>, sent: &mut VecDeque<(String, Batch)>, disputes: &mut Vec<Dispute>| {
            for e in effects {
                match e {
                    Effect::SendBatch { worker, bytes } => {
                        let Ok(Message::Batch(b)) = decode(&bytes) else {
                            panic!()
                        };
                        sent.push_back((worker, b));
                    }
                    Effect::Evaluate(d) => disputes.push(*d),
                    Effect::Progress(_) | Effect::WriteCheckpoint(_) => {
                        panic!("the generation closed before its dispute")
                    }
                    _ => {}
                }
            }
        };
        let mut disputes = Vec::new();
        take(core.start(0), &mut sent, &mut disputes);
        for w in ["a", "b"] {
            take(
                core.handle(
                    Event::Token {
                        worker: w.into(),
                        present: true,
                    },
                    0,
                ),
                &mut sent,
                &mut disputes,
            );
            take(
                core.handle(
                    Event::Ready {
                        sender: w.into(),
                        payload: ready(w),
                    },
                    0,
                ),
                &mut sent,
                &mut disputes,
            );
        }
        // "b" lies on everything; answer until only the dispute is left.
        while let Some((to, b)) = sent.pop_front() {
            let mut f = evaluate_batch(&core, &b);
            if to == "b" {
                inflate(&mut f, 1.0);
            }
            let payload = results(&b, &to, f);
            take(
                core.handle(Event::Results { sender: to, payload }, 1),
                &mut sent,
                &mut disputes,
            );
            if !disputes.is_empty() {
                break;
            }
        }
        assert_eq!(disputes.len(), 1, "the first disagreement is a dispute to settle");
        // Ticks and the rest of the batches do not close the generation while
        // the truth is out.
        for t in 2..50 {
            take(core.handle(Event::Tick, t), &mut sent, &mut disputes);
        }
        let d = disputes.pop().unwrap();
        let truth = Truth::of(&cambrain_eval::evaluate(&d.brain, &d.chromosome, &d.task, d.seed).unwrap());
        let mut effects: VecDeque<Effect> = core
            .handle(
                Event::CheckTruth {
                    check: d.check,
                    truth: Ok(truth),
                },
                60,
            )
            .into();
        assert!(core.excluded().contains("b"), "{:?}", core.excluded());
        // From here on only "a" gets work, and the generation closes.
        sent.retain(|(to, _)| to == "a");
        let mut t = 61;
        loop {
            t += 1;
            match effects.pop_front() {
                Some(Effect::SendBatch { worker, bytes }) => {
                    assert_eq!(worker, "a", "an excluded worker gets nothing");
                    let Ok(Message::Batch(b)) = decode(&bytes) else {
                        panic!()
                    };
                    sent.push_back((worker, b));
                }
                Some(Effect::Progress(_)) => break,
                Some(_) => {}
                None => {
                    let (to, b) = sent.pop_front().expect("work left to do");
                    let payload = results(&b, &to, evaluate_batch(&core, &b));
                    effects.extend(core.handle(Event::Results { sender: to, payload }, t));
                }
            }
        }
    }

    #[test]
    fn the_next_generations_batches_go_out_before_the_closed_ones_files() {
        let mut core = started_with_a_token();
        let mut sent: VecDeque<Batch> = VecDeque::new();
        let take = |effects: &[Effect], sent: &mut VecDeque<Batch>| {
            for e in effects {
                if let Effect::SendBatch { bytes, .. } = e {
                    let Ok(Message::Batch(b)) = decode(bytes) else { panic!() };
                    sent.push_back(b);
                }
            }
        };
        let out = core.handle(
            Event::Ready {
                sender: "a".into(),
                payload: ready("a"),
            },
            0,
        );
        take(&out, &mut sent);
        let closing = loop {
            let b = sent.pop_front().expect("work to do");
            let payload = results(&b, "a", evaluate_batch(&core, &b));
            let out = core.handle(
                Event::Results {
                    sender: "a".into(),
                    payload,
                },
                1,
            );
            take(&out, &mut sent);
            if out.iter().any(|e| matches!(e, Effect::WriteCheckpoint(_))) {
                break out;
            }
        };
        let at = |f: fn(&Effect) -> bool| closing.iter().position(f).unwrap();
        let first_batch = at(|e| matches!(e, Effect::SendBatch { .. }));
        let checkpoint = at(|e| matches!(e, Effect::WriteCheckpoint(_)));
        let progress = at(|e| matches!(e, Effect::Progress(_)));
        assert!(first_batch < checkpoint && checkpoint < progress, "{closing:?}");
        // The batches sent are of the next round, the checkpoint its start.
        let Effect::WriteCheckpoint(cp) = &closing[checkpoint] else {
            unreachable!()
        };
        assert_eq!(cp.generation, 1);
        assert!(sent.iter().all(|b| b.round == Round::of(0, 0, 1)));
    }

    /// Checkpoints no closer together than `checkpoint_ms`, but always at a
    /// module's end and the run's; no progress line before the checkpoint
    /// that covers its generation, and none lost; the summary unchanged.
    #[test]
    fn checkpoints_come_at_most_every_interval_and_progress_never_runs_ahead_of_them() {
        let text = tiny_text(12).replace("max_generations = 3", "max_generations = 12");
        let exp = Experiment::parse(&text, "tiny.toml", None).unwrap();
        let want = reference(&exp);
        let cluster = || Cluster {
            honest: &["a", "b"],
            liar: None,
            attack: false,
            hold_truth: false,
        };
        let mut counts = Vec::new();
        for interval in [0, 60, u64::MAX] {
            let mut core = coordinator(&exp, 0.0);
            core.checkpoint_ms = interval;
            let got = drive(core, cluster());
            assert_eq!(got.summary, want, "checkpoints every {interval} ms");
            // Every generation's line, once, in order.
            let lines: Vec<u64> = got.progress.iter().map(|p| p.evaluations).collect();
            assert!(lines.windows(2).all(|w| w[0] < w[1]), "{lines:?}");
            let mut covered = 0;
            let mut times = Vec::new();
            for f in &got.files {
                match *f {
                    File::Checkpoint { at, evaluations } => {
                        covered = evaluations;
                        times.push(at);
                    }
                    File::Progress { evaluations } => assert!(
                        evaluations <= covered,
                        "a line of {evaluations} evaluations before its checkpoint ({covered}), every {interval} ms: {:?}",
                        got.files
                    ),
                }
            }
            assert_eq!(covered, got.summary.evaluations, "the last checkpoint is the run's end");
            // Apart by the interval, but for the two modules' ends (the
            // last two checkpoints can be one after the other).
            let close: Vec<u64> = times
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&d| d < interval)
                .collect();
            assert!(close.len() <= 2, "every {interval} ms: checkpoints at {times:?}");
            counts.push((times.len(), lines.len()));
        }
        let (every, some, ends) = (counts[0], counts[1], counts[2]);
        assert_eq!(every.0, every.1, "0 ms: a checkpoint a generation");
        assert_eq!(ends.0, 3, "the first generation's, and each module's end");
        assert!(some.0 < every.0 && some.0 > ends.0, "{counts:?}");
        assert_eq!((every.1, some.1), (ends.1, ends.1), "lines lost: {counts:?}");
    }

    /// A status query counts refusals as they come, not only as generations
    /// close.
    #[test]
    fn the_status_counts_refusals_before_any_generation_closes() {
        let mut core = started_with_a_token();
        core.handle(
            Event::Ready {
                sender: "a".into(),
                payload: ready("a"),
            },
            0,
        );
        for (k, payload) in [b"not a message".to_vec(), ready("b")].into_iter().enumerate() {
            core.handle(
                Event::Results {
                    sender: "evil".into(),
                    payload,
                },
                1 + k as u64,
            );
        }
        assert_eq!(core.status().rejected_messages, 0, "no generation has closed");
        let live = core.live_status();
        assert_eq!(live.rejected_messages, 2, "{live:?}");
        assert_eq!(
            live.rejected_by_reason.keys().collect::<Vec<_>>(),
            ["malformed", "wrong_kind"],
            "{live:?}"
        );
        assert_eq!(live.generation, core.status().generation);
    }

    /// A generation held for its checkpoint is written at the first tick
    /// that finds the checkpoint due, with its progress line after it.
    #[test]
    fn a_held_checkpoint_is_written_at_the_first_tick_it_is_due() {
        let mut core = started_with_a_token();
        core.checkpoint_ms = 100;
        let mut sent: VecDeque<Batch> = VecDeque::new();
        let take = |effects: Vec<Effect>, sent: &mut VecDeque<Batch>| {
            let mut files = Vec::new();
            for e in effects {
                match e {
                    Effect::SendBatch { bytes, .. } => {
                        let Ok(Message::Batch(b)) = decode(&bytes) else {
                            panic!()
                        };
                        sent.push_back(b);
                    }
                    Effect::WriteCheckpoint(cp) => files.push(format!("checkpoint {}", cp.generation)),
                    Effect::Progress(p) => files.push(format!("progress {}", p.generation)),
                    _ => {}
                }
            }
            files
        };
        let ready = Event::Ready {
            sender: "a".into(),
            payload: ready("a"),
        };
        take(core.handle(ready, 0), &mut sent);
        // Answers every batch of the current round at `now`; what the
        // generation's close handed out.
        let mut close = |core: &mut Coordinator, now: u64| {
            let round = sent.front().expect("work to do").round;
            let mut files = Vec::new();
            while sent.front().is_some_and(|b| b.round == round) {
                let b = sent.pop_front().unwrap();
                let payload = results(&b, "a", evaluate_batch(core, &b));
                let event = Event::Results {
                    sender: "a".into(),
                    payload,
                };
                files.extend(take(core.handle(event, now), &mut sent));
            }
            files
        };
        // The first generation's checkpoint is due at once.
        assert_eq!(close(&mut core, 10), ["checkpoint 1", "progress 0"]);
        // The second closes 40 ms after it: held.
        assert!(close(&mut core, 50).is_empty());
        assert!(take(core.handle(Event::Tick, 109), &mut sent).is_empty());
        assert_eq!(
            take(core.handle(Event::Tick, 110), &mut sent),
            ["checkpoint 2", "progress 1"]
        );
        assert!(
            take(core.handle(Event::Tick, 400), &mut sent).is_empty(),
            "written once"
        );
    }

    #[test]
    fn only_workers_with_a_token_are_served_and_the_tables_stay_bounded() {
        let exp = tiny(6);
        let mut core = Coordinator::new(
            Engine::new(exp, "r"),
            Options {
                run: "r".into(),
                dispatch: DispatchParams::default(),
                first_batch: 0,
                elapsed_before: 0.0,
                checkpoint_ms: 0,
                limits: Limits {
                    max_workers: 100,
                    ..Limits::default()
                },
            },
        );
        core.start(0);
        // 10,000 ready messages with no token: a bounded number held, the
        // rest refused; none served, nothing sent.
        for k in 0..10_000 {
            let w = format!("fake{k}");
            let out = core.handle(
                Event::Ready {
                    sender: w.clone(),
                    payload: ready(&w),
                },
                1,
            );
            assert!(out.is_empty());
        }
        assert_eq!(core.workers(), 0);
        assert_eq!(core.held(), Limits::default().max_pending);
        assert_eq!(
            core.rejections()["no_token"],
            10_000 - Limits::default().max_pending as u64
        );
        // Held messages are forgotten after `pending_ms`.
        core.handle(Event::Tick, 1 + Limits::default().pending_ms);
        assert_eq!(core.held(), 0);
        // Tokens beyond the table's bound are refused and counted.
        for k in 0..150 {
            core.handle(
                Event::Token {
                    worker: format!("t{k}"),
                    present: true,
                },
                6000,
            );
        }
        assert_eq!(core.tokens(), 100);
        assert_eq!(core.rejections()["too_many_workers"], 50);
        // A worker with a token and a ready message is served at once.
        let out = core.handle(
            Event::Ready {
                sender: "t7".into(),
                payload: ready("t7"),
            },
            6001,
        );
        assert!(out
            .iter()
            .any(|e| matches!(e, Effect::SendBatch { worker, .. } if worker == "t7")));
        // A ready message before its token is served when the token comes
        // (a token gone frees a place in the table).
        core.handle(
            Event::Token {
                worker: "t0".into(),
                present: false,
            },
            6002,
        );
        core.handle(
            Event::Ready {
                sender: "late".into(),
                payload: ready("late"),
            },
            6003,
        );
        assert_eq!(core.workers(), 1);
        let out = core.handle(
            Event::Token {
                worker: "late".into(),
                present: true,
            },
            6004,
        );
        assert_eq!(core.workers(), 2);
        assert!(out
            .iter()
            .any(|e| matches!(e, Effect::SendBatch { worker, .. } if worker == "late")));
    }

    #[test]
    fn a_silent_worker_is_evicted_and_its_batches_go_to_another() {
        let exp = tiny(7);
        // Leases that never run out and no straggler copies: a silent
        // worker's batches can reach another worker only by its eviction.
        let mut core = Coordinator::new(
            Engine::new(exp, "r"),
            Options {
                run: "r".into(),
                dispatch: DispatchParams {
                    batch_size: 2,
                    lease_ms: u64::MAX / 4,
                    max_copies: 1,
                    ..DispatchParams::default()
                },
                first_batch: 0,
                elapsed_before: 0.0,
                checkpoint_ms: 0,
                limits: Limits::default(),
            },
        );
        core.start(0);
        let batches = |effects: &[Effect], to: &str| -> Vec<Batch> {
            effects
                .iter()
                .filter_map(|e| match e {
                    Effect::SendBatch { worker, bytes } if worker == to => match decode(bytes) {
                        Ok(Message::Batch(b)) => Some(b),
                        _ => None,
                    },
                    _ => None,
                })
                .collect()
        };
        for w in ["quiet", "chatty"] {
            core.handle(
                Event::Token {
                    worker: w.into(),
                    present: true,
                },
                0,
            );
        }
        let out = core.handle(
            Event::Ready {
                sender: "quiet".into(),
                payload: ready("quiet"),
            },
            0,
        );
        let quiets: Vec<u64> = batches(&out, "quiet").iter().map(|b| b.batch).collect();
        assert_eq!(quiets.len(), 2, "quiet holds two batches");
        // "chatty" answers everything it gets and says ready every half
        // second; "quiet" never speaks again, though it keeps its token.
        let silent = Limits::default().silent_ms;
        let mut inbox: VecDeque<Batch> = batches(
            &core.handle(
                Event::Ready {
                    sender: "chatty".into(),
                    payload: ready("chatty"),
                },
                0,
            ),
            "chatty",
        )
        .into();
        let (mut got, mut closed, mut t) = (Vec::new(), false, 0);
        while t <= silent + 1000 && !closed {
            t += 500;
            let mut out = core.handle(
                Event::Ready {
                    sender: "chatty".into(),
                    payload: ready("chatty"),
                },
                t,
            );
            out.extend(core.handle(Event::Tick, t));
            while let Some(b) = inbox.pop_front() {
                got.push(b.batch);
                let payload = results(&b, "chatty", evaluate_batch(&core, &b));
                out.extend(core.handle(
                    Event::Results {
                        sender: "chatty".into(),
                        payload,
                    },
                    t,
                ));
            }
            closed = out.iter().any(|e| matches!(e, Effect::Progress(_)));
            inbox.extend(batches(&out, "chatty"));
            if t < silent {
                assert!(!closed, "the generation cannot close while quiet holds its batches");
            }
        }
        assert!(closed, "after quiet's eviction the generation closes");
        assert!(
            quiets.iter().all(|b| got.contains(b)),
            "quiet's batches {quiets:?} went to chatty: {got:?}"
        );
        assert_eq!(core.workers(), 1, "quiet is no longer served");
        // Speaking again, it is served again.
        core.handle(
            Event::Ready {
                sender: "quiet".into(),
                payload: ready("quiet"),
            },
            t + 1,
        );
        assert_eq!(core.workers(), 2);
    }

    #[test]
    fn a_finished_run_says_so_at_once() {
        let exp = tiny(3);
        let mut e = Engine::new(exp.clone(), "r");
        run_local(&mut e, 1, |_, _| {}).unwrap();
        let mut core = Coordinator::new(
            e,
            Options {
                run: "r".into(),
                dispatch: DispatchParams::default(),
                first_batch: 0,
                elapsed_before: 0.0,
                checkpoint_ms: 0,
                limits: Limits::default(),
            },
        );
        let out = core.start(0);
        assert!(matches!(&out[..], [Effect::Finished(s)] if **s == reference(&exp)));
        assert!(core.handle(Event::Tick, 1).is_empty());
    }
}
