//! The whole texture pipeline as a cycle model of `rtl/tex_pipe.v` (docs/ARCHITECTURE.md
//! section 13): address generator -> texel cache tag stage -> fragment FIFO -> four-texel
//! fetch (both levels in the same clock) -> trilinear ALU -> contour unit, with the memory
//! port at the edge of the unit. The cache follows Igehy et al. 1998: tags are checked and
//! lines allocated ahead of the data, fragments wait in an in-order FIFO while their lines
//! arrive, and a per-line reference count keeps a line from being replaced while a queued
//! fragment still needs it.
//!
//! [`PipeUnit`] is a [`tex_sim::Unit`]: co-simulation drives it and the RTL from the same
//! inputs, memory responses included ([`mem::Memory`] runs in the harness). [`run`] couples
//! it to the memory model for a whole fragment stream.

// Slot loops index several per-slot arrays by the hardware slot number k, as the RTL does.
#![allow(clippy::needless_range_loop)]

pub mod mem;
pub mod unit;

use mem::{MemConfig, MemIn, Memory};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use tex_addr_gen::unit::{AddrGenIn, AddrGenUnit, Fragment};
use tex_addr_gen::{AddrConfig, AddrOut, Layout, PlaneState};
pub use tex_cache::assoc::{CacheConfig, Policy};
use tex_cache::StackDistance;
use tex_contour::{ContourConfig, ContourIn, ContourTxn, ContourUnit};
use tex_sim::Unit;
use tex_texture::Rgbt;
use tex_trilinear::{AluConfig, TrilinearIn, TrilinearTxn, TrilinearUnit, Weights};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipeConfig {
    pub addr: AddrConfig,
    /// The ALU's and contour unit's guard bits (sections 4, 5).
    pub guard_bits: u32,
    pub cache: CacheConfig,
    pub fifo_depth: usize,
    pub mem: MemConfig,
}

impl Default for PipeConfig {
    fn default() -> Self {
        PipeConfig {
            addr: AddrConfig::default(),
            guard_bits: 4,
            cache: CacheConfig::new(16 * 1024, 4, Policy::Lru, true),
            fifo_depth: 128,
            mem: MemConfig::default(),
        }
    }
}

impl PipeConfig {
    /// The ALU's tag carries `{contour, lod, id}` to the contour unit.
    pub fn alu(&self) -> AluConfig {
        let a = &self.addr;
        AluConfig {
            texel_bits: 8,
            weight_bits: a.weight_bits,
            lod_frac_bits: a.lod_frac_bits,
            guard_bits: self.guard_bits,
            tag_bits: 1 + a.lod_bits() + a.tag_bits,
        }
    }

    pub fn contour(&self) -> ContourConfig {
        let a = &self.addr;
        ContourConfig {
            texel_bits: 8,
            guard_bits: self.guard_bits,
            lod_int_bits: a.lod_int_bits,
            lod_frac_bits: a.lod_frac_bits,
            tag_bits: a.tag_bits,
        }
    }

    pub fn set_bits(&self) -> u32 {
        self.cache.sets().trailing_zeros()
    }

    pub fn way_bits(&self) -> u32 {
        self.cache.ways.trailing_zeros()
    }

    /// Bits of a cache entry id, `{half, set, way}`.
    pub fn id_bits(&self) -> u32 {
        1 + self.set_bits() + self.way_bits()
    }

    pub fn line_bits(&self) -> u32 {
        self.addr.addr_bits - 2 * self.addr.tile_bits
    }

    /// Offset bits of a texel in its line, `2 * tile_bits`.
    pub fn off_bits(&self) -> u32 {
        2 * self.addr.tile_bits
    }

    /// Memory beats of a plain line.
    pub fn beats(&self) -> u64 {
        self.addr.line_texels() / mem::BEAT_TEXELS
    }

    /// The TC1 decoder exists with 8x8-texel lines only (section 13.8).
    pub fn tc1(&self) -> bool {
        self.addr.tile_bits == 3
    }

