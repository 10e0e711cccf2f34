//! `cambrain bench`: speed on this machine, side by side in one run.
//!
//! Every figure is measured on one core by running a loop for a fixed wall
//! time. Fast and oracle run in alternating short rounds, and the report
//! gives the median over the rounds, so a ratio is taken under the same load.
//! Ratios are what to compare between machines; absolute rates move with
//! the machine's load.

use std::hint::black_box;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use cambrain_brain::oracle::initial_activations;
use cambrain_brain::{grow, BrainConfig, Chromosome, Dims, FastNet, IoLayout, Network, OracleNet, SignalParams};
use cambrain_coordinator::service::ServiceOptions;
use cambrain_core::dispatch::DispatchParams;
use cambrain_core::engine::Engine;
use cambrain_core::experiment::Experiment;
use cambrain_eval::arenas::{default_avoid_task, obstacle_arena};
use cambrain_eval::{evaluate_with, Options};
use cambrain_khepera::{Object, ObjectKind, Pose, Robot, World};
use cambrain_protocol::report::Progress;
use clap::Args as ClapArgs;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde_json::{json, Map, Value};

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Wall time per measurement, in seconds.
    #[arg(long, default_value_t = 1.5)]
    seconds: f64,
    /// Measure only evaluations (for profiling).
    #[arg(long, hide = true)]
    evals_only: bool,
    /// Leave out the dispatch section (it runs the service: about two minutes).
    #[arg(long)]
    no_dispatch: bool,
    /// Measure one dispatch figure alone, for profiling: `null64` (null
    /// evaluations with 64 workers), `two-workers` (1 then 2 worker
    /// processes, real evaluator, one round) or `ceiling` (the 2-thread
    /// ceiling beside the same evaluations in 2 processes). With
    /// `CAMBRAIN_BENCH_MARKS` set, each run prints each generation's time
    /// (from close to close) and evaluations on stderr, with the share of
    /// the cores each process was on a CPU. That share is read as each
    /// progress line arrives: with `CAMBRAIN_BENCH_CHECKPOINT_MS=0` a line
    /// a generation, else in bursts, as lines wait for their checkpoint.
    #[arg(long, hide = true)]
    only: Option<String>,
}

/// Runs `f` (which does `unit` units of work per call) until `budget` has
/// passed; returns units per second.
fn rate(budget: Duration, unit: f64, mut f: impl FnMut()) -> f64 {
    f(); // warm up
    let start = Instant::now();
    let mut n = 0u64;
    while n == 0 || start.elapsed() < budget {
        f();
        n += 1;
    }
    n as f64 * unit / start.elapsed().as_secs_f64()
}

fn ca_rates(dims: Dims, params: SignalParams, budget: Duration) -> (f64, f64, f64) {
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let chromo = Chromosome::random(dims, 0.08, &mut rng);
    let io = IoLayout::border(dims, 9, 4).expect("the bench spaces fit 9 inputs and 4 outputs");
    let grown = grow(&chromo, &io).expect("a random chromosome of the right length grows");
    let init = initial_activations(&grown, &params, &mut rng);
    let inputs: Vec<u32> = (0..1024).map(|_| rng.random::<u32>() & 0x1ff).collect();
    let cells = dims.cells() as f64;
    const STEPS: usize = 64;
    let run = |net: &mut dyn Network, budget: Duration| {
        net.reset(&init);
        let mut k = 0;
        rate(budget, cells * STEPS as f64, || {
            for _ in 0..STEPS {
                black_box(net.step(inputs[k & 1023]));
                k += 1;
            }
        })
    };
    let (mut fast_net, mut oracle_net) = (FastNet::new(&grown, params), OracleNet::new(&grown, params));
    let round = budget / ROUNDS as u32;
    let (mut fast, mut oracle, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let f = run(&mut fast_net, round);
        let o = run(&mut oracle_net, round);
        fast.push(f);
        oracle.push(o);
        ratio.push(f / o);
    }
    (median(fast), median(oracle), median(ratio))
}

