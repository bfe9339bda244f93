//! `tmu sweep`: the cycle model over a grid of cache geometries on one scene, for sizing a
//! texture cache with timing included (the untimed analysis is `tmu cache`): throughput,
//! hit rate, misses by kind and fill bandwidth per configuration. The runs are independent
//! and spread over the machine's cores; the table is in grid order whatever the timing.
//!
//! [`run_points`] and [`Summary`] are the whole measurement; the sweep tables of
//! docs/ARCHITECTURE.md section 13.6 are rendered from them by
//! `crates/tex_cli/tests/figures.rs`.
//!
//! Beyond one machine (section 13.7): the grid is (workload x configuration), where a
//! workload set is a list of weighted scenes ([`WorkloadSet`]). `--shard i/n` runs the cells
//! whose index is `i` modulo `n` and writes a [`ShardFile`]; `tmu merge` ([`merge_files`])
//! checks that a set of shard files is exactly one grid's `n` shards and combines them into
//! the same table an unsharded run gives. Cells are dealt round robin so that every shard
//! gets a share of every scene and every size, which keeps shards about equally long.

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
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
/// is in point order whatever the timing, and the same on any number of threads. The
/// texel memory is built once per layout and tile size; each point's fragments come from
/// the rasteriser a band at a time (docs/ARCHITECTURE.md 18.1), so a point holds a band,
/// not the frame. Every point's configuration must be valid.
pub fn run_points(scene: &LoadedScene, points: &[Point], threads: usize) -> Result<Vec<PipeStats>> {
    run_points_with(scene, points, threads, &|| {})
}

