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

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex, OnceLock};
use tex_tests::{passed_failed, repo, run, scratch, text};
use tex_vectors::{Field, Manifest, VectorSet, UNITS};

fn module(u: &str) -> String {
    format!("tex_{u}")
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

/// Runs the testbench of `u` under `sim`: on the committed vectors through its default
/// paths (`vectors = None`, as the README runs it), or on the copy in `vectors`.
fn run_tb(sim: Sim, u: &str, vectors: Option<&Path>) -> Run {
    let exe = build(sim, u);
    let mut c = match sim {
        Sim::Icarus => {
            let mut c = Command::new("vvp");
            c.arg("-n").arg(&exe);
            c
        }
        Sim::Verilator => Command::new(&exe),
    };
    if let Some(d) = vectors {
        c.arg(format!("+stim={}", d.join("stimulus.hex").display()));
        c.arg(format!("+exp={}", d.join("expected.hex").display()));
    }
    let o = run(&mut c);
    let out = text(&o);
    let (passed, failed) = passed_failed(&out)
        .unwrap_or_else(|| panic!("{} tb_{}: no 'N passed, N failed' line:\n{out}", sim.name(), module(u)));
    Run { passed, failed, ok: o.status.success(), out }
}

fn vector_set(u: &str) -> VectorSet {
    VectorSet::load(&repo().join("vectors").join(u)).unwrap()
}

fn cycles(u: &str) -> u64 {
    vector_set(u).manifest.cycles
}

/// Copies the committed `stimulus.hex` and `expected.hex` of `u` to a fresh scratch
/// directory (absolute path, as the testbench runs from the repository root).
fn copy_vectors(u: &str, name: &str) -> PathBuf {
    let d = scratch(name).canonicalize().unwrap();
    for f in ["stimulus.hex", "expected.hex"] {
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
    /// "stimulus.hex" or "expected.hex".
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
    let r = run_tb(sim, u, Some(&d));
    let what = format!("{} tb_{}: {} bit {} of {} line {}", sim.name(), module(u), c.name, c.bit, c.file, c.line);
    assert!(r.failed > 0 && !r.ok, "{what}: the corrupted copy must fail:\n{}", r.out);
    assert_eq!(r.passed + r.failed, cycles(u), "{what}: every cycle is checked:\n{}", r.out);
    r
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

#[test]
fn icarus_passes_committed_vectors() {
    for u in UNITS {
        assert_eq!(run_tb(Sim::Icarus, u, None).summary(), (cycles(u), 0, true, None), "{u} under Icarus");
    }
}

#[test]
fn verilator_binary_passes_committed_vectors() {
    for u in UNITS {
        assert_eq!(
            run_tb(Sim::Verilator, u, None).summary(),
            (cycles(u), 0, true, None),
            "{u} under Verilator --binary"
        );
    }
}

/// Every unit: in_ready_o of expected line 100 flipped.
#[test]
fn meta_in_ready_flip_fails_under_both_simulators() {
    for u in UNITS {
        let set = vector_set(u);
        let f = field(&set.manifest.expected.fields, "in_ready_o");
        assert_eq!(f.width, 1);
        expected_bit_fails_exactly_there(u, "in_ready", 100, f.lsb, "in_ready_o");
    }
}

/// Every unit: out_valid_o flipped from 1 to 0 on the first cycle the unit offers a
/// result, so the DUT offers a result the vectors say is not there.
#[test]
fn meta_out_valid_flip_fails_under_both_simulators() {
    for u in UNITS {
        let set = vector_set(u);
        let f = field(&set.manifest.expected.fields, "out_valid_o");
        assert_eq!(f.width, 1);
        let line = first_cycle_with(&set, "out_valid_o");
        expected_bit_fails_exactly_there(u, "out_valid", line, f.lsb, "out_valid_o");
    }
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
