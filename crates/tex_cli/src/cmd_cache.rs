//! `tmu cache`: the scene's texel address stream, its Dinero IV trace, fully associative
//! LRU miss rates and fill bandwidth for every cache size in one pass, and set-associative
//! LRU misses for every size and associativity in one pass.
//!
//! Two routes to the same figures. [`Study`] is the streamed one `tmu cache` takes
//! ([`study`], docs/ARCHITECTURE.md 12 and 18.1): the frame is walked in bands
//! ([`walk_bands`]) and each band feeds every accumulator at once, so only a band of
//! addresses, the texel memory and the accumulators' state (bounded by the distinct lines)
//! are held, whatever the frame's height. The whole-frame route holds the trace:
//! [`render`], [`Stream::new`], [`one_pass`], [`kinds`], [`separate_runs`], [`assoc_pass`]
//! and [`assoc_separate_runs`]; `--compare` needs it (the separate runs replay the trace),
//! and section 12 of docs/ARCHITECTURE.md is rendered from it by
//! `crates/tex_cli/tests/figures.rs`. Both give their tables through the same [`sizes`],
//! [`assoc_sizes`] and [`plots`] on [`Counts`], and `crates/tex_cli/tests/cache_stream.rs`
//! checks that the two routes agree field by field.

use anyhow::{anyhow, Context, Result};
use std::path::Path;
use std::time::Instant;
use tex_addr_gen::driver::ProgrammedScene;
use tex_addr_gen::{AddrOut, Layout};
use tex_cache::allassoc::AllAssoc;
use tex_cache::assoc::{simulate, write_refs_din, Cache, CacheConfig, CacheStats, Policy};
use tex_cache::{fragment_lines, fragment_reads, lru_misses, write_din, StackDistance, TEXEL_BYTES};
use tex_func::pipeline::{PipeConfig, PipeImage};
use tex_scene::LoadedScene;

/// `--layout`: how the driver stores the textures.
pub fn parse_layout(s: &str) -> Result<tex_addr_gen::Layout> {
    Ok(match s {
        "tiled" => tex_addr_gen::Layout::Tiled,
        "linear" => tex_addr_gen::Layout::Linear,
        "morton" => tex_addr_gen::Layout::Morton,
        o => anyhow::bail!("--layout {o}: expected tiled, linear or morton"),
    })
}

/// The cache sizes of the fully associative table, in KB.
pub const SIZES_KB: [u64; 8] = [1, 2, 4, 8, 16, 32, 64, 128];

/// The size of the set-associative table, in KB.
pub const KINDS_KB: u64 = 16;

/// The rows of the set-associative table: ways (0: fully associative, one set of every
/// line), policy, split into two halves by level parity.
pub const KINDS: [(usize, Policy, bool); 9] = [
    (1, Policy::Lru, false),
    (2, Policy::Lru, false),
    (4, Policy::Lru, false),
    (4, Policy::Fifo, false),
    (4, Policy::Plru, false),
    (8, Policy::Lru, false),
    (4, Policy::Lru, true),
    (4, Policy::Plru, true),
    (0, Policy::Lru, false),
];

/// The default address generator with tiles and lines of `2^tile_bits` texels a side.
pub fn addr_config(tile_bits: u32) -> Result<tex_addr_gen::AddrConfig> {
    let addr = tex_addr_gen::AddrConfig { tile_bits, ..Default::default() };
    addr.validate().map_err(|e| anyhow!("--tile-bits: {e}"))?;
    Ok(addr)
}

/// The functional pipeline's configuration for `scene` with textures in `layout` and tiles
/// and lines of `2^tile_bits` texels a side: what [`render`] and [`walk_bands`] both
/// address with, so the two routes see the same addresses.
pub fn pipe_config(scene: &LoadedScene, layout: Layout, tile_bits: u32) -> Result<PipeConfig> {
    // A mesh scene (a plane per triangle) gets a plane table that holds it.
    let addr = addr_config(tile_bits)?.fitted_to(scene.scene.planes.len());
    Ok(PipeConfig { layout, addr, ..Default::default() })
}

