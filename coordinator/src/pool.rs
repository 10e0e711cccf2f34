//! A worker process's life, as `cambrain worker` lives it: find a run (or
//! take the one named), serve it until its coordinator goes or the user
//! stops the worker, and with `follow` look for the next run.

use cambrain_worker::{WorkerError, WorkerOptions};
use tokio::sync::watch;

use crate::cluster::zenoh_message;
use crate::observe;
use crate::service::ServiceError;

/// What runs a worker serves.
#[derive(Clone)]
pub struct Pool {
    /// The run to serve; `None`: the first run a coordinator has where the
    /// session reaches.
    pub run: Option<String>,
    /// When a run's coordinator goes, look for the next run instead of
    /// stopping.
    pub follow: bool,
    /// The worker (its `run` is set for each run it serves).
    pub worker: WorkerOptions,
}

/// Why a worker stopped serving.
#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    /// Finding a run, or a zenoh call, failed.
    #[error(transparent)]
    Service(#[from] ServiceError),
    /// Serving a run failed.
    #[error(transparent)]
    Worker(#[from] WorkerError),
}

/// Serves runs on `session` as `pool` says until `stop` turns true (or, without
/// `follow`, until the first run's coordinator goes), telling `say` what
/// it does.
pub async fn serve(
    session: &zenoh::Session,
    pool: Pool,
    stop: watch::Receiver<bool>,
    mut say: impl FnMut(&str),
) -> Result<(), PoolError> {
    let id = pool.worker.id.clone();
    let stopped = || {
        let mut rx = stop.clone();
        async move {
            let _ = rx.wait_for(|s| *s).await;
        }
    };
    loop {
        let run = match &pool.run {
            Some(r) => r.clone(),
            None => tokio::select! {
                r = observe::find_run(session, &mut say) => r?,
                _ = stopped() => return Ok(()),
            },
        };
        say(&format!(
            "worker {id}: serving run {run} with {} threads",
            pool.worker.threads.max(1)
        ));
        // The worker serves until the user stops it or, with `follow`, until
        // the run's coordinator goes (its liveliness token is deleted).
        let gone = session
            .liveliness()
            .declare_subscriber(cambrain_protocol::keys::coordinator(&run))
            .await
            .map_err(|e| ServiceError::Zenoh(zenoh_message(&e)))?;
        let user_stop = stopped();
        let follow = pool.follow;
        let until = async move {
            let coordinator_left = async {
                while let Ok(s) = gone.recv_async().await {
                    if s.kind() == zenoh::sample::SampleKind::Delete {
                        return;
                    }
                }
            };
            tokio::select! {
                _ = user_stop => {}
                _ = coordinator_left, if follow => {}
            }
        };
        let opts = WorkerOptions {
            run: run.clone(),
            ..pool.worker.clone()
        };
        let stats = cambrain_worker::run(session.clone(), opts, until).await?;
        say(&format!(
            "worker {id}: run {run}: {} batches evaluated, {} messages refused",
            stats.batches, stats.rejected
        ));
        if *stop.borrow() || !pool.follow {
            return Ok(());
        }
        say(&format!(
            "worker {id}: the coordinator of run {run} is gone; waiting for the next run"
        ));
        // A resumed run comes back under the same id: let the old token's
        // removal settle before looking again.
        tokio::time::sleep(std::time::Duration::from_millis(500)).await;
    }
}
