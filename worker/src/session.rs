//! One zenoh session configuration for every role (coordinator, worker,
//! observer), built the same way everywhere:
//!
//! 1. a configuration file (JSON5) if one is given, else zenoh's defaults;
//! 2. the mode asked for (`--mode`), else the file's, else the role's
//!    (`router` for a coordinator, `client` otherwise);
//! 3. listen and connect endpoints given on the command line, replacing the
//!    file's only when some are given (a file's `listen` is used otherwise);
//! 4. our defaults where the file says nothing: multicast scouting off (it
//!    stays off unless a file or `--cfg` turns it on), a 3 s link lease, and
//!    clients that retry their connection for ever;
//! 5. every `--cfg KEY:VALUE` (zenoh's own syntax: a key path and a JSON5
//!    value), last, so it can change anything.

use std::path::{Path, PathBuf};

/// What a session is for; it sets the default mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The coordinator: a router that workers and observers connect to.
    Coordinator,
    /// A worker: a client of the coordinator or a router.
    Worker,
    /// `status`, `watch`, `artifacts get`: a client.
    Observer,
}

/// How to build a session's configuration (see the module's text).
#[derive(Clone, Debug, Default)]
pub struct SessionConfig {
    /// A zenoh configuration file (JSON5).
    pub file: Option<PathBuf>,
    /// `router`, `peer` or `client`; default by role.
    pub mode: Option<String>,
    /// Endpoints to listen on (replace the file's when not empty).
    pub listen: Vec<String>,
    /// Endpoints to connect to (replace the file's when not empty).
    pub connect: Vec<String>,
    /// `KEY:VALUE` settings applied last.
    pub cfg: Vec<String>,
    /// Turn multicast scouting off even if the file turns it on.
    pub no_multicast_scouting: bool,
}

/// A configuration that cannot be built: what and where.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

/// Whether the JSON5 text `file` sets `path` (`a/b/c`).
fn sets(file: &Option<serde_json::Value>, path: &str) -> bool {
    let mut v = match file {
        Some(v) => v,
        None => return false,
    };
    for part in path.split('/') {
        match v.get(part) {
            Some(next) => v = next,
            None => return false,
        }
    }
    true
}

impl SessionConfig {
    /// The zenoh configuration for `role`.
    pub fn build(&self, role: Role) -> Result<zenoh::Config, ConfigError> {
        let (mut c, text) = match &self.file {
            Some(f) => {
                let where_ = f.display();
                let c = zenoh::Config::from_file(f)
                    .map_err(|e| ConfigError(format!("{where_}: not a zenoh configuration: {e}")))?;
                let text = std::fs::read_to_string(f).map_err(|e| ConfigError(format!("{where_}: {e}")))?;
                let v: serde_json::Value =
                    json5::from_str(&text).map_err(|e| ConfigError(format!("{where_}: not JSON5: {e}")))?;
                (c, Some(v))
            }
            None => (zenoh::Config::default(), None),
        };
        let set = |c: &mut zenoh::Config, k: &str, v: &str, from: &str| {
            c.insert_json5(k, v)
                .map_err(|e| ConfigError(format!("{from}: {k} = {v}: {e}")))
        };
        let from_file = text.as_ref().and_then(|v| v.get("mode")).and_then(|m| m.as_str());
        let mode = match (&self.mode, from_file, role) {
            (Some(m), _, _) => m.as_str(),
            (None, Some(m), _) => m,
            (None, None, Role::Coordinator) => "router",
            (None, None, _) => "client",
        };
        if !["router", "peer", "client"].contains(&mode) {
            let source = match (&self.mode, &self.file) {
                (None, Some(f)) => format!("{}: mode", f.display()),
                _ => "--mode".to_string(),
            };
            return Err(ConfigError(format!("{source} {mode:?}: router, peer or client")));
        }
        set(&mut c, "mode", &format!("\"{mode}\""), "--mode")?;
        let list = |v: &[String]| serde_json::to_string(v).expect("strings serialise");
        if !self.listen.is_empty() {
            set(&mut c, "listen/endpoints", &list(&self.listen), "--listen")?;
        }
        if !self.connect.is_empty() {
            set(&mut c, "connect/endpoints", &list(&self.connect), "--connect")?;
        }
        if !sets(&text, "scouting/multicast/enabled") || self.no_multicast_scouting {
            set(&mut c, "scouting/multicast/enabled", "false", "our defaults")?;
        }
        if !sets(&text, "transport/link/tx/lease") {
            set(&mut c, "transport/link/tx/lease", "3000", "our defaults")?;
        }
        if mode == "client" && !sets(&text, "connect/timeout_ms") {
            // Wait for the coordinator for ever (a worker pool may start
            // first); the callers say every few seconds that they wait.
            set(&mut c, "connect/timeout_ms", "-1", "our defaults")?;
        }
        for kv in &self.cfg {
            let (k, v) = kv.split_once(':').ok_or_else(|| {
                ConfigError(format!(
                    "--cfg {kv:?}: write KEY:VALUE, e.g. transport/link/tx/lease:5000"
                ))
            })?;
            set(&mut c, k, v, "--cfg")?;
        }
        if self.no_multicast_scouting {
            set(&mut c, "scouting/multicast/enabled", "false", "--no-multicast-scouting")?;
        }
        Ok(c)
    }

