//! Building a unit's RTL into a shared library with Verilator, cached by content.
//!
//! Verilator turns the RTL into C++; a generated C ABI shim exposes one setter and one
//! getter per port (32-bit words, LSB first: the `Bits` layout), and g++ links it all
//! into `libmodel.so`, which [`crate::RtlModel`] loads with `dlopen`. The cache key
//! hashes the Verilator version, the RTL sources, the parameters, the X mode and the shim,
//! so an edit to any RTL file rebuilds and a mutant never reuses the original's library.
//!
//! A second variant, [`build_traced`], adds Verilator's `--trace` and a shim that can
//! write a VCD of every signal of the design ([`crate::rtl_vcd`]); it has its own cache
//! key and directory and links Verilator's VCD writer too.
//!
//! Two X modes ([`XMode`]): `--x-assign 0 --x-initial 0` (every variable starts at zero,
//! as the model's registers do out of reset) and `--x-assign unique --x-initial unique`
//! (every variable the RTL does not set, a register whose reset is missing or a memory,
//! starts random; the shim sets random reset 2 and the seed on the context before it
//! constructs the model, whose constructor draws the values).

use crate::CosimError;
use sha2::{Digest, Sha256};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use tex_sim::PortDef;

/// How the Verilated model treats X: the initial value of every variable (registers before
/// their reset, memories that reset never clears) and explicit X assignments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum XMode {
    /// `--x-assign 0 --x-initial 0`: everything starts at zero.
    #[default]
    Zero,
    /// `--x-assign unique --x-initial unique`, at run time random reset 2 and this seed
    /// (1 ..= 2^31 - 1) on the context before the model is constructed: everything reset
    /// does not set starts random, reproducibly for one seed.
    Unique { seed: u32 },
}

/// The largest X seed: Verilator takes an `int`, and 0 would mean "seed from the clock".
pub const X_SEED_MAX: u32 = 0x7fff_ffff;

impl XMode {
    /// Unique X with `seed`, which must be in 1 ..= [`X_SEED_MAX`].
    pub fn unique(seed: u32) -> Result<XMode, CosimError> {
        if seed == 0 || seed > X_SEED_MAX {
            return Err(CosimError::Tool(format!("X seed {seed} out of range 1..={X_SEED_MAX}")));
        }
        Ok(XMode::Unique { seed })
    }

    /// The Verilator value of `--x-assign` and `--x-initial`.
    pub fn flag(&self) -> &'static str {
        match self {
            XMode::Zero => "0",
            XMode::Unique { .. } => "unique",
        }
    }
}

impl std::fmt::Display for XMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            XMode::Zero => write!(f, "X zero"),
            XMode::Unique { seed } => write!(f, "X unique, seed {seed} (replay: TMU_X_SEED={seed})"),
        }
    }
}

/// What to build: a top module, its sources and parameters, its port table and X mode
/// (only [`XMode::flag`] enters the build; the seed is a run-time setting).
#[derive(Clone, Debug)]
pub struct BuildSpec {
    pub module: String,
    pub files: Vec<PathBuf>,
    pub params: Vec<(String, u64)>,
    pub ports: Vec<PortDef>,
    pub x: XMode,
}

