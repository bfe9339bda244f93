//! Cycle-stepped model of `rtl/tex_contour.v`: two register stages, handshake of
//! docs/ARCHITECTURE.md section 3, register names as in the RTL.

use crate::{stage1, stage2, ContourConfig};
use tex_sim::{stage_enables, Bits, PortDef, Unit};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContourTxn {
    pub rgbt: [u32; 4],
    pub t_ext: u32,
    /// Raw two's-complement `lod_i` code (LI+L bits).
    pub lod: u32,
    pub contour: bool,
    pub tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContourIn {
    pub in_valid: bool,
    pub txn: ContourTxn,
    pub out_ready: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContourOut {
    pub in_ready: bool,
    pub out_valid: bool,
    pub rgbt: [u32; 4],
    pub tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct S1 {
    valid: bool,
    active: bool,
    rgbt: [u32; 4],
    p: i64,
    kc: u32,
    tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct S2 {
    valid: bool,
    rgbt: [u32; 4],
    tag: u32,
}

pub const LATENCY: u64 = 2;

#[derive(Clone, Debug)]
pub struct ContourUnit {
    cfg: ContourConfig,
    s1: S1,
    s2: S2,
}

fn pack_rgbt(rgbt: &[u32; 4], t: u32) -> Bits {
    let mut b = Bits::zero(4 * t);
    for (c, &v) in rgbt.iter().enumerate() {
        b.set_field(c as u32 * t, t, v as u64);
    }
    b
}

impl ContourUnit {
    pub fn new(cfg: ContourConfig) -> Self {
        ContourUnit { cfg, s1: S1::default(), s2: S2::default() }
    }

    pub fn config(&self) -> &ContourConfig {
        &self.cfg
    }

    fn enables(&self, out_ready: bool) -> [bool; 2] {
        stage_enables([self.s1.valid, self.s2.valid], out_ready)
    }
}

impl Unit for ContourUnit {
    type Inputs = ContourIn;
    type Outputs = ContourOut;

    fn module_name(&self) -> &'static str {
        "tex_contour"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        vec![
            PortDef::input("in_valid_i", 1, "a filtered fragment is offered"),
            PortDef::output("in_ready_o", 1, "the unit accepts this cycle"),
            PortDef::input("rgbt_i", 4 * c.texel_bits, "filtered RGBT, R low"),
            PortDef::input("t_ext_i", c.ext_bits(), "filtered T with guard bits"),
            PortDef::input("lod_i", c.lod_bits(), "signed LOD, lod_frac_bits fraction bits"),
            PortDef::input("contour_i", 1, "the texture is a contour texture"),
            PortDef::input("tag_i", c.tag_bits, "side band carried to tag_o"),
            PortDef::output("out_valid_o", 1, "a result is offered"),
            PortDef::input("out_ready_i", 1, "the consumer accepts this cycle"),
            PortDef::output("rgbt_o", 4 * c.texel_bits, "RGBT with the contour T, R low"),
            PortDef::output("tag_o", c.tag_bits, "tag of the result"),
        ]
    }

    fn reset(&mut self) {
        self.s1 = S1::default();
        self.s2 = S2::default();
    }

    #[inline(always)]
    fn eval(&self, inputs: &ContourIn) -> ContourOut {
        let en = self.enables(inputs.out_ready);
        ContourOut { in_ready: en[0], out_valid: self.s2.valid, rgbt: self.s2.rgbt, tag: self.s2.tag }
    }

    #[inline(always)]
    fn tick(&mut self, inputs: &ContourIn) {
        let en = self.enables(inputs.out_ready);
        if en[1] {
            let s1 = &self.s1;
            let mut rgbt = s1.rgbt;
            if s1.active {
                rgbt[3] = stage2(&self.cfg, s1.p, s1.kc);
            }
            self.s2 = S2 { valid: s1.valid, rgbt, tag: s1.tag };
        }
        if en[0] {
            let t = &inputs.txn;
            let s = stage1(&self.cfg, t.t_ext, t.lod, t.contour);
            self.s1 = S1 { valid: inputs.in_valid, active: s.active, rgbt: t.rgbt, p: s.p, kc: s.kc, tag: t.tag };
        }
    }

    fn input_ports(&self, i: &ContourIn) -> Vec<Bits> {
        let c = &self.cfg;
        vec![
            Bits::from_bool(i.in_valid),
            pack_rgbt(&i.txn.rgbt, c.texel_bits),
            Bits::from_u64(c.ext_bits(), i.txn.t_ext as u64),
            Bits::from_u64(c.lod_bits(), i.txn.lod as u64),
            Bits::from_bool(i.txn.contour),
            Bits::from_u64(c.tag_bits, i.txn.tag as u64),
            Bits::from_bool(i.out_ready),
        ]
    }

    fn output_ports(&self, o: &ContourOut) -> Vec<Bits> {
        let c = &self.cfg;
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.out_valid),
            pack_rgbt(&o.rgbt, c.texel_bits),
            Bits::from_u64(c.tag_bits, o.tag as u64),
        ]
    }

    fn registers(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        vec![
            ("s1_valid_q".into(), Bits::from_bool(self.s1.valid)),
            ("s1_active_q".into(), Bits::from_bool(self.s1.active)),
            ("s1_rgbt_q".into(), pack_rgbt(&self.s1.rgbt, c.texel_bits)),
            ("s1_p_q".into(), Bits::from_u64(c.p_bits(), self.s1.p as u64)),
            ("s1_kc_q".into(), Bits::from_u64(c.kc_bits(), self.s1.kc as u64)),
            ("s1_tag_q".into(), Bits::from_u64(c.tag_bits, self.s1.tag as u64)),
            ("s2_valid_q".into(), Bits::from_bool(self.s2.valid)),
            ("s2_rgbt_q".into(), pack_rgbt(&self.s2.rgbt, c.texel_bits)),
            ("s2_tag_q".into(), Bits::from_u64(c.tag_bits, self.s2.tag as u64)),
        ]
    }
}

/// A random transaction: LODs concentrated where the unit does something (negative,
/// around the saturation point, at the extremes of the code range), T near the contour
/// as often as far from it.
pub fn random_txn(cfg: &ContourConfig, rng: &mut tex_sim::SplitMix64) -> ContourTxn {
    let t = cfg.texel_bits;
    let lod_bits = cfg.lod_bits();
    let lod = match rng.below(4) {
        // Anywhere in the code range, including the most negative value.
        0 => rng.bits(lod_bits) as u32,
        // Magnification by up to 2^(KMAX+2).
        1 | 2 => {
            let n = rng.below(((cfg.kmax() as u64 + 2) << cfg.lod_frac_bits) + 1) as i64;
            ((-n) as u64 & ((1u64 << lod_bits) - 1)) as u32
        }
        _ => match rng.below(4) {
            0 => 0,
            1 => 1u32 << (lod_bits - 1),
            2 => ((1u64 << lod_bits) - 1) as u32,
            _ => (1u32 << (lod_bits - 1)) - 1,
        },
    };
    let ext = cfg.ext_bits();
    let t_ext = if rng.chance(50) {
        let centre = (((1u64 << t) - 1) << cfg.guard_bits) / 2;
        let off = rng.below(1 << (cfg.guard_bits + 2)) as i64 - (1 << (cfg.guard_bits + 1));
        (centre as i64 + off).clamp(0, (1i64 << ext) - 1) as u32
    } else {
        rng.below((((1u64 << t) - 1) << cfg.guard_bits) + 1) as u32
    };
    let mut rgbt = [0u32; 4];
    for ch in rgbt.iter_mut() {
        *ch = rng.bits(t) as u32;
    }
    ContourTxn { rgbt, t_ext, lod, contour: rng.chance(80), tag: rng.bits(cfg.tag_bits) as u32 }
}

/// Random traffic for the contour unit (see [`random_txn`]).
pub struct RandomStimulus {
    cfg: ContourConfig,
    drv: tex_sim::stim::Driver<ContourTxn>,
}

impl RandomStimulus {
    pub fn new(cfg: ContourConfig, seed: u64) -> Self {
        RandomStimulus { cfg, drv: tex_sim::stim::Driver::new(seed, 1000) }
    }
}

impl tex_sim::Stimulus<ContourUnit> for RandomStimulus {
    fn next(&mut self) -> ContourIn {
        let cfg = self.cfg;
        let d = self.drv.next(|r| random_txn(&cfg, r));
        ContourIn { in_valid: d.in_valid, txn: d.txn, out_ready: d.out_ready }
    }
    fn observe(&mut self, o: &ContourOut) {
        self.drv.observe(o.in_ready);
    }
}
