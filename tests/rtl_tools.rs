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

/// Every tile (line) size the config allows is accepted by the three tools, without a
/// warning; one beyond the range is refused by each (the elaboration-time check).
#[test]
fn every_tile_size_is_accepted_by_verilator_icarus_and_yosys() {
    let dir = std::env::temp_dir().join(format!("tmu-tile-sizes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for t in [2, 3, 4, 5] {
        let ok = t <= 4;
        let lint = run(Command::new("verilator")
            .args(["--lint-only", "-Wall", "-y", "rtl", "--top-module", "tex_pipe"])
            .arg(format!("-GTILE_BITS={t}"))
            .arg("rtl/tex_pipe.v"));
        assert_eq!(
            lint.status.success() && text(&lint).trim().is_empty(),
            ok,
            "verilator, TILE_BITS {t}: {}",
            text(&lint)
        );
        let vvp = dir.join(format!("pipe{t}.vvp"));
        let icarus = run(Command::new("iverilog")
            .args(["-g2012", "-Wall", "-y", "rtl", "-o"])
            .arg(&vvp)
            .arg(format!("-Ptex_pipe.TILE_BITS={t}"))
            .arg("rtl/tex_pipe.v"));
        assert_eq!(
            icarus.status.success() && text(&icarus).trim().is_empty(),
            ok,
            "icarus, TILE_BITS {t}: {}",
            text(&icarus)
        );
        let script = format!(
            "read_verilog rtl/tex_pipe.v; hierarchy -libdir rtl -top tex_pipe -chparam TILE_BITS {t}; hierarchy -check; proc; memory -nomap; check -assert"
        );
        let yosys = run(Command::new("yosys").args(["-q", "-p", &script]));
        assert_eq!(yosys.status.success(), ok, "yosys, TILE_BITS {t}: {}", text(&yosys));
    }
    std::fs::remove_dir_all(&dir).ok();
}
