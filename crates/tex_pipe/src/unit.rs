//! `PipeUnit` seen from its ports (docs/ARCHITECTURE.md section 13.5), and the stimulus
//! that drives it in co-simulation and vectors: the plane table written through the
//! configuration port, a fragment stream (random, or a scene's), output backpressure, and
//! the memory model answering the memory port. Because the stimulus computes the memory
//! inputs from its own model of the memory, the cycle model and the RTL see identical
//! memory timing and data.

use crate::mem::{MemConfig, Memory};
use crate::{PipeConfig, PipeIn, PipeOut, PipeUnit};
use std::sync::Arc;
use tex_addr_gen::unit::{encode_plane, program_words, Fragment};
use tex_addr_gen::{PlaneState, PLANE_WORDS};
use tex_sim::{Bits, PortDef, SplitMix64, Stimulus, Unit};
use tex_texture::Rgbt;

fn texels(ts: &[Rgbt]) -> Bits {
    let mut b = Bits::zero(32 * ts.len() as u32);
    for (k, t) in ts.iter().enumerate() {
        b.set_field(32 * k as u32, 32, u32::from_le_bytes(*t) as u64);
    }
    b
}

fn rgbt(c: [u32; 4]) -> Bits {
    let mut b = Bits::zero(32);
    for (k, v) in c.iter().enumerate() {
        b.set_field(8 * k as u32, 8, *v as u64 & 0xff);
    }
    b
}

impl Unit for PipeUnit {
    type Inputs = PipeIn;
    type Outputs = PipeOut;

    fn module_name(&self) -> &'static str {
        "tex_pipe"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        let a = &c.addr;
        // The plane-table and fragment ports are the address generator's own (up to
        // tag_i); tag_i is the fragment id here.
        let mut v: Vec<PortDef> = self.u.ag.port_defs().into_iter().take_while(|p| p.name != "out_valid_o").collect();
        debug_assert_eq!(v.last().map(|p| p.name.as_str()), Some("tag_i"));
        if let Some(t) = v.last_mut() {
            t.meaning = "fragment id".into();
        }
        v.extend([
            PortDef::output("out_valid_o", 1, "a filtered texel is offered"),
            PortDef::input("out_ready_i", 1, "the consumer accepts this cycle"),
            PortDef::output("out_rgbt_o", 32, "RGBT, R in the low byte"),
            PortDef::output("out_id_o", a.tag_bits, "fragment id"),
            PortDef::output("mem_req_valid_o", 1, "a line is requested"),
            PortDef::input("mem_req_ready_i", 1, "the memory accepts a request"),
            PortDef::output("mem_req_line_o", c.line_bits(), "line address (texel address >> 6)"),
            PortDef::output("mem_req_id_o", c.id_bits(), "cache entry the line fills"),
            PortDef::output("mem_rsp_ready_o", 1, "the cache takes the beat (low while decoding TC1)"),
            PortDef::input("mem_rsp_valid_i", 1, "a beat is presented"),
            PortDef::input("mem_rsp_id_i", c.id_bits(), "the beat's request id"),
            PortDef::input("mem_rsp_last_i", 1, "last beat of the line"),
            PortDef::input("mem_rsp_tc1_i", 1, "the beat is TC1-compressed"),
            PortDef::input("mem_rsp_data_i", 128, "four texels"),
            PortDef::input("cls_valid_i", 1, "write cls_data_i to the classification table"),
            PortDef::input("cls_index_i", 8, "table entry"),
            PortDef::input("cls_data_i", 32, "RGBT entry, R in the low byte"),
        ]);
        v
    }

    fn reset(&mut self) {
        // The build the clock runs in (`set_portable`) is not state: it survives a reset.
        let v3 = self.v3;
        *self = PipeUnit::new(self.cfg).expect("a unit's config stays valid");
        self.v3 = v3;
    }

    fn eval(&self, i: &PipeIn) -> PipeOut {
        #[cfg(target_arch = "x86_64")]
        if self.runs_v3() {
            // SAFETY: `runs_v3` only where the CPU has every feature `eval_v3` enables.
            return unsafe { self.eval_v3(i) };
        }
        self.eval_memo::<false>(i)
    }

    fn tick(&mut self, i: &PipeIn) {
        #[cfg(target_arch = "x86_64")]
        if self.runs_v3() {
            // SAFETY: as in `eval`.
            return unsafe { self.tick_v3(i) };
        }
        self.tick_memo::<false>(i)
    }

    fn input_ports(&self, i: &PipeIn) -> Vec<Bits> {
        let c = &self.cfg;
        // The address generator's inputs, in its order, end with out_ready_i: the pipe's
        // first nine inputs are exactly those.
        let ag = tex_addr_gen::unit::AddrGenIn {
            cfg_valid: i.cfg_valid,
            cfg_addr: i.cfg_addr,
            cfg_data: i.cfg_data,
            in_valid: i.in_valid,
            frag: i.frag,
            out_ready: i.out_ready,
        };
        let mut v = self.u.ag.input_ports(&ag);
        v.extend([
            Bits::from_bool(i.mem.req_ready),
            Bits::from_bool(i.mem.rsp_valid),
            Bits::from_u64(c.id_bits(), i.mem.rsp_id as u64),
            Bits::from_bool(i.mem.rsp_last),
            Bits::from_bool(i.mem.rsp_tc1),
            texels(&i.mem.rsp_data),
            Bits::from_bool(i.cls_valid),
            Bits::from_u64(8, i.cls_index as u64),
            Bits::from_u64(32, i.cls_data as u64),
        ]);
        v
    }

    fn output_ports(&self, o: &PipeOut) -> Vec<Bits> {
        let c = &self.cfg;
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.out_valid),
            rgbt(o.out_rgbt),
            Bits::from_u64(c.addr.tag_bits, o.out_id as u64),
            Bits::from_bool(o.mem_req_valid),
            Bits::from_u64(c.line_bits(), o.mem_req_line),
            Bits::from_u64(c.id_bits(), o.mem_req_id as u64),
            Bits::from_bool(o.mem_rsp_ready),
        ]
    }

    /// Every unit's registers in its instance's scope, as `rtl/tex_pipe.v` names them.
    fn registers(&self) -> Vec<(String, Bits)> {
        let scoped = |inst: &str, regs: Vec<(String, Bits)>| {
            regs.into_iter().map(move |(n, b)| (format!("{inst}.{n}"), b)).collect::<Vec<_>>()
        };
        let mut v = scoped("u_addr_gen", self.u.ag.registers());
        v.extend(scoped("u_cache", self.u.cache.registers()));
        v.extend(scoped("u_fetch", self.u.fetch.registers()));
        v.extend(scoped("u_trilinear", self.u.tri.registers()));
        v.extend(scoped("u_contour", self.u.con.registers()));
        v
    }
}

