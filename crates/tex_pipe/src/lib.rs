//! The whole texture pipeline as a cycle model (docs/ARCHITECTURE.md section 13): address
//! generator -> texel cache tag stage -> fragment FIFO -> four-texel fetch (both levels in
//! parallel) -> trilinear ALU -> contour unit, with the memory model on the cache's miss
//! port. The cache follows Igehy et al.: tags are checked and lines allocated ahead of the
//! data, fragments wait in an in-order FIFO while their lines arrive, and a per-line
//! reference count keeps a line from being replaced while a queued fragment still needs it.
//!
//! This is the model the RTL of issue 4 will be checked against; the RTL does not exist yet.

pub mod mem;

use mem::{MemConfig, Memory};
use serde::Serialize;
use std::collections::VecDeque;
use tex_addr_gen::unit::{AddrGenIn, AddrGenUnit, Fragment};
use tex_addr_gen::{AddrConfig, AddrOut, PlaneState};
use tex_cache::assoc::{CacheConfig, Policy};
use tex_cache::{StackDistance, LINE_TEXELS};
use tex_contour::{ContourConfig, ContourIn, ContourTxn, ContourUnit};
use tex_sim::Unit;
use tex_texture::Rgbt;
use tex_trilinear::{AluConfig, TrilinearIn, TrilinearTxn, TrilinearUnit, Weights};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PipeConfig {
    pub addr: AddrConfig,
    pub alu: AluConfig,
    pub contour: ContourConfig,
    pub cache: CacheConfig,
    pub fifo_depth: usize,
    pub mem: MemConfig,
}

impl Default for PipeConfig {
    fn default() -> Self {
        PipeConfig {
            addr: AddrConfig::default(),
            // The ALU's tag carries {contour, lod, fragment id} to the contour unit.
            alu: AluConfig { tag_bits: 32, ..Default::default() },
            contour: ContourConfig::default(),
            cache: CacheConfig { size_bytes: 16 * 1024, ways: 4, policy: Policy::Lru, split_by_level: true },
            fifo_depth: 128,
            mem: MemConfig::default(),
        }
    }
}

/// Counters of a run (section 13.5).
#[derive(Clone, Debug, Default, Serialize)]
pub struct PipeStats {
    pub cycles: u64,
    pub fragments: u64,
    pub refs_by_level: [u64; 2],
    pub hits_by_level: [u64; 2],
    pub cold: u64,
    pub capacity: u64,
    pub conflict: u64,
    pub bytes_filled: u64,
    pub mem_busy_cycles: u64,
    pub stall_victim: u64,
    pub stall_mem_queue: u64,
    pub stall_fifo_full: u64,
    pub head_waiting_fill: u64,
    pub fetch_backpressure: u64,
}

#[derive(Clone, Debug)]
struct Way {
    tag: Option<u64>,
    filled: bool,
    refs: u32,
    data: Vec<Rgbt>,
}

#[derive(Clone, Debug)]
struct Set {
    ways: Vec<Way>,
    /// Most recently used first.
    order: Vec<usize>,
    fifo: usize,
    tree: Vec<bool>,
}

#[derive(Clone, Copy, Debug)]
struct Ref {
    line: u64,
    set: usize,
    coarse: bool,
    way: Option<usize>,
}

#[derive(Clone, Debug)]
struct Tagged {
    addr: AddrOut,
    id: u32,
    refs: Vec<Ref>,
}

/// The pipeline around one scene's texel memory and plane table.
pub struct Pipe<'a> {
    cfg: PipeConfig,
    memory_image: &'a [Rgbt],
    ag: AddrGenUnit,
    sets: Vec<Set>,
    shadow: StackDistance,
    tag_stage: Option<Tagged>,
    fifo: VecDeque<Tagged>,
    fetch: Option<TrilinearTxn>,
    tri: TrilinearUnit,
    con: ContourUnit,
    mem: Memory,
    /// The (set, way) each outstanding request fills, in request order (the memory
    /// returns lines in order).
    fills: VecDeque<(usize, usize)>,
    cycle: u64,
    pub stats: PipeStats,
}

