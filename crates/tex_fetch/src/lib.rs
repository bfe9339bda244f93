//! The four-texel fetch, `rtl/tex_fetch.v` seen from its ports (docs/ARCHITECTURE.md
//! section 13.4): the FIFO head of the cache is read in bank rounds, both levels in the same
//! clock, into the fetch register that offers the ALU its eight texels and weights.
//!
//! A round goes when the head is ready and the fetch register is free. Each of the eight
//! banks reads the entry of the first pending slot it holds; the slots whose entry their
//! bank reads are served. The tiled and Morton layouts serve every slot in one round; a
//! linear footprint whose rows share a bank needs a second round, and the first round's
//! texels wait in the hold registers meanwhile.

// Slot loops index several per-slot arrays by the hardware slot number k, as the RTL does.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};
use tex_cache::unit::{bank_of, Head};
use tex_sim::{Bits, PortDef, SplitMix64, Stimulus, Unit};
use tex_texture::Rgbt;

/// The parameters of `rtl/tex_fetch.v`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FetchConfig {
    pub weight_bits: u32,
    pub lod_frac_bits: u32,
    /// The cache's sets per half (log2) and ways: they shape the entry ids and bank
    /// addresses.
    pub set_bits: u32,
    pub ways: usize,
    /// Bits of the tag carried to the ALU unchanged (`{contour, lod, id}` in the pipeline).
    pub tag_bits: u32,
    pub tile_bits: u32,
}

impl Default for FetchConfig {
    /// The RTL's default parameters.
    fn default() -> Self {
        FetchConfig { weight_bits: 9, lod_frac_bits: 10, set_bits: 3, ways: 4, tag_bits: 30, tile_bits: 3 }
    }
}

impl FetchConfig {
    pub fn way_bits(&self) -> u32 {
        self.ways.trailing_zeros()
    }
    /// Bits of an entry id `{half, set, way}`.
    pub fn id_bits(&self) -> u32 {
        1 + self.set_bits + self.way_bits()
    }
    pub fn off_bits(&self) -> u32 {
        2 * self.tile_bits
    }
    /// Bits of a bank address `{set, way, offset >> 2}`.
    pub fn bank_addr_bits(&self) -> u32 {
        self.set_bits + self.way_bits() + self.off_bits() - 2
    }

    /// The parameter constraints of `rtl/tex_fetch.v` (and the widths the model packs).
    pub fn validate(&self) -> Result<(), String> {
        if self.ways < 2 || !self.ways.is_power_of_two() || self.ways > 16 {
            return Err(format!("{} ways: the fetch needs a power of two from 2 to 16", self.ways));
        }
        if !(1..=10).contains(&self.set_bits) {
            return Err(format!("set_bits {}: must be 1 to 10", self.set_bits));
        }
        if !(2..=4).contains(&self.tile_bits) {
            return Err(format!("tile_bits {}: lines are tiles of 4, 8 or 16 texels a side", self.tile_bits));
        }
        for (name, v, max) in [
            ("weight_bits", self.weight_bits, 16),
            ("lod_frac_bits", self.lod_frac_bits, 16),
            ("tag_bits", self.tag_bits, 32),
        ] {
            if !(1..=max).contains(&v) {
                return Err(format!("{name} {v}: must be 1 to {max}"));
            }
        }
        Ok(())
    }
}

/// Counters of the fetch (section 13.5).
#[derive(Clone, Debug, Default, Serialize)]
pub struct FetchStats {
    /// Cycles a ready head waited for the ALU.
    pub backpressure: u64,
    /// Extra rounds of heads whose slots collide in a bank (linear layout).
    pub bank_conflicts: u64,
}

/// Inputs of one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FetchIn {
    pub head_ready: bool,
    pub head: Head,
    /// The cache's bank output registers, bank `h * 4 + b`.
    pub bank_data: [Rgbt; 8],
    pub out_ready: bool,
}

/// Outputs of one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FetchOut {
    pub pop: bool,
    pub rd_en: bool,
    pub rd_addr: [u32; 8],
    pub out_valid: bool,
    /// Slot `k = 4 * level + q`, zero for an inactive slot.
    pub texels: [Rgbt; 8],
    pub alpha_f: u32,
    pub beta_f: u32,
    pub alpha_c: u32,
    pub beta_c: u32,
    pub gamma: u32,
    pub tag: u32,
}