    /// The geometry the RTL implements (section 13.1).
    pub fn validate(&self) -> Result<(), String> {
        self.addr.validate().map_err(|e| e.to_string())?;
        self.alu().validate().map_err(|e| e.to_string())?;
        self.contour().validate().map_err(|e| e.to_string())?;
        self.cache.validate()?;
        self.mem.validate()?;
        let c = &self.cache;
        if !c.split_by_level {
            return Err("the pipeline's cache is split by level parity (split_by_level must be true)".into());
        }
        if c.line_texels != self.addr.line_texels() {
            return Err(format!(
                "cache.line_texels {} must be one tile of addr.tile_bits {} ({} texels)",
                c.line_texels,
                self.addr.tile_bits,
                self.addr.line_texels()
            ));
        }
        if c.ways < 2 || !c.ways.is_power_of_two() || c.ways > 16 {
            return Err(format!("{} ways: the pipeline needs a power of two from 2 to 16", c.ways));
        }
        if c.sets() < 2 || c.sets() > 1 << 10 {
            return Err(format!("{} sets per half: the pipeline needs 2 to 1024", c.sets()));
        }
        if self.fifo_depth < 2 || !self.fifo_depth.is_power_of_two() || self.fifo_depth > 1 << 12 {
            return Err(format!("fifo_depth {}: must be a power of two from 2 to 4096", self.fifo_depth));
        }
        if self.addr.addr_bits < self.off_bits() + 1 + self.set_bits() + 1 {
            return Err(format!("{} address bits leave no tag bits", self.addr.addr_bits));
        }
        if 1 + self.addr.lod_bits() + self.addr.tag_bits > 32 {
            return Err("the ALU tag {contour, lod, id} must fit 32 bits".into());
        }
        Ok(())
    }
}

/// Counters of a run (section 13.5).
#[derive(Clone, Debug, Default, Serialize)]
pub struct PipeStats {
    pub cycles: u64,
    pub fragments_in: u64,
    pub fragments: u64,
    pub refs_by_level: [u64; 2],
    pub hits_by_level: [u64; 2],
    pub cold: u64,
    pub capacity: u64,
    pub conflict: u64,
    pub bytes_filled: u64,
    pub mem_busy_cycles: u64,
    pub stall_mem_queue: u64,
    pub stall_victim: u64,
    pub stall_second_miss: u64,
    pub stall_fifo_full: u64,
    pub head_waiting_fill: u64,
    pub fetch_backpressure: u64,
    /// Extra fetch rounds of heads whose slots collide in a bank (linear layout).
    pub fetch_bank_conflicts: u64,
}

#[derive(Clone, Debug)]
struct Entry {
    tag: u64,
    valid: bool,
    filled: bool,
    refs: u32,
    /// The line was allocated by a Morton-layout fragment: its fills use the Morton bank
    /// function (section 13.1) and TC1 texel positions (13.8).
    morton: bool,
    /// Texels by line offset (the banks hold them at `bank_of(offset, morton, t)`).
    data: Box<[Rgbt]>,
}

#[derive(Clone, Debug)]
struct SetState {
    /// LRU: age per way, 0 = most recent.
    age: Vec<u32>,
    /// FIFO: next way to replace.
    ptr: usize,
    /// PLRU: heap-indexed nodes 1..ways-1; `true` = go right.
    tree: Vec<bool>,
}

/// Per-slot facts of the tag stage's fragment, fixed while it waits.
#[derive(Clone, Copy, Debug, Default)]
struct Slot {
    active: bool,
    leader: usize,
    line: u64,
    /// Set index over both halves: `half * SETS + set`.
    hs: usize,
    tag: u64,
    off: u32,
}

#[derive(Clone, Debug)]
struct TagStage {
    a: AddrOut,
    id: u32,
    slots: [Slot; 8],
    res: [bool; 8],
    way: [usize; 8],
}

#[derive(Clone, Copy, Debug)]
struct FifoEntry {
    /// (hs, way, offset) per slot.
    loc: [(usize, usize, u32); 8],
    active: u8,
    leader: u8,
    weights: Weights,
    tag: u32,
    /// The fragment's plane has the Morton layout (its bank function).
    morton: bool,
}

