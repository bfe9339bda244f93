//! Cycle-stepped model of the mapping unit (docs/ARCHITECTURE.md 16.3): `stages()`
//! register stages with the handshake of section 3, each stage [`crate::stage`] of its
//! predecessor's registers. The RTL (`rtl/tex_mapping.v`) is not written yet; the port
//! and register names below are the ones it is to take.

use crate::{outputs, stage, MapConfig, MapConsts, MapIn, MapState};
use tex_sim::{Bits, PortDef, SplitMix64, Stimulus, Unit};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MappingIn {
    pub in_valid: bool,
    pub inp: MapIn,
    pub tag: u32,
    pub out_ready: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MappingOut {
    pub in_ready: bool,
    pub out_valid: bool,
    /// U, V, W with `out_frac` fraction bits.
    pub uvw: [i64; 3],
    pub tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Stage {
    valid: bool,
    tag: u32,
    s: MapState,
}

#[derive(Clone, Debug)]
pub struct MappingUnit {
    cfg: MapConfig,
    consts: MapConsts,
    st: Vec<Stage>,
}

impl MappingUnit {
    pub fn new(cfg: MapConfig) -> Result<Self, String> {
        cfg.validate()?;
        Ok(MappingUnit { cfg, consts: MapConsts::new(&cfg), st: vec![Stage::default(); cfg.stages()] })
    }

    /// `en[k]`: stage k loads this cycle (bubble-collapsing, ready through every stage).
    fn enables(&self, out_ready: bool) -> Vec<bool> {
        let n = self.st.len();
        let mut en = vec![false; n];
        let mut next = out_ready;
        for k in (0..n).rev() {
            en[k] = !self.st[k].valid || next;
            next = en[k];
        }
        en
    }
}

impl Unit for MappingUnit {
    type Inputs = MappingIn;
    type Outputs = MappingOut;

    fn module_name(&self) -> &'static str {
        "tex_mapping"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        vec![
            PortDef::input("in_valid_i", 1, "a point is offered"),
            PortDef::output("in_ready_o", 1, "the unit accepts this cycle"),
            PortDef::input("x_i", c.in_bits, "X, signed fixed point"),
            PortDef::input("y_i", c.in_bits, "Y"),
            PortDef::input("z_i", c.in_bits, "Z"),
            PortDef::input("mode_i", 2, "0 linear, 1 cylindrical, 2 spherical, 3 linear"),
            PortDef::input("tag_i", c.tag_bits, "side band carried to tag_o"),
            PortDef::output("out_valid_o", 1, "U, V, W are offered"),
            PortDef::input("out_ready_i", 1, "the consumer accepts this cycle"),
            PortDef::output("u_o", c.out_bits(), "U, signed fixed point"),
            PortDef::output("v_o", c.out_bits(), "V"),
            PortDef::output("w_o", c.out_bits(), "W"),
            PortDef::output("tag_o", c.tag_bits, "tag of the result"),
        ]
    }

    fn reset(&mut self) {
        self.st.iter_mut().for_each(|s| *s = Stage::default());
    }

    fn eval(&self, i: &MappingIn) -> MappingOut {
        let en = self.enables(i.out_ready);
        let last = self.st.last().copied().unwrap_or_default();
        MappingOut { in_ready: en[0], out_valid: last.valid, uvw: outputs(&self.cfg, &last.s), tag: last.tag }
    }

    fn tick(&mut self, i: &MappingIn) {
        let en = self.enables(i.out_ready);
        let c = self.cfg;
        for k in (0..self.st.len()).rev() {
            if !en[k] {
                continue;
            }
            self.st[k] = if k == 0 {
                let tag = (i.tag as u64 & ((1u64 << c.tag_bits) - 1)) as u32;
                Stage { valid: i.in_valid, tag, s: stage(&c, &self.consts, 0, &MapState::default(), &i.inp) }
            } else {
                let p = self.st[k - 1];
                Stage { valid: p.valid, tag: p.tag, s: stage(&c, &self.consts, k, &p.s, &i.inp) }
            };
        }
    }

    fn input_ports(&self, i: &MappingIn) -> Vec<Bits> {
        let c = &self.cfg;
        vec![
            Bits::from_bool(i.in_valid),
            Bits::from_u64(c.in_bits, i.inp.p[0] as u64),
            Bits::from_u64(c.in_bits, i.inp.p[1] as u64),
            Bits::from_u64(c.in_bits, i.inp.p[2] as u64),
            Bits::from_u64(2, i.inp.mode as u64),
            Bits::from_u64(c.tag_bits, i.tag as u64),
            Bits::from_bool(i.out_ready),
        ]
    }

    fn output_ports(&self, o: &MappingOut) -> Vec<Bits> {
        let c = &self.cfg;
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.out_valid),
            Bits::from_u64(c.out_bits(), o.uvw[0] as u64),
            Bits::from_u64(c.out_bits(), o.uvw[1] as u64),
            Bits::from_u64(c.out_bits(), o.uvw[2] as u64),
            Bits::from_u64(c.tag_bits, o.tag as u64),
        ]
    }

    /// Stage k's registers as `g_st[k].<name>_q`: valid, tag, mode, x, y, a, z, u, v, w
    /// (D bits each but `a`, F bits, and the mode, 2).
    fn registers(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        let d = c.width();
        let mut r = Vec::new();
        for (k, s) in self.st.iter().enumerate() {
            let g = format!("g_st[{k}]");
            r.push((format!("{g}.valid_q"), Bits::from_bool(s.valid)));
            r.push((format!("{g}.tag_q"), Bits::from_u64(c.tag_bits, s.tag as u64)));
            r.push((format!("{g}.mode_q"), Bits::from_u64(2, s.s.mode as u64)));
            for (n, v, w) in [
                ("x", s.s.x, d),
                ("y", s.s.y, d),
                ("a", s.s.a, c.frac()),
                ("z", s.s.z, d),
                ("u", s.s.u, d),
                ("v", s.s.v, d),
                ("w", s.s.w, d),
            ] {
                r.push((format!("{g}.{n}_q"), Bits::from_u64(w, v as u64)));
            }
        }
        r
    }
}

