//! The timed texel cache, `rtl/tex_cache.v` seen from its ports (docs/ARCHITECTURE.md
//! sections 13.1 - 13.3): the tag stage, the cache state (tags, valid and filled bits, reference
//! counts, replacement state), the fragment FIFO, the memory port with its fill path and
//! TC1 decoder, and the eight data banks with their output registers.
//!
//! The model keeps the RTL's structure where it is visible at a port or in a register:
//! the banks are eight memories written beat by beat with the RTL's bank function, so a
//! bank read at any address returns what the RTL's would, stale data included. What the
//! RTL reads from storage without reset (a FIFO slot or a bank entry never written) is X;
//! [`tex_sim::Unit::output_care`] marks those bits, and neither the co-simulation nor the
//! testbench compares them.

// Slot loops index several per-slot arrays by the hardware slot number k, as the RTL does.
#![allow(clippy::needless_range_loop)]

use crate::assoc::Policy;
use crate::mem::{self, MemConfig, MemIn, Memory};
use crate::{LruShadow, Reuse};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::sync::Arc;
use tex_addr_gen::{AddrOut, Layout};
use tex_sim::{Bits, PortDef, SplitMix64, Stimulus, Unit};
use tex_texture::Rgbt;

/// The parameters of `rtl/tex_cache.v`, in the model's units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CacheUnitConfig {
    pub addr_bits: u32,
    pub weight_bits: u32,
    pub lod_int_bits: u32,
    pub lod_frac_bits: u32,
    /// Bits of the fragment id (the address generator's tag).
    pub tag_bits: u32,
    /// Sets per half (log2).
    pub set_bits: u32,
    pub ways: usize,
    pub policy: Policy,
    pub fifo_depth: usize,
    /// Lines are tiles of `2^tile_bits` texels a side.
    pub tile_bits: u32,
}

impl Default for CacheUnitConfig {
    /// The RTL's default parameters, with a FIFO short enough to fill up in random traffic.
    fn default() -> Self {
        CacheUnitConfig {
            addr_bits: 32,
            weight_bits: 9,
            lod_int_bits: 5,
            lod_frac_bits: 10,
            tag_bits: 16,
            set_bits: 3,
            ways: 4,
            policy: Policy::Lru,
            fifo_depth: 16,
            tile_bits: 3,
        }
    }
}

/// `ceil(log2(n))`, as Verilog's `$clog2`.
pub fn clog2(n: u64) -> u32 {
    if n <= 1 {
        0
    } else {
        64 - (n - 1).leading_zeros()
    }
}

impl CacheUnitConfig {
    pub fn sets(&self) -> usize {
        1 << self.set_bits
    }
    pub fn way_bits(&self) -> u32 {
        self.ways.trailing_zeros()
    }
    /// Bits of a cache entry id, `{half, set, way}`.
    pub fn id_bits(&self) -> u32 {
        1 + self.set_bits + self.way_bits()
    }
    /// Offset bits of a texel in its line.
    pub fn off_bits(&self) -> u32 {
        2 * self.tile_bits
    }
    pub fn line_bits(&self) -> u32 {
        self.addr_bits - self.off_bits()
    }
    /// Bits of a line's tag.
    pub fn tag_width(&self) -> u32 {
        self.line_bits() - self.set_bits
    }
    /// Bits of the beat counter: `2^(off_bits - 2)` beats a line.
    pub fn beat_bits(&self) -> u32 {
        self.off_bits() - 2
    }
    /// Bits of a bank address `{set, way, offset >> 2}`.
    pub fn bank_addr_bits(&self) -> u32 {
        self.set_bits + self.way_bits() + self.beat_bits()
    }
    pub fn lod_bits(&self) -> u32 {
        self.lod_int_bits + self.lod_frac_bits
    }
    /// Bits of the ALU tag `{contour, lod, id}` the FIFO carries.
    pub fn alu_tag_bits(&self) -> u32 {
        1 + self.lod_bits() + self.tag_bits
    }
    /// Cache entries (lines) over both halves.
    pub fn entries(&self) -> usize {
        2 * self.sets() * self.ways
    }
    pub fn line_texels(&self) -> u64 {
        1 << self.off_bits()
    }
    pub fn beats(&self) -> u64 {
        self.line_texels() / mem::BEAT_TEXELS
    }
    /// The TC1 decoder exists with 8x8-texel lines only (section 13.8).
    pub fn tc1(&self) -> bool {
        self.tile_bits == 3
    }
    pub fn ref_bits(&self) -> u32 {
        clog2(self.fifo_depth as u64 + 2)
    }
    pub fn count_bits(&self) -> u32 {
        clog2(self.fifo_depth as u64 + 1)
    }
    pub fn ptr_bits(&self) -> u32 {
        clog2(self.fifo_depth as u64)
    }

    /// The parameter constraints of `rtl/tex_cache.v`.
    pub fn validate(&self) -> Result<(), String> {
        if self.ways < 2 || !self.ways.is_power_of_two() || self.ways > 16 {
            return Err(format!("{} ways: the cache needs a power of two from 2 to 16", self.ways));
        }
        if !(1..=10).contains(&self.set_bits) {
            return Err(format!("{} sets per half: the cache needs 2 to 1024", 1u64 << self.set_bits.min(63)));
        }
        if self.fifo_depth < 2 || !self.fifo_depth.is_power_of_two() || self.fifo_depth > 1 << 12 {
            return Err(format!("fifo_depth {}: must be a power of two from 2 to 4096", self.fifo_depth));
        }
        if !(2..=4).contains(&self.tile_bits) {
            return Err(format!("tile_bits {}: lines are tiles of 4, 8 or 16 texels a side", self.tile_bits));
        }
        if self.addr_bits > 32 || self.addr_bits < self.off_bits() + self.set_bits + 1 {
            return Err(format!(
                "{} address bits: need {} to 32 (a tag of at least one bit)",
                self.addr_bits,
                self.off_bits() + self.set_bits + 1
            ));
        }
        for (name, v) in [
            ("weight_bits", self.weight_bits),
            ("lod_int_bits", self.lod_int_bits),
            ("lod_frac_bits", self.lod_frac_bits),
        ] {
            if !(1..=16).contains(&v) {
                return Err(format!("{name} {v}: must be 1 to 16"));
            }
        }
        // The pipeline gives the cache {classify, id} (docs 15.9): one bit over its own.
        if !(1..=24).contains(&self.tag_bits) {
            return Err(format!("tag_bits {}: must be 1 to 24", self.tag_bits));
        }
        if self.alu_tag_bits() > 32 {
            return Err("the ALU tag {contour, lod, id} must fit 32 bits".into());
        }
        Ok(())
    }
}

/// What the cache's counters saw (section 13.5).
#[derive(Clone, Debug, Default, Serialize)]
pub struct CacheStats {
    pub refs_by_level: [u64; 2],
    pub hits_by_level: [u64; 2],
    pub cold: u64,
    pub capacity: u64,
    pub conflict: u64,
    pub bytes_filled: u64,
    pub stall_mem_queue: u64,
    pub stall_victim: u64,
    pub stall_second_miss: u64,
    pub stall_fifo_full: u64,
    pub head_waiting_fill: u64,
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
    /// The shadow's node of the line when it was last referenced here: a guess that saves
    /// the shadow its hash look-up (`LruShadow::access_hinted`). Not a register of the RTL.
    shadow: u32,
}

