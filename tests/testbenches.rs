//! The self-checking Verilog testbenches pass the committed vectors under both Icarus
//! Verilog and Verilator, and fail on corrupted copies of them (so the pass means
//! something): the meta-tests copy a unit's vectors to a scratch directory, flip one bit
//! (an expected output's data or valid bit, or a memory response in the pipeline's
//! stimulus), run the unchanged testbench on the copy (`+stim=`, `+exp=`, see
//! `rtl/tb/tb_vectors.svh`) and require a failure that names the cycle and the port. Each
//! corruption runs under both simulators, and both must report the same result.
//!
//! Each testbench is built once per simulator for the whole test binary (the Verilator
//! builds are the slow part) and its executable is run on every copy: the testbenches read
//! the vector files at run time.
//!
//! A unit whose vectors have a compare mask (`mask.hex`, the cache's) runs with `+mask=`;
//! the mask machinery of `rtl/tb/tb_vectors.svh` has meta-tests of its own.
//!
//! The tests that run every unit check each one and then fail naming every unit that
//! failed, so a unit whose vectors are missing (`tmu vectors --unit <unit>` writes them)
//! does not hide the others' results.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex, OnceLock};
use tex_tests::{passed_failed, repo, run, scratch, text};
use tex_vectors::{Field, Manifest, VectorSet, UNITS};

fn module(u: &str) -> String {
    format!("tex_{u}")
}

/// Every unit with a testbench `rtl/tb/tb_tex_<unit>.sv`: the units of `tmu vectors`
/// and the cache's two halves, in pipeline order, each once.
fn testbench_units() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = vec!["addr_gen", "cache", "fetch"];
    v.extend(UNITS.iter().copied());
    let mut seen = std::collections::HashSet::new();
    v.retain(|u| seen.insert(*u));
    v
}

/// Runs `f` for every unit, each to its end (a panic is caught and recorded), then fails
/// naming every unit that failed.
fn for_each_unit(units: &[&str], what: &str, f: impl Fn(&str)) {
    let mut failed = Vec::new();
    for u in units {
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(u))).is_err() {
            failed.push(*u);
        }
    }
    assert!(failed.is_empty(), "{what}: failed for {} (each one's panic is printed above)", failed.join(", "));
}

