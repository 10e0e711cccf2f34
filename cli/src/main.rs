//! `cambrain`: evolve CAM-Brain behaviour modules for a simulated Khepera robot.
//!
//! One binary, one subcommand per job. Each subcommand lives in its own module
//! with an `Args` struct (its flags) and a `run(args)` function; `main` only
//! parses, sets up logging and prints the error chain.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod brain;
mod experiment;
mod module;
mod report;
mod run;
mod study;
mod survive;
mod world;

/// Parses `what` as comma-separated values: `X,Y,Z` and the like.
fn comma_list<T: std::str::FromStr>(s: &str, n: usize, what: &str) -> Result<Vec<T>, String> {
    let v: Vec<T> = s
        .split(',')
        .map(|p| p.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{s:?}: expected {what}"))?;
    if v.len() == n {
        Ok(v)
    } else {
        Err(format!("{s:?}: expected {what}"))
    }
}

/// Evolve CAM-Brain behaviour modules for a simulated Khepera robot.
#[derive(Parser, Debug)]
#[command(name = "cambrain", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Evolve the experiment's modules: a coordinator and workers in one process, over zenoh.
    #[command(
        after_help = "Examples:\n  cambrain run\n  cambrain run --preset quick --out out/try\n  cambrain run --seed 7 --workers 4 --no-survive\n  cambrain run --out out/paper-2001 --resume"
    )]
    Run(run::Run),
    /// Run the coordinator alone, as a zenoh router that workers connect to.
    #[command(
        after_help = "Examples:\n  cambrain coordinator --listen tcp/0.0.0.0:7447 --out out/paper-2001\n  cambrain coordinator --listen tcp/0.0.0.0:7447 --connect tcp/10.0.0.1:7447 --seed 7"
    )]
    Coordinator(run::Coordinator),
    /// Evaluate batches for a coordinator on this or another machine.
    #[command(
        after_help = "Examples:\n  cambrain worker --connect tcp/10.0.0.5:7447\n  cambrain worker --connect tcp/10.0.0.5:7447 --threads 2 --id lab-pc-3\n  cambrain worker --config worker.json5 --cfg transport/link/tx/lease:5000 --follow"
    )]
    Worker(run::Worker),
    /// Print a running coordinator's latest progress (JSON).
    #[command(
        after_help = "Examples:\n  cambrain status\n  cambrain status --connect tcp/10.0.0.5:7447 --run paper-2001"
    )]
    Status(run::Observe),
    /// Follow a running coordinator's progress, a line per generation.
    #[command(after_help = "Examples:\n  cambrain watch\n  cambrain watch --connect tcp/10.0.0.5:7447")]
    Watch(run::Observe),
    /// Finished behaviour modules: list them, print one.
    #[command(subcommand)]
    Artifacts(run::Artifacts),
    /// Khepera Simulator worlds: show one, with the sensor readings at a pose.
    #[command(subcommand)]
    World(world::Command),
    /// CAM-Brain networks: grow a chromosome and show its cells.
    #[command(subcommand)]
    Brain(brain::Command),
    /// Behaviour modules: test one alone in a world.
    #[command(subcommand)]
    Module(module::Command),
    /// The paper's survival experiment: modules, a battery and Maes action selection.
    #[command(
        after_help = "Examples:\n  cambrain survive\n  cambrain survive --modules out/paper-2001/artifacts --seed 3 --out out/survival\n  cambrain survive --controllers braitenberg --policy random --json"
    )]
    Survive(survive::Args),
    /// Survival over many seeds against the baselines, and a parameter sweep.
    #[command(
        after_help = "Examples:\n  cambrain survival-study --modules out/paper-2001/artifacts --seeds 20\n  cambrain survival-study --controllers braitenberg --seeds 20 --sweep"
    )]
    SurvivalStudy(survive::StudyArgs),
    /// Measure CA, robot and evaluation speed on this machine.
    #[command(after_help = "Examples:\n  cambrain bench\n  cambrain bench --json --seconds 2")]
    Bench(bench::Args),
    /// Run the experiment for many run seeds and test every champion on unseen arenas.
    #[command(after_help = "Examples:\n  cambrain study --seeds 1-10 --out out/study\n  \
