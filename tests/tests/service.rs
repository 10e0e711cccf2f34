//! The distributed evolution as users run it: real processes, real zenoh
//! sessions on loopback, multicast off. Every wait is for an event (a file,
//! a line of progress, an exit) with a deadline.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cambrain_tests::{cambrain_bin, scratch, Proc};

/// A small experiment that runs for a few seconds: enough generations to
/// kill something in the middle. Every mechanism of the engine is on: two
/// islands, a stage of generated arenas redrawn every 2 generations, and
/// validation rounds that choose each module's champion.
fn experiment(dir: &Path, generations: u32) -> PathBuf {
    let text = format!(
        r#"
name = "e2e"
seed = 11
[brain]
dims = [12, 12, 1]
[ga]
population = 10
islands = 2
migration_interval = 2
validate_top = 3
[[module]]
name = "avoid_obstacle"
inputs = "ir"
fitness = "avoid_obstacle"
[[module.stage]]
name = "straight"
world = "corridor-straight.world"
start = {{ kind = "fixed", poses = [[500, 860, 90]], jitter_mm = 10, jitter_deg = 15 }}
steps = 150
trials = 1
target = 2.0
max_generations = {generations}
[[module.stage]]
name = "family"
generate = {{ kinds = ["room", "maze"], count = 2, every = 2 }}
start = {{ kind = "random", region = [60, 60, 940, 940] }}
steps = 60
trials = 2
target = 2.0
max_generations = 3
validation_trials = 2
[[module]]
name = "follow_light"
inputs = "light"
fitness = "follow_light"
[[module.stage]]
name = "lamp ahead"
world = "lamp-ahead.world"
start = {{ kind = "fixed", poses = [[500, 430, 90]], jitter_mm = 30, jitter_deg = 20 }}
steps = 150
trials = 1
target = 2.0
max_generations = {generations}
validation_trials = 2
"#
    );
    let p = dir.join("e2e.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn spawn(args: &[&str]) -> Proc {
    Command::new(cambrain_bin())
        .args(args)
        .env("RUST_LOG", "error")
        // A checkpoint and a progress line every generation, as before the
        // 250 ms default: these runs close a generation every 10 ms or so,
        // and the tests that act on a live run once it has shown a few
        // lines need those lines as the generations close, not in bursts
        // near the end. (The `cambrain run` tests of cli.rs, the unit
        // tests of the core and the tests started otherwise keep the
        // default.)
        .env("CAMBRAIN_CHECKPOINT_MS", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map(Proc::from)
        .expect("starting cambrain")
}

fn wait_until(what: &str, deadline: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn wait_exit(child: &mut Proc, deadline: Duration) -> bool {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.success();
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            panic!("process did not finish in {deadline:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `n` worker processes with one thread each, ids `<prefix>0`, `<prefix>1`, ...
/// A one-thread worker `id` connected to `ep`, with `extra` arguments.
fn spawn_worker(ep: &str, id: &str, extra: &[&str]) -> Proc {
    let mut args = vec!["worker", "--connect", ep, "--threads", "1", "--id", id];
    args.extend_from_slice(extra);
    spawn(&args)
}

fn spawn_workers(ep: &str, n: usize, prefix: &str) -> Vec<Proc> {
    (0..n).map(|k| spawn_worker(ep, &format!("{prefix}{k}"), &[])).collect()
}

fn stop_all(children: &mut [Proc]) {
    for c in children {
        let _ = c.kill();
        let _ = c.wait();
    }
}

fn progress_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("progress.jsonl"))
        .map(|s| s.lines().count())
        .unwrap_or(0)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The reference: one process, one worker.
fn reference(dir: &Path, exp: &Path) -> serde_json::Value {
    let out = dir.join("ref");
    let mut c = spawn(&[
        "run",
        "--workers",
        "1",
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(wait_exit(&mut c, Duration::from_secs(240)), "the reference run failed");
    summary(&out)
}

#[test]
fn one_and_three_workers_give_the_same_summary() {
    let dir = scratch("e2e-workers");
    let exp = experiment(&dir, 3);
    let one = reference(&dir, &exp);
    let out = dir.join("three");
    let mut c = spawn(&[
        "run",
        "--workers",
        "3",
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(wait_exit(&mut c, Duration::from_secs(240)));
    assert_eq!(summary(&out), one);
    // Avoiding Obstacle: 3 generations of each stage; Following Light: 3;
    // then each module's validation round of its 3 candidates.
    assert_eq!(one["evaluations"], 10 * (3 + 3 + 3) + 2 * 3);
    assert!(one["modules"]["avoid_obstacle"]["champion_hash"].is_string());
    assert_eq!(std::fs::read_dir(out.join("artifacts")).unwrap().count(), 2);
    // `artifacts get` prints the champion whose hash the summary names.
    let got = Command::new(cambrain_bin())
        .args([
            "artifacts",
            "get",
            "avoid_obstacle",
            "--out",
            dir.to_str().unwrap(),
            "--run",
            "e2e-11",
        ])
        .output()
        .unwrap();
    assert!(got.status.success(), "{}", String::from_utf8_lossy(&got.stderr));
    let a: cambrain_eval::artifact::Artifact = serde_json::from_slice(&got.stdout).unwrap();
    assert_eq!(
        serde_json::json!(a.hash()),
        one["modules"]["avoid_obstacle"]["champion_hash"]
    );
    let list = Command::new(cambrain_bin())
        .args(["artifacts", "list", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&list.stdout).lines().count(),
        4,
        "two runs, two modules each"
    );
}

#[test]
fn a_coordinator_and_three_worker_processes_finish_the_run_despite_a_killed_worker() {
    let dir = scratch("e2e-kill-worker");
    let exp = experiment(&dir, 20);
    let want = reference(&dir, &exp);
    let out = dir.join("run");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut coord = spawn(&[
        "coordinator",
        "--listen",
        &ep,
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut workers = spawn_workers(&ep, 3, "w");
    // Mid-run: kill one worker hard, start another.
    wait_until("a few generations", Duration::from_secs(120), || {
        progress_lines(&out) >= 4
    });
    workers[0].kill().unwrap();
    let _ = workers[0].wait();
    workers.push(spawn_worker(&ep, "late", &[]));
    assert!(
        wait_exit(&mut coord, Duration::from_secs(240)),
        "the coordinator failed"
    );
    stop_all(&mut workers);
    assert_eq!(summary(&out), want);
    // A healthy run, even with a worker killed, refuses nothing: late
    // copies of finished batches are not errors.
    let log = std::fs::read_to_string(out.join("progress.jsonl")).unwrap();
    let last: serde_json::Value = serde_json::from_str(log.lines().last().unwrap()).unwrap();
    assert_eq!(last["rejected_messages"], 0, "{last}");
}

#[test]
fn a_coordinator_killed_mid_run_resumes_to_the_same_summary() {
    let dir = scratch("e2e-resume");
    let exp = experiment(&dir, 20);
    let want = reference(&dir, &exp);
    let out = dir.join("run");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let coord_args = |resume: bool| {
        let mut a = vec![
            "coordinator",
            "--listen",
            &ep,
            "--experiment",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let args: Vec<String> = coord_args(false);
    let mut coord = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
    // Every batch the first coordinator sends, to be answered falsely, as a
    // straggler would, after the restart. The recorder listens before any
    // worker starts: the first generations take well under a second.
    let rt = tokio::runtime::Runtime::new().unwrap();
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let listening = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let recorder = rt.spawn(record_batches(ep.clone(), seen.clone(), listening.clone()));
    wait_until("the batch recorder listening", Duration::from_secs(60), || {
        listening.load(std::sync::atomic::Ordering::SeqCst)
    });
    std::thread::sleep(Duration::from_millis(500));
    // Paced (PACE_MS a batch), so the kill lands mid-run: unpaced, this
    // run's 40-odd generations once closed in the moment between the fifth
    // progress line and the kill, on a busy host, and left a summary.
    let mut workers: Vec<Proc> = (0..2)
        .map(|k| spawn_worker(&ep, &format!("r{k}"), &["--pace-ms", PACE_MS]))
        .collect();
    wait_until("a few generations", Duration::from_secs(120), || {
        progress_lines(&out) >= 5
    });
    coord.kill().unwrap();
    recorder.abort();
    let _ = coord.wait();
    assert!(!out.join("summary.json").exists());
    // Without --resume the existing checkpoint is refused, not overwritten.
    let refused = Command::new(cambrain_bin()).args(&args).output().unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    let args = coord_args(true);
    let mut coord = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
    // Stragglers of the first process: its batch ids, its rounds, each under
    // the key of the worker it went to, with made-up fitness.
    let lines = progress_lines(&out);
    wait_until("the resumed run going", Duration::from_secs(120), || {
        progress_lines(&out) > lines
    });
    let stale: Vec<(String, Vec<u8>)> = seen
        .lock()
        .unwrap()
        .iter()
        .map(|(to, b): &(String, cambrain_protocol::Batch)| {
            let r = cambrain_protocol::Results {
                run: b.run.clone(),
                batch: b.batch,
                round: b.round,
                worker: to.clone(),
                fitness: b.genomes.iter().map(|g| (g.index, 1.0)).collect(),
                trials: vec![1.0; b.genomes.len()],
            };
            (
                format!("cambrain/e2e-11/fitness/{to}"),
                cambrain_protocol::encode(&cambrain_protocol::Message::Results(r)),
            )
        })
        .collect();
    assert!(!stale.is_empty(), "the first coordinator sent batches");
    rt.block_on(inject(&ep, &stale));
    assert!(
        wait_exit(&mut coord, Duration::from_secs(240)),
        "the resumed coordinator failed"
    );
    stop_all(&mut workers);
    assert_eq!(summary(&out), want);
    // Resuming a finished run reports it, and writes summary.json again if
    // it was lost.
    std::fs::remove_file(out.join("summary.json")).unwrap();
    let mut again = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        wait_exit(&mut again, Duration::from_secs(60)),
        "resuming a finished run failed"
    );
    assert_eq!(summary(&out), want);
    // Resuming under another seed is refused, naming both runs.
    let mut other = args.clone();
    other.extend(["--seed".to_string(), "12".to_string()]);
    let refused = Command::new(cambrain_bin()).args(&other).output().unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success());
    assert!(err.contains("run e2e-11") && err.contains("run e2e-12"), "{err}");
}

#[test]
fn status_answers_with_the_latest_progress_while_the_run_goes_on() {
    let dir = scratch("e2e-status");
    let exp = experiment(&dir, 40);
    let out = dir.join("run");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let coord = spawn(&[
        "coordinator",
        "--listen",
        &ep,
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    // Paced, so the run outlasts the watcher's start (PACE_MS).
    let mut workers = vec![spawn_worker(&ep, "s0", &["--pace-ms", PACE_MS])];
    // `watch` finds the run itself and prints a line per generation.
    let watch_log = dir.join("watch.log");
    let mut watch = Command::new(cambrain_bin());
    watch.args(["watch", "--connect", &ep]);
    let mut watch = spawn_logged(watch, &watch_log);
    wait_until("two generations", Duration::from_secs(120), || {
        progress_lines(&out) >= 2
    });
    // The endpoint comes from a zenoh configuration file this time.
    let cfg = dir.join("client.json5");
    std::fs::write(
        &cfg,
        format!("{{ mode: \"client\", connect: {{ endpoints: [\"{ep}\"] }}, scouting: {{ multicast: {{ enabled: false }} }} }}"),
    )
    .unwrap();
    let status = Command::new(cambrain_bin())
        .args(["status", "--config", cfg.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let v: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
    assert_eq!(v["run"], "e2e-11");
    assert!(v["evaluations"].as_u64().unwrap() >= 20, "{v}");
    for key in [
        "module",
        "stage",
        "generation",
        "best",
        "mean",
        "evaluations_per_s",
        "workers",
        "spot_check_failures",
        "rejected_messages",
    ] {
        assert!(v.get(key).is_some(), "no {key} in {v}");
    }
    // Three generations seen by the watcher, then Ctrl-C: it stops cleanly.
    let generations = || {
        let text = std::fs::read_to_string(&watch_log).unwrap_or_default();
        text.lines()
            .filter(|l| l.starts_with("avoid_obstacle   stage 0 straight"))
            .count()
    };
    wait_until("three generations watched", Duration::from_secs(120), || {
        generations() >= 3
    });
    let sent = Command::new("kill")
        .args(["-INT", &watch.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    assert!(
        wait_exit(&mut watch, Duration::from_secs(30)),
        "watch did not stop cleanly on Ctrl-C"
    );
    let text = std::fs::read_to_string(&watch_log).unwrap();
    assert!(text.contains("watching run e2e-11"), "{text}");
    for line in text.lines().filter(|l| l.contains(" gen ")) {
        assert!(
            line.contains("best ") && line.contains("workers 1"),
            "not a progress line: {line}"
        );
    }
    workers.push(coord);
    stop_all(&mut workers);
}

/// Sends signal `sig` (`STOP`, `CONT`) to each of `procs`.
fn signal_all(procs: &[Proc], sig: &str) {
    for p in procs {
        let sent = Command::new("kill")
            .args([&format!("-{sig}"), &p.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success(), "kill -{sig} {}", p.id());
    }
}

/// A plain client session of our own to `ep` (multicast scouting off).
async fn client(ep: &str) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"client\"").unwrap();
    c.insert_json5("connect/endpoints", &format!("[\"{ep}\"]")).unwrap();
    c.insert_json5("scouting/multicast/enabled", "false").unwrap();
    // The coordinator may still be starting (a loaded machine): keep trying
    // for 30 s, as the workers do.
    c.insert_json5("connect/timeout_ms", "30000").unwrap();
    zenoh::open(c).await.unwrap()
}

/// A `Results` message of one genome with fitness 1.0, of one trial.
fn forged_result(run: &str, batch: u64, stage: u32, worker: &str) -> Vec<u8> {
    cambrain_protocol::encode(&cambrain_protocol::Message::Results(cambrain_protocol::Results {
        run: run.into(),
        batch,
        round: cambrain_protocol::Round { stage, generation: 0 },
        worker: worker.into(),
        fitness: vec![(0, 1.0)],
        trials: vec![1.0],
    }))
}

/// Puts `bytes` on `key` from a client session of our own.
async fn inject(ep: &str, messages: &[(String, Vec<u8>)]) {
    let s = client(ep).await;
    for (key, bytes) in messages {
        // Every message arrives (a put's default is to drop under load).
        s.put(key, bytes.clone())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .await
            .unwrap();
    }
    // Let the puts leave before the session closes.
    tokio::time::sleep(Duration::from_millis(300)).await;
    s.close().await.unwrap();
}

/// Keeps every batch of run `e2e-11` with the worker it was sent to.
async fn record_batches(
    ep: String,
    into: std::sync::Arc<std::sync::Mutex<Vec<(String, cambrain_protocol::Batch)>>>,
    listening: std::sync::Arc<std::sync::atomic::AtomicBool>,
) {
    use cambrain_protocol::{decode, Message};
    let s = client(&ep).await;
    let sub = s.declare_subscriber("cambrain/e2e-11/batch/*").await.unwrap();
    listening.store(true, std::sync::atomic::Ordering::SeqCst);
    while let Ok(sample) = sub.recv_async().await {
        if let Ok(Message::Batch(b)) = decode(&sample.payload().to_bytes()) {
            let to = sample.key_expr().as_str().rsplit('/').next().unwrap().to_string();
            into.lock().unwrap().push((to, b));
        }
    }
}

/// Subscribes to every batch of run `e2e-11` and answers each with forged
/// results (see the caller).
async fn answer_every_batch(ep: String) {
    use cambrain_protocol::{decode, encode, Message, Results};
    let s = client(&ep).await;
    let sub = s.declare_subscriber("cambrain/e2e-11/batch/*").await.unwrap();
    while let Ok(sample) = sub.recv_async().await {
        let Ok(Message::Batch(b)) = decode(&sample.payload().to_bytes()) else {
            continue;
        };
        let to = sample.key_expr().as_str().rsplit('/').next().unwrap().to_string();
        let forged = |worker: &str, value: f64| {
            encode(&Message::Results(Results {
                run: b.run.clone(),
                batch: b.batch,
                round: b.round,
                worker: worker.to_string(),
                fitness: b.genomes.iter().map(|g| (g.index, value)).collect(),
                trials: vec![value; b.genomes.len()],
            }))
        };
        for (key, bytes) in [
            ("cambrain/e2e-11/fitness/evil".to_string(), forged("evil", 1.0)),
            ("cambrain/e2e-11/fitness/evil".to_string(), forged(&to, 1.0)),
            (format!("cambrain/e2e-11/fitness/{to}"), forged(&to, f64::NAN)),
            (format!("cambrain/e2e-11/fitness/{to}"), forged(&to, f64::INFINITY)),
        ] {
            let _ = s.put(key, bytes).await;
        }
    }
}

/// A worker takes rounds in the order they arrive, against a coordinator
/// of our own (a zenoh router in this process, a real `cambrain worker`):
/// - after a later round, an earlier one is answered, as a coordinator
///   resumed from its checkpoint sends it (the killed one had sent the next
///   generations' batches before their checkpoint was on disk);
/// - every honest batch after a forged one (the run's real task, a round
///   far beyond the run's) is answered;
/// - once a later round's batch has arrived, a batch of an earlier round
///   is not answered: dropped unevaluated if it queued, stopped at its next
///   trial if it had the slot (its generation has closed).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_answers_the_earlier_round_of_a_resumed_coordinator_and_still_drops_passed_batches() {
    use cambrain_protocol::{decode, encode, hex, keys, Batch, Genome, Message, Round};
    const RUN: &str = "rounds";
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut c = zenoh::Config::default();
    c.insert_json5("mode", "\"router\"").unwrap();
    c.insert_json5("listen/endpoints", &format!("[\"{ep}\"]")).unwrap();
    c.insert_json5("scouting/multicast/enabled", "false").unwrap();
    let s = zenoh::open(c).await.unwrap();
    // The task, served as a coordinator serves it.
    let brain = cambrain_brain::BrainConfig {
        dims: [12, 12, 1],
        ..Default::default()
    };
    let mut task = cambrain_eval::arenas::default_avoid_task();
    (task.steps, task.trials) = (20, 1);
    let spec = cambrain_eval::spec::TaskSpec::of(&brain, &task);
    let (bytes, hash) = (spec.to_bytes(), spec.hash());
    let tasks = s.declare_queryable(keys::task(RUN, &hex(&hash))).await.unwrap();
    let server = tokio::spawn(async move {
        while let Ok(q) = tasks.recv_async().await {
            let _ = q.reply(q.key_expr().clone(), bytes.clone()).await;
        }
    });
    let answers = s.declare_subscriber(keys::fitness(RUN, "r0")).await.unwrap();
    // Each batch holds its slot 3 s (the worker's one thread), so what
    // arrives meanwhile queues behind it.
    let mut worker = spawn_worker(&ep, "r0", &["--run", RUN, "--pace-ms", "3000"]);
    let send = |id: u64, stage: u32, generation: u32| {
        let msg = encode(&Message::Batch(Batch {
            run: RUN.into(),
            batch: id,
            round: Round { stage, generation },
            evaluator: cambrain_eval::EVALUATOR_VERSION.into(),
            task: hash,
            genomes: vec![Genome {
                index: 0,
                seed: id,
                segments: vec![0; 144],
            }],
        }));
        let s = &s;
        async move {
            s.put(keys::batch(RUN, "r0"), msg)
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .await
                .unwrap();
        }
    };
    // The batch ids answered until `until` (or `deadline` passes).
    let answered = |until: u64, deadline: Duration| {
        let answers = &answers;
        async move {
            let mut got = Vec::new();
            let end = tokio::time::Instant::now() + deadline;
            while !got.contains(&until) {
                let Ok(Ok(sample)) = tokio::time::timeout_at(end, answers.recv_async()).await else {
                    break;
                };
                if let Ok(Message::Results(r)) = decode(&sample.payload().to_bytes()) {
                    got.push(r.batch);
                }
            }
            got
        }
    };
    // The worker says ready once its subscriptions stand.
    let ready = s.declare_subscriber(keys::ready(RUN, "r0")).await.unwrap();
    tokio::time::timeout(Duration::from_secs(60), ready.recv_async())
        .await
        .expect("the worker said ready within 60 s")
        .unwrap();
    // Generation 6, then generation 4 of the same stage: both answered.
    send(1, 0, 6).await;
    assert_eq!(answered(1, Duration::from_secs(30)).await, [1]);
    send(2, 0, 4).await;
    assert_eq!(
        answered(2, Duration::from_secs(30)).await,
        [2],
        "the earlier round after a later one"
    );
    // A forged batch with the real task and the last possible round, then
    // an honest one: the honest one is answered, not flushed. The forged one
    // is a batch like any, with the real task: whichever of the two takes
    // the slot first (it depends on the machine's load), the other is
    // evaluated after it, as 4 arrived last and 3's round is not earlier
    // than 4's. Both are waited for, so the slot is free for what follows.
    send(3, u32::MAX, u32::MAX >> 1).await;
    send(4, 0, 5).await;
    let mut got = answered(4, Duration::from_secs(30)).await;
    if !got.contains(&3) {
        got.extend(answered(3, Duration::from_secs(30)).await);
    }
    got.sort_unstable();
    assert_eq!(got, [3, 4], "the honest batch after a forged round");
    // Batch 5 takes the slot (within 1 s, even on a loaded machine); 6 (its
    // round) and 7 (the next) queue behind it while it holds the slot 3 s.
    // 7 says the coordinator has moved on: 5 stops before its first trial
    // and 6 is dropped; neither is answered (5 would come before 7).
    send(5, 1, 0).await;
    tokio::time::sleep(Duration::from_millis(1000)).await;
    send(6, 1, 0).await;
    send(7, 1, 1).await;
    let got = answered(7, Duration::from_secs(30)).await;
    assert_eq!(got, [7], "batches 5 and 6 were passed by 7");
    let _ = worker.kill();
    let _ = worker.wait();
    server.abort();
    let _ = s.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_are_counted_and_change_nothing() {
    use cambrain_protocol::{encode, Message};
    let dir = scratch("e2e-bad");
    let exp = experiment(&dir, 40);
    let want = tokio::task::block_in_place(|| reference(&dir, &exp));
    let out = dir.join("run");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut coord = spawn(&[
        "coordinator",
        "--listen",
        &ep,
        "--experiment",
        exp.to_str().unwrap(),
        // A batch the flood below crowds out is sent again after 5 s.
        "--lease-secs",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut workers = spawn_workers(&ep, 2, "b");
    tokio::task::block_in_place(|| {
        wait_until("a few generations", Duration::from_secs(120), || {
            progress_lines(&out) >= 3
        })
    });
    let mut wrong_version = vec![7u8];
    wrong_version.extend(
        encode(&Message::Ready(cambrain_protocol::Ready {
            worker: "x".into(),
            capacity: 1,
            evaluator: "y".into(),
        }))[1..]
            .iter(),
    );
    // The workers are held (SIGSTOP) until the floods are in, so the run
    // cannot end before the attacker and the flood of ready messages reach
    // the coordinator (on a fast machine it once did, and their client
    // sessions found no one listening). A few seconds, under zenoh's 10 s
    // lease, so the workers stay connected.
    signal_all(&workers, "STOP");
    let unknown = forged_result("e2e-11", 1 << 40, 0, "evil");
    let future = forged_result("e2e-11", 3, 0x7fff, "evil");
    let other_run = forged_result("another", 3, 0, "evil");
    let bad = vec![
        ("cambrain/e2e-11/fitness/evil".to_string(), future),
        ("cambrain/e2e-11/fitness/evil".to_string(), other_run),
        ("cambrain/e2e-11/fitness/evil".to_string(), vec![0xff, 0x00, 0x13]),
        ("cambrain/e2e-11/fitness/evil".to_string(), wrong_version.clone()),
        ("cambrain/e2e-11/fitness/evil".to_string(), unknown),
        ("cambrain/e2e-11/ready/evil".to_string(), vec![1, 2, 3, 4, 5]),
        ("cambrain/e2e-11/ready/evil".to_string(), wrong_version),
        ("cambrain/e2e-11/batch/b0".to_string(), vec![0xde, 0xad]),
    ];
    inject(&ep, &bad).await;
    // A flood of forged batches at an honest worker: a round far beyond the
    // run's (it must not make the worker drop its real work), a task no
    // coordinator has, thousands of genomes. The worker refuses or drops
    // them and keeps serving.
    let forged_batch = |k: u64, genomes: usize| {
        encode(&Message::Batch(cambrain_protocol::Batch {
            run: "e2e-11".into(),
            batch: 1 << 50 | k,
            round: cambrain_protocol::Round {
                stage: u32::MAX,
                generation: u32::MAX,
            },
            evaluator: cambrain_eval::EVALUATOR_VERSION.into(),
            task: [7; 32],
            genomes: (0..genomes as u32)
                .map(|index| cambrain_protocol::Genome {
                    index,
                    seed: 0,
                    segments: vec![0; 144],
                })
                .collect(),
        }))
    };
    let flood: Vec<(String, Vec<u8>)> = (0..500)
        .map(|k| {
            (
                "cambrain/e2e-11/batch/b0".to_string(),
                forged_batch(k, if k % 50 == 0 { 5000 } else { 2 }),
            )
        })
        .collect();
    inject(&ep, &flood).await;
    // From now on an attacker answers every batch it sees, at once: under
    // its own id (the batch was not sent to it), under its own key naming
    // the addressee in the payload, and with NaN and infinite fitness under
    // the addressee's key.
    let attacker = tokio::spawn(answer_every_batch(ep.clone()));
    // 10,000 ready messages of workers that hold no liveliness token, and one
    // that names an honest worker under another key: none is served, the
    // coordinator's tables stay bounded.
    let rss = || {
        std::fs::read_to_string(format!("/proc/{}/status", coord.id()))
            .ok()
            .and_then(|t| t.lines().find(|l| l.starts_with("VmRSS:")).map(str::to_string))
            .unwrap_or_default()
    };
    let (rss_before, lines_before) = (rss(), progress_lines(&out));
    let fake_ready = |id: &str| {
        encode(&Message::Ready(cambrain_protocol::Ready {
            worker: id.into(),
            capacity: 64,
            evaluator: cambrain_eval::EVALUATOR_VERSION.into(),
        }))
    };
    let mut readies: Vec<(String, Vec<u8>)> = (0..10_000)
        .map(|k| format!("fake{k}"))
        .map(|id| (format!("cambrain/e2e-11/ready/{id}"), fake_ready(&id)))
        .collect();
    readies.push(("cambrain/e2e-11/ready/evil".into(), fake_ready("b0")));
    let flooded = Instant::now();
    inject(&ep, &readies).await;
    let flood_secs = flooded.elapsed().as_secs_f64();
    let rss_after = rss();
    signal_all(&workers, "CONT");
    let ok = tokio::task::block_in_place(|| wait_exit(&mut coord, Duration::from_secs(240)));
    attacker.abort();
    assert!(ok, "the coordinator failed");
    stop_all(&mut workers);
    assert_eq!(summary(&out), want, "bad messages changed the run");
    let last = std::fs::read_to_string(out.join("progress.jsonl")).unwrap();
    let last: serde_json::Value = serde_json::from_str(last.lines().last().unwrap()).unwrap();
    assert!(last["rejected_messages"].as_u64().unwrap() >= 5, "{last}");
    let by = &last["rejected_by_reason"];
    for reason in [
        "malformed",
        "impersonation",
        "not_sent",
        "non_finite",
        "future_round",
        "other_run",
    ] {
        assert!(by[reason].as_u64().unwrap_or(0) >= 1, "no {reason} among {by}");
    }
    let sum: u64 = by.as_object().unwrap().values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(sum, last["rejected_messages"].as_u64().unwrap(), "{last}");
    let no_token = by["no_token"].as_u64().unwrap_or(0);
    // Refused once MAX_PENDING are held: some are, none twice. How many
    // depends on how fast the coordinator drains its queue (in CI 4,392 and
    // 7,797 of a flood put in 2.3 s; a bound fixed in advance would test the
    // machine). Were the holding unbounded, none
    // would be refused.
    assert!(
        (1..=10_000).contains(&no_token),
        "ready messages without a token: {no_token} refused in a flood of {flood_secs:.1} s: {by}"
    );
    assert_eq!(last["workers"], 2, "only the two real workers are served: {last}");
    // How long generations took before the flood and while it came in.
    let t = progress_field(&out, "elapsed_s");
    let gap = |a: usize, b: usize| (t[b.min(t.len() - 1)] - t[a]) / (b.min(t.len() - 1) - a).max(1) as f64;
    eprintln!(
        "10,000 fake ready messages in {flood_secs:.1} s, {no_token} refused as no_token; a generation took {:.2} s before, {:.2} s while they came (with the batch flood's 5 s leases and the attacker at the same time); coordinator {} before, {} after",
        gap(0, lines_before - 1),
        gap(lines_before - 1, lines_before + 2),
        rss_before.trim(),
        rss_after.trim()
    );
}

#[test]
fn a_worker_reporting_wrong_fitness_is_caught_by_spot_checks_and_excluded() {
    let dir = scratch("e2e-liar");
    let exp = experiment(&dir, 20);
    let want = reference(&dir, &exp);
    let out = dir.join("run");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let log = dir.join("coordinator.log");
    let mut coord = Command::new(cambrain_bin())
        .args([
            "coordinator",
            "--listen",
            &ep,
            "--experiment",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--spot-check",
            "1.0",
        ])
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .map(Proc::from)
        .unwrap();
    let mut workers = spawn_workers(&ep, 1, "honest");
    wait_until("the first generation", Duration::from_secs(120), || {
        progress_lines(&out) >= 1
    });
    // A worker that adds 0.25 to every fitness it reports joins mid-run.
    workers.push(spawn_worker(&ep, "liar", &["--lie-by", "0.25"]));
    assert!(
        wait_exit(&mut coord, Duration::from_secs(240)),
        "the coordinator failed"
    );
    stop_all(&mut workers);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("spot check failed"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.contains("worker excluded") && l.contains("liar")),
        "{text}"
    );
    assert!(
        !text
            .lines()
            .any(|l| l.contains("worker excluded") && l.contains("honest")),
        "{text}"
    );
    let last: serde_json::Value = serde_json::from_str(
        std::fs::read_to_string(out.join("progress.jsonl"))
            .unwrap()
            .lines()
            .last()
            .unwrap(),
    )
    .unwrap();
    assert!(last["spot_check_failures"].as_u64().unwrap() >= 1, "{last}");
    // Nothing the liar said survived: the same summary as an honest run.
    assert_eq!(summary(&out), want);
}

/// A small tmpfs of our own, unmounted when dropped.
struct Tmpfs(std::path::PathBuf);

impl Tmpfs {
    /// `None` (the test says SKIPPED) where mounting is not allowed.
    fn mount(name: &str, size: &str) -> Option<Tmpfs> {
        let dir = scratch(name).join("disk");
        std::fs::create_dir_all(&dir).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            cambrain_tests::cannot_run(
                "a_full_disk_gives_a_clear_error_and_loses_nothing",
                "cannot mount a tmpfs (needs root)",
                "CAMBRAIN_REQUIRE_TMPFS",
            );
            return None;
        }
        Some(Tmpfs(dir))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_gives_a_clear_error_and_loses_nothing() {
    let dir = scratch("full-disk");
    let exp = experiment(&dir, 6);
    let want = reference(&dir, &exp);
    // Three 4 KiB pages: the first checkpoint and the progress file fit;
    // the next checkpoint (the old one, its .prev copy and the new one
    // being written) does not, be it a later generation's or the run's
    // end.
    let Some(disk) = Tmpfs::mount("full-disk-fs", "12k") else {
        return;
    };
    let out = disk.0.join("run");
    let run = |out: &Path, resume: bool| {
        let mut c = Command::new(cambrain_bin());
        c.args(["run", "--no-survive", "--workers", "1", "--experiment"])
            .arg(&exp)
            .arg("--out")
            .arg(out);
        if resume {
            c.arg("--resume");
        }
        c.output().unwrap()
    };
    let o = run(&out, false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the run cannot fit: {err}");
    assert!(
        err.contains("No space left on device") && err.contains("continue with --resume"),
        "{err}"
    );
    assert!(
        err.contains(&out.display().to_string()),
        "the error names the file: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // What was written is whole: moved to a roomier disk, the run resumes
    // from it to the undisturbed run's summary.
    let moved = dir.join("moved");
    std::fs::create_dir_all(&moved).unwrap();
    for f in ["checkpoint.json", "progress.jsonl"] {
        std::fs::copy(out.join(f), moved.join(f)).unwrap();
    }
    drop(disk);
    let o = run(&moved, true);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&moved), want);
}

#[test]
fn a_follow_worker_serves_one_run_after_another() {
    let dir = scratch("e2e-follow");
    let exp = experiment(&dir, 2);
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let log = dir.join("worker.log");
    let mut worker = Command::new(cambrain_bin())
        .args(["worker", "--connect", &ep, "--threads", "1", "--id", "pool", "--follow"])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .map(Proc::from)
        .unwrap();
    for (seed, run) in [("11", "e2e-11"), ("12", "e2e-12")] {
        let out = dir.join(run);
        let mut coord = spawn(&[
            "coordinator",
            "--listen",
            &ep,
            "--experiment",
            exp.to_str().unwrap(),
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(wait_exit(&mut coord, Duration::from_secs(240)), "run {run} failed");
        assert!(out.join("summary.json").is_file(), "run {run} finished");
    }
    worker.kill().unwrap();
    let _ = worker.wait();
    let text = std::fs::read_to_string(&log).unwrap();
    for needle in ["serving run e2e-11", "waiting for the next run", "serving run e2e-12"] {
        assert!(text.contains(needle), "{needle:?} not in the worker's log: {text}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wildcard_queries_return_every_status_and_artifact_under_its_own_key() {
    let dir = scratch("e2e-wildcard");
    // A quick first module, then a second that runs long enough to query.
    let exp = experiment(&dir, 2);
    let text = std::fs::read_to_string(&exp).unwrap();
    let at = text.rfind("max_generations = 2").unwrap();
    let long = format!(
        "{}max_generations = 500{}",
        &text[..at],
        &text[at + "max_generations = 2".len()..]
    );
    std::fs::write(&exp, long).unwrap();
    let (a, b) = (
        format!("tcp/127.0.0.1:{}", free_port()),
        format!("tcp/127.0.0.1:{}", free_port()),
    );
    let outs = [dir.join("a"), dir.join("b")];
    // Two coordinators, the second linked to the first: one zenoh network.
    let mut children = vec![
        spawn(&[
            "coordinator",
            "--listen",
            &a,
            "--experiment",
            exp.to_str().unwrap(),
            "--out",
            outs[0].to_str().unwrap(),
        ]),
        spawn(&[
            "coordinator",
            "--listen",
            &b,
            "--connect",
            &a,
            "--experiment",
            exp.to_str().unwrap(),
            "--seed",
            "12",
            "--out",
            outs[1].to_str().unwrap(),
        ]),
        spawn(&[
            "worker",
            "--connect",
            &a,
            "--threads",
            "1",
            "--id",
            "qa",
            "--run",
            "e2e-11",
        ]),
        spawn(&[
            "worker",
            "--connect",
            &b,
            "--threads",
            "1",
            "--id",
            "qb",
            "--run",
            "e2e-12",
        ]),
    ];
    tokio::task::block_in_place(|| {
        wait_until("both runs in their second module", Duration::from_secs(180), || {
            outs.iter().all(|o| {
                std::fs::read_to_string(o.join("progress.jsonl")).is_ok_and(|t| t.contains("\"follow_light\""))
            })
        })
    });
    let s = client(&a).await;
    let mut keys = std::collections::BTreeSet::new();
    let mut errors = Vec::new();
    let replies = s.get("cambrain/**").timeout(Duration::from_secs(5)).await.unwrap();
    while let Ok(r) = replies.recv_async().await {
        match r.result() {
            Ok(sample) => {
                let key = sample.key_expr().as_str().to_string();
                let v: serde_json::Value = serde_json::from_slice(&sample.payload().to_bytes()).unwrap();
                if key.ends_with("/status") {
                    assert_eq!(format!("cambrain/{}/status", v["run"].as_str().unwrap()), key);
                } else {
                    assert_eq!(
                        format!(
                            "cambrain/{}/artifact/{}",
                            v["run"].as_str().unwrap(),
                            v["module"].as_str().unwrap()
                        ),
                        key
                    );
                }
                keys.insert(key);
            }
            Err(e) => errors.push(String::from_utf8_lossy(&e.payload().to_bytes()).into_owned()),
        }
    }
    let _ = s.close().await;
    stop_all(&mut children);
    assert!(errors.is_empty(), "error replies: {errors:?}");
    let want: std::collections::BTreeSet<String> = [
        "cambrain/e2e-11/status",
        "cambrain/e2e-12/status",
        "cambrain/e2e-11/artifact/avoid_obstacle",
        "cambrain/e2e-12/artifact/avoid_obstacle",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(keys, want);
}

/// Certificates and configs from `deploy/secure/make-certs.sh ARGS` in
/// `dir/certs`; `None` (the test says SKIPPED) without openssl.
fn make_certs(dir: &Path, test: &str, args: &[&str]) -> Option<PathBuf> {
    if Command::new("openssl").arg("version").output().is_err() {
        cambrain_tests::cannot_run(
            test,
            "no openssl to make certificates (apt-get install openssl)",
            "CAMBRAIN_REQUIRE_OPENSSL",
        );
        return None;
    }
    let certs = dir.join("certs");
    let script = cambrain_tests::workspace().join("deploy/secure/make-certs.sh");
    let made = Command::new("bash")
        .arg(&script)
        .arg(&certs)
        .args(args)
        .output()
        .unwrap();
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    Some(certs)
}

/// A coordinator and worker `id`, each with its config from `make_certs`
/// (certificates and the ACL); the coordinator first. The coordinator
/// listens on `ep`, or, `behind_router`, connects to the zenohd there as
/// its config says.
fn start_secured(certs: &Path, ep: &str, exp: &Path, out: &Path, id: &str, behind_router: bool) -> Vec<Proc> {
    let cfg = |n: &str| certs.join(format!("{n}.json5"));
    let (coordinator, worker) = (cfg("coordinator"), cfg(&format!("worker-{id}")));
    let mut args = vec!["coordinator", "--config", coordinator.to_str().unwrap()];
    if !behind_router {
        args.extend(["--listen", ep]);
    }
    args.extend(["--experiment", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    vec![
        spawn(&args),
        spawn(&[
            "worker",
            "--config",
            worker.to_str().unwrap(),
            "--connect",
            ep,
            "--id",
            id,
            "--threads",
            "1",
        ]),
    ]
}

async fn tls_session(config: &Path, ep: &str) -> zenoh::Result<zenoh::Session> {
    let mut c = zenoh::Config::from_file(config).unwrap();
    c.insert_json5("connect/endpoints", &format!("[\"{ep}\"]")).unwrap();
    c.insert_json5("connect/timeout_ms", "30000").unwrap();
    zenoh::open(c).await
}

/// The coordinator as the router, over QUIC (make-certs.sh's default).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn over_quic_with_mutual_tls_and_the_acl_a_run_completes_and_forged_messages_go_nowhere() {
    secured_run_refuses_forgeries(
        "over_quic_with_mutual_tls_and_the_acl_a_run_completes_and_forged_messages_go_nowhere",
        "e2e-quic",
        "quic",
        None,
    )
    .await;
}

/// The secured cluster as `make-certs.sh --router` writes it by default:
/// zenohd holds the listener and the ACL, everyone speaks QUIC.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn through_zenohd_over_quic_with_mutual_tls_and_its_acl_a_run_completes_and_forged_messages_go_nowhere() {
    const TEST: &str =
        "through_zenohd_over_quic_with_mutual_tls_and_its_acl_a_run_completes_and_forged_messages_go_nowhere";
    let Some(zenohd) = zenohd_or_skip(TEST) else { return };
    secured_run_refuses_forgeries(TEST, "e2e-quic-zenohd", "quic", Some(&zenohd)).await;
}

/// A run over mutual TLS with the ACL of `deploy/secure/make-certs.sh`:
/// with the coordinator as the router (`zenohd` `None`), or behind a zenohd
/// that holds the listener and the ACL (`make-certs.sh --router`). It must
/// finish with the unsecured summary while worker s1's and an observer's
/// identities try to publish what they may not; nothing forged arrives.
/// `transport` is `make-certs.sh --transport`: quic or tls.
async fn secured_run_refuses_forgeries(test: &str, name: &str, transport: &str, zenohd: Option<&Path>) {
    let dir = scratch(name);
    let port = free_port();
    let port_arg = port.to_string();
    let mut args: Vec<&str> = "--worker s1 --worker s2 --observer obs --port".split(' ').collect();
    args.push(&port_arg);
    // QUIC without saying so: it is the script's default.
    if transport != "quic" {
        args.extend(["--transport", transport]);
    }
    if zenohd.is_some() {
        args.push("--router");
    }
    let Some(certs) = make_certs(&dir, test, &args) else {
        return;
    };
    let listener = certs.join(if zenohd.is_some() {
        "router.json5"
    } else {
        "coordinator.json5"
    });
    let listener = std::fs::read_to_string(listener).unwrap();
    assert!(
        listener.contains(&format!("\"{transport}/0.0.0.0:{port}\"")),
        "{listener}"
    );
    // 40 generations a stage: the run must outlast the forging rounds.
    let exp = experiment(&dir, 40);
    let want = tokio::task::block_in_place(|| reference(&dir, &exp));
    let out = dir.join("run");
    let ep = format!("{transport}/127.0.0.1:{port}");
    let cfg = |n: &str| certs.join(format!("{n}.json5"));
    let mut children = Vec::new();
    if let Some(zenohd) = zenohd {
        let listen = format!("listen/endpoints:[\"{ep}\"]");
        children.push(spawn_program(
            zenohd,
            &["-c", cfg("router").to_str().unwrap(), "--cfg", &listen],
            &dir.join("zenohd.log"),
        ));
    }
    children.extend(start_secured(&certs, &ep, &exp, &out, "s1", zenohd.is_some()));
    tokio::task::block_in_place(|| {
        wait_until("a few generations over TLS", Duration::from_secs(120), || {
            progress_lines(&out) >= 3
        })
    });
    // The worker held until the status has been read: the whole run takes
    // about a second here, and it must not end before the forgers and the
    // observer have had their turn (a few seconds, under zenoh's 10 s
    // lease; it once ended first in CI, and the status found no one). The
    // status counts refusals as they come, so the held run shows them.
    let worker = children.len() - 1;
    signal_all(&children[worker..], "STOP");
    // Listeners with the rights to hear what was forged, had it got through.
    let observer = tls_session(&cfg("observer-obs"), &ep).await.unwrap();
    let progress = observer.declare_subscriber("cambrain/e2e-11/progress").await.unwrap();
    let artifacts = observer.declare_subscriber("cambrain/e2e-11/artifact/*").await.unwrap();
    let s2 = tls_session(&cfg("worker-s2"), &ep).await.unwrap();
    let batches = s2.declare_subscriber("cambrain/e2e-11/batch/s2").await.unwrap();
    // Forgers: worker s1's identity and the observer's, each in a session
    // of its own (a session hears its own puts without the router).
    let forged_fitness = forged_result("e2e-11", 1, 0, "s2");
    let as_s1 = tls_session(&cfg("worker-s1"), &ep).await.unwrap();
    let as_obs = tls_session(&cfg("observer-obs"), &ep).await.unwrap();
    // A session just opened may not yet have heard of the coordinator's
    // subscribers (through zenohd, in CI, the forgeries once went out before
    // and were dropped by the sender): forge in rounds until the coordinator
    // counts the one forgery the ACL lets through, so that each of the
    // others has had as many chances to get through.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
    let mut rounds = 0;
    loop {
        for s in [&as_s1, &as_obs] {
            s.put("cambrain/e2e-11/batch/s2", "FORGED batch").await.unwrap();
            s.put("cambrain/e2e-11/progress", "{\"run\":\"e2e-11\",\"module\":\"FORGED\"}")
                .await
                .unwrap();
            s.put("cambrain/e2e-11/artifact/avoid_obstacle", "FORGED artifact")
                .await
                .unwrap();
            s.put("cambrain/e2e-11/fitness/s2", forged_fitness.clone())
                .await
                .unwrap();
            s.put("cambrain/e2e-11/fitness/s1", forged_fitness.clone())
                .await
                .unwrap();
        }
        rounds += 1;
        tokio::time::sleep(Duration::from_millis(300)).await;
        let rejected = match observer.get("cambrain/e2e-11/status").await {
            Ok(replies) => match tokio::time::timeout(Duration::from_secs(5), replies.recv_async()).await {
                Ok(Ok(r)) => r
                    .result()
                    .ok()
                    .and_then(|s| serde_json::from_slice::<serde_json::Value>(&s.payload().to_bytes()).ok())
                    .and_then(|v| v["rejected_messages"].as_u64())
                    .unwrap_or(0),
                _ => 0,
            },
            Err(_) => 0,
        };
        if rejected > 0 {
            break;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "after {rounds} rounds of forgeries the coordinator had refused none"
        );
    }
    // The observer reads what it may: the status, over TLS, by the CLI.
    // (Up to three tries: once in CI a new TLS session did not open within
    // the observer's 10 s while the machine was loaded; not seen since.)
    let mut tries = Vec::new();
    let status = tokio::task::block_in_place(|| loop {
        let o = Command::new(cambrain_bin())
            .args([
                "status",
                "--config",
                cfg("observer-obs").to_str().unwrap(),
                "--connect",
                &ep,
            ])
            .output()
            .unwrap();
        if o.status.success() || tries.len() == 2 {
            break o;
        }
        tries.push(String::from_utf8_lossy(&o.stderr).into_owned());
    });
    assert!(
        status.status.success(),
        "{tries:?} {}",
        String::from_utf8_lossy(&status.stderr)
    );
    signal_all(&children[worker..], "CONT");
    if !tries.is_empty() {
        eprintln!("status over TLS needed {} more tries: {tries:?}", tries.len());
    }
    let v: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
    assert_eq!(v["run"], "e2e-11");
    // No certificate, no connection. (Last among the connections: a
    // client whose handshakes fail keeps retrying, and zenoh's listener
    // pauses 100 ms after each failed handshake, which slows new
    // connections while it lasts; the links already up are not touched.)
    let mut bare = zenoh::Config::default();
    bare.insert_json5("mode", "\"client\"").unwrap();
    bare.insert_json5("connect/endpoints", &format!("[\"{ep}\"]")).unwrap();
    bare.insert_json5("connect/timeout_ms", "3000").unwrap();
    bare.insert_json5("scouting/multicast/enabled", "false").unwrap();
    bare.insert_json5(
        "transport/link/tls/root_ca_certificate",
        &format!("\"{}\"", certs.join("ca.pem").display()),
    )
    .unwrap();
    let refused = tokio::time::timeout(Duration::from_secs(20), zenoh::open(bare)).await;
    assert!(
        matches!(refused, Ok(Err(_)) | Err(_)),
        "a client without a certificate connected"
    );
    let coordinator = usize::from(zenohd.is_some());
    let ok = tokio::task::block_in_place(|| wait_exit(&mut children[coordinator], Duration::from_secs(240)));
    assert!(ok, "the coordinator failed");
    stop_all(&mut children);
    assert_eq!(summary(&out), want, "the run over TLS differs");
    let mut heard = Vec::new();
    for sub in [&progress, &artifacts, &batches] {
        while let Ok(Some(s)) = sub.try_recv() {
            heard.push(String::from_utf8_lossy(&s.payload().to_bytes()).into_owned());
        }
    }
    assert!(!heard.is_empty(), "the observer heard the run's own progress");
    assert!(
        heard.iter().all(|h| !h.contains("FORGED")),
        "a forged message got through: {heard:?}"
    );
    let log = std::fs::read_to_string(out.join("progress.jsonl")).unwrap();
    let last: serde_json::Value = serde_json::from_str(log.lines().last().unwrap()).unwrap();
    // Of the four forged results only one was let through, by design: s1's
    // own key (s1 may publish there), and the coordinator refused it, since
    // its payload names s2; once a round for each round that reached it. The
    // others (s1 as s2, the observer as either) never reached it: they
    // would be counted under other reasons.
    let reasons = last["rejected_by_reason"].as_object().cloned().unwrap_or_default();
    assert_eq!(reasons.keys().collect::<Vec<_>>(), ["impersonation"], "{last}");
    let n = reasons["impersonation"].as_u64().unwrap();
    assert!(
        (1..=rounds).contains(&n),
        "{n} impersonations from {rounds} rounds: {last}"
    );
    for s in [observer, s2, as_s1, as_obs] {
        let _ = s.close().await;
    }
}

/// Python with the `zenoh` and `jsonschema` packages: `$CAMBRAIN_PYTHON`
/// (`.ci/run` makes a virtual environment with them) or `python3`. `None`
/// (the test says SKIPPED) without them, unless `CAMBRAIN_REQUIRE_PYTHON`.
fn python() -> Option<String> {
    let py = std::env::var("CAMBRAIN_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import zenoh, jsonschema"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return Some(py);
    }
    cambrain_tests::cannot_run("the_python_client_reads_a_live_run_and_every_file_fits_its_json_schema", &format!("{py} lacks the zenoh or jsonschema package (pip install eclipse-zenoh==1.10.2 jsonschema, or set CAMBRAIN_PYTHON)"), "CAMBRAIN_REQUIRE_PYTHON");
    None
}

#[test]
fn the_python_client_reads_a_live_run_and_every_file_fits_its_json_schema() {
    let Some(py) = python() else { return };
    let root = cambrain_tests::workspace();
    let client = root.join("clients/python/cambrain_client.py");
    let validate = root.join("clients/python/validate.py");
    let schema = |n: &str| root.join(format!("protocol/schemas/{n}.schema.json"));
    let dir = scratch("e2e-python");
    // What a finished run writes fits the schemas.
    let exp = experiment(&dir, 4);
    reference(&dir, &exp);
    let done = dir.join("ref");
    let artifacts: Vec<PathBuf> = std::fs::read_dir(done.join("artifacts"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(artifacts.len(), 2);
    let check = |schema: PathBuf, files: &[PathBuf]| {
        let o = Command::new(&py)
            .arg(&validate)
            .arg(schema)
            .args(files)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{text}{}", String::from_utf8_lossy(&o.stderr));
        assert!(text.lines().count() >= files.len(), "{text}");
    };
    check(schema("progress"), &[done.join("progress.jsonl")]);
    check(schema("summary"), &[done.join("summary.json")]);
    check(schema("artifact"), &artifacts);
    // A live run, its second module long enough to look at.
    let text = std::fs::read_to_string(&exp).unwrap();
    let at = text.rfind("max_generations = 4").unwrap();
    std::fs::write(
        &exp,
        format!("{}max_generations = 500{}", &text[..at], &text[at + 19..]),
    )
    .unwrap();
    let out = dir.join("live");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let mut children = vec![
        spawn(&[
            "coordinator",
            "--listen",
            &ep,
            "--experiment",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        spawn_worker(&ep, "pyw", &[]),
    ];
    wait_until("the second module", Duration::from_secs(180), || {
        std::fs::read_to_string(out.join("progress.jsonl")).is_ok_and(|t| t.contains("\"follow_light\""))
    });
    let ask = |args: &[&str]| -> String {
        let o = Command::new(&py)
            .arg(&client)
            .args(["--connect", &ep])
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "client {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert_eq!(ask(&["workers"]).trim(), "pyw");
    let status: serde_json::Value = serde_json::from_str(ask(&["status"]).trim()).unwrap();
    assert_eq!(status["key"], "cambrain/e2e-11/status");
    assert_eq!(status["status"]["run"], "e2e-11");
    let lines = ask(&["follow", "--count", "2"]);
    let lines: Vec<serde_json::Value> = lines.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    assert!(lines
        .iter()
        .all(|l| l["run"] == "e2e-11" && l["module"] == "follow_light"));
    let fetched = dir.join("fetched.json");
    std::fs::write(&fetched, ask(&["artifact", "e2e-11", "avoid_obstacle"])).unwrap();
    stop_all(&mut children);
    check(schema("artifact"), std::slice::from_ref(&fetched));
    let a: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&fetched).unwrap()).unwrap();
    let on_disk = std::fs::read_dir(out.join("artifacts"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let b: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(on_disk).unwrap()).unwrap();
    assert_eq!(a, b, "the artifact over zenoh is the one on disk");
}

/// Three network namespaces made for one test, as three hosts: `c` (the
/// coordinator) linked by a veth pair to each of `a` and `b` (workers), on
/// 10.231.N.0/24 with N = 2 tag + 1 and 2 tag + 2 (so that tests running at
/// once each have their own). Removed when dropped.
struct Hosts {
    names: [String; 3],
    tag: u8,
}

impl Hosts {
    fn ip(args: &[&str]) -> bool {
        Command::new("ip").args(args).status().is_ok_and(|s| s.success())
    }

    /// `None` (the test says SKIPPED) where namespaces cannot be made.
    fn make(test: &str, tag: u8) -> Option<Hosts> {
        let id = std::process::id() % 100_000;
        let names = [
            format!("cb{id}{tag}c"),
            format!("cb{id}{tag}a"),
            format!("cb{id}{tag}b"),
        ];
        let hosts = Hosts { names, tag };
        let [c, a, b] = &hosts.names;
        if !Self::ip(&["netns", "add", c]) {
            cambrain_tests::cannot_run(
                test,
                "cannot make network namespaces (needs root and iproute2)",
                "CAMBRAIN_REQUIRE_NETNS",
            );
            return None;
        }
        for (h, w) in [(1, a), (2, b)] {
            let k = hosts.subnet(h);
            let (here, there) = (format!("{w}c"), format!("{w}w"));
            let ok = Self::ip(&["netns", "add", w])
                && Self::ip(&["link", "add", &here, "type", "veth", "peer", "name", &there])
                && Self::ip(&["link", "set", &here, "netns", c])
                && Self::ip(&["link", "set", &there, "netns", w])
                && Self::ip(&["-n", c, "addr", "add", &format!("10.231.{k}.1/24"), "dev", &here])
                && Self::ip(&["-n", w, "addr", "add", &format!("10.231.{k}.2/24"), "dev", &there])
                && Self::ip(&["-n", c, "link", "set", &here, "up"])
                && Self::ip(&["-n", w, "link", "set", &there, "up"])
                && Self::ip(&["-n", w, "link", "set", "lo", "up"]);
            assert!(ok, "setting up the link to {w}");
        }
        assert!(Self::ip(&["-n", c, "link", "set", "lo", "up"]));
        Some(hosts)
    }

    /// The third byte of worker host `h`'s subnet.
    fn subnet(&self, h: usize) -> usize {
        2 * self.tag as usize + h
    }

    /// Host `c`'s address as worker host `h` (1: a, 2: b) reaches it.
    fn coordinator_ip(&self, h: usize) -> String {
        format!("10.231.{}.1", self.subnet(h))
    }

    /// `cambrain ARGS` on host `h` (0: c, 1: a, 2: b), its stderr to `log`.
    fn spawn(&self, h: usize, args: &[&str], log: &Path) -> Proc {
        self.spawn_program(h, &cambrain_bin(), args, log)
    }

    /// A one-thread worker `id` on host `h`, connected to `port` on host `c`,
    /// with `extra` arguments.
    fn worker(&self, h: usize, port: &str, id: &str, extra: &[&str], log: &Path) -> Proc {
        let to = format!("tcp/{}:{port}", self.coordinator_ip(h));
        let mut args = vec!["worker", "--connect", &to, "--threads", "1", "--id", id];
        args.extend_from_slice(extra);
        self.spawn(h, &args, log)
    }

    /// `PROGRAM ARGS` on host `h`, its stderr to `log`.
    fn spawn_program(&self, h: usize, program: &Path, args: &[&str], log: &Path) -> Proc {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.names[h]]).arg(program).args(args);
        spawn_logged(c, log)
    }

    /// Cuts worker host `h`'s link for 10 s (longer than the 3 s lease) and
    /// restores it; asserts that its worker was not counted during the cut
    /// and serves again after it, in the run writing to `out`.
    fn cut_and_rejoin(&self, h: usize, out: &Path) {
        self.link(h, false);
        std::thread::sleep(Duration::from_secs(10));
        let cut_lines = progress_lines(out);
        let alone = progress_field(out, "workers");
        self.link(h, true);
        assert!(
            alone.last().is_some_and(|&w| w < 2.0),
            "with host {h} cut off its worker should not be counted: {alone:?}"
        );
        wait_until("the cut host's worker serving again", Duration::from_secs(120), || {
            progress_lines(out) > cut_lines && workers_now(out) >= 2.0
        });
    }

    /// Cuts (or restores) worker host `h`'s link.
    fn link(&self, h: usize, up: bool) {
        let w = &self.names[h];
        assert!(Self::ip(&[
            "-n",
            w,
            "link",
            "set",
            &format!("{w}w"),
            if up { "up" } else { "down" }
        ]));
    }
}

impl Drop for Hosts {
    /// Kills whatever still runs on the hosts (a test that failed midway
    /// leaves its processes there), then removes the namespaces.
    fn drop(&mut self) {
        for n in &self.names {
            if let Ok(o) = Command::new("ip").args(["netns", "pids", n]).output() {
                for pid in String::from_utf8_lossy(&o.stdout).split_whitespace() {
                    let _ = Command::new("kill").args(["-9", pid]).status();
                }
            }
        }
        for n in &self.names {
            let _ = Command::new("ip").args(["netns", "del", n]).status();
        }
    }
}

/// Kills `child` (SIGKILL), starts `restart` 4 s later and waits for the
/// next progress line of `out`; returns the new process and the time from
/// the kill to that line.
fn kill_and_restart(mut child: Proc, out: &Path, restart: impl FnOnce() -> Proc) -> (Proc, Duration) {
    child.kill().unwrap();
    let _ = child.wait();
    let killed = Instant::now();
    let before = progress_lines(out);
    std::thread::sleep(Duration::from_secs(4));
    let started = restart();
    wait_until("progress after the restart", Duration::from_secs(120), || {
        progress_lines(out) > before
    });
    (started, killed.elapsed())
}

/// Field `key` of every progress line of `out`, as a number.
fn progress_field(out: &Path, key: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(out.join("progress.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()[key]
                .as_f64()
                .unwrap()
        })
        .collect()
}

/// The longest gap, in run time (`elapsed_s`), between two progress lines
/// of `out`.
fn longest_pause(out: &Path) -> f64 {
    let t = progress_field(out, "elapsed_s");
    t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
}

#[test]
fn across_three_hosts_a_cut_link_and_a_killed_coordinator_leave_the_summary_unchanged() {
    let dir = scratch("e2e-hosts");
    let exp = experiment(&dir, 40);
    let want = reference(&dir, &exp);
    let Some(hosts) = Hosts::make(
        "across_three_hosts_a_cut_link_and_a_killed_coordinator_leave_the_summary_unchanged",
        0,
    ) else {
        return;
    };
    let port = free_port().to_string();
    let listen = format!("tcp/0.0.0.0:{port}");
    let e = exp.to_str().unwrap();
    let worker = |h: usize, log: &Path| hosts.worker(h, &port, &format!("host{h}"), &[], log);
    // 1. A worker's link is cut for 10 s (longer than the 3 s lease).
    let out = dir.join("cut");
    let o = out.to_str().unwrap();
    let mut coord = hosts.spawn(
        0,
        &["coordinator", "--listen", &listen, "--experiment", e, "--out", o],
        &dir.join("c1.log"),
    );
    let mut workers = vec![worker(1, &dir.join("a1.log")), worker(2, &dir.join("b1.log"))];
    wait_until("a few generations across hosts", Duration::from_secs(120), || {
        progress_lines(&out) >= 4
    });
    hosts.link(1, false);
    std::thread::sleep(Duration::from_secs(10));
    hosts.link(1, true);
    assert!(
        wait_exit(&mut coord, Duration::from_secs(240)),
        "the coordinator failed after the cut"
    );
    stop_all(&mut workers);
    assert_eq!(summary(&out), want, "a cut link changed the run");
    // 2. The coordinator is killed and started again 4 s later.
    let out = dir.join("kill");
    let o = out.to_str().unwrap();
    let args = ["coordinator", "--listen", &listen, "--experiment", e, "--out", o];
    let coord = hosts.spawn(0, &args, &dir.join("c2.log"));
    let mut workers = vec![worker(1, &dir.join("a2.log")), worker(2, &dir.join("b2.log"))];
    wait_until("a few generations", Duration::from_secs(120), || {
        progress_lines(&out) >= 4
    });
    let mut resume = args.to_vec();
    resume.push("--resume");
    let (mut coord, recovery) = kill_and_restart(coord, &out, || hosts.spawn(0, &resume, &dir.join("c3.log")));
    assert!(
        wait_exit(&mut coord, Duration::from_secs(240)),
        "the resumed coordinator failed"
    );
    stop_all(&mut workers);
    assert_eq!(summary(&out), want, "a killed coordinator changed the run");
    eprintln!(
        "recovery: {:.1} s from the kill to the first progress line after the restart (4 s of it the pause before restarting); the longest gap between generations in the cut-link run: {:.1} s of run time",
        recovery.as_secs_f64(),
        longest_pause(&dir.join("cut"))
    );
    drop(hosts);
}

/// `make-certs.sh --transport tls`: TLS over TCP, for networks without UDP.
/// A short run only: zenoh 1.10's TLS link reads and writes one rustls
/// stream from two threads (zenoh #2557); under long two-way traffic its
/// links drop and, rarely, a process crashes (deploy/secure/README.md).
#[test]
fn over_tls_on_tcp_with_mutual_tls_and_the_acl_a_run_completes() {
    let dir = scratch("e2e-tls");
    let port = free_port().to_string();
    let Some(certs) = make_certs(
        &dir,
        "over_tls_on_tcp_with_mutual_tls_and_the_acl_a_run_completes",
        &["--worker", "t1", "--port", &port, "--transport", "tls"],
    ) else {
        return;
    };
    let coordinator = std::fs::read_to_string(certs.join("coordinator.json5")).unwrap();
    assert!(
        coordinator.contains(&format!("\"tls/0.0.0.0:{port}\"")),
        "{coordinator}"
    );
    let exp = experiment(&dir, 6);
    let want = reference(&dir, &exp);
    let out = dir.join("run");
    let ep = format!("tls/127.0.0.1:{port}");
    let mut children = start_secured(&certs, &ep, &exp, &out, "t1", false);
    assert!(
        wait_exit(&mut children[0], Duration::from_secs(240)),
        "the coordinator over TLS failed"
    );
    stop_all(&mut children);
    assert_eq!(summary(&out), want, "TLS changed the run");
}

#[test]
fn with_user_password_authentication_only_known_users_connect() {
    let dir = scratch("e2e-usrpwd");
    // Long enough that the coordinator is still up for the status queries.
    let exp = experiment(&dir, 40);
    let want = reference(&dir, &exp);
    let users = dir.join("users.txt");
    std::fs::write(&users, "worker1:w1-secret\nobserver:look-only\n").unwrap();
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let out = dir.join("out");
    let creds = |user: &str, password: &str| {
        [
            "--cfg".to_string(),
            format!("transport/auth/usrpwd/user:\"{user}\""),
            "--cfg".to_string(),
            format!("transport/auth/usrpwd/password:\"{password}\""),
        ]
    };
    let dict = format!("transport/auth/usrpwd/dictionary_file:\"{}\"", users.display());
    let coordinator = spawn(&[
        "coordinator",
        "--listen",
        &ep,
        "--cfg",
        &dict,
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let worker_creds = creds("worker1", "w1-secret");
    let mut worker_args = vec!["worker", "--connect", &ep, "--id", "w1", "--threads", "1"];
    worker_args.extend(worker_creds.iter().map(String::as_str));
    let mut children = vec![coordinator, spawn(&worker_args)];
    wait_until("a generation with a password", Duration::from_secs(120), || {
        progress_lines(&out) >= 1
    });
    let status = |extra: &[String]| {
        let mut c = Command::new(cambrain_bin());
        c.args(["status", "--connect", &ep, "--run", "e2e-11"]).args(extra);
        c.output().unwrap()
    };
    let known = status(&creds("observer", "look-only"));
    assert!(known.status.success(), "{}", String::from_utf8_lossy(&known.stderr));
    let s: serde_json::Value = serde_json::from_slice(&known.stdout).unwrap();
    assert_eq!(s["run"], "e2e-11");
    for (what, extra) in [
        ("no credentials", Vec::new()),
        ("a wrong password", creds("observer", "guess").to_vec()),
        ("an unknown user", creds("mallory", "look-only").to_vec()),
    ] {
        let o = status(&extra);
        assert!(
            !o.status.success(),
            "{what}: connected and got {}",
            String::from_utf8_lossy(&o.stdout)
        );
        assert!(
            o.stdout.is_empty(),
            "{what}: printed {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
    assert!(
        wait_exit(&mut children[0], Duration::from_secs(240)),
        "the coordinator with a password failed"
    );
    stop_all(&mut children);
    assert_eq!(summary(&out), want, "authentication changed the run");
}

/// The zenohd of `deploy/router/install.sh`: `CAMBRAIN_ZENOHD`, else
/// `zenohd` on the PATH, else the script's default place; `None` (and
/// `test` says SKIPPED) where there is none.
fn zenohd_or_skip(test: &str) -> Option<PathBuf> {
    let found = if let Some(p) = std::env::var_os("CAMBRAIN_ZENOHD") {
        Some(PathBuf::from(p))
    } else {
        let on_path = std::env::var_os("PATH")
            .into_iter()
            .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
            .map(|d| d.join("zenohd"));
        let home = std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/cambrain-router/bin/zenohd"));
        on_path.chain(home).find(|p| p.is_file())
    };
    if found.is_none() {
        cambrain_tests::cannot_run(
            test,
            "no zenohd (deploy/router/install.sh installs it; or set CAMBRAIN_ZENOHD)",
            "CAMBRAIN_REQUIRE_ZENOHD",
        );
    }
    found
}

/// `PROGRAM ARGS` on this host, its stderr to `log`.
fn spawn_program(program: &Path, args: &[&str], log: &Path) -> Proc {
    let mut c = Command::new(program);
    c.args(args);
    spawn_logged(c, log)
}

/// Starts `command` with its stderr to `log` (and its stdout nowhere).
fn spawn_logged(mut command: Command, log: &Path) -> Proc {
    command
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .map(Proc::from)
        .unwrap()
}

/// `curl URL` on host `h`: the HTTP body, parsed as JSON.
fn curl_json(hosts: &Hosts, h: usize, url: &str) -> serde_json::Value {
    let out = Command::new("ip")
        .args(["netns", "exec", &hosts.names[h], "curl", "-sS", "--max-time", "10", url])
        .output()
        .expect("curl runs");
    assert!(
        out.status.success(),
        "curl {url}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("curl {url}: {e}: {}", String::from_utf8_lossy(&out.stdout)))
}

#[test]
fn through_a_standalone_zenohd_a_cut_link_and_a_killed_router_leave_the_summary_unchanged_and_artifacts_outlive_the_coordinator(
) {
    const TEST: &str = "through_a_standalone_zenohd_a_cut_link_and_a_killed_router_leave_the_summary_unchanged_and_artifacts_outlive_the_coordinator";
    let Some(zenohd) = zenohd_or_skip(TEST) else { return };
    let dir = scratch("e2e-zenohd");
    // Long enough, with paced workers, that the run outlasts the cut, the
    // rejoin and the kill.
    let exp = experiment(&dir, 200);
    let want = reference(&dir, &exp);
    let Some(hosts) = Hosts::make(TEST, 1) else { return };
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/router/zenohd.json5");
    let (port, http) = (free_port(), free_port());
    let router_args = [
        "-c".to_string(),
        config.to_str().unwrap().to_string(),
        "--cfg".into(),
        format!("listen/endpoints:[\"tcp/0.0.0.0:{port}\"]"),
        "--cfg".into(),
        format!("plugins/rest/http_port:{http}"),
    ];
    let router_args: Vec<&str> = router_args.iter().map(String::as_str).collect();
    let start_router = |log: &str| hosts.spawn_program(0, &zenohd, &router_args, &dir.join(log));
    let router = start_router("zenohd1.log");
    // The coordinator beside zenohd, the workers on the other two hosts:
    // everyone connects to zenohd, nobody to anybody else.
    let out = dir.join("out");
    let here = format!("tcp/127.0.0.1:{port}");
    let mut coord = hosts.spawn(
        0,
        &[
            "coordinator",
            "--mode",
            "client",
            "--connect",
            &here,
            "--experiment",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &dir.join("c.log"),
    );
    let mut workers: Vec<Proc> = (1..=2)
        .map(|h| {
            hosts.worker(
                h,
                &port.to_string(),
                &format!("zhost{h}"),
                &["--pace-ms", PACE_MS],
                &dir.join(format!("w{h}.log")),
            )
        })
        .collect();
    wait_until("both workers serving through zenohd", Duration::from_secs(120), || {
        workers_now(&out) >= 2.0
    });
    // REST, from a worker's host: the status answers through zenohd.
    let url = |h: usize, key: &str| format!("http://{}:{http}/{key}", hosts.coordinator_ip(h));
    let status = curl_json(&hosts, 1, &url(1, "cambrain/e2e-11/status"));
    assert_eq!(status[0]["key"], "cambrain/e2e-11/status", "{status}");
    assert_eq!(status[0]["value"]["run"], "e2e-11", "{status}");
    // Host a's link is cut for 10 s, longer than the 3 s lease: its worker
    // is dropped, then comes back and serves again.
    hosts.cut_and_rejoin(1, &out);
    // zenohd is killed and started again 4 s later.
    let (mut router, recovery) = kill_and_restart(router, &out, || start_router("zenohd2.log"));
    assert!(
        wait_exit(&mut coord, Duration::from_secs(300)),
        "the coordinator failed after zenohd's restart"
    );
    stop_all(&mut workers);
    assert_eq!(summary(&out), want, "a killed zenohd changed the run");
    // The coordinator is gone; zenohd's storage still has every module, for
    // REST and for `cambrain artifacts get`.
    let stored = curl_json(&hosts, 2, &url(2, "cambrain/e2e-11/artifact/*"));
    let mut keys: Vec<&str> = stored
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["key"].as_str().unwrap())
        .collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "cambrain/e2e-11/artifact/avoid_obstacle",
            "cambrain/e2e-11/artifact/follow_light"
        ],
        "{stored}"
    );
    for module in ["avoid_obstacle", "follow_light"] {
        let file = std::fs::read_dir(out.join("artifacts"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| {
                p.file_name()
                    .unwrap()
                    .to_str()
                    .unwrap()
                    .starts_with(&format!("{module}-"))
            })
            .unwrap();
        let on_disk: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        let o = Command::new("ip")
            .args(["netns", "exec", &hosts.names[1]])
            .arg(cambrain_bin())
            .args(["artifacts", "get", module, "--run", "e2e-11", "--connect"])
            .arg(format!("tcp/{}:{port}", hosts.coordinator_ip(1)))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "artifacts get {module}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let fetched: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(fetched, on_disk, "{module} from zenohd's storage is the file");
    }
    let _ = router.kill();
    let _ = router.wait();
    let most = progress_field(&out, "workers").into_iter().fold(0.0, f64::max);
    eprintln!(
        "zenohd: {:.1} s from its kill to the first progress line after its restart (4 s of it the pause before restarting); at most {most} of the 2 workers served at once",
        recovery.as_secs_f64()
    );
    drop(hosts);
}

/// Field `workers` of the last progress line of `out` (0 before the first).
/// What the workers of a test that cuts a link and then restarts zenohd
/// wait before answering each batch (hidden `worker --pace-ms`): the three
/// batches of a generation (10 genomes, 4 a batch) on two one-thread
/// workers take at least 100 ms,
/// so the run of 405 generations lasts 40 s or more on any machine (100 s
/// here), longer than the cut, the rejoin and the restart. Unpaced, it took
/// 10 s here and ended during the cut.
const PACE_MS: &str = "50";

fn workers_now(out: &Path) -> f64 {
    if !out.join("progress.jsonl").exists() {
        return 0.0;
    }
    progress_field(out, "workers").last().copied().unwrap_or(0.0)
}

#[test]
fn across_three_hosts_through_zenohd_over_quic_with_mutual_tls_a_cut_link_leaves_the_summary_unchanged() {
    const TEST: &str =
        "across_three_hosts_through_zenohd_over_quic_with_mutual_tls_a_cut_link_leaves_the_summary_unchanged";
    let Some(zenohd) = zenohd_or_skip(TEST) else { return };
    let dir = scratch("e2e-zenohd-quic");
    // Long enough, with paced workers, that the run outlasts the cut and
    // the rejoin.
    let exp = experiment(&dir, 200);
    let want = reference(&dir, &exp);
    let Some(hosts) = Hosts::make(TEST, 2) else { return };
    // The set-up of deploy/secure/README.md for a router in the middle:
    // one make-certs.sh call names every address the router is reached by.
    let port = free_port().to_string();
    let (ip_a, ip_b) = (hosts.coordinator_ip(1), hosts.coordinator_ip(2));
    let mut args: Vec<&str> = "--router --worker h1 --worker h2 --observer me --port"
        .split(' ')
        .collect();
    args.extend([port.as_str(), "--host", &ip_a, "--host", &ip_b]);
    let Some(certs) = make_certs(&dir, TEST, &args) else {
        return;
    };
    let cfg = |n: &str| certs.join(format!("{n}.json5")).to_str().unwrap().to_string();
    let mut router = hosts.spawn_program(0, &zenohd, &["-c", &cfg("router")], &dir.join("zenohd.log"));
    let mut workers: Vec<Proc> = (1..=2)
        .map(|h| {
            let to = format!("quic/{}:{port}", hosts.coordinator_ip(h));
            let (id, config) = (format!("h{h}"), cfg(&format!("worker-h{h}")));
            let args = [
                "worker",
                "--config",
                &config,
                "--connect",
                &to,
                "--id",
                &id,
                "--threads",
                "1",
                "--pace-ms",
                PACE_MS,
            ];
            hosts.spawn(h, &args, &dir.join(format!("w{h}.log")))
        })
        .collect();
    // The workers start first (a pool waiting for runs) and say whom they
    // reach while no coordinator is there.
    let logs = [dir.join("w1.log"), dir.join("w2.log")];
    wait_until("both workers waiting at the router", Duration::from_secs(60), || {
        logs.iter().all(|l| {
            std::fs::read_to_string(l)
                .is_ok_and(|t| t.contains("connected to router") && t.contains("waiting for a coordinator"))
        })
    });
    let out = dir.join("out");
    let (e, o) = (exp.to_str().unwrap(), out.to_str().unwrap());
    let mut coord = hosts.spawn(
        0,
        &[
            "coordinator",
            "--config",
            &cfg("coordinator"),
            "--experiment",
            e,
            "--out",
            o,
        ],
        &dir.join("c.log"),
    );
    // Both workers, on their own hosts, join through the router.
    wait_until(
        "both workers serving through the secured zenohd",
        Duration::from_secs(120),
        || workers_now(&out) >= 2.0,
    );
    // An observer on host b reads the status with its certificate.
    let status = Command::new("ip")
        .args(["netns", "exec", &hosts.names[2]])
        .arg(cambrain_bin())
        .args(["status", "--config", &cfg("observer-me"), "--connect"])
        .arg(format!("quic/{ip_b}:{port}"))
        .args(["--run", "e2e-11"])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let s: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
    assert_eq!(s["run"], "e2e-11", "{s}");
    // Host a's link is cut for 10 s, longer than the 3 s lease: its worker
    // is dropped, then comes back and serves again.
    hosts.cut_and_rejoin(1, &out);
    assert!(
        wait_exit(&mut coord, Duration::from_secs(300)),
        "the coordinator failed after the cut"
    );
    stop_all(&mut workers);
    let _ = router.kill();
    let _ = router.wait();
    assert_eq!(summary(&out), want, "a cut link changed the run");
    drop(hosts);
}

#[test]
fn deploy_cluster_sh_starts_a_coordinator_and_workers_and_stops_them() {
    let dir = scratch("e2e-cluster-sh");
    let exp = experiment(&dir, 4);
    let want = reference(&dir, &exp);
    let script = cambrain_tests::workspace().join("deploy/cluster.sh");
    let (state, out) = (dir.join("cluster"), dir.join("out"));
    let listen = format!("tcp/127.0.0.1:{}", free_port());
    let sh = |args: &[&str]| {
        let o = Command::new("bash")
            .arg(&script)
            .args(args)
            .env("CAMBRAIN", cambrain_bin())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "cluster.sh {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let d = state.to_str().unwrap();
    sh(&[
        "start",
        "--workers",
        "2",
        "--pin",
        "--listen",
        &listen,
        "--dir",
        d,
        "--",
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    sh(&["wait", "--dir", d]);
    assert_eq!(summary(&out), want, "pinned workers give the same run");
    let up = sh(&["status", "--dir", d]);
    assert_eq!(
        up.matches(" up").count(),
        2,
        "the two --follow workers wait for the next run: {up}"
    );
    // --pin: each worker process kept on one CPU, a different one each
    // where there are two.
    if cfg!(target_os = "linux") {
        let on: Vec<String> = std::fs::read_to_string(state.join("pids"))
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("worker-"))
            .filter_map(|l| l.split_whitespace().nth(1))
            .map(|pid| {
                let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
                let list = status.lines().find_map(|l| l.strip_prefix("Cpus_allowed_list:"));
                list.unwrap().trim().to_string()
            })
            .collect();
        assert_eq!(on.len(), 2);
        assert!(
            on.iter().all(|c| c.parse::<usize>().is_ok()),
            "each worker on one CPU: {on:?}"
        );
        if std::thread::available_parallelism().map_or(1, |n| n.get()) >= 2 {
            assert_ne!(on[0], on[1], "two workers, two CPUs");
        }
    }
    sh(&["stop", "--dir", d]);
    let pids: Vec<u32> = std::fs::read_to_string(state.join("pids")).map_or(vec![], |t| {
        t.lines()
            .filter_map(|l| l.split_whitespace().nth(1)?.parse().ok())
            .collect()
    });
    assert!(pids.is_empty(), "stop forgets what it stopped");
    for k in 1..=2 {
        let log = std::fs::read_to_string(state.join(format!("worker-{k}.log"))).unwrap();
        assert!(log.contains(": stopped"), "worker {k} stopped cleanly: {log}");
    }
}

#[test]
fn a_worker_refuses_a_task_over_its_budget_and_says_so() {
    let dir = scratch("e2e-budget");
    let exp = experiment(&dir, 4);
    let out = dir.join("run");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let log = dir.join("worker.log");
    let mut coord = spawn(&[
        "coordinator",
        "--listen",
        &ep,
        "--experiment",
        exp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut worker = Command::new(cambrain_bin())
        .args([
            "worker",
            "--connect",
            &ep,
            "--threads",
            "1",
            "--id",
            "thrifty",
            "--max-work",
            "1000",
        ])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .map(Proc::from)
        .unwrap();
    wait_until("the refusal in the worker's log", Duration::from_secs(60), || {
        std::fs::read_to_string(&log).is_ok_and(|t| t.contains("refusing a batch"))
    });
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(
        text.contains("over this worker's budget of 1000 (--max-work)"),
        "{text}"
    );
    assert_eq!(progress_lines(&out), 0, "nothing was evaluated");
    let _ = worker.kill();
    let _ = worker.wait();
    let _ = coord.kill();
    let _ = coord.wait();
}
