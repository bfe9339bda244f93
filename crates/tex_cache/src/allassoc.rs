//! One-pass sizing of set-associative LRU caches: the miss count of **every** set count
//! 2^0 .. 2^k and **every** associativity 1..=`max_ways` from one pass over the line stream.
//!
//! The algorithm is Mattson's stack algorithm applied per set count (the "all-associativity"
//! simulation of Hill and Smith, 1989, in its simplest form). For a fixed set count `S`
//! (a power of two) and set index `line & (S - 1)`, LRU has the inclusion property within
//! each set: the contents of a `w`-way set are the top `w` entries of that set's LRU stack,
//! for every `w` at once. So per reference and per set count, find the line's depth `d` in
//! its set's stack: the reference hits in every cache of that set count with more than `d`
//! ways, and misses in the others. Only the top `max_ways` entries of a stack can ever
//! give a hit, so each stack is cut at that depth (a line pushed below it is forgotten, and
//! its next reference is a miss for every associativity, which is what it would be anyway).
//! The cost is O(references x set counts x max_ways), with no allocation per reference.
//!
//! With two halves by level parity (as [`crate::assoc::CacheConfig::split_by_level`]), a
//! reference of level `level` goes to half `level & 1`, set `half * S + (line & (S - 1))`
//! — exactly [`crate::assoc::Cache::access`]'s index — and `S` counts the sets of one half.
//!
//! The per-geometry simulator [`crate::assoc::simulate`] is the reference: the tests check
//! that [`AllAssoc::misses`] equals its LRU miss count for every geometry.

use crate::assoc::{fragment_refs, CacheConfig, Policy};
use tex_addr_gen::AddrOut;

/// An empty stack slot. Line addresses are texel addresses (32 bits) over the line size,
/// so no line is ever this.
const EMPTY: u64 = u64::MAX;

/// The LRU stacks of every set count, cut at `max_ways`, and the depth histograms.
pub struct AllAssoc {
    max_sets_log2: u32,
    max_ways: usize,
    halves: usize,
    /// Per set count 2^j: `halves * 2^j` stacks of `max_ways` slots each, most recent
    /// first, [`EMPTY`] past the lines the set has seen.
    stacks: Vec<Vec<u64>>,
    /// `hits[j][d]`: references found at depth `d` of their set's stack with 2^j sets
    /// (a hit for every associativity above `d`).
    hits: Vec<Vec<u64>>,
    refs: u64,
}

impl AllAssoc {
    /// Unsplit caches of 2^0 .. 2^`max_sets_log2` sets and 1 ..= `max_ways` ways.
    pub fn new(max_sets_log2: u32, max_ways: usize) -> Self {
        Self::with_halves(max_sets_log2, max_ways, false)
    }

    /// As [`AllAssoc::new`], and with `split_by_level` two halves by level parity, each of
    /// 2^0 .. 2^`max_sets_log2` sets.
    pub fn with_halves(max_sets_log2: u32, max_ways: usize, split_by_level: bool) -> Self {
        assert!(max_ways > 0, "max_ways must be at least 1");
        assert!(max_sets_log2 < 32, "2^{max_sets_log2} sets is beyond any cache");
        let halves = if split_by_level { 2 } else { 1 };
        let stacks = (0..=max_sets_log2).map(|j| vec![EMPTY; (halves << j) * max_ways]).collect();
        let hits = (0..=max_sets_log2).map(|_| vec![0; max_ways]).collect();
        AllAssoc { max_sets_log2, max_ways, halves, stacks, hits, refs: 0 }
    }

    pub fn max_sets_log2(&self) -> u32 {
        self.max_sets_log2
    }

    pub fn max_ways(&self) -> usize {
        self.max_ways
    }

    pub fn split_by_level(&self) -> bool {
        self.halves == 2
    }

    /// One reference to `line` of `level` (the level only chooses the half when split).
    pub fn access(&mut self, line: u64, level: u32) {
        assert!(line != EMPTY, "line address {line:#x} is reserved");
        let half = if self.halves == 2 { (level & 1) as usize } else { 0 };
        let w = self.max_ways;
        self.refs += 1;
        for (j, (stacks, hits)) in self.stacks.iter_mut().zip(&mut self.hits).enumerate() {
            let set = (half << j) + (line as usize & ((1usize << j) - 1));
            let st = &mut stacks[set * w..set * w + w];
            match st.iter().position(|&x| x == line) {
                Some(d) => {
                    hits[d] += 1;
                    st[..=d].rotate_right(1);
                }
                None => {
                    // A miss for every associativity: push on top, the bottom falls off.
                    st.rotate_right(1);
                    st[0] = line;
                }
            }
        }
    }