/// The ready and valid outputs of a unit's handshakes that the flip meta-tests use: its
/// input side's ready (the fetch's is pop_o, its taking the FIFO head) and its output
/// side's valid (the cache's is head_valid_o, the FIFO head).
fn handshake(u: &str) -> (&'static str, &'static str) {
    match u {
        "cache" => ("in_ready_o", "head_valid_o"),
        "fetch" => ("pop_o", "out_valid_o"),
        _ => ("in_ready_o", "out_valid_o"),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Sim {
    Icarus,
    Verilator,
}

const SIMS: [Sim; 2] = [Sim::Icarus, Sim::Verilator];

impl Sim {
    fn name(self) -> &'static str {
        match self {
            Sim::Icarus => "icarus",
            Sim::Verilator => "verilator",
        }
    }
}

/// One result per (simulator, unit), computed once for the whole test binary by the
/// first test that asks; the others wait for it.
type Memo<T> = OnceLock<Mutex<HashMap<(Sim, String), Arc<OnceLock<T>>>>>;

fn memo<T: Clone>(cells: &'static Memo<T>, sim: Sim, u: &str, f: impl FnOnce() -> T) -> T {
    let cell = cells.get_or_init(Default::default).lock().unwrap().entry((sim, u.to_string())).or_default().clone();
    cell.get_or_init(f).clone()
}

fn build_icarus(u: &str) -> PathBuf {
    let d = scratch(&format!("icarus_tb_{u}"));
    let vvp = d.join("tb.vvp");
    let m = module(u);
    let o = run(Command::new("iverilog")
        .args(["-g2012", "-Wall", "-s", &format!("tb_{m}"), "-o"])
        .arg(&vvp)
        .arg(format!("rtl/tb/tb_{m}.sv"))
        .arg(format!("rtl/{m}.v"))
        .args(["-y", "rtl", "-Irtl/tb"]));
    assert!(o.status.success(), "iverilog {m}: {}", text(&o));
    vvp
}

fn build_verilator(u: &str) -> PathBuf {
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
    d.join("tb")
}

/// The testbench of unit `u` built by `sim` (a vvp file, or Verilator's binary).
fn build(sim: Sim, u: &str) -> PathBuf {
    static BUILDS: Memo<PathBuf> = OnceLock::new();
    memo(&BUILDS, sim, u, || match sim {
        Sim::Icarus => build_icarus(u),
        Sim::Verilator => build_verilator(u),
    })
}

/// What a testbench run printed and how it ended.
#[derive(Clone, Debug)]
struct Run {
    passed: u64,
    failed: u64,
    ok: bool,
    out: String,
}

impl Run {
    /// The first mismatch reported, `cycle <i>: <port> expected <hex> got <hex>`:
    /// (cycle, port).
    fn first_mismatch(&self) -> Option<(u64, String)> {
        self.out.lines().find_map(|l| {
            let rest = l.trim().strip_prefix("cycle ")?;
            let (c, rest) = rest.split_once(": ")?;
            let (port, _) = rest.split_once(" expected ")?;
            Some((c.parse().ok()?, port.to_string()))
        })
    }

    /// What both simulators must agree on.
    fn summary(&self) -> (u64, u64, bool, Option<(u64, String)>) {
        (self.passed, self.failed, self.ok, self.first_mismatch())
    }
}

/// Runs the testbench of `u` under `sim` with plusargs `args`; the run's output and exit.
fn run_tb_raw(sim: Sim, u: &str, args: &[String]) -> (bool, String) {
    let exe = build(sim, u);
    let mut c = match sim {
        Sim::Icarus => {
            let mut c = Command::new("vvp");
            c.arg("-n").arg(&exe);
            c
        }
        Sim::Verilator => Command::new(&exe),
    };
    c.args(args);
    let o = run(&mut c);
    (o.status.success(), text(&o))
}

/// As [`run_tb_raw`], requiring the `P passed, F failed` line.
fn run_tb_args(sim: Sim, u: &str, args: &[String]) -> Run {
    let (ok, out) = run_tb_raw(sim, u, args);
    let (passed, failed) = passed_failed(&out)
        .unwrap_or_else(|| panic!("{} tb_{}: no 'N passed, N failed' line:\n{out}", sim.name(), module(u)));
    Run { passed, failed, ok, out }
}

/// Runs the testbench of `u` under `sim`: on the committed vectors through its default
/// paths (`vectors = None`, as the README runs it; a unit with a mask is given the
/// committed `+mask=vectors/<unit>/mask.hex`), or on the copy in `vectors` (with its
/// `mask.hex` when the unit has one).
fn run_tb(sim: Sim, u: &str, vectors: Option<&Path>) -> Run {
    let has_mask = vector_set(u).mask.is_some();
    let mut args = Vec::new();
    match vectors {
        Some(d) => {
            args.push(format!("+stim={}", d.join("stimulus.hex").display()));
            args.push(format!("+exp={}", d.join("expected.hex").display()));
            if has_mask {
                args.push(format!("+mask={}", d.join("mask.hex").display()));
            }
        }
        None if has_mask => args.push(format!("+mask=vectors/{u}/mask.hex")),
        None => {}
    }
    run_tb_args(sim, u, &args)
}

/// The committed set of `u`, checked (`VectorSet::load`).
fn vector_set(u: &str) -> VectorSet {
    static SETS: OnceLock<Mutex<HashMap<String, Arc<VectorSet>>>> = OnceLock::new();
    let cached = SETS.get_or_init(Default::default).lock().unwrap().get(u).cloned();
    if let Some(s) = cached {
        return (*s).clone();
    }
    let set = VectorSet::load(&repo().join("vectors").join(u)).unwrap_or_else(|e| {
        panic!("tb_{}: no valid committed vectors: {e} (`tmu vectors --unit {u}` writes them)", module(u))
    });
    SETS.get_or_init(Default::default).lock().unwrap().insert(u.to_string(), Arc::new(set.clone()));
    set
}

fn cycles(u: &str) -> u64 {
    vector_set(u).manifest.cycles
}

/// Copies the committed `stimulus.hex` and `expected.hex` (and `mask.hex`, if any) of `u`
/// to a fresh scratch directory (absolute path, as the testbench runs from the
/// repository root).
fn copy_vectors(u: &str, name: &str) -> PathBuf {
    let d = scratch(name).canonicalize().unwrap();
    let mut files = vec!["stimulus.hex", "expected.hex"];
    if vector_set(u).mask.is_some() {
        files.push("mask.hex");
    }
    for f in files {
        std::fs::copy(repo().join("vectors").join(u).join(f), d.join(f)).unwrap();
    }
    d
}

/// The uncorrupted copy passes in the scratch setup of the meta-tests (copy plus
/// plusargs), so a failure on a corrupted copy is the corruption's doing. Run once per
/// (simulator, unit).
fn assert_clean_copy_passes(sim: Sim, u: &str) {
    static CLEAN: Memo<(u64, u64, bool)> = OnceLock::new();
    let r = memo(&CLEAN, sim, u, || {
        let d = copy_vectors(u, &format!("meta_{}_{u}_clean", sim.name()));
        let r = run_tb(sim, u, Some(&d));
        (r.passed, r.failed, r.ok)
    });
    assert_eq!(r, (cycles(u), 0, true), "{} tb_{}: the uncorrupted scratch copy must pass", sim.name(), module(u));
}

fn field<'a>(fields: &'a [Field], name: &str) -> &'a Field {
    fields.iter().find(|f| f.name == name).unwrap_or_else(|| panic!("manifest has no field {name}"))
}

