//! Finding and asking a running coordinator, as `cambrain status`,
//! `watch` and `artifact` do: which run a router reaches, and the first
//! answer to a query.

use crate::cluster::zenoh_message;
use crate::service::ServiceError;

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
