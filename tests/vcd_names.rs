//! The model's VCD of a unit is the RTL's, signal for signal: for each unit of [`CASES`]
//! the model's VCD (`tex_vectors::trace`) and Verilator's `--trace` VCD of the RTL
//! (`tex_cosim::rtl_vcd`) are written for the same stimulus and parsed, and
//!
//! (a) every signal the model's VCD names (full dotted path, `TOP.<module>.<...>`) exists
//!     in the RTL's VCD with the same width;
//! (b) at every sample time of the run (both edges of every cycle) every such signal has
//!     the same value on both sides, registers as well as ports;
//! (c) every register of the RTL (by its naming convention a variable named `*_q` under
//!     `TOP.<module>` at any depth, or `q` directly in a generate block `g_*`) is in the
//!     model's VCD, except memories the case names.
//!
//! Adding a unit is one line in [`CASES`].

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tex_tests::{repo, scratch};

/// One unit under test.
struct Case {
    /// Short name of the unit (`tex_vectors::UNITS`).
    unit: &'static str,
    /// The unit's config: inline JSON (starting with `{`) or a JSON file relative to the
    /// repository root; `None`: the unit's default.
    config: Option<&'static str>,
    /// Cycles after reset, all of them compared.
    cycles: u64,
    /// RTL registers the model leaves out for (c): paths relative to the module, a
    /// variable is skipped when its path starts with one (a memory `mem_q` is traced as
    /// `mem_q[0]`, `mem_q[1]`, ...).
    memories: &'static [&'static str],
}

impl Case {
    const fn new(unit: &'static str) -> Case {
        Case { unit, config: None, cycles: 400, memories: &[] }
    }
    const fn config(self, config: &'static str) -> Case {
        Case { config: Some(config), ..self }
    }
    const fn cycles(self, cycles: u64) -> Case {
        Case { cycles, ..self }
    }
    #[allow(dead_code)]
    const fn memories(self, memories: &'static [&'static str]) -> Case {
        Case { memories, ..self }
    }
}

/// The units whose model VCD must be the RTL's. The address generator's default run is
/// longer: its first 264 cycles write the plane table. Its second case has accumulators
/// and the LOD sum within 32 bits (no `g_c[k].g_hi`, `g_f4_hi` registers), two planes and
/// no Newton step.
const CASES: &[Case] = &[
    Case::new("mapping").cycles(400),
    Case::new("addr_gen").cycles(1000),
    Case::new("addr_gen").config(ADDR_GEN_NARROW),
    Case::new("cache").cycles(3000),
    Case::new("cache").config(CACHE_PLRU_4X4),
    Case::new("cache").config(CACHE_FIFO_16X16),
    Case::new("fetch").cycles(1000),
    Case::new("trilinear"),
    Case::new("contour"),
    Case::new("pipe").cycles(2000),
    Case::new("pipe").config("tools/vectors_pipe.json").cycles(2000),
];

const CACHE_PLRU_4X4: &str =
    r#"{"cache": {"set_bits": 1, "ways": 8, "policy": "plru", "fifo_depth": 4, "tile_bits": 2}}"#;
const CACHE_FIFO_16X16: &str =
    r#"{"cache": {"set_bits": 2, "ways": 2, "policy": "fifo", "fifo_depth": 8, "tile_bits": 4}}"#;

const ADDR_GEN_NARROW: &str = r#"{"x_bits": 10, "coef_bits": 16, "acc_bits": 30, "mant_bits": 24,
    "recip_table_bits": 10, "nr_iters": 0, "log_table_bits": 10, "weight_bits": 8, "lod_int_bits": 5,
    "lod_frac_bits": 8, "plane_bits": 1, "addr_bits": 32, "tag_bits": 16, "tile_bits": 3, "coord_bits": 24,
    "coord_frac_bits": 12}"#;

/// Stimulus seed of every case.
const SEED: u64 = 11;

/// Values of every signal in a VCD.
struct Trace {
    /// Full dotted path -> (id code, width), and the paths in file order.
    vars: HashMap<String, (vcd::IdCode, u32)>,
    order: Vec<String>,
    /// Per id code, its changes in time order: (time, value MSB first as 0/1/x/z, padded
    /// to the width as VCD pads: with 0, or x / z when the leftmost digit is one).
    changes: HashMap<vcd::IdCode, Vec<(u64, String)>>,
    times: BTreeSet<u64>,
}

fn collect(items: &[vcd::ScopeItem], prefix: &str, out: &mut Vec<(String, vcd::IdCode, u32)>) {
    for it in items {
        match it {
            vcd::ScopeItem::Var(v) => out.push((format!("{prefix}{}", v.reference), v.code, v.size)),
            vcd::ScopeItem::Scope(s) => collect(&s.items, &format!("{prefix}{}.", s.identifier), out),
            _ => {}
        }
    }
}

