//! Lint and synthesis of the RTL: `verilator --lint-only -Wall` clean, Yosys `synth`
//! succeeds for every unit (tex_cache and tex_pipe: elaboration, and tex_cache's full
//! synthesis, see tools/synth.sh), and the docs' synthesis figures are today's.

use std::process::Command;
use tex_tests::{run, text};

#[test]
fn verilator_lint_is_clean() {
    let o = run(Command::new("bash").arg("tools/lint.sh"));
    assert!(o.status.success(), "{}", text(&o));
}

/// Every unit synthesises, and docs/ARCHITECTURE.md's synthesis table (block `cells`,
/// section 9) is what `tools/synth.sh` and `tools/synth.sh --full tex_cache` print today,
/// cell for cell. The two runs go in parallel (about two minutes of one core each).
#[test]
fn yosys_synthesises_every_unit() {
    tex_tests::assert_yosys_version("cells");
    let version = tex_tests::YOSYS_VERSION;
    let (all, full) = std::thread::scope(|sc| {
        let full = sc.spawn(|| run(Command::new("bash").args(["tools/synth.sh", "--full", "tex_cache"])));
        let all = run(Command::new("bash").arg("tools/synth.sh"));
        (all, full.join().expect("synth --full thread"))
    });
    for o in [&all, &full] {
        assert!(o.status.success(), "{}", text(o));
    }
    let (all, full) = (text(&all), text(&full));
    // The line `<m> <what> N` of a synth.sh output.
    let get = |t: &str, m: &str, what: &str| -> Option<u64> {
        let key = format!("{m} {what} ");
        let line = t.lines().find(|l| l.starts_with(&key))?;
        Some(line[key.len()..].trim().parse().unwrap_or_else(|e| panic!("'{line}': {e}")))
    };
    let need = |t: &str, m: &str, what: &str| {
        get(t, m, what).unwrap_or_else(|| panic!("tools/synth.sh printed no '{m} {what} N' line:\n{t}"))
    };
    let mut doc = format!(
        "**Synthesis** (`bash tools/synth.sh`, and `bash tools/synth.sh --full tex_cache` for the\n\
         full cache; {version}, generic cells, default parameters; a unit's\n\
         submodules count in its total):\n\n\
         | unit | Yosys flow | cells | flip-flops | RAM macros |\n|---|---|---|---|---|\n"
    );
    let elab = "elaborated (`proc; memory -nomap`)";
    let units = [
        ("tex_trilinear", &all, "cells", "`synth`"),
        ("tex_contour", &all, "cells", "`synth`"),
        ("tex_classify", &all, "cells", "`synth` (the table's memory mapped to flip-flops)"),
        ("tex_mapping", &all, "cells", "`synth`"),
        ("tex_addr_gen", &all, "cells", "`synth`"),
        ("tex_fetch", &all, "cells", "`synth`"),
        ("tex_cache", &full, "cells", "`--full`: `synth`, memories kept as macros"),
        ("tex_cache", &all, "elaborated cells", elab),
        ("tex_pipe", &all, "elaborated cells", elab),
    ];
    for (m, t, label, flow) in units {
        let n = need(t, m, label);
        let ffs = if label == "cells" { need(t, m, "flip-flops").to_string() } else { "-".into() };
        let mems = get(t, m, "memories").unwrap_or(0);
        doc.push_str(&format!("| `{m}` | {flow} | {n} | {ffs} | {mems} |\n"));
    }
    doc.push_str(&format!(
        "\nInside `tex_addr_gen`, per instance: `tex_addr_gen_recip_rom` {} cells,\n`tex_addr_gen_log2_rom` {}.\n",
        need(&all, "tex_addr_gen module tex_addr_gen_recip_rom", "cells"),
        need(&all, "tex_addr_gen module tex_addr_gen_log2_rom", "cells")
    ));
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "cells", &doc);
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
