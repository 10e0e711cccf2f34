//! Key expressions of the service (spec "Our protocol"). Run and worker ids
//! are single key segments: [`check_id`] refuses anything else.

/// Checks that `id` can be one key segment: 1 to 64 characters of
/// `A-Z a-z 0-9 - _ .`.
pub fn check_id(what: &str, id: &str) -> Result<(), String> {
    let ok = !id.is_empty()
        && id.len() <= 64
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "{what} {id:?}: use 1 to 64 of the characters A-Z a-z 0-9 - _ ."
        ))
    }
}

/// Liveliness token of a run's coordinator.
pub fn coordinator(run: &str) -> String {
    format!("cambrain/{run}/coordinator")
}
/// Liveliness token of a worker (run-independent).
pub fn worker(wid: &str) -> String {
    format!("cambrain/workers/{wid}")
}
/// All worker tokens.
pub fn workers() -> String {
    "cambrain/workers/*".into()
}
/// Where a worker says it is ready.
pub fn ready(run: &str, wid: &str) -> String {
    format!("cambrain/{run}/ready/{wid}")
}
/// Where a worker's batches go.
pub fn batch(run: &str, wid: &str) -> String {
    format!("cambrain/{run}/batch/{wid}")
}
/// Where a worker's results go.
pub fn fitness(run: &str, wid: &str) -> String {
    format!("cambrain/{run}/fitness/{wid}")
}
/// A task spec by content hash.
pub fn task(run: &str, hash_hex: &str) -> String {
    format!("cambrain/{run}/task/{hash_hex}")
}
/// Per-generation progress (JSON).
pub fn progress(run: &str) -> String {
    format!("cambrain/{run}/progress")
}
/// The status queryable (JSON).
pub fn status(run: &str) -> String {
    format!("cambrain/{run}/status")
}
/// A finished module (JSON).
pub fn artifact(run: &str, module: &str) -> String {
    format!("cambrain/{run}/artifact/{module}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_single_segments() {
        assert!(check_id("run", "paper-2026.1_a").is_ok());
        for bad in ["", "a/b", "a*", "$x", "a b", &"x".repeat(65)] {
            assert!(check_id("run", bad).is_err(), "{bad:?}");
        }
        assert_eq!(batch("r1", "w3"), "cambrain/r1/batch/w3");
        assert_eq!(artifact("r1", "avoid_obstacle"), "cambrain/r1/artifact/avoid_obstacle");
    }
}
