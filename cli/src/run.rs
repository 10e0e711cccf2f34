//! `cambrain run`, `cambrain coordinator`, `cambrain worker`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use cambrain_coordinator::cluster;
use cambrain_coordinator::service::{self, ServiceOptions};
use cambrain_coordinator::{observe, pool};
use cambrain_core::dispatch::DispatchParams;
use cambrain_core::engine::Engine;
use cambrain_core::experiment::Experiment;
use cambrain_protocol::report::Progress;
use cambrain_worker::session::{Role, SessionConfig};
use cambrain_worker::WorkerOptions;
use clap::{Args as ClapArgs, ValueEnum};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// The experiment as written.
    Full,
    /// The same pipeline scaled down to finish in well under a minute: 12
    /// genomes, at most 2 generations per stage, 120 steps, 1 trial.
    Quick,
}

/// What the coordinator runs.
#[derive(ClapArgs, Debug, Clone)]
pub struct RunArgs {
    /// Experiment file (TOML); default: the paper's experiment, built in.
    #[arg(long)]
    experiment: Option<PathBuf>,
    /// Scale the experiment.
    #[arg(long, value_enum, default_value_t = Preset::Full)]
    preset: Preset,
    /// Run seed (default: the experiment's).
    #[arg(long)]
    seed: Option<u64>,
    /// Output folder: artifacts/, checkpoint.json, progress.jsonl, summary.json
    /// (default: out/<run id>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue from the checkpoint in the output folder.
    #[arg(long)]
    resume: bool,
    /// Genomes per batch.
    #[arg(long, default_value_t = 2)]
    batch_size: usize,
    /// Seconds a worker may hold a batch before it is sent elsewhere.
    #[arg(long, default_value_t = 60)]
    lease_secs: u64,
    /// Fraction of genomes evaluated a second time on another worker; a
    /// worker caught reporting wrong fitness is excluded from the run.
    #[arg(long, default_value_t = 0.05, value_parser = fraction)]
    spot_check: f64,
    /// Write the checkpoint at most this often, in ms (0: after every
    /// generation). A generation closed sooner is checkpointed with a later
    /// one, and its progress line waits for that checkpoint; a module's end
    /// and the run's end are always written at once.
    #[arg(long, env = "CAMBRAIN_CHECKPOINT_MS", default_value_t = cambrain_core::coordinator::DEFAULT_CHECKPOINT_MS)]
    checkpoint_ms: u64,
}

fn fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(f) if (0.0..=1.0).contains(&f) => Ok(f),
        _ => Err(format!("{s:?}: expected a fraction from 0 to 1")),
    }
}

/// How a command's zenoh session is configured, beside its endpoints (see
/// `cambrain_worker::session`).
#[derive(ClapArgs, Debug, Clone, Default)]
pub struct ZenohArgs {
    /// A zenoh configuration file (JSON5) to start from; the endpoint flags
    /// replace its endpoints only when given. Multicast scouting stays off
    /// unless the file (or --cfg) turns it on.
    #[arg(short, long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Session mode: router, peer or client (default: router for a
    /// coordinator, client otherwise).
    #[arg(short, long)]
    mode: Option<String>,
    /// A zenoh setting as KEY:VALUE, a key path and a JSON5 value (e.g.
    /// transport/link/tx/lease:5000), applied last; repeat for more.
    #[arg(long = "cfg", value_name = "KEY:VALUE")]
    cfg: Vec<String>,
    /// Multicast scouting off even where the configuration file turns it on.
    #[arg(long)]
    no_multicast_scouting: bool,
}

impl ZenohArgs {
    fn session(&self, listen: &[String], connect: &[String]) -> SessionConfig {
        SessionConfig {
            file: self.config.clone(),
            mode: self.mode.clone(),
            listen: listen.to_vec(),
            connect: connect.to_vec(),
            cfg: self.cfg.clone(),
            no_multicast_scouting: self.no_multicast_scouting,
        }
    }
}

/// `cambrain run`: coordinator and workers in one process, over zenoh.
#[derive(ClapArgs, Debug)]
pub struct Run {
    #[command(flatten)]
    run: RunArgs,
    /// Worker sessions in this process (default: the number of cores).
    #[arg(long)]
    workers: Option<usize>,
    /// Where the embedded router listens (default: the configuration
    /// file's first listen endpoint, else a free loopback TCP port).
    #[arg(long, value_parser = endpoint)]
    listen: Option<String>,
    #[command(flatten)]
    zenoh: ZenohArgs,
    /// Skip the survival experiment at the end (by default the evolved
    /// modules run it in the survival arena, into <out>/survival/).
    #[arg(long)]
    no_survive: bool,
}

