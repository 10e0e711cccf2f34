//! Whole runs over zenoh, as the binary, the bench and the tests start
//! them: a coordinator with `n` worker sessions in this process (`cambrain
//! run`), or a coordinator alone for worker processes to join. Each call
//! opens the sessions, serves the run to its end, closes them and returns
//! the summary; the caller only turns its arguments into a config and
//! prints.

use std::time::Duration;

use cambrain_core::engine::{Engine, Summary};
use cambrain_protocol::report::Progress;
use cambrain_worker::session::{Role, SessionConfig};
use cambrain_worker::{TaskCache, WorkerOptions};

use crate::service::{self, ServiceError, ServiceOptions};

/// A zenoh error as users should read it: without the source-file paths
/// zenoh puts into its messages (`... at /home/.../file.rs:12.`).
pub fn zenoh_message(e: &dyn std::fmt::Display) -> String {
    let mut s = e.to_string();
    while let Some(at) = s.find(" at /") {
        let rest = &s[at..];
        let Some(rs) = rest.find(".rs:") else { break };
        let digits = rest[rs + 4..].chars().take_while(char::is_ascii_digit).count();
        let mut end = at + rs + 4 + digits;
        if s[end..].starts_with('.') {
            end += 1;
        }
        s.replace_range(at..end, "");
    }
    s
}

/// Why a router session could not open on `listen`, and what to try.
pub fn listen_error(listen: &[String], e: &dyn std::fmt::Display) -> ServiceError {
    let why = zenoh_message(e);
    let hint = if why.contains("in use") {
        "another process listens there (a coordinator still running?): stop it, or choose another port with --listen"
    } else if why.contains("assign requested address") || why.contains("Cannot assign") {
        "that address is not one of this machine's: use tcp/0.0.0.0:PORT for every interface, or one of `ip -br addr`"
    } else {
        "check the endpoint (tcp/HOST:PORT) and, with --config, the file's listen section"
    };
    ServiceError::Listen {
        endpoints: listen.join(", "),
        why,
        hint,
    }
}

/// A free loopback TCP endpoint.
pub fn free_endpoint() -> Result<String, ServiceError> {
    let l = std::net::TcpListener::bind("127.0.0.1:0")
        .map_err(|e| ServiceError::Runtime(format!("finding a free loopback port: {e}")))?;
    let port = l.local_addr().map_err(|e| ServiceError::Runtime(e.to_string()))?.port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// A multi-threaded async runtime.
pub fn runtime() -> Result<tokio::runtime::Runtime, ServiceError> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| ServiceError::Runtime(format!("starting the async runtime: {e}")))
}

fn config(s: &SessionConfig, role: Role) -> Result<zenoh::Config, ServiceError> {
    s.build(role).map_err(|e| ServiceError::Zenoh(e.to_string()))
}

/// Opens a router session with `cfg` and serves the run on it to the end.
pub async fn serve_with(
    cfg: zenoh::Config,
    engine: Engine,
    opts: ServiceOptions,
    on_progress: impl FnMut(&Progress),
) -> Result<Summary, ServiceError> {
    let listen: Vec<String> = cfg
        .get_json("listen/endpoints")
        .ok()
        .and_then(|j| serde_json::from_str(&j).ok())
        .unwrap_or_default();
    let session = zenoh::open(cfg).await.map_err(|e| listen_error(&listen, &e))?;
    let summary = service::serve(session.clone(), engine, opts, on_progress).await;
    let _ = session.close().await;
    summary
}

/// A coordinator alone, listening on `listen`, until its run is finished.
pub fn coordinator_only(
    listen: String,
    engine: Engine,
    opts: ServiceOptions,
    on_progress: impl FnMut(&Progress),
) -> Result<Summary, ServiceError> {
    let cfg = config(
        &SessionConfig::endpoints(Role::Coordinator, &[listen]),
        Role::Coordinator,
    )?;
    let rt = runtime()?;
    let out = rt.block_on(serve_with(cfg, engine, opts, on_progress));
    rt.shutdown_timeout(Duration::from_secs(1));
    out
}