/// [`run_points`], calling `done` once as each point finishes (a progress bar).
pub fn run_points_with(
    scene: &LoadedScene,
    points: &[Point],
    threads: usize,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<PipeStats>> {
    // The texel memory once per layout and tile size; the fragments are rasterised again
    // for every point, a band at a time as its cycle model takes them
    // (tex_pipe::SceneFragments): a point holds a band of the frame, never the frame.
    // A mesh scene (a plane per triangle) gets a plane table that holds it, as in `tmu run`.
    let planes = scene.scene.planes.len();
    let points: Vec<Point> = points
        .iter()
        .map(|p| Point { cfg: PipeConfig { addr: p.cfg.addr.fitted_to(planes), ..p.cfg }, ..*p })
        .collect();
    let points = &points[..];
    let mut programmed: Vec<(Layout, u32, tex_addr_gen::driver::ProgrammedScene)> = Vec::new();
    for p in points {
        p.cfg.validate().map_err(|e| anyhow!("sweep point {p:?}: {e}"))?;
        let (layout, tb) = (p.layout, p.cfg.addr.tile_bits);
        if !programmed.iter().any(|r| (r.0, r.1) == (layout, tb)) {
            let addr = tex_addr_gen::AddrConfig { tile_bits: tb, ..PipeConfig::default().addr }.fitted_to(planes);
            let prog = tex_addr_gen::driver::program_scene(&addr, scene, layout).map_err(|e| anyhow!("{e}"))?;
            programmed.push((layout, tb, prog));
        }
    }
    let memory = |p: &Point| {
        &programmed.iter().find(|r| (r.0, r.1) == (p.layout, p.cfg.addr.tile_bits)).expect("texel memory per point").2
    };
    let threads = threads.clamp(1, points.len().max(1));
    let results: Vec<Result<PipeStats, String>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..threads)
            .map(|th| {
                let memory = &memory;
                sc.spawn(move || {
                    points
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| i % threads == th)
                        .map(|(i, p)| {
                            let mut frags = tex_pipe::SceneFragments::new(scene, p.tile);
                            let r = tex_pipe::run_stream(p.cfg, memory(p), &mut frags, |_| {});
                            done();
                            (i, r)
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

/// One scene of a workload set, with its weight in the combined figures.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Workload {
    /// The scene file, relative to the set file.
    pub scene: String,
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// A workload set file: `{"workloads": [{"scene": "default.json", "weight": 2}, ...]}`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WorkloadSet {
    pub workloads: Vec<Workload>,
}

/// The scenes to sweep and where their files are: a workload set, or one scene of weight 1.
/// A file is a set when its JSON object has a `workloads` member.
pub fn load_workloads(path: &Path) -> Result<Vec<(Workload, PathBuf)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow!("{}: not JSON: {e}", path.display()))?;
    if v.get("workloads").is_none() {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        return Ok(vec![(Workload { scene: name, weight: 1.0 }, path.to_path_buf())]);
    }
    let set: WorkloadSet =
        serde_json::from_value(v).map_err(|e| anyhow!("{}: not a workload set: {e}", path.display()))?;
    if set.workloads.is_empty() {
        bail!("{}: workloads: empty (a set needs at least one scene)", path.display());
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out: Vec<(Workload, PathBuf)> = Vec::new();
    for (k, w) in set.workloads.into_iter().enumerate() {
        if !(w.weight.is_finite() && w.weight > 0.0 && w.weight <= 1e9) {
            bail!("{}: workloads[{k}].weight {}: must be in (0, 1e9]", path.display(), w.weight);
        }
        if out.iter().any(|(o, _)| o.scene == w.scene) {
            bail!("{}: workloads[{k}].scene {}: listed twice", path.display(), w.scene);
        }
        let file = dir.join(&w.scene);
        out.push((w, file));
    }
    Ok(out)
}

/// The cache and memory of one column of the grid.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct ConfigDesc {
    pub kb: u64,
    pub ways: usize,
    pub policy: Policy,
    pub tile_bits: u32,
    pub line_bytes: u64,
    pub bandwidth: u64,
    pub latency: u64,
}

/// What a shard's results are results of. Two shard files belong together exactly when their
/// grids are equal, which [`grid_id`] condenses; the scenes enter by their bytes' SHA-256, so
/// an edited scene file is a different grid.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GridDesc {
    pub workloads: Vec<WorkloadDesc>,
    pub layout: String,
    pub tile: u32,
    pub configs: Vec<ConfigDesc>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WorkloadDesc {
    pub scene: String,
    pub weight: f64,
    pub sha256: String,
}

/// The counts of one cell: raw counts only, so merging is exact and the derived figures are
/// computed once, the same way, whoever ran the cell.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Row {
    pub cell: usize,
    pub workload: usize,
    pub config: usize,
    pub fragments: u64,
    pub cycles: u64,
    pub refs: u64,
    pub hits: u64,
    pub cold: u64,
    pub capacity: u64,
    pub conflict: u64,
    pub bytes_filled: u64,
}

/// A `tmu sweep --out` result file: shard `index` of `count` of one grid.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    pub format: String,
    pub version: u32,
    pub grid_id: String,
    pub shard: Shard,
    pub grid: GridDesc,
    pub rows: Vec<Row>,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

const FORMAT: &str = "tmu-sweep-shard";
const VERSION: u32 = 1;

/// `--shard i/n`.
pub fn parse_shard(s: &str) -> Result<Shard> {
    let bad = || anyhow!("--shard {s}: expected i/n with 0 <= i < n <= 100000");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (index, count): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if count == 0 || count > 100_000 || index >= count {
        return Err(bad());
    }
    Ok(Shard { index, count })
}

/// The first 16 hex digits of the SHA-256 of the grid's canonical JSON.
pub fn grid_id(g: &GridDesc) -> String {
    let json = serde_json::to_string(g).expect("a grid serialises");
    Sha256::digest(json.as_bytes()).iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// The grid's cells that shard `s` runs: every cell whose index is `s.index` modulo `s.count`.
pub fn shard_cells(cells: usize, s: Shard) -> impl Iterator<Item = usize> {
    (s.index..cells).step_by(s.count)
}

/// The sweep's options, as the command line gives them.
#[derive(Clone, Debug)]
pub struct SweepArgs {
    pub tile: u32,
    pub sizes: String,
    pub ways: String,
    pub policies: String,
    pub latency: String,
    pub layout: String,
    pub tile_bits: String,
    pub bandwidth: String,
}

/// The grid's configurations (bandwidth, latency, line size, size, ways, policy; the last
/// varies fastest) and the ones skipped as invalid, each with why.
pub fn configs(a: &SweepArgs) -> Result<(Vec<ConfigDesc>, Vec<String>)> {
    let sizes = parse_list(&a.sizes, "sizes", |x| x.parse::<u64>().ok().filter(|&k| (1..=1 << 16).contains(&k)))?;
    let ways = parse_list(&a.ways, "ways", |x| x.parse::<usize>().ok().filter(|&w| (1..=1 << 16).contains(&w)))?;
    let policies = parse_list(&a.policies, "policies", |x| match x {
        "lru" => Some(Policy::Lru),
        "fifo" => Some(Policy::Fifo),
        "plru" => Some(Policy::Plru),
        _ => None,
    })?;
    let latency = parse_list(&a.latency, "latency", |x| x.parse::<u64>().ok().filter(|&l| (1..=100_000).contains(&l)))?;
    let tile_bits = parse_list(&a.tile_bits, "tile-bits", |x| x.parse::<u32>().ok().filter(|t| (2..=4).contains(t)))?;
    let bandwidth =
        parse_list(&a.bandwidth, "bandwidth", |x| x.parse::<u64>().ok().filter(|b| [1, 2, 4, 8, 16].contains(b)))?;
    let mut grid = Vec::new();
    let mut skipped = Vec::new();
    for &bw in &bandwidth {
        for &lat in &latency {
            for &t in &tile_bits {
                for &kb in &sizes {
                    for &w in &ways {
                        for &p in &policies {
                            let c = config(kb, w, p, t, bw, lat);
                            match c.validate() {
                                Ok(()) => grid.push(ConfigDesc {
                                    kb,
                                    ways: w,
                                    policy: p,
                                    tile_bits: t,
                                    line_bytes: c.cache.line_bytes(),
                                    bandwidth: bw,
                                    latency: lat,
                                }),
                                Err(e) => skipped.push(format!(
                                    "{kb} KB {w}-way {} {}-byte lines: {e}",
                                    policy_name(p),
                                    c.cache.line_bytes()
                                )),
                            }
                        }
                    }
                }
            }
        }
    }
    if grid.is_empty() {
        bail!("no valid configuration in the grid ({})", skipped.join("; "));
    }
    Ok((grid, skipped))
}

fn policy_name(p: Policy) -> String {
    format!("{p:?}").to_lowercase()
}

fn layout_name(l: Layout) -> String {
    format!("{l:?}").to_lowercase()
}

/// Runs shard `shard` of the grid of `set` (a scene or a workload set) and `args`.
pub fn run_shard(set: &Path, args: &SweepArgs, shard: Shard, threads: usize, progress: bool) -> Result<ShardFile> {
    let layout = crate::cmd_cache::parse_layout(&args.layout)?;
    let (cfgs, _) = configs(args)?;
    let workloads = load_workloads(set)?;
    let mut descs = Vec::new();
    for (k, (w, file)) in workloads.iter().enumerate() {
        let bytes = std::fs::read(file).map_err(|e| match file == set {
            true => anyhow!("{}: cannot read: {e}", file.display()),
            false => {
                anyhow!("{}: workloads[{k}].scene {}: cannot read {}: {e}", set.display(), w.scene, file.display())
            }
        })?;
        let sha256 = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        descs.push(WorkloadDesc { scene: w.scene.clone(), weight: w.weight, sha256 });
    }
    let grid = GridDesc { workloads: descs, layout: layout_name(layout), tile: args.tile, configs: cfgs.clone() };
    let cells: Vec<usize> = shard_cells(workloads.len() * cfgs.len(), shard).collect();
    let bar = indicatif::ProgressBar::new(cells.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("sweep {bar:40} {pos}/{len} cells, {elapsed} (eta {eta})")
            .expect("template"),
    );
    if !progress {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut rows = Vec::new();
    for (wi, (_, file)) in workloads.iter().enumerate() {
        let mine: Vec<usize> = cells.iter().copied().filter(|c| c / cfgs.len() == wi).collect();
        if mine.is_empty() {
            continue;
        }
        let scene = Scene::load(file)?;
        let points: Vec<Point> = mine
            .iter()
            .map(|c| {
                let d = &cfgs[c % cfgs.len()];
                Point {
                    layout,
                    tile: args.tile,
                    cfg: config(d.kb, d.ways, d.policy, d.tile_bits, d.bandwidth, d.latency),
                }
            })
            .collect();
        let stats = run_points_with(&scene, &points, threads, &|| bar.inc(1))
            .map_err(|e| anyhow!("{}: {e}", file.display()))?;
        for (&cell, st) in mine.iter().zip(&stats) {
            rows.push(Row {
                cell,
                workload: wi,
                config: cell % cfgs.len(),
                fragments: st.fragments,
                cycles: st.cycles,
                refs: st.refs_by_level[0] + st.refs_by_level[1],
                hits: st.hits_by_level[0] + st.hits_by_level[1],
                cold: st.cold,
                capacity: st.capacity,
                conflict: st.conflict,
                bytes_filled: st.bytes_filled,
            });
        }
    }
    bar.finish_and_clear();
    Ok(ShardFile { format: FORMAT.into(), version: VERSION, grid_id: grid_id(&grid), shard, grid, rows })
}

/// A complete grid's results: every cell's row, in cell order.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    pub grid: GridDesc,
    pub rows: Vec<Row>,
}

fn read_shard(path: &Path) -> Result<ShardFile> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let f: ShardFile =
        serde_json::from_str(&text).map_err(|e| anyhow!("{}: not a sweep shard file: {e}", path.display()))?;
    if f.format != FORMAT || f.version != VERSION {
        bail!("{}: format {} version {}: expected {FORMAT} version {VERSION}", path.display(), f.format, f.version);
    }
    if grid_id(&f.grid) != f.grid_id {
        bail!("{}: grid_id {} does not match its grid (edited by hand?)", path.display(), f.grid_id);
    }
    if f.shard.count == 0 || f.shard.index >= f.shard.count {
        bail!("{}: shard {}/{}: not a shard", path.display(), f.shard.index, f.shard.count);
    }
    let cells = f.grid.workloads.len() * f.grid.configs.len();
    let want: Vec<usize> = shard_cells(cells, f.shard).collect();
    let have: Vec<usize> = f.rows.iter().map(|r| r.cell).collect();
    let nc = f.grid.configs.len().max(1);
    if have != want || f.rows.iter().any(|r| r.workload != r.cell / nc || r.config != r.cell % nc) {
        bail!(
            "{}: its rows are not the cells of shard {}/{} ({} rows, {} expected)",
            path.display(),
            f.shard.index,
            f.shard.count,
            have.len(),
            want.len()
        );
    }
    Ok(f)
}

/// Combines shard files into one grid's results. Refuses, naming the files: a file that is
/// not a shard, shards of different grids or counts, a shard given twice, and missing
/// shards.
pub fn merge_files(paths: &[PathBuf]) -> Result<Merged> {
    if paths.is_empty() {
        bail!("merge: no shard files given");
    }
    let files: Vec<ShardFile> = paths.iter().map(|p| read_shard(p)).collect::<Result<_>>()?;
    let (first, p0) = (&files[0], &paths[0]);
    let n = first.shard.count;
    let mut by_index: Vec<Option<usize>> = vec![None; n];
    for (k, (f, p)) in files.iter().zip(paths).enumerate() {
        if f.grid_id != first.grid_id {
            bail!(
                "{}: a shard of another grid (grid {}, {} has grid {}): the scenes, weights or configurations differ",
                p.display(),
                f.grid_id,
                p0.display(),
                first.grid_id
            );
        }
        if f.shard.count != n {
            bail!("{}: shard {}/{}, but {} is one of {n}", p.display(), f.shard.index, f.shard.count, p0.display());
        }
        if let Some(j) = by_index[f.shard.index] {
            bail!("shard {}/{n} given twice: {} and {}", f.shard.index, paths[j].display(), p.display());
        }
        by_index[f.shard.index] = Some(k);
    }
    let missing: Vec<String> =
        by_index.iter().enumerate().filter(|(_, k)| k.is_none()).map(|(i, _)| format!("{i}/{n}")).collect();
    if !missing.is_empty() {
        bail!("missing shards {} of grid {} (given: {} files)", missing.join(", "), first.grid_id, paths.len());
    }
    let mut rows: Vec<Row> = files.iter().flat_map(|f| f.rows.iter().copied()).collect();
    rows.sort_by_key(|r| r.cell);
    Ok(Merged { grid: first.grid.clone(), rows })
}

/// The derived figures of a row, or of a weighted sum of rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    pub fragments_per_clock: f64,
    pub hit_rate: f64,
    pub miss_rate: f64,
    pub bytes_per_fragment: f64,
}

impl Figures {
    /// Weighted sums of counts: `(fragments, cycles, refs, hits, bytes_filled)`.
    pub fn of(s: [f64; 5]) -> Figures {
        let [fr, cy, refs, hits, bytes] = s;
        let hit_rate = if refs > 0.0 { hits / refs } else { 0.0 };
        Figures {
            fragments_per_clock: if cy > 0.0 { fr / cy } else { 0.0 },
            hit_rate,
            miss_rate: if refs > 0.0 { 1.0 - hit_rate } else { 0.0 },
            bytes_per_fragment: if fr > 0.0 { bytes / fr } else { 0.0 },
        }
    }
}

fn sums(r: &Row, w: f64) -> [f64; 5] {
    [r.fragments as f64 * w, r.cycles as f64 * w, r.refs as f64 * w, r.hits as f64 * w, r.bytes_filled as f64 * w]
}

impl Merged {
    /// Per configuration, the workloads' counts summed with their weights: a weight-2 scene
    /// counts as the scene drawn twice.
    pub fn combined(&self) -> Vec<Figures> {
        let nc = self.grid.configs.len();
        let mut acc = vec![[0.0f64; 5]; nc];
        for r in &self.rows {
            let s = sums(r, self.grid.workloads[r.workload].weight);
            for (a, v) in acc[r.config].iter_mut().zip(s) {
                *a += v;
            }
        }
        acc.into_iter().map(Figures::of).collect()
    }

    /// The table as CSV: a row per cell, then the weighted combination per configuration
    /// (scene `*`).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "scene,weight,kb,ways,policy,line_bytes,bandwidth,latency,fragments,cycles,refs,hits,cold,capacity,conflict,bytes_filled,fragments_per_clock,hit_rate,bytes_per_fragment\n",
        );
        // The configuration's columns, then the figures', of one CSV line.
        let cfg = |c: &ConfigDesc| {
            format!("{},{},{},{},{},{}", c.kb, c.ways, policy_name(c.policy), c.line_bytes, c.bandwidth, c.latency)
        };
        let figs = |f: Figures| format!("{:.6},{:.6},{:.6}", f.fragments_per_clock, f.hit_rate, f.bytes_per_fragment);
        for r in &self.rows {
            let (w, c) = (&self.grid.workloads[r.workload], &self.grid.configs[r.config]);
            s += &format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                w.scene,
                w.weight,
                cfg(c),
                r.fragments,
                r.cycles,
                r.refs,
                r.hits,
                r.cold,
                r.capacity,
                r.conflict,
                r.bytes_filled,
                figs(Figures::of(sums(r, 1.0)))
            );
        }
        for (c, f) in self.grid.configs.iter().zip(self.combined()) {
            s += &format!("*,,{},,,,,,,,,{}\n", cfg(c), figs(f));
        }
        s
    }

    /// The table as JSON: the grid, its id, every cell's counts and the weighted
    /// combination.
    pub fn json(&self) -> String {
        let combined: Vec<serde_json::Value> = self
            .grid
            .configs
            .iter()
            .zip(self.combined())
            .map(|(c, f)| {
                serde_json::json!({
                    "config": c,
                    "fragments_per_clock": f.fragments_per_clock,
                    "hit_rate": f.hit_rate,
                    "bytes_per_fragment": f.bytes_per_fragment,
                })
            })
            .collect();
        let v = serde_json::json!({
            "format": "tmu-sweep-table",
            "version": VERSION,
            "grid_id": grid_id(&self.grid),
            "grid": self.grid,
            "rows": self.rows,
            "combined": combined,
        });
        serde_json::to_string_pretty(&v).expect("a table serialises") + "\n"
    }

    /// The table for a terminal: the weighted combination per configuration and, when there
    /// are several scenes, each scene's figures.
    pub fn text(&self) -> String {
        let g = &self.grid;
        let order = if g.tile > 1 { format!("{0}x{0} screen tiles", g.tile) } else { "raster order".into() };
        let scenes: Vec<String> = g.workloads.iter().map(|w| format!("{} (weight {})", w.scene, w.weight)).collect();
        let mut s = format!("grid {}: {}; {order}, {} layout\n", grid_id(g), scenes.join(", "), g.layout);
        let nw = g.workloads.iter().map(|w| w.scene.len()).max().unwrap_or(0).max("all, weighted".len());
        s += &format!(
            "{:<nw$} {:>6} {:>5} {:>6} {:>6} {:>5} {:>7} {:>9} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8}\n",
            "scene",
            "KB",
            "ways",
            "policy",
            "line",
            "B/cyc",
            "latency",
            "frag/clk",
            "hit %",
            "cold",
            "capacity",
            "conflict",
            "B/frag",
            "saving"
        );
        // Misses by kind, weighted like the other counts.
        let kinds = |ci: usize, one: Option<usize>| {
            let mut k = [0.0f64; 3];
            for r in self.rows.iter().filter(|r| r.config == ci && (one.is_none() || one == Some(r.workload))) {
                let w = if one.is_some() { 1.0 } else { g.workloads[r.workload].weight };
                k[0] += r.cold as f64 * w;
                k[1] += r.capacity as f64 * w;
                k[2] += r.conflict as f64 * w;
            }
            k
        };
        let line = |c: &ConfigDesc, f: Figures, k: [f64; 3], name: &str| {
            let saving = if f.bytes_per_fragment > 0.0 { 32.0 / f.bytes_per_fragment } else { f64::INFINITY };
            format!(
                "{name:<nw$} {:>6} {:>5} {:>6} {:>6} {:>5} {:>7} {:>9.4} {:>8.3} {:>9.0} {:>9.0} {:>9.0} {:>8.3} {:>7.1}x\n",
                c.kb,
                c.ways,
                policy_name(c.policy),
                c.line_bytes,
                c.bandwidth,
                c.latency,
                f.fragments_per_clock,
                100.0 * f.hit_rate,
                k[0],
                k[1],
                k[2],
                f.bytes_per_fragment,
                saving
            )
        };
        for (ci, (c, f)) in g.configs.iter().zip(self.combined()).enumerate() {
            let all = if g.workloads.len() > 1 { "all, weighted" } else { g.workloads[0].scene.as_str() };
            s += &line(c, f, kinds(ci, None), all);
            if g.workloads.len() > 1 {
                for r in self.rows.iter().filter(|r| r.config == ci) {
                    let k = kinds(ci, Some(r.workload));
                    s += &line(c, Figures::of(sums(r, 1.0)), k, &g.workloads[r.workload].scene);
                }
            }
        }
        s
    }

    /// Writes `--csv`, `--json` and `--plots` where asked.
    pub fn write(&self, outs: &Outputs) -> Result<()> {
        if let Some(p) = &outs.csv {
            std::fs::write(p, self.csv()).with_context(|| format!("{}: cannot write", p.display()))?;
        }
        if let Some(p) = &outs.json {
            std::fs::write(p, self.json()).with_context(|| format!("{}: cannot write", p.display()))?;
        }
        if let Some(d) = &outs.plots {
            std::fs::create_dir_all(d).with_context(|| format!("{}: cannot create", d.display()))?;
            for (name, svg) in self.plots()? {
                let p = d.join(name);
                std::fs::write(&p, svg).with_context(|| format!("{}: cannot write", p.display()))?;
            }
        }
        Ok(())
    }

    /// The weighted figures as SVG plots: `cache.svg`, miss rate and bytes per fragment
    /// against cache size, a curve per (ways, line, policy), at the grid's first latency and
    /// bandwidth; and, when the grid varies them, `throughput.svg`, fragments per clock
    /// against memory latency (a curve per bandwidth) and against bandwidth (a curve per
    /// latency), at the grid's largest cache of its first ways, line and policy.
    pub fn plots(&self) -> Result<Vec<(&'static str, String)>> {
        use tex_plot::{panels, LineChart, Series};
        let g = &self.grid;
        let f = self.combined();
        let c0 = g.configs[0];
        let weighted = if g.workloads.len() > 1 { ", weighted" } else { "" };
        // (ways, line bytes, policy) -> (KB, miss rate, bytes per fragment)
        type Curve = ((usize, u64, Policy), Vec<(f64, f64, f64)>);
        let mut curves: Vec<Curve> = Vec::new();
        for (c, f) in g.configs.iter().zip(&f) {
            if (c.latency, c.bandwidth) != (c0.latency, c0.bandwidth) {
                continue;
            }
            let key = (c.ways, c.line_bytes, c.policy);
            let pt = (c.kb as f64, f.miss_rate, f.bytes_per_fragment);
            match curves.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push(pt),
                None => curves.push((key, vec![pt])),
            }
        }
        let name = |(w, l, p): (usize, u64, Policy)| format!("{w}-way, {l} B lines, {}", policy_name(p));
        let sub = format!("latency {}, {} B/cycle{weighted}", c0.latency, c0.bandwidth);
        let miss = LineChart {
            log2_x: true,
            series: curves.iter().map(|(k, v)| Series::new(name(*k), v.iter().map(|p| (p.0, p.1)).collect())).collect(),
            ..LineChart::new(format!("Miss rate ({sub})"), "cache size (KB)", "miss rate")
        };
        let bytes = LineChart {
            log2_x: true,
            series: curves.iter().map(|(k, v)| Series::new(name(*k), v.iter().map(|p| (p.0, p.2)).collect())).collect(),
            ..LineChart::new(format!("Fill bytes per fragment ({sub})"), "cache size (KB)", "bytes per fragment")
        };
        let mut out = vec![("cache.svg", panels(&[miss, bytes], 2).map_err(|e| anyhow!("cache.svg: {e}"))?)];
        let lat: Vec<u64> = dedup(g.configs.iter().map(|c| c.latency));
        let bw: Vec<u64> = dedup(g.configs.iter().map(|c| c.bandwidth));
        if lat.len() > 1 || bw.len() > 1 {
            let kb = g
                .configs
                .iter()
                .filter(|c| (c.ways, c.line_bytes, c.policy) == (c0.ways, c0.line_bytes, c0.policy))
                .map(|c| c.kb)
                .max()
                .unwrap_or(c0.kb);
            let at = |l: u64, b: u64| {
                g.configs.iter().position(|c| {
                    (c.kb, c.ways, c.line_bytes, c.policy, c.latency, c.bandwidth)
                        == (kb, c0.ways, c0.line_bytes, c0.policy, l, b)
                })
            };
            let series = |outer: &[u64], inner: &[u64], by_latency: bool| -> Vec<Series> {
                outer
                    .iter()
                    .map(|&o| {
                        let pts = inner
                            .iter()
                            .filter_map(|&i| {
                                let (l, b) = if by_latency { (i, o) } else { (o, i) };
                                at(l, b).map(|k| (i as f64, f[k].fragments_per_clock))
                            })
                            .collect();
                        let label = if by_latency { format!("{o} B/cycle") } else { format!("latency {o}") };
                        Series::new(label, pts)
                    })
                    .filter(|s| !s.points.is_empty())
                    .collect()
            };
            let cache = format!("{kb} KB {}-way{weighted}", c0.ways);
            let a = LineChart {
                series: series(&bw, &lat, true),
                ..LineChart::new(format!("Throughput ({cache})"), "memory latency (cycles)", "fragments per clock")
            };
            let b = LineChart {
                log2_x: true,
                series: series(&lat, &bw, false),
                ..LineChart::new(
                    format!("Throughput ({cache})"),
                    "memory bandwidth (bytes per cycle)",
                    "fragments per clock",
                )
            };
            out.push(("throughput.svg", panels(&[a, b], 2).map_err(|e| anyhow!("throughput.svg: {e}"))?));
        }
        Ok(out)
    }
}