/// The fetch register and the round state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Regs {
    fetch_valid: bool,
    busy: bool,
    srv: u8,
    half: u8,
    bank: [u8; 8],
    active: u8,
    /// Slot k's texel is in the bank output registers (else in `hold`).
    fresh: u8,
    hold: [Rgbt; 8],
    alpha_f: u32,
    beta_f: u32,
    alpha_c: u32,
    beta_c: u32,
    gamma: u32,
    tag: u32,
}

/// A cycle of the fetch settled: its round and its outputs ([`FetchUnit::settle`]).
#[derive(Default)]
pub struct FetchSettled {
    rd: Round,
    pub out: FetchOut,
}

/// What a cycle decides from the registers and the inputs.
#[derive(Default)]
struct Round {
    free: bool,
    go: bool,
    done: bool,
    served: u8,
    half: u8,
    bank: [u8; 8],
    rd_addr: [u32; 8],
}

/// The bank round's slot decoding and claims for all eight slots at once, in AVX2: the
/// slots' banks, bank addresses and halves as eight lanes, and each pending slot's claim
/// from two lane compares (the slots of its bank, and of its bank and address). A slot is
/// served when the first pending slot of its bank has its address; the first pending
/// slot of a bank claims it. Returns `half`, `bank`, `rd_addr`, `served`, as the scalar
/// loop forms them (the same bits: `tex_pipe`'s portable and AVX2 clocks are compared
/// cycle for cycle). Not a `#[target_feature]` function, which could not be inlined
/// always: it is inlined into the pipe's AVX2 clock, and its intrinsics with it.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn slots_avx2(
    h: &Head,
    pending: u8,
    id_mask: u32,
    off_mask: u32,
    sw_bits: u32,
    ob2: u32,
    morton: bool,
    t: u32,
) -> (u8, [u8; 8], [u32; 8], u8) {
    use std::arch::x86_64::*;
    let cnt = |n: u32| _mm_cvtsi32_si128(n as i32);
    let one = _mm256_set1_epi32(1);
    let id = _mm256_and_si256(_mm256_loadu_si256(h.id.as_ptr() as *const __m256i), _mm256_set1_epi32(id_mask as i32));
    let o = _mm256_and_si256(_mm256_loadu_si256(h.off.as_ptr() as *const __m256i), _mm256_set1_epi32(off_mask as i32));
    let hk = _mm256_and_si256(_mm256_srl_epi32(id, cnt(sw_bits)), one);
    let ot = if morton { _mm256_setzero_si256() } else { _mm256_srl_epi32(o, cnt(t)) };
    let b = _mm256_or_si256(
        _mm256_slli_epi32(_mm256_and_si256(_mm256_xor_si256(_mm256_srli_epi32(o, 1), ot), one), 1),
        _mm256_and_si256(o, one),
    );
    let hb = _mm256_or_si256(_mm256_slli_epi32(hk, 2), b);
    let swm = _mm256_set1_epi32(((1u32 << sw_bits) - 1) as i32);
    let baddr = _mm256_or_si256(_mm256_sll_epi32(_mm256_and_si256(id, swm), cnt(ob2)), _mm256_srli_epi32(o, 2));
    let half = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_slli_epi32(hk, 31))) as u8;
    // A bank and its address in one lane (a bank address is at most 20 bits).
    let key = _mm256_or_si256(hb, _mm256_slli_epi32(baddr, 3));
    let (mut hbv, mut keyv, mut bav) = ([0u32; 8], [0u32; 8], [0u32; 8]);
    _mm256_storeu_si256(hbv.as_mut_ptr() as *mut __m256i, hb);
    _mm256_storeu_si256(keyv.as_mut_ptr() as *mut __m256i, key);
    _mm256_storeu_si256(bav.as_mut_ptr() as *mut __m256i, baddr);
    let bank = hbv.map(|x| (x & 3) as u8);
    let mut rd_addr = [0u32; 8];
    let mut served = 0u8;
    let mut todo = pending;
    while todo != 0 {
        let k = todo.trailing_zeros() as usize;
        todo &= todo - 1;
        let same_bank =
            _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(hb, _mm256_set1_epi32(hbv[k] as i32)))) as u8
                & pending;
        let first = same_bank & same_bank.wrapping_neg();
        if first == 1 << k {
            rd_addr[hbv[k] as usize & 7] = bav[k];
            served |= first;
        } else {
            let same =
                _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(key, _mm256_set1_epi32(keyv[k] as i32))))
                    as u8;
            served |= (((same & first) != 0) as u8) << k;
        }
    }
    (half, bank, rd_addr, served)
}

