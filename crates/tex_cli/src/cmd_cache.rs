//! `tmu cache`: the scene's texel address stream, its Dinero IV trace, fully associative
//! LRU miss rates and fill bandwidth for every cache size in one pass, and set-associative
//! LRU misses for every size and associativity in one pass.
//!
//! The measurement is [`render`], [`Stream::new`], [`one_pass`], [`sizes`], [`kinds`]
//! and [`separate_runs`], and for set-associative LRU sizing [`assoc_pass`],
//! [`assoc_sizes`] and [`assoc_separate_runs`]; [`cache`] prints them. Section 12 of
//! docs/ARCHITECTURE.md is rendered from the same functions by
//! `crates/tex_cli/tests/figures.rs`.

use anyhow::{anyhow, Context, Result};
use std::path::Path;
use std::time::Instant;
use tex_addr_gen::{AddrOut, Layout};
use tex_cache::allassoc::AllAssoc;
use tex_cache::assoc::{simulate, CacheConfig, CacheStats, Policy};
use tex_cache::{fragment_lines, fragment_reads, lru_misses, write_din, StackDistance, TEXEL_BYTES};
use tex_func::pipeline::{PipeConfig, PipeImage};
use tex_scene::{LoadedScene, Scene};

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

/// The functional pipeline on `scene` with textures in `layout` and tiles and lines of
/// `2^tile_bits` texels a side: the addresses every stream of [`Stream::new`] reorders.
pub fn render(scene: &LoadedScene, layout: Layout, tile_bits: u32) -> Result<PipeImage> {
    // A mesh scene (a plane per triangle) gets a plane table that holds it.
    let addr = addr_config(tile_bits)?.fitted_to(scene.scene.planes.len());
    let cfg = PipeConfig { layout, addr, ..Default::default() };
    tex_func::pipeline::render(scene, &cfg).map_err(|e| anyhow!("{e}"))
}