/// Rounds of a side-by-side measurement.
const ROUNDS: usize = 7;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn robot_rate(budget: Duration) -> f64 {
    let mut objects = obstacle_arena().objects;
    objects.push(Object {
        kind: ObjectKind::LampOn,
        x: 850,
        y: 150,
        alpha_deg: 0,
    });
    let world = World::from_objects("bench", objects);
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mut robot = Robot::new(Pose::from_degrees(150.0, 850.0, 30.0));
    const STEPS: usize = 1000;
    rate(budget, STEPS as f64, || {
        for _ in 0..STEPS {
            let s = robot.sense(&world, &mut rng, true);
            let l = (s.ir[0] as i32 + s.ir[1] as i32 + s.ir[2] as i32) / 200 + (500 - s.light[1] as i32) / 100;
            let r = (s.ir[3] as i32 + s.ir[4] as i32 + s.ir[5] as i32) / 200 + (500 - s.light[4] as i32) / 100;
            robot.act(&world, 6 + l - r, 6 + r - l, &mut rng, true);
        }
    })
}

fn eval_rate(budget: Duration, prune: bool) -> f64 {
    let task = default_avoid_task();
    let cfg = BrainConfig::default();
    let dims = cfg.space().expect("the default space is valid");
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let chromos: Vec<Chromosome> = (0..16).map(|_| Chromosome::random(dims, 0.08, &mut rng)).collect();
    let mut k = 0;
    rate(budget, 1.0, || {
        let opts = Options { record: false, prune };
        let e = evaluate_with(&cfg, &chromos[k % chromos.len()], &task, k as u64, opts)
            .expect("the default task evaluates");
        black_box(e.fitness);
        k += 1;
    })
}

/// Evaluations per second on two threads at once over one thread alone,
/// in process, of what the workers of a [`service_rate`] run of `exp`
/// evaluate: its brain, its first task and its first generation's genomes.
/// What two cores give that evaluation at best (the evaluation of
/// [`eval_rate`], a 24x24 brain in another arena, can scale differently).
/// With `pinned` CPUs (two of them), each thread is pinned to one, as
/// `cambrain worker --cpus` pins its evaluation threads, and the one
/// thread alone to the first.
fn threads_ratio(exp: &Experiment, budget: Duration, pinned: Option<[usize; 2]>) -> f64 {
    let engine = Engine::new(exp.clone(), "ceiling");
    let on = |cpu: Option<usize>| {
        if let Some(c) = cpu {
            cambrain_worker::affinity::pin_current_thread(c).expect("the bench pins to a CPU it may use");
        }
        one_thread_rate(&engine, budget)
    };
    let cpu = |k: usize| pinned.map(|p| p[k]);
    std::thread::scope(|s| {
        let one = s.spawn(|| on(cpu(0))).join().expect("a bench thread");
        let a = s.spawn(|| on(cpu(0)));
        let b = s.spawn(|| on(cpu(1)));
        (a.join().expect("a bench thread") + b.join().expect("a bench thread")) / one
    })
}

/// Two CPUs this process may use, to pin two workers or threads to: `None`
/// where threads cannot be pinned or fewer than two CPUs are there.
fn two_cpus() -> Option<[usize; 2]> {
    match cambrain_worker::affinity::allowed().ok()?.as_slice() {
        [a, b, ..] => Some([*a, *b]),
        _ => None,
    }
}

/// Evaluations per second on this thread of `engine`'s brain, first task
/// and first generation's genomes (see [`threads_ratio`]).
fn one_thread_rate(engine: &Engine, budget: Duration) -> f64 {
    let (brain, task, jobs) = (engine.brain(), engine.task(), engine.pending());
    let mut k = 0;
    rate(budget, 1.0, || {
        let j = &jobs[k % jobs.len()];
        let e = cambrain_eval::evaluate(brain, &j.chromosome, task, j.seed).expect("the bench task evaluates");
        black_box(e.fitness);
        k += 1;
    })
}