fn pad(digits: String, width: u32) -> String {
    let w = width as usize;
    if digits.len() >= w {
        return digits[digits.len() - w..].to_string();
    }
    let fill = match digits.chars().next() {
        Some('x') => 'x',
        Some('z') => 'z',
        _ => '0',
    };
    fill.to_string().repeat(w - digits.len()) + &digits
}

fn parse(path: &Path) -> Result<Trace, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut p = vcd::Parser::new(std::io::BufReader::new(f));
    let h = p.parse_header().map_err(|e| format!("{}: {e}", path.display()))?;
    let mut list = Vec::new();
    collect(&h.items, "", &mut list);
    let widths: HashMap<vcd::IdCode, u32> = list.iter().map(|(_, c, w)| (*c, *w)).collect();
    let mut t = Trace { vars: HashMap::new(), order: Vec::new(), changes: HashMap::new(), times: BTreeSet::new() };
    for (name, code, width) in list {
        if t.vars.insert(name.clone(), (code, width)).is_some() {
            return Err(format!("{}: {name} is declared twice", path.display()));
        }
        t.order.push(name);
    }
    let mut now = 0u64;
    for cmd in p {
        let cmd = cmd.map_err(|e| format!("{}: {e}", path.display()))?;
        let (code, digits) = match cmd {
            vcd::Command::Timestamp(time) => {
                now = time;
                t.times.insert(time);
                continue;
            }
            vcd::Command::ChangeScalar(c, v) => (c, v.to_string()),
            vcd::Command::ChangeVector(c, v) => (c, v.to_string()),
            _ => continue,
        };
        let w = *widths.get(&code).ok_or_else(|| format!("{}: change of undeclared {code}", path.display()))?;
        let v = pad(digits, w);
        let list = t.changes.entry(code).or_default();
        match list.last_mut() {
            Some(last) if last.0 == now => last.1 = v,
            _ => list.push((now, v)),
        }
    }
    Ok(t)
}

/// A value for a message: hex when it has no x or z, else the binary digits.
fn show(v: Option<&str>) -> String {
    let Some(v) = v else { return "(no value yet)".into() };
    if v.chars().all(|c| c == '0' || c == '1') {
        let mut hex = String::new();
        let pad = (4 - v.len() % 4) % 4;
        let bits: String = "0".repeat(pad) + v;
        for nib in bits.as_bytes().chunks(4) {
            let n = nib.iter().fold(0u32, |a, &b| a * 2 + (b - b'0') as u32);
            hex.push(char::from_digit(n, 16).unwrap());
        }
        format!("0x{hex}")
    } else {
        format!("b{v}")
    }
}

