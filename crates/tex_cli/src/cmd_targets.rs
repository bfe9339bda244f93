//! `tmu targets`: the hardware targets of the cache issue, measured with the cycle model
//! on scenes (the RTL matches the model cycle for cycle, so these are the RTL's figures
//! too): throughput at the memory latency of the configuration against the same run at
//! the minimum latency of 1 cycle, and fill bandwidth against the 32 bytes per fragment
//! of an uncached trilinear fetch.

use anyhow::{anyhow, Result};
use std::path::{Path, PathBuf};

/// Default scene list: the bundled scenes of 2-D textures. The targets are the 2-D cache's
/// (issue 4: MIP-mapped textures, where a cache saves 15x); scenes with volumes have their
/// own figures (docs/ARCHITECTURE.md 15.8): a volume has no MIP levels, so a slice at one
/// voxel a pixel reads every line once and no cache can save 15x there. Scenes of objects
/// (format v1) have theirs in 17.6.
pub fn bundled_scenes(root: &Path) -> Result<Vec<PathBuf>> {
    Ok(all_bundled_scenes(root)?
        .into_iter()
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap_or_default();
            tex_scene::Scene::parse_json(&text, p).map(|s| s.volumes.is_empty() && s.objects.is_empty()).unwrap_or(true)
        })
        .collect())
}

/// Every bundled scene (`scenes/*.json`, `scenes/hard/*.json`), sorted per directory.
pub fn all_bundled_scenes(root: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = Vec::new();
    for d in ["scenes", "scenes/hard"] {
        let rd = std::fs::read_dir(root.join(d)).map_err(|e| anyhow!("{d}: {e}"))?;
        let mut here: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        here.sort();
        v.extend(here);
    }
    Ok(v)
}

/// `tmu targets`: prints [`targets_table`]; with `check`, compares it with that golden
/// file instead and fails naming the first line that differs.
pub fn targets(scenes: &[PathBuf], tile: u32, check: Option<&Path>) -> Result<()> {
    let table = targets_table(scenes, tile)?;
    match check {
        None => print!("{table}"),
        Some(golden) => {
            let want =
                std::fs::read_to_string(golden).map_err(|e| anyhow!("{}: cannot read: {e}", golden.display()))?;
            if want != table {
                let (n, a, b) = want
                    .lines()
                    .zip(table.lines())
                    .enumerate()
                    .find(|(_, (a, b))| a != b)
                    .map(|(n, (a, b))| (n + 1, a.to_string(), b.to_string()))
                    .unwrap_or((want.lines().count().min(table.lines().count()) + 1, "(end)".into(), "(end)".into()));
                anyhow::bail!("{}: line {n} differs from a fresh run: golden '{a}', fresh '{b}'", golden.display());
            }
            println!("{}: {} lines, equal to a fresh run", golden.display(), table.lines().count());
        }
    }
    Ok(())
}

/// The targets table, byte-identical run to run (the cycle model is deterministic), so it
/// serves as a golden file: any change of cycles, hits or bytes filled on any scene shows.
pub fn targets_table(scenes: &[PathBuf], tile: u32) -> Result<String> {
    use std::fmt::Write;
    let mut out = String::new();
    let list = if scenes.is_empty() { bundled_scenes(Path::new("."))? } else { scenes.to_vec() };
    let cfg = tex_pipe::PipeConfig::default();
    let fast = tex_pipe::PipeConfig { mem: tex_pipe::mem::MemConfig { latency: 1, ..cfg.mem }, ..cfg };
    let order = if tile > 1 { format!("{tile}x{tile} screen tiles") } else { "raster order".into() };
    writeln!(
        out,
        "default configuration ({}-way {} KB, FIFO {}, latency {}), {order}; targets: >= 97% of latency-1 throughput, >= 15x below 32 B/fragment",
        cfg.cache.ways,
        cfg.cache.size_bytes / 1024,
        cfg.fifo_depth,
        cfg.mem.latency
    )?;
    writeln!(
        out,
        "{:<28} {:>9} {:>10} {:>10} {:>7} {:>8} {:>8} {:>7}  verdict",
        "scene", "fragments", "frag/clk", "lat1 f/c", "ratio", "hit %", "B/frag", "saving"
    )?;
    let mut worst: Option<(f64, f64)> = None;
    for path in &list {
        let s = tex_scene::Scene::load(path)?;
        let fcfg = tex_func::pipeline::PipeConfig::default();
        let programmed = tex_addr_gen::driver::program_scene(&fcfg.addr, &s, fcfg.layout)
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        // Streamed: the rasteriser gives each run its fragments a band at a time.
        let run = |c| {
            tex_pipe::run_stream(c, &programmed, &mut tex_pipe::SceneFragments::new(&s, tile), |_| {})
                .map_err(|e| anyhow!("{}: {e}", path.display()))
        };
        let a = run(cfg)?;
        let b = run(fast)?;
        let fpc = |s: &tex_pipe::PipeStats| s.fragments as f64 / s.cycles as f64;
        let ratio = fpc(&a) / fpc(&b);
        let refs = a.refs_by_level[0] + a.refs_by_level[1];
        let hits = a.hits_by_level[0] + a.hits_by_level[1];
        let bpf = a.bytes_filled as f64 / a.fragments.max(1) as f64;
        let saving = if bpf > 0.0 { 32.0 / bpf } else { f64::INFINITY };
        let mut why = Vec::new();
        if ratio < 0.97 {
            why.push(format!(
                "throughput {:.1} points short ({} cycles with the FIFO head waiting for a fill)",
                100.0 * (0.97 - ratio),
                a.head_waiting_fill
            ));
        }
        let cold_bpf = (a.cold * cfg.cache.line_bytes()) as f64 / a.fragments.max(1) as f64;
        if saving < 15.0 {
            let cause = if cold_bpf > 32.0 / 15.0 {
                format!("cold misses alone fill {cold_bpf:.2} B/fragment: every distinct line once")
            } else {
                format!("capacity {} and conflict {} misses", a.capacity, a.conflict)
            };
            why.push(format!("bandwidth {:.1}x, short of 15x ({cause})", saving));
        }
        let verdict = if why.is_empty() { "met".to_string() } else { why.join(", ") };
        let name = path.strip_prefix(".").unwrap_or(path).display().to_string();
        writeln!(
            out,
            "{:<28} {:>9} {:>10.4} {:>10.4} {:>6.1}% {:>8.3} {:>8.3} {:>6.1}x  {verdict}",
            name.trim_start_matches("scenes/"),
            a.fragments,
            fpc(&a),
            fpc(&b),
            100.0 * ratio,
            100.0 * hits as f64 / refs.max(1) as f64,
            bpf,
            saving
        )?;
        let w = worst.get_or_insert((ratio, saving));
        w.0 = w.0.min(ratio);
        w.1 = w.1.min(saving);
    }
    if let Some((r, s)) = worst {
        writeln!(out, "worst: throughput ratio {:.1}%, bandwidth saving {:.1}x", 100.0 * r, s)?;
    }
    Ok(out)
}
