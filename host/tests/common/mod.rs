//! Helpers shared by the integration tests that run the `dualrub` binary
//! as a process: spawning it, reading its output, checking a clean
//! failure, scratch directories and their listings.
//!
//! Each test file includes this with `mod common;`; not every file uses
//! every helper.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `dualrub` binary as a command (`DUALRUB_TEST_BIN` overrides the
/// path, e.g. to run the reliability tests against a release build).
pub fn bin() -> Command {
    match std::env::var_os("DUALRUB_TEST_BIN") {
        Some(bin) => Command::new(bin),
        None => Command::new(env!("CARGO_BIN_EXE_dualrub")),
    }
}

/// Runs `dualrub ARGS…` to completion.
pub fn dualrub(args: &[&str]) -> Output {
    bin()
        .args(args)
        .output()
        .expect("cannot run the dualrub binary")
}

/// Bytes as UTF-8 text (they must be UTF-8).
pub fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

/// Bytes as text, invalid UTF-8 replaced.
pub fn lossy(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The process's stdout (UTF-8).
pub fn stdout(o: &Output) -> String {
    text(&o.stdout)
}

/// The process's stderr (UTF-8).
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}

/// The run failed cleanly: a non-zero exit code (not a signal), no
/// panic, and stderr names every one of `needles`.
pub fn assert_fails_naming(o: &Output, needles: &[&str]) {
    let err = lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure; stderr: {err}");
    assert!(o.status.code().is_some(), "killed by a signal: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr does not name {n:?}: {err}");
    }
}

/// A path for one test under the test target's scratch directory,
/// `<test file>-<name>`, with whatever an earlier run left there removed
/// (not created).
pub fn scratch(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("{}-{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}

/// The names in directory `dir`, sorted (the directory must exist).
pub fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
