//! VCDs of a unit's RTL from Verilator's own tracer (`--trace`, [`build::build_traced`]):
//! every signal of the design under its hierarchical name (`TOP.<module>.<signal>`, a
//! generate scope as `g_name[i]`: [`tex_sim::trace`] describes the convention), for
//! comparing with the model's VCD ([`tex_vectors::trace`]) signal for signal.
//!
//! Timing is the model VCD's: reset is held for [`tex_vectors::RESET_CYCLES`] cycles
//! before cycle 0 without being dumped, so the time base is the same on both sides; cycle
//! `c`'s inputs are applied and dumped at `10c` ns (clock low) and its rising edge at
//! `10c + 5`; the falling edge is evaluated after that and lands in the next dump.

use crate::build::{self, BuildSpec, XMode};
use crate::{cache_dir, CosimError, RtlModel};
use std::ffi::{c_char, c_void, CString};
use std::path::{Path, PathBuf};
use tex_sim::trace::CYCLE_NS;
use tex_sim::Dir;
use tex_vectors::DynUnit;

type OpenFn = unsafe extern "C" fn(*mut c_void, *const c_char) -> i32;
type DumpFn = unsafe extern "C" fn(*mut c_void, u64);
type CloseFn = unsafe extern "C" fn(*mut c_void);

/// A Verilated RTL module built with `--trace`: an [`RtlModel`] (ports, clock, reset, as
/// usual; dereference it) that can also write a VCD.
pub struct TracedRtl {
    rtl: RtlModel,
    open: OpenFn,
    dump: DumpFn,
    close: CloseFn,
}

impl TracedRtl {
    /// Builds (cached, traced variant) and loads the RTL of `unit` from the sources under
    /// `rtl_root`, zero X.
    pub fn for_unit(unit: &dyn DynUnit, rtl_root: &Path) -> Result<TracedRtl, CosimError> {
        Self::for_unit_x(unit, rtl_root, XMode::Zero)
    }

    /// The same in X mode `x`.
    pub fn for_unit_x(unit: &dyn DynUnit, rtl_root: &Path, x: XMode) -> Result<TracedRtl, CosimError> {
        let spec = BuildSpec {
            module: unit.module().to_string(),
            files: unit
                .rtl_paths(rtl_root)
                .map_err(|e| CosimError::Tool(format!("{}: generated RTL: {e}", unit.name())))?,
            params: unit.rtl_params(),
            ports: unit.port_defs(),
            x,
        };
        let lib = build::build_traced(&spec, &cache_dir())?;
        let rtl = RtlModel::load(&lib, spec.ports, x)?;
        let err = |e: libloading::Error| CosimError::Tool(format!("{}: {e}", lib.display()));
        // SAFETY: a library built from the traced shim, whose trace entries have exactly
        // these signatures; the pointers live as long as `rtl` holds the library.
        let (open, dump, close) = unsafe {
            (
                *rtl._lib.get::<OpenFn>(b"tmu_trace_open").map_err(err)?,
                *rtl._lib.get::<DumpFn>(b"tmu_trace_dump").map_err(err)?,
                *rtl._lib.get::<CloseFn>(b"tmu_trace_close").map_err(err)?,
            )
        };
        Ok(TracedRtl { rtl, open, dump, close })
    }

    /// Starts a VCD of the whole design at `path` (timescale 1 ns); nothing is written
    /// until the first [`TracedRtl::dump`], which writes every value.
    pub fn open_vcd(&mut self, path: &Path) -> Result<(), CosimError> {
        let err = |msg: &str| CosimError::Tool(format!("{}: {msg}", path.display()));
        if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(d).map_err(|e| err(&format!("cannot create directory: {e}")))?;
        }
        let s = path.to_str().ok_or_else(|| err("not a UTF-8 path"))?;
        let c = CString::new(s).map_err(|_| err("a NUL in the path"))?;
        // SAFETY: a live handle and a NUL-terminated path the shim only reads.
        let rc = unsafe { (self.open)(self.rtl.handle, c.as_ptr()) };
        match rc {
            0 => Ok(()),
            -1 => Err(err("a VCD is already open on this model")),
            _ => Err(err("Verilator cannot open the VCD for writing")),
        }
    }

    /// Dumps the current values at `time` (ns; non-decreasing between calls).
    pub fn dump(&mut self, time: u64) {
        // SAFETY: a live handle; without an open trace the shim does nothing.
        unsafe { (self.dump)(self.rtl.handle, time) }
    }

    /// Flushes and closes the VCD (dropping the model also does).
    pub fn close_vcd(&mut self) {
        // SAFETY: a live handle; closing twice is a no-op in the shim.
        unsafe { (self.close)(self.rtl.handle) }
    }
}

