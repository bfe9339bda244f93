//! Lock-step co-simulation: the Rust model and the Verilated RTL are driven with the same
//! inputs every cycle and every output port is compared every cycle, data included
//! whether or not it is valid (docs/ARCHITECTURE.md section 3 defines all of it).
//!
//! The RTL runs in one of two X modes ([`XMode`]): zero (every variable starts at zero)
//! or unique (every variable reset does not set starts random, from a seed that
//! [`x_seed`] picks and every mismatch message names), so a register whose reset is
//! missing shows up as a mismatch instead of hiding behind Verilator's zeros.
//!
//! On the first mismatch the run stops with the cycle, the port, the expected and the
//! actual value in hex, and a VCD of the cycles around it holding both sides
//! (`TOP.model.<module>.*` with the model's registers, `TOP.rtl.<module>.*`).

pub mod build;
pub mod junit;
pub mod native;
pub mod rtl_vcd;

pub use build::{build, synth_cells, verilator_version, BuildSpec, XMode, X_SEED_MAX};

use std::ffi::c_void;
use std::fs;
use std::path::{Path, PathBuf};
use tex_sim::trace::{VcdRecorder, CYCLE_NS};
use tex_sim::{Bits, Dir, PortDef};
use tex_vectors::DynUnit;

#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    #[error("{0}")]
    MissingTool(String),
    #[error("{0}")]
    Tool(String),
    #[error("RTL build failed: {0}")]
    Build(String),
    #[error("{0}")]
    Mismatch(Box<Mismatch>),
}

/// The first difference between model and RTL.
#[derive(Debug, Clone)]
pub struct Mismatch {
    pub module: String,
    pub cycle: u64,
    pub port: String,
    pub expected: Bits,
    pub got: Bits,
    pub vcd: Option<PathBuf>,
    /// The RTL's X mode and seed: what a replay needs besides the stimulus seed.
    pub x: XMode,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: mismatch at cycle {} on {}: expected {} got {}",
            self.module,
            self.cycle,
            self.port,
            self.expected.to_hex(),
            self.got.to_hex()
        )?;
        write!(f, " [{}]", self.x)?;
        if let Some(v) = &self.vcd {
            write!(f, " (VCD window: {})", v.display())?;
        }
        Ok(())
    }
}

/// Repository root (for RTL sources), from this crate's location in the workspace.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap_or_else(|_| PathBuf::from("."))
}

/// Where built RTL libraries are cached: `$CARGO_TARGET_DIR/cosim` or `target/cosim`.
pub fn cache_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) => PathBuf::from(t).join("cosim"),
        None => repo_root().join("target/cosim"),
    }
}

/// The environment variable that sets the X seed of every unique-X run (decimal,
/// 1 ..= [`X_SEED_MAX`]).
pub const X_SEED_ENV: &str = "TMU_X_SEED";

/// The default X seed of a run: derived from its stimulus seed and a name (the unit, or
/// the test case), so every run has its own and the same run always has the same one.
/// SplitMix64 of `stimulus_seed ^ FNV-1a(name)`, reduced to 1 ..= [`X_SEED_MAX`].
pub fn derive_x_seed(stimulus_seed: u64, name: &str) -> u32 {
    let fnv = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
    let mut z = (stimulus_seed ^ fnv).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    1 + (z % X_SEED_MAX as u64) as u32
}

/// The X seed of a unique-X run: `TMU_X_SEED` when set (to replay a failure, whose
/// message names its seed), else [`derive_x_seed`]`(stimulus_seed, name)`.
pub fn x_seed(stimulus_seed: u64, name: &str) -> Result<u32, CosimError> {
    match std::env::var(X_SEED_ENV) {
        Ok(v) => {
            let seed = v
                .trim()
                .parse::<u32>()
                .map_err(|e| CosimError::Tool(format!("{X_SEED_ENV}={v}: not a seed 1..={X_SEED_MAX}: {e}")))?;
            XMode::unique(seed).map(|_| seed)
        }
        Err(_) => Ok(derive_x_seed(stimulus_seed, name)),
    }
}

/// Unique X with the seed [`x_seed`] gives.
pub fn x_unique(stimulus_seed: u64, name: &str) -> Result<XMode, CosimError> {
    XMode::unique(x_seed(stimulus_seed, name)?)
}

