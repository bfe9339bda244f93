//! A set-associative texel cache, untimed: hit rates, misses by kind and fill bytes for a
//! given geometry and replacement policy, on the same line stream as the one-pass
//! analysis.
//!
//! Geometry and policies are the ones the cache hardware will offer (issue 4): `ways`-way
//! sets, lines of one tile (8x8 texels by default), LRU, FIFO or tree pseudo-LRU, and optionally two halves
//! by level parity (a trilinear fragment's fine and coarse levels always differ in parity,
//! so each half serves one of them). Misses are classified the usual way: **cold** (first
//! reference to the line), **capacity** (a fully associative LRU cache of the same total
//! size would miss too) or **conflict** (it would not).

use crate::{StackDistance, LINE_TEXELS, TEXEL_BYTES};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Policy {
    Lru,
    Fifo,
    /// Tree pseudo-LRU (ways must be a power of two).
    Plru,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CacheConfig {
    pub size_bytes: u64,
    pub ways: usize,
    pub policy: Policy,
    /// Two halves of `size_bytes / 2`, even levels in one, odd levels in the other.
    pub split_by_level: bool,
    /// Texels per line (one tile: 16, 64 or 256 for 4x4, 8x8, 16x16 tiles).
    #[serde(default = "default_line_texels")]
    pub line_texels: u64,
}

fn default_line_texels() -> u64 {
    LINE_TEXELS
}

impl CacheConfig {
    /// A cache of `LINE_TEXELS`-texel lines (8x8 tiles).
    pub fn new(size_bytes: u64, ways: usize, policy: Policy, split_by_level: bool) -> CacheConfig {
        CacheConfig { size_bytes, ways, policy, split_by_level, line_texels: LINE_TEXELS }
    }

    pub fn line_bytes(&self) -> u64 {
        self.line_texels * TEXEL_BYTES
    }

    pub fn lines(&self) -> usize {
        (self.size_bytes / self.line_bytes().max(1)) as usize
    }

    /// Sets per half.
    pub fn sets(&self) -> usize {
        let halves = if self.split_by_level { 2 } else { 1 };
        self.lines() / halves / self.ways
    }

    pub fn validate(&self) -> Result<(), String> {
        let halves = if self.split_by_level { 2 } else { 1 };
        if ![16, 64, 256].contains(&self.line_texels) {
            return Err(format!(
                "line_texels {}: a line is a 4x4, 8x8 or 16x16 tile (16, 64 or 256)",
                self.line_texels
            ));
        }
        if self.ways == 0 || self.lines() == 0 || !self.lines().is_multiple_of(halves * self.ways) {
            return Err(format!(
                "{} bytes is not a whole number of {}-way sets of {}-byte lines{}",
                self.size_bytes,
                self.ways,
                self.line_bytes(),
                if self.split_by_level { " in each of two halves" } else { "" }
            ));
        }
        if !self.sets().is_power_of_two() {
            return Err(format!("{} sets: must be a power of two", self.sets()));
        }
        if self.policy == Policy::Plru && !self.ways.is_power_of_two() {
            return Err(format!("tree pseudo-LRU needs a power-of-two number of ways, not {}", self.ways));
        }
        Ok(())
    }
}

#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct CacheStats {
    pub refs: u64,
    pub hits: u64,
    /// References and hits of fine-level and coarse-level lines.
    pub refs_by_level: [u64; 2],
    pub hits_by_level: [u64; 2],
    pub cold: u64,
    pub capacity: u64,
    pub conflict: u64,
    pub bytes_filled: u64,
}

impl CacheStats {
    pub fn misses(&self) -> u64 {
        self.cold + self.capacity + self.conflict
    }

    pub fn hit_rate(&self) -> f64 {
        if self.refs == 0 {
            0.0
        } else {
            self.hits as f64 / self.refs as f64
        }
    }
}

struct Set {
    tags: Vec<Option<u64>>,
    /// LRU: ways in use order, most recent first. FIFO: next victim in `fifo`.
    order: Vec<usize>,
    fifo: usize,
    /// Tree pseudo-LRU bits, heap order (node 1 is the root).
    tree: Vec<bool>,
}