/// The functional pipeline on `scene` with textures in `layout` and tiles and lines of
/// `2^tile_bits` texels a side: the addresses every stream of [`Stream::new`] reorders.
/// The whole frame is held: the streamed route is [`walk_bands`].
pub fn render(scene: &LoadedScene, layout: Layout, tile_bits: u32) -> Result<PipeImage> {
    let cfg = pipe_config(scene, layout, tile_bits)?;
    tex_func::pipeline::render(scene, &cfg).map_err(|e| anyhow!("{e}"))
}

/// `scene` in texel memory as [`render`] programs it: the configuration and the driver's
/// tables [`walk_bands`] addresses with (the texture memory, held for the whole walk).
pub fn program(scene: &LoadedScene, layout: Layout, tile_bits: u32) -> Result<(PipeConfig, ProgrammedScene)> {
    let cfg = pipe_config(scene, layout, tile_bits)?;
    let programmed = tex_addr_gen::driver::program_scene(&cfg.addr, scene, layout).map_err(|e| anyhow!("{e}"))?;
    Ok((cfg, programmed))
}

/// The texel address stream of `scene`'s frame ([`program`]med as `cfg`, `programmed`) in
/// `tile` x `tile` screen tiles (0 or 1: raster order), a band at a time: `f` gets each
/// band's addresses, top band first, so the bands one after the other are the whole
/// frame's stream in its order (`tex_func::frame`). Only a band is held; `f`'s error stops
/// the walk.
pub fn walk_bands(
    scene: &LoadedScene,
    cfg: &PipeConfig,
    programmed: &ProgrammedScene,
    tile: u32,
    mut f: impl FnMut(&[AddrOut]) -> Result<()>,
) -> Result<()> {
    for rows in tex_func::frame::bands(scene.height(), tile) {
        f(&tex_func::frame::band_addresses(scene, cfg, programmed, rows, tile))?;
    }
    Ok(())
}

/// What the tables take of a stream besides the accumulators: its geometry and its
/// counts, a few words whatever the frame ([`Stream::counts`] of a whole stream, or
/// [`Counts::add`] fragment by fragment).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counts {
    pub layout: Layout,
    /// Screen tiles of `tile` x `tile` pixels (0 or 1: raster order).
    pub tile: u32,
    pub tile_bits: u32,
    pub line_texels: u64,
    pub fragments: u64,
    /// Texel reads: 4 per fragment, 8 when it needs its coarse quad.
    pub reads: u64,
    /// Line references: each fragment's distinct lines per level (`tex_cache::fragment_lines`), summed.
    pub line_refs: u64,
}

impl Counts {
    /// No fragments yet, lines of `2^tile_bits` texels a side.
    pub fn new(layout: Layout, tile_bits: u32, tile: u32) -> Counts {
        let line_texels = tex_addr_gen::AddrConfig { tile_bits, ..Default::default() }.line_texels();
        Counts { layout, tile, tile_bits, line_texels, fragments: 0, reads: 0, line_refs: 0 }
    }

    /// Counts one fragment that makes `lines` line references.
    pub fn add(&mut self, a: &AddrOut, lines: usize) {
        self.fragments += 1;
        self.reads += fragment_reads(a).count() as u64;
        self.line_refs += lines as u64;
    }

    pub fn line_bytes(&self) -> u64 {
        self.line_texels * TEXEL_BYTES
    }

    /// Bytes a fragment reads without a cache.
    pub fn uncached_bytes_per_fragment(&self) -> f64 {
        (self.reads * TEXEL_BYTES) as f64 / self.fragments.max(1) as f64
    }

    /// Lines of a cache of `kb` KB.
    pub fn cache_lines(&self, kb: u64) -> usize {
        (kb * 1024 / self.line_bytes()) as usize
    }
}