cambrain study --preset quick --seeds 1,2,3 --out out/study-quick\n  \
cambrain study --seeds 101-110 --material tuning --experiment mine.toml --out out/tune-mine\n\n\
Runs the experiment once per run seed (in this process, one evaluator thread per core: the same \
modules as `cambrain run --seed S`), then tests each run's champions on generated test arenas \
that no training ever draws, beside the Braitenberg baselines, and runs the survival experiment \
with them. Writes study.md, study.csv and a figure of both (study.png, study.svg) into --out; a seed whose folder already holds a \
finished run is measured again without evolving it again. To compare settings, use \
--material tuning (and run seeds of your own): choosing on test arenas would make their figures \
say nothing. An experiment with only one of the two modules is measured on that module's arenas \
(no survival runs).")]
    Study(study::Args),
    /// A run's report: report.html, fitness.png/svg, generations.csv, and the per-stage table.
    #[command(after_help = "Examples:\n  cambrain report out/paper-2001\n  cambrain report out/paper-2001 --json")]
    Report(report::Args),
    /// Experiment files: check one without running it.
    #[command(subcommand)]
    Experiment(experiment::Command),
}

/// The log filter without RUST_LOG (which replaces it): our warnings and
/// zenoh's errors, less one. Zenoh's channel handlers log "sending on a
/// closed channel" at error level when a sample or reply lands just after
/// we stopped listening (a subscriber dropped at a run's end while a
/// worker's last message is in flight, a query left once its first reply
/// came). Nothing is wrong then, and a user who sees ERROR at the end of
/// `cambrain bench` (once in five full benches here) would think something was.
const DEFAULT_LOG: &str = "warn,zenoh=error,zenoh::api::handlers=off";

fn main() -> ExitCode {
    // `cambrain ... | head` closes our stdout (or stderr) early: stop quietly, as other
    // command-line tools do, instead of a panic message (Rust's print macros
    // panic on a broken pipe, and this crate forbids the unsafe call that
    // would restore the default SIGPIPE action).
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.contains("failed printing to std") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default_hook(info);
    }));
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| DEFAULT_LOG.into()))
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Coordinator(a) => run::coordinator(a),
        Command::Worker(a) => run::worker(a),
        Command::Status(a) => run::status(a),
        Command::Watch(a) => run::watch(a),
        Command::Artifacts(c) => run::artifacts(c),
        Command::World(c) => world::run(c),
        Command::Brain(c) => brain::run(c),
        Command::Module(c) => module::run(c),
        Command::Survive(a) => survive::run(a),
        Command::SurvivalStudy(a) => survive::study(a),
        Command::Bench(a) => bench::run(a),
        Command::Study(a) => study::run(a),
        Command::Report(a) => report::run(a),
        Command::Experiment(c) => experiment::run(c),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // zenoh's messages name its source files: leave those out.
            eprintln!("error: {}", cambrain_coordinator::cluster::zenoh_message(&e));
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {}", cambrain_coordinator::cluster::zenoh_message(&cause));
            }
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod log_filter {
    use tracing::Level;

    /// Whether the default filter lets an event of `level` from `target` through.
    macro_rules! shown {
        ($target:literal, $level:expr) => {{
            let filter = tracing_subscriber::EnvFilter::new(super::DEFAULT_LOG);
            let subscriber = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::sink).finish();
            tracing::subscriber::with_default(subscriber, || tracing::event_enabled!(target: $target, $level))
        }};
    }

    #[test]
    fn the_default_log_hides_zenohs_closed_channel_errors_and_nothing_else_of_its_errors() {
        assert!(!shown!("zenoh::api::handlers::fifo", Level::ERROR));
        assert!(!shown!("zenoh::api::handlers::ring", Level::ERROR));
        assert!(shown!("zenoh::net::routing::dispatcher::pubsub", Level::ERROR));
        assert!(shown!("zenoh::api::session", Level::ERROR));
        assert!(!shown!("zenoh::net::runtime::orchestrator", Level::WARN));
        assert!(shown!("cambrain_worker", Level::WARN));
        assert!(shown!("cambrain_coordinator::service", Level::ERROR));
        assert!(!shown!("cambrain_worker", Level::INFO));
    }
}

/// Every command line the documentation shows, and every `--help` example,
/// parsed with the real argument parser.
#[cfg(test)]
mod doc_commands {
    use clap::{CommandFactory, Parser};

    use super::Cli;

    /// The Markdown files whose command lines are checked.
    const DOCS: [&str; 4] = [
        "README.md",
        "deploy/README.md",
        "deploy/secure/README.md",
        "EXPERIMENTS.md",
    ];

    /// A command line found in a file: where, and its words.
    #[derive(Debug)]
    struct Found {
        at: String,
        text: String,
    }

