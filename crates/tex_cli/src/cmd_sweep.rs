//! `tmu sweep`: the cycle model over a grid of cache geometries on one scene, for sizing a
//! texture cache with timing included (the untimed analysis is `tmu cache`): throughput,
//! hit rate, misses by kind and fill bandwidth per configuration. The runs are independent
//! and spread over the machine's cores; the table is in grid order whatever the timing.
//!
//! [`run_points`] and [`Summary`] are the whole measurement; the sweep tables of
//! docs/ARCHITECTURE.md section 13.6 are rendered from them by
//! `crates/tex_cli/tests/figures.rs`.

use anyhow::{anyhow, bail, Result};
use std::path::Path;
use tex_addr_gen::Layout;
use tex_pipe::{CacheConfig, PipeConfig, PipeStats, Policy};
use tex_scene::{LoadedScene, Scene};

fn parse_list<T>(s: &str, what: &str, f: impl Fn(&str) -> Option<T>) -> Result<Vec<T>> {
    let v: Option<Vec<T>> = s.split(',').map(|x| f(x.trim())).collect();
    match v {
        Some(v) if !v.is_empty() => Ok(v),
        _ => bail!("--{what} {s}: expected a comma-separated list"),
    }
}

/// One run of a sweep: how the textures are stored, the rasterisation order (`tile` x
/// `tile`-pixel screen tiles; 0 or 1: raster order) and the pipeline's configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Point {
    pub layout: Layout,
    pub tile: u32,
    pub cfg: PipeConfig,
}

/// The default pipeline with another cache and memory: `kb` KB, `ways`, `policy`, tiles
/// and lines of `2^tile_bits` texels a side, the memory's return bandwidth and latency.
/// Not validated (see [`PipeConfig::validate`]).
pub fn config(kb: u64, ways: usize, policy: Policy, tile_bits: u32, bytes_per_cycle: u64, latency: u64) -> PipeConfig {
    let base = PipeConfig::default();
    let addr = tex_addr_gen::AddrConfig { tile_bits, ..base.addr };
    let cache = CacheConfig { line_texels: addr.line_texels(), ..CacheConfig::new(kb * 1024, ways, policy, true) };
    let mem = tex_pipe::mem::MemConfig { bytes_per_cycle, latency, ..base.mem };
    PipeConfig { cache, addr, mem, ..base }
}

/// The figures of one run that the sweep tables print.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    pub fragments_per_clock: f64,
    /// Hits over references, both levels (a fraction).
    pub hit_rate: f64,
    /// Bytes filled from memory per fragment.
    pub bytes_per_fragment: f64,
    /// 32 bytes per fragment (uncached trilinear) over `bytes_per_fragment`.
    pub saving: f64,
}

impl Summary {
    pub fn of(st: &PipeStats) -> Summary {
        let refs = st.refs_by_level[0] + st.refs_by_level[1];
        let hits = st.hits_by_level[0] + st.hits_by_level[1];
        let bpf = st.bytes_filled as f64 / st.fragments.max(1) as f64;
        Summary {
            fragments_per_clock: st.fragments as f64 / st.cycles.max(1) as f64,
            hit_rate: hits as f64 / refs.max(1) as f64,
            bytes_per_fragment: bpf,
            saving: if bpf > 0.0 { 32.0 / bpf } else { f64::INFINITY },
        }
    }
}

/// The cycle model on `scene` at every point, over up to `threads` threads; the result
/// is in point order whatever the timing, and the same on any number of threads. One
/// functional render (addresses, texel memory) per layout and tile size, one fragment
/// order per rasterisation order. Every point's configuration must be valid.
pub fn run_points(scene: &LoadedScene, points: &[Point], threads: usize) -> Result<Vec<PipeStats>> {
    // (layout, tile bits, order, the render's index, fragments in that order)
    type Stream = (Layout, u32, u32, usize, Vec<tex_addr_gen::unit::Fragment>);
    let mut streams: Vec<Stream> = Vec::new();
    let mut renders: Vec<(Layout, u32, tex_func::pipeline::PipeImage)> = Vec::new();
    for p in points {
        p.cfg.validate().map_err(|e| anyhow!("sweep point {p:?}: {e}"))?;
        let (layout, tb, tile) = (p.layout, p.cfg.addr.tile_bits, p.tile);
        if streams.iter().any(|s| (s.0, s.1, s.2) == (layout, tb, tile)) {
            continue;
        }
        let r = match renders.iter().position(|r| (r.0, r.1) == (layout, tb)) {
            Some(r) => r,
            None => {
                let addr = tex_addr_gen::AddrConfig { tile_bits: tb, ..PipeConfig::default().addr };
                let fcfg = tex_func::pipeline::PipeConfig { layout, addr, ..Default::default() };
                let pipe = tex_func::pipeline::render(scene, &fcfg).map_err(|e| anyhow!("{e}"))?;
                renders.push((layout, tb, pipe));
                renders.len() - 1
            }
        };
        let pipe = &renders[r].2;
        let order = tex_func::pipeline::tile_order(&pipe.fragments, tile);
        let frags = tex_func::pipeline::addr_gen_fragments(&pipe.fragments, &order);
        streams.push((layout, tb, tile, r, frags));
    }
    let stream = |p: &Point| {
        let s = streams
            .iter()
            .find(|s| (s.0, s.1, s.2) == (p.layout, p.cfg.addr.tile_bits, p.tile))
            .expect("a stream per point");
        (&renders[s.3].2.programmed, &s.4)
    };
    let threads = threads.clamp(1, points.len().max(1));
    let results: Vec<Result<PipeStats, String>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..threads)
            .map(|th| {
                let stream = &stream;
                sc.spawn(move || {
                    points
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| i % threads == th)
                        .map(|(i, p)| {
                            let (programmed, frags) = stream(p);
                            (i, tex_pipe::run(p.cfg, programmed, frags, |_| {}).map(|r| r.1))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<_> = hs.into_iter().flat_map(|h| h.join().expect("sweep worker")).collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, r)| r).collect()
    });
    results.into_iter().zip(points).map(|(r, p)| r.map_err(|e| anyhow!("sweep point {p:?}: {e}"))).collect()
}