fn touch(set: &mut Set, way: usize, policy: Policy, ways: usize) {
    match policy {
        Policy::Lru => {
            let p = set.order.iter().position(|&w| w == way).expect("way");
            set.order.remove(p);
            set.order.insert(0, way);
        }
        Policy::Fifo => {}
        Policy::Plru => {
            let (mut node, mut lo, mut hi) = (1usize, 0usize, ways);
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                let right = way >= mid;
                set.tree[node] = !right;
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

/// The victim among ways no queued fragment references (section 13.2).
fn victim(set: &mut Set, policy: Policy, ways: usize) -> Option<usize> {
    let free = |w: &Way| w.refs == 0;
    if let Some(w) = set.ways.iter().position(|w| w.tag.is_none()) {
        return Some(w);
    }
    match policy {
        Policy::Lru => set.order.iter().rev().copied().find(|&w| free(&set.ways[w])),
        Policy::Fifo => {
            let w = (0..ways).map(|k| (set.fifo + k) % ways).find(|&w| free(&set.ways[w]))?;
            set.fifo = (w + 1) % ways;
            Some(w)
        }
        Policy::Plru => {
            let (mut node, mut lo, mut hi) = (1usize, 0usize, ways);
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                let right = set.tree[node];
                node = node * 2 + right as usize;
                if right {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            if free(&set.ways[lo]) {
                Some(lo)
            } else {
                set.ways.iter().position(free)
            }
        }
    }
}

impl<'a> Pipe<'a> {
    pub fn new(cfg: PipeConfig, planes: &[PlaneState], memory_image: &'a [Rgbt]) -> Result<Pipe<'a>, String> {
        cfg.cache.validate()?;
        if cfg.fifo_depth == 0 {
            return Err("fifo_depth must be at least 1".into());
        }
        let mut ag = AddrGenUnit::new(cfg.addr);
        for (k, p) in planes.iter().enumerate() {
            ag.load_plane(k, p);
        }
        let halves = if cfg.cache.split_by_level { 2 } else { 1 };
        let ways = cfg.cache.ways;
        let set = Set {
            ways: vec![Way { tag: None, filled: false, refs: 0, data: vec![[0; 4]; LINE_TEXELS as usize] }; ways],
            order: (0..ways).collect(),
            fifo: 0,
            tree: vec![false; ways.max(2)],
        };
        Ok(Pipe {
            cfg,
            memory_image,
            ag,
            sets: vec![set; halves * cfg.cache.sets()],
            shadow: StackDistance::new(),
            tag_stage: None,
            fifo: VecDeque::new(),
            fetch: None,
            tri: TrilinearUnit::new(cfg.alu),
            con: ContourUnit::new(cfg.contour),
            mem: Memory::new(cfg.mem),
            fills: VecDeque::new(),
            cycle: 0,
            stats: PipeStats::default(),
        })
    }

    fn refs_of(&self, a: &AddrOut) -> Vec<Ref> {
        let nsets = self.cfg.cache.sets();
        tex_cache::assoc::fragment_refs(a)
            .into_iter()
            .map(|(line, level, coarse)| {
                let half = if self.cfg.cache.split_by_level { (level & 1) as usize } else { 0 };
                Ref { line, set: half * nsets + (line as usize & (nsets - 1)), coarse, way: None }
            })
            .collect()
    }

    /// The trilinear transaction of the FIFO head, read from the cache's data banks.
    fn read_texels(&self, t: &Tagged) -> TrilinearTxn {
        let mut texels = [[[0u32; 4]; 4]; 2];
        for (k, &addr) in t.addr.addr.iter().enumerate() {
            let coarse = k >= 4;
            if coarse && t.addr.gamma == 0 {
                continue;
            }
            let line = addr as u64 / LINE_TEXELS;
            let r =
                t.refs.iter().find(|r| r.line == line && r.coarse == coarse).expect("every texel's line is referenced");
            let way = &self.sets[r.set].ways[r.way.expect("resolved")];
            texels[k / 4][k % 4] = way.data[(addr as u64 % LINE_TEXELS) as usize].map(u32::from);
        }
        let a = &t.addr;
        let tag = (t.id & 0xffff) | ((a.lod & 0x1fff) << 16) | ((a.contour as u32) << 29);
        TrilinearTxn {
            texels,
            weights: Weights {
                alpha_f: a.alpha_f,
                beta_f: a.beta_f,
                alpha_c: a.alpha_c,
                beta_c: a.beta_c,
                gamma: a.gamma,
            },
            tag,
        }
    }

    /// One cycle; `next` is the fragment offered to the address generator (if any).
    /// Returns whether it was accepted, and the pipeline's output this cycle
    /// (fragment id, RGBT).
    pub fn step(&mut self, next: Option<Fragment>) -> (bool, Option<(u32, [u32; 4])>) {
        let now = self.cycle;
        let policy = self.cfg.cache.policy;
        let ways = self.cfg.cache.ways;
        // Back to front: who can accept this cycle.
        let c_ready = self.con.eval(&ContourIn { out_ready: true, ..Default::default() }).in_ready;
        let t_out = self.tri.eval(&TrilinearIn { out_ready: c_ready, ..Default::default() });
        let f_ready = self.fetch.is_none() || t_out.in_ready;
        let head_ready = self
            .fifo
            .front()
            .is_some_and(|h| h.refs.iter().all(|r| self.sets[r.set].ways[r.way.expect("resolved")].filled));
        let depart = head_ready && f_ready;
        if self.fifo.front().is_some() && !head_ready {
            self.stats.head_waiting_fill += 1;
        } else if head_ready && !f_ready {
            self.stats.fetch_backpressure += 1;
        }
        // Tag stage: resolve hits, allocate at most one miss.
        let mut req = None;
        let mut resolved_all = false;
        if let Some(mut t) = self.tag_stage.take() {
            for k in 0..t.refs.len() {
                if t.refs[k].way.is_some() {
                    continue;
                }
                let r = t.refs[k];
                let set = &mut self.sets[r.set];
                if let Some(w) = set.ways.iter().position(|w| w.tag == Some(r.line)) {
                    set.ways[w].refs += 1;
                    touch(set, w, policy, ways);
                    t.refs[k].way = Some(w);
                    self.stats.refs_by_level[r.coarse as usize] += 1;
                    self.stats.hits_by_level[r.coarse as usize] += 1;
                    self.shadow.access(r.line);
                    continue;
                }
                if req.is_some() {
                    break;
                }
                if !self.mem.ready() {
                    self.stats.stall_mem_queue += 1;
                    break;
                }
                let Some(w) = victim(set, policy, ways) else {
                    self.stats.stall_victim += 1;
                    break;
                };
                set.ways[w] =
                    Way { tag: Some(r.line), filled: false, refs: 1, data: std::mem::take(&mut set.ways[w].data) };
                touch(set, w, policy, ways);
                t.refs[k].way = Some(w);
                req = Some((r.line, r.set, w));
                self.stats.refs_by_level[r.coarse as usize] += 1;
                match self.shadow.access(r.line) {
                    None => self.stats.cold += 1,
                    Some(d) if d >= self.cfg.cache.lines() => self.stats.capacity += 1,
                    Some(_) => self.stats.conflict += 1,
                }
            }
            resolved_all = t.refs.iter().all(|r| r.way.is_some());
            self.tag_stage = Some(t);
        }
        let moves = resolved_all && self.fifo.len() < self.cfg.fifo_depth;
        if resolved_all && !moves {
            self.stats.stall_fifo_full += 1;
        }
        let tag_ready = self.tag_stage.is_none() || moves;
        let ag_in = AddrGenIn {
            in_valid: next.is_some(),
            frag: next.unwrap_or_default(),
            out_ready: tag_ready,
            ..Default::default()
        };
        let ag_out = self.ag.eval(&ag_in);

        // Contour output of this cycle, then every register at the edge.
        let c_in = ContourIn {
            in_valid: t_out.out_valid,
            txn: ContourTxn {
                rgbt: t_out.rgbt,
                t_ext: t_out.t_ext,
                lod: (t_out.tag >> 16) & 0x1fff,
                contour: (t_out.tag >> 29) & 1 == 1,
                tag: t_out.tag & 0xffff,
            },
            out_ready: true,
        };
        let c_out = self.con.eval(&c_in);
        let out = c_out.out_valid.then_some((c_out.tag, c_out.rgbt));
        self.con.tick(&c_in);
        let t_in =
            TrilinearIn { in_valid: self.fetch.is_some(), txn: self.fetch.unwrap_or_default(), out_ready: c_ready };
        self.tri.tick(&t_in);
        if f_ready {
            self.fetch = None;
            if depart {
                let h = self.fifo.pop_front().expect("head");
                self.fetch = Some(self.read_texels(&h));
                for r in &h.refs {
                    self.sets[r.set].ways[r.way.expect("resolved")].refs -= 1;
                }
            }
        }
        if moves {
            self.fifo.push_back(self.tag_stage.take().expect("tag stage"));
        }
        if self.tag_stage.is_none() && ag_out.out_valid {
            let refs = self.refs_of(&ag_out.out);
            self.tag_stage = Some(Tagged { addr: ag_out.out, id: ag_out.tag, refs });
        }
        self.ag.tick(&ag_in);
        if let Some(b) = self.mem.beat(now) {
            if b.last {
                let (set, way) = self.fills.pop_front().expect("a fill for every request");
                let w = &mut self.sets[set].ways[way];
                debug_assert_eq!(w.tag, Some(b.line));
                let base = (b.line * LINE_TEXELS) as usize;
                for (k, d) in w.data.iter_mut().enumerate() {
                    *d = self.memory_image.get(base + k).copied().unwrap_or([0; 4]);
                }
                w.filled = true;
            }
        }
        if let Some((_, set, way)) = req {
            self.stats.bytes_filled += tex_cache::assoc::CacheConfig::line_bytes();
            self.fills.push_back((set, way));
        }
        self.mem.tick(now, req.map(|(line, _, _)| line));
        self.stats.mem_busy_cycles = self.mem.busy_cycles;
        self.cycle += 1;
        self.stats.cycles = self.cycle;
        if out.is_some() {
            self.stats.fragments += 1;
        }
        (ag_out.in_ready && next.is_some(), out)
    }
}

/// Runs a whole fragment stream; returns the colours in fragment order and the stats.
pub fn run(
    cfg: PipeConfig,
    planes: &[PlaneState],
    memory: &[Rgbt],
    frags: &[Fragment],
    mut progress: impl FnMut(u64),
) -> Result<(Vec<[u32; 4]>, PipeStats), String> {
    let mut p = Pipe::new(cfg, planes, memory)?;
    let mut out = Vec::with_capacity(frags.len());
    let mut next = 0usize;
    let limit = 1000 + frags.len() as u64 * (cfg.mem.latency + 64) * 8;
    while out.len() < frags.len() {
        let offer = frags.get(next).map(|f| Fragment { tag: next as u32 & 0xffff, ..*f });
        let (taken, o) = p.step(offer);
        if taken {
            next += 1;
        }
        if let Some((_, c)) = o {
            out.push(c);
            if out.len() % 65536 == 0 {
                progress(out.len() as u64);
            }
        }
        if p.cycle > limit {
            return Err(format!(
                "pipeline made no progress: {} of {} fragments after {} cycles",
                out.len(),
                frags.len(),
                p.cycle
            ));
        }
    }
    Ok((out, p.stats))
}

#[cfg(test)]
mod tests;