/// `cambrain coordinator`: the coordinator alone, as a zenoh router.
#[derive(ClapArgs, Debug)]
pub struct Coordinator {
    #[command(flatten)]
    run: RunArgs,
    /// Where to listen, zenoh endpoint syntax (e.g. tcp/0.0.0.0:7447 to accept
    /// workers from other machines) [default: the configuration file's,
    /// else tcp/127.0.0.1:7447].
    #[arg(short, long, value_parser = endpoint)]
    listen: Vec<String>,
    /// Also connect to these routers (zenoh endpoints), e.g. a zenohd that
    /// links sites.
    #[arg(short = 'e', long, value_parser = endpoint)]
    connect: Vec<String>,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

/// `cambrain worker`: evaluate batches for a coordinator.
#[derive(ClapArgs, Debug)]
pub struct Worker {
    /// The coordinator's (or a router's) endpoint, e.g. tcp/10.0.0.5:7447.
    #[arg(short = 'e', long, value_parser = endpoint)]
    connect: Vec<String>,
    #[command(flatten)]
    zenoh: ZenohArgs,
    /// Serve one run after another: when a run ends, wait for the next
    /// coordinator instead of stopping (a pool that outlives runs).
    #[arg(long)]
    follow: bool,
    /// The run to serve (default: the first coordinator found).
    #[arg(long)]
    run: Option<String>,
    /// Evaluation threads (default: the number of cores, or of --cpus).
    #[arg(long)]
    threads: Option<usize>,
    /// Keep this worker process, zenoh's threads too, on these CPUs, and
    /// evaluation thread k on the k-th (as taskset writes them: 0-3, or
    /// 0,2). For machines the workers have to themselves, e.g. one worker
    /// process a core, each with its own. Linux only.
    #[arg(long)]
    cpus: Option<cambrain_worker::affinity::CpuList>,
    /// Worker id (default: worker-<host process id>).
    #[arg(long)]
    id: Option<String>,
    /// The most CA cell updates one genome may take (cells x K x steps x
    /// trials); batches of larger tasks are refused and logged.
    #[arg(long, default_value_t = cambrain_worker::Limits::default().max_work)]
    max_work: u64,
    /// Testing only: report every fitness plus this amount, to check that
    /// the coordinator's spot checks catch and exclude a lying worker.
    #[arg(long, hide = true)]
    lie_by: Option<f64>,
    /// Testing only: wait this many milliseconds more before answering
    /// each batch, so that a test run outlasts a network cut whatever the
    /// machine's speed. The results are the same.
    #[arg(long, hide = true, default_value_t = 0)]
    pace_ms: u64,
}

/// A zenoh endpoint as the flags take it: `PROTOCOL/ADDRESS`, e.g.
/// `tcp/10.0.0.5:7447` (zenoh checks the rest when it opens the link).
fn endpoint(s: &str) -> Result<String, String> {
    match s.split_once('/') {
        Some((proto, addr))
            if !proto.is_empty()
                && !addr.is_empty()
                && proto.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') =>
        {
            Ok(s.to_string())
        }
        _ => Err(format!(
            "{s:?} is not a zenoh endpoint: write PROTOCOL/ADDRESS, e.g. tcp/10.0.0.5:7447 or tcp/0.0.0.0:7447"
        )),
    }
}

/// Opens a client session to `connect`, saying on stderr every 5 s while
/// nothing answers (see [`observe::open_client`]).
async fn open_client(
    cfg: zenoh::Config,
    connect: &[String],
    role: &str,
    limit: Option<std::time::Duration>,
) -> Result<zenoh::Session> {
    Ok(observe::open_client(cfg, connect, role, limit, |w: &str| eprintln!("{w}")).await?)
}

/// A module name as files and keys spell it: `avoid-obstacle` and
/// `avoid_obstacle` are the same module.
fn module_name(s: &str) -> Result<String, String> {
    Ok(s.replace('-', "_"))
}

pub fn cores() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Runs `f` on a fresh runtime, then leaves at most a second for its
/// tasks to stop: a zenoh session still trying to connect can hold a
/// thread, and waiting for it would keep an error from being printed.
fn block_on<T>(f: impl std::future::Future<Output = Result<T>>) -> Result<T> {
    let rt = runtime()?;
    let out = rt.block_on(f);
    rt.shutdown_timeout(std::time::Duration::from_secs(1));
    out
}

fn runtime() -> Result<tokio::runtime::Runtime> {
    Ok(cluster::runtime()?)
}

/// The experiment, engine and options a run starts from.
fn prepare(args: &RunArgs) -> Result<(Engine, ServiceOptions)> {
    let mut exp = match &args.experiment {
        Some(p) => Experiment::load(p)?,
        None => Experiment::default_experiment(),
    };
    if let Some(s) = args.seed {
        exp = exp.with_seed(s);
    }
    if args.preset == Preset::Quick {
        exp = exp.quick();
    }
    let suffix = if args.preset == Preset::Quick { "-quick" } else { "" };
    let run = format!("{}{suffix}-{}", exp.spec().name, exp.spec().seed);
    let out = args.out.clone().unwrap_or_else(|| Path::new("out").join(&run));
    let engine = service::open_run(exp, &run, &out, args.resume)?;
    let run = engine.checkpoint().run.clone();
    let dispatch = DispatchParams {
        batch_size: args.batch_size.max(1),
        lease_ms: args.lease_secs.max(1) * 1000,
        spot_check: args.spot_check,
        ..DispatchParams::default()
    };
    Ok((
        engine,
        ServiceOptions {
            run,
            out,
            dispatch,
            limits: Default::default(),
            checkpoint_ms: args.checkpoint_ms,
        },
    ))
}

fn progress_line(p: &Progress) -> String {
    // A validation round re-scores the best candidates of the generation on
    // the line before: say what they scored there.
    let what = match p.validation {
        Some(v) => format!("validated {v:.4} (target check or champion choice)"),
        None => format!("best {:.4}  mean {:.4}", p.best, p.mean),
    };
    format!(
        "{:<16} stage {} {:<22} gen {:>3}  {what}  evals {:>7} ({:.0}/s)  workers {}",
        p.module, p.stage, p.stage_name, p.generation, p.evaluations, p.evaluations_per_s, p.workers
    )
}

/// Progress as people see it: a bar on a terminal (the schedule's
/// generations, with the latest numbers), a line per generation otherwise.
pub struct ProgressView {
    bar: Option<indicatif::ProgressBar>,
    last: Option<Progress>,
    /// The current stage's best training fitness, a value per generation.
    stage_best: Vec<f64>,
}

/// Generations the bar's sparkline shows.
const SPARK: usize = 30;

impl ProgressView {
    pub fn new() -> Self {
        let bar = std::io::IsTerminal::is_terminal(&std::io::stderr()).then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:20.cyan/blue}] {pos}/{len} gens  {wide_msg}",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            );
            b
        });
        ProgressView {
            bar,
            last: None,
            stage_best: Vec::new(),
        }
    }

    pub fn update(&mut self, p: &Progress) {
        let same_stage = self
            .last
            .as_ref()
            .is_some_and(|l| (l.module.as_str(), l.stage) == (p.module.as_str(), p.stage));
        if !same_stage {
            self.stage_best.clear();
        }
        if p.validation.is_none() {
            self.stage_best.push(p.best);
        }
        let Some(bar) = &self.bar else {
            self.last = Some(p.clone());
            // Lines for logs: the stage's best so far as a sparkline at the end.
            eprintln!(
                "{}  {}",
                progress_line(p),
                cambrain_report::sparkline(&self.stage_best, SPARK)
            );
            return;
        };
        // The last generation of each stage stays behind as a line.
        if let Some(last) = &self.last {
            if (last.module.as_str(), last.stage) != (p.module.as_str(), p.stage) {
                bar.println(progress_line(last));
            }
        }
        self.last = Some(p.clone());
        bar.set_length(p.schedule_length.max(p.schedule_position) as u64);
        bar.set_position(p.schedule_position as u64);
        // The sparkline early, so a narrow terminal cuts the stage name
        // instead.
        bar.set_message(format!(
            "{} stage {} gen {}  best {:.4} {}  {:.0} evals/s  {} workers  ({})",
            p.module,
            p.stage,
            p.generation,
            p.best,
            cambrain_report::sparkline(&self.stage_best, SPARK),
            p.evaluations_per_s,
            p.workers,
            p.stage_name
        ));
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            if let Some(last) = &self.last {
                b.println(progress_line(last));
            }
            b.finish_and_clear();
        }
    }
}

