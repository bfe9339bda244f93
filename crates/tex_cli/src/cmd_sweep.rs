//! `tmu sweep`: the cycle model over a grid of cache geometries on one scene, for sizing a
//! texture cache with timing included (the untimed analysis is `tmu cache`): throughput,
//! hit rate, misses by kind and fill bandwidth per configuration. The runs are independent
//! and spread over the machine's cores; the table is in grid order whatever the timing.

use anyhow::{anyhow, bail, Result};
use std::path::Path;
use tex_pipe::{CacheConfig, PipeConfig, Policy};

fn parse_list<T>(s: &str, what: &str, f: impl Fn(&str) -> Option<T>) -> Result<Vec<T>> {
    let v: Option<Vec<T>> = s.split(',').map(|x| f(x.trim())).collect();
    match v {
        Some(v) if !v.is_empty() => Ok(v),
        _ => bail!("--{what} {s}: expected a comma-separated list"),
    }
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
    let base = PipeConfig::default();
    let base = PipeConfig { mem: tex_pipe::mem::MemConfig { latency, ..base.mem }, ..base };
    let mut grid = Vec::new();
    let mut skipped = Vec::new();
    for &bw in &bandwidth {
        for &t in &tile_bits {
            for &kb in &sizes {
                for &w in &ways {
                    for &p in &policies {
                        let addr = tex_addr_gen::AddrConfig { tile_bits: t, ..base.addr };
                        let cache =
                            CacheConfig { line_texels: addr.line_texels(), ..CacheConfig::new(kb * 1024, w, p, true) };
                        let mem = tex_pipe::mem::MemConfig { bytes_per_cycle: bw, ..base.mem };
                        let c = PipeConfig { cache, addr, mem, ..base };
                        match c.validate() {
                            Ok(()) => grid.push(c),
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
    let s = tex_scene::Scene::load(scene)?;
    // One functional render (addresses, texel memory) per tile size.
    let mut streams = Vec::new();
    for &t in &tile_bits {
        let addr = tex_addr_gen::AddrConfig { tile_bits: t, ..base.addr };
        let fcfg = tex_func::pipeline::PipeConfig { layout, addr, ..Default::default() };
        let pipe = tex_func::pipeline::render(&s, &fcfg).map_err(|e| anyhow!("{}: {e}", scene.display()))?;
        let order = tex_func::pipeline::tile_order(&pipe.fragments, tile);
        let frags = tex_func::pipeline::addr_gen_fragments(&pipe.fragments, &order);
        streams.push((t, pipe.programmed, frags));
    }
    let stream = |t: u32| streams.iter().find(|x| x.0 == t).expect("a stream per tile size");
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1).min(grid.len());
    let results: Vec<Result<tex_pipe::PipeStats, String>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..threads)
            .map(|th| {
                let (grid, stream) = (&grid, &stream);
                sc.spawn(move || {
                    grid.iter()
                        .enumerate()
                        .filter(|(i, _)| i % threads == th)
                        .map(|(i, c)| {
                            let (_, programmed, frags) = stream(c.addr.tile_bits);
                            (i, tex_pipe::run(*c, programmed, frags, |_| {}).map(|r| r.1))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<_> = hs.into_iter().flat_map(|h| h.join().expect("sweep worker")).collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, r)| r).collect()
    });
    let order = if tile > 1 { format!("{tile}x{tile} screen tiles") } else { "raster order".into() };
    println!(
        "{}: {} fragments, {order}, {} layout, memory latency {latency}, FIFO {}, halves by level parity",
        scene.display(),
        streams[0].2.len(),
        format!("{layout:?}").to_lowercase(),
        base.fifo_depth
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
    for (c, r) in grid.iter().zip(results) {
        let st = r.map_err(|e| anyhow!(e))?;
        let refs = st.refs_by_level[0] + st.refs_by_level[1];
        let hits = st.hits_by_level[0] + st.hits_by_level[1];
        let bpf = st.bytes_filled as f64 / st.fragments.max(1) as f64;
        println!(
            "{:>6} {:>5} {:>6} {:>6} {:>5} {:>9.4} {:>8.3} {:>7} {:>9} {:>9} {:>8.3} {:>7.1}x",
            c.cache.size_bytes / 1024,
            c.cache.ways,
            format!("{:?}", c.cache.policy).to_lowercase(),
            c.cache.line_bytes(),
            c.mem.bytes_per_cycle,
            st.fragments as f64 / st.cycles as f64,
            100.0 * hits as f64 / refs.max(1) as f64,
            st.cold,
            st.capacity,
            st.conflict,
            bpf,
            if bpf > 0.0 { 32.0 / bpf } else { f64::INFINITY }
        );
    }
    for k in &skipped {
        println!("skipped {k}");
    }
    Ok(())
}