/// One set-associative cache fed reference by reference ([`Cache::access`]) or fragment by
/// fragment ([`Cache::access_fragment`]): it holds the sets and the shadow LRU stack, never
/// the stream, so a frame can be measured a band at a time ([`simulate`] is a loop over it).
pub struct Cache {
    cfg: CacheConfig,
    sets: Vec<Set>,
    shadow: StackDistance,
    pub stats: CacheStats,
}

impl Cache {
    pub fn new(cfg: CacheConfig) -> Result<Cache, String> {
        cfg.validate()?;
        let halves = if cfg.split_by_level { 2 } else { 1 };
        let sets = (0..halves * cfg.sets())
            .map(|_| Set {
                tags: vec![None; cfg.ways],
                order: (0..cfg.ways).collect(),
                fifo: 0,
                tree: vec![false; cfg.ways.max(2)],
            })
            .collect();
        Ok(Cache { cfg, sets, shadow: StackDistance::new(), stats: CacheStats::default() })
    }

    pub fn config(&self) -> &CacheConfig {
        &self.cfg
    }

    /// The counts so far.
    pub fn stats(&self) -> &CacheStats {
        &self.stats
    }

    /// One fragment's references in the tag stage's order ([`fragment_refs`]), lines of
    /// the configuration's size.
    pub fn access_fragment(&mut self, a: &tex_addr_gen::AddrOut) {
        for (line, level, coarse) in fragment_refs(a, self.cfg.line_texels) {
            self.access(line, level, coarse);
        }
    }