type NewFn = unsafe extern "C" fn(i32, i32) -> *mut c_void;
type FreeFn = unsafe extern "C" fn(*mut c_void);
type EvalFn = unsafe extern "C" fn(*mut c_void);
type BitFn = unsafe extern "C" fn(*mut c_void, u32);
type SetFn = unsafe extern "C" fn(*mut c_void, u32, *const u32) -> i32;
type GetFn = unsafe extern "C" fn(*mut c_void, u32, *mut u32) -> i32;

/// A Verilated RTL module loaded from its shared library.
pub struct RtlModel {
    handle: *mut c_void,
    free: FreeFn,
    eval: EvalFn,
    clk: BitFn,
    rst_n: BitFn,
    set: SetFn,
    get: GetFn,
    ports: Vec<PortDef>,
    lib_path: PathBuf,
    x: XMode,
    _lib: libloading::Library,
}

/// Serialises model construction in this process: Verilator's random state is per thread
/// but reseeded whenever any context of the same library sets a seed, so a construction
/// that overlapped another's would draw its initial values from a mixed sequence.
static CONSTRUCT: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl RtlModel {
    /// Builds (cached) and loads the RTL of `unit` from the sources under `rtl_root`, zero X.
    pub fn for_unit(unit: &dyn DynUnit, rtl_root: &Path) -> Result<RtlModel, CosimError> {
        Self::for_unit_x(unit, rtl_root, XMode::Zero)
    }

    /// The same in X mode `x`.
    pub fn for_unit_x(unit: &dyn DynUnit, rtl_root: &Path, x: XMode) -> Result<RtlModel, CosimError> {
        let spec = BuildSpec {
            module: unit.module().to_string(),
            files: unit
                .rtl_paths(rtl_root)
                .map_err(|e| CosimError::Tool(format!("{}: generated RTL: {e}", unit.name())))?,
            params: unit.rtl_params(),
            ports: unit.port_defs(),
            x,
        };
        let lib = build(&spec, &cache_dir())?;
        Self::load(&lib, spec.ports, x)
    }

    /// Loads a built library; `x` must be the mode it was built in (its seed is applied here).
    pub fn load(lib_path: &Path, ports: Vec<PortDef>, x: XMode) -> Result<RtlModel, CosimError> {
        let err = |e: libloading::Error| CosimError::Tool(format!("{}: {e}", lib_path.display()));
        // SAFETY: the library is one we built from a generated shim whose symbols have
        // exactly these signatures; the function pointers stay valid while `_lib` lives,
        // which is as long as the model.
        unsafe {
            let lib = libloading::Library::new(lib_path).map_err(err)?;
            let new: NewFn = *lib.get::<NewFn>(b"tmu_new").map_err(err)?;
            let free: FreeFn = *lib.get::<FreeFn>(b"tmu_free").map_err(err)?;
            let eval: EvalFn = *lib.get::<EvalFn>(b"tmu_eval").map_err(err)?;
            let clk: BitFn = *lib.get::<BitFn>(b"tmu_clk").map_err(err)?;
            let rst_n: BitFn = *lib.get::<BitFn>(b"tmu_rst_n").map_err(err)?;
            let set: SetFn = *lib.get::<SetFn>(b"tmu_set").map_err(err)?;
            let get: GetFn = *lib.get::<GetFn>(b"tmu_get").map_err(err)?;
            let (rand_reset, seed) = match x {
                XMode::Zero => (0, 0),
                XMode::Unique { seed } => (2, seed as i32),
            };
            let handle = {
                let _one = CONSTRUCT.lock().unwrap_or_else(|p| p.into_inner());
                new(rand_reset, seed)
            };
            Ok(RtlModel {
                handle,
                free,
                eval,
                clk,
                rst_n,
                set,
                get,
                ports,
                lib_path: lib_path.to_path_buf(),
                x,
                _lib: lib,
            })
        }
    }

    /// A new instance of the same model. Reset clears registers but not memories (a FIFO's
    /// or a bank's storage, as in hardware), so a replay that must reproduce a run starts
    /// from a fresh instance, whose memories hold what the first run's did at its start
    /// (the same X seed draws the same initial values).
    pub fn fresh(&self) -> Result<RtlModel, CosimError> {
        RtlModel::load(&self.lib_path, self.ports.clone(), self.x)
    }

    /// The X mode this instance runs in.
    pub fn x_mode(&self) -> XMode {
        self.x
    }

    pub fn set_port(&mut self, idx: usize, v: &Bits) {
        debug_assert_eq!(self.ports[idx].dir, Dir::In);
        // SAFETY: `idx` is an input of the shim's port table; `v` holds ceil(width/32) words.
        let rc = unsafe { (self.set)(self.handle, idx as u32, v.words().as_ptr()) };
        assert_eq!(rc, 0, "shim has no input port {idx}");
    }

    pub fn get_port(&self, idx: usize) -> Bits {
        let w = self.ports[idx].width;
        let mut words = vec![0u32; Bits::nwords(w)];
        // SAFETY: the shim writes at most ceil(width/32) words for this port.
        let rc = unsafe { (self.get)(self.handle, idx as u32, words.as_mut_ptr()) };
        assert_eq!(rc, 0, "shim has no output port {idx}");
        Bits::from_words(w, &words)
    }

    pub fn eval(&mut self) {
        // SAFETY: a live handle.
        unsafe { (self.eval)(self.handle) }
    }

    pub fn set_clk(&mut self, v: bool) {
        // SAFETY: a live handle.
        unsafe { (self.clk)(self.handle, v as u32) }
    }

    pub fn set_rst_n(&mut self, v: bool) {
        // SAFETY: a live handle.
        unsafe { (self.rst_n)(self.handle, v as u32) }
    }

    /// Asynchronous reset with all inputs zero, then `cycles` clocks, then release.
    pub fn reset(&mut self, cycles: u32) {
        for i in 0..self.ports.len() {
            if self.ports[i].dir == Dir::In {
                let z = Bits::zero(self.ports[i].width);
                self.set_port(i, &z);
            }
        }
        self.set_clk(false);
        self.set_rst_n(false);
        self.eval();
        for _ in 0..cycles {
            self.set_clk(true);
            self.eval();
            self.set_clk(false);
            self.eval();
        }
        self.set_rst_n(true);
        self.eval();
    }

    /// One rising and falling edge.
    pub fn clock(&mut self) {
        self.set_clk(true);
        self.eval();
        self.set_clk(false);
        self.eval();
    }
}

