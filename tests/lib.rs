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

/// The Yosys the docs' cell counts belong to (`yosys -V`): counts differ between versions.
pub const YOSYS_VERSION: &str = "Yosys 0.23 (git sha1 7ce5011c24b)";

/// Fails unless the installed Yosys is [`YOSYS_VERSION`], naming the generated block
/// whose cell counts would not be comparable (rather than comparing or re-blessing them).
pub fn assert_yosys_version(block: &str) {
    let o = Command::new("yosys")
        .arg("-V")
        .output()
        .unwrap_or_else(|e| panic!("cannot run yosys: {e} (the README test command installs it)"));
    let version = String::from_utf8_lossy(&o.stdout).trim().to_string();
    assert_eq!(
        version, YOSYS_VERSION,
        "the cell counts of docs/ARCHITECTURE.md (block '{block}') belong to {YOSYS_VERSION}, this is {version}: \
         install that version, or re-measure on this one (YOSYS_VERSION in tests/lib.rs, then TMU_BLESS=1)"
    );
}

/// Generated figure blocks in the docs: the text between
/// `<!-- BEGIN GENERATED id: command -->` and `<!-- END GENERATED id -->` in a Markdown
/// file is owned by the test that computes those figures, so a figure cannot drift from
/// the code without that test failing.
///
/// The test that measures the figures renders the block and calls [`check_block`]. On a
/// difference it fails, names the block and writes the fresh text next to the old one
/// (`target/docs-fresh/<id>.md`); `TMU_BLESS=1` rewrites the block in place instead (then
/// review the diff and commit it, as for any changed figure).
pub mod docs {
    use std::path::{Path, PathBuf};

    fn markers(id: &str) -> (String, String) {
        (format!("<!-- BEGIN GENERATED {id}:"), format!("<!-- END GENERATED {id} -->"))
    }

    /// `file` (relative to the repository root) read whole, and the byte range of block
    /// `id`'s body in it: the lines after the BEGIN line, up to the END line. Panics
    /// naming the file when the block is missing or unterminated.
    fn locate(file: &str, id: &str) -> (PathBuf, String, std::ops::Range<usize>) {
        let path = super::repo().join(file);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (b, e) = markers(id);
        let start = text.find(&b).unwrap_or_else(|| panic!("{file}: no generated block '{id}' ({b} ...)"));
        let body_start = start + text[start..].find('\n').expect("BEGIN line ends") + 1;
        let end = text[body_start..].find(&e).unwrap_or_else(|| panic!("{file}: block '{id}' has no {e}"));
        (path, text, body_start..body_start + end)
    }

    fn fresh_dir() -> PathBuf {
        tex_cosim::cache_dir().join("../docs-fresh")
    }

    /// Serialises the read-compare-rewrite of [`check_block`] between the tests of one
    /// binary (cargo runs test binaries one at a time), so that two blessing tests
    /// cannot lose each other's block.
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

    /// Compares block `id` of `file` with `fresh` (the text the measuring test renders).
    pub fn check_block(file: &str, id: &str, fresh: &str) {
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let fresh = if fresh.ends_with('\n') { fresh.to_string() } else { format!("{fresh}\n") };
        let (path, text, body) = locate(file, id);
        let old = &text[body.clone()];
        if old == fresh {
            return;
        }
        if std::env::var_os("TMU_BLESS").is_some_and(|v| v == "1") {
            let new = format!("{}{}{}", &text[..body.start], fresh, &text[body.end..]);
            std::fs::write(&path, new).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            eprintln!("{file}: block '{id}' rewritten (TMU_BLESS=1)");
            return;
        }
        let dir = fresh_dir();
        let _ = std::fs::create_dir_all(&dir);
        let out = dir.join(format!("{id}.md"));
        let _ = std::fs::write(&out, &fresh);
        let first = old
            .lines()
            .zip(fresh.lines())
            .find(|(a, b)| a != b)
            .map(|(a, b)| format!("\n  docs:  {a}\n  fresh: {b}"))
            .unwrap_or_else(|| format!("\n  docs has {} lines, fresh {}", old.lines().count(), fresh.lines().count()));
        panic!(
            "{file}: generated block '{id}' differs from a fresh run (fresh text in {}; TMU_BLESS=1 rewrites it):{first}",
            Path::new(&out).display()
        );
    }
}