/// Bit `b` (0 = LSB) of a fixed-width hex line (most significant digit first).
fn bit(line: &str, b: u32) -> bool {
    let k = line.len().checked_sub(1 + b as usize / 4).unwrap_or_else(|| panic!("bit {b} beyond line {line}"));
    let d = line[k..=k].chars().next().and_then(|c| c.to_digit(16)).expect("hex digit");
    (d >> (b % 4)) & 1 == 1
}

fn flip(line: &str, b: u32) -> String {
    let k = line.len().checked_sub(1 + b as usize / 4).unwrap_or_else(|| panic!("bit {b} beyond line {line}"));
    let d = line[k..=k].chars().next().and_then(|c| c.to_digit(16)).expect("hex digit") ^ (1 << (b % 4));
    let mut s = line.to_string();
    s.replace_range(k..=k, &char::from_digit(d, 16).unwrap().to_string());
    s
}

/// One flipped bit of a vector file.
struct Corruption {
    /// "stimulus.hex", "expected.hex" or "mask.hex".
    file: &'static str,
    /// Line (= cycle) and bit of that line's word.
    line: usize,
    bit: u32,
    /// Short name for the scratch directory.
    name: String,
}

/// Writes the corrupted copy for `c` and runs the testbench on it under `sim`. Checks
/// the corrupted word differs from the committed one in exactly that bit and that the
/// run fails with a non-zero failed count; returns the run for the caller's checks.
fn run_corrupted(sim: Sim, u: &str, c: &Corruption) -> Run {
    let r = run_flipped(sim, u, c);
    let what = format!("{} tb_{}: {} bit {} of {} line {}", sim.name(), module(u), c.name, c.bit, c.file, c.line);
    assert!(r.failed > 0 && !r.ok, "{what}: the corrupted copy must fail:\n{}", r.out);
    assert_eq!(r.passed + r.failed, cycles(u), "{what}: every cycle is checked:\n{}", r.out);
    r
}

/// Writes the copy with `c`'s bit flipped and runs the testbench on it under `sim` (the
/// uncorrupted copy is first seen to pass).
fn run_flipped(sim: Sim, u: &str, c: &Corruption) -> Run {
    assert_clean_copy_passes(sim, u);
    let d = copy_vectors(u, &format!("meta_{}_{u}_{}", sim.name(), c.name));
    let p = d.join(c.file);
    let body = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = body.lines().map(String::from).collect();
    let orig = lines[c.line].clone();
    let bad = flip(&orig, c.bit);
    assert_ne!(bad, orig, "{u}/{}: line {}: the corruption must change the word", c.file, c.line);
    assert_ne!(bit(&bad, c.bit), bit(&orig, c.bit));
    assert_eq!(bad.len(), orig.len(), "the corrupted line keeps the fixed width");
    lines[c.line] = bad;
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    run_tb(sim, u, Some(&d))
}