impl Drop for RtlModel {
    fn drop(&mut self) {
        // SAFETY: the handle came from tmu_new and is freed once.
        unsafe { (self.free)(self.handle) }
    }
}

/// What a passing run did.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LockstepReport {
    pub module: String,
    pub cycles: u64,
    pub accepted: u64,
    pub delivered: u64,
    pub compared_bits: u64,
}

/// Options of a lock-step run.
#[derive(Debug, Clone)]
pub struct LockstepOptions {
    pub cycles: u64,
    /// Cycles kept before a mismatch for the VCD window.
    pub window: usize,
    /// Where the VCD window is written on a mismatch (none: no VCD).
    pub vcd_path: Option<PathBuf>,
}

struct Row {
    inputs: Vec<Bits>,
    model_out: Vec<Bits>,
    model_regs: Vec<Bits>,
    /// Model outputs and registers just after the rising edge.
    model_after: (Vec<Bits>, Vec<Bits>),
    rtl_out: Vec<Bits>,
    rtl_after: Vec<Bits>,
}

/// Drives `unit` (model and its stimulus) and `rtl` in lock step from reset.
///
/// The fast path records nothing. On a mismatch at cycle `c` the run is repeated from
/// reset with a fresh copy of the model (same config and seed, so the same stimulus) and
/// the RTL, this time keeping ports and model registers of the cycles before `c` for the
/// VCD window: recording costs nothing until something fails.
pub fn lockstep(
    unit: &mut dyn DynUnit,
    rtl: &mut RtlModel,
    opts: &LockstepOptions,
) -> Result<LockstepReport, CosimError> {
    match run_core(unit, rtl, opts.cycles, None) {
        Ok((report, _)) => Ok(report),
        Err(failure) => {
            let mut mm = failure.mismatch;
            if let Some(p) = &opts.vcd_path {
                let mut fresh = tex_vectors::rebuild(unit).map_err(|e| CosimError::Tool(e.to_string()))?;
                let from = mm.cycle.saturating_sub(opts.window.max(1) as u64 - 1);
                let mut rtl2 = rtl.fresh()?;
                let rows = match run_core(fresh.as_mut(), &mut rtl2, mm.cycle + 1, Some(from)) {
                    Err(again) if again.mismatch.cycle == mm.cycle => again.rows,
                    _ => {
                        return Err(CosimError::Tool(format!(
                            "{}: the mismatch at cycle {} did not reproduce on replay [{}]",
                            mm.module, mm.cycle, mm.x
                        )))
                    }
                };
                mm.vcd = Some(write_window(unit, &unit.port_defs(), &rows, from, p)?);
            }
            Err(CosimError::Mismatch(Box::new(mm)))
        }
    }
}

