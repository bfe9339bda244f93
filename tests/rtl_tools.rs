//! Lint and synthesis of the RTL: `verilator --lint-only -Wall` clean, Yosys `synth`
//! succeeds and reports a cell count for every unit (tex_cache and tex_pipe: elaboration,
//! see tools/synth.sh).

use std::process::Command;
use tex_tests::{run, text};

#[test]
fn verilator_lint_is_clean() {
    let o = run(Command::new("bash").arg("tools/lint.sh"));
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn yosys_synthesises_every_unit() {
    let o = run(Command::new("bash").arg("tools/synth.sh"));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    let units = [
        ("tex_addr_gen", "cells"),
        ("tex_trilinear", "cells"),
        ("tex_contour", "cells"),
        ("tex_fetch", "cells"),
        ("tex_cache", "elaborated cells"),
        ("tex_pipe", "elaborated cells"),
    ];
    for (m, label) in units {
        let line = t
            .lines()
            .find(|l| l.starts_with(&format!("{m} {label} ")))
            .unwrap_or_else(|| panic!("no cell count for {m}: {t}"));
        let n: u64 = line.rsplit(' ').next().unwrap().parse().unwrap();
        assert!(n > 100, "{m}: implausible cell count {n}");
    }
}