/// Flips bit `bit` of expected line `line` and requires, under both simulators, the
/// exact failure: that one cycle fails (the DUT is unchanged, so every other cycle still
/// matches) and the first mismatch reported is that cycle and `port`.
fn expected_bit_fails_exactly_there(u: &str, name: &str, line: usize, bit: u32, port: &str) {
    let c = Corruption { file: "expected.hex", line, bit, name: name.to_string() };
    let mut seen = Vec::new();
    for sim in SIMS {
        let r = run_corrupted(sim, u, &c);
        assert_eq!(
            r.summary(),
            (cycles(u) - 1, 1, false, Some((line as u64, port.to_string()))),
            "{} tb_{}: {name}: exactly cycle {line} must fail, on {port}:\n{}",
            sim.name(),
            module(u),
            r.out
        );
        seen.push(r.summary());
    }
    assert_eq!(seen[0], seen[1], "{u}: {name}: Icarus and Verilator disagree");
}

/// The first cycle whose expected `name` bit (a 1-bit field) is set.
fn first_cycle_with(set: &VectorSet, name: &str) -> usize {
    let f = field(&set.manifest.expected.fields, name);
    set.expected
        .lines()
        .position(|l| bit(l, f.lsb))
        .unwrap_or_else(|| panic!("{}: {name} is never high", set.manifest.unit))
}

/// The mask bit `b` of line `line` of a unit's set: 1 (compared) without a mask.
fn compared(set: &VectorSet, line: usize, b: u32) -> bool {
    set.mask.as_deref().is_none_or(|m| bit(m.lines().nth(line).expect("mask line"), b))
}

#[test]
fn icarus_passes_committed_vectors() {
    for_each_unit(&testbench_units(), "Icarus on the committed vectors", |u| {
        assert_eq!(run_tb(Sim::Icarus, u, None).summary(), (cycles(u), 0, true, None), "{u} under Icarus");
    });
}

#[test]
fn verilator_binary_passes_committed_vectors() {
    for_each_unit(&testbench_units(), "Verilator on the committed vectors", |u| {
        assert_eq!(
            run_tb(Sim::Verilator, u, None).summary(),
            (cycles(u), 0, true, None),
            "{u} under Verilator --binary"
        );
    });
}

/// `parameter NAME = <integer>;` lines of a testbench: (NAME, value).
fn tb_parameters(u: &str) -> HashMap<String, u64> {
    let p = repo().join(format!("rtl/tb/tb_{}.sv", module(u)));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    text.lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("parameter ")?;
            let (name, v) = rest.split_once('=')?;
            let v = v.trim().strip_suffix(';')?.trim();
            Some((name.trim().to_string(), v.parse().ok()?))
        })
        .collect()
}

/// Each testbench's parameter defaults are the RTL parameters of its committed vectors'
/// config (the unit rebuilt from the manifest): a testbench at other parameters would
/// replay the vectors against a different circuit.
#[test]
fn testbench_parameters_are_the_vectors_config() {
    for_each_unit(&testbench_units(), "testbench parameters", |u| {
        let m = vector_set(u).manifest;
        let unit = tex_vectors::make_unit_with(&m.unit, m.seed, Some(&m.config)).unwrap();
        let tb = tb_parameters(u);
        for (name, v) in unit.rtl_params() {
            assert_eq!(
                tb.get(&name),
                Some(&v),
                "rtl/tb/tb_{}.sv: parameter {name} must be {v}, the value of vectors/{u}/manifest.json's config",
                module(u)
            );
        }
    });
}

/// Every unit: its input side's ready (in_ready_o; the fetch's pop_o) of expected line
/// 100 flipped.
#[test]
fn meta_in_ready_flip_fails_under_both_simulators() {
    for_each_unit(&testbench_units(), "in_ready flip", |u| {
        let set = vector_set(u);
        let (ready, _) = handshake(u);
        let f = field(&set.manifest.expected.fields, ready);
        assert_eq!(f.width, 1);
        assert!(compared(&set, 100, f.lsb), "{u}: {ready} of cycle 100 is masked off");
        expected_bit_fails_exactly_there(u, "in_ready", 100, f.lsb, ready);
    });
}

