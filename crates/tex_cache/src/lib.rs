//! The texel cache: its cycle model ([`unit::CacheUnit`], `rtl/tex_cache.v`), the memory
//! model on its memory port ([`mem`]), and the untimed analysis of the address stream
//! the address generator produces (this module, [`assoc`]).
//!
//! The stream is what the texel cache sees: per fragment the fine quad and,
//! when the fragment needs it (gamma != 0), the coarse quad, as texel addresses; a cache
//! line holds one tile (`CacheConfig.line_texels`: 4x4, 8x8 by default, or 16x16 texels).
//!
//! [`StackDistance`] is Mattson's stack algorithm: one pass over the line stream gives the
//! miss count of a fully-associative LRU cache of **every** size at once, which is what an
//! architect sizing a texture cache wants, at the cost of one simulation;
//! [`allassoc::AllAssoc`] does the same for set-associative LRU caches, every set count and
//! every associativity in one pass.

pub mod allassoc;
pub mod assoc;
pub mod mem;
pub mod unit;

use std::io::{self, Write};
use tex_addr_gen::AddrOut;

/// Texels per cache line at the default tile size (one 8x8 tile).
pub const LINE_TEXELS: u64 = 64;
/// Bytes per texel (RGBT8).
pub const TEXEL_BYTES: u64 = 4;

/// The texel reads of one fragment: the fine quad, and the coarse quad unless the fragment
/// does not need it (gamma = 0: magnification or a whole level).
pub fn fragment_reads(a: &AddrOut) -> impl Iterator<Item = u32> + '_ {
    let n = if a.gamma == 0 { 4 } else { 8 };
    a.addr.iter().take(n).copied()
}

/// Writes the stream in Dinero IV "din" format: one `label address` line per texel read
/// (label 0 = data read, byte address in hex), so any standard cache simulator can be run
/// on the same work. It appends and keeps no state, so a frame written a band at a time on
/// one writer is the whole frame's trace byte for byte (`din_in_pieces_is_the_whole_trace`).
pub fn write_din<W: Write>(out: &mut W, frags: &[AddrOut]) -> io::Result<u64> {
    let mut n = 0;
    for a in frags {
        for t in fragment_reads(a) {
            writeln!(out, "0 {:x}", t as u64 * TEXEL_BYTES)?;
            n += 1;
        }
    }
    Ok(n)
}

/// The line references a fragment makes, as the cache's tag stage makes them
/// ([`assoc::fragment_refs`]): its distinct fine lines, then its distinct coarse lines (a
/// footprint inside one tile reads one line). A line both levels share (two small levels
/// in one line) is referenced once per level, as the hardware looks it up, so the fully
/// associative table and every set-associative one count the same stream.
pub fn fragment_lines(a: &AddrOut, line_texels: u64) -> Vec<u64> {
    assoc::fragment_refs(a, line_texels).into_iter().map(|r| r.0).collect()
}

/// Mattson's stack algorithm over line addresses with a Fenwick tree of "last use" marks:
/// O(log n) per reference.
#[derive(Default)]
pub struct StackDistance {
    last: std::collections::HashMap<u64, usize>,
    tree: Vec<i64>,
    time: usize,
    /// `hist[d]` = references whose reuse distance (distinct lines since the last use) is d.
    pub hist: Vec<u64>,
    pub cold: u64,
    pub refs: u64,
}

impl StackDistance {
    pub fn new() -> Self {
        Self::default()
    }

    fn add(&mut self, mut i: usize, v: i64) {
        i += 1;
        while i <= self.tree.len() {
            self.tree[i - 1] += v;
            i += i & i.wrapping_neg();
        }
    }

    fn prefix(&self, mut i: usize) -> i64 {
        // Sum of marks at times < i.
        let mut s = 0;
        while i > 0 {
            s += self.tree[i - 1];
            i -= i & i.wrapping_neg();
        }
        s
    }