#[derive(Clone, Debug)]
struct SetState {
    /// LRU: age per way, 0 = most recent; the ways beyond the cache's hold 255, older
    /// than any, so an update may run over all 16 (one vector compare and add).
    age: [u8; 16],
    /// FIFO: next way to replace.
    ptr: usize,
    /// PLRU: heap-indexed nodes 1..ways-1; `true` = go right.
    tree: Vec<bool>,
}

/// The tag stage's fragment. Its address generator outputs are `ts_data` (the stage's
/// data registers); what goes into the FIFO is formed when it loads, but for the entry
/// ids, which wait for the ways (the entry's `head.active` and `leader` are the stage's
/// active slots and leaders). Per slot, in arrays: the line, the set index over both
/// halves (`half * SETS + set`; the tag is the line above the set bits), the leader (the
/// first active slot of the same line and set), whether it is resolved (bit k), its way.
#[derive(Clone, Debug, Default)]
struct TagStage {
    entry: FifoEntry,
    line: [u32; 8],
    hs: [u32; 8],
    leader: [u8; 8],
    res: u8,
    way: [u8; 8],
}

/// One fragment in the FIFO: what `head_*_o` show while it is the head.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Head {
    /// Entry id `{half, set, way}` per slot (a non-leader carries its leader's way).
    pub id: [u32; 8],
    /// Texel offset in the line per slot.
    pub off: [u32; 8],
    pub active: u8,
    pub alpha_f: u32,
    pub beta_f: u32,
    pub alpha_c: u32,
    pub beta_c: u32,
    pub gamma: u32,
    /// The ALU tag `{contour, lod, id}`.
    pub tag: u32,
    /// The fragment's plane has the Morton layout (its bank function).
    pub morton: bool,
}

#[derive(Clone, Copy, Debug, Default)]
struct FifoEntry {
    head: Head,
    leader: u8,
}

/// Inputs of one cycle: the address generator's outputs, the memory's, and the fetch's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheIn {
    pub in_valid: bool,
    /// The address generator's outputs (`addr_i` .. `layout_i`).
    pub frag: AddrOut,
    /// The fragment id (`id_i`).
    pub id: u32,
    pub mem: MemIn,
    pub pop: bool,
    pub rd_en: bool,
    /// Bank address per bank `h * 4 + b`.
    pub rd_addr: [u32; 8],
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheOut {
    pub in_ready: bool,
    pub mem_req_valid: bool,
    pub mem_req_line: u64,
    pub mem_req_id: u32,
    /// The cache takes the memory's beat this cycle (low while it decodes a TC1 beat).
    pub mem_rsp_ready: bool,
    pub head_valid: bool,
    pub head_ready: bool,
    /// The FIFO head (meaningful while `head_valid`).
    pub head: Head,
    /// Bank output registers, bank `h * 4 + b`.
    pub bank_data: [Rgbt; 8],
}

/// A cycle of the cache settled: its decisions and its outputs ([`CacheUnit::settle`]).
#[derive(Default)]
pub struct CacheSettled {
    c: TagComb,
    pub out: CacheOut,
}

/// What the tag stage decides combinationally in a cycle.
#[derive(Clone, Copy, Debug, Default)]
struct TagComb {
    /// Per slot, the hit way; the first missing slot; the victim way. Bytes, not `usize`:
    /// the decisions are kept from cycle to cycle while a fragment waits.
    hit: [u8; 8],
    /// The slots that hit (`hit[k]` is meaningful only for these).
    hits: u8,
    miss: Option<u8>,
    victim: Option<u8>,
    alloc: bool,
    done: bool,
    push: bool,
}

/// Bank of a texel offset within its line (section 13.1): `{o1 ^ o[t], o0}` (`o[t]`: the
/// parity of the texel's row in a tile of `2^t` texels a side) in the tiled and linear
/// layouts, `{o1, o0}` in the Morton layout.
pub fn bank_of(off: u32, morton: bool, t: u32) -> u32 {
    (((off >> 1) ^ (off >> t & !morton as u32)) & 1) << 1 | (off & 1)
}

/// A pushed entry's ids, `{set, way}` of each slot's leader: `hs[k] << way_bits | way[leader[k]]`,
/// the ways picked by one byte shuffle.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn ids_avx2(t: &TagStage, way_bits: u32, id: &mut [u32; 8]) {
    use std::arch::x86_64::*;
    let way = _mm_loadl_epi64(t.way.as_ptr() as *const __m128i);
    let leader = _mm_and_si128(_mm_loadl_epi64(t.leader.as_ptr() as *const __m128i), _mm_set1_epi8(7));
    let w = _mm256_cvtepu8_epi32(_mm_shuffle_epi8(way, leader));
    let hs = _mm256_loadu_si256(t.hs.as_ptr() as *const __m256i);
    let v = _mm256_or_si256(_mm256_sll_epi32(hs, _mm_cvtsi32_si128(way_bits as i32)), w);
    _mm256_storeu_si256(id.as_mut_ptr() as *mut __m256i, v);
}

/// A bank entry's mark of having been written (`CacheUnit::banks`).
const WRITTEN: u64 = 1 << 32;

/// The timed texel cache.
pub struct CacheUnit {
    cfg: CacheUnitConfig,
    entries: Vec<Entry>,
    sets: Vec<SetState>,
    tag_stage: Option<TagStage>,
    /// The tag stage's data registers: loaded whenever the stage is free, valid or not.
    ts_data: (AddrOut, u32),
    fifo: VecDeque<FifoEntry>,
    /// FIFO pointers (the RTL's `wr_ptr_q`, `rd_ptr_q`; the model's FIFO is `fifo`).
    wr_ptr: u32,
    rd_ptr: u32,
    beat: u64,
    /// TC1 decoder (section 13.8): pseudo-beats left to write from `dec_buf`, the next
    /// pseudo-beat, the beat's 16 bytes and the entry they fill.
    dec_cnt: u32,
    dec_pb: u32,
    dec_buf: [u8; 16],
    /// The palettes of `dec_buf`'s two blocks, formed once when the beat arrives (the
    /// decoder writes 16 texels of each over eight cycles). Not a register of the RTL.
    dec_pal: [[Rgbt; 4]; 2],
    dec_id: usize,
    /// The eight banks end to end, bank `h * 4 + b`, each `2^bank_addr_bits` entries; 0 (no
    /// `WRITTEN`) = never written since reset (X in the RTL).
    banks: Vec<u64>,
    /// Bank output registers (`X`: read from an entry never written). A bank entry and
    /// an output register hold a texel's four bytes, little-endian, in the low 32 bits
    /// and `WRITTEN` above them (a plain `u64` copy: an `Option<Rgbt>` is five bytes).
    bank_q: [u64; 8],
    /// The fully-associative LRU shadow of the cache's size that splits misses into 3 Cs.
    shadow: LruShadow,
    /// The tag stage's decisions of the last settle and the `mem_req_ready_i` they were
    /// made for, while nothing they depend on has changed: a fragment waiting for a victim
    /// or for the memory queue (most cycles of memory-bound traffic) decides the same
    /// thing every cycle. The clock edge clears it whenever it changes the tag stage, the
    /// tags, the reference counts, the replacement state or the FIFO's length.
    comb_memo: std::cell::Cell<Option<(bool, TagComb)>>,
    /// The masks of the address, weight, LOD fraction and LOD input ports (`masked`),
    /// formed once.
    port_masks: [u32; 4],
    pub stats: CacheStats,
}