/// The fetch register's eight texels (`texels_o`) in AVX2: each slot's bank output
/// register picked by one lane permute (`{half_q[k], bank_q[k]}`), then the held texels
/// and the inactive slots' zeros blended in, as the scalar loop picks them.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn texels_avx2(r: &Regs, bank_data: &[Rgbt; 8], out: &mut [Rgbt; 8]) {
    use std::arch::x86_64::*;
    let lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let has = |m: u8| _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(m as i32), lane_bit), lane_bit);
    let bank = _mm256_cvtepu8_epi32(_mm_loadl_epi64(r.bank.as_ptr() as *const __m128i));
    let sel = _mm256_or_si256(_mm256_and_si256(has(r.half), _mm256_set1_epi32(4)), bank);
    let fresh = _mm256_permutevar8x32_epi32(_mm256_loadu_si256(bank_data.as_ptr() as *const __m256i), sel);
    let hold = _mm256_loadu_si256(r.hold.as_ptr() as *const __m256i);
    let v = _mm256_blendv_epi8(hold, fresh, has(r.fresh));
    _mm256_storeu_si256(out.as_mut_ptr() as *mut __m256i, _mm256_and_si256(v, has(r.active)));
}

pub struct FetchUnit {
    cfg: FetchConfig,
    r: Regs,
    pub stats: FetchStats,
}

impl FetchUnit {
    pub fn new(cfg: FetchConfig) -> Result<FetchUnit, String> {
        cfg.validate()?;
        Ok(FetchUnit { cfg, r: Regs::default(), stats: FetchStats::default() })
    }

    pub fn config(&self) -> &FetchConfig {
        &self.cfg
    }

    /// The cycle's round. With `all_wires` false and no round going, only `free` and `go`
    /// are formed: everything else of the round is used only when it goes, but for
    /// `rd_addr_o`, which the fetch's own ports show every cycle.
    #[inline(always)]
    fn round<const AVX2: bool>(&self, i: &FetchIn, all_wires: bool) -> Round {
        let c = &self.cfg;
        let r = &self.r;
        let h = &i.head;
        let free = !r.fetch_valid || i.out_ready;
        let go = i.head_ready && free;
        if !go && !all_wires {
            return Round { free, go, ..Default::default() };
        }
        let pending = h.active & !if r.busy { r.srv } else { 0 };
        let sw_bits = c.set_bits + c.way_bits();
        let id_mask = (1u32 << c.id_bits()) - 1;
        let off_mask = (1u32 << c.off_bits()) - 1;
        #[cfg(target_arch = "x86_64")]
        if AVX2 {
            // SAFETY: `AVX2` is set only by callers that run where the CPU has AVX2
            // (`settle_into_read_on_rd_en`).
            let (half, bank, rd_addr, served) =
                unsafe { slots_avx2(h, pending, id_mask, off_mask, sw_bits, c.off_bits() - 2, h.morton, c.tile_bits) };
            return Round { free, go, done: pending & !served == 0, served, half, bank, rd_addr };
        }
        let mut half = 0u8;
        let mut bank = [0u8; 8];
        let mut rd_addr = [0u32; 8];
        let mut taken = 0u8;
        let mut served = 0u8;
        // One pass in slot order: the first pending slot of a bank claims it with its
        // address, and a pending slot is served when its bank's claimed address is its own
        // (the claim of a bank is made by its first slot, so it is final when a later slot
        // of the same bank looks at it).
        for k in 0..8 {
            let id = h.id[k] & id_mask;
            let o = h.off[k] & off_mask;
            let hk = (id >> sw_bits) & 1;
            let b = bank_of(o, h.morton, c.tile_bits);
            half |= (hk as u8) << k;
            bank[k] = b as u8;
            if pending & (1 << k) != 0 {
                let baddr = (id & ((1 << sw_bits) - 1)) << (c.off_bits() - 2) | o >> 2;
                let hb = (hk * 4 + b) as usize;
                if taken & (1 << hb) == 0 {
                    taken |= 1 << hb;
                    rd_addr[hb] = baddr;
                    served |= 1 << k;
                } else if rd_addr[hb] == baddr {
                    served |= 1 << k;
                }
            }
        }
        Round { free, go, done: pending & !served == 0, served, half, bank, rd_addr }
    }