fn print_summary(out: &Path, summary: &cambrain_core::engine::Summary) -> Result<()> {
    // How each champion was chosen, from its artifact.
    for (name, m) in &summary.modules {
        let path = out
            .join("artifacts")
            .join(format!("{name}-{}.json", &m.champion_hash[..16]));
        if let Ok(a) = cambrain_eval::artifact::Artifact::load(&path) {
            if let Some(v) = &a.validation {
                eprintln!(
                    "{name}: champion chosen on validation, fitness {:.4} over {} trials in {} arenas (training {:.4}; {} candidates)",
                    v.candidates[0].1,
                    v.trials,
                    v.worlds.len().min(v.trials as usize),
                    v.candidates[0].0,
                    v.candidates.len()
                );
            }
        }
    }
    println!("{}", out.join("summary.json").display());
    println!("{}", serde_json::to_string_pretty(summary)?);
    Ok(())
}

pub fn run(args: Run) -> Result<()> {
    let (engine, opts) = prepare(&args.run)?;
    // The in-process workers connect where the router listens.
    let from_file: Option<String> = match &args.zenoh.config {
        Some(_) => args
            .zenoh
            .session(&[], &[])
            .build(Role::Coordinator)?
            .get_json("listen/endpoints")
            .ok()
            .and_then(|j| serde_json::from_str::<Vec<String>>(&j).ok())
            .and_then(|v| v.into_iter().next()),
        None => None,
    };
    let listen = match args.listen.or(from_file) {
        Some(l) => l,
        None => cluster::free_endpoint()?,
    };
    let router = args.zenoh.session(std::slice::from_ref(&listen), &[]);
    let n = args.workers.unwrap_or_else(cores).max(1);
    let out = opts.out.clone();
    let seed = engine.experiment().spec().seed;
    eprintln!(
        "run {}: coordinator on {listen}, {n} workers, output {}",
        opts.run,
        out.display()
    );
    let mut view = ProgressView::new();
    let summary = cluster::in_process(engine, opts, router, listen, n, false, |p: &Progress| view.update(p));
    view.finish();
    let summary = summary?;
    print_summary(&out, &summary)?;
    if !args.no_survive {
        // The paper's last step: the evolved modules under Maes's action
        // selection, surviving on a battery.
        let dir = out.join("survival");
        eprintln!(
            "survival experiment with the evolved modules, seed {seed}, into {}",
            dir.display()
        );
        let s = crate::survive::Setup::for_run(&out).load()?.run_into(
            cambrain_survival::setup::PolicyKind::Maes,
            seed,
            &dir,
        )?;
        crate::survive::print_summary_to(&mut std::io::stderr(), &s, &dir);
    }
    // Last, so it links to the survival run's replay and figures.
    crate::report::write_into(&out)?;
    Ok(())
}