/// Every unit: its output side's valid (out_valid_o; the cache's head_valid_o) flipped
/// from 1 to 0 on the first cycle the unit offers a result, so the DUT offers a result
/// the vectors say is not there.
#[test]
fn meta_out_valid_flip_fails_under_both_simulators() {
    for_each_unit(&testbench_units(), "out_valid flip", |u| {
        let set = vector_set(u);
        let (_, valid) = handshake(u);
        let f = field(&set.manifest.expected.fields, valid);
        assert_eq!(f.width, 1);
        let line = first_cycle_with(&set, valid);
        assert!(compared(&set, line, f.lsb), "{u}: {valid} of cycle {line} is masked off");
        expected_bit_fails_exactly_there(u, "out_valid", line, f.lsb, valid);
    });
}

/// The mask machinery of tb_vectors.svh, on tex_trilinear's vectors (which need no mask)
/// with a mask written for the test: all ones but the top bit of rgbt_o on the first
/// cycle with out_valid_o high. With that mask, under both simulators:
/// - expected flipped under the 0 bit: every cycle passes (the bit is not compared);
/// - expected flipped in the bit below it, same cycle and port: exactly that cycle fails,
///   on rgbt_o (the mask is per bit, not per port);
/// - without +mask= the first flip fails exactly there (the tb has no mask by default);
/// - a mask file one line short is a file error; a missing one is fatal and named.
#[test]
fn meta_mask_ignores_exactly_its_zero_bits_under_both_simulators() {
    let u = "trilinear";
    let set = vector_set(u);
    let rgbt = field(&set.manifest.expected.fields, "rgbt_o");
    let line = first_cycle_with(&set, "out_valid_o");
    let top = rgbt.lsb + rgbt.width - 1;
    let mut mask: Vec<String> = set.expected.lines().map(|_| all_ones(set.manifest.expected.width)).collect();
    mask[line] = flip(&mask[line], top);
    let mut seen = Vec::new();
    for sim in SIMS {
        let d = copy_vectors(u, &format!("mask_{}_{u}", sim.name()));
        std::fs::write(d.join("mask.hex"), mask.join("\n") + "\n").unwrap();
        let exp = std::fs::read_to_string(d.join("expected.hex")).unwrap();
        let write_flipped = |b: u32| {
            let lines: Vec<String> =
                exp.lines().enumerate().map(|(i, l)| if i == line { flip(l, b) } else { l.to_string() }).collect();
            std::fs::write(d.join("expected.hex"), lines.join("\n") + "\n").unwrap();
        };
        let stim = format!("+stim={}", d.join("stimulus.hex").display());
        let expa = format!("+exp={}", d.join("expected.hex").display());
        let maska = format!("+mask={}", d.join("mask.hex").display());
        let n = cycles(u);
        write_flipped(top);
        let masked = run_tb_args(sim, u, &[stim.clone(), expa.clone(), maska.clone()]);
        assert_eq!(masked.summary(), (n, 0, true, None), "{}: a flip under a 0 mask bit:\n{}", sim.name(), masked.out);
        let unmasked = run_tb_args(sim, u, &[stim.clone(), expa.clone()]);
        assert_eq!(
            unmasked.summary(),
            (n - 1, 1, false, Some((line as u64, "rgbt_o".into()))),
            "{}: the same flip without +mask=:\n{}",
            sim.name(),
            unmasked.out
        );
        write_flipped(top - 1);
        let below = run_tb_args(sim, u, &[stim.clone(), expa.clone(), maska.clone()]);
        assert_eq!(
            below.summary(),
            (n - 1, 1, false, Some((line as u64, "rgbt_o".into()))),
            "{}: a flip under a 1 mask bit of the same port:\n{}",
            sim.name(),
            below.out
        );
        assert!(below.out.contains(" mask "), "{}: a masked mismatch shows the mask:\n{}", sim.name(), below.out);
        // Short mask file.
        let short = d.join("short_mask.hex");
        std::fs::write(&short, mask[..line].join("\n") + "\n").unwrap();
        let r = run_tb_args(sim, u, &[stim.clone(), expa.clone(), format!("+mask={}", short.display())]);
        assert!(!r.ok && r.out.contains("mask file") && r.out.contains("ends after"), "{}:\n{}", sim.name(), r.out);
        // Missing mask file.
        let missing = d.join("no_such_mask.hex");
        let (ok, out) = run_tb_raw(sim, u, &[stim, expa, format!("+mask={}", missing.display())]);
        assert!(
            !ok && out.contains("cannot open mask file") && out.contains("no_such_mask.hex"),
            "{}: a missing mask file must be fatal:\n{out}",
            sim.name()
        );
        seen.push((masked.summary(), unmasked.summary(), below.summary()));
    }
    assert_eq!(seen[0], seen[1], "mask: Icarus and Verilator disagree");
}