    fn slot_bank(&self, i: &FetchIn, k: usize) -> Rgbt {
        i.bank_data[((self.r.half >> k & 1) as usize) * 4 + self.r.bank[k] as usize]
    }

    pub fn eval_fetch(&self, i: &FetchIn) -> FetchOut {
        self.settle(i).out
    }

    /// The cycle's round and outputs for `i`, for [`FetchUnit::tick_settled`]: a composing
    /// unit settles the fetch once a cycle.
    pub fn settle(&self, i: &FetchIn) -> FetchSettled {
        let mut s = FetchSettled::default();
        self.settle_into(i, &mut s);
        s
    }

    /// [`FetchUnit::settle`] into a composing unit's wires, in place.
    pub fn settle_into(&self, i: &FetchIn, s: &mut FetchSettled) {
        self.settle_wires::<false>(i, s, true);
    }

    /// [`FetchUnit::settle_into`] for a composing unit that reads `rd_addr` only while
    /// `rd_en` (the cache's banks): on a cycle with no round the bank addresses are left
    /// zero instead of formed. A stalled pipeline (its FIFO head waiting for a fill, the
    /// common case of memory-bound traffic) then skips the round's slot decoding. With
    /// `AVX2` set, the round's slots are decoded and claimed and the texels picked in
    /// AVX2 lanes (`slots_avx2`, `texels_avx2`; the same values as the scalar loops, which
    /// run otherwise); it is meant to be inlined into a function compiled with AVX2 (the
    /// pipe's `eval_v3`), as elsewhere the intrinsics would be calls.
    ///
    /// # Safety
    /// With `AVX2` set, the CPU must have AVX2.
    #[inline(always)]
    pub unsafe fn settle_into_read_on_rd_en<const AVX2: bool>(&self, i: &FetchIn, s: &mut FetchSettled) {
        self.settle_wires::<AVX2>(i, s, false);
    }

    #[inline(always)]
    fn settle_wires<const AVX2: bool>(&self, i: &FetchIn, s: &mut FetchSettled, all_wires: bool) {
        s.rd = self.round::<AVX2>(i, all_wires);
        let rd = &s.rd;
        let r = &self.r;
        let o = &mut s.out;
        if r.active == 0 {
            // No fragment in the fetch register (most cycles of memory-bound traffic).
            o.texels = [[0; 4]; 8];
        } else if cfg!(target_arch = "x86_64") && AVX2 {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as in `round`.
            unsafe {
                texels_avx2(r, &i.bank_data, &mut o.texels)
            };
        } else {
            for k in 0..8 {
                o.texels[k] = if r.active & (1 << k) == 0 {
                    [0; 4]
                } else if r.fresh & (1 << k) != 0 {
                    self.slot_bank(i, k)
                } else {
                    r.hold[k]
                };
            }
        }
        o.pop = rd.go && rd.done;
        o.rd_en = rd.go;
        o.rd_addr = rd.rd_addr;
        o.out_valid = r.fetch_valid;
        o.alpha_f = r.alpha_f;
        o.beta_f = r.beta_f;
        o.alpha_c = r.alpha_c;
        o.beta_c = r.beta_c;
        o.gamma = r.gamma;
        o.tag = r.tag;
    }

    pub fn tick_fetch(&mut self, i: &FetchIn) {
        let s = self.settle(i);
        self.tick_settled(i, &s);
    }