fn run(cmd: &mut Command, what: &str) -> Result<String, CosimError> {
    let out = cmd.output().map_err(|e| CosimError::Tool(format!("{what}: cannot run {:?}: {e}", cmd.get_program())))?;
    if !out.status.success() {
        let mut log = String::from_utf8_lossy(&out.stdout).into_owned();
        log.push_str(&String::from_utf8_lossy(&out.stderr));
        let first: Vec<&str> = log.lines().filter(|l| !l.trim().is_empty()).take(12).collect();
        return Err(CosimError::Build(format!("{what} failed ({}):\n{}", out.status, first.join("\n"))));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The installed Verilator's version line, or a clear error naming what to install.
pub fn verilator_version() -> Result<String, CosimError> {
    match Command::new("verilator").arg("--version").output() {
        Ok(o) if o.status.success() => Ok(String::from_utf8_lossy(&o.stdout).trim().to_string()),
        Ok(o) => Err(CosimError::MissingTool(format!("verilator --version exited with {}", o.status))),
        Err(_) => Err(CosimError::MissingTool(
            "verilator not found on PATH: install it (Debian: apt-get install -y verilator, version 5.006)".into(),
        )),
    }
}

fn verilator_root() -> Result<PathBuf, CosimError> {
    let out = run(Command::new("verilator").arg("--getenv").arg("VERILATOR_ROOT"), "verilator --getenv")?;
    Ok(PathBuf::from(out.trim()))
}

fn c_type(width: u32) -> &'static str {
    match width {
        0..=8 => "CData",
        9..=16 => "SData",
        17..=32 => "IData",
        33..=64 => "QData",
        _ => "wide",
    }
}

/// The C ABI shim for one module: port `i` of `ports` is set or read through `tmu_set(h,
/// i, words)` / `tmu_get(h, i, words)`; `tmu_new(rand_reset, seed)` sets Verilator's random
/// reset (0 zeros, 2 random) and, unless 0, its seed on a new context, then constructs
/// the model (whose constructor draws the initial values under `--x-initial unique`).
pub fn shim_source(module: &str, ports: &[PortDef]) -> String {
    shim(module, ports, false)
}

/// The shim of a `--trace` build: [`shim_source`]'s functions, `tmu_new` also turning
/// tracing on (`traceEverOn`) before the model is constructed, and
/// `tmu_trace_open(h, path)` (attach a `VerilatedVcdC` to the model, timescale 1 ns, and
/// open `path`; 0 on success), `tmu_trace_dump(h, time)` (dump at `time` ns) and
/// `tmu_trace_close(h)`. `tmu_free` closes an open trace before it frees the model.
pub fn shim_source_traced(module: &str, ports: &[PortDef]) -> String {
    shim(module, ports, true)
}

fn shim(module: &str, ports: &[PortDef], trace: bool) -> String {
    let mut set = String::new();
    let mut get = String::new();
    for (i, p) in ports.iter().enumerate() {
        let n = &p.name;
        let code_set = match c_type(p.width) {
            "QData" => format!("m->{n} = ((QData)w[1] << 32) | (QData)w[0];"),
            "wide" => format!("for (int k = 0; k < {}; ++k) m->{n}[k] = w[k];", p.width.div_ceil(32)),
            t => format!("m->{n} = ({t})w[0];"),
        };
        let code_get = match c_type(p.width) {
            "QData" => format!("w[0] = (uint32_t)m->{n}; w[1] = (uint32_t)(m->{n} >> 32);"),
            "wide" => format!("for (int k = 0; k < {}; ++k) w[k] = m->{n}[k];", p.width.div_ceil(32)),
            _ => format!("w[0] = (uint32_t)m->{n};"),
        };
        match p.dir {
            tex_sim::Dir::In => set.push_str(&format!("    case {i}: {code_set} break;\n")),
            tex_sim::Dir::Out => get.push_str(&format!("    case {i}: {code_get} break;\n")),
        }
    }
    // The trace variant: a VerilatedVcdC per handle, opened on request.
    let (t_inc, t_field, t_init, t_on, t_free, t_fns) = if trace {
        (
            "#include \"verilated_vcd_c.h\"\n",
            "  VerilatedVcdC* tfp;\n",
            "  h->tfp = nullptr;\n",
            "  h->ctx->traceEverOn(true);\n",
            "  if (h->tfp) { h->tfp->close(); delete h->tfp; h->tfp = nullptr; }\n",
            r#"int tmu_trace_open(void* p, const char* path) {
  TmuHandle* h = (TmuHandle*)p;
  if (h->tfp) return -1;
  h->tfp = new VerilatedVcdC;
  h->tfp->set_time_unit("1ns");
  h->tfp->set_time_resolution("1ns");
  h->m->trace(h->tfp, 99);
  h->tfp->open(path);
  if (!h->tfp->isOpen()) { delete h->tfp; h->tfp = nullptr; return -2; }
  return 0;
}
void tmu_trace_dump(void* p, uint64_t t) {
  TmuHandle* h = (TmuHandle*)p;
  if (h->tfp) h->tfp->dump(t);
}
void tmu_trace_close(void* p) {
  TmuHandle* h = (TmuHandle*)p;
  if (h->tfp) { h->tfp->close(); delete h->tfp; h->tfp = nullptr; }
}
"#,
        )
    } else {
        ("", "", "", "", "", "")
    };
    format!(
        r#"// Generated by tex_cosim: C ABI over the Verilated model of {module}.
#include "V{module}.h"
#include "verilated.h"
{t_inc}#include <cstdint>

struct TmuHandle {{
  VerilatedContext* ctx;
  V{module}* m;
{t_field}}};

// A unit without a reset port (tex_classify: its one state is a table without reset)
// ignores the harness's reset: the overload taking `int` exists only when rst_ni does.
template <class M> auto tmu_set_rst(M* m, uint32_t v, int) -> decltype(m->rst_ni = 0, void()) {{ m->rst_ni = v & 1; }}
template <class M> void tmu_set_rst(M*, uint32_t, long) {{}}

extern "C" {{
void* tmu_new(int32_t rand_reset, int32_t seed) {{
  TmuHandle* h = new TmuHandle;
{t_init}  h->ctx = new VerilatedContext;  // also this thread's context, which the reset values use
  h->ctx->randReset(rand_reset);
  if (seed != 0) h->ctx->randSeed(seed);
{t_on}  h->m = new V{module}{{h->ctx}};
  return h;
}}
void tmu_free(void* p) {{
  TmuHandle* h = (TmuHandle*)p;
{t_free}  h->m->final();
  delete h->m;
  delete h->ctx;
  delete h;
}}
void tmu_eval(void* p) {{ ((TmuHandle*)p)->m->eval(); }}
void tmu_clk(void* p, uint32_t v) {{ ((TmuHandle*)p)->m->clk_i = v & 1; }}
void tmu_rst_n(void* p, uint32_t v) {{ tmu_set_rst(((TmuHandle*)p)->m, v, 0); }}
int tmu_set(void* p, uint32_t port, const uint32_t* w) {{
  V{module}* m = ((TmuHandle*)p)->m;
  switch (port) {{
{set}    default: return -1;
  }}
  return 0;
}}
int tmu_get(void* p, uint32_t port, uint32_t* w) {{
  V{module}* m = ((TmuHandle*)p)->m;
  switch (port) {{
{get}    default: return -1;
  }}
  return 0;
}}
{t_fns}}}
"#
    )
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// A number no other build of this process uses (scratch directory names).
fn next_seq() -> u64 {
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// Verilator's runtime, compiled once per Verilator version into the cache: `srcs` from
/// its include directory into `<tag>-<version hash>/`.
fn runtime_objects(
    cache: &Path,
    version: &str,
    root: &Path,
    tag: &str,
    srcs: &[&str],
) -> Result<Vec<PathBuf>, CosimError> {
    let key = hex(&Sha256::digest(version.as_bytes()))[..12].to_string();
    let dir = cache.join(format!("{tag}-{key}"));
    let objs: Vec<PathBuf> = srcs.iter().map(|s| dir.join(s.replace(".cpp", ".o"))).collect();
    if objs.iter().all(|o| o.exists()) {
        return Ok(objs);
    }
    // Unique per thread too: two threads of one test binary may both find the runtime
    // missing, and one publishing its directory must not pull the other's from under it.
    let tmp = cache.join(format!("{tag}-{key}.tmp-{}-{}", std::process::id(), next_seq()));
    fs::create_dir_all(&tmp).map_err(|e| CosimError::Tool(format!("{}: {e}", tmp.display())))?;
    let inc = root.join("include");
    for &s in srcs {
        run(
            Command::new("g++")
                .args(["-std=c++17", "-O2", "-fPIC", "-c"])
                .arg("-I")
                .arg(&inc)
                .arg("-I")
                .arg(inc.join("vltstd"))
                .arg(inc.join(s))
                .arg("-o")
                .arg(tmp.join(s.replace(".cpp", ".o"))),
            &format!("g++ {s}"),
        )?;
    }
    publish(&tmp, &dir)?;
    Ok(objs)
}

/// Moves a finished build directory into place; a concurrent builder that won the race
/// leaves an identical result, so losing it is not an error.
fn publish(tmp: &Path, dir: &Path) -> Result<(), CosimError> {
    if fs::rename(tmp, dir).is_err() {
        let _ = fs::remove_dir_all(tmp);
        if !dir.exists() {
            return Err(CosimError::Tool(format!("cannot create {}", dir.display())));
        }
    }
    Ok(())
}

/// Builds (or finds in the cache) the shared library for `spec`; returns its path.
pub fn build(spec: &BuildSpec, cache: &Path) -> Result<PathBuf, CosimError> {
    build_variant(spec, cache, false)
}

/// As [`build`], with Verilator's `--trace`: the library also has the trace entries of
/// [`shim_source_traced`] (`crate::rtl_vcd` drives them). The cache key includes the
/// variant (and the shim differs), so a traced and a plain library never share a
/// directory (`<module>-x<mode>-trace-<key>`).
pub fn build_traced(spec: &BuildSpec, cache: &Path) -> Result<PathBuf, CosimError> {
    build_variant(spec, cache, true)
}

fn build_variant(spec: &BuildSpec, cache: &Path, trace: bool) -> Result<PathBuf, CosimError> {
    let version = verilator_version()?;
    let shim = shim(&spec.module, &spec.ports, trace);
    let mut h = Sha256::new();
    h.update(version.as_bytes());
    h.update(spec.module.as_bytes());
    for f in &spec.files {
        let body =
            fs::read(f).map_err(|e| CosimError::Tool(format!("{}: cannot read RTL source: {e}", f.display())))?;
        h.update(f.file_name().map(|n| n.as_encoded_bytes()).unwrap_or_default());
        h.update(&body);
    }
    for (k, v) in &spec.params {
        h.update(format!("{k}={v};").as_bytes());
    }
    h.update(format!("x={};", spec.x.flag()).as_bytes());
    if trace {
        h.update(b"trace;");
    }
    // How the library is compiled (below): a change there is a new library.
    h.update(b"g++ -O1 unity;");
    h.update(shim.as_bytes());
    let key = hex(&h.finalize())[..16].to_string();
    let variant = if trace { "-trace" } else { "" };
    let dir = cache.join(format!("{}-x{}{variant}-{key}", spec.module, spec.x.flag()));
    let lib = dir.join("libmodel.so");
    if lib.exists() {
        return Ok(lib);
    }
    fs::create_dir_all(cache).map_err(|e| CosimError::Tool(format!("{}: {e}", cache.display())))?;
    let root = verilator_root()?;
    let mut runtime =
        runtime_objects(cache, &version, &root, "verilated", &["verilated.cpp", "verilated_threads.cpp"])?;
    if trace {
        runtime.extend(runtime_objects(cache, &version, &root, "verilated-vcd", &["verilated_vcd_c.cpp"])?);
    }
    let n = next_seq();
    let tmp = cache.join(format!("{}-x{}{variant}-{key}.tmp-{}-{n}", spec.module, spec.x.flag(), std::process::id()));
    let _ = fs::remove_dir_all(&tmp);
    // A failed build leaves no scratch directory behind (a config Verilator refuses would
    // otherwise leave one per attempt in the cache).
    let built = (|| -> Result<(), CosimError> {
        let obj = tmp.join("obj");
        fs::create_dir_all(&obj).map_err(|e| CosimError::Tool(format!("{}: {e}", obj.display())))?;
        let mut v = Command::new("verilator");
        let x = spec.x.flag();
        v.args(["--cc", "-O3", "--x-assign", x, "--x-initial", x]);
        if trace {
            v.arg("--trace");
        }
        v.arg("--top-module").arg(&spec.module).arg("--Mdir").arg(&obj);
        for (k, val) in &spec.params {
            v.arg(format!("-G{k}={val}"));
        }
        v.args(&spec.files);
        run(&mut v, &format!("verilator --cc {}", spec.module))?;
        let shim_path = tmp.join("tmu_shim.cpp");
        fs::write(&shim_path, &shim).map_err(|e| CosimError::Tool(format!("{}: {e}", shim_path.display())))?;
        let mut cpp: Vec<PathBuf> = fs::read_dir(&obj)
            .map_err(|e| CosimError::Tool(format!("{}: {e}", obj.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "cpp"))
            .collect();
        cpp.sort();
        cpp.push(shim_path);
        // One translation unit of all of them: g++ parses Verilator's headers once instead of
        // once a file, which takes the compile of a unit from about 9 s to 3.5 s of CPU (the
        // mutation test builds one library per mutant). Verilator's files are meant to be
        // compiled together or apart (the same model either way).
        let unity = tmp.join("tmu_unity.cpp");
        let body: String = cpp.iter().map(|p| format!("#include \"{}\"\n", p.display())).collect();
        fs::write(&unity, body).map_err(|e| CosimError::Tool(format!("{}: {e}", unity.display())))?;
        let inc = root.join("include");
        let tmp_lib = tmp.join("libmodel.so");
        run(
            Command::new("g++")
                .args(["-std=c++17", "-O1", "-fPIC", "-shared", "-faligned-new"])
                .arg("-I")
                .arg(&obj)
                .arg("-I")
                .arg(&inc)
                .arg("-I")
                .arg(inc.join("vltstd"))
                .arg(&unity)
                .args(&runtime)
                .arg("-o")
                .arg(&tmp_lib)
                .arg("-lpthread"),
            &format!("g++ (link {})", spec.module),
        )?;
        Ok(())
    })();
    if let Err(e) = built {
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
    }
    publish(&tmp, &dir)?;
    Ok(lib)
}

/// Yosys `synth` cell count of a module at the given parameters (generic cells).
pub fn synth_cells(module: &str, files: &[PathBuf], params: &[(String, u64)]) -> Result<u64, CosimError> {
    let mut script = String::new();
    for f in files {
        script.push_str(&format!("read_verilog {}; ", f.display()));
    }
    for (k, v) in params {
        script.push_str(&format!("chparam -set {k} {v} {module}; "));
    }
    script.push_str(&format!("synth -top {module}; stat"));
    let out = Command::new("yosys").args(["-p", &script]).output();
    let out = match out {
        Ok(o) => o,
        Err(_) => {
            return Err(CosimError::MissingTool(
                "yosys not found on PATH: install it (Debian: apt-get install -y yosys)".into(),
            ))
        }
    };
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(CosimError::Build(format!(
            "yosys synth {module}: {}",
            text.lines().take(5).collect::<Vec<_>>().join(" ")
        )));
    }
    text.lines()
        .rev()
        .filter_map(|l| l.trim().strip_prefix("Number of cells:"))
        .find_map(|n| n.trim().parse::<u64>().ok())
        .ok_or_else(|| CosimError::Build(format!("yosys synth {module}: no cell count in its output")))
}