pub fn coordinator(args: Coordinator) -> Result<()> {
    let (engine, opts) = prepare(&args.run)?;
    let listen = if args.listen.is_empty() && args.zenoh.config.is_none() {
        vec!["tcp/127.0.0.1:7447".to_string()]
    } else {
        args.listen.clone()
    };
    let cfg = args.zenoh.session(&listen, &args.connect).build(Role::Coordinator)?;
    fn read<T: serde::de::DeserializeOwned + Default>(cfg: &zenoh::Config, key: &str) -> T {
        cfg.get_json(key)
            .ok()
            .and_then(|j| serde_json::from_str(&j).ok())
            .unwrap_or_default()
    }
    // A client coordinator (behind zenohd) listens nowhere: say whom it reaches.
    let whereabouts = if read::<String>(&cfg, "mode") == "client" {
        format!(
            "a client of {}",
            read::<Vec<String>>(&cfg, "connect/endpoints").join(", ")
        )
    } else {
        format!("on {}", read::<Vec<String>>(&cfg, "listen/endpoints").join(", "))
    };
    eprintln!(
        "run {}: coordinator {whereabouts}, output {}",
        opts.run,
        opts.out.display()
    );
    let (work, budget) = (
        engine.experiment().largest_genome_work(),
        cambrain_worker::Limits::default().max_work,
    );
    if work > budget {
        eprintln!(
            "run {}: this experiment's largest round takes {work} CA cell updates a genome, over a worker's default budget of {budget}: start its workers with --max-work {work}",
            opts.run
        );
    }
    let out = opts.out.clone();
    let mut view = ProgressView::new();
    let summary = block_on(async { Ok(cluster::serve_with(cfg, engine, opts, |p: &Progress| view.update(p)).await?) });
    view.finish();
    let summary = summary?;
    print_summary(&out, &summary)?;
    crate::report::write_into(&out)?;
    Ok(())
}