impl CacheUnit {
    pub fn new(cfg: CacheUnitConfig) -> Result<CacheUnit, String> {
        cfg.validate()?;
        let ways = cfg.ways;
        let entry = Entry { tag: 0, valid: false, filled: false, refs: 0, morton: false, shadow: u32::MAX };
        let set = SetState {
            age: std::array::from_fn(|w| if w < ways { w as u8 } else { u8::MAX }),
            ptr: 0,
            tree: vec![false; ways],
        };
        let depth = 1usize << cfg.bank_addr_bits();
        Ok(CacheUnit {
            cfg,
            entries: vec![entry; cfg.entries()],
            sets: vec![set; 2 * cfg.sets()],
            tag_stage: None,
            ts_data: Default::default(),
            fifo: VecDeque::with_capacity(cfg.fifo_depth),
            wr_ptr: 0,
            rd_ptr: 0,
            beat: 0,
            dec_cnt: 0,
            dec_pb: 0,
            dec_buf: [0; 16],
            dec_pal: [[[0; 4]; 4]; 2],
            dec_id: 0,
            banks: vec![0; 8 * depth],
            bank_q: [WRITTEN; 8],
            shadow: LruShadow::new(cfg.entries()),
            comb_memo: Default::default(),
            port_masks: [cfg.addr_bits, cfg.weight_bits, cfg.lod_frac_bits, cfg.lod_bits()].map(|w| {
                if w >= 32 {
                    u32::MAX
                } else {
                    (1 << w) - 1
                }
            }),
            stats: CacheStats::default(),
        })
    }

    pub fn config(&self) -> &CacheUnitConfig {
        &self.cfg
    }

    /// Fragments in the FIFO.
    pub fn fifo_len(&self) -> usize {
        self.fifo.len()
    }

    /// Loads the tag stage with `a` (tag `id`), in place: the slots, and the FIFO entry
    /// but for its ids.
    #[inline(always)]
    fn load(cfg: &CacheUnitConfig, a: &AddrOut, id: u32, t: &mut TagStage) {
        let set_bits = cfg.set_bits;
        let sets = 1usize << set_bits;
        let ob = cfg.off_bits();
        let tb = cfg.tag_bits;
        let e = &mut t.entry;
        e.head = Head {
            alpha_f: a.alpha_f,
            beta_f: a.beta_f,
            alpha_c: a.alpha_c,
            beta_c: a.beta_c,
            gamma: a.gamma,
            tag: id | a.lod << tb | (a.contour as u32) << (tb + cfg.lod_bits()),
            morton: a.layout == Layout::Morton,
            ..Default::default()
        };
        // The lines and sets slot by slot into the stage's arrays, then the leaders in slot
        // order (written into the arrays in place: eight slot structs were 60 instructions
        // a load).
        let am = ((1u64 << cfg.addr_bits) - 1) as u32;
        let om = (1u32 << ob) - 1;
        let (hf, hc) = ((a.fine & 1) << set_bits, (a.coarse & 1) << set_bits);
        let (line, hs) = (&mut t.line, &mut t.hs);
        for k in 0..8 {
            line[k] = (a.addr[k] & am) >> ob;
            hs[k] = (if k < 4 { hf } else { hc }) + (line[k] & (sets as u32 - 1));
        }
        // The active slots are the fine quad's and, with gamma != 0, the coarse one's: a
        // prefix of 4 or 8. An inactive slot leads itself and is no leader.
        let n = if a.gamma != 0 { 8 } else { 4 };
        for k in 0..8 {
            t.leader[k] = k as u8;
            e.head.off[k] = a.addr[k] & om;
        }
        e.leader = 1;
        // A slot's line and set in one word: one comparison a pair.
        let key: [u64; 8] = std::array::from_fn(|k| line[k] as u64 | (hs[k] as u64) << 32);
        for k in 1..n {
            match (0..k).find(|&j| key[j] == key[k]) {
                Some(j) => t.leader[k] = j as u8,
                None => e.leader |= 1 << k,
            }
        }
        e.head.active = if n == 8 { 0xff } else { 0x0f };
    }