    /// Records `refs` references in advance: the tree is sized once.
    pub fn with_capacity(refs: usize) -> Self {
        StackDistance { tree: vec![0; refs], ..Default::default() }
    }

    /// Records a reference; returns its reuse distance (distinct lines used since this
    /// line's last use), `None` on a first reference.
    pub fn access(&mut self, line: u64) -> Option<usize> {
        if self.time >= self.tree.len() {
            // Out of time slots. Only the lines' last uses carry marks and only their order
            // matters, so when they fill at most a quarter of the tree they are renumbered
            // 0, 1, ... in time order (the distances stay the same): the tree is then bounded
            // by the distinct lines, not the references, which is what keeps a shadow cache
            // of a long stream (a 16384x16384 frame) in flat memory. Otherwise it doubles.
            let mut marks: Vec<(usize, u64)> = self.last.iter().map(|(&l, &t)| (t, l)).collect();
            let len =
                if marks.len() * 4 <= self.tree.len() { self.tree.len() } else { (self.tree.len() * 2).max(1024) };
            self.tree = vec![0; len];
            marks.sort_unstable();
            for (k, &(_, line)) in marks.iter().enumerate() {
                self.last.insert(line, k);
                self.add(k, 1);
            }
            self.time = marks.len();
        }
        self.refs += 1;
        let dist = match self.last.insert(line, self.time) {
            Some(prev) => {
                // Distinct lines used after `prev`: marks in (prev, now).
                let d = (self.prefix(self.time) - self.prefix(prev + 1)) as usize;
                if self.hist.len() <= d {
                    self.hist.resize(d + 1, 0);
                }
                self.hist[d] += 1;
                self.add(prev, -1);
                Some(d)
            }
            None => {
                self.cold += 1;
                None
            }
        };
        self.add(self.time, 1);
        self.time += 1;
        dist
    }

    /// Misses of a fully-associative LRU cache of `lines` lines.
    pub fn misses(&self, lines: usize) -> u64 {
        self.cold + self.hist.iter().skip(lines).sum::<u64>()
    }
}

/// Fully-associative LRU simulation of one size, the slow way, to check the one-pass
/// result and to measure the one-pass speed-up.
pub fn lru_misses(lines_stream: &[u64], lines: usize) -> u64 {
    let mut stack: Vec<u64> = Vec::with_capacity(lines);
    let mut misses = 0;
    for &l in lines_stream {
        if let Some(p) = stack.iter().position(|&x| x == l) {
            stack.remove(p);
        } else {
            misses += 1;
            if stack.len() == lines {
                stack.pop();
            }
        }
        stack.insert(0, l);
    }
    misses
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hand_example() {
        // a b c a b d a: distances: a:2 b:2 a:2; cold a b c d.
        let mut s = StackDistance::new();
        for l in [1, 2, 3, 1, 2, 4, 1] {
            s.access(l);
        }
        assert_eq!(s.cold, 4);
        assert_eq!(s.hist, vec![0, 0, 3]);
        assert_eq!(s.misses(2), 7);
        assert_eq!(s.misses(3), 4);
    }

    proptest! {
        /// Written in pieces on one writer (a frame in bands), the trace is the whole one.
        #[test]
        fn din_in_pieces_is_the_whole_trace(
            frags in proptest::collection::vec((proptest::array::uniform8(0u32..1 << 20), 0u32..2), 0..60),
            cut in 0usize..60,
        ) {
            let frags: Vec<AddrOut> = frags.into_iter().map(|(addr, gamma)| AddrOut { addr, gamma, ..Default::default() }).collect();
            let cut = cut.min(frags.len());
            let mut whole = Vec::new();
            let n = write_din(&mut whole, &frags).unwrap();
            let mut pieces = Vec::new();
            let m = write_din(&mut pieces, &frags[..cut]).unwrap() + write_din(&mut pieces, &frags[cut..]).unwrap();
            prop_assert_eq!((n, whole), (m, pieces));
        }

        #[test]
        fn one_pass_equals_separate_runs(stream in proptest::collection::vec(0u64..40, 0..400), size in 1usize..48) {
            let mut s = StackDistance::with_capacity(16);
            for &l in &stream {
                s.access(l);
            }
            prop_assert_eq!(s.misses(size), lru_misses(&stream, size));
        }

        /// Past the tree's end the marks are renumbered (few lines) or the tree doubles
        /// (many): every distance stays the naive LRU stack's, and with few distinct lines
        /// the tree stays small however long the stream.
        #[test]
        fn distances_survive_renumbering(stream in proptest::collection::vec(0u64..300, 3000..6000), lines in 2u64..300) {
            let stream: Vec<u64> = stream.iter().map(|l| l % lines).collect();
            let mut s = StackDistance::new();
            let mut naive: Vec<u64> = Vec::new();
            for &l in &stream {
                let want = naive.iter().position(|&x| x == l);
                if let Some(d) = want {
                    naive.remove(d);
                }
                naive.insert(0, l);
                prop_assert_eq!(s.access(l), want);
            }
            if lines <= 256 {
                prop_assert!(s.tree.len() <= 1024, "tree of {} for {} lines", s.tree.len(), lines);
            }
        }
    }
}