    /// Splits shell words: single and double quotes group, nothing else is
    /// special (the pipes, redirections and comments are cut before).
    fn words(s: &str) -> Vec<String> {
        let (mut out, mut cur, mut quote, mut any) = (Vec::new(), String::new(), None, false);
        for c in s.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), c) => cur.push(c),
                (None, '\'' | '"') => {
                    quote = Some(c);
                    any = true;
                }
                (None, c) if c.is_whitespace() => {
                    if any || !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                    any = false;
                }
                (None, c) => cur.push(c),
            }
        }
        if any || !cur.is_empty() {
            out.push(cur);
        }
        out
    }

    /// A synopsis made concrete: `[A | B]` becomes A, `[X]` becomes X,
    /// `a|b` becomes a, and upper-case placeholders become sample values.
    fn concrete(line: &str) -> String {
        let mut s = String::new();
        let mut rest = line;
        while let Some(open) = rest.find('[') {
            s.push_str(&rest[..open]);
            let close = rest[open..].find(']').map_or(rest.len(), |c| open + c);
            let inner = &rest[open + 1..close];
            s.push_str(inner.split(" | ").next().unwrap_or(""));
            rest = &rest[(close + 1).min(rest.len())..];
        }
        s.push_str(rest);
        words(&s)
            .into_iter()
            .map(|w| {
                let w = match w.find('|') {
                    Some(k) if !w.starts_with('-') => w[..k].to_string(),
                    _ => w,
                };
                let w = match (w.find('<'), w.find('>')) {
                    (Some(a), Some(b)) if a < b => format!("{}h{}", &w[..a], &w[b + 1..]),
                    _ => w,
                };
                let w = w.replace("$W", "worlds");
                match w.as_str() {
                    "N" => "2".into(),
                    "S" => "1".into(),
                    "F" => "0.1".into(),
                    "ID" => "r1".into(),
                    "ENDPOINT" => "tcp/127.0.0.1:7447".into(),
                    "MODULE" => "avoid_obstacle".into(),
                    "X,Y,DEG" => "500,500,90".into(),
                    "X,Y,Z" => "12,12,1".into(),
                    "FILE" | "DIR" | "OUT" | "ARTIFACT" => "x".into(),
                    _ => w,
                }
            })
            .map(|w| if w.contains(' ') { format!("'{w}'") } else { w })
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The command line in `text` if it is one of ours: `cambrain ...` or
    /// `cargo run --release -- ...`, up to a comment, pipe, redirection or
    /// `&&`.
    fn command(text: &str, in_block: bool) -> Option<String> {
        let t = text.trim().trim_start_matches("$ ");
        let t = t
            .strip_prefix("cargo run --release -- ")
            .map_or_else(|| t.to_string(), |rest| format!("cambrain {rest}"));
        if !t.starts_with("cambrain ") || t.contains("...") {
            return None;
        }
        let mut end = t.len();
        for cut in [" #", " > ", " 2>", " && ", " ; ", " &"] {
            if let Some(k) = t.find(cut) {
                end = end.min(k);
            }
        }
        // A pipe ends a command in a code block; in prose `a|b` is a choice.
        if in_block {
            if let Some(k) = t
                .find(" | ")
                .filter(|&k| !t[..k].contains('[') || t[..k].matches('[').count() == t[..k].matches(']').count())
            {
                end = end.min(k);
            }
        }
        Some(t[..end].trim().to_string())
    }

    fn found_in(name: &str, text: &str) -> Vec<Found> {
        let mut found = Vec::new();
        let mut in_block = false;
        let mut paragraph: Vec<(usize, &str)> = Vec::new();
        let flush = |para: &mut Vec<(usize, &str)>, found: &mut Vec<Found>| {
            // Inline code spans, which may run over a line break.
            let joined: String = para.iter().map(|(_, l)| *l).collect::<Vec<_>>().join(" ");
            let first = para.first().map_or(0, |p| p.0);
            for (k, span) in joined.split('`').enumerate() {
                if k % 2 == 1 {
                    if let Some(c) = command(span, false) {
                        found.push(Found {
                            at: format!("{name}, paragraph at line {first}"),
                            text: c,
                        });
                    }
                }
            }
            para.clear();
        };
        let mut continued = String::new();
        for (i, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("```") {
                flush(&mut paragraph, &mut found);
                in_block = !in_block;
                continue;
            }
            if in_block {
                // Backslash continuations join lines.
                if let Some(head) = line.strip_suffix('\\') {
                    continued.push_str(head);
                    continue;
                }
                let full = std::mem::take(&mut continued) + line;
                if let Some(c) = command(&full, true) {
                    found.push(Found {
                        at: format!("{name}:{}", i + 1),
                        text: c,
                    });
                }
            } else if line.trim().is_empty() {
                flush(&mut paragraph, &mut found);
            } else {
                paragraph.push((i + 1, line));
            }
        }
        flush(&mut paragraph, &mut found);
        found
    }

    /// Whether `words` only name a (group of) subcommand(s), as prose does
    /// ("`cambrain module test` ranks them"): then it must name real ones.
    fn names_a_command(words: &[String]) -> bool {
        let mut cmd = Cli::command();
        for w in &words[1..] {
            match cmd.find_subcommand(w) {
                Some(c) => cmd = c.clone(),
                None => return false,
            }
        }
        true
    }

    fn check(f: &Found) -> Result<(), String> {
        let line = concrete(&f.text);
        let w = words(&line);
        match Cli::try_parse_from(&w) {
            Ok(_) => Ok(()),
            Err(_) if names_a_command(&w) => Ok(()),
            Err(e) => Err(format!("{}: `{}` (as `{line}`): {}", f.at, f.text, e.render())),
        }
    }

    #[test]
    fn every_documented_command_line_parses() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut all = Vec::new();
        for d in DOCS {
            let text = std::fs::read_to_string(root.join(d)).unwrap_or_else(|e| panic!("{d}: {e}"));
            all.extend(found_in(d, &text));
        }
        assert!(all.len() >= 40, "found only {} command lines: {all:#?}", all.len());
        let bad: Vec<String> = all.iter().filter_map(|f| check(f).err()).collect();
        assert!(
            bad.is_empty(),
            "{} of {} documented command lines do not parse:\n{}",
            bad.len(),
            all.len(),
            bad.join("\n")
        );
    }

    fn leaves(cmd: &clap::Command, path: &str, out: &mut Vec<(String, clap::Command)>) {
        let subs: Vec<&clap::Command> = cmd.get_subcommands().filter(|c| c.get_name() != "help").collect();
        if subs.is_empty() {
            out.push((path.to_string(), cmd.clone()));
        }
        for c in subs {
            leaves(c, &format!("{path} {}", c.get_name()), out);
        }
    }

    #[test]
    fn every_command_has_help_examples_that_parse() {
        let mut all = Vec::new();
        leaves(&Cli::command(), "cambrain", &mut all);
        assert!(all.len() >= 17, "{} commands", all.len());
        for (path, cmd) in all {
            let help = cmd.get_after_help().map(|h| h.to_string()).unwrap_or_default();
            let examples: Vec<&str> = help
                .lines()
                .map(str::trim)
                .filter(|l| l.starts_with("cambrain "))
                .collect();
            assert!(!examples.is_empty(), "`{path} --help` has no examples");
            for e in examples {
                assert!(
                    e.starts_with(&format!("{path} ")) || e == path,
                    "`{path}` example runs another command: {e}"
                );
                check(&Found {
                    at: format!("`{path} --help`"),
                    text: e.to_string(),
                })
                .unwrap();
            }
        }
    }

    #[test]
    fn the_extraction_handles_synopses_blocks_and_prose() {
        assert_eq!(
            concrete("cambrain survive [--modules DIR | --controllers braitenberg] [--policy maes|random] [--steps N]"),
            "cambrain survive --modules x --policy maes --steps 2"
        );
        let doc = "x\n```sh\ncambrain run \\\n  --seed 3 | tee log   # c\n```\nSee `cambrain module\ntest` and `cargo run --release -- bench --json`.\n";
        let f: Vec<String> = found_in("d", doc).into_iter().map(|f| f.text).collect();
        assert_eq!(
            f,
            [
                "cambrain run   --seed 3",
                "cambrain module test",
                "cambrain bench --json"
            ]
        );
        assert!(
            check(&Found {
                at: "t".into(),
                text: "cambrain run --seed x".into()
            })
            .is_err(),
            "a bad value fails"
        );
        assert!(
            check(&Found {
                at: "t".into(),
                text: "cambrain flyaway".into()
            })
            .is_err(),
            "an unknown command fails"
        );
        assert!(
            check(&Found {
                at: "t".into(),
                text: "cambrain module test".into()
            })
            .is_ok(),
            "a command named in prose"
        );
    }
}