/// A scene's texel address stream in one rasterisation order, and its line references:
/// the whole trace in memory (about 100 bytes a fragment), for the separate runs of
/// `--compare` and the docs' figures; `tmu cache` itself streams ([`Study`]).
pub struct Stream {
    pub layout: Layout,
    /// Screen tiles of `tile` x `tile` pixels (0 or 1: raster order).
    pub tile: u32,
    pub tile_bits: u32,
    pub line_texels: u64,
    /// The fragments' addresses in rasterisation order.
    pub addr: Vec<AddrOut>,
    /// Texel reads: 4 per fragment, 8 when it needs its coarse quad.
    pub reads: u64,
    /// The line references of each fragment (`tex_cache::fragment_lines`), fragment after fragment.
    pub lines: Vec<u64>,
}

impl Stream {
    /// The stream of `pipe` (from [`render`] with `layout` and `tile_bits`) in `tile` x
    /// `tile` screen tiles.
    pub fn new(pipe: &PipeImage, layout: Layout, tile_bits: u32, tile: u32) -> Stream {
        let addr: Vec<AddrOut> = if tile > 1 {
            tex_func::pipeline::tile_order(&pipe.fragments, tile).iter().map(|&k| pipe.addr[k]).collect()
        } else {
            pipe.addr.clone()
        };
        Stream::of_addresses(addr, layout, tile_bits, tile)
    }

    /// The stream of `addr`, already in `tile` x `tile` rasterisation order (the bands of
    /// [`walk_bands`] one after the other).
    pub fn of_addresses(addr: Vec<AddrOut>, layout: Layout, tile_bits: u32, tile: u32) -> Stream {
        let line_texels = tex_addr_gen::AddrConfig { tile_bits, ..Default::default() }.line_texels();
        let reads = addr.iter().map(|a| fragment_reads(a).count() as u64).sum();
        let lines = addr.iter().flat_map(|a| fragment_lines(a, line_texels)).collect();
        Stream { layout, tile, tile_bits, line_texels, addr, reads, lines }
    }

    /// The stream's geometry and counts, as [`Study`] accumulates them.
    pub fn counts(&self) -> Counts {
        Counts {
            layout: self.layout,
            tile: self.tile,
            tile_bits: self.tile_bits,
            line_texels: self.line_texels,
            fragments: self.addr.len() as u64,
            reads: self.reads,
            line_refs: self.lines.len() as u64,
        }
    }

    pub fn fragments(&self) -> u64 {
        self.addr.len() as u64
    }

    pub fn line_bytes(&self) -> u64 {
        self.counts().line_bytes()
    }

    /// Bytes a fragment reads without a cache.
    pub fn uncached_bytes_per_fragment(&self) -> f64 {
        self.counts().uncached_bytes_per_fragment()
    }

    /// Lines of a cache of `kb` KB.
    pub fn cache_lines(&self, kb: u64) -> usize {
        self.counts().cache_lines(kb)
    }
}

/// Mattson's stack algorithm over the stream: the misses of every fully associative LRU
/// size at once (`cold` is the number of distinct lines).
pub fn one_pass(s: &Stream) -> StackDistance {
    let mut sd = StackDistance::with_capacity(s.lines.len());
    for &l in &s.lines {
        sd.access(l);
    }
    sd
}

/// One row of the fully associative table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeRow {
    pub kb: u64,
    pub lines: usize,
    pub misses: u64,
    /// Hits over line references (a fraction).
    pub hit_rate: f64,
    pub bytes_per_fragment: f64,
    /// The uncached bytes per fragment over `bytes_per_fragment`.
    pub vs_uncached: f64,
}

/// The fully associative LRU table at `kbs`, from the one pass `sd` over the stream of
/// `s` ([`Stream::counts`] or [`Study::counts`]).
pub fn sizes(s: &Counts, sd: &StackDistance, kbs: &[u64]) -> Vec<SizeRow> {
    kbs.iter()
        .map(|&kb| {
            let lines = s.cache_lines(kb);
            let misses = sd.misses(lines);
            let bpf = (misses * s.line_bytes()) as f64 / s.fragments.max(1) as f64;
            SizeRow {
                kb,
                lines,
                misses,
                hit_rate: 1.0 - misses as f64 / s.line_refs.max(1) as f64,
                bytes_per_fragment: bpf,
                vs_uncached: s.uncached_bytes_per_fragment() / bpf.max(1e-12),
            }
        })
        .collect()
}