/// The fetch register and the round state (section 13.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Fetch {
    valid: bool,
    half: [u8; 8],
    bank: [u8; 8],
    active: u8,
    /// Slot k's texel is in the bank output registers (else in `hold`).
    fresh: u8,
    weights: Weights,
    tag: u32,
    /// A head with bank conflicts is between its rounds.
    busy: bool,
}

/// One round of the fetch for the FIFO head (section 13.4): the slots still pending,
/// the ones this round serves, and each bank's entry `(hs, way, offset >> 2)`.
struct Round {
    pending: u8,
    served: u8,
    addr: [[Option<(usize, usize, u32)>; 4]; 2],
}

/// Inputs of one cycle (ports of section 13.5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PipeIn {
    pub cfg_valid: bool,
    pub cfg_addr: u32,
    pub cfg_data: u32,
    pub in_valid: bool,
    pub frag: Fragment,
    pub out_ready: bool,
    pub mem: MemIn,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PipeOut {
    pub in_ready: bool,
    pub out_valid: bool,
    pub out_rgbt: [u32; 4],
    pub out_id: u32,
    pub mem_req_valid: bool,
    pub mem_req_line: u64,
    pub mem_req_id: u32,
    /// The cache takes the memory's beat this cycle (low while it decodes a TC1 beat).
    pub mem_rsp_ready: bool,
}

/// Everything decided combinationally in a cycle, from registers and inputs.
struct Comb {
    out: PipeOut,
    c_in: ContourIn,
    t_in: TrilinearIn,
    ag_in: AddrGenIn,
    hit: [Option<usize>; 8],
    miss: Option<usize>,
    victim: Option<usize>,
    alloc: bool,
    done: bool,
    push: bool,
    /// The round that goes this cycle (head ready, fetch register free) is the head's last.
    last: bool,
    round: Option<Round>,
    fetch_free: bool,
    head_ready: bool,
}

/// Bank of a texel offset within its line (section 13.1): `{o1 ^ o[t], o0}` (`o[t]`: the
/// parity of the texel's row in a tile of `2^t` texels a side) in the tiled and linear
/// layouts, `{o1, o0}` in the Morton layout.
pub fn bank_of(off: u32, morton: bool, t: u32) -> u32 {
    (((off >> 1) ^ (off >> t & !morton as u32)) & 1) << 1 | (off & 1)
}

/// The line offset whose texel bank `bank` holds at the bank entry of offset `off`, in a
/// line filled with the given layout's bank function (a fragment reading a line filled
/// under the other layout reads what the banks hold, as the RTL does).
fn stored_offset(off: u32, bank: u32, line_morton: bool, t: u32) -> usize {
    let j = off & !3;
    (0..4).map(|i| j + i).find(|&o| bank_of(o, line_morton, t) == bank).expect("four banks") as usize
}

/// The whole pipeline.
pub struct PipeUnit {
    cfg: PipeConfig,
    ag: AddrGenUnit,
    entries: Vec<Entry>,
    sets: Vec<SetState>,
    tag_stage: Option<TagStage>,
    fifo: VecDeque<FifoEntry>,
    beat: u64,
    /// TC1 decoder (section 13.8): pseudo-beats left to write from `dec_buf`, the next
    /// pseudo-beat, the beat's 16 bytes and the entry they fill.
    dec_cnt: u32,
    dec_pb: u32,
    dec_buf: [u8; 16],
    dec_id: usize,
    /// Bank output registers, `[half][bank]`.
    bank_q: [[Rgbt; 4]; 2],
    fetch: Fetch,
    /// Slots served by the rounds so far (`srv_q`) and the texels of earlier rounds.
    srv: u8,
    hold: [Rgbt; 8],
    tri: TrilinearUnit,
    con: ContourUnit,
    shadow: StackDistance,
    pub stats: PipeStats,
}