pub fn worker(args: Worker) -> Result<()> {
    if args.connect.is_empty() && args.zenoh.config.is_none() {
        bail!("give the coordinator's endpoint with --connect (e.g. --connect tcp/127.0.0.1:7447)");
    }
    let cpus = args.cpus.map(|c| c.0).unwrap_or_default();
    if !cpus.is_empty() {
        // The whole process, before any other thread starts: zenoh's threads
        // stay on these CPUs too. Pinning the evaluation threads alone gave
        // no gain (EXPERIMENTS.md section 4, 2026-12-24).
        cambrain_worker::affinity::check(&cpus).map_err(anyhow::Error::msg)?;
        cambrain_worker::affinity::pin_current_thread_to(&cpus)
            .map_err(|e| anyhow::anyhow!("--cpus: pinning this process to CPUs {cpus:?}: {e}"))?;
    }
    let threads = args
        .threads
        .unwrap_or_else(|| if cpus.is_empty() { cores() } else { cpus.len() })
        .max(1);
    let id = args.id.unwrap_or_else(|| format!("worker-{}", std::process::id()));
    block_on(async move {
        // Ctrl-C or SIGTERM (systemd, deploy/cluster.sh) stop the worker,
        // whatever it is doing: connecting, looking for a run or serving.
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        tokio::spawn(async move {
            shutdown_signal().await;
            let _ = stop_tx.send(true);
        });
        let stopped = || {
            let mut rx = stop_rx.clone();
            async move {
                let _ = rx.wait_for(|s| *s).await;
            }
        };
        let cfg = args.zenoh.session(&[], &args.connect).build(Role::Worker)?;
        let role = format!("worker {id}");
        let session = tokio::select! {
            s = open_client(cfg, &args.connect, &role, None) => s?,
            // Stopped while still connecting (nothing answered yet: say so,
            // as a stop later does; deploy/cluster.sh's test saw a worker
            // started with the coordinator stopped so, and its log empty).
            _ = stopped() => {
                eprintln!("worker {id}: stopped before it connected");
                return Ok(());
            }
        };
        let pool = pool::Pool {
            run: args.run.clone(),
            follow: args.follow,
            worker: WorkerOptions {
                id: id.clone(),
                run: String::new(),
                threads,
                lie_by: args.lie_by,
                null_eval: false,
                pace: std::time::Duration::from_millis(args.pace_ms),
                limits: cambrain_worker::Limits {
                    max_work: args.max_work,
                    ..cambrain_worker::Limits::default()
                },
                tasks: Default::default(),
                cpus,
            },
        };
        pool::serve(&session, pool, stop_rx.clone(), |w: &str| eprintln!("{w}")).await?;
        let _ = session.close().await;
        eprintln!("worker {id}: stopped");
        Ok(())
    })
}

/// Ctrl-C, or SIGTERM where there is one.
async fn shutdown_signal() {
    #[cfg(unix)]
    {
        let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(t) => t,
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
                return;
            }
        };
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// `cambrain status` and `cambrain watch`: a running coordinator's progress.
#[derive(ClapArgs, Debug)]
pub struct Observe {
    /// The coordinator's (or a router's) endpoint [default: the
    /// configuration file's, else tcp/127.0.0.1:7447].
    #[arg(short = 'e', long, value_parser = endpoint)]
    connect: Vec<String>,
    #[command(flatten)]
    zenoh: ZenohArgs,
    /// The run (default: the first coordinator found).
    #[arg(long)]
    run: Option<String>,
}

async fn observer(args: &Observe) -> Result<(zenoh::Session, String)> {
    let connect = if args.connect.is_empty() && args.zenoh.config.is_none() {
        vec!["tcp/127.0.0.1:7447".to_string()]
    } else {
        args.connect.clone()
    };
    let cfg = args.zenoh.session(&[], &connect).build(Role::Observer)?;
    let session = open_client(cfg, &connect, "observer", Some(std::time::Duration::from_secs(10))).await?;
    let run = observe::run_or_first(&session, args.run.as_deref(), &connect, |w: &str| eprintln!("{w}")).await?;
    Ok((session, run))
}