/// The first (line, bit) where the committed mask of `u` is 0, in a port of the
/// expected fields: (line, bit, port).
fn first_masked_bit(set: &VectorSet) -> Option<(usize, u32, String)> {
    let mask = set.mask.as_deref()?;
    for (i, l) in mask.lines().enumerate() {
        for f in &set.manifest.expected.fields {
            if let Some(b) = (f.lsb..f.lsb + f.width).find(|b| !bit(l, *b)) {
                return Some((i, b, f.name.clone()));
            }
        }
    }
    None
}

/// tex_cache's committed mask: the expected bit under its first 0 flipped passes under
/// both simulators (the testbench really ignores it), and under Icarus (4-state) the
/// committed vectors with an all-ones mask fail, the first mismatch on a cycle and port
/// where the committed mask has a 0 bit: the RTL is X there, which is why the mask exists.
#[test]
fn meta_cache_mask_is_needed_and_honoured() {
    let u = "cache";
    let set = vector_set(u);
    assert!(set.mask.is_some(), "vectors/cache has no mask.hex: its X outputs would fail under Icarus");
    let (line, b, port) = first_masked_bit(&set).expect("the cache's mask has a 0 bit");
    let c = Corruption { file: "expected.hex", line, bit: b, name: "masked".into() };
    for sim in SIMS {
        let r = run_flipped(sim, u, &c);
        assert_eq!(
            r.summary(),
            (cycles(u), 0, true, None),
            "{}: tb_tex_cache: expected {port} bit {b} of cycle {line} is masked off, so flipping it must pass:\n{}",
            sim.name(),
            r.out
        );
    }
    let d = copy_vectors(u, "cache_all_ones_mask");
    let ones: String = set.expected.lines().map(|_| all_ones(set.manifest.expected.width) + "\n").collect();
    std::fs::write(d.join("mask.hex"), ones).unwrap();
    let r = run_tb(Sim::Icarus, u, Some(&d));
    let (cyc, port) = r
        .first_mismatch()
        .unwrap_or_else(|| panic!("Icarus tb_tex_cache with an all-ones mask must see an X:\n{}", r.out));
    let f = field(&set.manifest.expected.fields, &port);
    let mask_line = set.mask.as_deref().unwrap().lines().nth(cyc as usize).unwrap().to_string();
    assert!(
        !r.ok && (f.lsb..f.lsb + f.width).any(|b| !bit(&mask_line, b)),
        "Icarus tb_tex_cache, all-ones mask: the first mismatch (cycle {cyc}, {port}) must be where the committed mask has a 0:\n{}",
        r.out
    );
}

/// The all-ones mask line of `width` bits (`ceil(width / 4)` digits, the bits above
/// `width` zero).
fn all_ones(width: u32) -> String {
    let digits = (width.max(1) as usize).div_ceil(4);
    let top_bits = width as usize - 4 * (digits - 1);
    format!("{:x}{}", (1u32 << top_bits) - 1, "f".repeat(digits - 1))
}

/// tex_trilinear and tex_contour: the top bit of rgbt_o (T's MSB; bit from the
/// manifest's lsb and width, so a layout change moves it along) on the first cycle with
/// out_valid_o high. The testbenches compare every port on every cycle today; a cycle
/// with valid high keeps this corruption one that a testbench masking the data with
/// out_valid must still catch.
#[test]
fn meta_rgbt_data_bit_fails_under_both_simulators() {
    for u in ["trilinear", "contour"] {
        let set = vector_set(u);
        let f = field(&set.manifest.expected.fields, "rgbt_o");
        assert_eq!(f.width, 32, "{u}: rgbt_o is four 8-bit channels");
        let line = first_cycle_with(&set, "out_valid_o");
        expected_bit_fails_exactly_there(u, "rgbt", line, f.lsb + f.width - 1, "rgbt_o");
    }
}

