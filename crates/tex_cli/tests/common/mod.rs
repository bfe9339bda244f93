//! Helpers shared by the `tmu` binary's end-to-end tests.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (the tests run `tmu` from there, as the README does).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Runs the `tmu` binary built for this test from the repository root.
pub fn tmu(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tmu")).args(args).current_dir(repo()).output().expect("run tmu")
}

/// A fresh scratch directory under target/e2e-cli/.
pub fn scratch(name: &str) -> PathBuf {
    let d = repo().join("target/e2e-cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts a clean failure: non-zero exit, a single stderr line containing every needle.
pub fn fails_with(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure, got success; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one error line, got: {err}");
    for n in needles {
        assert!(lines[0].contains(n), "'{n}' not in: {}", lines[0]);
    }
}
