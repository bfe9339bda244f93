//! Our cache counts against the simulator a user would run instead: pycachesim 0.3.1
//! (`tools/fetch_pycachesim.sh` installs it in data/pycachesim/; docs/ARCHITECTURE.md 12,
//! "Against pycachesim"). `tmu cache --refs` writes the line references the caches count
//! (`tex_cache::assoc::write_refs_din`: per fragment its distinct fine lines ascending,
//! then its distinct coarse lines), `tools/pycachesim_check.py` runs pycachesim on that
//! file, and every geometry's miss count must equal `tex_cache::assoc::simulate`'s on the
//! same frame. The texel-read trace of `tmu cache --din` (every read, in quad order) is
//! another reference stream: its counts are printed, not asserted (they differ by a few
//! misses where the order of a fragment's lines changes the LRU order).
//!
//! Unsplit caches only: the halves by level parity (`split_by_level`) have no pycachesim
//! counterpart (its set is the line address modulo the sets, nothing else), and neither
//! has tree pseudo-LRU. pycachesim missing is a failure, never a skip.

mod common;

use common::{repo, scratch, tmu};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;
use tex_addr_gen::AddrOut;
use tex_cache::assoc::{simulate, CacheConfig, Policy};
use tex_cli::cmd_cache::{self, ASSOC_WAYS, SIZES_KB};

/// The venv's python, which must import pycachesim 0.3.1.
fn python() -> PathBuf {
    let py = repo().join("data/pycachesim/bin/python");
    let ok = Command::new(&py)
        .args(["-c", "import cachesim, sys; sys.exit(cachesim.__version__ != '0.3.1')"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "pycachesim 0.3.1 not installed in data/pycachesim: run tools/fetch_pycachesim.sh");
    py
}

/// One geometry's counts as the script prints them.
#[derive(Debug, PartialEq, Eq)]
struct Counts {
    size: u64,
    ways: usize,
    line: u64,
    policy: Policy,
    refs: u64,
    misses: u64,
}

fn spec(c: &CacheConfig) -> String {
    let p = match c.policy {
        Policy::Lru => "LRU",
        Policy::Fifo => "FIFO",
        Policy::Plru => unreachable!("pycachesim has no tree pseudo-LRU"),
    };
    format!("{}:{}:{}:{p}", c.size_bytes, c.ways, c.line_bytes())
}

/// `tools/pycachesim_check.py` on `trace` for `cfgs`; with `time`, also the seconds its
/// simulations took.
fn pycachesim(py: &Path, trace: &Path, cfgs: &[CacheConfig], time: bool) -> (Vec<Counts>, Option<f64>) {
    let mut cmd = Command::new(py);
    cmd.arg(repo().join("tools/pycachesim_check.py"));
    if time {
        cmd.arg("--time");
    }
    let o = cmd.arg(trace).args(cfgs.iter().map(spec)).output().expect("run pycachesim_check.py");
    assert!(o.status.success(), "pycachesim_check.py: {}", String::from_utf8_lossy(&o.stderr));
    let mut counts = Vec::new();
    let mut seconds = None;
    for line in String::from_utf8(o.stdout).unwrap().lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        if let Some(s) = v["seconds"].as_f64() {
            seconds = Some(s);
            continue;
        }
        let policy = if v["policy"] == "LRU" { Policy::Lru } else { Policy::Fifo };
        let n = |k: &str| v[k].as_u64().unwrap_or_else(|| panic!("{line}: no {k}"));
        counts.push(Counts {
            size: n("size"),
            ways: n("ways") as usize,
            line: n("line"),
            policy,
            refs: n("refs"),
            misses: n("misses"),
        });
    }
    (counts, seconds)
}

/// The frame's addresses as `tmu cache` walks them.
fn frame(path: &str, layout: &str, tile_bits: u32, tile: u32) -> Vec<AddrOut> {
    let p = repo().join(path);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{path}: {e}"));
    let s = tex_scene::Scene::from_json_str(&text, &p).unwrap_or_else(|e| panic!("{path}: {e}"));
    let s = tex_scene::LoadedScene::from_scene(s, &p, Default::default()).unwrap_or_else(|e| panic!("{path}: {e}"));
    let (cfg, programmed) = cmd_cache::program(&s, cmd_cache::parse_layout(layout).unwrap(), tile_bits).unwrap();
    let mut out = Vec::new();
    cmd_cache::walk_bands(&s, &cfg, &programmed, tile, |b| {
        out.extend_from_slice(b);
        Ok(())
    })
    .unwrap();
    out
}

/// 1, 4, 16 and 64 KB x 1, 2, 4 and 8 ways, and fully associative at 4 and 16 KB, LRU and
/// FIFO, lines of `line_texels` texels: those that exist (at least as many lines as ways).
fn geometries(line_texels: u64) -> Vec<CacheConfig> {
    let line_bytes = line_texels * tex_cache::TEXEL_BYTES;
    let mut v = Vec::new();
    for policy in [Policy::Lru, Policy::Fifo] {
        for kb in [1u64, 4, 16, 64] {
            let fully = if kb == 4 || kb == 16 { Some((kb * 1024 / line_bytes) as usize) } else { None };
            for ways in [1, 2, 4, 8].into_iter().chain(fully) {
                let c = CacheConfig { line_texels, ..CacheConfig::new(kb * 1024, ways, policy, false) };
                if c.validate().is_ok() {
                    v.push(c);
                }
            }
        }
    }
    v
}