    fn touch(&mut self, s: usize, way: usize) {
        let set = &mut self.sets[s];
        match self.cfg.policy {
            Policy::Lru => {
                let p = set.order.iter().position(|&w| w == way).expect("way in order");
                set.order.remove(p);
                set.order.insert(0, way);
            }
            Policy::Fifo => {}
            Policy::Plru => {
                // Point every node on the path away from the way just used.
                let (mut node, mut lo, mut hi) = (1usize, 0usize, self.cfg.ways);
                while hi - lo > 1 {
                    let mid = (lo + hi) / 2;
                    let right = way >= mid;
                    set.tree[node] = !right;
                    node = node * 2 + right as usize;
                    if right {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
            }
        }
    }

    fn victim(&mut self, s: usize) -> usize {
        let set = &mut self.sets[s];
        if let Some(w) = set.tags.iter().position(|t| t.is_none()) {
            return w;
        }
        match self.cfg.policy {
            Policy::Lru => *set.order.last().expect("ways > 0"),
            Policy::Fifo => {
                let w = set.fifo;
                set.fifo = (set.fifo + 1) % self.cfg.ways;
                w
            }
            Policy::Plru => {
                let (mut node, mut lo, mut hi) = (1usize, 0usize, self.cfg.ways);
                while hi - lo > 1 {
                    let mid = (lo + hi) / 2;
                    let right = set.tree[node];
                    node = node * 2 + right as usize;
                    if right {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            }
        }
    }

    /// One reference to `line` (texel address / line_texels) of `level`; `coarse` says which of the
    /// fragment's two levels it is, for the per-level counts.
    pub fn access(&mut self, line: u64, level: u32, coarse: bool) -> bool {
        let half = if self.cfg.split_by_level { (level & 1) as usize } else { 0 };
        let nsets = self.cfg.sets();
        let s = half * nsets + (line as usize & (nsets - 1));
        let dist = self.shadow.access(line);
        self.stats.refs += 1;
        self.stats.refs_by_level[coarse as usize] += 1;
        if let Some(way) = self.sets[s].tags.iter().position(|t| *t == Some(line)) {
            self.stats.hits += 1;
            self.stats.hits_by_level[coarse as usize] += 1;
            self.touch(s, way);
            return true;
        }
        match dist {
            None => self.stats.cold += 1,
            Some(d) if d >= self.cfg.lines() => self.stats.capacity += 1,
            Some(_) => self.stats.conflict += 1,
        }
        self.stats.bytes_filled += self.cfg.line_bytes();
        let way = self.victim(s);
        // Empty ways fill in index order, so the FIFO pointer (starting at way 0) always
        // names the oldest line once the set is full.
        self.sets[s].tags[way] = Some(line);
        self.touch(s, way);
        false
    }
}

/// A fragment's references in the order the tag stage makes them: its distinct fine lines
/// ascending, then (when gamma != 0) its distinct coarse lines ascending.
pub fn fragment_refs(a: &tex_addr_gen::AddrOut, line_texels: u64) -> Vec<(u64, u32, bool)> {
    let mut out = Vec::with_capacity(8);
    for (lvl, level) in [(0usize, a.fine), (1, a.coarse)] {
        if lvl == 1 && a.gamma == 0 {
            break;
        }
        let mut lines: Vec<u64> = a.addr[lvl * 4..lvl * 4 + 4].iter().map(|t| *t as u64 / line_texels).collect();
        lines.sort_unstable();
        lines.dedup();
        out.extend(lines.into_iter().map(|l| (l, level, lvl == 1)));
    }
    out
}

/// Writes the references [`Cache::access_fragment`] makes ([`fragment_refs`], lines of
/// `line_texels` texels) in Dinero IV "din" format: one `0 address` line per reference, the
/// byte address of the line's first texel in hex. Any cache simulator with lines of
/// `line_texels * TEXEL_BYTES` bytes fed this stream sees exactly the references
/// [`simulate`] counts (the texel reads of [`crate::write_din`] are another stream: every
/// read of a line, in quad order). It appends and keeps no state, like `write_din`.
pub fn write_refs_din<W: std::io::Write>(
    out: &mut W,
    frags: &[tex_addr_gen::AddrOut],
    line_texels: u64,
) -> std::io::Result<u64> {
    let mut n = 0;
    for a in frags {
        for (line, _, _) in fragment_refs(a, line_texels) {
            writeln!(out, "0 {:x}", line * line_texels * TEXEL_BYTES)?;
            n += 1;
        }
    }
    Ok(n)
}

/// Runs a stream of fragments through one cache: [`Cache::access_fragment`] on each.
pub fn simulate(cfg: CacheConfig, frags: &[tex_addr_gen::AddrOut]) -> Result<CacheStats, String> {
    let mut c = Cache::new(cfg)?;
    for a in frags {
        c.access_fragment(a);
    }
    Ok(c.stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cfg(lines: u64, ways: usize, policy: Policy) -> CacheConfig {
        CacheConfig::new(lines * LINE_TEXELS * TEXEL_BYTES, ways, policy, false)
    }

    #[test]
    fn direct_mapped_conflicts_by_hand() {
        // 2 sets, 1 way: lines 0 and 2 share set 0 and evict each other; a fully
        // associative LRU of 2 lines would hold both, so those misses are conflicts.
        let mut c = Cache::new(cfg(2, 1, Policy::Lru)).unwrap();
        for l in [0, 2, 0, 2, 1] {
            c.access(l, 0, false);
        }
        assert_eq!((c.stats.cold, c.stats.conflict, c.stats.capacity, c.stats.hits), (3, 2, 0, 0));
    }

    #[test]
    fn fifo_and_lru_differ() {
        // 1 set of 2 ways: a b a c a. LRU keeps a (hits on the 2nd and 3rd a); FIFO evicts
        // a at c, so the last a misses.
        let run = |p| {
            let mut c = Cache::new(cfg(2, 2, p)).unwrap();
            for l in [10, 11, 10, 12, 10] {
                c.access(l, 0, false);
            }
            c.stats.hits
        };
        assert_eq!(run(Policy::Lru), 2);
        assert_eq!(run(Policy::Fifo), 1);
        assert_eq!(run(Policy::Plru), 2);
    }

    #[test]
    fn geometry_errors_are_clear() {
        assert!(Cache::new(cfg(3, 2, Policy::Lru)).is_err());
        assert!(Cache::new(cfg(12, 3, Policy::Plru)).is_err());
        let e = Cache::new(CacheConfig::new(100, 1, Policy::Lru, false)).err().unwrap();
        assert!(e.contains("100 bytes"), "{e}");
    }

    proptest! {
        #[test]
        fn fully_associative_lru_equals_the_stack_algorithm(stream in proptest::collection::vec(0u64..50, 1..400), lines in 1u64..40) {
            let mut c = Cache::new(cfg(lines, lines as usize, Policy::Lru)).unwrap();
            for &l in &stream {
                c.access(l, 0, false);
            }
            prop_assert_eq!(c.stats.misses(), crate::lru_misses(&stream, lines as usize));
            prop_assert_eq!(c.stats.conflict, 0);
            prop_assert_eq!(c.stats.hits + c.stats.misses(), c.stats.refs);
        }

        /// A cache fed fragment by fragment in two pieces of the stream (a frame in bands)
        /// counts what [`simulate`] counts on the whole stream.
        #[test]
        fn fragments_in_pieces_equal_simulate(
            frags in proptest::collection::vec((proptest::array::uniform8(0u32..2048), 0u32..2, 0u32..4), 0..150),
            cut in 0usize..150,
            policy in prop_oneof![Just(Policy::Lru), Just(Policy::Fifo), Just(Policy::Plru)],
            split: bool,
        ) {
            let frags: Vec<tex_addr_gen::AddrOut> = frags
                .into_iter()
                .map(|(addr, gamma, fine)| tex_addr_gen::AddrOut { addr, gamma, fine, coarse: fine + 1, ..Default::default() })
                .collect();
            let cfg = CacheConfig::new(8 * LINE_TEXELS * TEXEL_BYTES, 2, policy, split);
            let cut = cut.min(frags.len());
            let mut c = Cache::new(cfg).unwrap();
            frags[..cut].iter().for_each(|a| c.access_fragment(a));
            frags[cut..].iter().for_each(|a| c.access_fragment(a));
            prop_assert_eq!(c.stats(), &simulate(cfg, &frags).unwrap());
        }

        /// The din of [`write_refs_din`] is the stream [`simulate`] counts: its records, as
        /// lines, fed to a cache one by one give `simulate`'s hits and misses.
        #[test]
        fn refs_din_is_the_stream_simulate_counts(
            frags in proptest::collection::vec((proptest::array::uniform8(0u32..4096), 0u32..2), 0..100),
            line_texels in prop_oneof![Just(16u64), Just(64), Just(256)],
        ) {
            let frags: Vec<tex_addr_gen::AddrOut> = frags
                .into_iter()
                .map(|(addr, gamma)| tex_addr_gen::AddrOut { addr, gamma, ..Default::default() })
                .collect();
            let cfg = CacheConfig { line_texels, ..CacheConfig::new(4 * 1024, 2, Policy::Fifo, false) };
            let mut din = Vec::new();
            let n = write_refs_din(&mut din, &frags, line_texels).unwrap();
            let mut c = Cache::new(cfg).unwrap();
            for rec in String::from_utf8(din).unwrap().lines() {
                let (label, addr) = rec.split_once(' ').unwrap();
                prop_assert_eq!(label, "0");
                let byte = u64::from_str_radix(addr, 16).unwrap();
                prop_assert_eq!(byte % cfg.line_bytes(), 0);
                c.access(byte / cfg.line_bytes(), 0, false);
            }
            let want = simulate(cfg, &frags).unwrap();
            prop_assert_eq!((n, c.stats.hits, c.stats.misses()), (want.refs, want.hits, want.misses()));
        }

        #[test]
        fn plru_with_two_ways_is_lru(stream in proptest::collection::vec(0u64..20, 1..300)) {
            let run = |p| {
                let mut c = Cache::new(cfg(8, 2, p)).unwrap();
                for &l in &stream {
                    c.access(l, 0, false);
                }
                c.stats.hits
            };
            prop_assert_eq!(run(Policy::Plru), run(Policy::Lru));
        }
    }
}