/// Where the fragments come from.
pub enum Source {
    /// Random fragments from `tex_sim::stim::Driver` phases (gaps and backpressure).
    Random(tex_sim::stim::Driver<Fragment>),
    /// A fixed list (a scene's), offered back to back; the output is ready
    /// `ready_percent` of the cycles.
    List { frags: Vec<Fragment>, next: usize, ready_percent: u32 },
}

/// Co-simulation and vector traffic for the whole pipeline.
pub struct PipeStimulus {
    cfg: PipeConfig,
    rng: SplitMix64,
    program: Vec<(u32, u32)>,
    /// Classification table entries written on the cls port, entry 0 first, one a cycle
    /// beside the plane table's writes (15.9).
    table: Vec<u32>,
    cycle: usize,
    source: Source,
    mem: Memory,
    last: PipeIn,
    late_writes: bool,
}

impl PipeStimulus {
    /// Random traffic: the sample planes (and one plane of random words, rewritten now
    /// and then during the run) over a memory of hashed texels.
    pub fn random(cfg: PipeConfig, seed: u64) -> PipeStimulus {
        let mut rng = SplitMix64::new(seed ^ 0x919e);
        let program = tex_addr_gen::unit::random_program(&cfg.addr, &mut rng);
        let drv = tex_sim::stim::Driver::new(seed, 3000);
        // Every entry of the classification table before any fragment: random planes may
        // set classify, and an unwritten entry is undefined in the RTL.
        let table: Vec<u32> = (0..256).map(|_| rng.next_u64() as u32).collect();
        let mut s = PipeStimulus::new(
            cfg,
            seed,
            program,
            table,
            Source::Random(drv),
            Arc::from(vec![]),
            Default::default(),
            true,
        );
        s.mem = s.mem.with_random_tc1();
        s
    }