    /// The rising edge with `i` applied, `s` settled for the same `i`.
    #[inline(always)]
    pub fn tick_settled(&mut self, i: &FetchIn, s: &FetchSettled) {
        let rd = &s.rd;
        self.stats.backpressure += (i.head_ready && !rd.free) as u64;
        self.stats.bank_conflicts += (rd.go && !rd.done) as u64;
        if rd.go && self.r.busy {
            for k in 0..8 {
                if self.r.fresh & (1 << k) != 0 {
                    self.r.hold[k] = self.slot_bank(i, k);
                }
            }
        }
        if !rd.free {
            return;
        }
        let c = &self.cfg;
        let h = &i.head;
        let last = rd.go && rd.done;
        let m = |v: u32, w: u32| if last { v & ((1u64 << w) - 1) as u32 } else { 0 };
        let r = &mut self.r;
        r.fetch_valid = last;
        r.srv = if rd.go { (if r.busy { r.srv } else { 0 }) | rd.served } else { r.srv };
        r.busy = rd.go && !rd.done;
        r.half = if rd.go { rd.half } else { 0 };
        r.bank = if rd.go { rd.bank } else { [0; 8] };
        r.active = if last { h.active } else { 0 };
        r.fresh = if rd.go { rd.served } else { 0 };
        r.alpha_f = m(h.alpha_f, c.weight_bits);
        r.beta_f = m(h.beta_f, c.weight_bits);
        r.alpha_c = m(h.alpha_c, c.weight_bits);
        r.beta_c = m(h.beta_c, c.weight_bits);
        r.gamma = m(h.gamma, c.lod_frac_bits);
        r.tag = m(h.tag, c.tag_bits);
    }

    /// The registers of `rtl/tex_fetch.v`, named as there (the VCD's `u_fetch` scope).
    pub fn register_values(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        let r = &self.r;
        let mut bank = Bits::zero(16);
        for k in 0..8 {
            bank.set_field(2 * k as u32, 2, r.bank[k] as u64);
        }
        vec![
            ("fetch_valid_q".into(), Bits::from_bool(r.fetch_valid)),
            ("busy_q".into(), Bits::from_bool(r.busy)),
            ("srv_q".into(), Bits::from_u64(8, r.srv as u64)),
            ("half_q".into(), Bits::from_u64(8, r.half as u64)),
            ("bank_q".into(), bank),
            ("active_q".into(), Bits::from_u64(8, r.active as u64)),
            ("fresh_q".into(), Bits::from_u64(8, r.fresh as u64)),
            ("hold_q".into(), texels(&r.hold)),
            ("alpha_f_q".into(), Bits::from_u64(c.weight_bits, r.alpha_f as u64)),
            ("beta_f_q".into(), Bits::from_u64(c.weight_bits, r.beta_f as u64)),
            ("alpha_c_q".into(), Bits::from_u64(c.weight_bits, r.alpha_c as u64)),
            ("beta_c_q".into(), Bits::from_u64(c.weight_bits, r.beta_c as u64)),
            ("gamma_q".into(), Bits::from_u64(c.lod_frac_bits, r.gamma as u64)),
            ("tag_q".into(), Bits::from_u64(c.tag_bits, r.tag as u64)),
        ]
    }
}

/// Texels packed as the RTL's buses: texel k at `[32k +: 32]`, R in the low byte.
pub fn texels(ts: &[Rgbt]) -> Bits {
    let mut b = Bits::zero(32 * ts.len() as u32);
    for (k, t) in ts.iter().enumerate() {
        b.set_field(32 * k as u32, 32, u32::from_le_bytes(*t) as u64);
    }
    b
}

fn packed(vals: &[u32], w: u32) -> Bits {
    let mut b = Bits::zero(vals.len() as u32 * w);
    for (k, v) in vals.iter().enumerate() {
        b.set_field(k as u32 * w, w, *v as u64);
    }
    b
}

impl Unit for FetchUnit {
    type Inputs = FetchIn;
    type Outputs = FetchOut;