fn load_config(c: &Case) -> Option<serde_json::Value> {
    let text = match c.config? {
        s if s.trim_start().starts_with('{') => s.to_string(),
        p => std::fs::read_to_string(repo().join(p)).unwrap_or_else(|e| panic!("{}: config {p}: {e}", c.unit)),
    };
    Some(serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: config is not JSON: {e}", c.unit)))
}

/// Writes both VCDs of case `k`; the module and the two paths.
fn write_both(k: usize, c: &Case) -> Result<(&'static str, PathBuf, PathBuf), String> {
    let cfg = load_config(c);
    let dir = scratch(&format!("vcd_names_{k}_{}", c.unit));
    let (model_vcd, rtl_vcd) = (dir.join("model.vcd"), dir.join("rtl.vcd"));
    let mut m = tex_vectors::make_unit_with(c.unit, SEED, cfg.as_ref()).map_err(|e| e.to_string())?;
    tex_vectors::trace::write_vcd_file(m.as_mut(), 0, c.cycles, &model_vcd).map_err(|e| e.to_string())?;
    let mut fresh = tex_vectors::rebuild(m.as_ref()).map_err(|e| e.to_string())?;
    tex_cosim::rtl_vcd::write_rtl_vcd(fresh.as_mut(), &repo(), 0, c.cycles, &rtl_vcd).map_err(|e| e.to_string())?;
    Ok((m.module(), model_vcd, rtl_vcd))
}

/// Checks (a), (b) and (c) of the module docs; every problem found, one per line (at most
/// one value mismatch per signal).
fn compare(c: &Case, module: &str, model: &Trace, rtl: &Trace) -> Vec<String> {
    let mut bad = Vec::new();
    let mut shared = Vec::new();
    for name in &model.order {
        let (mcode, mw) = model.vars[name];
        match rtl.vars.get(name) {
            None => bad.push(format!("{name} ({mw} bits) is not in the RTL's VCD")),
            Some(&(_, rw)) if rw != mw => bad.push(format!("{name} is {mw} bits in the model, {rw} in the RTL")),
            Some(&(rcode, _)) => shared.push((name, mcode, rcode)),
        }
    }
    let times: Vec<u64> = model.times.union(&rtl.times).copied().collect();
    let empty = Vec::new();
    for (name, mcode, rcode) in shared {
        let (mc, rc) = (model.changes.get(&mcode).unwrap_or(&empty), rtl.changes.get(&rcode).unwrap_or(&empty));
        let (mut i, mut j) = (0, 0);
        let (mut mv, mut rv): (Option<&str>, Option<&str>) = (None, None);
        for &t in &times {
            while i < mc.len() && mc[i].0 <= t {
                mv = Some(&mc[i].1);
                i += 1;
            }
            while j < rc.len() && rc[j].0 <= t {
                rv = Some(&rc[j].1);
                j += 1;
            }
            if mv != rv {
                let cycle = t / tex_sim::trace::CYCLE_NS;
                let when = if t % tex_sim::trace::CYCLE_NS == 0 { "inputs applied" } else { "after the rising edge" };
                bad.push(format!("{name} at {t} ns (cycle {cycle}, {when}): model {}, RTL {}", show(mv), show(rv)));
                break;
            }
        }
    }
    let scope = format!("TOP.{module}.");
    for name in &rtl.order {
        let Some(rel) = name.strip_prefix(&scope) else { continue };
        let leaf = rel.rsplit('.').next().unwrap_or(rel);
        let base = leaf.split('[').next().unwrap_or(leaf);
        // The RTL's naming convention: a flip-flop ends in `_q`, or is the `q` of a
        // generate block, whose label starts with `g_` (the module-level `q` of
        // tex_contour, also `u_contour.q` in the pipeline, is a wire).
        let parent = rel.rsplit('.').nth(1).unwrap_or("");
        let is_reg = base.ends_with("_q") || (base == "q" && parent.starts_with("g_"));
        if is_reg && !model.vars.contains_key(name) && !c.memories.iter().any(|m| rel.starts_with(m)) {
            bad.push(format!("RTL register {name} ({} bits) is not in the model's VCD", rtl.vars[name].1));
        }
    }
    bad
}

fn run_case(k: usize, c: &Case) -> Result<String, String> {
    let t0 = Instant::now();
    let name = format!("{} [case {k}]", c.unit);
    let (module, mp, rp) = write_both(k, c).map_err(|e| format!("{name}: {e}"))?;
    let written = t0.elapsed().as_secs_f64();
    let (model, rtl) =
        (parse(&mp).map_err(|e| format!("{name}: {e}"))?, parse(&rp).map_err(|e| format!("{name}: {e}"))?);
    if model.times.len() as u64 != 2 * c.cycles {
        return Err(format!("{name}: {}: {} sample times, expected {}", mp.display(), model.times.len(), 2 * c.cycles));
    }
    let bad = compare(c, module, &model, &rtl);
    if !bad.is_empty() {
        let n = bad.len();
        let list: Vec<String> = bad.into_iter().take(30).map(|b| format!("  {b}")).collect();
        return Err(format!(
            "{name}: {n} problem(s) (model {}, RTL {}):\n{}",
            mp.display(),
            rp.display(),
            list.join("\n")
        ));
    }
    Ok(format!(
        "{name}: {} model signals match the RTL over {} cycles ({written:.1} s to write, {:.1} s in all)",
        model.order.len(),
        c.cycles,
        t0.elapsed().as_secs_f64()
    ))
}

#[test]
fn model_vcds_have_the_rtl_names_widths_and_values() {
    // A missing Verilator fails here, once, with the install hint.
    tex_cosim::verilator_version().unwrap_or_else(|e| panic!("{e}"));
    let results: Vec<Result<String, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = CASES.iter().enumerate().map(|(k, c)| s.spawn(move || run_case(k, c))).collect();
        handles
            .into_iter()
            .zip(CASES.iter().enumerate())
            .map(|(h, (k, c))| h.join().unwrap_or_else(|_| Err(format!("{} [case {k}]: panicked", c.unit))))
            .collect()
    });
    let mut failed = Vec::new();
    for r in results {
        match r {
            Ok(msg) => println!("{msg}"),
            Err(e) => failed.push(e),
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn value_padding_and_display() {
    assert_eq!(pad("101".into(), 5), "00101");
    assert_eq!(pad("x1".into(), 4), "xxx1");
    assert_eq!(pad("0110".into(), 4), "0110");
    assert_eq!(show(Some("000101011")), "0x02b");
    assert_eq!(show(Some("1x")), "b1x");
}