/// One row of the set-associative table.
#[derive(Clone, Debug, PartialEq)]
pub struct KindRow {
    /// Ways per set (all the cache's lines when fully associative).
    pub ways: usize,
    pub fully_associative: bool,
    pub policy: Policy,
    pub split_by_level: bool,
    pub stats: CacheStats,
    pub bytes_per_fragment: f64,
}

/// The cache of `kb` KB for the row `(ways, policy, split)` of a table like [`KINDS`]
/// (ways 0: fully associative) with lines of `line_texels` texels, checked.
fn kind_cache(line_texels: u64, kb: u64, (ways, policy, split): (usize, Policy, bool)) -> Result<Cache> {
    let line_bytes = line_texels * TEXEL_BYTES;
    let ways = if ways == 0 { (kb * 1024 / line_bytes) as usize } else { ways };
    let cfg = CacheConfig { line_texels, ..CacheConfig::new(kb * 1024, ways, policy, split) };
    Cache::new(cfg).map_err(|e| anyhow!("cache geometry: {e}"))
}

/// The row of `cache` (built by [`kind_cache`] for `row`) after `fragments` fragments.
fn kind_row(cache: &Cache, (ways, _, _): (usize, Policy, bool), fragments: u64) -> KindRow {
    let cfg = cache.config();
    let stats = cache.stats().clone();
    let bytes_per_fragment = stats.bytes_filled as f64 / fragments.max(1) as f64;
    KindRow {
        ways: cfg.ways,
        fully_associative: ways == 0,
        policy: cfg.policy,
        split_by_level: cfg.split_by_level,
        stats,
        bytes_per_fragment,
    }
}

/// The set-associative cache of `kb` KB on `s` for each `(ways, policy, split)` of `rows`
/// (ways 0: fully associative): misses by kind, hit rates, fill bytes.
pub fn kinds(s: &Stream, kb: u64, rows: &[(usize, Policy, bool)]) -> Result<Vec<KindRow>> {
    rows.iter()
        .map(|&row| {
            let mut c = kind_cache(s.line_texels, kb, row)?;
            s.addr.iter().for_each(|a| c.access_fragment(a));
            Ok(kind_row(&c, row, s.fragments()))
        })
        .collect()
}

/// One LRU simulation per size of `kbs`, the slow way: their miss counts, an error unless
/// each equals the one pass `sd`'s.
pub fn separate_runs(s: &Stream, sd: &StackDistance, kbs: &[u64]) -> Result<Vec<u64>> {
    kbs.iter()
        .map(|&kb| {
            let n = s.cache_lines(kb);
            let m = lru_misses(&s.lines, n);
            if m != sd.misses(n) {
                return Err(anyhow!("one-pass and separate LRU runs disagree at {kb} KB: {} vs {m}", sd.misses(n)));
            }
            Ok(m)
        })
        .collect()
}

/// The ways of the one-pass set-associative LRU table (its sizes are [`SIZES_KB`]).
pub const ASSOC_WAYS: [usize; 5] = [1, 2, 4, 8, 16];

/// The LRU cache of `kb` KB with `ways` ways on lines of `line_texels` texels (halves by
/// level parity when `split`), `None` unless the geometry exists (a whole, power-of-two
/// number of sets).
pub fn assoc_config(line_texels: u64, kb: u64, ways: usize, split: bool) -> Option<CacheConfig> {
    let cfg = CacheConfig { line_texels, ..CacheConfig::new(kb * 1024, ways, Policy::Lru, split) };
    cfg.validate().ok().map(|_| cfg)
}