/// A fast hash of line addresses (a folded 128-bit multiply): the shadow cache hashes a
/// line on every reference, and std's SipHash spent more than the lookup itself.
#[derive(Clone, Copy, Default)]
pub struct LineHasher(u64);

impl std::hash::Hasher for LineHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        let p = ((self.0 ^ x) as u128).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        self.0 = (p as u64) ^ ((p >> 64) as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

type LineMap<V> = std::collections::HashMap<u64, V, std::hash::BuildHasherDefault<LineHasher>>;

/// The three Cs of one reference (Hill and Smith): what [`LruShadow::access`] says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reuse {
    /// The line's first reference.
    Cold,
    /// A fully-associative LRU cache of the same size would have missed too.
    Capacity,
    /// A fully-associative LRU cache of the same size would have hit.
    Conflict,
}

/// A fully-associative LRU cache of exactly `n` lines, kept beside a real cache to split
/// its misses into cold, capacity and conflict. It answers what [`StackDistance`] answers
/// for one size (`Capacity` exactly when the reuse distance is at least `n`: the line is
/// not among the `n` most recently used distinct lines), in O(1) a reference: a hash
/// look-up and a relink of a doubly linked list, where the one-pass stack walks a Fenwick
/// tree twice. Memory: `n` list nodes and the set of distinct lines seen.
pub struct LruShadow {
    /// Line -> its node, for the lines resident in the shadow; `u32::MAX`: seen, evicted.
    map: LineMap<u32>,
    line: Vec<u64>,
    prev: Vec<u32>,
    next: Vec<u32>,
    /// Most and least recently used nodes (`NIL` when empty).
    head: u32,
    tail: u32,
    n: usize,
}

const NIL: u32 = u32::MAX;

impl LruShadow {
    pub fn new(n: usize) -> LruShadow {
        assert!(n >= 1 && n < NIL as usize, "an LRU shadow of {n} lines");
        LruShadow {
            map: LineMap::default(),
            line: Vec::with_capacity(n),
            prev: Vec::with_capacity(n),
            next: Vec::with_capacity(n),
            head: NIL,
            tail: NIL,
            n,
        }
    }

    #[inline(always)]
    fn unlink(&mut self, k: u32) {
        let (p, x) = (self.prev[k as usize], self.next[k as usize]);
        if p == NIL {
            self.head = x
        } else {
            self.next[p as usize] = x
        }
        if x == NIL {
            self.tail = p
        } else {
            self.prev[x as usize] = p
        }
    }

    #[inline(always)]
    fn push_front(&mut self, k: u32) {
        self.prev[k as usize] = NIL;
        self.next[k as usize] = self.head;
        if self.head != NIL {
            self.prev[self.head as usize] = k;
        } else {
            self.tail = k;
        }
        self.head = k;
    }