impl std::ops::Deref for TracedRtl {
    type Target = RtlModel;
    fn deref(&self) -> &RtlModel {
        &self.rtl
    }
}

impl std::ops::DerefMut for TracedRtl {
    fn deref_mut(&mut self) -> &mut RtlModel {
        &mut self.rtl
    }
}

/// Drives `unit`'s stimulus (the model steps alongside, from reset, so a handshake
/// stimulus sees the outputs it reacts to) into the traced RTL of the unit in zero-X
/// mode and writes the RTL's VCD of cycles `from .. from + cycles` to `path`, with the
/// timing of the model's [`tex_vectors::trace::write_vcd`] for the same arguments.
/// Builds the RTL from the sources under `rtl_root` (cached).
pub fn write_rtl_vcd(
    unit: &mut dyn DynUnit,
    rtl_root: &Path,
    from: u64,
    cycles: u64,
    path: &Path,
) -> Result<PathBuf, CosimError> {
    let mut rtl = TracedRtl::for_unit(unit, rtl_root)?;
    drive(unit, &mut rtl, from, cycles, path)?;
    Ok(path.to_path_buf())
}

/// The run of [`write_rtl_vcd`] on a loaded model.
pub fn drive(
    unit: &mut dyn DynUnit,
    rtl: &mut TracedRtl,
    from: u64,
    cycles: u64,
    path: &Path,
) -> Result<(), CosimError> {
    let end = from
        .checked_add(cycles)
        .filter(|e| e.checked_mul(CYCLE_NS).is_some())
        .ok_or_else(|| CosimError::Tool(format!("cycles {from} + {cycles}: too many")))?;
    let ports = unit.port_defs();
    let in_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::In).collect();
    rtl.open_vcd(path)?;
    unit.reset();
    rtl.reset(tex_vectors::RESET_CYCLES);
    for c in 0..end {
        let rec = unit.step(false);
        for (k, &i) in in_idx.iter().enumerate() {
            rtl.set_port(i, &rec.inputs[k]);
        }
        rtl.eval();
        let record = c >= from;
        if record {
            rtl.dump(c * CYCLE_NS);
        }
        rtl.set_clk(true);
        rtl.eval();
        if record {
            rtl.dump(c * CYCLE_NS + CYCLE_NS / 2);
        }
        rtl.set_clk(false);
        rtl.eval();
    }
    rtl.close_vcd();
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::build::{shim_source, shim_source_traced};
    use tex_sim::PortDef;

    #[test]
    fn only_the_traced_shim_has_the_trace_entries() {
        let ports = vec![PortDef::input("a_i", 3, ""), PortDef::output("b_o", 40, "")];
        let plain = shim_source("m", &ports);
        let traced = shim_source_traced("m", &ports);
        for f in ["tmu_trace_open", "tmu_trace_dump", "tmu_trace_close", "traceEverOn", "verilated_vcd_c.h"] {
            assert!(!plain.contains(f) && traced.contains(f), "{f}");
        }
        // Apart from the trace entries the two are the same shim.
        for f in
            ["tmu_new", "tmu_free", "tmu_eval", "case 0: m->a_i = (CData)w[0];", "case 1: w[0] = (uint32_t)m->b_o;"]
        {
            assert!(plain.contains(f) && traced.contains(f), "{f}");
        }
    }
}
