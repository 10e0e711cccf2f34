//! Reaching and asking a running coordinator, as `cambrain worker`,
//! `status`, `watch` and `artifacts get` do: a client session that says
//! while it waits, which run a router reaches, the status and artifact
//! queries, and the progress feed.

use std::time::Duration;

use cambrain_protocol::keys;
use cambrain_protocol::report::Progress;

use crate::cluster::zenoh_message;
use crate::service::ServiceError;

/// Why a client could not get what it asked for; each says what to try.
#[derive(Debug, thiserror::Error)]
pub enum ObserveError {
    /// zenoh refused the session or a call.
    #[error("{role}: connecting to {at}: {why}\n  try: check the endpoint (tcp/HOST:PORT), and that the coordinator or router runs there")]
    Connect {
        /// Who was connecting ("worker w1", "observer").
        role: String,
        /// The endpoints.
        at: String,
        /// zenoh's reason.
        why: String,
    },
    /// Nothing answered at the endpoints in time.
    #[error("{role}: nothing answered at {at} within {secs:.0} s\n  try: is a coordinator (or router) running there? check the host and port, and that a firewall lets TCP through to it")]
    Unreachable {
        /// Who was connecting.
        role: String,
        /// The endpoints.
        at: String,
        /// How long it waited.
        secs: f64,
    },
    /// Connected, but no coordinator has a run there.
    #[error("connected to {at}, but no coordinator has a run there within {secs:.0} s\n  try: start one (cambrain coordinator), or name the run with --run ID")]
    NoRun {
        /// The endpoints.
        at: String,
        /// How long it waited.
        secs: f64,
    },
    /// The coordinator (or a router's storage) answered with an error.
    #[error("{what}: {why}")]
    Refused {
        /// What was asked ("the coordinator of run r1").
        what: String,
        /// Its answer.
        why: String,
    },
    /// Nobody answered the query within 10 s.
    #[error("{0} within 10 s")]
    Unanswered(String),
    /// A zenoh call failed.
    #[error(transparent)]
    Service(#[from] ServiceError),
}

/// How endpoints are named in messages: the list, or the config file's.
fn endpoints(connect: &[String]) -> String {
    if connect.is_empty() {
        "the endpoints of the --config file".to_string()
    } else {
        connect.join(", ")
    }
}

/// Opens a client session with `cfg` (connecting to `connect`), telling
/// `waiting` every 5 s while nothing answers, and giving up after `limit`
/// (if one is given).
pub async fn open_client(
    cfg: zenoh::Config,
    connect: &[String],
    role: &str,
    limit: Option<Duration>,
    mut waiting: impl FnMut(&str),
) -> Result<zenoh::Session, ObserveError> {
    let started = std::time::Instant::now();
    // Its own task: opening can hold its thread while it retries.
    let mut open = tokio::spawn(async move { zenoh::open(cfg).await });
    let mut tick = tokio::time::interval(Duration::from_secs(5));
    tick.tick().await;
    let at = endpoints(connect);
    loop {
        tokio::select! {
            s = &mut open => {
                let s = s.map_err(|e| ServiceError::Runtime(format!("the session's task failed: {e}")))?;
                return s.map_err(|e| ObserveError::Connect { role: role.to_string(), at, why: zenoh_message(&e) });
            }
            _ = tick.tick() => {
                let waited = started.elapsed();
                if limit.is_some_and(|l| waited >= l) {
                    open.abort();
                    return Err(ObserveError::Unreachable { role: role.to_string(), at, secs: waited.as_secs_f64() });
                }
                waiting(&format!("{role}: waiting for {at} ({:.0} s so far; nothing answers yet: is the coordinator running?)", waited.as_secs_f64()));
            }
        }
    }
}

/// `run` if given, else the first run a coordinator has where `session`
/// reaches, waiting up to 10 s (see [`find_run`]).
pub async fn run_or_first(
    session: &zenoh::Session,
    run: Option<&str>,
    connect: &[String],
    waiting: impl FnMut(&str),
) -> Result<String, ObserveError> {
    if let Some(r) = run {
        return Ok(r.to_string());
    }
    const WAIT: Duration = Duration::from_secs(10);
    match tokio::time::timeout(WAIT, find_run(session, waiting)).await {
        Ok(found) => Ok(found?),
        Err(_) => Err(ObserveError::NoRun {
            at: endpoints(connect),
            secs: WAIT.as_secs_f64(),
        }),
    }
}

/// The latest progress snapshot of `run`, as JSON text.
pub async fn status(session: &zenoh::Session, run: &str) -> Result<String, ObserveError> {
    let what = format!("the coordinator of run {run}");
    match first_reply(session, &keys::status(run)).await? {
        Some(Ok(text)) => Ok(text),
        Some(Err(why)) => Err(ObserveError::Refused { what, why }),
        None => Err(ObserveError::Unanswered(format!("{what} did not answer"))),
    }
}

/// Module `module`'s artifact of `run`, as JSON text: from its coordinator
/// or from a router's storage, whichever answers first.
pub async fn artifact(session: &zenoh::Session, run: &str, module: &str) -> Result<String, ObserveError> {
    let what = format!("module {module} of run {run}");
    match first_reply(session, &keys::artifact(run, module)).await? {
        Some(Ok(text)) => Ok(text),
        Some(Err(why)) => Err(ObserveError::Refused { what, why }),
        None => Err(ObserveError::Unanswered(format!(
            "nobody answered for {what} (neither its coordinator nor a router's storage)"
        ))),
    }
}

/// The progress lines of a run, as its coordinator publishes them.
pub struct ProgressFeed {
    sub: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
}

impl ProgressFeed {
    /// The next progress line; `Some(Err(why))` for a message that is not
    /// one (nothing on the network is trusted), `None` once the session
    /// closes.
    pub async fn next(&self) -> Option<Result<Progress, String>> {
        let sample = self.sub.recv_async().await.ok()?;
        Some(serde_json::from_slice::<Progress>(&sample.payload().to_bytes()).map_err(|e| e.to_string()))
    }
}

/// Follows `run`'s progress from now on.
pub async fn progress(session: &zenoh::Session, run: &str) -> Result<ProgressFeed, ObserveError> {
    let sub = session
        .declare_subscriber(keys::progress(run))
        .await
        .map_err(|e| ServiceError::Zenoh(zenoh_message(&e)))?;
    Ok(ProgressFeed { sub })
}

/// Waits for a coordinator's liveliness token and returns its run id,
/// telling `waiting` every 5 s that it is still waiting and which routers it reaches.
///
/// Two ways to hear of a coordinator, so that a missed one is made up by
/// the other: a liveliness subscriber (with history) hears a token the
/// moment the router learns of it, and a liveliness query every 0.5 s asks
/// for the tokens the router holds.
pub async fn find_run(session: &zenoh::Session, mut waiting: impl FnMut(&str)) -> Result<String, ServiceError> {
    const COORDINATORS: &str = "cambrain/*/coordinator";
    let run_of = |sample: &zenoh::sample::Sample| {
        (sample.kind() == zenoh::sample::SampleKind::Put)
            .then(|| sample.key_expr().as_str().split('/').nth(1).map(str::to_string))
            .flatten()
    };
    let started = std::time::Instant::now();
    let arrivals = session
        .liveliness()
        .declare_subscriber(COORDINATORS)
        .history(true)
        .await
        .map_err(|e| ServiceError::Zenoh(zenoh_message(&e)))?;
    for attempt in 1u64.. {
        let replies = session
            .liveliness()
            .get(COORDINATORS)
            .await
            .map_err(|e| ServiceError::Zenoh(zenoh_message(&e)))?;
        while let Ok(reply) = replies.recv_async().await {
            if let Some(run) = reply.result().ok().and_then(run_of) {
                return Ok(run);
            }
        }
        if attempt % 10 == 0 {
            let routers: Vec<String> = session.info().routers_zid().await.map(|z| z.to_string()).collect();
            let via = if routers.is_empty() {
                "no router reached yet".to_string()
            } else {
                format!("connected to router {}", routers.join(", "))
            };
            waiting(&format!(
                "{via}, waiting for a coordinator to start a run ({:.0} s so far)",
                started.elapsed().as_secs_f64()
            ));
        }
        let pause = tokio::time::sleep(std::time::Duration::from_millis(500));
        tokio::pin!(pause);
        loop {
            tokio::select! {
                _ = &mut pause => break,
                s = arrivals.recv_async() => {
                    if let Some(run) = s.ok().as_ref().and_then(run_of) {
                        return Ok(run);
                    }
                }
            }
        }
    }
    unreachable!("the loop only ends by returning")
}

/// The first reply to a query of `key`: a value's text, or an error
/// reply's. A query answered by nobody is asked again, every 0.2 s for up
/// to 10 s: a session that has only just opened may not have heard of the
/// queryable yet, and zenoh sends a query only towards queryables it knows
/// (seen through zenohd: `cambrain status` right after connecting got no
/// reply). `None` if nobody answered.
pub async fn first_reply(session: &zenoh::Session, key: &str) -> Result<Option<Result<String, String>>, ServiceError> {
    let text = |b: &zenoh::bytes::ZBytes| String::from_utf8_lossy(&b.to_bytes()).into_owned();
    let until = std::time::Instant::now() + std::time::Duration::from_secs(10);
    loop {
        let left = until.saturating_duration_since(std::time::Instant::now());
        let replies = session
            .get(key)
            .timeout(left.max(std::time::Duration::from_millis(100)))
            .await
            .map_err(|e| ServiceError::Zenoh(zenoh_message(&e)))?;
        let mut error = None;
        while let Ok(reply) = replies.recv_async().await {
            match reply.result() {
                Ok(sample) => return Ok(Some(Ok(text(sample.payload())))),
                Err(e) => error = error.or(Some(text(e.payload()))),
            }
        }
        if let Some(e) = error {
            return Ok(Some(Err(e)));
        }
        if std::time::Instant::now() >= until {
            return Ok(None);
        }
        tokio::time::sleep(std::time::Duration::from_millis(200)).await;
    }
}
