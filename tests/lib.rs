//! Helpers shared by the end-to-end tests: running external tools so that a missing
//! tool fails the test with the tool's name instead of skipping it.

use std::path::PathBuf;
use std::process::{Command, Output};

pub fn repo() -> PathBuf {
    tex_cosim::repo_root()
}

/// Runs a command from the repository root; panics naming the tool if it cannot start.
pub fn run(cmd: &mut Command) -> Output {
    let prog = cmd.get_program().to_string_lossy().into_owned();
    cmd.current_dir(repo()).output().unwrap_or_else(|e| {
        panic!("cannot run {prog}: {e} (the README test command installs verilator, iverilog and yosys)")
    })
}

pub fn text(o: &Output) -> String {
    let mut s = String::from_utf8_lossy(&o.stdout).into_owned();
    s.push_str(&String::from_utf8_lossy(&o.stderr));
    s
}

/// Parses the last `P passed, F failed` line.
pub fn passed_failed(out: &str) -> Option<(u64, u64)> {
    out.lines().rev().find_map(|l| {
        let l = l.trim();
        let (p, rest) = l.split_once(" passed, ")?;
        let f = rest.strip_suffix(" failed")?;
        Some((p.trim().parse().ok()?, f.trim().parse().ok()?))
    })
}

/// A scratch directory under target/ unique to this test.
pub fn scratch(name: &str) -> PathBuf {
    let d = tex_cosim::cache_dir().join("../e2e").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