    #[inline(always)]
    fn victim(&self, hs: usize, hit_ways: u32) -> Option<usize> {
        let ways = self.cfg.ways;
        let e = &self.entries[hs * ways..(hs + 1) * ways];
        if let Some(w) = e.iter().position(|x| !x.valid) {
            return Some(w);
        }
        let ok = |w: usize| e[w].refs == 0 && hit_ways & (1 << w) == 0;
        let st = &self.sets[hs];
        match self.cfg.policy {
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

    #[inline(always)]
    fn touch(cfg: &CacheUnitConfig, st: &mut SetState, way: usize) {
        let ways = cfg.ways;
        match cfg.policy {
            Policy::Lru => {
                let a = st.age[way];
                for x in st.age.iter_mut() {
                    *x += (*x < a) as u8;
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

    /// Every leader's line of the head is filled (start of the cycle).
    #[inline(always)]
    fn head_ready(&self) -> bool {
        self.fifo.front().is_some_and(|h| {
            let mut todo = h.leader;
            while todo != 0 {
                let k = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                if !self.entries[h.head.id[k] as usize].filled {
                    return false;
                }
            }
            true
        })
    }

    #[inline(always)]
    fn tag_comb(&self, mem_req_ready: bool) -> TagComb {
        let ways = self.cfg.ways;
        let mut c = TagComb::default();
        let Some(t) = &self.tag_stage else { return c };
        // The leaders still to resolve (a leader is an active slot that leads itself).
        let open = t.entry.leader & !t.res;
        let mut todo = open;
        while todo != 0 {
            let k = todo.trailing_zeros() as usize;
            todo &= todo - 1;
            let hs = t.hs[k] as usize;
            let tag = (t.line[k] >> self.cfg.set_bits) as u64;
            let e = &self.entries[hs * ways..(hs + 1) * ways];
            match e.iter().position(|x| x.valid && x.tag == tag) {
                Some(w) => {
                    c.hit[k] = w as u8;
                    c.hits |= 1 << k;
                }
                None if c.miss.is_none() => c.miss = Some(k as u8),
                None => {}
            }
        }
        if let Some(m) = c.miss.map(usize::from) {
            let hs = t.hs[m];
            let hit_ways =
                (0..8).filter(|&k| c.hits >> k & 1 != 0 && t.hs[k] == hs).fold(0u32, |acc, k| acc | 1 << c.hit[k]);
            c.victim = self.victim(hs as usize, hit_ways).map(|w| w as u8);
        }
        c.alloc = c.victim.is_some() && mem_req_ready;
        let allocated = match c.miss {
            Some(m) if c.alloc => 1u8 << m,
            _ => 0,
        };
        c.done = open & !(c.hits | allocated) == 0;
        c.push = c.done && self.fifo.len() < self.cfg.fifo_depth;
        c
    }

    /// The outputs for the decisions `c`, written in place (a composing unit's wires).
    #[inline(always)]
    fn outputs_into(&self, c: &TagComb, o: &mut CacheOut) {
        self.outputs_but_fetch_ports_into(c, o);
        self.head_into(&mut o.head);
        self.bank_data_into(&mut o.bank_data);
    }

    /// `bank_data_o`, written in place.
    #[inline(always)]
    fn bank_data_into(&self, bank_data: &mut [Rgbt; 8]) {
        for (d, q) in bank_data.iter_mut().zip(&self.bank_q) {
            *d = (*q as u32).to_le_bytes();
        }
    }

    /// `head_o`, written in place.
    #[inline(always)]
    fn head_into(&self, head: &mut Head) {
        *head = self.fifo.front().map(|e| e.head).unwrap_or_default();
    }

    /// Every output but `head_o` and `bank_data_o`, written in place.
    #[inline(always)]
    fn outputs_but_fetch_ports_into(&self, c: &TagComb, o: &mut CacheOut) {
        let ways = self.cfg.ways;
        (o.mem_req_line, o.mem_req_id) = match (&self.tag_stage, c.miss, c.victim) {
            (Some(t), Some(m), Some(w)) => {
                (t.line[m as usize] as u64, (t.hs[m as usize] as usize * ways + w as usize) as u32)
            }
            _ => (0, 0),
        };
        o.in_ready = self.tag_stage.is_none() || c.push;
        o.mem_req_valid = c.victim.is_some();
        o.mem_rsp_ready = self.dec_cnt == 0;
        o.head_valid = !self.fifo.is_empty();
        o.head_ready = self.head_ready();
    }

    /// The settled outputs for `i`.
    pub fn eval_cache(&self, i: &CacheIn) -> CacheOut {
        self.settle(i.mem.req_ready).out
    }

    /// What the cache decides in a cycle and its outputs: they depend on its registers and,
    /// of its inputs, on `mem_req_ready_i` only (section 13.3), so a composing unit settles
    /// the cache once a cycle and clocks it with [`CacheUnit::tick_settled`].
    pub fn settle(&self, mem_req_ready: bool) -> CacheSettled {
        let mut s = CacheSettled::default();
        self.settle_into(mem_req_ready, &mut s);
        s
    }

    /// [`CacheUnit::settle`] into a composing unit's wires, in place.
    #[inline(always)]
    pub fn settle_into(&self, mem_req_ready: bool, s: &mut CacheSettled) {
        self.settle_comb(mem_req_ready, s);
        self.outputs_into(&s.c, &mut s.out);
    }

    /// [`CacheUnit::settle_into`] with `head_o` and `bank_data_o` written to `head` and
    /// `bank_data`, their consumer's inputs (the fetch's), and `s.out.head` and
    /// `s.out.bank_data` left as they were: the head is a hundred bytes, and writing it
    /// twice a cycle showed in the profile.
    #[inline(always)]
    pub fn settle_into_fetch(
        &self,
        mem_req_ready: bool,
        s: &mut CacheSettled,
        head: &mut Head,
        bank_data: &mut [Rgbt; 8],
    ) {
        self.settle_comb(mem_req_ready, s);
        self.outputs_but_fetch_ports_into(&s.c, &mut s.out);
        self.head_into(head);
        self.bank_data_into(bank_data);
    }

    #[inline(always)]
    fn settle_comb(&self, mem_req_ready: bool, s: &mut CacheSettled) {
        s.c = match self.comb_memo.get() {
            Some((ready, c)) if ready == mem_req_ready => c,
            _ => {
                let c = self.tag_comb(mem_req_ready);
                self.comb_memo.set(Some((mem_req_ready, c)));
                c
            }
        };
    }

    /// The rising edge with `i` applied.
    pub fn tick_cache(&mut self, i: &CacheIn) {
        let s = self.settle(i.mem.req_ready);
        self.tick_settled(i, &s);
    }

    /// The rising edge with `i` applied, `s` settled for `i.mem.req_ready`.
    #[inline(always)]
    pub fn tick_settled(&mut self, i: &CacheIn, s: &CacheSettled) {
        // SAFETY: without AVX2 no intrinsic runs.
        unsafe { self.tick_settled_in::<false>(i, s) }
    }

    /// [`CacheUnit::tick_settled`], with a pushed entry's ids formed in AVX2 lanes when
    /// `AVX2` is set (`ids_avx2`; the same values as the scalar loop). Meant to be inlined
    /// into a function compiled with AVX2 (the pipe's `tick_v3`).
    ///
    /// # Safety
    /// With `AVX2` set, the CPU must have AVX2.
    #[inline(always)]
    pub unsafe fn tick_settled_in<const AVX2: bool>(&mut self, i: &CacheIn, s: &CacheSettled) {
        debug_assert_eq!(s.c.alloc, s.c.victim.is_some() && i.mem.req_ready, "settled for another mem_req_ready");
        let c = s.c;
        // Whether this edge leaves every input of the tag stage's decisions as it was: an
        // empty stage that loads nothing, or a waiting fragment that resolves no slot, while
        // no fragment leaves or enters the FIFO.
        // The tag stage's fragment resolves no slot and stays (it waits for a victim, the
        // memory queue or FIFO room): the stage is left as it is.
        let waits = !c.push && !c.alloc && c.hits == 0;
        let comb_holds = match &self.tag_stage {
            None => !i.in_valid,
            Some(_) => !i.pop && waits,
        };
        if !comb_holds {
            self.comb_memo.set(None);
        }
        let ways = self.cfg.ways;
        let waiting = s.out.head_valid && !s.out.head_ready;
        let st = &mut self.stats;
        st.head_waiting_fill += waiting as u64;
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

        // Bank reads see the banks before this edge's writes.
        if i.rd_en {
            let bab = self.cfg.bank_addr_bits();
            let mask = (1u32 << bab) - 1;
            let (banks, q) = (&self.banks, &mut self.bank_q);
            for b in 0..8 {
                q[b] = banks[(b << bab) + (i.rd_addr[b] & mask) as usize];
            }
        }

        // The head leaves: its leaders release their lines.
        if i.pop {
            if let Some(h) = self.fifo.pop_front() {
                let mut todo = h.leader;
                while todo != 0 {
                    let k = todo.trailing_zeros() as usize;
                    todo &= todo - 1;
                    let e = &mut self.entries[h.head.id[k] as usize];
                    e.refs = e.refs.wrapping_sub(1);
                }
            }
            self.rd_ptr = if self.rd_ptr + 1 == self.cfg.fifo_depth as u32 { 0 } else { self.rd_ptr + 1 };
        }

        // Tag stage: hits and the allocation, replacement in slot order (a waiting
        // fragment is left untouched).
        let mut free = self.tag_stage.is_none();
        // In place: the stage is a few hundred bytes, and taking it out and putting it
        // back copied it twice an edge.
        let CacheUnit { cfg, tag_stage, entries, sets, shadow, stats, fifo, wr_ptr, .. } = self;
        if let Some(t) = tag_stage.as_mut().filter(|_| !waits) {
            // The slots resolved at this edge: the hits and the allocated miss, in slot
            // order.
            let allocated = match c.miss {
                Some(m) if c.alloc => 1u8 << m,
                _ => 0,
            };
            let mut todo = c.hits | allocated;
            while todo != 0 {
                let k = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let (line, hs) = (t.line[k], t.hs[k] as usize);
                let way = if c.hits >> k & 1 != 0 {
                    let w = c.hit[k] as usize;
                    stats.hits_by_level[(k >= 4) as usize] += 1;
                    let e = &mut entries[hs * ways + w];
                    e.shadow = shadow.access_hinted(line as u64, e.shadow).1;
                    w
                } else {
                    // The allocated miss.
                    let w = c.victim.expect("victim") as usize;
                    let e = &mut entries[hs * ways + w];
                    if e.valid && cfg.policy == Policy::Fifo {
                        sets[hs].ptr = (w + 1) % ways;
                    }
                    e.tag = (line >> cfg.set_bits) as u64;
                    e.valid = true;
                    e.filled = false;
                    e.morton = t.entry.head.morton;
                    let (reuse, node) = shadow.access_hinted(line as u64, e.shadow);
                    e.shadow = node;
                    match reuse {
                        Reuse::Cold => stats.cold += 1,
                        Reuse::Capacity => stats.capacity += 1,
                        Reuse::Conflict => stats.conflict += 1,
                    }
                    w
                };
                stats.refs_by_level[(k >= 4) as usize] += 1;
                let e = &mut entries[hs * ways + way];
                e.refs = e.refs.wrapping_add(1);
                Self::touch(cfg, &mut sets[hs], way);
                t.res |= 1 << k;
                t.way[k] = way as u8;
            }
            if c.push {
                let mut e = t.entry;
                if cfg!(target_arch = "x86_64") && AVX2 {
                    #[cfg(target_arch = "x86_64")]
                    ids_avx2(t, cfg.way_bits(), &mut e.head.id);
                } else {
                    for k in 0..8 {
                        e.head.id[k] = (t.hs[k] as usize * ways + t.way[t.leader[k] as usize & 7] as usize) as u32;
                    }
                }
                fifo.push_back(e);
                *wr_ptr = if *wr_ptr + 1 == cfg.fifo_depth as u32 { 0 } else { *wr_ptr + 1 };
                free = true;
            }
        }
        if free {
            let a = self.masked(&i.frag);
            let id = i.id & ((1 << self.cfg.tag_bits) - 1);
            self.ts_data = (a, id);
            if i.in_valid {
                let t = self.tag_stage.get_or_insert_with(TagStage::default);
                t.res = 0;
                t.way = [0; 8];
                Self::load(&self.cfg, &a, id, t);
            } else {
                self.tag_stage = None;
            }
        }

        // Fills: a plain beat writes its four texels; a TC1 beat is held in the decoder,
        // which writes one pseudo-beat of four decoded texels per cycle (section 13.8).
        let rsp_ready = self.dec_cnt == 0;
        if self.dec_cnt > 0 {
            let pb = self.dec_pb;
            let id = self.dec_id;
            let morton = self.entries[id].morton;
            let mut texels = [[0u8; 4]; 4];
            for (i, t) in texels.iter_mut().enumerate() {
                let o = 4 * pb as usize + i;
                // The texel's place in the 8x8 square: block bx = tx >> 2 (by = ty >> 2 is
                // the beat), position (tx & 3, ty & 3) inside it.
                let sq = tex_texture::tc1::line_position(o, morton);
                let (tx, ty) = (sq % 8, sq / 8);
                let bx = tx >> 2;
                *t =
                    tex_texture::tc1::block_texel(&self.dec_pal[bx], &self.dec_buf[8 * bx..8 * bx + 8], tx & 3, ty & 3);
            }
            self.write_beat(id, pb as u64, &texels);
            if pb == 15 {
                self.entries[id].filled = true;
            }
            self.dec_pb = (self.dec_pb + 1) & 15;
            self.dec_cnt -= 1;
        }
        let m = &i.mem;
        if m.rsp_valid && rsp_ready {
            self.stats.bytes_filled += mem::BEAT_BYTES;
            let id = m.rsp_id as usize & (self.cfg.entries() - 1);
            if m.rsp_tc1 && self.cfg.tc1() {
                for (k, t) in m.rsp_data.iter().enumerate() {
                    self.dec_buf[4 * k..4 * k + 4].copy_from_slice(t);
                }
                for bx in 0..2 {
                    self.dec_pal[bx] = tex_texture::tc1::block_palette(&self.dec_buf[8 * bx..8 * bx + 8]);
                }
                self.dec_cnt = 8;
                self.dec_pb = 8 * (self.beat as u32 & 1);
                self.dec_id = id;
            } else {
                self.write_beat(id, self.beat, &m.rsp_data);
                if m.rsp_last {
                    self.entries[id].filled = true;
                }
            }
            self.beat = if m.rsp_last { 0 } else { (self.beat + 1) % self.cfg.beats() };
        }
    }

    /// The address generator's outputs as the RTL's input ports hold them (each field
    /// to its port width).
    #[inline(always)]
    fn masked(&self, a: &AddrOut) -> AddrOut {
        let [am, wm, gm, lm] = self.port_masks;
        let mut o = *a;
        for x in o.addr.iter_mut() {
            *x &= am;
        }
        o.alpha_f &= wm;
        o.beta_f &= wm;
        o.alpha_c &= wm;
        o.beta_c &= wm;
        o.gamma &= gm;
        o.lod &= lm;
        o.fine &= 15;
        o.coarse &= 15;
        o
    }

    /// One (pseudo-)beat `j` of entry `id`: texel `i` is offset `4j + i` of the line and goes
    /// to bank `bank_of(4j + i)` of the id's half, at bank address `{set, way, j}`.
    fn write_beat(&mut self, id: usize, j: u64, texels: &[Rgbt; 4]) {
        let half = id >> (self.cfg.set_bits + self.cfg.way_bits());
        let addr = ((id & ((1 << (self.cfg.set_bits + self.cfg.way_bits())) - 1)) << self.cfg.beat_bits()) | j as usize;
        let morton = self.entries[id].morton;
        for (i, t) in texels.iter().enumerate() {
            let b = bank_of(4 * j as u32 + i as u32, morton, self.cfg.tile_bits) as usize;
            self.banks[((half * 4 + b) << self.cfg.bank_addr_bits()) + addr] = WRITTEN | u32::from_le_bytes(*t) as u64;
        }
    }

    /// The registers of `rtl/tex_cache.v`, named as there (the VCD's `u_cache` scope).
    pub fn register_values(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        let ne = c.entries();
        let t = self.tag_stage.as_ref();
        let mut v = Vec::new();
        let packed = |n: usize, w: u32, f: &dyn Fn(usize) -> u64| {
            let mut b = Bits::zero(n as u32 * w);
            for e in 0..n {
                b.set_field(e as u32 * w, w, f(e));
            }
            b
        };
        let ent = &self.entries;
        v.push(("tag_q".to_string(), packed(ne, c.tag_width(), &|e| ent[e].tag)));
        v.push(("tag_valid_q".into(), packed(ne, 1, &|e| ent[e].valid as u64)));
        v.push(("filled_q".into(), packed(ne, 1, &|e| ent[e].filled as u64)));
        v.push(("refs_q".into(), packed(ne, c.ref_bits(), &|e| ent[e].refs as u64 & ((1 << c.ref_bits()) - 1))));
        v.push(("morton_q".into(), packed(ne, 1, &|e| ent[e].morton as u64)));
        let (a, id) = self.ts_data;
        v.push(("valid_q".into(), Bits::from_bool(t.is_some())));
        v.push(("addr_q".into(), packed(8, c.addr_bits, &|k| a.addr[k] as u64)));
        let w = c.weight_bits;
        v.push(("alpha_f_q".into(), Bits::from_u64(w, a.alpha_f as u64)));
        v.push(("beta_f_q".into(), Bits::from_u64(w, a.beta_f as u64)));
        v.push(("alpha_c_q".into(), Bits::from_u64(w, a.alpha_c as u64)));
        v.push(("beta_c_q".into(), Bits::from_u64(w, a.beta_c as u64)));
        v.push(("gamma_q".into(), Bits::from_u64(c.lod_frac_bits, a.gamma as u64)));
        v.push(("lod_q".into(), Bits::from_u64(c.lod_bits(), a.lod as u64)));
        v.push(("half_f_q".into(), Bits::from_bool(a.fine & 1 == 1)));
        v.push(("half_c_q".into(), Bits::from_bool(a.coarse & 1 == 1)));
        v.push(("contour_q".into(), Bits::from_bool(a.contour)));
        v.push(("ts_morton_q".into(), Bits::from_bool(a.layout == Layout::Morton)));
        v.push(("id_q".into(), Bits::from_u64(c.tag_bits, id as u64)));
        v.push(("res_q".into(), packed(8, 1, &|k| t.is_some_and(|t| t.res >> k & 1 == 1) as u64)));
        v.push(("way_q".into(), packed(8, c.way_bits(), &|k| t.map_or(0, |t| t.way[k] as u64))));
        let sets = &self.sets;
        let wb = c.way_bits();
        match c.policy {
            Policy::Lru => v.push(("g_lru.age_q".into(), packed(ne, wb, &|e| sets[e / c.ways].age[e % c.ways] as u64))),
            Policy::Fifo => v.push(("g_fifo.ptr_q".into(), packed(2 * c.sets(), wb, &|s| sets[s].ptr as u64))),
            Policy::Plru => v.push((
                "g_plru.plru_q".into(),
                packed(ne, 1, &|e| {
                    let n = e % c.ways;
                    (n != 0 && sets[e / c.ways].tree[n]) as u64
                }),
            )),
        }
        v.push(("count_q".into(), Bits::from_u64(c.count_bits(), self.fifo.len() as u64)));
        v.push(("wr_ptr_q".into(), Bits::from_u64(c.ptr_bits(), self.wr_ptr as u64)));
        v.push(("rd_ptr_q".into(), Bits::from_u64(c.ptr_bits(), self.rd_ptr as u64)));
        v.push(("beat_q".into(), Bits::from_u64(c.beat_bits(), self.beat)));
        v.push(("dec_cnt_q".into(), Bits::from_u64(4, self.dec_cnt as u64)));
        v.push(("dec_pb_q".into(), Bits::from_u64(4, self.dec_pb as u64 & 15)));
        let mut buf = Bits::zero(128);
        for (k, b) in self.dec_buf.iter().enumerate() {
            buf.set_field(8 * k as u32, 8, *b as u64);
        }
        v.push(("dec_buf_q".into(), buf));
        v.push(("dec_id_q".into(), Bits::from_u64(c.id_bits(), self.dec_id as u64)));
        for (b, q) in self.bank_q.iter().enumerate() {
            v.push((format!("g_bank[{b}].bank_q"), Bits::from_u64(32, *q as u32 as u64)));
        }
        v
    }
}

fn texels(ts: &[Rgbt]) -> Bits {
    let mut b = Bits::zero(32 * ts.len() as u32);
    for (k, t) in ts.iter().enumerate() {
        b.set_field(32 * k as u32, 32, u32::from_le_bytes(*t) as u64);
    }
    b
}

fn packed_u32(vals: &[u32], w: u32) -> Bits {
    let mut b = Bits::zero(vals.len() as u32 * w);
    for (k, v) in vals.iter().enumerate() {
        b.set_field(k as u32 * w, w, *v as u64);
    }
    b
}

impl Unit for CacheUnit {
    type Inputs = CacheIn;
    type Outputs = CacheOut;

    fn module_name(&self) -> &'static str {
        "tex_cache"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        let (w, l, idb, ob) = (c.weight_bits, c.lod_frac_bits, c.id_bits(), c.off_bits());
        vec![
            PortDef::input("in_valid_i", 1, "the address generator offers a fragment"),
            PortDef::output("in_ready_o", 1, "the tag stage is free (empty, or its fragment enters the FIFO)"),
            PortDef::input("addr_i", 8 * c.addr_bits, "texel addresses: fine t00,t10,t01,t11 then coarse"),
            PortDef::input("alpha_f_i", w, "fine u fraction"),
            PortDef::input("beta_f_i", w, "fine v fraction"),
            PortDef::input("alpha_c_i", w, "coarse u fraction"),
            PortDef::input("beta_c_i", w, "coarse v fraction"),
            PortDef::input("gamma_i", l, "LOD fraction (0: the coarse quad is skipped)"),
            PortDef::input("lod_i", c.lod_bits(), "LOD, carried to the contour unit"),
            PortDef::input("fine_i", 4, "fine level (its parity picks the half)"),
            PortDef::input("coarse_i", 4, "coarse level"),
            PortDef::input("contour_i", 1, "the plane's texture is a contour texture"),
            PortDef::input("layout_i", 2, "the plane's layout: 0 tiled, 1 linear, 2 Morton"),
            PortDef::input("id_i", c.tag_bits, "fragment id"),
            PortDef::output("mem_req_valid_o", 1, "a line is requested"),
            PortDef::input("mem_req_ready_i", 1, "the memory accepts a request"),
            PortDef::output("mem_req_line_o", c.line_bits(), "line address (texel address >> 2*TILE_BITS)"),
            PortDef::output("mem_req_id_o", idb, "cache entry the line fills, {half, set, way}"),
            PortDef::input("mem_rsp_valid_i", 1, "a beat is presented"),
            PortDef::input("mem_rsp_id_i", idb, "the beat's request id"),
            PortDef::input("mem_rsp_last_i", 1, "last beat of the line"),
            PortDef::input("mem_rsp_tc1_i", 1, "the beat is TC1-compressed"),
            PortDef::input("mem_rsp_data_i", 128, "four texels"),
            PortDef::output("mem_rsp_ready_o", 1, "the cache takes the beat (low while decoding TC1)"),
            PortDef::output("head_valid_o", 1, "the FIFO holds a fragment"),
            PortDef::output("head_ready_o", 1, "the head's lines are all filled"),
            PortDef::output("head_id_o", 8 * idb, "entry {half, set, way} per slot"),
            PortDef::output("head_off_o", 8 * ob, "texel offset in the line per slot"),
            PortDef::output("head_active_o", 8, "active slots"),
            PortDef::output("head_alpha_f_o", w, "fine u fraction"),
            PortDef::output("head_beta_f_o", w, "fine v fraction"),
            PortDef::output("head_alpha_c_o", w, "coarse u fraction"),
            PortDef::output("head_beta_c_o", w, "coarse v fraction"),
            PortDef::output("head_gamma_o", l, "LOD fraction"),
            PortDef::output("head_tag_o", c.alu_tag_bits(), "ALU tag {contour, lod, id}"),
            PortDef::output("head_morton_o", 1, "the head's plane has the Morton bank function"),
            PortDef::input("pop_i", 1, "the fetch takes the head (only while head_ready_o)"),
            PortDef::input("rd_en_i", 1, "the banks read rd_addr_i into their output registers"),
            PortDef::input("rd_addr_i", 8 * c.bank_addr_bits(), "bank address {set, way, offset>>2} per bank h*4+b"),
            PortDef::output("bank_data_o", 256, "bank output registers, bank h*4+b"),
        ]
    }

    fn reset(&mut self) {
        *self = CacheUnit::new(self.cfg).expect("a unit's config stays valid");
    }

    fn eval(&self, i: &CacheIn) -> CacheOut {
        self.eval_cache(i)
    }

    fn tick(&mut self, i: &CacheIn) {
        self.tick_cache(i);
    }

    fn input_ports(&self, i: &CacheIn) -> Vec<Bits> {
        let c = &self.cfg;
        let a = &i.frag;
        let w = c.weight_bits;
        vec![
            Bits::from_bool(i.in_valid),
            packed_u32(&a.addr, c.addr_bits),
            Bits::from_u64(w, a.alpha_f as u64),
            Bits::from_u64(w, a.beta_f as u64),
            Bits::from_u64(w, a.alpha_c as u64),
            Bits::from_u64(w, a.beta_c as u64),
            Bits::from_u64(c.lod_frac_bits, a.gamma as u64),
            Bits::from_u64(c.lod_bits(), a.lod as u64),
            Bits::from_u64(4, a.fine as u64),
            Bits::from_u64(4, a.coarse as u64),
            Bits::from_bool(a.contour),
            Bits::from_u64(2, a.layout as u64),
            Bits::from_u64(c.tag_bits, i.id as u64),
            Bits::from_bool(i.mem.req_ready),
            Bits::from_bool(i.mem.rsp_valid),
            Bits::from_u64(c.id_bits(), i.mem.rsp_id as u64),
            Bits::from_bool(i.mem.rsp_last),
            Bits::from_bool(i.mem.rsp_tc1),
            texels(&i.mem.rsp_data),
            Bits::from_bool(i.pop),
            Bits::from_bool(i.rd_en),
            packed_u32(&i.rd_addr, c.bank_addr_bits()),
        ]
    }

    fn output_ports(&self, o: &CacheOut) -> Vec<Bits> {
        let c = &self.cfg;
        let h = &o.head;
        let w = c.weight_bits;
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.mem_req_valid),
            Bits::from_u64(c.line_bits(), o.mem_req_line),
            Bits::from_u64(c.id_bits(), o.mem_req_id as u64),
            Bits::from_bool(o.mem_rsp_ready),
            Bits::from_bool(o.head_valid),
            Bits::from_bool(o.head_ready),
            packed_u32(&h.id, c.id_bits()),
            packed_u32(&h.off, c.off_bits()),
            Bits::from_u64(8, h.active as u64),
            Bits::from_u64(w, h.alpha_f as u64),
            Bits::from_u64(w, h.beta_f as u64),
            Bits::from_u64(w, h.alpha_c as u64),
            Bits::from_u64(w, h.beta_c as u64),
            Bits::from_u64(c.lod_frac_bits, h.gamma as u64),
            Bits::from_u64(c.alu_tag_bits(), h.tag as u64),
            Bits::from_bool(h.morton),
            texels(&o.bank_data),
        ]
    }

    fn output_care(&self, o: &CacheOut) -> Option<Vec<Bits>> {
        let head_x = !o.head_valid;
        let bank_x = self.bank_q.iter().any(|q| q & WRITTEN == 0);
        if !head_x && !bank_x {
            return None;
        }
        let mut care: Vec<Bits> = self
            .output_ports(o)
            .iter()
            .map(|b| {
                let mut m = Bits::zero(b.width());
                for k in 0..b.width() {
                    m.set_bit(k, true);
                }
                m
            })
            .collect();
        if head_x {
            // head_id_o .. head_morton_o read the FIFO slot at rd_ptr_q.
            for m in &mut care[7..17] {
                *m = Bits::zero(m.width());
            }
        }
        for (b, q) in self.bank_q.iter().enumerate() {
            if q & WRITTEN == 0 {
                care[17].set_field(32 * b as u32, 32, 0);
            }
        }
        Some(care)
    }

    fn registers(&self) -> Vec<(String, Bits)> {
        self.register_values()
    }
}

/// Config of the `cache` unit's session: the cache and the memory behind it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CacheSession {
    pub cache: CacheUnitConfig,
    pub mem: MemConfig,
    /// Percent of the cycles a ready head is popped (the fetch's backpressure).
    pub pop_percent: u32,
}

impl Default for CacheSession {
    fn default() -> Self {
        CacheSession {
            cache: CacheUnitConfig::default(),
            mem: MemConfig { latency: 12, queue: 4, jitter: 24, seed: 3, bytes_per_cycle: 8 },
            pop_percent: 60,
        }
    }
}

impl CacheSession {
    pub fn validate(&self) -> Result<(), String> {
        self.cache.validate()?;
        self.mem.validate()?;
        if self.pop_percent > 100 {
            return Err(format!("pop_percent {} is above 100", self.pop_percent));
        }
        Ok(())
    }
}

/// Random traffic for the cache alone: fragments whose texel addresses are biased to
/// collide in a few sets (so victims are scarce and reference counts matter), every
/// layout, random gaps; the memory model on the memory port (latency, jitter, bandwidth,
/// TC1 lines); a fetch that pops a ready head now and then and reads the banks at random
/// addresses, or at the head's.
pub struct CacheStimulus {
    cfg: CacheSession,
    rng: SplitMix64,
    drv: tex_sim::stim::Driver<(AddrOut, u32)>,
    mem: Memory,
    next_id: u32,
    cycle: u64,
    /// Entry ids of the last 16 requests accepted.
    recent: VecDeque<u32>,
    last: CacheIn,
    /// The head observed in the last cycle's outputs.
    head: Option<(bool, Head)>,
}

impl CacheStimulus {
    pub fn new(cfg: CacheSession, seed: u64) -> CacheStimulus {
        let mem_cfg = MemConfig { seed: cfg.mem.seed ^ seed, ..cfg.mem };
        let c = cfg.cache;
        let mut mem =
            Memory::new(mem_cfg, Arc::from(vec![]), Arc::new(Default::default())).with_line_texels(c.line_texels());
        if c.tc1() {
            mem = mem.with_random_tc1();
        }
        CacheStimulus {
            cfg,
            rng: SplitMix64::new(seed ^ 0xcace),
            drv: tex_sim::stim::Driver::new(seed, 2000),
            mem,
            next_id: 0,
            cycle: 0,
            recent: VecDeque::new(),
            last: CacheIn::default(),
            head: None,
        }
    }

    /// A fragment whose lines come from `tags` tags in sets 0..3 of both halves (so lines
    /// collide in a set), and with `far_percent` anywhere in the address space.
    fn random_fragment(c: &CacheUnitConfig, r: &mut SplitMix64, tags: u64, far_percent: u32) -> AddrOut {
        let ob = c.off_bits();
        let line_of = |r: &mut SplitMix64| -> u64 {
            if r.chance(far_percent) {
                r.bits(c.line_bits())
            } else {
                let set = r.below(4.min(c.sets() as u64));
                let tag = r.below(tags);
                (tag << c.set_bits) | set
            }
        };
        let base = line_of(r);
        let mut a = AddrOut {
            alpha_f: r.bits(c.weight_bits) as u32,
            beta_f: r.bits(c.weight_bits) as u32,
            alpha_c: r.bits(c.weight_bits) as u32,
            beta_c: r.bits(c.weight_bits) as u32,
            gamma: if r.chance(30) { 0 } else { r.bits(c.lod_frac_bits) as u32 },
            lod: r.bits(c.lod_bits()) as u32,
            fine: r.bits(4) as u32,
            coarse: 0,
            contour: r.chance(20),
            layout: match r.below(3) {
                0 => Layout::Tiled,
                1 => Layout::Linear,
                _ => Layout::Morton,
            },
            ..Default::default()
        };
        a.coarse = (a.fine + 1) & 15;
        for k in 0..8 {
            // Neighbouring slots mostly share a line (the leader logic), sometimes not.
            let line = if k % 4 == 0 || r.chance(30) {
                if r.chance(50) {
                    base
                } else {
                    line_of(r)
                }
            } else {
                base
            };
            let off = r.bits(ob);
            a.addr[k] = (((line << ob) | off) & ((1u64 << c.addr_bits) - 1)) as u32;
        }
        a
    }

    pub fn memory(&self) -> &Memory {
        &self.mem
    }
}

impl Stimulus<CacheUnit> for CacheStimulus {
    fn next(&mut self) -> CacheIn {
        let c = self.cfg.cache;
        // Phases of 5000 cycles: a working set that fits (mostly hits), one that
        // thrashes its sets, and one with lines anywhere.
        let (tags, far) = match (self.cycle / 5000) % 3 {
            0 => (c.ways as u64 - 1, 0),
            1 => (c.ways as u64 + 3, 5),
            _ => (2 * c.ways as u64, 25),
        };
        self.cycle += 1;
        let d = self.drv.next(|r| (CacheStimulus::random_fragment(&c, r, tags, far), 0));
        let mut i = CacheIn {
            in_valid: d.in_valid,
            frag: d.txn.0,
            id: self.next_id & ((1 << c.tag_bits) - 1),
            mem: self.mem.inputs(),
            ..Default::default()
        };
        // The fetch: pops only a ready head; reads the banks at the head's addresses or at
        // random ones.
        let ready_head = self.head.filter(|(ready, _)| *ready).map(|(_, h)| h);
        i.pop = ready_head.is_some() && self.rng.chance(self.cfg.pop_percent);
        i.rd_en = i.pop || self.rng.chance(40);
        // Random reads mostly hit entries of lines requested lately (written, or being
        // filled), so their data is defined and compared.
        let bab = c.bank_addr_bits();
        let sw = c.set_bits + c.way_bits();
        for b in 0..8 {
            let mine: Vec<u32> = self.recent.iter().copied().filter(|id| (id >> sw) as usize == b / 4).collect();
            i.rd_addr[b] = if !mine.is_empty() && self.rng.chance(85) {
                let id = mine[self.rng.below(mine.len() as u64) as usize];
                (id & ((1 << sw) - 1)) << c.beat_bits() | self.rng.bits(c.beat_bits()) as u32
            } else {
                self.rng.bits(bab) as u32
            };
        }
        if let (Some(h), true) = (ready_head, i.rd_en) {
            for k in 0..8 {
                if h.active & (1 << k) != 0 {
                    let half = (h.id[k] >> (c.set_bits + c.way_bits())) as usize;
                    let b = bank_of(h.off[k], h.morton, c.tile_bits) as usize;
                    let sw = h.id[k] & ((1 << (c.set_bits + c.way_bits())) - 1);
                    i.rd_addr[half * 4 + b] = sw << c.beat_bits() | h.off[k] >> 2;
                }
            }
        }
        self.last = i;
        i
    }

    fn observe(&mut self, o: &CacheOut) {
        let i = self.last;
        self.drv.observe(o.in_ready);
        if i.in_valid && o.in_ready {
            self.next_id = self.next_id.wrapping_add(1);
        }
        if o.mem_req_valid && i.mem.req_ready {
            if self.recent.len() == 16 {
                self.recent.pop_front();
            }
            self.recent.push_back(o.mem_req_id);
        }
        self.mem.tick(o.mem_req_valid.then_some((o.mem_req_line, o.mem_req_id)), o.mem_rsp_ready);
        // The outputs after this edge are not known yet; the head seen now is what the
        // fetch reacts to next cycle unless it was popped.
        self.head = if o.head_valid && !i.pop { Some((o.head_ready, o.head)) } else { None };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The references a line's count must hold: the leaders of the fragments in the FIFO
    /// and the resolved leaders of the tag stage's fragment.
    fn expected_refs(u: &CacheUnit) -> Vec<u32> {
        let mut want = vec![0u32; u.cfg.entries()];
        for e in &u.fifo {
            for k in 0..8 {
                if e.leader & (1 << k) != 0 {
                    want[e.head.id[k] as usize] += 1;
                }
            }
        }
        if let Some(t) = &u.tag_stage {
            for k in 0..8 {
                if (t.entry.leader & t.res) >> k & 1 == 1 {
                    want[t.hs[k] as usize * u.cfg.ways + t.way[k] as usize] += 1;
                }
            }
        }
        want
    }

    #[test]
    fn refs_count_the_queued_fragments_and_no_referenced_line_is_replaced() {
        for (policy, seed) in [(Policy::Lru, 1), (Policy::Fifo, 2), (Policy::Plru, 3)] {
            let sc = CacheSession { cache: CacheUnitConfig { policy, ..Default::default() }, ..Default::default() };
            let mut u = CacheUnit::new(sc.cache).unwrap();
            let mut stim = CacheStimulus::new(sc, seed);
            let mut allocs = 0;
            for cycle in 0..30_000 {
                let i = stim.next();
                let s = u.settle(i.mem.req_ready);
                stim.observe(&s.out);
                if s.c.alloc {
                    let t = u.tag_stage.as_ref().expect("an allocation has a fragment");
                    let m = s.c.miss.expect("an allocation has a miss") as usize;
                    let e = &u.entries[t.hs[m] as usize * u.cfg.ways + s.c.victim.unwrap() as usize];
                    assert!(!e.valid || e.refs == 0, "{policy:?} cycle {cycle}: a referenced line is replaced");
                    allocs += 1;
                }
                u.tick_settled(&i, &s);
                let refs: Vec<u32> = u.entries.iter().map(|e| e.refs).collect();
                assert_eq!(refs, expected_refs(&u), "{policy:?} cycle {cycle}");
                assert!(u.fifo.len() <= u.cfg.fifo_depth);
            }
            let st = &u.stats;
            assert!(
                allocs > 500 && st.hits_by_level[0] > 3000 && st.capacity + st.conflict > 100,
                "{policy:?}: {st:?}"
            );
        }
    }

    #[test]
    fn an_empty_fifo_head_and_unwritten_bank_entries_are_undefined() {
        let u = CacheUnit::new(CacheUnitConfig::default()).unwrap();
        let o = u.eval_cache(&CacheIn::default());
        // Out of reset the bank registers are 0 (defined), the FIFO is empty.
        let care = u.output_care(&o).expect("the head is undefined");
        assert!((7..17).all(|p| care[p].words().iter().all(|w| *w == 0)));
        assert!(care[17].words().iter().all(|w| *w == u32::MAX));
        // A read of an entry never written makes its bank register X.
        let mut u = u;
        u.tick_cache(&CacheIn { rd_en: true, ..Default::default() });
        let care = u.output_care(&u.eval_cache(&CacheIn::default())).unwrap();
        assert!(care[17].words().iter().all(|w| *w == 0));
    }
}
