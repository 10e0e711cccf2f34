//! Dispatch bookkeeping: which genome batches are queued, leased to which
//! worker, done; worker credits; straggler copies; duplicate and stale
//! results. A plain state machine driven by events and a time passed in
//! (milliseconds), so leases expiring, workers leaving mid-batch and
//! duplicate results are unit tests without a network or a clock.
//!
//! One generation at a time: [`Dispatch::start_generation`] splits the
//! genomes into batches; [`Dispatch::assign`] hands batches to workers with
//! credit; [`Dispatch::complete`] takes a result (the first result of a batch
//! wins, later ones are counted and dropped); [`Dispatch::tick`] requeues
//! batches whose lease ran out; [`Dispatch::worker_left`] requeues a lost
//! worker's batches. Near the end of a generation, idle workers get copies
//! of batches still in flight.
//!
//! Spot checks: a fraction of accepted genomes (chosen by a hash of stage,
//! generation and index, so the choice never depends on timing) is sent
//! again, alone, to a worker other than the one that reported it. Agreement
//! to the bit settles the check. A disagreement is handed to the caller
//! ([`Outcome::CheckFailed`]), which evaluates the genome itself and calls
//! [`Dispatch::resolve`]: every worker whose value differs from the truth is
//! excluded for the rest of the run, and the batches of this generation it
//! reported are done again. A generation is over when its batches are done
//! and its checks settled ([`Dispatch::settled`]); a check that no other
//! worker is there to run is skipped and counted.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use cambrain_protocol::Round;

/// Dispatch settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DispatchParams {
    /// Genomes per batch. Default 4.
    pub batch_size: usize,
    /// How long a worker may hold a batch before it is sent elsewhere (ms).
    /// Default 30 000.
    pub lease_ms: u64,
    /// Copies of a straggling batch allowed in flight at once. Default 2.
    pub max_copies: usize,
    /// Fraction of genomes evaluated a second time on another worker.
    /// Default 0 here; `cambrain` runs with 0.05.
    pub spot_check: f64,
    /// The key of the spot-check choice: which genomes are checked is a
    /// keyed hash of (key, stage, generation, genome), so a worker cannot
    /// tell which of its answers will be checked. The service draws it at
    /// random when it starts; the choice never changes a result.
    pub check_key: [u8; 32],
}

impl Default for DispatchParams {
    fn default() -> Self {
        Self {
            batch_size: 4,
            lease_ms: 30_000,
            max_copies: 2,
            spot_check: 0.0,
            check_key: [0; 32],
        }
    }
}

/// A batch to send: its id and the genome indices it holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Assignment {
    /// The worker to send it to.
    pub worker: String,
    /// The batch id.
    pub batch: u64,
    /// Genome indices, in order.
    pub genomes: Vec<u32>,
}

/// What a result turned out to be.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The first result for this batch: its fitness values are now recorded.
    Accepted,
    /// The batch was already done (a straggler copy, or a resend): dropped.
    Duplicate,
    /// A batch of an earlier generation (a straggler copy answered late):
    /// dropped, and not an error.
    Stale,
    /// Not a batch this dispatcher ever made: dropped.
    Unknown,
    /// The fitness list does not match the batch's genomes: dropped.
    Mismatch(String),
    /// A spot check agreed with the first value.
    CheckPassed,
    /// A spot check disagreed: the caller evaluates the genome and calls
    /// [`Dispatch::resolve`] with the check id.
    CheckFailed(CheckFailure),
    /// From a worker excluded by a failed spot check: dropped.
    Excluded,
    /// The batch or check was never sent to this worker: dropped, and it
    /// changes nothing.
    NotSent,
}

/// Two workers gave different fitness for one genome.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckFailure {
    /// The check's id (pass it to [`Dispatch::resolve`]).
    pub check: u64,
    /// The genome index.
    pub genome: u32,
    /// The worker whose result was accepted first, and its value.
    pub first: (String, f64),
    /// The worker that ran the check, and its value.
    pub second: (String, f64),
}

/// What [`Dispatch::resolve`] decided.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Resolution {
    /// Workers excluded from the run.
    pub excluded: Vec<String>,
    /// Genomes whose recorded fitness came from an excluded worker: forget
    /// them, they are being evaluated again.
    pub redo: Vec<u32>,
}

#[derive(Clone, Debug)]
struct Check {
    genome: u32,
    first_worker: String,
    value: f64,
    /// The first worker's trial scores (compared too: a worker that kept a
    /// genome's mean but moved its trial scores about would steer lexicase
    /// selection unseen).
    trials: Vec<f64>,
    /// Who ran it, once it came back with a different value or trials.
    failed_by: Option<(String, f64)>,
    /// The trial scores that worker reported.
    failed_trials: Vec<f64>,
}

/// Whether two lists of values are the same to the bit.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[derive(Clone, Debug)]
struct Worker {
    capacity: usize,
    /// Batches it holds, with their lease deadlines.
    holding: BTreeMap<u64, u64>,
}

/// The dispatch state of one generation.
#[derive(Clone, Debug, Default)]
pub struct Dispatch {
    params: DispatchParams,
    generation: Option<Round>,
    batches: BTreeMap<u64, Vec<u32>>,
    queue: VecDeque<u64>,
    done: BTreeSet<u64>,
    workers: BTreeMap<String, Worker>,
    next_id: u64,
    /// The first batch id of the current generation.
    first_id: u64,
    /// Results refused over the run, by reason (`not_sent`, `non_finite`,
    /// `wrong_genomes`, `unknown_batch`, `excluded_worker`): input that was
    /// wrong, not the late copies a healthy run makes.
    pub rejected: BTreeMap<&'static str, u64>,
    /// Late copies of batches already done, from workers they were sent to
    /// (a batch goes to a second worker when the first is slow): normal.
    pub duplicates: u64,
    /// Which worker's result was accepted for each done batch.
    accepted_from: BTreeMap<u64, String>,
    /// Every worker each batch or check of this generation was sent to: a
    /// result counts only from one of them.
    sent_to: BTreeMap<u64, BTreeSet<String>>,
    checks: BTreeMap<u64, Check>,
    check_queue: VecDeque<u64>,
    /// The workers whose result for a batch or check of this generation
    /// was refused (not finite, trial scores that do not fit, the wrong
    /// genomes): it goes to another worker, so one that keeps answering
    /// so cannot hold it for ever (with `max_copies = 1` nothing else
    /// would ever end the generation). Once every worker is in, the list is
    /// cleared and each may try again: a forger refusing an honest
    /// worker's results under its name must not leave a batch to nobody.
    refused: BTreeMap<u64, BTreeSet<String>>,
    excluded: BTreeSet<String>,
    /// Spot checks run and agreed, over the run.
    pub checks_passed: u64,
    /// Spot checks that disagreed, over the run.
    pub checks_failed: u64,
    /// Spot checks skipped for want of a second worker, over the run.
    pub checks_skipped: u64,
}