/// An empty one pass ([`AllAssoc`]) deep and wide enough for every geometry of `kbs` x
/// `ways` that exists with lines of `line_texels` texels: its state is fixed by the
/// largest geometry, whatever the stream.
pub fn assoc_new(line_texels: u64, kbs: &[u64], ways: &[usize], split: bool) -> AllAssoc {
    let cfgs = kbs.iter().flat_map(|&kb| ways.iter().filter_map(move |&w| assoc_config(line_texels, kb, w, split)));
    let (sets_log2, max_ways) = cfgs.fold((0, 1), |(j, w), c| (j.max(c.sets().trailing_zeros()), w.max(c.ways)));
    AllAssoc::with_halves(sets_log2, max_ways, split)
}

/// The one pass ([`assoc_new`]) over `s`'s references as [`simulate`] makes them.
pub fn assoc_pass(s: &Stream, kbs: &[u64], ways: &[usize], split: bool) -> AllAssoc {
    let mut aa = assoc_new(s.line_texels, kbs, ways, split);
    s.addr.iter().for_each(|a| aa.add_fragment(a, s.line_texels));
    aa
}

/// One size of the set-associative LRU table: per way count of the table, the misses
/// (`None`: no such geometry, fewer lines than ways).
#[derive(Clone, Debug, PartialEq)]
pub struct AssocRow {
    pub kb: u64,
    pub lines: usize,
    pub misses: Vec<Option<u64>>,
}

/// The set-associative LRU table at `kbs` x `ways`, from the one pass `aa` over the
/// stream of `s` ([`assoc_pass`] or [`Study`] with the same sizes, ways and split).
pub fn assoc_sizes(s: &Counts, aa: &AllAssoc, kbs: &[u64], ways: &[usize]) -> Vec<AssocRow> {
    kbs.iter()
        .map(|&kb| AssocRow {
            kb,
            lines: s.cache_lines(kb),
            misses: ways
                .iter()
                .map(|&w| assoc_config(s.line_texels, kb, w, aa.split_by_level()).and_then(|c| aa.misses_of(&c)))
                .collect(),
        })
        .collect()
}

/// One [`simulate`] per geometry of `kbs` x `ways` that exists, the slow way: their miss
/// counts (rows as [`assoc_sizes`]'), an error unless each equals the one pass `aa`'s.
pub fn assoc_separate_runs(s: &Stream, aa: &AllAssoc, kbs: &[u64], ways: &[usize]) -> Result<Vec<AssocRow>> {
    kbs.iter()
        .map(|&kb| {
            let misses = ways
                .iter()
                .map(|&w| {
                    let Some(cfg) = assoc_config(s.line_texels, kb, w, aa.split_by_level()) else { return Ok(None) };
                    let m = simulate(cfg, &s.addr).map_err(|e| anyhow!("cache geometry: {e}"))?.misses();
                    match aa.misses_of(&cfg) {
                        Some(one) if one == m => Ok(Some(m)),
                        one => Err(anyhow!("one pass and simulate disagree at {kb} KB, {w} ways: {one:?} vs {m}")),
                    }
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(AssocRow { kb, lines: s.cache_lines(kb), misses })
        })
        .collect()
}

/// The median of `repeats` timings of `f`, in seconds, and its last result.
fn median_time<T>(repeats: usize, mut f: impl FnMut() -> Result<T>) -> Result<(f64, T)> {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        last = Some(f()?);
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], last.expect("one repeat at least")))
}

/// `cache.svg` of `tmu cache --plots`: miss rate and fill bytes per fragment against cache
/// size, the fully associative curve from the stack distances `sd` and one curve per way
/// count from the set-associative one pass `aa`.
pub fn plots(s: &Counts, sd: &StackDistance, aa: &AllAssoc, kbs: &[u64], ways: &[usize]) -> Result<String> {
    use tex_plot::{panels, LineChart, Series};
    let refs = aa.refs().max(1) as f64;
    let frags = s.fragments.max(1) as f64;
    let lb = s.line_bytes() as f64;
    let table = assoc_sizes(s, aa, kbs, ways);
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (k, &w) in ways.iter().enumerate() {
        let pts = table.iter().filter_map(|r| r.misses[k].map(|m| (r.kb as f64, m as f64))).collect::<Vec<_>>();
        if !pts.is_empty() {
            curves.push((format!("{w}-way"), pts));
        }
    }
    let fully: Vec<(f64, f64)> = sizes(s, sd, kbs).iter().map(|r| (r.kb as f64, r.misses as f64)).collect();
    curves.push(("fully associative".into(), fully));
    let chart = |title: &str, y: &str, scale: f64| LineChart {
        log2_x: true,
        series: curves
            .iter()
            .map(|(n, v)| Series::new(n.clone(), v.iter().map(|p| (p.0, p.1 * scale)).collect()))
            .collect(),
        ..LineChart::new(title, "cache size (KB)", y)
    };
    let miss = chart(&format!("LRU miss rate, {} B lines", s.line_bytes()), "miss rate", 1.0 / refs);
    let bytes = chart("Fill bytes per fragment", "bytes per fragment", lb / frags);
    panels(&[miss, bytes], 2).map_err(|e| anyhow!("cache.svg: {e}"))
}

