//! VCD traces of a unit, with the RTL's hierarchical names (`TOP.<module>.<signal>`), so a
//! model trace and a Verilator trace open side by side in GTKWave.
//!
//! Timing matches an event-driven simulation of the RTL with a 10 ns clock: cycle `c`'s
//! inputs change at `10c` (clock low), the clock rises at `10c + 5` and the registers take
//! their new values there. Outputs are sampled at both instants, because a combinational
//! output (e.g. `in_ready_o`) sees the new state before the next inputs arrive.

use crate::Bits;
use std::io::{self, Write};
use vcd::{IdCode, TimescaleUnit, Value};

/// Cycle length in VCD time units (ns).
pub const CYCLE_NS: u64 = 10;

/// A VCD writer that emits only changes.
pub struct VcdRecorder<W: Write> {
    w: vcd::Writer<W>,
    clk: IdCode,
    ids: Vec<IdCode>,
    last: Vec<Option<Bits>>,
    last_time: Option<u64>,
}

impl<W: Write> VcdRecorder<W> {
    /// Declares `scopes`: each a dotted path (e.g. `TOP.tex_trilinear`) and its signals.
    /// A `clk_i` wire is added to the first scope. Signal order in later
    /// [`VcdRecorder::sample`] calls is the flattened declaration order.
    pub fn new(out: W, scopes: &[(String, Vec<(String, u32)>)]) -> io::Result<Self> {
        let mut w = vcd::Writer::new(out);
        w.timescale(1, TimescaleUnit::NS)?;
        let mut ids = Vec::new();
        let mut clk = None;
        for (path, sigs) in scopes {
            let parts: Vec<&str> = path.split('.').collect();
            for p in &parts {
                w.add_module(p)?;
            }
            if clk.is_none() {
                clk = Some(w.add_wire(1, "clk_i")?);
            }
            for (name, width) in sigs {
                ids.push(w.add_wire(*width, name)?);
            }
            for _ in &parts {
                w.upscope()?;
            }
        }
        let clk = match clk {
            Some(c) => c,
            None => w.add_wire(1, "clk_i")?,
        };
        w.enddefinitions()?;
        let n = ids.len();
        Ok(VcdRecorder { w, clk, ids, last: vec![None; n], last_time: None })
    }

    fn stamp(&mut self, time: u64) -> io::Result<()> {
        if self.last_time != Some(time) {
            self.w.timestamp(time)?;
            self.last_time = Some(time);
        }
        Ok(())
    }

    pub fn clock(&mut self, time: u64, high: bool) -> io::Result<()> {
        self.stamp(time)?;
        self.w.change_scalar(self.clk, if high { Value::V1 } else { Value::V0 })
    }

    /// Writes the values that changed since the last sample.
    pub fn sample(&mut self, time: u64, values: &[Bits]) -> io::Result<()> {
        assert_eq!(values.len(), self.ids.len(), "one value per declared signal");
        self.stamp(time)?;
        for (i, v) in values.iter().enumerate() {
            if self.last[i].as_ref() == Some(v) {
                continue;
            }
            let id = self.ids[i];
            if v.width() == 1 {
                self.w.change_scalar(id, if v.bit(0) { Value::V1 } else { Value::V0 })?;
            } else {
                let bits = (0..v.width()).rev().map(|b| if v.bit(b) { Value::V1 } else { Value::V0 });
                self.w.change_vector(id, bits)?;
            }
            self.last[i] = Some(v.clone());
        }
        Ok(())
    }

    pub fn finish(mut self) -> io::Result<()> {
        self.w.flush()
    }
}