/// `tmu sweep`: the cycle model over a grid of cache geometries and line sizes.
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    scene: &Path,
    tile: u32,
    sizes: &str,
    ways: &str,
    policies: &str,
    latency: u64,
    layout: &str,
    tile_bits: &str,
    bandwidth: &str,
) -> Result<()> {
    let layout = crate::cmd_cache::parse_layout(layout)?;
    let sizes = parse_list(sizes, "sizes", |x| x.parse::<u64>().ok().filter(|&k| (1..=1 << 16).contains(&k)))?;
    let ways = parse_list(ways, "ways", |x| x.parse::<usize>().ok())?;
    let policies = parse_list(policies, "policies", |x| match x {
        "lru" => Some(Policy::Lru),
        "fifo" => Some(Policy::Fifo),
        "plru" => Some(Policy::Plru),
        _ => None,
    })?;
    let tile_bits = parse_list(tile_bits, "tile-bits", |x| x.parse::<u32>().ok().filter(|t| (2..=4).contains(t)))?;
    let bandwidth =
        parse_list(bandwidth, "bandwidth", |x| x.parse::<u64>().ok().filter(|b| [1, 2, 4, 8, 16].contains(b)))?;
    let mut grid = Vec::new();
    let mut skipped = Vec::new();
    for &bw in &bandwidth {
        for &t in &tile_bits {
            for &kb in &sizes {
                for &w in &ways {
                    for &p in &policies {
                        let c = config(kb, w, p, t, bw, latency);
                        match c.validate() {
                            Ok(()) => grid.push(Point { layout, tile, cfg: c }),
                            Err(e) => skipped.push(format!(
                                "{kb} KB {w}-way {} {}-byte lines: {e}",
                                format!("{p:?}").to_lowercase(),
                                c.cache.line_bytes()
                            )),
                        }
                    }
                }
            }
        }
    }
    if grid.is_empty() {
        bail!("no valid configuration in the grid ({})", skipped.join("; "));
    }
    let s = Scene::load(scene)?;
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let results = run_points(&s, &grid, threads).map_err(|e| anyhow!("{}: {e}", scene.display()))?;
    let order = if tile > 1 { format!("{tile}x{tile} screen tiles") } else { "raster order".into() };
    println!(
        "{}: {} fragments, {order}, {} layout, memory latency {latency}, FIFO {}, halves by level parity",
        scene.display(),
        results[0].fragments_in,
        format!("{layout:?}").to_lowercase(),
        grid[0].cfg.fifo_depth
    );
    println!(
        "{:>6} {:>5} {:>6} {:>6} {:>5} {:>9} {:>8} {:>7} {:>9} {:>9} {:>8} {:>8}",
        "KB",
        "ways",
        "policy",
        "line",
        "B/cyc",
        "frag/clk",
        "hit %",
        "cold",
        "capacity",
        "conflict",
        "B/frag",
        "saving"
    );
    for (p, st) in grid.iter().zip(&results) {
        let (c, m) = (&p.cfg, Summary::of(st));
        println!(
            "{:>6} {:>5} {:>6} {:>6} {:>5} {:>9.4} {:>8.3} {:>7} {:>9} {:>9} {:>8.3} {:>7.1}x",
            c.cache.size_bytes / 1024,
            c.cache.ways,
            format!("{:?}", c.cache.policy).to_lowercase(),
            c.cache.line_bytes(),
            c.mem.bytes_per_cycle,
            m.fragments_per_clock,
            100.0 * m.hit_rate,
            st.cold,
            st.capacity,
            st.conflict,
            m.bytes_per_fragment,
            m.saving
        );
    }
    for k in &skipped {
        println!("skipped {k}");
    }
    Ok(())
}
