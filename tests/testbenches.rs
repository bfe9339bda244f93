//! The self-checking Verilog testbenches pass the committed vectors under both Icarus
//! Verilog and Verilator, and fail on a corrupted expected file (so the pass means
//! something).

use std::process::Command;
use tex_tests::{passed_failed, repo, run, scratch, text};
use tex_vectors::{VectorSet, UNITS};

fn module(u: &str) -> String {
    format!("tex_{u}")
}

fn icarus(u: &str, exp: Option<&std::path::Path>) -> (u64, u64, bool) {
    let d = scratch(&format!("icarus_{u}_{}", exp.is_some()));
    let vvp = d.join("tb.vvp");
    let m = module(u);
    let o = run(Command::new("iverilog")
        .args(["-g2012", "-Wall", "-s", &format!("tb_{m}"), "-o"])
        .arg(&vvp)
        .arg(format!("rtl/tb/tb_{m}.sv"))
        .arg(format!("rtl/{m}.v"))
        .args(["-y", "rtl", "-Irtl/tb"]));
    assert!(o.status.success(), "iverilog {m}: {}", text(&o));
    let mut c = Command::new("vvp");
    c.arg("-n").arg(&vvp);
    if let Some(e) = exp {
        c.arg(format!("+exp={}", e.display()));
    }
    let o = run(&mut c);
    let (p, f) =
        passed_failed(&text(&o)).unwrap_or_else(|| panic!("vvp {m}: no 'N passed, N failed' line:\n{}", text(&o)));
    (p, f, o.status.success())
}

fn verilator(u: &str) -> (u64, u64, bool) {
    let d = scratch(&format!("verilator_tb_{u}"));
    let m = module(u);
    let o = run(Command::new("verilator")
        .args(["--binary", "-Wall", "--timing", "-O1", "--top-module", &format!("tb_{m}"), "-Mdir"])
        .arg(&d)
        .args(["-o", "tb"])
        .arg(format!("rtl/tb/tb_{m}.sv"))
        .arg(format!("rtl/{m}.v"))
        .args(["-y", "rtl", "-Irtl/tb"]));
    assert!(o.status.success(), "verilator --binary {m}: {}", text(&o));
    let o = run(&mut Command::new(d.join("tb")));
    let (p, f) = passed_failed(&text(&o))
        .unwrap_or_else(|| panic!("verilated tb {m}: no 'N passed, N failed' line:\n{}", text(&o)));
    (p, f, o.status.success())
}

fn cycles(u: &str) -> u64 {
    VectorSet::load(&repo().join("vectors").join(u)).unwrap().manifest.cycles
}

#[test]
fn icarus_passes_committed_vectors() {
    for u in UNITS {
        assert_eq!(icarus(u, None), (cycles(u), 0, true), "{u} under Icarus");
    }
}

#[test]
fn verilator_binary_passes_committed_vectors() {
    for u in UNITS {
        assert_eq!(verilator(u), (cycles(u), 0, true), "{u} under Verilator --binary");
    }
}

#[test]
fn testbench_fails_on_a_corrupted_expected_file() {
    for u in UNITS {
        let src = repo().join("vectors").join(u).join("expected.hex");
        let body = std::fs::read_to_string(&src).unwrap();
        // Flip the lowest bit (in_ready_o) of line 100.
        let mut lines: Vec<String> = body.lines().map(String::from).collect();
        let l = &mut lines[100];
        let last = l.pop().unwrap();
        let d = last.to_digit(16).unwrap() ^ 1;
        l.push(char::from_digit(d, 16).unwrap());
        let dir = scratch(&format!("corrupt_{u}"));
        let bad = dir.join("expected.hex");
        std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
        let (p, f, ok) = icarus(u, Some(&bad));
        assert_eq!((p, f, ok), (cycles(u) - 1, 1, false), "{u}: corrupted vectors must fail exactly one cycle");
    }
}