/// tex_pipe: one data bit of a memory response in the stimulus. The beat is the first
/// one the pipeline takes (mem_rsp_valid_i in the stimulus and mem_rsp_ready_o in the
/// expected outputs on the same cycle), the line its first fragments missed on; the bit
/// is bit 15 of mem_rsp_data_i, the top bit of the beat's first 16-bit word (in a TC1
/// beat, red's MSB of block 0's colour c0; in a plain beat, green's MSB of texel 0). The
/// pipeline then filters a different texel, and the testbench must see it on
/// out_rgbt_o after the beat, under both simulators alike.
#[test]
fn meta_pipe_mem_rsp_data_bit_fails_under_both_simulators() {
    let u = "pipe";
    let set = vector_set(u);
    let m: &Manifest = &set.manifest;
    let valid = field(&m.stimulus.fields, "mem_rsp_valid_i");
    let data = field(&m.stimulus.fields, "mem_rsp_data_i");
    let ready = field(&m.expected.fields, "mem_rsp_ready_o");
    let rgbt = field(&m.expected.fields, "out_rgbt_o");
    assert!(valid.width == 1 && ready.width == 1 && data.width >= 16);
    let line = set
        .stimulus
        .lines()
        .zip(set.expected.lines())
        .position(|(s, e)| bit(s, valid.lsb) && bit(e, ready.lsb))
        .expect("the pipe's vectors take at least one memory beat");
    let c = Corruption { file: "stimulus.hex", line, bit: data.lsb + 15, name: "mem_rsp_data".into() };
    let mut seen = Vec::new();
    for sim in SIMS {
        let r = run_corrupted(sim, u, &c);
        let (cyc, port) = r
            .first_mismatch()
            .unwrap_or_else(|| panic!("{}: tb_tex_pipe failed without naming a cycle:\n{}", sim.name(), r.out));
        assert!(
            cyc > line as u64 && port == rgbt.name,
            "{}: corrupted beat at cycle {line}: the first mismatch must be a texel after it, on {}; got cycle {cyc} {port}:\n{}",
            sim.name(),
            rgbt.name,
            r.out
        );
        seen.push(r.summary());
    }
    assert_eq!(seen[0], seen[1], "pipe: mem_rsp_data: Icarus and Verilator disagree");
}

/// The pipeline's testbench on the volume scene's vectors (`vectors/volume/pipe/`, docs
/// 15.8) under both simulators, and a copy with one expected bit of an output flipped on
/// a delivery cycle failing there.
#[test]
fn pipe_testbench_passes_the_volume_vectors() {
    let dir = repo().join("vectors/volume/pipe");
    let set = VectorSet::load(&dir).unwrap_or_else(|e| panic!("{e} (tools/vectors_pipe_volume.json writes them)"));
    let args = vec![
        format!("+stim={}", dir.join("stimulus.hex").display()),
        format!("+exp={}", dir.join("expected.hex").display()),
    ];
    for sim in SIMS {
        let r = run_tb_args(sim, "pipe", &args);
        assert_eq!(r.summary(), (set.manifest.cycles, 0, true, None), "{} on vectors/volume/pipe", sim.name());
    }
    // One bit of out_rgbt_o flipped on the first cycle that delivers.
    let d = scratch("volume_vectors_flip").canonicalize().unwrap();
    std::fs::copy(dir.join("stimulus.hex"), d.join("stimulus.hex")).unwrap();
    let exp = std::fs::read_to_string(dir.join("expected.hex")).unwrap();
    let valid = field(&set.manifest.expected.fields, "out_valid_o").lsb;
    let rgbt = field(&set.manifest.expected.fields, "out_rgbt_o").lsb;
    let lines: Vec<&str> = exp.lines().collect();
    let c = lines.iter().position(|l| bit(l, valid)).expect("a delivery");
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    out[c] = flip(lines[c], rgbt + 3);
    std::fs::write(d.join("expected.hex"), out.join("\n") + "\n").unwrap();
    let bad = vec![
        format!("+stim={}", d.join("stimulus.hex").display()),
        format!("+exp={}", d.join("expected.hex").display()),
    ];
    let r = run_tb_args(Sim::Icarus, "pipe", &bad);
    assert!(!r.ok && r.failed >= 1, "a flipped expected bit must fail:\n{}", r.out);
    assert_eq!(r.first_mismatch().map(|m| m.0), Some(c as u64), "{}", r.out);
}