impl Dispatch {
    /// A dispatcher with `params`, no workers and no generation.
    pub fn new(params: DispatchParams) -> Self {
        Self {
            params,
            ..Self::default()
        }
    }

    /// As [`Dispatch::new`], its batch ids starting at `first`: a resumed
    /// coordinator starts above every id an earlier process used, so a
    /// straggler of that process cannot pass for one of its batches.
    pub fn starting_at(params: DispatchParams, first: u64) -> Self {
        Self {
            params,
            next_id: first,
            first_id: first,
            ..Self::default()
        }
    }

    /// Results refused over the run, all reasons together.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.values().sum()
    }

    fn reject(&mut self, reason: &'static str) {
        *self.rejected.entry(reason).or_default() += 1;
    }

    /// Starts `round` with genomes `0..count`. Batch ids keep counting
    /// across generations, so a late result of an old generation is
    /// recognised as unknown.
    pub fn start_generation(&mut self, round: Round, count: usize) {
        self.start_with(round, &(0..count as u32).collect::<Vec<_>>());
    }

    /// As [`Dispatch::start_generation`], with the genome indices still to do.
    pub fn start_with(&mut self, round: Round, genomes: &[u32]) {
        self.generation = Some(round);
        self.batches.clear();
        self.queue.clear();
        self.done.clear();
        self.accepted_from.clear();
        self.sent_to.clear();
        self.checks.clear();
        self.check_queue.clear();
        self.refused.clear();
        for w in self.workers.values_mut() {
            w.holding.clear();
        }
        self.first_id = self.next_id;
        let size = self.params.batch_size.max(1);
        for chunk in genomes.chunks(size) {
            let id = self.next_id;
            self.next_id += 1;
            self.batches.insert(id, chunk.to_vec());
            self.queue.push_back(id);
        }
    }

    /// A worker said it is ready with room for `capacity` batches. An
    /// excluded worker stays out.
    pub fn worker_ready(&mut self, id: &str, capacity: usize) {
        if self.excluded.contains(id) {
            return;
        }
        let w = self.workers.entry(id.to_string()).or_insert(Worker {
            capacity,
            holding: BTreeMap::new(),
        });
        w.capacity = capacity.max(1);
    }

    /// A worker is gone: its batches go back to the front of the queue.
    pub fn worker_left(&mut self, id: &str) {
        if let Some(w) = self.workers.remove(id) {
            for b in w.holding.keys().rev() {
                self.requeue_front(*b);
            }
        }
    }

    /// Workers that said ready and have not left.
    pub fn workers(&self) -> usize {
        self.workers.len()
    }

    fn in_flight(&self, batch: u64) -> usize {
        self.workers.values().filter(|w| w.holding.contains_key(&batch)).count()
    }

    /// `worker`'s result for `batch` (of this generation) was refused: the
    /// batch goes out again, to another worker first.
    fn refuse(&mut self, worker: &str, batch: u64) {
        self.refused.entry(batch).or_default().insert(worker.to_string());
        if self.all_refused(batch) {
            self.refused.remove(&batch);
        }
        self.requeue_front(batch);
    }

    /// Whether every worker still here that could take batch or check `b`
    /// had its result for it refused. A check never goes to the worker whose
    /// value it checks, so that one does not count: left out, a check
    /// refused once at the only other worker would go to nobody, and the
    /// generation would never settle (CI saw a run hang so).
    fn all_refused(&self, b: u64) -> bool {
        let Some(r) = self.refused.get(&b) else {
            return false;
        };
        let first = self.checks.get(&b).map(|c| c.first_worker.as_str());
        self.workers
            .keys()
            .filter(|w| Some(w.as_str()) != first)
            .all(|w| r.contains(w))
    }

    /// Whether `worker` may be given batch or check `b` (see `refused`): yes
    /// too once every worker still here that could take it is among those
    /// refused (the others left or were excluded since).
    fn may_take(&self, worker: &str, b: u64) -> bool {
        match self.refused.get(&b) {
            None => true,
            Some(r) => !r.contains(worker) || self.all_refused(b),
        }
    }

    /// The first queued batch `worker` may take, out of the queue.
    fn take_queued_for(&mut self, worker: &str) -> Option<u64> {
        if self.refused.is_empty() {
            return self.queue.pop_front();
        }
        let pos = self.queue.iter().position(|&b| self.may_take(worker, b))?;
        self.queue.remove(pos)
    }

    fn requeue_front(&mut self, batch: u64) {
        if let Some(c) = self.checks.get(&batch) {
            if c.failed_by.is_none() && !self.check_queue.contains(&batch) && self.in_flight(batch) == 0 {
                self.check_queue.push_front(batch);
            }
            return;
        }
        if !self.done.contains(&batch) && !self.queue.contains(&batch) && self.in_flight(batch) == 0 {
            self.queue.push_front(batch);
        }
    }

    /// Hands out batches to workers with free credit, at time `now`: queued
    /// batches first, then (when the queue is empty) copies of batches still
    /// in flight elsewhere, newest first, up to `max_copies` each.
    pub fn assign(&mut self, now: u64) -> Vec<Assignment> {
        let mut out = Vec::new();
        // The batches that may still be copied to an idle worker (in flight,
        // not done, fewer than `max_copies` copies out), with their copies,
        // kept up to date as batches go out. Built only once the queue runs
        // dry. At the end of a generation, with every batch at its copies,
        // it is empty, and nothing can be given: every result then frees a
        // worker, and listing the free ones for nothing cost a quarter of
        // the coordinator's decisions with 64 workers.
        let mut flight: Option<BTreeMap<u64, usize>> = None;
        if self.queue.is_empty() && self.check_queue.is_empty() {
            let f = self.copyable();
            if f.is_empty() {
                return out;
            }
            flight = Some(f);
        }
        // Only workers with free credit (after a result, usually one).
        let ids: Vec<String> = self
            .workers
            .iter()
            .filter(|(_, w)| w.holding.len() < w.capacity)
            .map(|(id, _)| id.clone())
            .collect();
        if ids.is_empty() {
            return out;
        }
        // (Counting holders of every batch for every idle worker once cost
        // more than the rest of the coordinator with 64 workers.)
        let mut progress = true;
        while progress {
            progress = false;
            for id in &ids {
                let free = {
                    let w = &self.workers[id];
                    w.holding.len() < w.capacity
                };
                if !free {
                    continue;
                }
                let pick = match self.take_check_for(id) {
                    Some(c) => Some(c),
                    None => match self.take_queued_for(id) {
                        Some(b) => Some(b),
                        None => {
                            let f = flight.get_or_insert_with(|| self.copyable());
                            if f.is_empty() {
                                None
                            } else {
                                self.straggler_for(id, f)
                            }
                        }
                    },
                };
                if let Some(b) = pick {
                    let w = self.workers.get_mut(id).expect("listed above");
                    w.holding.insert(b, now + self.params.lease_ms);
                    self.sent_to.entry(b).or_default().insert(id.clone());
                    if let Some(f) = flight.as_mut() {
                        if let Some(n) = f.get_mut(&b) {
                            *n += 1;
                            if *n >= self.params.max_copies {
                                f.remove(&b);
                            }
                        }
                    }
                    let genomes = match self.checks.get(&b) {
                        Some(c) => vec![c.genome],
                        None => self.batches[&b].clone(),
                    };
                    out.push(Assignment {
                        worker: id.clone(),
                        batch: b,
                        genomes,
                    });
                    progress = true;
                }
            }
        }
        out
    }

    /// The first queued check that `worker` did not report the value of.
    fn take_check_for(&mut self, worker: &str) -> Option<u64> {
        let pos = self
            .check_queue
            .iter()
            .position(|&c| self.checks[&c].first_worker != worker && self.may_take(worker, c))?;
        self.check_queue.remove(pos)
    }

    /// Whether genome `index` of the current generation is spot-checked.
    fn checked(&self, index: u32) -> bool {
        use sha2::{Digest, Sha256};
        let f = self.params.spot_check;
        if f <= 0.0 {
            return false;
        }
        let round = self.generation.unwrap_or_default();
        let mut h = Sha256::new();
        h.update(self.params.check_key);
        h.update(round.stage.to_le_bytes());
        h.update(round.generation.to_le_bytes());
        h.update(index.to_le_bytes());
        let d = h.finalize();
        let z = u64::from_le_bytes(d[..8].try_into().expect("8 bytes"));
        (z >> 11) as f64 / (1u64 << 53) as f64 <= f
    }

    /// The batches of this generation in flight, not done, with fewer than
    /// `max_copies` copies out: their copies.
    fn copyable(&self) -> BTreeMap<u64, usize> {
        // Sorted and counted in a plain list, then looked up once a batch:
        // this runs for every result at a generation's end, and a map
        // entry per holding cost 60,000 instructions a call with 64
        // workers.
        let mut held: Vec<u64> = self.workers.values().flat_map(|w| w.holding.keys().copied()).collect();
        held.sort_unstable();
        let mut f = Vec::new();
        for run in held.chunk_by(|a, b| a == b) {
            let b = run[0];
            if run.len() < self.params.max_copies && self.batches.contains_key(&b) && !self.done.contains(&b) {
                f.push((b, run.len()));
            }
        }
        f.into_iter().collect()
    }

    /// The newest batch of `copyable` that `worker` does not hold. Batches
    /// go out in id order, and a worker evaluates them in the order they
    /// came, so the newest is the likeliest to be queued behind another at
    /// its holder: a copy of it can finish a generation a batch sooner,
    /// where a copy of a batch its holder is evaluating finishes with it.
    /// (Against oldest first, `cambrain bench --only two-workers`, 12
    /// rounds alternating: faster in 9, median 1.02; a small gain.)
    fn straggler_for(&self, worker: &str, copyable: &BTreeMap<u64, usize>) -> Option<u64> {
        let holding = &self.workers[worker].holding;
        copyable
            .keys()
            .rev()
            .find(|&&b| !holding.contains_key(&b) && self.may_take(worker, b))
            .copied()
    }

    /// Takes the result of `batch` from `worker`: `(genome index, fitness)`,
    /// with no trial scores (see [`Dispatch::complete_trials`]).
    pub fn complete(&mut self, worker: &str, batch: u64, fitness: &[(u32, f64)]) -> Outcome {
        self.complete_trials(worker, batch, fitness, &[], 0)
    }

    /// Takes the result of `batch` from `worker`: `(genome index, fitness)`,
    /// and `per` trial scores a genome in `trials` (genome after genome),
    /// whose mean must be the genome's fitness to the bit. A result whose
    /// trial scores do not fit is refused (`trials_mismatch`) and its batch
    /// goes out again; a spot check compares the trial scores as well as
    /// the fitness.
    pub fn complete_trials(
        &mut self,
        worker: &str,
        batch: u64,
        fitness: &[(u32, f64)],
        trials: &[f64],
        per: usize,
    ) -> Outcome {
        if self.excluded.contains(worker) {
            self.reject("excluded_worker");
            return Outcome::Excluded;
        }
        let current = self.batches.contains_key(&batch) || self.checks.contains_key(&batch);
        if current && !self.sent_to.get(&batch).is_some_and(|w| w.contains(worker)) {
            // Not sent to this worker: whoever it is, it cannot complete it.
            self.reject("not_sent");
            return Outcome::NotSent;
        }
        if let Some(w) = self.workers.get_mut(worker) {
            w.holding.remove(&batch);
        }
        if let Some(&(i, f)) = fitness.iter().find(|(_, f)| !f.is_finite()) {
            self.reject("non_finite");
            let why = format!("batch {batch}: genome {i} has fitness {f}, not a finite number");
            // Only a batch or check of this generation goes out again (a
            // stale or unknown id is just dropped).
            if current && !self.done.contains(&batch) {
                self.refuse(worker, batch);
            }
            return Outcome::Mismatch(why);
        }
        if let Some(why) = trials_misfit(fitness, trials, per) {
            self.reject("trials_mismatch");
            let why = format!("batch {batch}: {why}");
            if current && !self.done.contains(&batch) {
                self.refuse(worker, batch);
            }
            return Outcome::Mismatch(why);
        }
        if let Some(c) = self.checks.get_mut(&batch) {
            let ok = fitness.len() == 1 && fitness[0].0 == c.genome;
            if !ok {
                *self.rejected.entry("wrong_genomes").or_default() += 1;
                let why = format!("check {batch} is of genome {}, the result names {fitness:?}", c.genome);
                self.refuse(worker, batch);
                return Outcome::Mismatch(why);
            }
            if c.failed_by.is_some() {
                self.duplicates += 1;
                return Outcome::Duplicate;
            }
            let v = fitness[0].1;
            if v.to_bits() == c.value.to_bits() && same_bits(trials, &c.trials) {
                self.checks.remove(&batch);
                self.check_queue.retain(|b| *b != batch);
                self.checks_passed += 1;
                return Outcome::CheckPassed;
            }
            c.failed_by = Some((worker.to_string(), v));
            c.failed_trials = trials.to_vec();
            self.checks_failed += 1;
            let failure = CheckFailure {
                check: batch,
                genome: c.genome,
                first: (c.first_worker.clone(), c.value),
                second: (worker.to_string(), v),
            };
            for w in self.workers.values_mut() {
                w.holding.remove(&batch);
            }
            return Outcome::CheckFailed(failure);
        }
        let Some(genomes) = self.batches.get(&batch) else {
            if batch < self.first_id {
                return Outcome::Stale;
            }
            self.reject("unknown_batch");
            return Outcome::Unknown;
        };
        if self.done.contains(&batch) {
            self.duplicates += 1;
            return Outcome::Duplicate;
        }
        let indices: Vec<u32> = fitness.iter().map(|f| f.0).collect();
        if &indices != genomes {
            *self.rejected.entry("wrong_genomes").or_default() += 1;
            let why = format!("batch {batch} holds genomes {genomes:?}, the result names {indices:?}");
            self.refuse(worker, batch);
            return Outcome::Mismatch(why);
        }
        self.done.insert(batch);
        self.queue.retain(|b| *b != batch);
        for w in self.workers.values_mut() {
            w.holding.remove(&batch);
        }
        // The values themselves are the caller's to record (the engine holds
        // fitness); a check keeps the one value it compares against.
        for (k, &(i, f)) in fitness.iter().enumerate() {
            if self.checked(i) {
                let id = self.next_id;
                self.next_id += 1;
                self.checks.insert(
                    id,
                    Check {
                        genome: i,
                        first_worker: worker.to_string(),
                        value: f,
                        trials: trials[k * per..(k + 1) * per].to_vec(),
                        failed_by: None,
                        failed_trials: Vec::new(),
                    },
                );
                self.check_queue.push_back(id);
            }
        }
        self.accepted_from.insert(batch, worker.to_string());
        Outcome::Accepted
    }

    /// Settles a failed check with the true fitness: workers that reported
    /// anything else are excluded, and what they reported in this generation
    /// is done again.
    pub fn resolve(&mut self, check: u64, truth: f64) -> Resolution {
        self.resolve_trials(check, truth, &[])
    }

    /// [`Dispatch::resolve`] with the truth's trial scores: a worker whose
    /// fitness or trial scores differ from them is excluded.
    pub fn resolve_trials(&mut self, check: u64, truth: f64, truth_trials: &[f64]) -> Resolution {
        let mut res = Resolution::default();
        let Some(c) = self.checks.remove(&check) else {
            return res;
        };
        self.check_queue.retain(|b| *b != check);
        let mut liars = Vec::new();
        if c.value.to_bits() != truth.to_bits() || !same_bits(&c.trials, truth_trials) {
            liars.push(c.first_worker.clone());
        }
        if let Some((w, v)) = &c.failed_by {
            if v.to_bits() != truth.to_bits() || !same_bits(&c.failed_trials, truth_trials) {
                liars.push(w.clone());
            }
        }
        for liar in liars {
            if !self.excluded.insert(liar.clone()) {
                continue;
            }
            res.excluded.push(liar.clone());
            if let Some(w) = self.workers.remove(&liar) {
                for b in w.holding.keys().rev() {
                    self.requeue_front(*b);
                }
            }
            // Its accepted batches of this generation are done again.
            let theirs: Vec<u64> = self
                .accepted_from
                .iter()
                .filter(|(_, w)| **w == liar)
                .map(|(b, _)| *b)
                .collect();
            for b in theirs.into_iter().rev() {
                self.accepted_from.remove(&b);
                self.done.remove(&b);
                res.redo.extend(&self.batches[&b]);
                self.requeue_front(b);
            }
            // Checks of its values are moot now.
            let moot: Vec<u64> = self
                .checks
                .iter()
                .filter(|(_, k)| k.first_worker == liar)
                .map(|(id, _)| *id)
                .collect();
            for id in moot {
                self.checks.remove(&id);
                self.check_queue.retain(|b| *b != id);
            }
        }
        res.redo.sort_unstable();
        res
    }

    /// Whether the generation's checks are all settled. Checks that no worker
    /// but the first one could run are skipped (and counted) once every batch
    /// is done; a failed check waits for [`Dispatch::resolve`].
    pub fn settled(&mut self) -> bool {
        if !self.finished() {
            return false;
        }
        let orphans: Vec<u64> = self
            .check_queue
            .iter()
            .copied()
            .filter(|c| !self.workers.keys().any(|w| *w != self.checks[c].first_worker))
            .collect();
        for c in orphans {
            self.checks.remove(&c);
            self.check_queue.retain(|b| *b != c);
            self.checks_skipped += 1;
        }
        self.checks.is_empty()
    }

    /// Workers excluded by failed spot checks.
    pub fn excluded(&self) -> &BTreeSet<String> {
        &self.excluded
    }

    /// Requeues batches whose lease ran out by `now` (their workers keep the
    /// credit back); returns the ids requeued.
    pub fn tick(&mut self, now: u64) -> Vec<u64> {
        let mut expired = Vec::new();
        for w in self.workers.values_mut() {
            let late: Vec<u64> = w.holding.iter().filter(|(_, &d)| d <= now).map(|(&b, _)| b).collect();
            for b in late {
                w.holding.remove(&b);
                expired.push(b);
            }
        }
        for &b in expired.iter().rev() {
            self.requeue_front(b);
        }
        expired
    }

    /// Whether every batch of the generation is done.
    pub fn finished(&self) -> bool {
        self.generation.is_some() && self.done.len() == self.batches.len()
    }

    /// Drops a check that cannot be settled (the coordinator's own
    /// evaluation failed): counted as skipped, and the generation goes on.
    pub fn skip_check(&mut self, check: u64) {
        if self.checks.remove(&check).is_some() {
            self.check_queue.retain(|b| *b != check);
            self.checks_skipped += 1;
        }
    }
}