/// A scene's texel address stream in one rasterisation order, and its line references.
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
    /// The distinct lines of each fragment, fragment after fragment.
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
        let line_texels = tex_addr_gen::AddrConfig { tile_bits, ..Default::default() }.line_texels();
        let reads = addr.iter().map(|a| fragment_reads(a).count() as u64).sum();
        let lines = addr.iter().flat_map(|a| fragment_lines(a, line_texels)).collect();
        Stream { layout, tile, tile_bits, line_texels, addr, reads, lines }
    }

    pub fn fragments(&self) -> u64 {
        self.addr.len() as u64
    }

    pub fn line_bytes(&self) -> u64 {
        self.line_texels * TEXEL_BYTES
    }

    /// Bytes a fragment reads without a cache.
    pub fn uncached_bytes_per_fragment(&self) -> f64 {
        (self.reads * TEXEL_BYTES) as f64 / self.fragments().max(1) as f64
    }

    /// Lines of a cache of `kb` KB.
    pub fn cache_lines(&self, kb: u64) -> usize {
        (kb * 1024 / self.line_bytes()) as usize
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

/// The fully associative LRU table at `kbs`, from the one pass `sd` over `s`.
pub fn sizes(s: &Stream, sd: &StackDistance, kbs: &[u64]) -> Vec<SizeRow> {
    kbs.iter()
        .map(|&kb| {
            let lines = s.cache_lines(kb);
            let misses = sd.misses(lines);
            let bpf = (misses * s.line_bytes()) as f64 / s.fragments().max(1) as f64;
            SizeRow {
                kb,
                lines,
                misses,
                hit_rate: 1.0 - misses as f64 / s.lines.len().max(1) as f64,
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

/// The set-associative cache of `kb` KB on `s` for each `(ways, policy, split)` of `rows`
/// (ways 0: fully associative): misses by kind, hit rates, fill bytes.
pub fn kinds(s: &Stream, kb: u64, rows: &[(usize, Policy, bool)]) -> Result<Vec<KindRow>> {
    rows.iter()
        .map(|&(ways, policy, split)| {
            let fully = ways == 0;
            let ways = if fully { s.cache_lines(kb) } else { ways };
            let cfg = CacheConfig { line_texels: s.line_texels, ..CacheConfig::new(kb * 1024, ways, policy, split) };
            let stats = simulate(cfg, &s.addr).map_err(|e| anyhow!("cache geometry: {e}"))?;
            let bytes_per_fragment = stats.bytes_filled as f64 / s.fragments().max(1) as f64;
            Ok(KindRow { ways, fully_associative: fully, policy, split_by_level: split, stats, bytes_per_fragment })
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

/// The LRU cache of `kb` KB with `ways` ways on `s`'s lines (halves by level parity when
/// `split`), `None` unless the geometry exists (a whole, power-of-two number of sets).
pub fn assoc_config(s: &Stream, kb: u64, ways: usize, split: bool) -> Option<CacheConfig> {
    let cfg = CacheConfig { line_texels: s.line_texels, ..CacheConfig::new(kb * 1024, ways, Policy::Lru, split) };
    cfg.validate().ok().map(|_| cfg)
}

/// The one pass ([`AllAssoc`]) over `s`'s references as [`simulate`] makes them, deep
/// and wide enough for every geometry of `kbs` x `ways` that exists.
pub fn assoc_pass(s: &Stream, kbs: &[u64], ways: &[usize], split: bool) -> AllAssoc {
    let cfgs = kbs.iter().flat_map(|&kb| ways.iter().filter_map(move |&w| assoc_config(s, kb, w, split)));
    let (sets_log2, max_ways) = cfgs.fold((0, 1), |(j, w), c| (j.max(c.sets().trailing_zeros()), w.max(c.ways)));
    AllAssoc::of_fragments(&s.addr, s.line_texels, sets_log2, max_ways, split)
}

/// One size of the set-associative LRU table: per way count of the table, the misses
/// (`None`: no such geometry, fewer lines than ways).
#[derive(Clone, Debug, PartialEq)]
pub struct AssocRow {
    pub kb: u64,
    pub lines: usize,
    pub misses: Vec<Option<u64>>,
}

/// The set-associative LRU table at `kbs` x `ways`, from the one pass `aa` over `s`
/// ([`assoc_pass`] with the same sizes, ways and split).
pub fn assoc_sizes(s: &Stream, aa: &AllAssoc, kbs: &[u64], ways: &[usize]) -> Vec<AssocRow> {
    kbs.iter()
        .map(|&kb| AssocRow {
            kb,
            lines: s.cache_lines(kb),
            misses: ways
                .iter()
                .map(|&w| assoc_config(s, kb, w, aa.split_by_level()).and_then(|c| aa.misses_of(&c)))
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
                    let Some(cfg) = assoc_config(s, kb, w, aa.split_by_level()) else { return Ok(None) };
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
pub fn plots(s: &Stream, sd: &StackDistance, aa: &AllAssoc, kbs: &[u64], ways: &[usize]) -> Result<String> {
    use tex_plot::{panels, LineChart, Series};
    let refs = aa.refs().max(1) as f64;
    let frags = s.fragments().max(1) as f64;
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

#[allow(clippy::too_many_arguments)]
pub fn cache(
    scene_path: &Path,
    din: Option<&Path>,
    compare: bool,
    tile: u32,
    layout: &str,
    tile_bits: u32,
    plots_dir: Option<&Path>,
) -> Result<()> {
    let layout = parse_layout(layout)?;
    let scene = Scene::load(scene_path)?;
    addr_config(tile_bits)?;
    let pipe = render(&scene, layout, tile_bits).map_err(|e| anyhow!("{}: {e:#}", scene_path.display()))?;
    let s = Stream::new(&pipe, layout, tile_bits, tile);
    drop(pipe);
    let side = 1u32 << tile_bits;
    if let Some(p) = din {
        let f = std::fs::File::create(p).with_context(|| format!("{}: cannot create", p.display()))?;
        let mut w = std::io::BufWriter::new(f);
        let n = write_din(&mut w, &s.addr).with_context(|| format!("{}: cannot write", p.display()))?;
        println!("{}: {n} texel reads in Dinero IV din format (label 0, byte address)", p.display());
    }
    let t0 = Instant::now();
    let sd = one_pass(&s);
    let one_pass_s = t0.elapsed().as_secs_f64();
    let line_bytes = s.line_bytes();
    println!(
        "scene {}: {} fragments, {} texel reads ({:.1} B/fragment uncached), {} line references, {} distinct lines",
        scene_path.display(),
        s.fragments(),
        s.reads,
        s.uncached_bytes_per_fragment(),
        s.lines.len(),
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
    for r in sizes(&s, &sd, &SIZES_KB) {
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
    for r in kinds(&s, KINDS_KB, &KINDS)? {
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
    let aa = assoc_pass(&s, &SIZES_KB, &ASSOC_WAYS, false);
    println!(
        "\nset-associative LRU, {line_bytes}-byte lines, one pass (Mattson per set count): misses (miss rate) by size and ways"
    );
    print!("{:>8}", "size");
    for w in ASSOC_WAYS {
        print!(" {:>19}", format!("{w} way{}", if w == 1 { "" } else { "s" }));
    }
    println!();
    let refs = aa.refs().max(1) as f64;
    for r in assoc_sizes(&s, &aa, &SIZES_KB, &ASSOC_WAYS) {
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
        std::fs::write(&p, plots(&s, &sd, &aa, &SIZES_KB, &ASSOC_WAYS)?)
            .with_context(|| format!("{}: cannot write", p.display()))?;
        println!("{}: miss rate and fill bytes against cache size", p.display());
    }
    if compare {
        // The same table by separate simulations, one per size: the one-pass speed-up.
        let t1 = Instant::now();
        separate_runs(&s, &sd, &SIZES_KB)?;
        let separate = t1.elapsed().as_secs_f64();
        println!(
            "one pass {:.3} s vs {} separate LRU runs {:.3} s: {:.1}x (same results)",
            one_pass_s,
            SIZES_KB.len(),
            separate,
            separate / one_pass_s.max(1e-9)
        );
        // The set-associative table by one simulate per geometry, median of 3 each.
        let table = assoc_sizes(&s, &aa, &SIZES_KB, &ASSOC_WAYS);
        let geometries = table.iter().flat_map(|r| &r.misses).filter(|m| m.is_some()).count();
        let (one, _) = median_time(3, || Ok(assoc_pass(&s, &SIZES_KB, &ASSOC_WAYS, false)))?;
        let (sep, _) = median_time(3, || assoc_separate_runs(&s, &aa, &SIZES_KB, &ASSOC_WAYS))?;
        println!(
            "set-associative: one pass {one:.3} s vs {geometries} separate simulate runs {sep:.3} s (medians of 3): {:.1}x (same miss counts)",
            sep / one.max(1e-9)
        );
    }
    Ok(())
}
