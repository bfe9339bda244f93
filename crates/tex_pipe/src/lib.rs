//! The whole texture pipeline as a cycle model of `rtl/tex_pipe.v` (docs/ARCHITECTURE.md
//! section 13): the five units, each its own model, wired as the RTL wires them and
//! nothing else: address generator (`tex_addr_gen`) -> texel cache (`tex_cache::unit`:
//! tag stage, fragment FIFO, fills, banks) -> four-texel fetch (`tex_fetch`, both levels
//! in the same clock) -> trilinear ALU (`tex_trilinear`) -> contour unit (`tex_contour`),
//! with the memory port at the edge of the unit. The cache follows Igehy et al. 1998: tags are checked and
//! lines allocated ahead of the data, fragments wait in an in-order FIFO while their lines
//! arrive, and a per-line reference count keeps a line from being replaced while a queued
//! fragment still needs it.
//!
//! [`PipeUnit`] is a [`tex_sim::Unit`]: co-simulation drives it and the RTL from the same
//! inputs, memory responses included ([`mem::Memory`] runs in the harness). [`run`] couples
//! it to the memory model for a whole fragment stream.

// Slot loops index several per-slot arrays by the hardware slot number k, as the RTL does.
#![allow(clippy::needless_range_loop)]

pub mod unit;

/// The memory model lives with the cache, whose memory port it answers.
pub use tex_cache::mem;