    /// A scene's fragments over its texel memory; `table` the classification table's
    /// entries (empty when no plane classifies).
    #[allow(clippy::too_many_arguments)]
    pub fn list(
        cfg: PipeConfig,
        seed: u64,
        planes: &[PlaneState],
        table: &[u32],
        image: Arc<[Rgbt]>,
        tc1: Arc<crate::mem::Tc1Lines>,
        frags: Vec<Fragment>,
        ready_percent: u32,
    ) -> PipeStimulus {
        let mut program = Vec::new();
        for (p, ps) in planes.iter().enumerate() {
            for (k, w) in encode_plane(ps).iter().take(program_words(ps)).enumerate() {
                program.push((((p as u32) << 6) | k as u32, *w));
            }
        }
        let source = Source::List { frags, next: 0, ready_percent };
        PipeStimulus::new(cfg, seed, program, table.to_vec(), source, image, tc1, false)
    }

    #[allow(clippy::too_many_arguments)]
    fn new(
        cfg: PipeConfig,
        seed: u64,
        program: Vec<(u32, u32)>,
        table: Vec<u32>,
        source: Source,
        image: Arc<[Rgbt]>,
        tc1: Arc<crate::mem::Tc1Lines>,
        late_writes: bool,
    ) -> PipeStimulus {
        let mem_cfg = MemConfig { seed: cfg.mem.seed ^ seed, ..cfg.mem };
        PipeStimulus {
            cfg,
            rng: SplitMix64::new(seed ^ 0x5717),
            program,
            table,
            cycle: 0,
            source,
            mem: Memory::new(mem_cfg, image, tc1).with_line_texels(cfg.addr.line_texels()),
            last: PipeIn::default(),
            late_writes,
        }
    }

    /// Fragments of a list source not yet accepted (0 for random traffic).
    pub fn remaining(&self) -> usize {
        match &self.source {
            Source::List { frags, next, .. } => frags.len() - next,
            Source::Random(_) => 0,
        }
    }

    pub fn memory(&self) -> &Memory {
        &self.mem
    }
}

impl Stimulus<PipeUnit> for PipeStimulus {
    fn next(&mut self) -> PipeIn {
        let c = self.cfg.addr;
        let k = self.cycle;
        self.cycle += 1;
        let mut i = PipeIn { mem: self.mem.inputs(), ..Default::default() };
        if k < self.program.len().max(self.table.len()) {
            if let Some(&(a, d)) = self.program.get(k) {
                i.cfg_valid = true;
                i.cfg_addr = a;
                i.cfg_data = d;
            }
            if let Some(&e) = self.table.get(k) {
                i.cls_valid = true;
                i.cls_index = k as u32;
                i.cls_data = e;
            }
            i.out_ready = true;
            self.last = i;
            return i;
        }
        match &mut self.source {
            Source::Random(drv) => {
                let d = drv.next(|r| tex_addr_gen::unit::random_fragment(&c, r));
                i.in_valid = d.in_valid;
                i.frag = d.txn;
                i.out_ready = d.out_ready;
            }
            Source::List { frags, next, ready_percent } => {
                if let Some(f) = frags.get(*next) {
                    i.in_valid = true;
                    i.frag = Fragment { tag: (*next as u64 & ((1u64 << c.tag_bits) - 1)) as u32, ..*f };
                }
                i.out_ready = self.rng.chance(*ready_percent);
            }
        }
        if self.late_writes && self.rng.chance(1) {
            let plane = (1u32 << c.plane_bits) - 1;
            i.cfg_valid = true;
            i.cfg_addr = plane << 6 | self.rng.below(PLANE_WORDS as u64) as u32;
            i.cfg_data = self.rng.next_u64() as u32;
        }
        if self.late_writes && self.rng.chance(1) {
            i.cls_valid = true;
            i.cls_index = self.rng.below(256) as u32;
            i.cls_data = self.rng.next_u64() as u32;
        }
        self.last = i;
        i
    }

    fn observe(&mut self, o: &PipeOut) {
        let i = self.last;
        match &mut self.source {
            Source::Random(drv) => drv.observe(o.in_ready),
            Source::List { next, .. } => *next += (i.in_valid && o.in_ready) as usize,
        }
        self.mem.tick(o.mem_req_valid.then_some((o.mem_req_line, o.mem_req_id)), o.mem_rsp_ready);
    }
}