    fn module_name(&self) -> &'static str {
        "tex_fetch"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        let (w, l) = (c.weight_bits, c.lod_frac_bits);
        vec![
            PortDef::input("head_ready_i", 1, "the FIFO head's lines are all filled"),
            PortDef::input("head_id_i", 8 * c.id_bits(), "entry {half, set, way} per slot"),
            PortDef::input("head_off_i", 8 * c.off_bits(), "texel offset in the line per slot"),
            PortDef::input("head_active_i", 8, "active slots"),
            PortDef::input("head_alpha_f_i", w, "fine u fraction"),
            PortDef::input("head_beta_f_i", w, "fine v fraction"),
            PortDef::input("head_alpha_c_i", w, "coarse u fraction"),
            PortDef::input("head_beta_c_i", w, "coarse v fraction"),
            PortDef::input("head_gamma_i", l, "LOD fraction"),
            PortDef::input("head_tag_i", c.tag_bits, "tag carried to the ALU"),
            PortDef::input("head_morton_i", 1, "the head's plane has the Morton bank function"),
            PortDef::output("pop_o", 1, "the head's last round goes: it leaves the FIFO"),
            PortDef::output("rd_en_o", 1, "a round goes: the banks read rd_addr_o"),
            PortDef::output("rd_addr_o", 8 * c.bank_addr_bits(), "bank address {set, way, offset>>2} per bank h*4+b"),
            PortDef::input("bank_data_i", 256, "the cache's bank output registers, bank h*4+b"),
            PortDef::output("out_valid_o", 1, "the fetch register holds a fragment for the ALU"),
            PortDef::input("out_ready_i", 1, "the ALU accepts this cycle"),
            PortDef::output("texels_o", 256, "fine quad t00,t10,t01,t11 then coarse; RGBT, R low"),
            PortDef::output("alpha_f_o", w, "fine u fraction"),
            PortDef::output("beta_f_o", w, "fine v fraction"),
            PortDef::output("alpha_c_o", w, "coarse u fraction"),
            PortDef::output("beta_c_o", w, "coarse v fraction"),
            PortDef::output("gamma_o", l, "LOD fraction"),
            PortDef::output("tag_o", c.tag_bits, "tag"),
        ]
    }

    fn reset(&mut self) {
        *self = FetchUnit::new(self.cfg).expect("a unit's config stays valid");
    }

    fn eval(&self, i: &FetchIn) -> FetchOut {
        self.eval_fetch(i)
    }

    fn tick(&mut self, i: &FetchIn) {
        self.tick_fetch(i);
    }

    fn input_ports(&self, i: &FetchIn) -> Vec<Bits> {
        let c = &self.cfg;
        let h = &i.head;
        let (w, l) = (c.weight_bits, c.lod_frac_bits);
        vec![
            Bits::from_bool(i.head_ready),
            packed(&h.id, c.id_bits()),
            packed(&h.off, c.off_bits()),
            Bits::from_u64(8, h.active as u64),
            Bits::from_u64(w, h.alpha_f as u64),
            Bits::from_u64(w, h.beta_f as u64),
            Bits::from_u64(w, h.alpha_c as u64),
            Bits::from_u64(w, h.beta_c as u64),
            Bits::from_u64(l, h.gamma as u64),
            Bits::from_u64(c.tag_bits, h.tag as u64),
            Bits::from_bool(h.morton),
            texels(&i.bank_data),
            Bits::from_bool(i.out_ready),
        ]
    }

    fn output_ports(&self, o: &FetchOut) -> Vec<Bits> {
        let c = &self.cfg;
        let (w, l) = (c.weight_bits, c.lod_frac_bits);
        vec![
            Bits::from_bool(o.pop),
            Bits::from_bool(o.rd_en),
            packed(&o.rd_addr, c.bank_addr_bits()),
            Bits::from_bool(o.out_valid),
            texels(&o.texels),
            Bits::from_u64(w, o.alpha_f as u64),
            Bits::from_u64(w, o.beta_f as u64),
            Bits::from_u64(w, o.alpha_c as u64),
            Bits::from_u64(w, o.beta_c as u64),
            Bits::from_u64(l, o.gamma as u64),
            Bits::from_u64(c.tag_bits, o.tag as u64),
        ]
    }

    fn registers(&self) -> Vec<(String, Bits)> {
        self.register_values()
    }
}

/// Random traffic for the fetch alone: FIFO heads that wait a random time for their lines
/// and stay until popped (random entries and offsets, so banks collide; every layout's
/// bank function; the coarse quad skipped now and then), bank output registers that take
/// new random texels at every read, and random ALU backpressure.
pub struct FetchStimulus {
    cfg: FetchConfig,
    rng: SplitMix64,
    drv: tex_sim::stim::Driver<Head>,
    /// The head offered, and the cycles before its lines are ready.
    head: Option<(Head, u32)>,
    bank: [Rgbt; 8],
    last: FetchIn,
    tag: u32,
}

