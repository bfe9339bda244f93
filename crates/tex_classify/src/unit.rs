//! Cycle-stepped model of `rtl/tex_classify.v` on its own (docs/ARCHITECTURE.md 15.9): the
//! handshake and the datapath are combinational, the table is the only state (written at
//! the clock edge), so the unit has no registers to name.

use crate::Table;
use serde::{Deserialize, Serialize};
use tex_sim::{Bits, PortDef, SplitMix64, Unit};

/// The RTL parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifyConfig {
    pub texel_bits: u32,
    pub tag_bits: u32,
}

impl Default for ClassifyConfig {
    fn default() -> Self {
        ClassifyConfig { texel_bits: 8, tag_bits: 17 }
    }
}

impl ClassifyConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=16).contains(&self.texel_bits) || 4 * self.texel_bits > 64 {
            return Err(format!("texel_bits {}: must be 1 to 16", self.texel_bits));
        }
        if !(1..=32).contains(&self.tag_bits) {
            return Err(format!("tag_bits {}: must be 1 to 32", self.tag_bits));
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClassifyIn {
    pub cls_valid: bool,
    pub cls_index: u32,
    /// RGBT entry, R in the low `texel_bits`.
    pub cls_data: u64,
    pub in_valid: bool,
    pub rgbt: [u32; 4],
    pub classify: bool,
    pub tag: u32,
    pub out_ready: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClassifyOut {
    pub in_ready: bool,
    pub out_valid: bool,
    pub rgbt: [u32; 4],
    pub tag: u32,
}

#[derive(Clone, Debug)]
pub struct ClassifyUnit {
    cfg: ClassifyConfig,
    table: Table,
}

impl ClassifyUnit {
    pub fn new(cfg: ClassifyConfig) -> Self {
        ClassifyUnit { cfg, table: Table::new(cfg.texel_bits) }
    }

    /// Writes the table straight, entry 0 first (what that many cycles of the write port
    /// do).
    pub fn load_table(&mut self, entries: &[u64]) {
        for (k, &e) in entries.iter().enumerate() {
            self.table.write(k as u32, e);
        }
    }
}

fn pack_rgbt(rgbt: &[u32; 4], t: u32) -> Bits {
    let mut b = Bits::zero(4 * t);
    for (c, &v) in rgbt.iter().enumerate() {
        b.set_field(c as u32 * t, t, v as u64);
    }
    b
}

impl Unit for ClassifyUnit {
    type Inputs = ClassifyIn;
    type Outputs = ClassifyOut;

    fn module_name(&self) -> &'static str {
        "tex_classify"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let t = self.cfg.texel_bits;
        vec![
            PortDef::input("cls_valid_i", 1, "write cls_data_i to the table"),
            PortDef::input("cls_index_i", t, "table entry"),
            PortDef::input("cls_data_i", 4 * t, "RGBT entry, R low"),
            PortDef::input("in_valid_i", 1, "a fragment is offered"),
            PortDef::output("in_ready_o", 1, "the unit accepts this cycle (= out_ready_i)"),
            PortDef::input("rgbt_i", 4 * t, "filtered RGBT, R low (R indexes the table)"),
            PortDef::input("classify_i", 1, "replace the colour by table[R]"),
            PortDef::input("tag_i", self.cfg.tag_bits, "side band carried to tag_o"),
            PortDef::output("out_valid_o", 1, "a result is offered (= in_valid_i)"),
            PortDef::input("out_ready_i", 1, "the consumer accepts this cycle"),
            PortDef::output("rgbt_o", 4 * t, "RGBT, classified or passed through"),
            PortDef::output("tag_o", self.cfg.tag_bits, "tag of the result"),
        ]
    }

    fn reset(&mut self) {
        // The RTL's table has no reset: entries keep what was written (the model starts
        // from zeros once, as zero-X simulation does).
    }

    #[inline(always)]
    fn eval(&self, i: &ClassifyIn) -> ClassifyOut {
        ClassifyOut {
            in_ready: i.out_ready,
            out_valid: i.in_valid,
            rgbt: self.table.apply(i.rgbt, i.in_valid && i.classify),
            tag: i.tag,
        }
    }

    #[inline(always)]
    fn tick(&mut self, i: &ClassifyIn) {
        if i.cls_valid {
            self.table.write(i.cls_index, i.cls_data);
        }
    }

    fn input_ports(&self, i: &ClassifyIn) -> Vec<Bits> {
        let t = self.cfg.texel_bits;
        vec![
            Bits::from_bool(i.cls_valid),
            Bits::from_u64(t, i.cls_index as u64),
            Bits::from_u64(4 * t, i.cls_data),
            Bits::from_bool(i.in_valid),
            pack_rgbt(&i.rgbt, t),
            Bits::from_bool(i.classify),
            Bits::from_u64(self.cfg.tag_bits, i.tag as u64),
            Bits::from_bool(i.out_ready),
        ]
    }

    fn output_ports(&self, o: &ClassifyOut) -> Vec<Bits> {
        let t = self.cfg.texel_bits;
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.out_valid),
            pack_rgbt(&o.rgbt, t),
            Bits::from_u64(self.cfg.tag_bits, o.tag as u64),
        ]
    }

    fn registers(&self) -> Vec<(String, Bits)> {
        Vec::new()
    }
}

/// Random traffic: every table entry written first (an unwritten entry is undefined in
/// the RTL), then fragments with random gaps, backpressure and classify flags, and a table
/// write in one cycle of eight (a fragment reading the entry written in its own cycle sees
/// the old value).
pub struct RandomStimulus {
    cfg: ClassifyConfig,
    rng: SplitMix64,
    cycle: u64,
}

impl RandomStimulus {
    pub fn new(cfg: ClassifyConfig, seed: u64) -> Self {
        RandomStimulus { cfg, rng: SplitMix64::new(seed ^ 0xc1a5), cycle: 0 }
    }
}

impl tex_sim::Stimulus<ClassifyUnit> for RandomStimulus {
    fn next(&mut self) -> ClassifyIn {
        let t = self.cfg.texel_bits;
        let n = 1u64 << t;
        let k = self.cycle;
        self.cycle += 1;
        let r = &mut self.rng;
        let mut i = ClassifyIn { out_ready: r.chance(80), ..Default::default() };
        if k < n {
            i.cls_valid = true;
            i.cls_index = k as u32;
            i.cls_data = r.bits(4 * t);
            return i;
        }
        if r.chance(12) {
            i.cls_valid = true;
            i.cls_index = r.bits(t) as u32;
            i.cls_data = r.bits(4 * t);
        }
        i.in_valid = r.chance(70);
        i.rgbt = std::array::from_fn(|_| r.bits(t) as u32);
        i.classify = r.chance(60);
        i.tag = r.bits(self.cfg.tag_bits) as u32;
        i
    }

    fn observe(&mut self, _o: &ClassifyOut) {}
}