/// A coordinator whose router session is `router` (listening on
/// `listen`), and `n` worker sessions connected to it over zenoh, one
/// evaluation thread each, all in this process; returns the run's summary.
/// `null_eval` makes the workers answer 0 without evaluating (benchmarks).
pub fn in_process(
    engine: Engine,
    opts: ServiceOptions,
    router: SessionConfig,
    listen: String,
    n: usize,
    null_eval: bool,
    on_progress: impl FnMut(&Progress) + Send,
) -> Result<Summary, ServiceError> {
    let run_id = opts.run.clone();
    let largest_work = engine.experiment().largest_genome_work();
    let rt = runtime()?;
    let result = rt.block_on(async move {
        // The router first, so the workers connect at their first attempt.
        let router = zenoh::open(config(&router, Role::Coordinator)?)
            .await
            .map_err(|e| listen_error(std::slice::from_ref(&listen), &e))?;
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let mut workers = Vec::new();
        // One task cache for every worker session here: each task is built
        // (its worlds parsed and their clearance maps drawn) once, not n
        // times.
        let tasks = TaskCache::default();
        // These workers serve this process's own experiment, which the user
        // gave it: their budget fits its largest round (a validation round
        // of many trials can be over the default, which guards a worker
        // against tasks from anyone).
        let own_limits = cambrain_worker::Limits {
            max_work: cambrain_worker::Limits::default().max_work.max(largest_work),
            ..cambrain_worker::Limits::default()
        };
        for k in 0..n {
            let cfg = config(
                &SessionConfig::endpoints(Role::Worker, std::slice::from_ref(&listen)),
                Role::Worker,
            )?;
            let mut stop = stop_rx.clone();
            let opts = WorkerOptions {
                id: format!("w{k}-{}", std::process::id()),
                run: run_id.clone(),
                threads: 1,
                lie_by: None,
                null_eval,
                pace: std::time::Duration::ZERO,
                limits: own_limits,
                tasks: tasks.clone(),
                cpus: Vec::new(),
            };
            workers.push(tokio::spawn(async move {
                // A short run can finish before every session has connected:
                // stop waiting for the router then.
                let mut gave_up = stop.clone();
                let session = tokio::select! {
                    s = zenoh::open(cfg) => s.map_err(|e| format!("worker session: {}", zenoh_message(&e)))?,
                    _ = gave_up.wait_for(|s| *s) => return Ok(cambrain_worker::WorkerStats::default()),
                };
                let stats = cambrain_worker::run(session.clone(), opts, async move {
                    let _ = stop.wait_for(|s| *s).await;
                })
                .await
                .map_err(|e| e.to_string())?;
                let _ = session.close().await;
                Ok::<_, String>(stats)
            }));
        }
        let result = service::serve(router.clone(), engine, opts, on_progress).await;
        // Tell the workers first, while the router is still up for their
        // last messages; then give them all together a few seconds, so one
        // that is stuck (still connecting, say) does not hold the run's end.
        let _ = stop_tx.send(true);
        let aborts: Vec<_> = workers.iter().map(|w| w.abort_handle()).collect();
        let all = async {
            for w in workers {
                match w.await {
                    Ok(Ok(_)) => {}
                    Ok(Err(e)) => tracing::warn!(error = %e, "a worker stopped with an error"),
                    Err(e) => tracing::warn!(error = %e, "a worker task failed"),
                }
            }
        };
        if tokio::time::timeout(Duration::from_secs(5), all).await.is_err() {
            tracing::warn!("workers did not stop within 5 s; leaving them");
            aborts.iter().for_each(|a| a.abort());
        }
        let _ = router.close().await;
        result
    });
    rt.shutdown_timeout(Duration::from_secs(2));
    result
}