impl PipeUnit {
    pub fn new(cfg: PipeConfig) -> Result<PipeUnit, String> {
        cfg.validate()?;
        let ways = cfg.cache.ways;
        let n_sets = 2 * cfg.cache.sets();
        let n = cfg.addr.line_texels() as usize;
        let entry = Entry { tag: 0, valid: false, filled: false, refs: 0, morton: false, data: vec![[0; 4]; n].into() };
        let set = SetState { age: (0..ways as u32).collect(), ptr: 0, tree: vec![false; ways] };
        Ok(PipeUnit {
            cfg,
            ag: AddrGenUnit::new(cfg.addr),
            entries: vec![entry; n_sets * ways],
            sets: vec![set; n_sets],
            tag_stage: None,
            fifo: VecDeque::with_capacity(cfg.fifo_depth),
            beat: 0,
            dec_cnt: 0,
            dec_pb: 0,
            dec_buf: [0; 16],
            dec_id: 0,
            bank_q: [[[0; 4]; 4]; 2],
            fetch: Fetch::default(),
            srv: 0,
            hold: [[0; 4]; 8],
            tri: TrilinearUnit::new(cfg.alu()),
            con: ContourUnit::new(cfg.contour()),
            shadow: StackDistance::new(),
            stats: PipeStats::default(),
        })
    }

    pub fn config(&self) -> &PipeConfig {
        &self.cfg
    }

    /// Writes a plane straight into the address generator's table (what 33 writes on the
    /// configuration port do).
    pub fn load_plane(&mut self, plane: usize, p: &PlaneState) {
        self.ag.load_plane(plane, p);
    }

    fn ways(&self) -> usize {
        self.cfg.cache.ways
    }

    fn slots_of(&self, a: &AddrOut) -> [Slot; 8] {
        let set_bits = self.cfg.set_bits();
        let sets = 1usize << set_bits;
        let mut s = [Slot::default(); 8];
        for k in 0..8 {
            let level = if k < 4 { a.fine } else { a.coarse };
            let line = a.addr[k] as u64 >> self.cfg.off_bits();
            let half = (level & 1) as usize;
            s[k] = Slot {
                active: k < 4 || a.gamma != 0,
                leader: k,
                line,
                hs: half * sets + (line as usize & (sets - 1)),
                tag: line >> set_bits,
                off: a.addr[k] & ((1 << self.cfg.off_bits()) - 1),
            };
            if s[k].active {
                if let Some(j) = (0..k).find(|&j| s[j].active && s[j].line == line && s[j].hs == s[k].hs) {
                    s[k].leader = j;
                }
            }
        }
        s
    }

