//! Formal proofs of the units' handshakes (`tools/formal.sh`, the wrappers
//! `rtl/formal/*_props.sv`; docs/ARCHITECTURE.md, "Formal proofs of the handshakes"):
//! every proof passes (k-induction, its base case and the covers), and a deliberately
//! broken copy of each unit fails its proof with a counterexample trace, so that a pass
//! means something.
//!
//! A broken copy is the unit's RTL with one textual substitution, in a scratch directory
//! under the target directory; `tools/formal.sh --rtl` proves it against the unchanged
//! wrapper. The substituted text must occur exactly once, so an RTL edit that removes it
//! fails here instead of silently testing nothing.
//!
//! The proofs need yosys, yosys-smtbmc and z3: a missing tool fails the tests with a
//! one-line message naming it (tools/test.sh installs them as root).
//!
//! The two tests run in parallel (273 s on two cores, most of it the cache's proofs under
//! its three replacement policies).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tex_tests::{repo, run, text};

/// The proofs the suite runs, the slowest first: (unit, tools/formal.sh options, results
/// directory). The cache is proven under each of its three replacement policies (its
/// victim choice is the policy's); the covers, which do not depend on the policy, run
/// under the default one.
const PROOFS: [(&str, &[&str], &str); 8] = [
    ("tex_cache", &[], "tex_cache"),
    ("tex_cache", &["--set", "POLICY=1", "--only", "base,induction"], "tex_cache-fifo"),
    ("tex_cache", &["--set", "POLICY=2", "--only", "base,induction"], "tex_cache-plru"),
    ("tex_fetch", &[], "tex_fetch"),
    ("tex_trilinear", &[], "tex_trilinear"),
    ("tex_addr_gen", &[], "tex_addr_gen"),
    ("tex_contour", &[], "tex_contour"),
    ("tex_mapping", &[], "tex_mapping"),
];

/// A broken copy: in `rtl/<file>`, `from` (exactly once) becomes `to`.
struct Break {
    unit: &'static str,
    file: &'static str,
    from: &'static str,
    to: &'static str,
    /// The base case's depth, when the unit's default is too shallow for the bug.
    depth: Option<u32>,
}

/// One broken copy per unit (docs/ARCHITECTURE.md, "Formal proofs of the handshakes", lists what each breaks).
const BREAKS: [Break; 6] = [
    // The cache may replace a line that a queued fragment still needs: its victim ignores
    // refs. Needs three allocations in one set, so five cycles.
    Break {
        unit: "tex_cache",
        file: "tex_cache.v",
        from: "      assign elig[w] = (refs_m[w*RB +: RB] == {RB{1'b0}}) && !hit_m[w];",
        to: "      assign elig[w] = !hit_m[w];",
        depth: Some(5),
    },
    // The fetch pops a head at its first round even when a bank conflict needs a second:
    // the fragment is lost.
    Break {
        unit: "tex_fetch",
        file: "tex_fetch.v",
        from: "  assign pop_o   = go && done;",
        to: "  assign pop_o   = go;",
        depth: None,
    },
    // The ALU's output stage ignores out_ready_i (the stall condition dropped): a stalled
    // output is overwritten, and the unit takes input while full.
    Break {
        unit: "tex_trilinear",
        file: "tex_trilinear.v",
        from: "  assign en_3       = !s3_valid_q || out_ready_i;",
        to: "  assign en_3       = 1'b1;",
        depth: None,
    },
    // The address generator's ready chain skips stage 5: stage 4 waits behind a stalled
    // stage 6 even when stage 5 is empty (a bubble not collapsed, input refused early).
    Break {
        unit: "tex_addr_gen",
        file: "tex_addr_gen.v",
        from: "  assign en_4       = !s4_valid_q || en_5;",
        to: "  assign en_4       = !s4_valid_q || en_6;",
        depth: None,
    },
    // The contour unit is always ready: an input taken while it is full and stalled is lost.
    Break {
        unit: "tex_contour",
        file: "tex_contour.v",
        from: "  assign in_ready_o = en_1;",
        to: "  assign in_ready_o = 1'b1;",
        depth: None,
    },
    // The mapping unit says it is ready while its first stage, full and stalled, will not
    // load: the point offered is dropped.
    Break {
        unit: "tex_mapping",
        file: "tex_mapping.v",
        from: "  assign in_ready_o = g_st[0].en;",
        to: "  assign in_ready_o = 1'b1;",
        depth: None,
    },
];