struct Failure {
    mismatch: Mismatch,
    rows: Vec<Row>,
}

/// One lock-step run; from cycle `record_from` on it keeps every row.
fn run_core(
    unit: &mut dyn DynUnit,
    rtl: &mut RtlModel,
    cycles: u64,
    record_from: Option<u64>,
) -> Result<(LockstepReport, Vec<Row>), Box<Failure>> {
    let ports = unit.port_defs();
    let in_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::In).collect();
    let out_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::Out).collect();
    let pos = |name: &str, list: &[usize]| list.iter().position(|&i| ports[i].name == name);
    // A transfer is both signals of a pair high. Most units take input by in_valid_i /
    // in_ready_o and deliver by out_valid_o / out_ready_i; the cache delivers a FIFO head
    // when it pops (head_ready_o, pop_i) and the fetch takes one the same way
    // (head_ready_i, pop_o).
    let find = |name: &str| pos(name, &in_idx).map(|k| (true, k)).or_else(|| pos(name, &out_idx).map(|k| (false, k)));
    let pair = |a: &str, b: &str| find(a).zip(find(b));
    let took = pair("in_valid_i", "in_ready_o").or_else(|| pair("head_ready_i", "pop_o"));
    let gave = pair("out_valid_o", "out_ready_i").or_else(|| pair("head_ready_o", "pop_i"));
    unit.reset();
    rtl.reset(tex_vectors::RESET_CYCLES);
    let mut rows = Vec::new();
    let mut report =
        LockstepReport { module: unit.module().into(), cycles: 0, accepted: 0, delivered: 0, compared_bits: 0 };
    let mut rtl_out: Vec<Bits> = out_idx.iter().map(|&i| Bits::zero(ports[i].width)).collect();
    for cycle in 0..cycles {
        let record = record_from.is_some_and(|f| cycle >= f);
        let rec = unit.step(record);
        for (k, &i) in in_idx.iter().enumerate() {
            rtl.set_port(i, &rec.inputs[k]);
        }
        rtl.eval();
        for (k, &i) in out_idx.iter().enumerate() {
            rtl_out[k] = rtl.get_port(i);
        }
        // Bits the model marks undefined (X in the RTL: storage never written) are not
        // compared (tex_sim::Unit::output_care).
        let differs = |k: usize| match &rec.care {
            None => rtl_out[k] != rec.outputs[k],
            Some(care) => {
                let (a, b, m) = (rtl_out[k].words(), rec.outputs[k].words(), care[k].words());
                (0..a.len()).any(|w| (a[w] ^ b[w]) & m[w] != 0)
            }
        };
        let bad = (0..out_idx.len()).find(|&k| differs(k));
        let bit = |(input, k): (bool, usize)| if input { rec.inputs[k].bit(0) } else { rec.outputs[k].bit(0) };
        let hs = |p: Option<((bool, usize), (bool, usize))>| p.is_some_and(|(a, b)| bit(a) && bit(b));
        report.accepted += hs(took) as u64;
        report.delivered += hs(gave) as u64;
        report.compared_bits += match &rec.care {
            None => rtl_out.iter().map(|b| b.width() as u64).sum::<u64>(),
            Some(care) => care.iter().flat_map(|m| m.words()).map(|w| w.count_ones() as u64).sum::<u64>(),
        };
        rtl.clock();
        if record {
            let rtl_after = out_idx.iter().map(|&i| rtl.get_port(i)).collect();
            rows.push(Row {
                inputs: rec.inputs.clone(),
                model_out: rec.outputs.clone(),
                model_regs: rec.registers.into_iter().map(|(_, b)| b).collect(),
                model_after: rec.after_edge.clone().expect("registers requested"),
                rtl_out: rtl_out.clone(),
                rtl_after,
            });
        }
        if let Some(k) = bad {
            let mismatch = Mismatch {
                module: unit.module().to_string(),
                cycle,
                port: ports[out_idx[k]].name.clone(),
                expected: rec.outputs[k].clone(),
                got: rtl_out[k].clone(),
                vcd: None,
                x: rtl.x_mode(),
            };
            return Err(Box::new(Failure { mismatch, rows }));
        }
        report.cycles += 1;
    }
    Ok((report, rows))
}

