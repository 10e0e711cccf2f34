//! End-to-end tests of the `cambrain` binary, run as real processes.
//!
//! The tests live in `tests/`; this library only finds (or builds) the
//! binary and the shared KSim worlds for them.

use std::ops::{Deref, DerefMut};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// The `cambrain` binary: `$CAMBRAIN_BIN`, or the workspace's debug build,
/// built first if it is not there.
pub fn cambrain_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("CAMBRAIN_BIN") {
        return PathBuf::from(p);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target"));
    let bin = target
        .join("debug")
        .join(format!("cambrain{}", std::env::consts::EXE_SUFFIX));
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--quiet", "-p", "cambrain", "--bin", "cambrain"])
        .current_dir(workspace())
        .status()
        .expect("running cargo build for the cambrain binary");
    assert!(status.success(), "cargo build -p cambrain failed");
    assert!(bin.is_file(), "no binary at {}", bin.display());
    bin
}

/// The KSim 2.0 world files (not part of this repository: see the README):
/// `$CAMBRAIN_KSIM_WORLDS`, or `../shared/ksim/worlds` beside the workspace.
/// Without them the calling test (`test`) says SKIPPED and returns, unless
/// `CAMBRAIN_REQUIRE_KSIM=1` (as in CI), which makes it fail.
pub fn ksim_worlds(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("CAMBRAIN_KSIM_WORLDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("../shared/ksim/worlds"));
    if dir.is_dir() {
        return Some(dir);
    }
    let why = format!(
        "KSim worlds not found at {}: set CAMBRAIN_KSIM_WORLDS to the folder of KSim 2.0 .world files",
        dir.display()
    );
    assert!(std::env::var("CAMBRAIN_REQUIRE_KSIM").as_deref() != Ok("1"), "{why}");
    skipped(test, &why);
    None
}

/// For a test that cannot run here (`why`): fails it if `require` (one of
/// `.ci/run`'s `CAMBRAIN_REQUIRE_*` variables) is set, else says SKIPPED
/// (see [`skipped`]) so the caller can return.
pub fn cannot_run(test: &str, why: &str, require: &str) {
    assert!(std::env::var_os(require).is_none(), "{test}: {why} ({require} is set)");
    skipped(test, why);
}

/// Says that `test` is skipped and why, straight to the process's stderr,
/// past the test harness's capture, so the skip shows in a normal `cargo
/// test`.
pub fn skipped(test: &str, why: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
}

/// A fresh scratch folder for one test. A test's folder stays after it (to
/// look at when it fails); the first call in a test process removes the
/// folders of earlier test processes that are no longer running.
pub fn scratch(name: &str) -> PathBuf {
    static SWEEP: std::sync::Once = std::sync::Once::new();
    SWEEP.call_once(sweep_old_scratch);
    let dir = std::env::temp_dir().join(format!("cambrain-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating a scratch folder");
    dir
}

/// Removes `cambrain-test-<pid>-*` folders whose process is gone (Linux:
/// no `/proc/<pid>`); anything else in the temporary folder is left alone.
fn sweep_old_scratch() {
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else {
        return;
    };
    let me = std::process::id();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix("cambrain-test-") else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != me && Path::new("/proc/self").exists() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Headless Chromium for the replay page's test: `$CHROMIUM`, or Debian's
/// `/usr/bin/chromium` (`.ci/run` installs it: `apt-get install chromium`).
/// `None` when there is none and `CAMBRAIN_REQUIRE_BROWSER` is unset (a
/// fresh machine without it); with that variable set (as `.ci/run` does) a
/// missing browser fails the test.
pub fn chromium() -> Option<PathBuf> {
    let p = std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    if p.is_file() {
        return Some(p);
    }
    assert!(
        std::env::var_os("CAMBRAIN_REQUIRE_BROWSER").is_none(),
        "no Chromium at {}: install Debian's chromium (apt-get install chromium) or set CHROMIUM",
        p.display()
    );
    skipped(
        "the browser checks",
        &format!(
            "no Chromium at {} (apt-get install chromium, or set CHROMIUM)",
            p.display()
        ),
    );
    None
}

/// The DOM of `url` after its scripts ran, from headless Chromium (`None`
/// when there is no browser, see [`chromium`]).
pub fn dump_dom(url: &str) -> Option<String> {
    let browser = chromium()?;
    let profile = scratch("chromium-profile");
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(url)
        .output()
        .expect("running chromium");
    let _ = std::fs::remove_dir_all(&profile);
    assert!(
        out.status.success(),
        "chromium failed on {url}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// A child process that is killed and reaped when it is dropped, so a test
/// that fails part-way (a panic unwinds past its `kill`) leaves no process
/// of its own running behind it.
#[derive(Debug)]
pub struct Proc(Child);

impl From<Child> for Proc {
    fn from(c: Child) -> Self {
        Proc(c)
    }
}

impl Deref for Proc {
    type Target = Child;
    fn deref(&self) -> &Child {
        &self.0
    }
}

impl DerefMut for Proc {
    fn deref_mut(&mut self) -> &mut Child {
        &mut self.0
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_proc_is_killed_and_reaped() {
        let p = Proc::from(Command::new("sleep").arg("60").spawn().expect("sleep runs"));
        let pid = p.id();
        assert!(Path::new(&format!("/proc/{pid}")).exists());
        drop(p);
        // Reaped, so not even a zombie is left under its pid.
        assert!(
            !Path::new(&format!("/proc/{pid}")).exists(),
            "process {pid} is still there"
        );
    }
}