/// The target directory (`$CARGO_TARGET_DIR` or target/).
fn target_dir() -> PathBuf {
    let cosim = tex_cosim::cache_dir();
    cosim.parent().map(Path::to_path_buf).unwrap_or_else(|| repo().join("target"))
}

/// Fails, in one line naming them, when yosys, yosys-smtbmc or z3 is not on PATH.
fn require_tools() {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let missing: Vec<&str> = ["yosys", "yosys-smtbmc", "z3"]
        .into_iter()
        .filter(|t| !std::env::split_paths(&path).any(|d| d.join(t).is_file()))
        .collect();
    assert!(
        missing.is_empty(),
        "formal proofs need {}: missing (Debian: apt-get install -y yosys z3, or run tools/test.sh as root)",
        missing.join(", ")
    );
}

fn formal(args: &[&str]) -> Output {
    run(Command::new("bash").arg("tools/formal.sh").args(args))
}

/// The line tools/formal.sh printed for `unit`.
fn line_of<'a>(out: &'a str, unit: &str) -> Option<&'a str> {
    out.lines().find(|l| l.starts_with(&format!("{unit} ")))
}

#[test]
fn every_proof_passes() {
    require_tools();
    let root = target_dir().join("formal");
    let mut failures = Vec::new();
    for (unit, opts, name) in PROOFS {
        let out_dir = root.join(name);
        let mut args = vec!["--out", out_dir.to_str().unwrap()];
        args.extend(opts);
        args.push(unit);
        let o = formal(&args);
        let t = text(&o);
        eprint!("{name}: {t}");
        let passed = line_of(&t, unit).is_some_and(|l| l.starts_with(&format!("{unit} PASSED")));
        if !o.status.success() || !passed {
            failures.push(format!("{name}: the proof did not pass (logs in {}):\n{t}", out_dir.join(unit).display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_broken_copy_fails_its_proof_with_a_counterexample() {
    require_tools();
    let root = target_dir().join("formal-broken");
    let mut failures = Vec::new();
    for b in &BREAKS {
        let dir = root.join(b.unit);
        let _ = std::fs::remove_dir_all(&dir);
        let rtl = dir.join("rtl");
        std::fs::create_dir_all(&rtl).unwrap();
        // The whole of rtl/*.v (a unit may span several files), then the substitution.
        for e in std::fs::read_dir(repo().join("rtl")).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "v") {
                std::fs::copy(&p, rtl.join(p.file_name().unwrap())).unwrap();
            }
        }
        let file = rtl.join(b.file);
        let src = std::fs::read_to_string(&file).unwrap();
        let n = src.matches(b.from).count();
        assert_eq!(n, 1, "{}: the text to break occurs {n} times in rtl/{}, not once:\n{}", b.unit, b.file, b.from);
        std::fs::write(&file, src.replacen(b.from, b.to, 1)).unwrap();

        let out = dir.join("out");
        let depth = b.depth.map(|d| d.to_string());
        let mut args = vec!["--rtl", rtl.to_str().unwrap(), "--out", out.to_str().unwrap(), "--only", "base"];
        if let Some(d) = &depth {
            args.extend(["--depth", d.as_str()]);
        }
        args.push(b.unit);
        let o = formal(&args);
        let t = text(&o);
        eprint!("broken {}: {t}", b.unit);
        let vcd = out.join(b.unit).join("base.vcd");
        let failed_on_assert = line_of(&t, b.unit)
            .is_some_and(|l| l.starts_with(&format!("{} FAILED base case", b.unit)) && l.contains("rtl/formal/"));
        let trace = std::fs::metadata(&vcd).map(|m| m.len() > 0).unwrap_or(false);
        if o.status.success() || !failed_on_assert || !trace {
            failures.push(format!(
                "{}: the broken copy ({} -> {}) did not fail on an assertion with a counterexample in {}:\n{t}",
                b.unit,
                b.from.trim(),
                b.to.trim(),
                vcd.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
