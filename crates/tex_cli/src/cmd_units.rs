//! Unit-level commands: vectors, co-simulation, traces, arithmetic error.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tex_cosim::{junit, lockstep, LockstepOptions, RtlModel, XMode};
use tex_vectors::{generate, make_unit_with, VectorSet, UNITS};

pub const DEFAULT_VECTOR_SEED: u64 = 2002;
pub const DEFAULT_VECTOR_CYCLES: u64 = 4096;
/// The session of the committed `vectors/pipe/`, relative to the repository root.
pub const PIPE_VECTOR_CONFIG: &str = "tools/vectors_pipe.json";

/// Largest cycle count of the commands that keep every cycle in memory (vectors, traces,
/// benchmarks): beyond it a typo would exhaust memory instead of failing clearly.
pub const MAX_STORED_CYCLES: u64 = 10_000_000;

/// Rejects a cycle count of zero or one too large to hold.
pub fn check_cycles(cycles: u64, stored: bool) -> Result<()> {
    if cycles == 0 {
        bail!("--cycles must be at least 1");
    }
    if stored && cycles > MAX_STORED_CYCLES {
        bail!("--cycles {cycles} is more than the {MAX_STORED_CYCLES} this command keeps in memory");
    }
    Ok(())
}

/// The `--config` JSON of a unit; it needs one unit, not "all".
fn load_config(path: Option<&Path>, units: &[&str]) -> Result<Option<serde_json::Value>> {
    let Some(p) = path else { return Ok(None) };
    if units.len() != 1 {
        bail!("--config applies to one unit; name it with --unit");
    }
    let text = std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
    let v = serde_json::from_str(&text).with_context(|| format!("{}: not valid JSON", p.display()))?;
    Ok(Some(v))
}

fn make(
    u: &str,
    seed: u64,
    config: Option<&serde_json::Value>,
    path: Option<&Path>,
) -> Result<Box<dyn tex_vectors::DynUnit>> {
    make_unit_with(u, seed, config).with_context(|| match path {
        Some(p) => format!("{}", p.display()),
        None => format!("unit {u}"),
    })
}

fn unit_list(unit: &str) -> Result<Vec<&'static str>> {
    if unit == "all" {
        return Ok(UNITS.to_vec());
    }
    match UNITS.iter().find(|u| **u == unit) {
        Some(u) => Ok(vec![*u]),
        None => bail!("unknown unit '{unit}' (known: {}, all)", UNITS.join(", ")),
    }
}

pub fn vectors(unit: &str, seed: u64, cycles: u64, out: &Path, check: bool, config: Option<&Path>) -> Result<()> {
    check_cycles(cycles, true)?;
    let list = unit_list(unit)?;
    let cfg = load_config(config, &list)?;
    for u in list {
        let dir = out.join(u);
        if check {
            let committed = VectorSet::load(&dir)?;
            let fresh = committed.regenerate()?;
            if fresh != committed {
                bail!("{}: regenerating from the manifest gives different bytes", dir.display());
            }
            println!("{}: {} cycles regenerate byte for byte", dir.display(), committed.manifest.cycles);
        } else {
            // The pipeline's vectors are a scene's (tools/vectors_pipe.json) unless a
            // config is given: its random traffic is for co-simulation.
            let pipe_default = tex_cosim::repo_root().join(PIPE_VECTOR_CONFIG);
            let (cfg_u, path_u) = match (&cfg, u) {
                (None, "pipe") => (load_config(Some(&pipe_default), &[u])?, Some(pipe_default.as_path())),
                _ => (cfg.clone(), config),
            };
            let mut m = make(u, seed, cfg_u.as_ref(), path_u)?;
            let set = generate(m.as_mut(), cycles);
            set.write(&dir)?;
            let mask = match set.masked_cycles() {
                Some(n) => format!(", a compare mask ({n} cycles with undefined bits)"),
                None => String::new(),
            };
            println!(
                "{}: {} cycles, stimulus {} bits, expected {} bits{mask}; .hex, .coe and .mif",
                dir.display(),
                cycles,
                set.manifest.stimulus.width,
                set.manifest.expected.width
            );
        }
    }
    Ok(())
}