/// One frame: `tmu cache` writes both traces, pycachesim on the reference trace must give
/// `simulate`'s counts for every geometry.
fn check(name: &str, scene: &str, layout: &str, tile_bits: u32, tile: u32) {
    let py = python();
    let dir = scratch(&format!("pycachesim-{name}"));
    let (din, refs) = (dir.join("texels.din"), dir.join("refs.din"));
    let (tb, t) = (tile_bits.to_string(), tile.to_string());
    let o = tmu(&[
        "cache",
        scene,
        "--layout",
        layout,
        "--tile-bits",
        &tb,
        "--tile",
        &t,
        "--din",
        din.to_str().unwrap(),
        "--refs",
        refs.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "tmu cache {scene}: {}", String::from_utf8_lossy(&o.stderr));

    let addr = frame(scene, layout, tile_bits, tile);
    let line_texels = cmd_cache::addr_config(tile_bits).unwrap().line_texels();
    let cfgs = geometries(line_texels);
    let ours: Vec<Counts> = cfgs
        .iter()
        .map(|c| {
            let s = simulate(*c, &addr).unwrap();
            let (size, ways, line, policy) = (c.size_bytes, c.ways, c.line_bytes(), c.policy);
            Counts { size, ways, line, policy, refs: s.refs, misses: s.misses() }
        })
        .collect();
    let (theirs, _) = pycachesim(&py, &refs, &cfgs, false);
    let differ: Vec<String> =
        ours.iter().zip(&theirs).filter(|(a, b)| a != b).map(|(a, b)| format!("{a:?} vs pycachesim {b:?}")).collect();
    assert_eq!(theirs.len(), ours.len(), "{name}: geometries");
    assert!(differ.is_empty(), "{name}: {} of {} geometries differ:\n{}", differ.len(), ours.len(), differ.join("\n"));
    let misses: Vec<String> =
        ours.iter().map(|c| format!("{}:{}:{}:{:?}={}", c.size, c.ways, c.line, c.policy, c.misses)).collect();
    println!("{name}: {} geometries equal, {} line references: {}", ours.len(), ours[0].refs, misses.join(" "));

    // The texel-read trace: every read, quad order. Reported, not asserted.
    let (texels, _) = pycachesim(&py, &din, &cfgs, false);
    let reads: u64 = addr.iter().map(|a| tex_cache::fragment_reads(a).count() as u64).sum();
    assert!(texels.iter().all(|c| c.refs == reads), "{name}: the texel trace has {reads} reads");
    let other: Vec<String> = ours
        .iter()
        .zip(&texels)
        .filter(|(a, b)| a.misses != b.misses)
        .map(|(a, b)| format!("{}:{}:{}:{:?} {} vs {}", a.size, a.ways, a.line, a.policy, a.misses, b.misses))
        .collect();
    println!(
        "{name}: texel-read trace ({reads} reads): {} of {} geometries other misses: {}",
        other.len(),
        ours.len(),
        other.join(", ")
    );
}

#[test]
fn default_scene_256_byte_lines_raster() {
    check("default", "scenes/default.json", "tiled", 3, 1);
}

#[test]
fn default_scene_64_byte_lines_16x16_tiles() {
    check("default-64B", "scenes/default.json", "tiled", 2, 16);
}

#[test]
fn hard_scene_horizon() {
    check("horizon", "scenes/hard/horizon.json", "tiled", 3, 1);
}

#[test]
fn linear_layout_16x16_tiles() {
    check("linear", "scenes/default.json", "linear", 3, 16);
}

#[test]
fn linear_layout_tiny_textures_64_byte_lines() {
    check("tiny-linear-64B", "scenes/hard/tiny_textures.json", "linear", 2, 1);
}

/// The benchmark of docs/ARCHITECTURE.md 12 (printed, not asserted): `tmu cache`'s one-pass
/// set-associative LRU table (`cmd_cache::assoc_pass`, `SIZES_KB` x `ASSOC_WAYS`, 37
/// geometries) against pycachesim running the same geometries on the same references
/// (the trace read before its clock starts), and our own `simulate` once per geometry,
/// medians of 3 in the same run. Run with
/// `cargo test --release -p tex_cli --test pycachesim -- --nocapture timing`.
#[test]
fn timing_one_pass_vs_pycachesim() {
    let py = python();
    let dir = scratch("pycachesim-timing");
    let refs = dir.join("refs.din");
    let o = tmu(&["cache", "scenes/default.json", "--refs", refs.to_str().unwrap()]);
    assert!(o.status.success(), "tmu cache: {}", String::from_utf8_lossy(&o.stderr));
    let addr = frame("scenes/default.json", "tiled", 3, 1);
    let stream = cmd_cache::Stream::of_addresses(addr, tex_addr_gen::Layout::Tiled, 3, 1);
    let cfgs: Vec<CacheConfig> = SIZES_KB
        .iter()
        .flat_map(|&kb| {
            ASSOC_WAYS.iter().filter_map(move |&w| cmd_cache::assoc_config(stream.line_texels, kb, w, false))
        })
        .collect();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut ours = Vec::new();
    let mut theirs = Vec::new();
    let mut separate = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        for c in &cfgs {
            simulate(*c, &stream.addr).unwrap();
        }
        separate.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let aa = cmd_cache::assoc_pass(&stream, &SIZES_KB, &ASSOC_WAYS, false);
        ours.push(t.elapsed().as_secs_f64());
        let (counts, secs) = pycachesim(&py, &refs, &cfgs, true);
        theirs.push(secs.expect("--time prints seconds"));
        for (c, p) in cfgs.iter().zip(&counts) {
            assert_eq!(aa.misses_of(c), Some(p.misses), "{}", spec(c));
        }
    }
    let (o, p, s) = (median(ours), median(theirs), median(separate));
    println!(
        "set-associative LRU table, {} geometries, {} line references: one pass {o:.4} s vs pycachesim {p:.4} s (medians of 3): {:.1}x; our separate simulate runs {s:.3} s",
        cfgs.len(),
        stream.lines.len(),
        p / o.max(1e-9)
    );
}