use mem::{MemConfig, MemIn, Memory};
use serde::{Deserialize, Serialize};
use tex_addr_gen::unit::{AddrGenIn, AddrGenUnit, Fragment};
use tex_addr_gen::{AddrConfig, PlaneState};
pub use tex_cache::assoc::{CacheConfig, Policy};
pub use tex_cache::unit::bank_of;
use tex_cache::unit::{CacheIn, CacheSettled, CacheUnit, CacheUnitConfig};
use tex_classify::unit::{ClassifyConfig, ClassifyIn, ClassifyUnit};
use tex_contour::{ContourConfig, ContourIn, ContourTxn, ContourUnit};
use tex_fetch::{FetchConfig, FetchIn, FetchSettled, FetchUnit};
use tex_sim::Unit;
use tex_trilinear::{AluConfig, TrilinearIn, TrilinearUnit, Weights};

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
    /// The ALU's tag carries `{contour, lod, classify, id}` to the contour unit (15.9).
    pub fn alu(&self) -> AluConfig {
        let a = &self.addr;
        AluConfig {
            texel_bits: 8,
            weight_bits: a.weight_bits,
            lod_frac_bits: a.lod_frac_bits,
            guard_bits: self.guard_bits,
            tag_bits: 2 + a.lod_bits() + a.tag_bits,
        }
    }

    /// The contour unit's tag is `{classify, id}` (15.9).
    pub fn contour(&self) -> ContourConfig {
        let a = &self.addr;
        ContourConfig {
            texel_bits: 8,
            guard_bits: self.guard_bits,
            lod_int_bits: a.lod_int_bits,
            lod_frac_bits: a.lod_frac_bits,
            tag_bits: a.tag_bits + 1,
        }
    }

    /// The functional pipeline at this pipeline's widths, textures stored in `layout`: what
    /// `tmu run`, the vectors and the studies check the cycle model against.
    pub fn functional(&self, layout: tex_addr_gen::Layout) -> tex_func::pipeline::PipeConfig {
        tex_func::pipeline::PipeConfig { addr: self.addr, alu: self.alu(), contour: self.contour(), layout }
    }

    /// The classification unit's parameters (`u_classify`): its tag is the fragment id.
    pub fn classify(&self) -> ClassifyConfig {
        ClassifyConfig { texel_bits: 8, tag_bits: self.addr.tag_bits }
    }

    /// The cache unit's parameters (`u_cache` in `rtl/tex_pipe.v`): its fragment id is
    /// `{classify, id}` (15.9).
    pub fn cache_unit(&self) -> CacheUnitConfig {
        let a = &self.addr;
        CacheUnitConfig {
            addr_bits: a.addr_bits,
            weight_bits: a.weight_bits,
            lod_int_bits: a.lod_int_bits,
            lod_frac_bits: a.lod_frac_bits,
            tag_bits: a.tag_bits + 1,
            set_bits: self.set_bits(),
            ways: self.cache.ways,
            policy: self.cache.policy,
            fifo_depth: self.fifo_depth,
            tile_bits: a.tile_bits,
        }
    }

    /// The fetch unit's parameters (`u_fetch`): its tag is the ALU's `{contour, lod, id}`.
    pub fn fetch(&self) -> FetchConfig {
        let a = &self.addr;
        FetchConfig {
            weight_bits: a.weight_bits,
            lod_frac_bits: a.lod_frac_bits,
            set_bits: self.set_bits(),
            ways: self.cache.ways,
            tag_bits: self.alu().tag_bits,
            tile_bits: a.tile_bits,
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
        if 2 + self.addr.lod_bits() + self.addr.tag_bits > 32 {
            return Err("the ALU tag {contour, lod, classify, id} must fit 32 bits".into());
        }
        self.cache_unit().validate()?;
        self.fetch().validate()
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
    /// The classification table's write port (`cls_valid_i`, `cls_index_i`,
    /// `cls_data_i`, 15.9).
    pub cls_valid: bool,
    pub cls_index: u32,
    pub cls_data: u32,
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

/// The inputs of every unit in a cycle: `rtl/tex_pipe.v`'s wires.
#[derive(Default)]
struct Wires {
    out: PipeOut,
    ag: AddrGenIn,
    cache: CacheIn,
    cs: CacheSettled,
    fetch: FetchIn,
    fs: FetchSettled,
    tri: TrilinearIn,
    con: ContourIn,
    cls: ClassifyIn,
}

/// The five units (and the classification table), apart from the wires they settle: the
/// clock edge borrows the units mutably and the settled wires at the same time.
struct Units {
    ag: AddrGenUnit,
    cache: CacheUnit,
    fetch: FetchUnit,
    tri: TrilinearUnit,
    con: ContourUnit,
    cls: ClassifyUnit,
}

/// The wires of the last settle, and the inputs they were settled for (`None`: stale).
struct Memo {
    key: Option<PipeIn>,
    w: Wires,
}

/// The whole pipeline: the five units, wired as `rtl/tex_pipe.v` wires them.
pub struct PipeUnit {
    cfg: PipeConfig,
    u: Units,
    cycles: u64,
    fragments_in: u64,
    fragments: u64,
    /// The wires, settled in place (no per-cycle copy of the kilobyte of wires): `eval`
    /// settles them and keys them with its inputs, and the `tick` that follows with the
    /// same inputs (the lock-step and benchmark loops) applies them instead of settling the
    /// cycle a second time. Every `&mut` method clears the key before the state changes,
    /// so the wires never outlive the state they were settled from.
    memo: std::cell::RefCell<Memo>,
    /// The clock runs in the copy built for AVX2 and BMI2 (`x86_64_v3`): the CPU has them
    /// and `set_portable` has not asked for the portable build. The two copies are the
    /// same source; a test runs both on the same traffic and compares every output.
    v3: bool,
}

/// The CPU runs the `x86_64_v3` copy of the clock.
fn has_v3() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("bmi1")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("lzcnt")
            && std::arch::is_x86_feature_detected!("popcnt")
            && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl PipeUnit {
    pub fn new(cfg: PipeConfig) -> Result<PipeUnit, String> {
        cfg.validate()?;
        Ok(PipeUnit {
            cfg,
            u: Units {
                ag: AddrGenUnit::new(cfg.addr),
                cache: CacheUnit::new(cfg.cache_unit())?,
                fetch: FetchUnit::new(cfg.fetch())?,
                tri: TrilinearUnit::new(cfg.alu()),
                con: ContourUnit::new(cfg.contour()),
                cls: ClassifyUnit::new(cfg.classify()),
            },
            cycles: 0,
            fragments_in: 0,
            fragments: 0,
            memo: std::cell::RefCell::new(Memo { key: None, w: Wires::default() }),
            v3: has_v3(),
        })
    }

    /// Runs the clock in the portable build (`true`) or, where the CPU allows, in the one
    /// built for AVX2 and BMI2 (`false`, the default): a test hook, both give the same
    /// outputs.
    pub fn set_portable(&mut self, portable: bool) {
        self.v3 = !portable && has_v3();
    }

    /// Whether the clock runs in the copy built for AVX2 and BMI2.
    pub fn runs_v3(&self) -> bool {
        self.v3
    }

    pub fn config(&self) -> &PipeConfig {
        &self.cfg
    }

    /// Writes a plane straight into the address generator's table (what 33 writes on the
    /// configuration port do).
    pub fn load_plane(&mut self, plane: usize, p: &PlaneState) {
        self.memo.get_mut().key = None;
        self.u.ag.load_plane(plane, p);
    }

    /// Writes the classification table straight (what its write port does, one entry a
    /// cycle).
    pub fn load_table(&mut self, entries: &[u32]) {
        self.memo.get_mut().key = None;
        let e: Vec<u64> = entries.iter().map(|&w| w as u64).collect();
        self.u.cls.load_table(&e);
    }

    /// The counters so far: the pipeline's own and its units'.
    pub fn stats(&self) -> PipeStats {
        let c = &self.u.cache.stats;
        let f = &self.u.fetch.stats;
        PipeStats {
            cycles: self.cycles,
            fragments_in: self.fragments_in,
            fragments: self.fragments,
            refs_by_level: c.refs_by_level,
            hits_by_level: c.hits_by_level,
            cold: c.cold,
            capacity: c.capacity,
            conflict: c.conflict,
            bytes_filled: c.bytes_filled,
            mem_busy_cycles: 0,
            stall_mem_queue: c.stall_mem_queue,
            stall_victim: c.stall_victim,
            stall_second_miss: c.stall_second_miss,
            stall_fifo_full: c.stall_fifo_full,
            head_waiting_fill: c.head_waiting_fill,
            fetch_backpressure: f.backpressure,
            fetch_bank_conflicts: f.bank_conflicts,
        }
    }

    /// One cycle: the outputs settled for `i`, then the clock edge.
    pub fn step(&mut self, i: &PipeIn) -> PipeOut {
        #[cfg(target_arch = "x86_64")]
        if self.v3 {
            // SAFETY: `v3` is set only where the CPU has every feature `step_v3` enables.
            return unsafe { self.step_v3(i) };
        }
        self.step_with::<false>(i)
    }

    /// `step`; with `V3` set the CPU has AVX2 (the callers are the `_v3` functions).
    #[inline(always)]
    fn step_with<const V3: bool>(&mut self, i: &PipeIn) -> PipeOut {
        let m = self.memo.get_mut();
        m.key = None;
        settle::<V3>(&self.cfg, &self.u, i, &mut m.w);
        self.apply::<V3>(i);
        self.memo.get_mut().w.out
    }

    /// `Unit::eval`: the settled outputs, the wires kept for the `tick` that follows.
    #[inline(always)]
    pub(crate) fn eval_memo<const V3: bool>(&self, i: &PipeIn) -> PipeOut {
        let mut m = self.memo.borrow_mut();
        settle::<V3>(&self.cfg, &self.u, i, &mut m.w);
        m.key = Some(*i);
        m.w.out
    }

    /// `Unit::tick`: the clock edge, with the wires `eval` settled for the same inputs.
    #[inline(always)]
    pub(crate) fn tick_memo<const V3: bool>(&mut self, i: &PipeIn) {
        let m = self.memo.get_mut();
        if m.key.take().is_none_or(|k| k != *i) {
            settle::<V3>(&self.cfg, &self.u, i, &mut m.w);
        }
        self.apply::<V3>(i);
    }

    /// The clock edge of every unit, with the wires settled in the memo for `i`.
    #[inline(always)]
    fn apply<const V3: bool>(&mut self, i: &PipeIn) {
        let w = &self.memo.get_mut().w;
        let u = &mut self.u;
        self.cycles += 1;
        self.fragments += (w.out.out_valid && i.out_ready) as u64;
        self.fragments_in += (i.in_valid && w.out.in_ready) as u64;
        u.con.tick(&w.con);
        // SAFETY: as in `settle`.
        unsafe { u.tri.tick_in::<V3>(&w.tri) };
        u.fetch.tick_settled(&w.fetch, &w.fs);
        // SAFETY: as in `settle`.
        unsafe { u.cache.tick_settled_in::<V3>(&w.cache, &w.cs) };
        // SAFETY: as in `settle`.
        unsafe { u.ag.tick_in::<V3>(&w.ag) };
        u.cls.tick(&w.cls);
    }
}

/// The cycle model built for AVX2 and BMI2: the same functions, inlined into these
/// (the units' `eval`, `tick`, `settle_into` and `tick_settled`, the stage functions and
/// the helpers they call are `#[inline(always)]` for it; one left out runs in its
/// portable build), compiled with those features: 13% fewer instructions a cycle on the
/// default scene (docs/ARCHITECTURE.md section 11). The fast path dispatches the same way
/// (`tex_func::fast`).
#[cfg(target_arch = "x86_64")]
impl PipeUnit {
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt,fma")]
    unsafe fn step_v3(&mut self, i: &PipeIn) -> PipeOut {
        self.step_with::<true>(i)
    }

    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt,fma")]
    pub(crate) unsafe fn eval_v3(&self, i: &PipeIn) -> PipeOut {
        self.eval_memo::<true>(i)
    }

    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt,fma")]
    pub(crate) unsafe fn tick_v3(&mut self, i: &PipeIn) {
        self.tick_memo::<true>(i)
    }
}

/// Settles every wire of the cycle into `w`, back to front: the contour unit's and the
/// ALU's ready, the cache's registered outputs (head, banks, memory port), the fetch,
/// then the address generator, whose out_ready is the cache's in_ready. In place: the
/// wires are a kilobyte, and returning and keeping them by value copied them three times
/// a cycle.
#[inline(always)]
fn settle<const V3: bool>(cfg: &PipeConfig, u: &Units, i: &PipeIn, w: &mut Wires) {
    // The ALU tag {contour, lod, classify, id}: the contour unit's tag is {classify, id}.
    let tb = cfg.addr.tag_bits + 1;
    let lb = cfg.addr.lod_bits();
    let c_probe = u.con.eval(&ContourIn { out_ready: i.out_ready, ..Default::default() });
    let t_probe = u.tri.eval(&TrilinearIn { out_ready: c_probe.in_ready, ..Default::default() });
    w.con = ContourIn {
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
    // The cache's outputs depend on its registers and mem_req_ready_i only.
    // Its head and bank outputs straight into the fetch's inputs (`w.cs.out.head` and
    // `w.cs.out.bank_data` are not written).
    u.cache.settle_into_fetch(i.mem.req_ready, &mut w.cs, &mut w.fetch.head, &mut w.fetch.bank_data);
    let co = &w.cs.out;
    w.fetch.head_ready = co.head_ready;
    w.fetch.out_ready = t_probe.in_ready;
    // The cache reads rd_addr only while rd_en.
    // SAFETY: `V3` is set only in the `_v3` functions, which run only where the CPU has
    // every feature they enable, AVX2 among them.
    unsafe { u.fetch.settle_into_read_on_rd_en::<V3>(&w.fetch, &mut w.fs) };
    let fo = &w.fs.out;
    let tri = &mut w.tri;
    tri.in_valid = fo.out_valid;
    if fo.texels == [[0; 4]; 8] {
        // An empty fetch register (most cycles of memory-bound traffic): 32 zero bytes.
        tri.txn.texels = Default::default();
    } else {
        for k in 0..8 {
            tri.txn.texels[k / 4][k % 4] = fo.texels[k].map(u32::from);
        }
    }
    tri.txn.weights =
        Weights { alpha_f: fo.alpha_f, beta_f: fo.beta_f, alpha_c: fo.alpha_c, beta_c: fo.beta_c, gamma: fo.gamma };
    tri.txn.tag = fo.tag;
    tri.out_ready = c_probe.in_ready;
    w.ag = AddrGenIn {
        cfg_valid: i.cfg_valid,
        cfg_addr: i.cfg_addr,
        cfg_data: i.cfg_data,
        in_valid: i.in_valid,
        frag: i.frag,
        out_ready: co.in_ready,
    };
    let ao = u.ag.eval(&w.ag);
    let cache = &mut w.cache;
    cache.in_valid = ao.out_valid;
    cache.frag = ao.out;
    cache.id = ao.tag | (ao.out.classify as u32) << cfg.addr.tag_bits;
    cache.mem = i.mem;
    cache.pop = fo.pop;
    cache.rd_en = fo.rd_en;
    cache.rd_addr = fo.rd_addr;
    let c_out = u.con.eval(&w.con);
    // The contour unit's tag is {classify, id}: u_classify takes both (15.9).
    let id_bits = cfg.addr.tag_bits;
    w.cls = ClassifyIn {
        cls_valid: i.cls_valid,
        cls_index: i.cls_index,
        cls_data: i.cls_data as u64,
        in_valid: c_out.out_valid,
        rgbt: c_out.rgbt,
        classify: (c_out.tag >> id_bits) & 1 == 1,
        tag: c_out.tag & ((1 << id_bits) - 1),
        out_ready: i.out_ready,
    };
    let k_out = u.cls.eval(&w.cls);
    w.out = PipeOut {
        in_ready: ao.in_ready,
        out_valid: k_out.out_valid,
        out_rgbt: k_out.rgbt,
        out_id: k_out.tag,
        mem_req_valid: co.mem_req_valid,
        mem_req_line: co.mem_req_line,
        mem_req_id: co.mem_req_id,
        mem_rsp_ready: co.mem_rsp_ready,
    };
}

/// Runs a whole fragment stream with every plane preloaded, the memory model on the
/// memory port and the output always ready; returns the colours in fragment order and
/// the counters.
pub fn run(
    cfg: PipeConfig,
    scene: &tex_addr_gen::driver::ProgrammedScene,
    frags: &[Fragment],
    progress: impl FnMut(u64),
) -> Result<(Vec<[u32; 4]>, PipeStats), String> {
    struct Slice<'a> {
        frags: &'a [Fragment],
        next: usize,
        out: Vec<[u32; 4]>,
    }
    impl FragmentStream for Slice<'_> {
        fn next_fragment(&mut self) -> Result<Option<Fragment>, String> {
            self.next += 1;
            Ok(self.frags.get(self.next - 1).copied())
        }
        fn output(&mut self, _k: u64, rgbt: [u32; 4]) -> Result<(), String> {
            self.out.push(rgbt);
            Ok(())
        }
    }
    let mut s = Slice { frags, next: 0, out: Vec::with_capacity(frags.len()) };
    let st = run_stream(cfg, scene, &mut s, progress)?;
    Ok((s.out, st))
}

/// Where [`run_stream`] takes its fragments from and gives their colours to: a renderer
/// that streams its frame hands the pipeline a band at a time and checks each colour as it
/// leaves, so nothing of the frame is held but the band and what is in flight.
pub trait FragmentStream {
    /// The next fragment in order, `None` after the last (then never asked again).
    fn next_fragment(&mut self) -> Result<Option<Fragment>, String>;
    /// The colour of the `k`-th fragment given (from 0, in order).
    fn output(&mut self, k: u64, rgbt: [u32; 4]) -> Result<(), String>;
}

/// A scene's fragments straight from the rasteriser, band by band
/// ([`tex_func::frame`]), in the rasterisation order of `tile` x `tile` screen tiles: what
/// a sweep or a throughput study feeds the cycle model, holding one band of the frame, not
/// the frame. The colours are counted and dropped.
pub struct SceneFragments<'a> {
    scene: &'a tex_scene::LoadedScene,
    tile: u32,
    bands: Box<dyn Iterator<Item = std::ops::Range<u32>> + 'a>,
    queue: std::collections::VecDeque<tex_scene::Fragment>,
    /// Fragments given to the pipeline so far.
    pub given: u64,
    /// Colours it gave back.
    pub outputs: u64,
}