/// The streamed study: every accumulator of `tmu cache`'s tables fed the same fragments
/// in the frame's order, a band at a time ([`Study::add`]). Its state is the counts, the
/// stack distances (a map and a Fenwick tree over the distinct lines, renumbered when its
/// slots run out), one [`Cache`] per row of [`KINDS`] (sets, and a shadow stack over the
/// distinct lines) and one [`AllAssoc`] (fixed by its largest geometry): bounded by the
/// texture lines the frame touches, not by its fragments.
pub struct Study {
    pub counts: Counts,
    /// Mattson's one pass over the line references ([`one_pass`]'s).
    pub sd: StackDistance,
    /// The [`KINDS`] rows' caches of [`KINDS_KB`] KB, in order.
    caches: Vec<Cache>,
    /// The set-associative one pass over [`SIZES_KB`] x [`ASSOC_WAYS`], unsplit
    /// ([`assoc_pass`]'s).
    pub aa: AllAssoc,
}

impl Study {
    /// Nothing seen yet; an error if a [`KINDS`] row is no cache with these lines.
    pub fn new(layout: Layout, tile_bits: u32, tile: u32) -> Result<Study> {
        let counts = Counts::new(layout, tile_bits, tile);
        let caches = KINDS.iter().map(|&row| kind_cache(counts.line_texels, KINDS_KB, row)).collect::<Result<_>>()?;
        let aa = assoc_new(counts.line_texels, &SIZES_KB, &ASSOC_WAYS, false);
        Ok(Study { counts, sd: StackDistance::new(), caches, aa })
    }

    /// The next fragments of the stream, in its order: every accumulator sees them one
    /// fragment at a time, as the whole-frame functions do over the whole trace.
    pub fn add(&mut self, band: &[AddrOut]) {
        let lt = self.counts.line_texels;
        for a in band {
            let lines = fragment_lines(a, lt);
            self.counts.add(a, lines.len());
            for &l in &lines {
                self.sd.access(l);
            }
            for c in &mut self.caches {
                c.access_fragment(a);
            }
            self.aa.add_fragment(a, lt);
        }
    }

    /// The set-associative table of [`KINDS_KB`] KB over [`KINDS`] ([`kinds`]'s rows).
    pub fn kinds(&self) -> Vec<KindRow> {
        self.caches.iter().zip(KINDS).map(|(c, row)| kind_row(c, row, self.counts.fragments)).collect()
    }
}

/// [`Study`] of `scene`'s frame ([`program`]med as `cfg`, `programmed`), walked in bands
/// ([`walk_bands`]); `also` gets each band after the study (the din trace, or
/// `--compare`'s copy of the trace).
pub fn study(
    scene: &LoadedScene,
    (cfg, programmed): (&PipeConfig, &ProgrammedScene),
    tile: u32,
    mut also: impl FnMut(&[AddrOut]) -> Result<()>,
) -> Result<Study> {
    let mut st = Study::new(cfg.layout, cfg.addr.tile_bits, tile)?;
    walk_bands(scene, cfg, programmed, tile, |band| {
        st.add(band);
        also(band)
    })?;
    Ok(st)
}