fn dedup(it: impl Iterator<Item = u64>) -> Vec<u64> {
    let mut v: Vec<u64> = it.collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Where `tmu sweep` and `tmu merge` write their results.
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    pub out: Option<PathBuf>,
    pub csv: Option<PathBuf>,
    pub json: Option<PathBuf>,
    /// A folder for the SVG plots ([`Merged::plots`]).
    pub plots: Option<PathBuf>,
}

/// `tmu sweep`: the cycle model over the grid of (scene x cache geometry, line size, memory
/// latency and bandwidth), or over one shard of it.
pub fn sweep(set: &Path, args: &SweepArgs, shard: Option<&str>, outs: &Outputs) -> Result<()> {
    let shard = match shard {
        Some(s) => parse_shard(s)?,
        None => Shard { index: 0, count: 1 },
    };
    if shard.count > 1 && outs.out.is_none() {
        bail!(
            "--shard {}/{}: give --out FILE for the shard's results (tmu merge combines them)",
            shard.index,
            shard.count
        );
    }
    let (_, skipped) = configs(args)?;
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let f = run_shard(set, args, shard, threads, true)?;
    if let Some(p) = &outs.out {
        let json = serde_json::to_string_pretty(&f).expect("a shard serialises") + "\n";
        std::fs::write(p, json).with_context(|| format!("{}: cannot write", p.display()))?;
    }
    if shard.count == 1 {
        let m = Merged { grid: f.grid, rows: f.rows };
        print!("{}", m.text());
        m.write(outs)?;
    } else {
        println!(
            "shard {}/{} of grid {}: {} of {} cells",
            shard.index,
            shard.count,
            f.grid_id,
            f.rows.len(),
            f.grid.workloads.len() * f.grid.configs.len()
        );
        if outs.csv.is_some() || outs.json.is_some() || outs.plots.is_some() {
            bail!("--csv, --json and --plots need the whole grid: merge the shards with tmu merge");
        }
    }
    for k in &skipped {
        println!("skipped {k}");
    }
    Ok(())
}

/// `tmu merge`: shard files into one table.
pub fn merge(paths: &[PathBuf], outs: &Outputs) -> Result<()> {
    let m = merge_files(paths)?;
    print!("{}", m.text());
    m.write(outs)
}