impl<'a> SceneFragments<'a> {
    pub fn new(scene: &'a tex_scene::LoadedScene, tile: u32) -> SceneFragments<'a> {
        SceneFragments {
            scene,
            tile,
            bands: Box::new(tex_func::frame::bands(scene.height(), tile)),
            queue: Default::default(),
            given: 0,
            outputs: 0,
        }
    }
}

impl FragmentStream for SceneFragments<'_> {
    fn next_fragment(&mut self) -> Result<Option<Fragment>, String> {
        while self.queue.is_empty() {
            let Some(rows) = self.bands.next() else { return Ok(None) };
            self.queue = tex_func::frame::band_fragments(self.scene, rows, self.tile).into();
        }
        self.given += 1;
        Ok(self.queue.pop_front().as_ref().map(tex_func::pipeline::addr_gen_fragment))
    }

    fn output(&mut self, _k: u64, _rgbt: [u32; 4]) -> Result<(), String> {
        self.outputs += 1;
        Ok(())
    }
}

/// [`run`] on fragments pulled from `stream` as the pipeline takes them. The cycles and
/// counters are those of [`run`] on the same fragments: the pipeline sees the same offers
/// on the same cycles. A pipeline that gives no colour for `1000 + 8 (latency + jitter +
/// 64) (FIFO depth + 16)` cycles while fragments are in flight or offered has deadlocked:
/// an error.
pub fn run_stream(
    cfg: PipeConfig,
    scene: &tex_addr_gen::driver::ProgrammedScene,
    stream: &mut impl FragmentStream,
    mut progress: impl FnMut(u64),
) -> Result<PipeStats, String> {
    let planes: Vec<PlaneState> = scene.planes.iter().map(|p| p.state.clone()).collect();
    let mut p = PipeUnit::new(cfg)?;
    for (k, pl) in planes.iter().enumerate() {
        p.load_plane(k, pl);
    }
    p.load_table(&scene.class_table);
    let mut mem =
        Memory::new(cfg.mem, std::sync::Arc::from(scene.memory.as_slice()), std::sync::Arc::new(scene.tc1.clone()))
            .with_line_texels(cfg.addr.line_texels());
    let mut got = 0u64;
    let mut next = 0u64;
    let stall_limit = 1000 + 8 * (cfg.mem.latency + cfg.mem.jitter + 64) * (cfg.fifo_depth as u64 + 16);
    let mut last_out = 0u64;
    let mask = (1u64 << cfg.addr.tag_bits) - 1;
    let mut pending: Option<Fragment> = None;
    let mut ended = false;
    loop {
        if pending.is_none() && !ended {
            pending = stream.next_fragment()?;
            ended = pending.is_none();
        }
        if ended && got == next {
            break;
        }
        let offer = pending.map(|f| Fragment { tag: (next & mask) as u32, ..f });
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
            pending = None;
        }
        mem.tick(o.mem_req_valid.then_some((o.mem_req_line, o.mem_req_id)), o.mem_rsp_ready);
        if o.out_valid {
            // Outputs come in order: the id is the fragment's index modulo 2^TAG_BITS.
            debug_assert_eq!(o.out_id as u64, got & mask);
            stream.output(got, o.out_rgbt)?;
            got += 1;
            last_out = p.cycles;
            if got.is_multiple_of(65536) {
                progress(got);
            }
        }
        if p.cycles - last_out > stall_limit {
            return Err(format!(
                "pipeline made no progress: {got} of {next} fragments out, none for {stall_limit} cycles (at cycle {})",
                p.cycles
            ));
        }
    }
    let mut st = p.stats();
    st.mem_busy_cycles = mem.busy_cycles;
    Ok(st)
}

#[cfg(test)]
mod tests;