/// As [`threads_ratio`], with the two evaluating threads in two processes
/// of their own (this program again, `--only ceiling-one`): what two
/// worker processes could give at best, with no zenoh and no coordinator.
fn processes_ratio(exp: &Experiment, budget: Duration) -> Result<f64> {
    let one = one_thread_rate(&Engine::new(exp.clone(), "ceiling"), budget);
    let exe = std::env::current_exe()?;
    let secs = format!("{}", budget.as_secs_f64());
    // Both started before either is waited for: they evaluate at once.
    let children = (0..2)
        .map(|_| {
            std::process::Command::new(&exe)
                .args(["bench", "--only", "ceiling-one", "--seconds", &secs])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::null())
                .spawn()
        })
        .collect::<std::io::Result<Vec<_>>>()?;
    let mut two = 0.0;
    for c in children {
        let out = c.wait_with_output()?;
        let v: Value = serde_json::from_slice(&out.stdout)?;
        two += v["evaluations_per_s"].as_f64().context("a ceiling-one rate")?;
    }
    Ok(two / one)
}

/// See [`Experiment::bench`].
fn bench_experiment(pop: usize, gens: u32, steps: u32, trials: u32) -> Experiment {
    Experiment::bench(pop, gens, steps, trials)
}

/// The real evaluator's experiment, one for the 2-worker figure and the
/// machine's ceiling so that both time the same evaluations: `pop` genomes
/// a generation (200 as shipped), 6 generations, `steps` steps (800), 2
/// trials.
fn real_experiment(pop: usize, steps: u32) -> Experiment {
    bench_experiment(pop, 6, steps, 2)
}

/// How the bench's workers run.
#[derive(Clone, Copy, Debug)]
enum Workers {
    /// Worker sessions inside this process (as `cambrain run`).
    InProcess { n: usize, null_eval: bool },
    /// `cambrain worker` child processes, one thread each (as deployed),
    /// each pinned to its own CPU of `pin` (`--cpus`) when it is given.
    Processes { n: usize, pin: Option<[usize; 2]> },
}