impl FetchStimulus {
    pub fn new(cfg: FetchConfig, seed: u64) -> FetchStimulus {
        FetchStimulus {
            cfg,
            rng: SplitMix64::new(seed ^ 0xfe7c),
            drv: tex_sim::stim::Driver::new(seed, 2000),
            head: None,
            bank: [[0; 4]; 8],
            last: FetchIn::default(),
            tag: 0,
        }
    }

    fn random_head(c: &FetchConfig, r: &mut SplitMix64) -> Head {
        let mut h = Head {
            active: if r.chance(30) { 0x0f } else { 0xff },
            alpha_f: r.bits(c.weight_bits) as u32,
            beta_f: r.bits(c.weight_bits) as u32,
            alpha_c: r.bits(c.weight_bits) as u32,
            beta_c: r.bits(c.weight_bits) as u32,
            gamma: r.bits(c.lod_frac_bits) as u32,
            morton: r.chance(30),
            ..Default::default()
        };
        let t = c.tile_bits;
        for lvl in 0..2 {
            let id = r.bits(c.id_bits()) as u32;
            if r.chance(50) {
                // A 2x2 footprint in one line, row by row (a tiled or linear quad).
                let (x, y) = (r.bits(t) as u32 & !1, r.bits(t) as u32 & !1);
                for q in 0..4u32 {
                    h.id[4 * lvl + q as usize] = id;
                    h.off[4 * lvl + q as usize] = (y + q / 2) << t | (x + q % 2);
                }
            } else {
                for q in 0..4 {
                    h.id[4 * lvl + q] = if r.chance(70) { id } else { r.bits(c.id_bits()) as u32 };
                    h.off[4 * lvl + q] = r.bits(c.off_bits()) as u32;
                }
            }
        }
        h
    }
}

impl Stimulus<FetchUnit> for FetchStimulus {
    fn next(&mut self) -> FetchIn {
        let c = self.cfg;
        let d = self.drv.next(|r| FetchStimulus::random_head(&c, r));
        if self.head.is_none() && d.in_valid {
            let mut h = d.txn;
            h.tag = self.tag & ((1u64 << c.tag_bits) - 1) as u32;
            self.tag = self.tag.wrapping_add(1);
            self.head = Some((h, self.rng.below(4) as u32));
        }
        let mut i = FetchIn { out_ready: d.out_ready, bank_data: self.bank, ..Default::default() };
        match &mut self.head {
            Some((h, wait)) => {
                i.head = *h;
                i.head_ready = *wait == 0;
                *wait = wait.saturating_sub(1);
            }
            // No head: the FIFO slot's stale contents, ready low.
            None => i.head = FetchStimulus::random_head(&c, &mut self.rng),
        }
        self.last = i;
        i
    }

    fn observe(&mut self, o: &FetchOut) {
        // The driver's transaction is taken when the head leaves.
        self.drv.observe(o.pop || self.head.is_none());
        if o.pop {
            self.head = None;
        }
        if o.rd_en {
            for b in self.bank.iter_mut() {
                *b = (self.rng.next_u64() as u32).to_le_bytes();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiled_quad_is_one_round_and_a_linear_column_pair_is_two() {
        let cfg = FetchConfig::default();
        let mut f = FetchUnit::new(cfg).unwrap();
        let mut h = Head { active: 0x0f, ..Default::default() };
        // Tiled 2x2 at (2, 2): offsets 18, 19, 26, 27 fall in four banks.
        h.off[..4].copy_from_slice(&[18, 19, 26, 27]);
        let i = FetchIn { head_ready: true, head: h, out_ready: true, ..Default::default() };
        let o = f.eval_fetch(&i);
        assert!(o.pop && o.rd_en, "one round serves a tiled quad");
        // Two rows 16 texels apart in a linear line: rows 0 and 2 share o[3] parity, so the
        // two texels of a column share a bank.
        h.off[..4].copy_from_slice(&[0, 1, 16, 17]);
        let i = FetchIn { head: h, ..i };
        let o = f.eval_fetch(&i);
        assert!(o.rd_en && !o.pop, "the second row waits for a second round");
        f.tick_fetch(&i);
        let o = f.eval_fetch(&i);
        assert!(o.pop, "the second round serves the rest");
        assert_eq!(f.stats.bank_conflicts, 1);
    }
}