fn write_window(
    unit: &dyn DynUnit,
    ports: &[PortDef],
    rows: &[Row],
    first: u64,
    path: &Path,
) -> Result<PathBuf, CosimError> {
    let io = |e: std::io::Error| CosimError::Tool(format!("{}: {e}", path.display()));
    if let Some(d) = path.parent() {
        fs::create_dir_all(d).map_err(io)?;
    }
    let module = unit.module();
    let mut model_sigs: Vec<(String, u32)> = ports.iter().map(|p| (p.name.clone(), p.width)).collect();
    model_sigs.extend(unit.register_defs());
    let rtl_sigs: Vec<(String, u32)> = ports.iter().map(|p| (p.name.clone(), p.width)).collect();
    let f = fs::File::create(path).map_err(io)?;
    let mut rec = VcdRecorder::new(
        std::io::BufWriter::new(f),
        &[(format!("TOP.model.{module}"), model_sigs), (format!("TOP.rtl.{module}"), rtl_sigs)],
    )
    .map_err(io)?;
    for (n, row) in rows.iter().enumerate() {
        let t = (first + n as u64) * CYCLE_NS;
        let assemble = |outs: &[Bits]| {
            let (mut i, mut o) = (row.inputs.iter(), outs.iter());
            ports
                .iter()
                .map(|p| match p.dir {
                    Dir::In => i.next().expect("input").clone(),
                    Dir::Out => o.next().expect("output").clone(),
                })
                .collect::<Vec<Bits>>()
        };
        let mut vals = assemble(&row.model_out);
        vals.extend(row.model_regs.iter().cloned());
        vals.extend(assemble(&row.rtl_out));
        rec.clock(t, false).map_err(io)?;
        rec.sample(t, &vals).map_err(io)?;
        let mut after = assemble(&row.model_after.0);
        after.extend(row.model_after.1.iter().cloned());
        after.extend(assemble(&row.rtl_after));
        rec.clock(t + CYCLE_NS / 2, true).map_err(io)?;
        rec.sample(t + CYCLE_NS / 2, &after).map_err(io)?;
    }
    rec.finish().map_err(io)?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn x_seeds_are_in_range_reproducible_and_differ_by_run() {
        let mut seen = std::collections::HashSet::new();
        for stim in 0..64u64 {
            for name in ["trilinear", "contour", "addr_gen", "pipe"] {
                let s = derive_x_seed(stim, name);
                assert!((1..=X_SEED_MAX).contains(&s), "{stim} {name}: {s}");
                assert_eq!(s, derive_x_seed(stim, name));
                seen.insert(s);
            }
        }
        assert_eq!(seen.len(), 256, "two runs share an X seed");
        assert!(XMode::unique(0).is_err() && XMode::unique(X_SEED_MAX + 1).is_err());
        assert_eq!(XMode::unique(X_SEED_MAX).unwrap(), XMode::Unique { seed: X_SEED_MAX });
        assert_eq!((XMode::Zero.flag(), XMode::Unique { seed: 5 }.flag()), ("0", "unique"));
    }

    #[test]
    fn a_mismatch_names_its_x_seed() {
        let mm = Mismatch {
            module: "m".into(),
            cycle: 3,
            port: "p".into(),
            expected: Bits::zero(1),
            got: Bits::zero(1),
            vcd: None,
            x: XMode::Unique { seed: 1234 },
        };
        assert!(mm.to_string().contains("seed 1234 (replay: TMU_X_SEED=1234)"), "{mm}");
    }
}