    /// A configuration with only endpoints: `listen` for a coordinator,
    /// `connect` otherwise.
    pub fn endpoints(role: Role, endpoints: &[String]) -> Self {
        let mut s = SessionConfig::default();
        match role {
            Role::Coordinator => s.listen = endpoints.to_vec(),
            _ => s.connect = endpoints.to_vec(),
        }
        s
    }

    /// The configuration file, if any.
    pub fn file(&self) -> Option<&Path> {
        self.file.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(c: &zenoh::Config, k: &str) -> serde_json::Value {
        serde_json::from_str(&c.get_json(k).unwrap()).unwrap()
    }

    fn file(name: &str, text: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("cambrain-session-{}-{name}.json5", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_files_listen_endpoints_are_used_unless_listen_is_given() {
        let f = file("listen", "{ listen: { endpoints: [\"tcp/0.0.0.0:7999\"] } }");
        let mut s = SessionConfig {
            file: Some(f.clone()),
            ..Default::default()
        };
        let c = s.build(Role::Coordinator).unwrap();
        assert_eq!(get(&c, "listen/endpoints"), serde_json::json!(["tcp/0.0.0.0:7999"]));
        assert_eq!(get(&c, "mode"), "router");
        s.listen = vec!["tcp/127.0.0.1:7111".into()];
        let c = s.build(Role::Coordinator).unwrap();
        assert_eq!(get(&c, "listen/endpoints"), serde_json::json!(["tcp/127.0.0.1:7111"]));
        let _ = std::fs::remove_file(f);
    }

    #[test]
    fn a_files_mode_is_used_unless_mode_is_given() {
        // A coordinator behind zenohd, as make-certs.sh --router writes it.
        let f = file(
            "mode",
            "{ mode: \"client\", connect: { endpoints: [\"quic/10.0.0.1:7447\"] } }",
        );
        let mut s = SessionConfig {
            file: Some(f.clone()),
            ..Default::default()
        };
        let c = s.build(Role::Coordinator).unwrap();
        assert_eq!(get(&c, "mode"), "client");
        assert_eq!(
            get(&c, "connect/timeout_ms"),
            -1,
            "a client coordinator waits for its router"
        );
        s.mode = Some("router".into());
        assert_eq!(get(&s.build(Role::Coordinator).unwrap(), "mode"), "router");
        let bad = file("badmode", "{ mode: \"boss\" }");
        let e = SessionConfig {
            file: Some(bad.clone()),
            ..Default::default()
        }
        .build(Role::Worker)
        .unwrap_err()
        .to_string();
        assert!(e.contains("boss"), "{e}");
        for f in [f, bad] {
            let _ = std::fs::remove_file(f);
        }
    }

    #[test]
    fn multicast_stays_off_unless_asked_for() {
        let none = SessionConfig::endpoints(Role::Worker, &["tcp/127.0.0.1:7447".into()]);
        let c = none.build(Role::Worker).unwrap();
        assert_eq!(get(&c, "scouting/multicast/enabled"), false);
        assert_eq!(get(&c, "mode"), "client");
        // A file without a scouting section: still off.
        let quiet = file("quiet", "{ connect: { endpoints: [\"tcp/10.0.0.5:7447\"] } }");
        let c = SessionConfig {
            file: Some(quiet.clone()),
            ..Default::default()
        }
        .build(Role::Worker)
        .unwrap();
        assert_eq!(get(&c, "scouting/multicast/enabled"), false);
        assert_eq!(get(&c, "connect/endpoints"), serde_json::json!(["tcp/10.0.0.5:7447"]));
        // A file that asks for it: on; --no-multicast-scouting: off again.
        let loud = file("loud", "{ scouting: { multicast: { enabled: true } } }");
        let mut s = SessionConfig {
            file: Some(loud.clone()),
            ..Default::default()
        };
        assert_eq!(
            get(&s.build(Role::Observer).unwrap(), "scouting/multicast/enabled"),
            true
        );
        s.no_multicast_scouting = true;
        assert_eq!(
            get(&s.build(Role::Observer).unwrap(), "scouting/multicast/enabled"),
            false
        );
        for f in [quiet, loud] {
            let _ = std::fs::remove_file(f);
        }
    }

    #[test]
    fn cfg_and_mode_apply_and_bad_ones_say_what() {
        let s = SessionConfig {
            mode: Some("peer".into()),
            cfg: vec![
                "transport/link/tx/lease:5000".into(),
                "scouting/multicast/enabled:true".into(),
            ],
            ..Default::default()
        };
        let c = s.build(Role::Worker).unwrap();
        assert_eq!(get(&c, "mode"), "peer");
        assert_eq!(get(&c, "transport/link/tx/lease"), 5000);
        assert_eq!(get(&c, "scouting/multicast/enabled"), true);
        let bad = |s: SessionConfig, needle: &str| {
            let e = s.build(Role::Worker).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle:?} not in {e}");
        };
        bad(
            SessionConfig {
                cfg: vec!["lease".into()],
                ..Default::default()
            },
            "write KEY:VALUE",
        );
        bad(
            SessionConfig {
                cfg: vec!["no/such/key:1".into()],
                ..Default::default()
            },
            "--cfg: no/such/key",
        );
        bad(
            SessionConfig {
                mode: Some("boss".into()),
                ..Default::default()
            },
            "router, peer or client",
        );
        bad(
            SessionConfig {
                file: Some(file("broken", "{ mode: ")),
                ..Default::default()
            },
            "not a zenoh configuration",
        );
    }
}