/// Why `per` trial scores a genome in `trials` do not fit `fitness`, if
/// they do not: too many or too few in all, or a genome's that
/// [`cambrain_eval::trials_misfit`] refuses.
fn trials_misfit(fitness: &[(u32, f64)], trials: &[f64], per: usize) -> Option<String> {
    if trials.len() != fitness.len() * per {
        return Some(format!(
            "{} trial scores for {} genomes of {per} trials",
            trials.len(),
            fitness.len()
        ));
    }
    if per == 0 {
        return None;
    }
    fitness
        .iter()
        .zip(trials.chunks_exact(per))
        .find_map(|(&(i, f), scores)| {
            cambrain_eval::trials_misfit(f, scores, per).map(|why| format!("genome {i}: {why}"))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fit(genomes: &[u32]) -> Vec<(u32, f64)> {
        genomes.iter().map(|&i| (i, i as f64 / 10.0)).collect()
    }

    fn run_all(d: &mut Dispatch, now: u64) {
        run_into(d, now, &mut BTreeMap::new());
    }

    /// As `run_all`, recording accepted values in `got` (as the engine
    /// would).
    fn run_into(d: &mut Dispatch, now: u64, got: &mut BTreeMap<u32, f64>) {
        for a in d.assign(now) {
            let vals = fit(&a.genomes);
            assert_eq!(d.complete(&a.worker, a.batch, &vals), Outcome::Accepted);
            got.extend(vals);
        }
    }

    fn values(got: &BTreeMap<u32, f64>) -> Vec<f64> {
        got.values().copied().collect()
    }

    /// A dispatcher with batches of `batch_size` (other settings default),
    /// at generation 0 of stage 0 with `genomes` genomes.
    fn generation_zero(batch_size: usize, genomes: usize) -> Dispatch {
        generation_zero_with(
            DispatchParams {
                batch_size,
                ..Default::default()
            },
            genomes,
        )
    }

    /// As `generation_zero`, with `params`.
    fn generation_zero_with(params: DispatchParams, genomes: usize) -> Dispatch {
        let mut d = Dispatch::new(params);
        d.start_generation(
            Round {
                stage: 0,
                generation: 0,
            },
            genomes,
        );
        d
    }

    /// A worker whose every answer is refused (not finite, the wrong
    /// genomes, trial scores that do not fit) is not given a batch it
    /// spoiled again while another worker can take it: the honest worker
    /// does them all, and the generation ends with no straggler copies to
    /// end it. (Each spoiled batch used to go straight back to the spoiler,
    /// for ever.)
    #[test]
    fn a_worker_whose_answers_are_all_refused_cannot_hold_a_generation() {
        for spoil in ["non_finite", "wrong_genomes", "trials_mismatch"] {
            let mut d = generation_zero_with(
                DispatchParams {
                    batch_size: 2,
                    max_copies: 1,
                    ..Default::default()
                },
                8,
            );
            // "a" comes first, so it is offered every free batch first.
            d.worker_ready("a", 1);
            d.worker_ready("b", 1);
            let (mut at_b, mut got, mut spoiled) = (VecDeque::new(), BTreeMap::new(), 0);
            let mut step = 0;
            while !d.finished() && step < 100 {
                let mut out: VecDeque<Assignment> = d.assign(step).into();
                // The spoiler answers at once, the honest worker a batch a step.
                while let Some(a) = out.pop_front() {
                    if a.worker == "b" {
                        at_b.push_back(a);
                        continue;
                    }
                    let outcome = match spoil {
                        "non_finite" => d.complete("a", a.batch, &[(a.genomes[0], f64::NAN)]),
                        "wrong_genomes" => d.complete("a", a.batch, &[(9999, 0.5)]),
                        _ => {
                            let f: Vec<(u32, f64)> = a.genomes.iter().map(|&i| (i, 0.5)).collect();
                            d.complete_trials("a", a.batch, &f, &vec![0.75; f.len()], 1)
                        }
                    };
                    assert!(matches!(outcome, Outcome::Mismatch(_)), "{spoil}: {outcome:?}");
                    spoiled += 1;
                    assert!(spoiled <= 4, "{spoil}: the spoiler is offered a batch it spoiled again");
                    out.extend(d.assign(step));
                }
                if let Some(a) = at_b.pop_front() {
                    let vals = fit(&a.genomes);
                    assert_eq!(d.complete("b", a.batch, &vals), Outcome::Accepted);
                    got.extend(vals);
                }
                step += 1;
            }
            assert!(d.finished(), "{spoil}: the generation ended");
            assert_eq!(values(&got), (0..8).map(|i| i as f64 / 10.0).collect::<Vec<_>>());
            assert_eq!(
                d.rejected[spoil], spoiled,
                "{spoil}: every refusal counted by its reason"
            );
        }
        // Alone, a worker is offered again what it spoiled: the batch is
        // never left to nobody (its refusals may have been forged). So too
        // once the other workers have left.
        for others in [&[][..], &["b"]] {
            let mut d = generation_zero(2, 2);
            d.worker_ready("a", 1);
            let a = d.assign(0).remove(0);
            for o in others {
                d.worker_ready(o, 1);
            }
            let nan = d.complete("a", a.batch, &[(0, f64::NAN)]);
            assert!(matches!(nan, Outcome::Mismatch(_)));
            for o in others {
                d.worker_left(o);
            }
            let again = d.assign(1);
            assert_eq!((again.len(), again[0].batch), (1, a.batch), "{others:?}");
            assert_eq!(d.complete("a", a.batch, &fit(&a.genomes)), Outcome::Accepted);
            assert!(d.finished());
        }
    }

    #[test]
    fn credits_limit_batches_in_flight() {
        let mut d = generation_zero(2, 10);
        d.worker_ready("a", 2);
        d.worker_ready("b", 1);
        let first = d.assign(0);
        assert_eq!(first.iter().filter(|a| a.worker == "a").count(), 2);
        assert_eq!(first.iter().filter(|a| a.worker == "b").count(), 1);
        assert!(d.assign(0).is_empty(), "no credit left");
        let a0 = &first[0];
        d.complete(&a0.worker, a0.batch, &fit(&a0.genomes));
        assert_eq!(d.assign(1).len(), 1, "one credit came back");
    }

    #[test]
    fn only_a_worker_a_batch_was_sent_to_can_complete_it_and_only_with_finite_values() {
        let mut d = generation_zero(2, 4);
        d.worker_ready("a", 1);
        d.worker_ready("b", 1);
        let sent = d.assign(0);
        let (to_a, to_b) = (&sent[0], &sent[1]);
        assert_eq!((to_a.worker.as_str(), to_b.worker.as_str()), ("a", "b"));
        // b answers a's batch, and a stranger answers b's: both refused,
        // nothing recorded, a and b still hold their batches.
        assert_eq!(d.complete("b", to_a.batch, &fit(&to_a.genomes)), Outcome::NotSent);
        assert_eq!(d.complete("mallory", to_b.batch, &fit(&to_b.genomes)), Outcome::NotSent);
        assert_eq!(d.rejected_total(), 2);
        assert!(!d.finished());
        // Non-finite fitness from the right worker: refused, and the batch
        // is sent again.
        let nan: Vec<(u32, f64)> = to_a.genomes.iter().map(|&i| (i, f64::NAN)).collect();
        assert!(matches!(d.complete("a", to_a.batch, &nan), Outcome::Mismatch(w) if w.contains("finite")));
        let inf: Vec<(u32, f64)> = to_b.genomes.iter().map(|&i| (i, f64::INFINITY)).collect();
        assert!(matches!(d.complete("b", to_b.batch, &inf), Outcome::Mismatch(_)));
        assert_eq!(d.rejected_total(), 4);
        // NaN for a batch of no generation, or of an earlier one, is dropped
        // and sends nothing out.
        assert!(matches!(
            d.complete("a", 1 << 40, &[(0, f64::NAN)]),
            Outcome::Mismatch(_)
        ));
        let mut got = BTreeMap::new();
        run_into(&mut d, 1, &mut got);
        assert!(d.finished());
        assert_eq!(values(&got), vec![0.0, 0.1, 0.2, 0.3]);
        d.start_generation(
            Round {
                stage: 0,
                generation: 1,
            },
            2,
        );
        assert!(matches!(d.complete("a", to_a.batch, &nan), Outcome::Mismatch(_)));
        let out = d.assign(2);
        assert!(!out.is_empty() && out.iter().all(|a| a.batch != to_a.batch), "{out:?}");
    }

    #[test]
    fn a_generation_finishes_with_every_fitness_in_order() {
        let mut d = Dispatch::new(DispatchParams {
            batch_size: 3,
            ..Default::default()
        });
        d.worker_ready("a", 4);
        d.start_generation(
            Round {
                stage: 0,
                generation: 0,
            },
            10,
        );
        let mut got = BTreeMap::new();
        run_into(&mut d, 0, &mut got);
        assert!(d.finished());
        assert_eq!(values(&got), (0..10).map(|i| i as f64 / 10.0).collect::<Vec<_>>());
    }

    #[test]
    fn a_worker_that_leaves_loses_nothing() {
        let mut d = generation_zero(2, 8);
        d.worker_ready("a", 2);
        d.worker_ready("b", 2);
        let sent = d.assign(0);
        let held_by_b: Vec<u64> = sent.iter().filter(|a| a.worker == "b").map(|a| a.batch).collect();
        d.worker_left("b");
        // "a" finishes its own and then gets b's batches.
        for a in sent.iter().filter(|a| a.worker == "a") {
            d.complete("a", a.batch, &fit(&a.genomes));
        }
        let again = d.assign(1);
        assert!(
            held_by_b.iter().all(|b| again.iter().any(|a| a.batch == *b)),
            "{again:?}"
        );
        for a in &again {
            d.complete("a", a.batch, &fit(&a.genomes));
        }
        assert!(d.finished());
    }

    #[test]
    fn expired_leases_are_sent_again() {
        let mut d = generation_zero_with(
            DispatchParams {
                batch_size: 5,
                lease_ms: 100,
                max_copies: 1,
                ..Default::default()
            },
            5,
        );
        d.worker_ready("slow", 1);
        let a = d.assign(0).remove(0);
        assert!(d.tick(99).is_empty());
        assert_eq!(d.tick(100), vec![a.batch]);
        d.worker_ready("fast", 1);
        let b = d.assign(100);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].batch, a.batch);
    }

    #[test]
    fn stragglers_are_copied_and_the_first_result_wins() {
        let mut d = generation_zero(2, 4);
        d.worker_ready("a", 1);
        d.worker_ready("b", 1);
        let sent = d.assign(0);
        let (on_a, on_b) = (
            sent.iter().find(|x| x.worker == "a").unwrap().clone(),
            sent.iter().find(|x| x.worker == "b").unwrap().clone(),
        );
        d.complete("a", on_a.batch, &fit(&on_a.genomes));
        // Queue empty, "b" still busy: "a" gets a copy of b's batch.
        let copy = d.assign(1);
        assert_eq!(
            copy,
            vec![Assignment {
                worker: "a".into(),
                batch: on_b.batch,
                genomes: on_b.genomes.clone()
            }]
        );
        assert_eq!(d.complete("a", on_b.batch, &fit(&on_b.genomes)), Outcome::Accepted);
        assert_eq!(d.complete("b", on_b.batch, &fit(&on_b.genomes)), Outcome::Duplicate);
        assert!(d.finished());
        assert_eq!(
            (d.rejected_total(), d.duplicates),
            (0, 1),
            "a late copy is not an error"
        );
    }

    #[test]
    fn the_newest_batch_in_flight_is_copied_first() {
        let mut d = generation_zero(2, 6);
        // "a" takes the first two batches (one evaluating, one queued
        // behind it), "b" the third.
        d.worker_ready("a", 2);
        let to_a = d.assign(0);
        d.worker_ready("b", 1);
        let to_b = d.assign(0);
        assert_eq!((to_a.len(), to_b.len()), (2, 1));
        d.complete("b", to_b[0].batch, &fit(&to_b[0].genomes));
        // "b" gets a copy of the batch queued at "a", not of the one "a" is on.
        let copy = d.assign(1);
        assert_eq!(copy.len(), 1);
        assert_eq!(copy[0].batch, to_a[1].batch);
    }

    #[test]
    fn which_genomes_are_checked_depends_on_the_secret_key() {
        let chosen = |key: u8| {
            let mut d = Dispatch::new(DispatchParams {
                batch_size: 1000,
                spot_check: 0.1,
                check_key: [key; 32],
                ..Default::default()
            });
            d.start_generation(
                Round {
                    stage: 0,
                    generation: 7,
                },
                1000,
            );
            (0..1000u32).filter(|&i| d.checked(i)).collect::<Vec<_>>()
        };
        let (a, b) = (chosen(1), chosen(2));
        assert_eq!(a, chosen(1), "the same key, the same choice");
        assert_ne!(a, b, "another key, another choice");
        for c in [&a, &b] {
            assert!((60..140).contains(&c.len()), "about 10 % checked: {}", c.len());
        }
        let both = a.iter().filter(|i| b.contains(i)).count();
        assert!(
            both < 30,
            "the two choices barely overlap ({both} of ~100), as independent ones would"
        );
    }

    #[test]
    fn a_resumed_dispatcher_never_reuses_an_earlier_processes_batch_ids() {
        let params = DispatchParams {
            batch_size: 2,
            ..Default::default()
        };
        let mut before = Dispatch::starting_at(params, 5 << 32);
        before.worker_ready("a", 2);
        before.start_generation(
            Round {
                stage: 0,
                generation: 3,
            },
            4,
        );
        let old = before.assign(0);
        // The process dies; its successor restarts generation 3 with ids from
        // a later second.
        let mut after = Dispatch::starting_at(params, 6 << 32);
        after.worker_ready("a", 2);
        after.start_generation(
            Round {
                stage: 0,
                generation: 3,
            },
            4,
        );
        let new = after.assign(0);
        assert!(new.iter().all(|n| old.iter().all(|o| o.batch < n.batch)));
        // The straggler, with made-up fitness, is dropped as stale.
        let lie: Vec<(u32, f64)> = old[0].genomes.iter().map(|&g| (g, 1.0)).collect();
        assert_eq!(after.complete("a", old[0].batch, &lie), Outcome::Stale);
        assert_eq!(after.rejected_total(), 0);
        for n in &new {
            assert_eq!(after.complete("a", n.batch, &fit(&n.genomes)), Outcome::Accepted);
        }
        assert!(after.finished(), "the new batches alone finish the generation");
    }

    #[test]
    fn unknown_stale_and_mismatched_results_are_dropped() {
        let mut d = Dispatch::new(DispatchParams {
            batch_size: 2,
            ..Default::default()
        });
        d.worker_ready("a", 2);
        d.start_generation(
            Round {
                stage: 0,
                generation: 0,
            },
            4,
        );
        let old = d.assign(0);
        d.start_generation(
            Round {
                stage: 0,
                generation: 1,
            },
            4,
        );
        // A result of the previous generation's batch is stale now (dropped,
        // not counted as an error); an id never made is unknown.
        assert_eq!(d.complete("a", old[0].batch, &fit(&old[0].genomes)), Outcome::Stale);
        assert_eq!(d.complete("a", 9999, &[]), Outcome::Unknown);
        let now = d.assign(0);
        assert!(matches!(
            d.complete("a", now[0].batch, &[(77, 1.0)]),
            Outcome::Mismatch(_)
        ));
        assert_eq!(d.rejected_total(), 2);
        assert_eq!((d.rejected["unknown_batch"], d.rejected["wrong_genomes"]), (1, 1));
        // The mismatched batch is sent again and the generation still finishes.
        run_all(&mut d, 1);
        assert!(!d.finished(), "the second batch is still out");
        assert_eq!(d.complete("a", now[1].batch, &fit(&now[1].genomes)), Outcome::Accepted);
        assert!(d.finished(), "{d:?}");
    }

    fn checking(fraction: f64) -> Dispatch {
        Dispatch::new(DispatchParams {
            batch_size: 2,
            spot_check: fraction,
            ..Default::default()
        })
    }

    #[test]
    fn spot_checks_go_to_another_worker_and_agreement_settles_them() {
        let mut d = checking(1.0);
        d.worker_ready("a", 1);
        d.worker_ready("b", 1);
        d.start_generation(
            Round {
                stage: 0,
                generation: 0,
            },
            4,
        );
        let mut checks = 0;
        for round in 0..20 {
            for x in d.assign(round) {
                let out = d.complete(&x.worker, x.batch, &fit(&x.genomes));
                match out {
                    Outcome::Accepted => {}
                    Outcome::CheckPassed => checks += 1,
                    other => panic!("{other:?}"),
                }
            }
        }
        assert_eq!(checks, 4, "every genome checked once");
        assert_eq!(d.checks_passed, 4);
        assert!(d.settled());
    }

    /// A check whose result was refused at the only worker that may take it
    /// (a forger answered it with NaN under that worker's name, and the true
    /// answer was lost) goes to that worker again: the first worker cannot
    /// check itself, so it is not waited for. (CI saw a run hang for want
    /// of this: the check went to nobody.)
    #[test]
    fn a_check_refused_at_the_only_worker_that_may_take_it_goes_to_it_again() {
        let params = DispatchParams {
            batch_size: 2,
            spot_check: 1.0,
            max_copies: 1,
            ..Default::default()
        };
        let mut d = generation_zero_with(params, 2);
        d.worker_ready("a", 1);
        d.worker_ready("b", 1);
        let first = d.assign(0);
        assert_eq!((first.len(), first[0].worker.as_str()), (1, "a"));
        assert_eq!(
            d.complete("a", first[0].batch, &fit(&first[0].genomes)),
            Outcome::Accepted
        );
        let checks = d.assign(1);
        assert_eq!(checks.len(), 1, "one check for b, none for a: {checks:?}");
        let c = &checks[0];
        assert_eq!(c.worker, "b");
        assert!(matches!(
            d.complete("b", c.batch, &[(c.genomes[0], f64::NAN)]),
            Outcome::Mismatch(_)
        ));
        let again = d.assign(2);
        assert!(
            again.iter().any(|x| x.worker == "b" && x.batch == c.batch),
            "the refused check goes back to b, the only worker that may take it: {again:?}"
        );
        for step in 3..10 {
            for x in d.assign(step) {
                d.complete(&x.worker, x.batch, &fit(&x.genomes));
            }
            for x in again.iter().filter(|x| x.worker == "b") {
                d.complete("b", x.batch, &fit(&x.genomes));
            }
        }
        assert!(d.finished() && d.settled(), "{d:?}");
        assert_eq!(d.checks_passed, 2);
    }

    #[test]
    fn a_lying_worker_is_caught_excluded_and_its_work_redone() {
        let mut d = checking(1.0);
        d.worker_ready("honest", 1);
        d.worker_ready("liar", 1);
        d.start_generation(
            Round {
                stage: 0,
                generation: 0,
            },
            4,
        );
        let lie = |g: &[u32]| -> Vec<(u32, f64)> { g.iter().map(|&i| (i, i as f64 / 10.0 + 0.5)).collect() };
        let mut failures = Vec::new();
        let mut got = BTreeMap::new();
        for round in 0..50 {
            for x in d.assign(round) {
                let vals = if x.worker == "liar" {
                    lie(&x.genomes)
                } else {
                    fit(&x.genomes)
                };
                match d.complete(&x.worker, x.batch, &vals) {
                    Outcome::CheckFailed(f) => {
                        // Both values are reported, and who gave them.
                        let (liar_side, honest_side) = if f.first.0 == "liar" {
                            (&f.first, &f.second)
                        } else {
                            (&f.second, &f.first)
                        };
                        assert_eq!(liar_side.0, "liar");
                        assert_eq!(honest_side.0, "honest");
                        assert_eq!(liar_side.1, f.genome as f64 / 10.0 + 0.5);
                        assert_eq!(honest_side.1, f.genome as f64 / 10.0);
                        let r = d.resolve(f.check, f.genome as f64 / 10.0);
                        for i in &r.redo {
                            got.remove(i);
                        }
                        failures.push(r.excluded);
                    }
                    Outcome::Accepted => got.extend(vals),
                    Outcome::CheckPassed | Outcome::Excluded => {}
                    other => panic!("{other:?}"),
                }
            }
        }
        assert_eq!(failures[0], vec!["liar".to_string()], "{failures:?}");
        assert!(
            failures[1..].iter().all(|f| f.is_empty()),
            "excluded once: {failures:?}"
        );
        assert!(d.excluded().contains("liar"));
        d.worker_ready("liar", 4);
        assert_eq!(d.workers(), 1, "an excluded worker stays out");
        assert!(d.settled(), "{d:?}");
        // Every fitness is the honest one: the liar's accepted values were redone.
        assert_eq!(values(&got), vec![0.0, 0.1, 0.2, 0.3]);
        assert!(d.checks_failed >= 1);
        assert_eq!(d.complete("liar", 0, &fit(&[0, 1])), Outcome::Excluded);
    }

    #[test]
    fn checks_with_no_second_worker_are_skipped_and_counted() {
        let mut d = checking(1.0);
        d.worker_ready("alone", 2);
        d.start_generation(
            Round {
                stage: 0,
                generation: 0,
            },
            4,
        );
        run_all(&mut d, 0);
        assert!(d.assign(1).is_empty(), "never its own check");
        assert!(d.settled());
        assert_eq!(d.checks_skipped, 4);
    }

    #[test]
    fn the_checked_genomes_are_a_fraction_chosen_by_index_not_by_timing() {
        let mut d = checking(0.25);
        d.start_generation(
            Round {
                stage: 3,
                generation: 7,
            },
            400,
        );
        let a: Vec<u32> = (0..400).filter(|&i| d.checked(i)).collect();
        assert!((60..=140).contains(&a.len()), "{} of 400", a.len());
        let mut e = checking(0.25);
        e.start_generation(
            Round {
                stage: 3,
                generation: 7,
            },
            400,
        );
        assert_eq!(a, (0..400).filter(|&i| e.checked(i)).collect::<Vec<_>>());
        e.start_generation(
            Round {
                stage: 3,
                generation: 8,
            },
            400,
        );
        assert_ne!(
            a,
            (0..400).filter(|&i| e.checked(i)).collect::<Vec<_>>(),
            "another generation, another sample"
        );
        assert!(!(0..400).any(|i| checking(0.0).checked(i)));
    }
}