    fn victim(&self, hs: usize, hit_ways: u32) -> Option<usize> {
        let ways = self.ways();
        let e = &self.entries[hs * ways..(hs + 1) * ways];
        if let Some(w) = e.iter().position(|x| !x.valid) {
            return Some(w);
        }
        let ok = |w: usize| e[w].refs == 0 && hit_ways & (1 << w) == 0;
        let st = &self.sets[hs];
        match self.cfg.cache.policy {
            Policy::Lru => (0..ways).filter(|&w| ok(w)).max_by_key(|&w| st.age[w]),
            Policy::Fifo => (0..ways).map(|k| (st.ptr + k) % ways).find(|&w| ok(w)),
            Policy::Plru => {
                let (mut node, mut lo, mut hi) = (1usize, 0usize, ways);
                while hi - lo > 1 {
                    let mid = (lo + hi) / 2;
                    let right = st.tree[node];
                    node = node * 2 + right as usize;
                    if right {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                if ok(lo) {
                    Some(lo)
                } else {
                    (0..ways).find(|&w| ok(w))
                }
            }
        }
    }

    fn touch(&mut self, hs: usize, way: usize) {
        let ways = self.ways();
        let st = &mut self.sets[hs];
        match self.cfg.cache.policy {
            Policy::Lru => {
                let a = st.age[way];
                for x in st.age.iter_mut() {
                    if *x < a {
                        *x += 1;
                    }
                }
                st.age[way] = 0;
            }
            Policy::Fifo => {}
            Policy::Plru => {
                let (mut node, mut lo, mut hi) = (1usize, 0usize, ways);
                while hi - lo > 1 {
                    let mid = (lo + hi) / 2;
                    let right = way >= mid;
                    st.tree[node] = !right;
                    node = node * 2 + right as usize;
                    if right {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
            }
        }
    }

    /// The next fetch round of the FIFO head.
    fn round(&self) -> Option<Round> {
        let h = self.fifo.front()?;
        let sets = self.cfg.cache.sets();
        let pending = h.active & !if self.fetch.busy { self.srv } else { 0 };
        let mut r = Round { pending, served: 0, addr: [[None; 4]; 2] };
        let key = |k: usize| {
            let (hs, way, off) = h.loc[k];
            (hs / sets, bank_of(off, h.morton, self.cfg.addr.tile_bits) as usize, (hs, way, off >> 2))
        };
        for k in 0..8 {
            if pending & (1 << k) != 0 {
                let (half, b, e) = key(k);
                let a = r.addr[half][b].get_or_insert(e);
                if *a == e {
                    r.served |= 1 << k;
                }
            }
        }
        Some(r)
    }

    fn head_ready(&self) -> bool {
        let ways = self.ways();
        self.fifo.front().is_some_and(|h| {
            (0..8).all(|k| h.leader & (1 << k) == 0 || self.entries[h.loc[k].0 * ways + h.loc[k].1].filled)
        })
    }

    fn comb(&self, i: &PipeIn) -> Comb {
        let ways = self.ways();
        let tb = self.cfg.addr.tag_bits;
        let lb = self.cfg.addr.lod_bits();
        // Back to front: contour, ALU, fetch register.
        let c_probe = self.con.eval(&ContourIn { out_ready: i.out_ready, ..Default::default() });
        let t_probe = self.tri.eval(&TrilinearIn { out_ready: c_probe.in_ready, ..Default::default() });
        let c_in = ContourIn {
            in_valid: t_probe.out_valid,
            txn: ContourTxn {
                rgbt: t_probe.rgbt,
                t_ext: t_probe.t_ext,
                lod: (t_probe.tag >> tb) & ((1 << lb) - 1),
                contour: (t_probe.tag >> (tb + lb)) & 1 == 1,
                tag: t_probe.tag & ((1 << tb) - 1),
            },
            out_ready: i.out_ready,
        };
        let c_out = self.con.eval(&c_in);
        let f = &self.fetch;
        let mut texels = [[[0u32; 4]; 4]; 2];
        for k in 0..8 {
            if f.active & (1 << k) != 0 {
                let t = if f.fresh & (1 << k) != 0 {
                    self.bank_q[f.half[k] as usize][f.bank[k] as usize]
                } else {
                    self.hold[k]
                };
                texels[k / 4][k % 4] = t.map(u32::from);
            }
        }
        let t_in = TrilinearIn {
            in_valid: f.valid,
            txn: TrilinearTxn { texels, weights: f.weights, tag: f.tag },
            out_ready: c_probe.in_ready,
        };
        let fetch_free = !f.valid || t_probe.in_ready;
        let head_ready = self.head_ready();
        let go = head_ready && fetch_free;
        let round = if go { self.round() } else { None };
        let last = round.as_ref().is_some_and(|r| r.pending & !r.served == 0);

        // Tag stage.
        let mut hit = [None; 8];
        let mut miss = None;
        let mut victim = None;
        let mut done = false;
        if let Some(t) = &self.tag_stage {
            for k in 0..8 {
                let s = &t.slots[k];
                if !s.active || s.leader != k || t.res[k] {
                    continue;
                }
                let e = &self.entries[s.hs * ways..(s.hs + 1) * ways];
                hit[k] = e.iter().position(|x| x.valid && x.tag == s.tag);
                if hit[k].is_none() && miss.is_none() {
                    miss = Some(k);
                }
            }
            if let Some(m) = miss {
                let hs = t.slots[m].hs;
                let hit_ways =
                    (0..8).filter(|&k| t.slots[k].hs == hs).filter_map(|k| hit[k]).fold(0u32, |acc, w| acc | 1 << w);
                victim = self.victim(hs, hit_ways);
            }
        }
        let req_valid = victim.is_some();
        let alloc = req_valid && i.mem.req_ready;
        if let Some(t) = &self.tag_stage {
            done = (0..8).all(|k| {
                let s = &t.slots[k];
                !s.active || s.leader != k || t.res[k] || hit[k].is_some() || (alloc && miss == Some(k))
            });
        }
        let push = done && self.fifo.len() < self.cfg.fifo_depth;
        let free = self.tag_stage.is_none() || push;
        let ag_in = AddrGenIn {
            cfg_valid: i.cfg_valid,
            cfg_addr: i.cfg_addr,
            cfg_data: i.cfg_data,
            in_valid: i.in_valid,
            frag: i.frag,
            out_ready: free,
        };
        let ag_out = self.ag.eval(&ag_in);
        let (mem_req_line, mem_req_id) = match (&self.tag_stage, miss, victim) {
            (Some(t), Some(m), Some(w)) => (t.slots[m].line, (t.slots[m].hs * ways + w) as u32),
            _ => (0, 0),
        };
        let out = PipeOut {
            in_ready: ag_out.in_ready,
            out_valid: c_out.out_valid,
            out_rgbt: c_out.rgbt,
            out_id: c_out.tag,
            mem_req_valid: req_valid,
            mem_req_line,
            mem_req_id,
            mem_rsp_ready: self.dec_cnt == 0,
        };
        Comb { out, c_in, t_in, ag_in, hit, miss, victim, alloc, done, push, last, round, fetch_free, head_ready }
    }

    /// One cycle: the outputs settled for `i`, then the clock edge.
    pub fn step(&mut self, i: &PipeIn) -> PipeOut {
        let c = self.comb(i);
        self.apply(i, &c);
        c.out
    }

    fn apply(&mut self, i: &PipeIn, c: &Comb) {
        let ways = self.ways();
        let st = &mut self.stats;
        st.cycles += 1;
        st.fragments += (c.out.out_valid && i.out_ready) as u64;
        st.fragments_in += (i.in_valid && c.out.in_ready) as u64;
        if self.fifo.front().is_some() && !c.head_ready {
            st.head_waiting_fill += 1;
        } else if c.head_ready && !c.fetch_free {
            st.fetch_backpressure += 1;
        }
        if c.miss.is_some() {
            if c.victim.is_none() {
                st.stall_victim += 1;
            } else if !i.mem.req_ready {
                st.stall_mem_queue += 1;
            } else if !c.done {
                st.stall_second_miss += 1;
            }
        }
        if c.done && !c.push {
            st.stall_fifo_full += 1;
        }

        self.con.tick(&c.c_in);
        self.tri.tick(&c.t_in);

        // Fetch rounds: bank reads, fetch register, reference counts (section 13.4).
        if c.fetch_free {
            let mut f = Fetch::default();
            if let Some(r) = &c.round {
                let h = *self.fifo.front().expect("head");
                // The previous round's texels move to the hold registers.
                if self.fetch.busy {
                    for k in 0..8 {
                        if self.fetch.fresh & (1 << k) != 0 {
                            self.hold[k] = self.bank_q[self.fetch.half[k] as usize][self.fetch.bank[k] as usize];
                        }
                    }
                }
                for (half, banks) in r.addr.iter().enumerate() {
                    for (b, a) in banks.iter().enumerate() {
                        self.bank_q[half][b] = match *a {
                            Some((hs, way, j)) => {
                                let e = &self.entries[hs * ways + way];
                                e.data[stored_offset(j << 2, b as u32, e.morton, self.cfg.addr.tile_bits)]
                            }
                            // Banks no pending slot addresses read entry 0 of their half.
                            None => self.bank_entry0(half, b),
                        };
                    }
                }
                for k in 0..8 {
                    let (hs, _, off) = h.loc[k];
                    f.half[k] = (hs / self.cfg.cache.sets()) as u8;
                    f.bank[k] = bank_of(off, h.morton, self.cfg.addr.tile_bits) as u8;
                }
                f.fresh = r.served;
                self.srv = if self.fetch.busy { self.srv } else { 0 } | r.served;
                if c.last {
                    self.fifo.pop_front();
                    for k in 0..8 {
                        let (hs, way, _) = h.loc[k];
                        if h.leader & (1 << k) != 0 {
                            self.entries[hs * ways + way].refs -= 1;
                        }
                    }
                    f.valid = true;
                    f.active = h.active;
                    f.weights = h.weights;
                    f.tag = h.tag;
                } else {
                    f.busy = true;
                    self.stats.fetch_bank_conflicts += 1;
                }
            }
            self.fetch = f;
        }

        // Tag stage: hits and the allocation, replacement in slot order.
        if let Some(mut t) = self.tag_stage.take() {
            for k in 0..8 {
                let s = t.slots[k];
                let way = match (c.hit[k], c.alloc && c.miss == Some(k)) {
                    (Some(w), _) => {
                        self.stats.hits_by_level[(k >= 4) as usize] += 1;
                        self.shadow.access(s.line);
                        w
                    }
                    (None, true) => {
                        let w = c.victim.expect("victim");
                        let e = &mut self.entries[s.hs * ways + w];
                        if e.valid && self.cfg.cache.policy == Policy::Fifo {
                            self.sets[s.hs].ptr = (w + 1) % ways;
                        }
                        e.tag = s.tag;
                        e.valid = true;
                        e.filled = false;
                        e.morton = t.a.layout == Layout::Morton;
                        match self.shadow.access(s.line) {
                            None => self.stats.cold += 1,
                            Some(d) if d >= self.cfg.cache.lines() => self.stats.capacity += 1,
                            Some(_) => self.stats.conflict += 1,
                        }
                        w
                    }
                    _ => continue,
                };
                self.stats.refs_by_level[(k >= 4) as usize] += 1;
                self.entries[s.hs * ways + way].refs += 1;
                self.touch(s.hs, way);
                t.res[k] = true;
                t.way[k] = way;
            }
            if c.push {
                let sets = self.cfg.cache.sets();
                let a = &t.a;
                let mut e = FifoEntry {
                    loc: [(0, 0, 0); 8],
                    active: 0,
                    leader: 0,
                    weights: Weights {
                        alpha_f: a.alpha_f,
                        beta_f: a.beta_f,
                        alpha_c: a.alpha_c,
                        beta_c: a.beta_c,
                        gamma: a.gamma,
                    },
                    tag: t.id
                        | a.lod << self.cfg.addr.tag_bits
                        | (a.contour as u32) << (self.cfg.addr.tag_bits + self.cfg.addr.lod_bits()),
                    morton: a.layout == Layout::Morton,
                };
                for k in 0..8 {
                    let s = &t.slots[k];
                    e.loc[k] = (s.hs, t.way[s.leader], s.off);
                    e.active |= (s.active as u8) << k;
                    e.leader |= (s.active && s.leader == k) as u8 * (1 << k);
                }
                debug_assert!(e.loc.iter().all(|l| l.0 < 2 * sets));
                self.fifo.push_back(e);
            } else {
                self.tag_stage = Some(t);
            }
        }
        if self.tag_stage.is_none() {
            let o = self.ag.eval(&c.ag_in);
            if o.out_valid {
                let slots = self.slots_of(&o.out);
                self.tag_stage = Some(TagStage { a: o.out, id: o.tag, slots, res: [false; 8], way: [0; 8] });
            }
        }
        self.ag.tick(&c.ag_in);

        // Fills: a plain beat writes its four texels; a TC1 beat is held in the decoder,
        // which writes one pseudo-beat of four decoded texels per cycle (section 13.8).
        let n_entries = 2 * self.cfg.cache.sets() * ways;
        if self.dec_cnt > 0 {
            let pb = self.dec_pb as usize;
            let e = &mut self.entries[self.dec_id];
            for i in 0..4 {
                let o = 4 * pb + i;
                // The texel's place in the 8x8 square: block bx = tx >> 2 (by = ty >> 2 is
                // the beat), position (tx & 3, ty & 3) inside it.
                let sq = tex_texture::tc1::line_position(o, e.morton);
                let (tx, ty) = (sq % 8, sq / 8);
                let bx = tx >> 2;
                let blk = &self.dec_buf[8 * bx..8 * bx + 8];
                e.data[o] = tex_texture::tc1::decode_texel(blk, tx & 3, ty & 3);
            }
            if pb == 15 {
                e.filled = true;
            }
            self.dec_pb += 1;
            self.dec_cnt -= 1;
        }
        let m = &i.mem;
        if m.rsp_valid && c.out.mem_rsp_ready {
            self.stats.bytes_filled += mem::BEAT_BYTES;
            let id = m.rsp_id as usize % n_entries;
            if m.rsp_tc1 && self.cfg.tc1() {
                for (k, t) in m.rsp_data.iter().enumerate() {
                    self.dec_buf[4 * k..4 * k + 4].copy_from_slice(t);
                }
                self.dec_cnt = 8;
                self.dec_pb = 8 * (self.beat as u32 & 1);
                self.dec_id = id;
            } else {
                let e = &mut self.entries[id];
                for (k, t) in m.rsp_data.iter().enumerate() {
                    e.data[(self.beat * 4) as usize + k] = *t;
                }
                if m.rsp_last {
                    e.filled = true;
                }
            }
            self.beat = if m.rsp_last { 0 } else { (self.beat + 1) % self.cfg.beats() };
        }
    }

    /// Entry 0 of a bank (set 0, way 0, texels 0..3 of the bank): what a bank no slot
    /// addresses reads.
    fn bank_entry0(&self, half: usize, bank: usize) -> Rgbt {
        let e = &self.entries[half * self.cfg.cache.sets() * self.ways()];
        e.data[stored_offset(0, bank as u32, e.morton, self.cfg.addr.tile_bits)]
    }
}

/// Runs a whole fragment stream with every plane preloaded, the memory model on the
/// memory port and the output always ready; returns the colours in fragment order and
/// the counters.
pub fn run(
    cfg: PipeConfig,
    scene: &tex_addr_gen::driver::ProgrammedScene,
    frags: &[Fragment],
    mut progress: impl FnMut(u64),
) -> Result<(Vec<[u32; 4]>, PipeStats), String> {
    let planes: Vec<PlaneState> = scene.planes.iter().map(|p| p.state.clone()).collect();
    let mut p = PipeUnit::new(cfg)?;
    for (k, pl) in planes.iter().enumerate() {
        p.load_plane(k, pl);
    }
    let mut mem =
        Memory::new(cfg.mem, std::sync::Arc::from(scene.memory.as_slice()), std::sync::Arc::new(scene.tc1.clone()))
            .with_line_texels(cfg.addr.line_texels());
    let mut out = vec![[0u32; 4]; frags.len()];
    let mut got = 0usize;
    let mut next = 0usize;
    let limit = 1000 + frags.len() as u64 * (cfg.mem.latency + cfg.mem.jitter + 64) * 8;
    let mask = (1u64 << cfg.addr.tag_bits) - 1;
    while got < frags.len() {
        let offer = frags.get(next).map(|f| Fragment { tag: (next as u64 & mask) as u32, ..*f });
        let i = PipeIn {
            in_valid: offer.is_some(),
            frag: offer.unwrap_or_default(),
            out_ready: true,
            mem: mem.inputs(),
            ..Default::default()
        };
        let o = p.step(&i);
        if o.in_ready && offer.is_some() {
            next += 1;
        }
        mem.tick(o.mem_req_valid.then_some((o.mem_req_line, o.mem_req_id)), o.mem_rsp_ready);
        if o.out_valid {
            // Outputs come in order: the id is the fragment's index modulo 2^TAG_BITS.
            debug_assert_eq!(o.out_id as u64, got as u64 & mask);
            out[got] = o.out_rgbt;
            got += 1;
            if got.is_multiple_of(65536) {
                progress(got as u64);
            }
        }
        if p.stats.cycles > limit {
            return Err(format!(
                "pipeline made no progress: {} of {} fragments after {} cycles",
                got,
                frags.len(),
                p.stats.cycles
            ));
        }
    }
    p.stats.mem_busy_cycles = mem.busy_cycles;
    Ok((out, p.stats))
}

#[cfg(test)]
mod tests;