/// Prints the latest progress snapshot of a running coordinator as JSON.
pub fn status(args: Observe) -> Result<()> {
    block_on(async move {
        let (session, run) = observer(&args).await?;
        println!("{}", observe::status(&session, &run).await?);
        let _ = session.close().await;
        Ok(())
    })
}

/// Follows a running coordinator's progress, a line per generation, until
/// interrupted.
pub fn watch(args: Observe) -> Result<()> {
    block_on(async move {
        let (session, run) = observer(&args).await?;
        let feed = observe::progress(&session, &run).await?;
        eprintln!("watching run {run} (Ctrl-C to stop)");
        let mut view = ProgressView::new();
        loop {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => break,
                p = feed.next() => match p {
                    Some(Ok(p)) => view.update(&p),
                    Some(Err(e)) => tracing::warn!(error = %e, "unreadable progress message"),
                    None => break,
                },
            }
        }
        view.finish();
        let _ = session.close().await;
        Ok(())
    })
}

/// `cambrain artifacts ...`: finished behaviour modules.
#[derive(clap::Subcommand, Debug)]
pub enum Artifacts {
    /// List the artifacts under the output folders (`out/*/artifacts/`).
    #[command(after_help = "Examples:\n  cambrain artifacts list\n  cambrain artifacts list --out out --json")]
    List {
        /// Where runs write their output.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// One JSON object per artifact, a line each: module, run, seed,
        /// file, stages, and the validation figures.
        #[arg(long)]
        json: bool,
    },
    /// Print a module's artifact (JSON): from a running coordinator with
    /// --connect, else the newest matching file under --out.
    #[command(
        after_help = "Examples:\n  cambrain artifacts get avoid-obstacle\n  cambrain artifacts get follow_light --run paper-2001\n  cambrain artifacts get follow_light --connect tcp/10.0.0.5:7447"
    )]
    Get {
        /// The module, e.g. avoid_obstacle (or avoid-obstacle).
        #[arg(value_parser = module_name)]
        module: String,
        /// Only this run.
        #[arg(long)]
        run: Option<String>,
        /// Where runs write their output.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Ask the coordinator at this endpoint instead of reading files.
        #[arg(short = 'e', long, value_parser = endpoint)]
        connect: Vec<String>,
        /// With --config (or --connect): ask over zenoh.
        #[command(flatten)]
        zenoh: ZenohArgs,
    },
}

/// A file under `out/*/artifacts/` that is not an artifact: a warning.
fn skipped(e: &cambrain_eval::artifact::ArtifactError) {
    tracing::warn!(error = %e, "skipping a file that is not an artifact");
}

pub fn artifacts(cmd: Artifacts) -> Result<()> {
    match cmd {
        Artifacts::List { out, json } => {
            let found = cambrain_eval::artifact::find(&out, skipped);
            if found.is_empty() {
                eprintln!("no artifacts under {}/*/artifacts/", out.display());
            }
            for (path, a) in found {
                if json {
                    let v = serde_json::json!({
                        "module": a.module,
                        "run": a.run,
                        "seed": a.seed,
                        "file": path.display().to_string(),
                        "hash": a.hash(),
                        "stages": a.stages,
                        "validation": a.validation,
                    });
                    println!("{v}");
                    continue;
                }
                let stages: Vec<String> = a.stages.iter().map(|s| format!("{} {:.3}", s.stage, s.best)).collect();
                println!(
                    "{:<16} run {:<20} {}  [{}]",
                    a.module,
                    a.run,
                    path.display(),
                    stages.join(", ")
                );
            }
            Ok(())
        }
        Artifacts::Get {
            module,
            run,
            connect,
            zenoh,
            ..
        } if !connect.is_empty() || zenoh.config.is_some() => block_on(async move {
            let (session, run) = observer(&Observe { connect, run, zenoh }).await?;
            print!("{}", observe::artifact(&session, &run, &module).await?);
            let _ = session.close().await;
            Ok(())
        }),
        Artifacts::Get { module, run, out, .. } => {
            let (_, newest) = cambrain_eval::artifact::newest(&out, &module, run.as_deref(), skipped)
                .with_context(|| format!("no artifact of module {module:?} under {}/*/artifacts/", out.display()))?;
            print!("{}", newest.to_json());
            Ok(())
        }
    }
}