/// A trace file `p` created for writing, with its path and a count of what was written.
fn create_trace(p: Option<&Path>) -> Result<Option<(&Path, std::io::BufWriter<std::fs::File>, u64)>> {
    let Some(p) = p else { return Ok(None) };
    let f = std::fs::File::create(p).with_context(|| format!("{}: cannot create", p.display()))?;
    Ok(Some((p, std::io::BufWriter::new(f), 0)))
}

/// `tmu cache` on `scene` (loaded from `scene_path`, maybe resized): the streamed
/// [`study`], its tables, and with `din` the trace, with `refs` the line references the
/// caches count ([`write_refs_din`]) and with `plots_dir` `cache.svg`.
/// `compare` also keeps the whole trace (a [`Stream`], about 100 bytes a fragment) for
/// the separate runs it times against the one passes.
#[allow(clippy::too_many_arguments)]
pub fn cache(
    scene_path: &Path,
    scene: &LoadedScene,
    din: Option<&Path>,
    refs: Option<&Path>,
    compare: bool,
    tile: u32,
    layout: &str,
    tile_bits: u32,
    plots_dir: Option<&Path>,
) -> Result<()> {
    let layout = parse_layout(layout)?;
    addr_config(tile_bits)?;
    let (cfg, programmed) =
        program(scene, layout, tile_bits).map_err(|e| anyhow!("{}: {e:#}", scene_path.display()))?;
    let mut din_out = create_trace(din)?;
    let mut refs_out = create_trace(refs)?;
    let line_texels = cfg.addr.line_texels();
    let mut trace: Vec<AddrOut> = Vec::new();
    let st = study(scene, (&cfg, &programmed), tile, |band| {
        if let Some((p, w, n)) = &mut din_out {
            *n += write_din(w, band).with_context(|| format!("{}: cannot write", p.display()))?;
        }
        if let Some((p, w, n)) = &mut refs_out {
            *n += write_refs_din(w, band, line_texels).with_context(|| format!("{}: cannot write", p.display()))?;
        }
        if compare {
            trace.extend_from_slice(band);
        }
        Ok(())
    })?;
    drop(programmed);
    if let Some((p, mut w, n)) = din_out {
        std::io::Write::flush(&mut w).with_context(|| format!("{}: cannot write", p.display()))?;
        println!("{}: {n} texel reads in Dinero IV din format (label 0, byte address)", p.display());
    }
    if let Some((p, mut w, n)) = refs_out {
        std::io::Write::flush(&mut w).with_context(|| format!("{}: cannot write", p.display()))?;
        println!(
            "{}: {n} line references in Dinero IV din format (label 0, byte address of the {}-byte line)",
            p.display(),
            line_texels * TEXEL_BYTES
        );
    }
    let (s, sd, aa) = (&st.counts, &st.sd, &st.aa);
    let side = 1u32 << tile_bits;
    let line_bytes = s.line_bytes();
    println!(
        "scene {}: {} fragments, {} texel reads ({:.1} B/fragment uncached), {} line references, {} distinct lines",
        scene_path.display(),
        s.fragments,
        s.reads,
        s.uncached_bytes_per_fragment(),
        s.line_refs,
        sd.cold
    );
    let order = if tile > 1 { format!("{tile}x{tile} screen tiles") } else { "raster order".to_string() };
    let what = match layout {
        Layout::Tiled => format!("one {side}x{side} texel tile"),
        Layout::Linear => format!("{} texels of a row, linear layout", s.line_texels),
        Layout::Morton => format!("one aligned {side}x{side} block, Morton (Z-order) layout"),
    };
    println!("fully associative LRU, {line_bytes}-byte lines ({what}), fragments in {order}:");
    println!(
        "{:>8} {:>7} {:>12} {:>10} {:>14} {:>12}",
        "size", "lines", "misses", "hit_rate", "fill_B/frag", "vs_uncached"
    );
    for r in sizes(s, sd, &SIZES_KB) {
        println!(
            "{:>6}KB {:>7} {:>12} {:>9.3}% {:>14.3} {:>11.1}x",
            r.kb,
            r.lines,
            r.misses,
            100.0 * r.hit_rate,
            r.bytes_per_fragment,
            r.vs_uncached
        );
    }
    println!(
        "\n{KINDS_KB} KB set-associative, {line_bytes}-byte lines: misses by kind (cold / capacity / conflict), hit rate per level"
    );
    println!(
        "{:>5} {:>6} {:>6} | {:>9} {:>9} {:>9} | {:>8} {:>8} {:>8} | {:>12}",
        "ways", "policy", "halves", "cold", "capacity", "conflict", "hit", "fine", "coarse", "fill_B/frag"
    );
    for r in st.kinds() {
        let st = &r.stats;
        let rate = |h: u64, r: u64| if r == 0 { 0.0 } else { 100.0 * h as f64 / r as f64 };
        println!(
            "{:>5} {:>6} {:>6} | {:>9} {:>9} {:>9} | {:>7.3}% {:>7.3}% {:>7.3}% | {:>12.3}",
            r.ways,
            format!("{:?}", r.policy),
            if r.split_by_level { 2 } else { 1 },
            st.cold,
            st.capacity,
            st.conflict,
            100.0 * st.hit_rate(),
            rate(st.hits_by_level[0], st.refs_by_level[0]),
            rate(st.hits_by_level[1], st.refs_by_level[1]),
            r.bytes_per_fragment
        );
    }
    println!(
        "\nset-associative LRU, {line_bytes}-byte lines, one pass (Mattson per set count): misses (miss rate) by size and ways"
    );
    print!("{:>8}", "size");
    for w in ASSOC_WAYS {
        print!(" {:>19}", format!("{w} way{}", if w == 1 { "" } else { "s" }));
    }
    println!();
    let refs = aa.refs().max(1) as f64;
    for r in assoc_sizes(s, aa, &SIZES_KB, &ASSOC_WAYS) {
        print!("{:>6}KB", r.kb);
        for m in &r.misses {
            match m {
                Some(m) => print!(" {:>19}", format!("{m} ({:.3}%)", 100.0 * *m as f64 / refs)),
                None => print!(" {:>19}", "-"),
            }
        }
        println!();
    }
    if let Some(d) = plots_dir {
        std::fs::create_dir_all(d).with_context(|| format!("{}: cannot create", d.display()))?;
        let p = d.join("cache.svg");
        std::fs::write(&p, plots(s, sd, aa, &SIZES_KB, &ASSOC_WAYS)?)
            .with_context(|| format!("{}: cannot write", p.display()))?;
        println!("{}: miss rate and fill bytes against cache size", p.display());
    }
    if compare {
        // The benchmark replays the whole trace (kept by the walk above): one pass against
        // one simulation per size, on the same references.
        let ts = Stream::of_addresses(trace, layout, tile_bits, tile);
        let t0 = Instant::now();
        let sd = one_pass(&ts);
        let one_pass_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        separate_runs(&ts, &sd, &SIZES_KB)?;
        let separate = t1.elapsed().as_secs_f64();
        println!(
            "one pass {:.3} s vs {} separate LRU runs {:.3} s: {:.1}x (same results)",
            one_pass_s,
            SIZES_KB.len(),
            separate,
            separate / one_pass_s.max(1e-9)
        );
        // The set-associative table by one simulate per geometry, median of 3 each.
        let table = assoc_sizes(s, aa, &SIZES_KB, &ASSOC_WAYS);
        let geometries = table.iter().flat_map(|r| &r.misses).filter(|m| m.is_some()).count();
        let (one, _) = median_time(3, || Ok(assoc_pass(&ts, &SIZES_KB, &ASSOC_WAYS, false)))?;
        let (sep, _) = median_time(3, || assoc_separate_runs(&ts, aa, &SIZES_KB, &ASSOC_WAYS))?;
        println!(
            "set-associative: one pass {one:.3} s vs {geometries} separate simulate runs {sep:.3} s (medians of 3): {:.1}x (same miss counts)",
            sep / one.max(1e-9)
        );
    }
    Ok(())
}