    /// References so far.
    pub fn refs(&self) -> u64 {
        self.refs
    }

    /// LRU misses of the cache of `sets` sets (per half when split) of `ways` ways.
    /// Panics unless `sets` is a power of two up to 2^`max_sets_log2` and `ways` is 1 ..=
    /// `max_ways`.
    pub fn misses(&self, sets: usize, ways: usize) -> u64 {
        assert!(
            sets.is_power_of_two() && sets.trailing_zeros() <= self.max_sets_log2,
            "{sets} sets: measured 2^0 .. 2^{} (powers of two)",
            self.max_sets_log2
        );
        assert!((1..=self.max_ways).contains(&ways), "{ways} ways: measured 1 ..= {}", self.max_ways);
        let j = sets.trailing_zeros() as usize;
        self.refs - self.hits[j][..ways].iter().sum::<u64>()
    }

    /// The LRU misses of `cfg`'s geometry, `None` if this pass did not measure it (another
    /// policy, the other split, another set count or more ways, or a geometry
    /// [`CacheConfig::validate`] refuses). The line size is the caller's: the pass was over
    /// lines of one size.
    pub fn misses_of(&self, cfg: &CacheConfig) -> Option<u64> {
        if cfg.policy != Policy::Lru || cfg.split_by_level != self.split_by_level() || cfg.validate().is_err() {
            return None;
        }
        let sets = cfg.sets();
        if sets.trailing_zeros() > self.max_sets_log2 || cfg.ways > self.max_ways {
            return None;
        }
        Some(self.misses(sets, cfg.ways))
    }

    /// One fragment's references with lines of `line_texels` texels, as
    /// [`crate::assoc::simulate`] makes them and in its order ([`fragment_refs`]: its
    /// distinct fine lines ascending, then its distinct coarse lines when gamma != 0). The
    /// pass holds only its stacks, so a frame can be fed a band at a time.
    pub fn add_fragment(&mut self, f: &AddrOut, line_texels: u64) {
        for (line, level, _) in fragment_refs(f, line_texels) {
            self.access(line, level);
        }
    }