/// Random traffic: points mostly within `|X|, |Y|, |Z| < 4` (every mode), one in eight
/// over the ports' whole range, one in sixteen on an axis or a pole; random gaps and
/// backpressure.
pub struct RandomStimulus {
    cfg: MapConfig,
    drv: tex_sim::stim::Driver<(MapIn, u32)>,
}

impl RandomStimulus {
    pub fn new(cfg: MapConfig, seed: u64) -> Self {
        RandomStimulus { cfg, drv: tex_sim::stim::Driver::new(seed ^ 0x3a9, 700) }
    }
}

/// One random point and tag (shared with the vectors and the tests).
pub fn random_point(cfg: &MapConfig, r: &mut SplitMix64) -> (MapIn, u32) {
    let (b, f) = (cfg.in_bits, cfg.in_frac);
    let mut p = [0i64; 3];
    for c in p.iter_mut() {
        *c = match r.below(8) {
            0 => r.bits(b) as i64,
            _ => (r.below(8 << f) as i64) - (4 << f),
        };
    }
    if r.below(16) == 0 {
        p[0] = 0;
        p[1] = if r.chance(50) { 0 } else { p[1] };
    }
    (MapIn { p, mode: r.bits(2) as u32 }, r.bits(cfg.tag_bits) as u32)
}

impl Stimulus<MappingUnit> for RandomStimulus {
    fn next(&mut self) -> MappingIn {
        let c = self.cfg;
        let d = self.drv.next(|r| random_point(&c, r));
        MappingIn { in_valid: d.in_valid, inp: d.txn.0, tag: d.txn.1, out_ready: d.out_ready }
    }

    fn observe(&mut self, o: &MappingOut) {
        self.drv.observe(o.in_ready);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map_fixed;

    #[test]
    fn cycle_model_equals_the_function_under_backpressure() {
        let c = MapConfig::default();
        let mut u = MappingUnit::new(c).unwrap();
        let mut stim = RandomStimulus::new(c, 7);
        let mut sent = std::collections::VecDeque::new();
        let mut got = 0;
        for _ in 0..20_000 {
            let i = stim.next();
            let o = u.eval(&i);
            if o.out_valid && i.out_ready {
                let (inp, tag): (MapIn, u32) = sent.pop_front().expect("output without input");
                assert_eq!(o.uvw, map_fixed(&c, &inp));
                assert_eq!(o.tag, tag);
                got += 1;
            }
            if i.in_valid && o.in_ready {
                sent.push_back((i.inp, i.tag));
            }
            stim.observe(&o);
            u.tick(&i);
        }
        assert!(got > 5_000, "{got} results");
        // Latency: an empty unit with the output ready delivers after stages() cycles.
        let mut u = MappingUnit::new(c).unwrap();
        let inp = MappingIn { in_valid: true, out_ready: true, ..Default::default() };
        u.tick(&inp);
        let idle = MappingIn { out_ready: true, ..Default::default() };
        for k in 1..c.stages() {
            assert!(!u.eval(&idle).out_valid, "cycle {k}");
            u.tick(&idle);
        }
        assert!(u.eval(&idle).out_valid);
    }
}
