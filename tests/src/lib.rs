//! End-to-end tests of the `cambrain` binary, run as real processes.
//!
//! The tests live in `tests/`; this library only finds (or builds) the
//! binary and the shared KSim worlds for them.

use std::path::{Path, PathBuf};
use std::process::Command;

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

/// The KSim world files: `$CAMBRAIN_KSIM_WORLDS`, or `../shared/ksim/worlds`
/// beside the workspace.
pub fn ksim_worlds() -> PathBuf {
    let dir = std::env::var_os("CAMBRAIN_KSIM_WORLDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("../shared/ksim/worlds"));
    assert!(
        dir.is_dir(),
        "KSim worlds not found at {}: set CAMBRAIN_KSIM_WORLDS",
        dir.display()
    );
    dir
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cambrain-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating a scratch folder");
    dir
}