/// Runs a bench experiment through the whole service path (the
/// coordinator's router on loopback TCP, and `workers`); returns seconds and
/// evaluations between the first and the last generation's progress, so
/// start-up is left out.
fn service_rate(exp: Experiment, workers: Workers, batch_size: usize) -> Result<(f64, u64)> {
    let count = match workers {
        Workers::InProcess { n, .. } | Workers::Processes { n, .. } => n,
    };
    let run = format!("bench-{count}-{}", exp.spec().ga.population);
    let out = std::env::temp_dir().join(format!("cambrain-bench-{}-{run}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = ServiceOptions {
        run: run.clone(),
        out: out.clone(),
        dispatch: DispatchParams {
            batch_size,
            lease_ms: 120_000,
            max_copies: 2,
            spot_check: 0.0,
            ..DispatchParams::default()
        },
        limits: Default::default(),
        // CAMBRAIN_BENCH_CHECKPOINT_MS sets another interval (0: every
        // generation), to weigh the checkpoints within one binary: two
        // copies of the same binary can differ 2x here (EXPERIMENTS
        // section 4, 2026-12-24).
        checkpoint_ms: std::env::var("CAMBRAIN_BENCH_CHECKPOINT_MS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(cambrain_core::coordinator::DEFAULT_CHECKPOINT_MS),
    };
    let marks = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    // With CAMBRAIN_BENCH_MARKS each mark also takes the CPU time spent so far
    // by this process (the coordinator, and the workers when in-process) and
    // by the worker processes, to tell waiting from competing for the cores.
    let cpu = std::env::var_os("CAMBRAIN_BENCH_MARKS").is_some();
    let pids = std::sync::Arc::new(std::sync::Mutex::new(Vec::<u32>::new()));
    let (m, p2) = (marks.clone(), pids.clone());
    let mark = move |p: &Progress| {
        let ticks = if cpu {
            let theirs = p2.lock().expect("pids").iter().map(|&pid| cpu_ticks(Some(pid))).sum();
            (cpu_ticks(None), theirs)
        } else {
            (0, 0)
        };
        // A generation's progress line may wait for the next checkpoint (at
        // most every 250 ms), so it is timed by when the generation closed
        // (`elapsed_s`, the core's clock in ms), not by when it arrives.
        let closed = p.elapsed_s.unwrap_or(f64::NAN);
        m.lock().expect("marks").push((closed, p.evaluations, ticks));
    };
    let listen = cambrain_coordinator::cluster::free_endpoint()?;
    let engine = Engine::new(exp, &run);
    match workers {
        Workers::InProcess { n, null_eval } => {
            cambrain_coordinator::cluster::in_process(
                engine,
                opts,
                cambrain_worker::session::SessionConfig::endpoints(
                    cambrain_worker::session::Role::Coordinator,
                    std::slice::from_ref(&listen),
                ),
                listen,
                n,
                null_eval,
                mark,
            )?;
        }
        Workers::Processes { n, pin } => {
            let exe = std::env::current_exe()?;
            let mut children = Vec::new();
            for k in 0..n {
                let mut cmd = std::process::Command::new(&exe);
                cmd.args(["worker", "--connect", &listen, "--run", &run, "--threads", "1"])
                    .args(["--id", &format!("bench{k}")]);
                if let Some(cpus) = pin {
                    cmd.args(["--cpus", &cpus[k % 2].to_string()]);
                }
                let child = cmd
                    .stdout(std::process::Stdio::null())
                    .stderr(worker_log(n, k)?)
                    .spawn()?;
                pids.lock().expect("pids").push(child.id());
                children.push(child);
            }
            // A worker that exits early would leave the run waiting for
            // ever: say so and stop.
            let children = std::sync::Arc::new(std::sync::Mutex::new(children));
            let over = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
            let watch = {
                let (children, over) = (children.clone(), over.clone());
                std::thread::spawn(move || {
                    while !over.load(std::sync::atomic::Ordering::Relaxed) {
                        let mut cs = children.lock().expect("children");
                        let gone = cs.iter_mut().position(|c| matches!(c.try_wait(), Ok(Some(_))));
                        if let Some(k) = gone {
                            cs.iter_mut().for_each(|c| {
                                let _ = c.kill();
                                let _ = c.wait();
                            });
                            eprintln!(
                                "cambrain bench: worker process {k} exited before the run ended \
                                 (CAMBRAIN_BENCH_WORKER_LOG=DIR keeps its log)"
                            );
                            std::process::exit(1);
                        }
                        drop(cs);
                        std::thread::sleep(Duration::from_millis(100));
                    }
                })
            };
            let result = cambrain_coordinator::cluster::coordinator_only(listen, engine, opts, mark);
            over.store(true, std::sync::atomic::Ordering::Relaxed);
            let _ = watch.join();
            for c in children.lock().expect("children").iter_mut() {
                let _ = c.kill();
                let _ = c.wait();
            }
            result?;
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    let marks = marks.lock().expect("marks");
    if std::env::var_os("CAMBRAIN_BENCH_MARKS").is_some() {
        // Per generation: seconds, evaluations, and the cores' share of it
        // this process and the worker processes were on a CPU.
        let hz = 100.0; // USER_HZ, as /proc reports CPU time on Linux
        for w in marks.windows(2) {
            let ((t0, n0, (a0, b0)), (t1, n1, (a1, b1))) = (w[0], w[1]);
            let dt = t1 - t0;
            eprintln!(
                "mark {count} {dt:.4} {} this-process {:.2} worker-processes {:.2}",
                n1 - n0,
                (a1 - a0) as f64 / hz / dt,
                (b1 - b0) as f64 / hz / dt
            );
        }
    }
    let (first, last) = (
        marks.first().expect("a generation"),
        marks.last().expect("a generation"),
    );
    let secs = last.0 - first.0;
    anyhow::ensure!(secs > 0.0, "the bench run closed its generations in no measurable time");
    Ok((secs, last.1 - first.1))
}

/// Where worker process `k` of `n` writes its log:
/// `$CAMBRAIN_BENCH_WORKER_LOG/n-k.log` when that is set (with RUST_LOG for
/// the child, say `cambrain_worker=debug`), else nowhere.
fn worker_log(n: usize, k: usize) -> Result<std::process::Stdio> {
    Ok(match std::env::var_os("CAMBRAIN_BENCH_WORKER_LOG") {
        Some(dir) => {
            let dir = std::path::PathBuf::from(dir);
            std::fs::create_dir_all(&dir)?;
            std::fs::File::create(dir.join(format!("{n}-{k}.log")))?.into()
        }
        None => std::process::Stdio::null(),
    })
}

/// CPU time (user and system, in USER_HZ ticks) process `pid` (or this
/// one) has used, from `/proc/<pid>/stat`; 0 where it cannot be read.
fn cpu_ticks(pid: Option<u32>) -> u64 {
    let path = pid.map_or("/proc/self/stat".to_string(), |p| format!("/proc/{p}/stat"));
    let Ok(stat) = std::fs::read_to_string(path) else {
        return 0;
    };
    // Fields 14 and 15 (utime, stime), counted after the command's ")".
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    after
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|f| f.parse::<u64>().ok())
        .sum()
}

/// Generations of 4,096 null evaluations in the 64-worker figure. Its
/// window runs from the first generation's close to the run's end, so with
/// 6 (as until 2026-12-24) it was about 40 ms, a fifth of it the run's end
/// (the validation round, the artifact, the last checkpoint), and timed to
/// the core's millisecond: 500,000-602,000 a second in six rounds where 30
/// generations gave 649,000-675,000 (EXPERIMENTS, section 4). 30 measure
/// the rate a long run of such generations holds, in a quarter of a second.
const NULL64_GENERATIONS: u32 = 30;

/// The dispatch section: per-genome overhead with a null evaluator, the
/// speed-up of 2 workers over 1 with the real evaluator, and null
/// evaluations per second with 64 workers.
///
/// `small` (a `--seconds` under 0.2) scales every run down, for a quick look
/// and for the tests.
fn dispatch(say: &dyn Fn(&str), small: bool) -> Result<Vec<(&'static str, f64)>> {
    let k = if small { 8 } else { 1 };
    say("dispatch overhead: null evaluator, 1 worker, batches of 256");
    let (secs, n) = service_rate(
        bench_experiment(2048 / k, 6, 10, 1),
        Workers::InProcess { n: 1, null_eval: true },
        256,
    )?;
    let overhead = secs / n as f64 * 1e6;
    say("dispatch: 64 workers, null evaluator, batches of 16");
    let (secs, n) = service_rate(
        bench_experiment(4096 / k, NULL64_GENERATIONS, 10, 1),
        Workers::InProcess { n: 64, null_eval: true },
        16,
    )?;
    let null64 = n as f64 / secs;
    say("dispatch: real evaluator, 1 worker process, then 2, five rounds");
    // Worker processes, as deployed; 200 genomes a generation (the barrier at
    // the end of each generation costs 100-genome generations a few per cent
    // more), the default batch size.
    // 1 and 2 workers alternate over five rounds and the median ratio is
    // reported, so both see the same load. (Worker sessions inside one
    // process, as `cambrain run` has them, scale worse: 1.4-1.8x here.)
    let real = || real_experiment(200 / k, 800 / k as u32);
    // Each round also measures the machine's own ceiling: the same
    // evaluations on two threads against one, with no zenoh and no
    // coordinator. On a shared 2-core machine two busy cores rarely give
    // twice one.
    // The same again with each worker process pinned to a CPU of its own
    // (`cambrain worker --cpus`), beside the ceiling with each thread pinned
    // likewise, where this system can pin.
    let pin = two_cpus();
    let (mut ratios, mut ceiling, mut pinned, mut pinned_ceiling) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let budget = Duration::from_millis(if small { 50 } else { 1500 });
    for _ in 0..(if small { 1 } else { 5 }) {
        ratios.push(two_worker_speedup(&real, None, 2)?);
        ceiling.push(threads_ratio(&real(), budget, None));
        if pin.is_some() {
            pinned.push(two_worker_speedup(&real, pin, 2)?);
            pinned_ceiling.push(threads_ratio(&real(), budget, pin));
        }
    }
    let mut out = vec![
        ("dispatch_overhead_us_per_genome", overhead),
        ("null_evals_per_s_64_workers", null64),
        ("speedup_2_workers", median(ratios)),
        ("machine_speedup_2_threads", median(ceiling)),
    ];
    if pin.is_some() {
        out.push(("speedup_2_workers_pinned", median(pinned)));
        out.push(("machine_speedup_2_threads_pinned", median(pinned_ceiling)));
    }
    Ok(out)
}

/// Evaluations per second of 2 worker processes over 1, each run of
/// `real()` through the whole service path; pinned to `pin`'s CPUs if given.
fn two_worker_speedup(real: &dyn Fn() -> Experiment, pin: Option<[usize; 2]>, batch: usize) -> Result<f64> {
    let (s1, n1) = service_rate(real(), Workers::Processes { n: 1, pin }, batch)?;
    let (s2, n2) = service_rate(real(), Workers::Processes { n: 2, pin }, batch)?;
    if std::env::var_os("CAMBRAIN_BENCH_MARKS").is_some() {
        eprintln!(
            "rates pinned {} 1 worker {:.1}/s 2 workers {:.1}/s",
            pin.is_some(),
            n1 as f64 / s1,
            n2 as f64 / s2
        );
    }
    Ok((n2 as f64 / s2) / (n1 as f64 / s1))
}

pub fn run(args: Args) -> Result<()> {
    let budget = Duration::from_secs_f64(args.seconds.clamp(0.05, 60.0));
    match args.only.as_deref() {
        Some("null64") => {
            let gens = std::env::var("CAMBRAIN_BENCH_GENS")
                .ok()
                .and_then(|g| g.parse().ok())
                .unwrap_or(NULL64_GENERATIONS);
            let (secs, n) = service_rate(
                bench_experiment(4096, gens, 10, 1),
                Workers::InProcess { n: 64, null_eval: true },
                16,
            )?;
            println!("{}", json!({ "null_evals_per_s_64_workers": n as f64 / secs }));
            return Ok(());
        }
        Some("two-workers") => {
            // CAMBRAIN_BENCH_POP changes the population (default 200), to
            // tell a generation's fixed costs from its per-genome ones, and
            // CAMBRAIN_BENCH_BATCH the batch size (default 2), to tell the
            // cost of each message from the rest.
            let pop = std::env::var("CAMBRAIN_BENCH_POP")
                .ok()
                .and_then(|g| g.parse().ok())
                .unwrap_or(200);
            let real = || real_experiment(pop, 800);
            let batch = std::env::var("CAMBRAIN_BENCH_BATCH")
                .ok()
                .and_then(|g| g.parse().ok())
                .unwrap_or(2);
            // Unpinned, then each worker pinned to a CPU of its own.
            let free = two_worker_speedup(&real, None, batch)?;
            let mut out = json!({ "speedup_2_workers": free });
            if let Some(pin) = two_cpus() {
                out["speedup_2_workers_pinned"] = json!(two_worker_speedup(&real, Some(pin), batch)?);
            }
            println!("{out}");
            return Ok(());
        }
        Some("ceiling") => {
            // The machine's 2-thread ceiling (as the dispatch section
            // measures it) beside the same evaluations in two processes.
            let real = real_experiment(200, 800);
            let threads = threads_ratio(&real, budget, None);
            let processes = processes_ratio(&real, budget)?;
            println!(
                "{}",
                json!({
                    "machine_speedup_2_threads": threads,
                    "machine_speedup_2_threads_pinned": two_cpus().map(|p| threads_ratio(&real, budget, Some(p))),
                    "machine_speedup_2_processes": processes,
                })
            );
            return Ok(());
        }
        Some("ceiling-one") => {
            let engine = Engine::new(real_experiment(200, 800), "ceiling");
            println!("{}", json!({ "evaluations_per_s": one_thread_rate(&engine, budget) }));
            return Ok(());
        }
        Some(other) => anyhow::bail!("--only {other:?}: use null64, two-workers or ceiling"),
        None => {}
    }
    if args.evals_only {
        println!("{}", json!({ "evaluations_per_s": eval_rate(budget, true) }));
        return Ok(());
    }
    let d2 = Dims::new(24, 24, 1)?;
    let d3 = Dims::new(24, 24, 24)?;
    let say = |what: &str| {
        if !args.json {
            eprintln!("measuring {what} ...");
        }
    };
    say("CA signalling, 24x24 2-D");
    let (f2, o2, r2) = ca_rates(d2, SignalParams::default(), budget * 2);
    say("CA signalling, 24x24x24 3-D");
    let (f3, o3, r3) = ca_rates(d3, SignalParams::default(), budget * 2);
    say("CA signalling, codi preset");
    let (cf2, co2, cr2) = ca_rates(d2, SignalParams::codi(), budget);
    let (cf3, co3, cr3) = ca_rates(d3, SignalParams::codi(), budget);
    say("robot steps");
    let robot = robot_rate(budget);
    say("evaluations");
    let evals = median((0..3).map(|_| eval_rate(budget, true)).collect());
    let evals_full = median((0..3).map(|_| eval_rate(budget, false)).collect());
    let disp = if args.no_dispatch {
        vec![]
    } else {
        dispatch(&say, budget < Duration::from_millis(200))?
    };
    let mut m = Map::new();
    for (k, v) in [
        ("ca_fast_cells_per_s_2d", f2),
        ("ca_oracle_cells_per_s_2d", o2),
        ("ca_fast_cells_per_s_3d", f3),
        ("ca_oracle_cells_per_s_3d", o3),
        ("ca_speedup_2d", r2),
        ("ca_speedup_3d", r3),
        ("ca_codi_speedup_2d", cr2),
        ("ca_codi_speedup_3d", cr3),
        ("robot_steps_per_s", robot),
        ("evaluations_per_s", evals),
        ("evaluations_per_s_unpruned", evals_full),
    ] {
        m.insert(k.into(), json!(v));
    }
    for (k, v) in &disp {
        m.insert(k.to_string(), json!(v));
    }
    if args.json {
        println!("{}", Value::Object(m));
        return Ok(());
    }
    let pass = |ok: bool| if ok { "ok" } else { "BELOW TARGET" };
    println!(
        "{:<44}{:>14}{:>14}{:>10}   target",
        "measure (one core)", "fast", "oracle", "ratio"
    );
    for (name, f, o, r, target) in [
        ("CA cell updates/s, 2-D 24x24 (paper)", f2, o2, r2, Some(20.0)),
        ("CA cell updates/s, 3-D 24x24x24 (paper)", f3, o3, r3, Some(20.0)),
        ("CA cell updates/s, 2-D 24x24 (codi)", cf2, co2, cr2, None),
        ("CA cell updates/s, 3-D 24x24x24 (codi)", cf3, co3, cr3, None),
    ] {
        let t = target.map_or("(no target)".to_string(), |t: f64| format!(">= {t}x {}", pass(r >= t)));
        println!("{name:<44}{f:>14.3e}{o:>14.3e}{r:>9.1}x   {t}");
    }
    println!(
        "{:<44}{robot:>14.3e}{:>24}   >= 1e6 {}",
        "robot steps/s (16 sensors, noise on)",
        "",
        pass(robot >= 1e6)
    );
    println!(
        "{:<44}{evals:>14.1}{:>24}   >= 100 {}",
        "evaluations/s (default AO, random genomes)",
        "",
        pass(evals >= 100.0)
    );
    println!(
        "{:<44}{evals_full:>14.1}{:>24}   (every cell simulated: any genome's worst case)",
        "evaluations/s (same, unpruned)", ""
    );
    for (k, v) in &disp {
        let (name, target) = match *k {
            "dispatch_overhead_us_per_genome" => (
                "dispatch overhead, us/genome (null eval)",
                format!("<= 20 {}", pass(*v <= 20.0)),
            ),
            "null_evals_per_s_64_workers" => (
                "null evaluations/s, 64 workers",
                format!(">= 20000 {}", pass(*v >= 20_000.0)),
            ),
            "machine_speedup_2_threads" => (
                "  the machine: 2 threads over 1, no zenoh",
                "(the ceiling of the line above)".to_string(),
            ),
            "speedup_2_workers_pinned" => (
                "  the same, each worker on a CPU (--cpus)",
                format!(">= 1.8 {}", pass(*v >= 1.8)),
            ),
            "machine_speedup_2_threads_pinned" => (
                "  the machine, each thread on a CPU",
                "(the ceiling of the line above)".to_string(),
            ),
            _ => (
                "speed-up, 2 workers over 1 (real eval)",
                format!(">= 1.8 {}", pass(*v >= 1.8)),
            ),
        };
        println!("{name:<44}{v:>14.2}{:>24}   {target}", "");
    }
    Ok(())
}