    /// Records a reference to `line` and says what it would have been.
    #[inline(always)]
    pub fn access(&mut self, line: u64) -> Reuse {
        self.access_hinted(line, NIL).0
    }

    /// [`LruShadow::access`] with a guess at the line's node, which the guess saves the
    /// hash look-up of when it is right (a real cache's entry remembers the node its line
    /// had: a hit in the real cache is mostly a hit in the shadow, on the same node).
    /// A node holds exactly the resident line `line[node]`, so a node whose line is `line`
    /// is the line's node, and the answer is the look-up's, guess or no guess. Returns the
    /// answer and the line's node now.
    #[inline(always)]
    pub fn access_hinted(&mut self, line: u64, hint: u32) -> (Reuse, u32) {
        if self.line.get(hint as usize) == Some(&line) {
            if self.head != hint {
                self.unlink(hint);
                self.push_front(hint);
            }
            return (Reuse::Conflict, hint);
        }
        let slot = self.map.entry(line).or_insert(NIL - 1);
        let k = *slot;
        if k < NIL - 1 {
            // Resident: a fully-associative cache of n lines hits.
            if self.head != k {
                self.unlink(k);
                self.push_front(k);
            }
            return (Reuse::Conflict, k);
        }
        let reuse = if k == NIL { Reuse::Capacity } else { Reuse::Cold };
        let node = if self.line.len() < self.n {
            self.line.push(line);
            self.prev.push(NIL);
            self.next.push(NIL);
            (self.line.len() - 1) as u32
        } else {
            let t = self.tail;
            self.unlink(t);
            let old = self.line[t as usize];
            self.map.insert(old, NIL);
            self.line[t as usize] = line;
            t
        };
        self.map.insert(line, node);
        self.push_front(node);
        (reuse, node)
    }
}

#[cfg(test)]
mod lru_shadow_tests {
    use super::*;

    /// The shadow says what the one-pass stack algorithm says, reference by reference, for
    /// every size from 1 to beyond the distinct lines, on a stream with locality.
    #[test]
    fn the_shadow_classifies_as_the_stack_distance_does() {
        let mut x = 12345u64;
        let stream: Vec<u64> = (0..4000)
            .map(|k| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let r = x >> 33;
                // Mostly near a slowly moving centre, sometimes far: reuse at every distance.
                if r.is_multiple_of(7) {
                    r % 997
                } else {
                    (k / 16) as u64 + r % 12
                }
            })
            .collect();
        for n in [1, 2, 3, 8, 31, 64, 300, 2000] {
            let (mut sd, mut sh) = (StackDistance::new(), LruShadow::new(n));
            for (k, &l) in stream.iter().enumerate() {
                let want = match sd.access(l) {
                    None => Reuse::Cold,
                    Some(d) if d >= n => Reuse::Capacity,
                    Some(_) => Reuse::Conflict,
                };
                assert_eq!(sh.access(l), want, "size {n}, reference {k} (line {l})");
            }
        }
    }

    /// A guessed node changes nothing the shadow says: right guesses (the node a line
    /// had at its last reference, as a cache entry remembers it), stale ones and garbage.
    #[test]
    fn a_hint_changes_no_answer() {
        let mut x = 99u64;
        let mut last = std::collections::HashMap::new();
        for n in [1, 3, 16, 64] {
            let (mut plain, mut hinted) = (LruShadow::new(n), LruShadow::new(n));
            for k in 0..6000u32 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let l = if (x >> 40).is_multiple_of(5) { x >> 50 } else { u64::from(k / 8) + (x >> 60) };
                let hint = match k % 3 {
                    0 => last.get(&l).copied().unwrap_or(NIL),
                    1 => (x >> 20) as u32 % (n as u32 + 2),
                    _ => NIL,
                };
                let (r, node) = hinted.access_hinted(l, hint);
                assert_eq!(r, plain.access(l), "size {n}, reference {k} (line {l}, hint {hint})");
                assert_eq!(hinted.line[node as usize], l);
                last.insert(l, node);
            }
        }
    }
}