    /// The one pass over `frags` with lines of `line_texels` texels: [`AllAssoc::add_fragment`]
    /// on each.
    pub fn of_fragments(
        frags: &[AddrOut],
        line_texels: u64,
        max_sets_log2: u32,
        max_ways: usize,
        split_by_level: bool,
    ) -> Self {
        let mut a = Self::with_halves(max_sets_log2, max_ways, split_by_level);
        for f in frags {
            a.add_fragment(f, line_texels);
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assoc::{simulate, Cache};
    use crate::{StackDistance, LINE_TEXELS, TEXEL_BYTES};
    use proptest::prelude::*;

    fn lru(sets: usize, ways: usize, split: bool) -> CacheConfig {
        let halves = if split { 2 } else { 1 };
        CacheConfig::new((halves * sets * ways) as u64 * LINE_TEXELS * TEXEL_BYTES, ways, Policy::Lru, split)
    }

    /// The per-geometry simulator on a line trace.
    fn simulated(trace: &[(u64, u32)], cfg: CacheConfig) -> u64 {
        let mut c = Cache::new(cfg).unwrap();
        for &(line, level) in trace {
            c.access(line, level, false);
        }
        c.stats.misses()
    }

    #[test]
    fn hand_example() {
        // 2 sets, lines 0 2 4 0 1: set 0 sees 0 2 4 0, set 1 sees 1.
        // 1 way: all miss (5). 2 ways: 0 was pushed to depth 2 by 2 and 4: miss (5).
        // 3 ways: 0 at depth 2 hits (4). With 1 set (fully associative), 0 is at depth 2
        // too: 3 ways hit it.
        let mut a = AllAssoc::new(1, 4);
        for l in [0, 2, 4, 0, 1] {
            a.access(l, 0);
        }
        assert_eq!(a.refs(), 5);
        assert_eq!([1, 2, 3, 4].map(|w| a.misses(2, w)), [5, 5, 4, 4]);
        assert_eq!([1, 2, 3, 4].map(|w| a.misses(1, w)), [5, 5, 4, 4]);
        // Line 0 again: top of set 0's stack (0 4 2) with 2 sets, a hit at every
        // associativity; depth 1 of the one stack (1 0 4 2), a hit from 2 ways on.
        a.access(0, 0);
        assert_eq!([1, 2, 3].map(|w| a.misses(2, w)), [5, 5, 4]);
        assert_eq!([1, 2, 3].map(|w| a.misses(1, w)), [6, 5, 4]);
    }

    #[test]
    fn halves_keep_levels_apart() {
        // Split, 1 set of 1 way per half: line 0 of level 0 and line 0 of level 1 are two
        // different sets, so alternating the two lines 8 (level 0) and 9 (level 1) hits
        // after the cold misses; unsplit, 1 set of 1 way, they evict each other.
        let trace: Vec<(u64, u32)> = (0..10).map(|k| (8 + (k & 1), k as u32 & 1)).collect();
        let mut split = AllAssoc::with_halves(0, 1, true);
        let mut one = AllAssoc::new(0, 1);
        for &(l, lv) in &trace {
            split.access(l, lv);
            one.access(l, lv);
        }
        assert_eq!(split.misses(1, 1), 2);
        assert_eq!(one.misses(1, 1), 10);
        assert_eq!(split.misses(1, 1), simulated(&trace, lru(1, 1, true)));
    }

    #[test]
    fn misses_of_covers_only_what_was_measured() {
        let a = AllAssoc::new(3, 4);
        assert_eq!(a.misses_of(&lru(8, 4, false)), Some(0));
        assert_eq!(a.misses_of(&lru(16, 4, false)), None);
        assert_eq!(a.misses_of(&lru(8, 8, false)), None);
        assert_eq!(a.misses_of(&lru(2, 2, true)), None);
        assert_eq!(a.misses_of(&CacheConfig { policy: Policy::Fifo, ..lru(2, 2, false) }), None);
    }

    fn trace() -> impl Strategy<Value = Vec<(u64, u32)>> {
        // Few distinct lines so that sets are reused, levels 0..4 for the halves.
        proptest::collection::vec((0u64..96, 0u32..4), 0..600)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        /// Every (sets, ways) of the one pass equals the per-geometry LRU simulation.
        #[test]
        fn every_geometry_equals_simulate(trace in trace(), max_sets_log2 in 0u32..5, max_ways in 1usize..10, split: bool) {
            let mut a = AllAssoc::with_halves(max_sets_log2, max_ways, split);
            for &(l, lv) in &trace {
                a.access(l, lv);
            }
            prop_assert_eq!(a.refs(), trace.len() as u64);
            for j in 0..=max_sets_log2 {
                for ways in 1..=max_ways {
                    let cfg = lru(1 << j, ways, split);
                    prop_assert_eq!(a.misses(1 << j, ways), simulated(&trace, cfg), "{} sets, {} ways", 1 << j, ways);
                    prop_assert_eq!(a.misses_of(&cfg), Some(simulated(&trace, cfg)));
                }
            }
        }

        /// One set: the fully associative stack algorithm.
        #[test]
        fn one_set_is_the_stack_algorithm(trace in trace(), max_ways in 1usize..40) {
            let mut a = AllAssoc::new(0, max_ways);
            let mut sd = StackDistance::new();
            for &(l, lv) in &trace {
                a.access(l, lv);
                sd.access(l);
            }
            for ways in 1..=max_ways {
                prop_assert_eq!(a.misses(1, ways), sd.misses(ways), "{} ways", ways);
            }
        }

        /// On fragments, the pass makes simulate's references in simulate's order.
        #[test]
        fn fragments_equal_simulate(
            frags in proptest::collection::vec((proptest::array::uniform8(0u32..4096), 0u32..2, 0u32..6), 0..120),
            split: bool,
            tile_bits in 2u32..5,
        ) {
            let line_texels = 1u64 << (2 * tile_bits);
            let frags: Vec<AddrOut> = frags
                .into_iter()
                .map(|(addr, gamma, fine)| AddrOut { addr, gamma, fine, coarse: fine + 1, ..Default::default() })
                .collect();
            let a = AllAssoc::of_fragments(&frags, line_texels, 3, 4, split);
            for j in 0..=3u32 {
                for ways in 1..=4usize {
                    let halves = if split { 2 } else { 1 };
                    let cfg = CacheConfig {
                        line_texels,
                        ..CacheConfig::new(((halves << j) * ways) as u64 * line_texels * TEXEL_BYTES, ways, Policy::Lru, split)
                    };
                    let want = simulate(cfg, &frags).unwrap();
                    prop_assert_eq!(a.refs(), want.refs);
                    prop_assert_eq!(a.misses(1 << j, ways), want.misses(), "{} sets, {} ways", 1 << j, ways);
                }
            }
        }
    }
}
