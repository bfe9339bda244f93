//! `tmu cache`: the scene's texel address stream, its Dinero IV trace, and fully
//! associative LRU miss rates and fill bandwidth for every cache size in one pass.

use anyhow::{anyhow, Context, Result};
use std::path::Path;
use std::time::Instant;
use tex_cache::assoc::{simulate, CacheConfig, Policy};
use tex_cache::{fragment_lines, fragment_reads, lru_misses, write_din, StackDistance, TEXEL_BYTES};
use tex_func::pipeline::{render, PipeConfig};
use tex_scene::Scene;

/// `--layout`: how the driver stores the textures.
pub fn parse_layout(s: &str) -> Result<tex_addr_gen::Layout> {
    Ok(match s {
        "tiled" => tex_addr_gen::Layout::Tiled,
        "linear" => tex_addr_gen::Layout::Linear,
        "morton" => tex_addr_gen::Layout::Morton,
        o => anyhow::bail!("--layout {o}: expected tiled, linear or morton"),
    })
}

pub fn cache(
    scene_path: &Path,
    din: Option<&Path>,
    compare: bool,
    tile: u32,
    layout: &str,
    tile_bits: u32,
) -> Result<()> {
    let layout = parse_layout(layout)?;
    let scene = Scene::load(scene_path)?;
    let addr = tex_addr_gen::AddrConfig { tile_bits, ..Default::default() };
    addr.validate().map_err(|e| anyhow!("--tile-bits: {e}"))?;
    let cfg = PipeConfig { layout, addr, ..Default::default() };
    let line_texels = addr.line_texels();
    let side = 1u32 << tile_bits;
    let mut pipe = render(&scene, &cfg).map_err(|e| anyhow!("{}: {e}", scene_path.display()))?;
    if tile > 1 {
        let order = tex_func::pipeline::tile_order(&pipe.fragments, tile);
        pipe.addr = order.iter().map(|&k| pipe.addr[k]).collect();
    }
    let frags = pipe.addr.len() as u64;
    let reads: u64 = pipe.addr.iter().map(|a| fragment_reads(a).count() as u64).sum();
    if let Some(p) = din {
        let f = std::fs::File::create(p).with_context(|| format!("{}: cannot create", p.display()))?;
        let mut w = std::io::BufWriter::new(f);
        let n = write_din(&mut w, &pipe.addr).with_context(|| format!("{}: cannot write", p.display()))?;
        println!("{}: {n} texel reads in Dinero IV din format (label 0, byte address)", p.display());
    }
    let lines: Vec<u64> = pipe.addr.iter().flat_map(|a| fragment_lines(a, line_texels)).collect();
    let t0 = Instant::now();
    let mut sd = StackDistance::with_capacity(lines.len());
    for &l in &lines {
        sd.access(l);
    }
    let one_pass = t0.elapsed().as_secs_f64();
    let line_bytes = line_texels * TEXEL_BYTES;
    println!(
        "scene {}: {frags} fragments, {reads} texel reads ({:.1} B/fragment uncached), {} line references, {} distinct lines",
        scene_path.display(),
        (reads * TEXEL_BYTES) as f64 / frags as f64,
        lines.len(),
        sd.cold
    );
    let order = if tile > 1 { format!("{tile}x{tile} screen tiles") } else { "raster order".to_string() };
    let what = match layout {
        tex_addr_gen::Layout::Tiled => format!("one {side}x{side} texel tile"),
        tex_addr_gen::Layout::Linear => format!("{line_texels} texels of a row, linear layout"),
        tex_addr_gen::Layout::Morton => format!("one aligned {side}x{side} block, Morton (Z-order) layout"),
    };
    println!("fully associative LRU, {line_bytes}-byte lines ({what}), fragments in {order}:");
    println!(
        "{:>8} {:>7} {:>12} {:>10} {:>14} {:>12}",
        "size", "lines", "misses", "hit_rate", "fill_B/frag", "vs_uncached"
    );
    let sizes_kb = [1u64, 2, 4, 8, 16, 32, 64, 128];
    for kb in sizes_kb {
        let n = (kb * 1024 / line_bytes) as usize;
        let m = sd.misses(n);
        let fill = (m * line_bytes) as f64 / frags as f64;
        let uncached = (reads * TEXEL_BYTES) as f64 / frags as f64;
        println!(
            "{:>6}KB {:>7} {:>12} {:>9.3}% {:>14.3} {:>11.1}x",
            kb,
            n,
            m,
            100.0 * (1.0 - m as f64 / lines.len() as f64),
            fill,
            uncached / fill.max(1e-12)
        );
    }
    println!(
        "\n16 KB set-associative, 256-byte lines: misses by kind (cold / capacity / conflict), hit rate per level"
    );
    println!(
        "{:>5} {:>6} {:>6} | {:>9} {:>9} {:>9} | {:>8} {:>8} {:>8} | {:>12}",
        "ways", "policy", "halves", "cold", "capacity", "conflict", "hit", "fine", "coarse", "fill_B/frag"
    );
    for (ways, policy, split) in [
        (1, Policy::Lru, false),
        (2, Policy::Lru, false),
        (4, Policy::Lru, false),
        (4, Policy::Fifo, false),
        (4, Policy::Plru, false),
        (8, Policy::Lru, false),
        (4, Policy::Lru, true),
        (4, Policy::Plru, true),
        (0, Policy::Lru, false),
    ] {
        // Ways 0: fully associative (one set of every line).
        let ways = if ways == 0 { (16 * 1024 / line_bytes) as usize } else { ways };
        let cfg = CacheConfig { line_texels, ..CacheConfig::new(16 * 1024, ways, policy, split) };
        let st = simulate(cfg, &pipe.addr).map_err(|e| anyhow!("cache geometry: {e}"))?;
        let rate = |h: u64, r: u64| if r == 0 { 0.0 } else { 100.0 * h as f64 / r as f64 };
        println!(
            "{:>5} {:>6} {:>6} | {:>9} {:>9} {:>9} | {:>7.3}% {:>7.3}% {:>7.3}% | {:>12.3}",
            ways,
            format!("{policy:?}"),
            if split { 2 } else { 1 },
            st.cold,
            st.capacity,
            st.conflict,
            100.0 * st.hit_rate(),
            rate(st.hits_by_level[0], st.refs_by_level[0]),
            rate(st.hits_by_level[1], st.refs_by_level[1]),
            st.bytes_filled as f64 / frags as f64
        );
    }
    if compare {
        // The same table by separate simulations, one per size: the one-pass speed-up.
        let t1 = Instant::now();
        for kb in sizes_kb {
            let n = (kb * 1024 / line_bytes) as usize;
            let m = lru_misses(&lines, n);
            if m != sd.misses(n) {
                return Err(anyhow!("one-pass and separate LRU runs disagree at {kb} KB: {} vs {m}", sd.misses(n)));
            }
        }
        let separate = t1.elapsed().as_secs_f64();
        println!(
            "one pass {:.3} s vs {} separate LRU runs {:.3} s: {:.1}x (same results)",
            one_pass,
            sizes_kb.len(),
            separate,
            separate / one_pass.max(1e-9)
        );
    }
    Ok(())
}