/// Co-simulation of `unit` (or all) in X mode `x` ("zero" or "unique"); a unique run's X
/// seed is `x_seed`, else `TMU_X_SEED`, else derived from `seed` and the unit.
#[allow(clippy::too_many_arguments)]
pub fn cosim(
    unit: &str,
    cycles: u64,
    seed: u64,
    rtl_root: Option<PathBuf>,
    vcd: &Path,
    junit_path: Option<&Path>,
    config: Option<&Path>,
    x: &str,
    x_seed: Option<u32>,
) -> Result<()> {
    check_cycles(cycles, false)?;
    if x != "unique" && x_seed.is_some() {
        bail!("--x-seed applies to --x unique");
    }
    let list = unit_list(unit)?;
    let cfg = load_config(config, &list)?;
    let root = rtl_root.unwrap_or_else(tex_cosim::repo_root);
    let mut cases = Vec::new();
    let mut failed = None;
    for u in list {
        let t0 = Instant::now();
        let mut m = make(u, seed, cfg.as_ref(), config)?;
        let xm = match (x, x_seed) {
            ("unique", Some(s)) => XMode::unique(s)?,
            ("unique", None) => tex_cosim::x_unique(seed, u)?,
            _ => XMode::Zero,
        };
        let mut rtl = RtlModel::for_unit_x(m.as_ref(), &root, xm)?;
        let build_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let opts = LockstepOptions { cycles, window: 32, vcd_path: Some(vcd.to_path_buf()) };
        let r = lockstep(m.as_mut(), &mut rtl, &opts);
        let run_s = t1.elapsed().as_secs_f64();
        match r {
            Ok(rep) => {
                println!(
                    "{u}: PASS {} cycles, {} accepted, {} delivered, {} output bits compared [{xm}] (build {build_s:.1} s, run {run_s:.2} s)",
                    rep.cycles, rep.accepted, rep.delivered, rep.compared_bits
                );
                cases.push(junit::Case { name: u.into(), seconds: run_s, failure: None });
            }
            Err(e) => {
                println!("{u}: FAIL {e}");
                cases.push(junit::Case { name: u.into(), seconds: run_s, failure: Some(e.to_string()) });
                failed.get_or_insert(e);
            }
        }
    }
    if let Some(p) = junit_path {
        std::fs::write(p, junit::to_xml("cosim", &cases))
            .with_context(|| format!("{}: cannot write JUnit XML", p.display()))?;
    }
    if let Some(e) = failed {
        return Err(e.into());
    }
    Ok(())
}

pub fn trace(unit: &str, cycles: u64, from: u64, seed: u64, out: &Path, config: Option<&Path>) -> Result<()> {
    check_cycles(cycles, true)?;
    let list = unit_list(unit)?;
    if list.len() != 1 {
        bail!("trace takes one unit, not 'all'");
    }
    let cfg = load_config(config, &list)?;
    let m = make(list[0], seed, cfg.as_ref(), config)?;
    write_trace(m, cycles, from, out)
}

/// A VCD of `cycles` cycles of a unit's model from cycle `from` on (cycle 0 is the first
/// after reset; the cycles before the window run without recording, and the window keeps
/// its true times, `10 ns` per cycle): [`tex_vectors::trace::write_vcd_file`].
pub fn write_trace(mut m: Box<dyn tex_vectors::DynUnit>, cycles: u64, from: u64, out: &Path) -> Result<()> {
    if from > 1 << 40 {
        bail!("--from {from}: beyond 2^40 cycles");
    }
    tex_vectors::trace::write_vcd_file(m.as_mut(), from, cycles, out)?;
    println!("{}: {cycles} cycles of {} from cycle {from}", out.display(), m.module());
    Ok(())
}

pub fn error(samples: u64, seed: u64) -> Result<()> {
    if samples == 0 {
        bail!("--samples must be at least 1");
    }
    let base = tex_trilinear::AluConfig::default();
    println!(
        "trilinear ALU vs f64 on the same quantised weights, {samples} random inputs x 4 channels (seed {seed:#x})"
    );
    println!("{:>11} {:>12} {:>12} {:>16}", "guard_bits", "max_LSB", "mean_LSB", "bound_LSB");
    for r in tex_trilinear::guard_bit_sweep(&base, samples, seed) {
        let mark = if r.guard_bits == base.guard_bits { "  <- default" } else { "" };
        println!("{:>11} {:>12.4} {:>12.4} {:>16.4}{mark}", r.guard_bits, r.max_lsb, r.mean_lsb, r.bound_lsb);
    }
    Ok(())
}

/// The ROM files of the address generator and the mapping unit, generated from the
/// models' tables.
pub fn rtl_table_files() -> Vec<(&'static str, String)> {
    let cfg = tex_addr_gen::AddrConfig::default();
    vec![
        ("tex_addr_gen_recip_rom.v", tex_addr_gen::tables::recip_rom_verilog(&cfg)),
        ("tex_addr_gen_log2_rom.v", tex_addr_gen::tables::log2_rom_verilog(&cfg)),
        ("tex_mapping_rom.v", tex_mapping::rom_verilog(&tex_mapping::MapConfig::default())),
    ]
}

pub fn rtl_tables(out: &Path, check: bool) -> Result<()> {
    for (name, body) in rtl_table_files() {
        let p = out.join(name);
        if check {
            let have = std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
            if have != body {
                bail!("{}: differs from the generator: run tmu rtl-tables", p.display());
            }
            println!("{}: matches the model's table", p.display());
        } else {
            std::fs::write(&p, body).with_context(|| format!("{}: cannot write", p.display()))?;
            println!("{}: written", p.display());
        }
    }
    Ok(())
}
