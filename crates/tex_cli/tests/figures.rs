//! The measured figures of docs/ARCHITECTURE.md that come from `tmu error`, `tmu
//! tradeoffs`, `tmu cache` and `tmu sweep`: each test measures them with the functions
//! the CLI uses and compares the generated block of the docs with the fresh text
//! (`tex_tests::docs::check_block`; `TMU_BLESS=1` rewrites the blocks).
//!
//! Blocks: `alu-error` (section 9), `tradeoffs` (section 11), `cache-stream`,
//! `cache-sizes`, `cache-kinds`, `cache-closing`, `cache-layouts`, `cache-assoc` (section 12),
//! `sweep-sizing`, `sweep-morton`, `sweep-line-size`, `sweep-bandwidth`, `sweep-linear`
//! (section 13.6).

use std::fmt::Write;
use tex_addr_gen::Layout;
use tex_cli::cmd_cache::{self, KindRow, SizeRow, Stream};
use tex_cli::cmd_sweep::{config, run_points, Point, Summary};
use tex_cli::cmd_tradeoffs;
use tex_pipe::{PipeConfig, PipeStats, Policy};

const DOC: &str = "docs/ARCHITECTURE.md";

mod common;
use common::repo;

fn check(id: &str, fresh: &str) {
    tex_tests::docs::check_block(DOC, id, fresh);
}

/// `s` as Markdown source lines of at most 90 columns (as the docs are wrapped).
fn wrap(s: &str) -> String {
    let mut out = String::new();
    let mut col = 0;
    for w in s.split_whitespace() {
        if col > 0 && col + 1 + w.len() > 90 {
            out.push('\n');
            col = 0;
        } else if col > 0 {
            out.push(' ');
            col += 1;
        }
        out.push_str(w);
        col += w.len();
    }
    out.push('\n');
    out
}

fn threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// `tmu error --samples 1000000` (its default seed): the guard-bit table of section 9 and
/// the narrowest width that meets issue 2's target.
#[test]
fn alu_error_table_is_todays() {
    let base = tex_trilinear::AluConfig::default();
    let t0 = std::time::Instant::now();
    let rows = tex_trilinear::guard_bit_sweep(&base, 1_000_000, 0x5eed);
    eprintln!("alu-error: {} widths x 10^6 samples in {:.1?}", rows.len(), t0.elapsed());
    let mut s =
        String::from("| guard bits G | max error (LSB) | mean error (LSB) | bound `0.5 + 2^-G` |\n|---|---|---|---|\n");
    for r in &rows {
        let (b, e) = if r.guard_bits == base.guard_bits { ("**", "**") } else { ("", "") };
        writeln!(
            s,
            "| {b}{}{e} | {b}{:.4}{e} | {b}{:.4}{e} | {:.4} |",
            r.guard_bits, r.max_lsb, r.mean_lsb, r.bound_lsb
        )
        .unwrap();
    }
    // Issue 2's target.
    let (max_t, mean_t) = (0.75, 0.27);
    let narrowest = rows.iter().find(|r| r.max_lsb <= max_t && r.mean_lsb <= mean_t).expect("some width meets it");
    s.push('\n');
    s.push_str(&wrap(&format!(
        "Target of issue 2: max <= {max_t}, mean <= {mean_t} LSB (ideal rounding 0.5 and 0.25); G = {} is the \
         narrowest datapath that meets it, G = {} is the default.",
        narrowest.guard_bits, base.guard_bits
    )));
    for r in &rows {
        assert!(
            r.max_lsb <= r.bound_lsb + 1e-12,
            "G = {}: max {} above the bound {}",
            r.guard_bits,
            r.max_lsb,
            r.bound_lsb
        );
    }
    check("alu-error", &s);
}

/// The variants of section 11's table that the suite synthesises (each a long Yosys run;
/// two at a time): the default, and one row changing each width column at least once
/// (the divider's mantissa M and seed table RT together, the Newton step NR, the log2
/// table LT), so every kind of cost the reading of the table names is measured. The rest
/// print `-` (`tmu tradeoffs` synthesises every row).
const SYNTHESISED: [(u32, u32, u32, u32); 4] = [(24, 10, 1, 10), (16, 8, 1, 10), (24, 10, 0, 10), (24, 10, 1, 12)];

fn synthesised(c: &tex_addr_gen::AddrConfig) -> bool {
    SYNTHESISED.contains(&(c.mant_bits, c.recip_table_bits, c.nr_iters, c.log_table_bits))
}

/// `tmu tradeoffs` on the default scene: the speed-against-error table of section 11.
#[test]
fn tradeoffs_table_is_todays() {
    tex_tests::assert_yosys_version("tradeoffs");
    let vars = cmd_tradeoffs::variants();
    assert_eq!(vars[0], tex_addr_gen::AddrConfig::default(), "the first row is the default");
    let synth: Vec<bool> = vars.iter().map(synthesised).collect();
    assert_eq!(synth.iter().filter(|&&b| b).count(), SYNTHESISED.len(), "every synthesised variant is in the table");
    let t0 = std::time::Instant::now();
    let (_, rows) = cmd_tradeoffs::measure(&repo().join("scenes/default.json"), &vars, &|k| synth[k], threads())
        .unwrap_or_else(|e| panic!("tmu tradeoffs: {e:#}"));
    eprintln!("tradeoffs: {} rows, {} synthesised, in {:.1?}", rows.len(), SYNTHESISED.len(), t0.elapsed());
    check("tradeoffs", &cmd_tradeoffs::markdown_table(&rows));
    // `tmu tradeoffs --svg`: both curves through the synthesised rows.
    let svg = cmd_tradeoffs::error_svg(&rows).expect("error against cells");
    for label in ["divider (M, RT, NR)", "log2 table (LT)", "Colour error against cells"] {
        assert!(svg.contains(label), "tradeoffs.svg has no {label:?}");
    }
}

/// `tmu tradeoffs scenes/objects.json` without its timings and Yosys runs (both would make
/// the block differ run to run or take minutes): section 17.8's table.
#[test]
fn objects_tradeoffs_table_is_todays() {
    let rows = cmd_tradeoffs::measure_objects(&repo().join("scenes/objects.json"), false, 0)
        .unwrap_or_else(|e| panic!("tmu tradeoffs: {e:#}"));
    assert_eq!(rows[0].varies, "default");
    check("objects-tradeoffs", &cmd_tradeoffs::objects_markdown(&rows));
}

/// The runs of section 13.6's sweep tables, each once.
#[derive(Default)]
struct Runs {
    points: Vec<Point>,
    stats: Vec<PipeStats>,
}

impl Runs {
    fn add(&mut self, p: Point) {
        if !self.points.contains(&p) {
            self.points.push(p);
        }
    }
    fn get(&self, p: &Point) -> &PipeStats {
        &self.stats[self.points.iter().position(|q| q == p).expect("point in the sweep")]
    }
}

const LATENCY: u64 = 100;
const SIZES: [u64; 4] = [4, 8, 16, 32];
const WAYS: [usize; 3] = [2, 4, 8];
const POLICIES: [Policy; 3] = [Policy::Lru, Policy::Fifo, Policy::Plru];

fn pt(layout: Layout, tile: u32, kb: u64, ways: usize, policy: Policy, tile_bits: u32, bw: u64) -> Point {
    Point { layout, tile, cfg: config(kb, ways, policy, tile_bits, bw, LATENCY) }
}

fn valid(p: &Point) -> bool {
    p.cfg.validate().is_ok()
}

fn line(bytes: u64) -> String {
    if bytes >= 1024 {
        format!("{} KB", bytes / 1024)
    } else {
        format!("{bytes} B")
    }
}

/// `tmu sweep` (the cycle model of the default scene over cache geometries, layouts, line
/// sizes and memory bandwidths): the tables of section 13.6.
#[test]
fn sweep_tables_are_todays() {
    use Layout::{Linear, Morton, Tiled};
    use Policy::Lru;
    assert_eq!(config(16, 4, Lru, 3, 16, LATENCY), PipeConfig::default(), "16 KB 4-way LRU 8x8 is the default");
    let mut runs = Runs::default();
    // Sizing: tiled textures, 16x16 screen tiles, every size, ways and policy.
    for kb in SIZES {
        for w in WAYS {
            for p in POLICIES {
                runs.add(pt(Tiled, 16, kb, w, p, 3, 16));
            }
            runs.add(pt(Morton, 16, kb, w, Lru, 3, 16));
        }
    }
    for layout in [Tiled, Morton] {
        runs.add(pt(layout, 0, 16, 4, Lru, 3, 16));
    }
    // Line sizes and bandwidths, 4-way LRU, both orders.
    for tile in [16, 0] {
        for tb in [2, 3, 4] {
            for kb in [8, 16, 32] {
                runs.add(pt(Tiled, tile, kb, 4, Lru, tb, 16));
            }
        }
        for tb in [2, 3] {
            for bw in [16, 8, 4, 2] {
                runs.add(pt(Tiled, tile, 16, 4, Lru, tb, bw));
            }
        }
    }
    runs.add(pt(Linear, 16, 16, 4, Lru, 3, 16));
    runs.points.retain(valid);
    let scene = tex_scene::Scene::load(repo().join("scenes/default.json")).unwrap();
    let t0 = std::time::Instant::now();
    runs.stats = run_points(&scene, &runs.points, threads()).unwrap_or_else(|e| panic!("{e:#}"));
    eprintln!("sweep: {} runs of the cycle model in {:.1?}", runs.points.len(), t0.elapsed());
    let sum = |p: Point| Summary::of(runs.get(&p));

    // Sizing.
    let mut s = String::from(
        "| size | ways | LRU: fragments/clock | hit rate | B/fragment | saving vs 32 B | FIFO: fragments/clock, B/fragment | PLRU: fragments/clock, B/fragment |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for kb in SIZES {
        for w in WAYS {
            let [l, f, p] = POLICIES.map(|pol| pt(Tiled, 16, kb, w, pol, 3, 16));
            if !valid(&l) {
                continue;
            }
            let (l, f, p) = (sum(l), sum(f), sum(p));
            writeln!(
                s,
                "| {kb} KB | {w} | {:.4} | {:.3}% | {:.3} | {:.1}x | {:.4}, {:.3} | {:.4}, {:.3} |",
                l.fragments_per_clock,
                100.0 * l.hit_rate,
                l.bytes_per_fragment,
                l.saving,
                f.fragments_per_clock,
                f.bytes_per_fragment,
                p.fragments_per_clock,
                p.bytes_per_fragment
            )
            .unwrap();
        }
    }
    check("sweep-sizing", &s);

    // Morton against tiled.
    let mut s = String::from(
        "| size | ways | order | tiled: fragments/clock, B/fragment | Morton: fragments/clock, B/fragment |\n\
         |---|---|---|---|---|\n",
    );
    let mut row = |kb: u64, w: usize, tile: u32| {
        let (a, b) = (pt(Tiled, tile, kb, w, Lru, 3, 16), pt(Morton, tile, kb, w, Lru, 3, 16));
        if !valid(&a) {
            return;
        }
        let (a, b) = (sum(a), sum(b));
        let order = if tile > 1 { "16x16 tiles" } else { "raster" };
        writeln!(
            s,
            "| {kb} KB | {w} | {order} | {:.4}, {:.3} | {:.4}, {:.3} |",
            a.fragments_per_clock, a.bytes_per_fragment, b.fragments_per_clock, b.bytes_per_fragment
        )
        .unwrap();
    };
    for kb in SIZES {
        for w in WAYS {
            row(kb, w, 16);
        }
    }
    row(16, 4, 0);
    check("sweep-morton", &s);

    // Line size.
    let mut s = String::from(
        "| size | line | 16x16 tiles: fragments/clock, B/fragment, saving | raster: fragments/clock, B/fragment, saving |\n\
         |---|---|---|---|\n",
    );
    for kb in [8, 16, 32] {
        for tb in [2, 3, 4] {
            let (a, b) = (pt(Tiled, 16, kb, 4, Lru, tb, 16), pt(Tiled, 0, kb, 4, Lru, tb, 16));
            if !valid(&a) {
                continue;
            }
            let bytes = a.cfg.cache.line_bytes();
            let (a, b) = (sum(a), sum(b));
            writeln!(
                s,
                "| {kb} KB | {} | {:.4}, {:.3}, {:.1}x | {:.4}, {:.3}, {:.1}x |",
                line(bytes),
                a.fragments_per_clock,
                a.bytes_per_fragment,
                a.saving,
                b.fragments_per_clock,
                b.bytes_per_fragment,
                b.saving
            )
            .unwrap();
        }
    }
    check("sweep-line-size", &s);

    // Bandwidth. Bytes filled do not depend on it (the same misses, later).
    let cols: Vec<(u32, u32)> = vec![(16, 2), (16, 3), (0, 2), (0, 3)];
    for &(tile, tb) in &cols {
        let filled: Vec<u64> =
            [16, 8, 4, 2].map(|bw| runs.get(&pt(Tiled, tile, 16, 4, Lru, tb, bw)).bytes_filled).into();
        assert!(filled.iter().all(|&b| b == filled[0]), "tile {tile}, TILE_BITS {tb}: bytes filled {filled:?}");
    }
    let mut s = String::from(
        "| B/cycle | 16x16 tiles: 64 B lines | 256 B lines | raster: 64 B lines | 256 B lines |\n|---|---|---|---|---|\n",
    );
    for bw in [16, 8, 4, 2] {
        let v: Vec<String> = cols
            .iter()
            .map(|&(tile, tb)| format!("{:.4}", sum(pt(Tiled, tile, 16, 4, Lru, tb, bw)).fragments_per_clock))
            .collect();
        writeln!(s, "| {bw} | {} |", v.join(" | ")).unwrap();
    }
    let v: Vec<String> = cols
        .iter()
        .map(|&(tile, tb)| format!("{:.3}", sum(pt(Tiled, tile, 16, 4, Lru, tb, 16)).bytes_per_fragment))
        .collect();
    writeln!(s, "| B/fragment, any | {} |", v.join(" | ")).unwrap();
    check("sweep-bandwidth", &s);

    // Linear layout against the default (tiled), 16x16 tiles.
    let (lin, til) = (pt(Linear, 16, 16, 4, Lru, 3, 16), pt(Tiled, 16, 16, 4, Lru, 3, 16));
    let (st, a, b) = (runs.get(&lin), sum(lin), sum(til));
    let s = format!(
        "**Linear layout** (`tmu run scenes/default.json --layout linear`): {:.4} fragments/clock, {:.3} \
         B/fragment ({:.1}x), hit rate {:.3}%, {} lines cold; {} extra fetch rounds (bank conflicts: nearly every \
         fragment's rows share banks) and {} cycles of the tag stage waiting for a victim (a linear footprint \
         needs up to four lines a level, a tiled one up to two): the layout gives {:.2} of the tiled layout's \
         throughput for {:.1}x its fill bandwidth, which is why texture units tile.",
        a.fragments_per_clock,
        a.bytes_per_fragment,
        a.saving,
        100.0 * a.hit_rate,
        st.cold,
        st.fetch_bank_conflicts,
        st.stall_victim,
        a.fragments_per_clock / b.fragments_per_clock,
        a.bytes_per_fragment / b.bytes_per_fragment
    );
    check("sweep-linear", &wrap(&s));
}

/// The bytes of an uncached trilinear fragment (8 texels of 4 bytes): what the savings of
/// section 12 are against.
const TRILINEAR_BYTES: f64 = 32.0;

/// `a, b and c`.
fn and_list(v: &[String]) -> String {
    match v {
        [] => String::new(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

fn policy_name(p: tex_cache::assoc::Policy) -> String {
    format!("{p:?}").to_uppercase()
}

/// One rasterisation order of the default scene's tiled stream and what `tmu cache`
/// measures on it.
struct CacheRun {
    stream: Stream,
    distinct: u64,
    sizes: Vec<SizeRow>,
    kinds: Vec<KindRow>,
}

/// `kbs`: the sizes of the fully associative rows; `rows`: the set-associative caches of
/// [`cmd_cache::KINDS_KB`] (ways, policy, halves by level; ways 0: fully associative).
fn cache_run(
    pipe: &tex_func::pipeline::PipeImage,
    layout: Layout,
    tile: u32,
    kbs: &[u64],
    rows: &[(usize, tex_cache::assoc::Policy, bool)],
) -> CacheRun {
    let stream = Stream::new(pipe, layout, 3, tile);
    let sd = cmd_cache::one_pass(&stream);
    let sizes = cmd_cache::sizes(&stream.counts(), &sd, kbs);
    let kinds = cmd_cache::kinds(&stream, cmd_cache::KINDS_KB, rows).unwrap_or_else(|e| panic!("{e:#}"));
    // One pass gives every size what one LRU simulation per size gives (the CLI's
    // `--compare`, untimed here: tests do not assert speed).
    let separate = cmd_cache::separate_runs(&stream, &sd, kbs).unwrap_or_else(|e| panic!("tile {tile}: {e:#}"));
    assert_eq!(separate, sizes.iter().map(|r| r.misses).collect::<Vec<_>>());
    CacheRun { distinct: sd.cold, stream, sizes, kinds }
}

/// `tmu cache` and `tmu cache --tile 32` on the default scene: the stream, the fully
/// associative table, the misses by kind and the closing figures of section 12.
#[test]
fn cache_tables_are_todays() {
    let t0 = std::time::Instant::now();
    let scene = tex_scene::Scene::load(repo().join("scenes/default.json")).unwrap();
    let pipe = cmd_cache::render(&scene, Layout::Tiled, 3).unwrap_or_else(|e| panic!("{e:#}"));
    let kbs = [4, 8, 16, 32];
    let [raster, tiles] = [1, 32].map(|tile| cache_run(&pipe, Layout::Tiled, tile, &kbs, &cmd_cache::KINDS));
    eprintln!("cache tables: 2 orders in {:.1?}", t0.elapsed());

    // The stream: the same fragments, reads and lines in either order.
    let s = &raster.stream;
    assert_eq!(
        (s.fragments(), s.reads, s.lines.len(), raster.distinct),
        (tiles.stream.fragments(), tiles.stream.reads, tiles.stream.lines.len(), tiles.distinct)
    );
    let uncached = s.uncached_bytes_per_fragment();
    assert!(uncached < TRILINEAR_BYTES, "{uncached} B/fragment uncached");
    check(
        "cache-stream",
        &wrap(&format!(
            "{} fragments, {} texel reads ({:.1} B per fragment uncached: skipping the coarse quad where gamma = 0 \
             already saves {:.0}% of the 32 B of full trilinear), {} line references (a fragment's distinct \
             lines), {} distinct lines.",
            s.fragments(),
            s.reads,
            uncached,
            100.0 * (1.0 - uncached / TRILINEAR_BYTES),
            s.lines.len(),
            raster.distinct
        )),
    );

    // Fully associative LRU per size, both orders.
    let mut t = String::from(
        "| cache | raster order: hit rate, fill B/fragment, saving vs uncached | 32x32 screen tiles: hit rate, fill \
         B/fragment, saving vs uncached |\n|---|---|---|\n",
    );
    let cell = |r: &SizeRow| format!("{:.3}%, {:.3}, {:.1}x", 100.0 * r.hit_rate, r.bytes_per_fragment, r.vs_uncached);
    for (a, b) in raster.sizes.iter().zip(&tiles.sizes) {
        writeln!(t, "| {} KB | {} | {} |", a.kb, cell(a), cell(b)).unwrap();
    }
    let at = |run: &CacheRun, kb: u64| *run.sizes.iter().find(|r| r.kb == kb).expect("size in the table");
    let (r16, t16) = (at(&raster, 16), at(&tiles, 16));
    let wins: Vec<String> = raster
        .sizes
        .iter()
        .zip(&tiles.sizes)
        .filter(|(a, b)| b.misses < a.misses)
        .map(|(a, _)| a.kb.to_string())
        .collect();
    assert!(wins.contains(&"16".to_string()), "tiled rasterisation does not win at 16 KB");
    t.push('\n');
    t.push_str(&wrap(&format!(
        "Against the 32 B of an uncached trilinear fragment a 16 KB cache saves {:.1}x in raster order and {:.1}x \
         with 32x32 tiled rasterisation (Hakura and Gupta's result: tiled rasterisation wins, here at {} KB).",
        TRILINEAR_BYTES / r16.bytes_per_fragment,
        TRILINEAR_BYTES / t16.bytes_per_fragment,
        and_list(&wins)
    )));
    check("cache-sizes", &t);

    // Misses by kind, 16 KB.
    let mut t = String::from(
        "| ways | policy | halves | raster: cold / capacity / conflict, fill B/fragment | 32x32 tiles: cold / \
         capacity / conflict, fill B/fragment |\n|---|---|---|---|---|\n",
    );
    let cell = |r: &KindRow| {
        format!("{} / {} / {}, {:.3}", r.stats.cold, r.stats.capacity, r.stats.conflict, r.bytes_per_fragment)
    };
    for (a, b) in raster.kinds.iter().zip(&tiles.kinds) {
        let ways = if a.fully_associative { format!("{} (fully)", a.ways) } else { a.ways.to_string() };
        let halves = if a.split_by_level { 2 } else { 1 };
        writeln!(t, "| {ways} | {} | {halves} | {} | {} |", policy_name(a.policy), cell(a), cell(b)).unwrap();
        assert_eq!(a.stats.cold, raster.distinct, "cold misses are the distinct lines");
        assert_eq!(a.stats.hits + a.stats.misses(), a.stats.refs);
    }
    check("cache-kinds", &t);

    // The closing figures: conflicts in raster order, and what 32x32 tiles leave.
    let set_assoc: Vec<(&KindRow, &KindRow)> =
        raster.kinds.iter().zip(&tiles.kinds).filter(|(a, _)| !a.fully_associative).collect();
    for (a, _) in &set_assoc {
        assert!(a.stats.conflict > a.stats.capacity, "raster, {} ways: conflicts do not dominate", a.ways);
    }
    let removed: Vec<f64> =
        set_assoc.iter().map(|(a, b)| 100.0 * (1.0 - b.stats.conflict as f64 / a.stats.conflict as f64)).collect();
    let (lo, hi) = removed.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    assert!(lo > 50.0, "32x32 tiles remove only {lo:.0}% of the conflicts of some row");
    let four = tiles
        .kinds
        .iter()
        .find(|r| {
            (r.ways, r.policy, r.split_by_level, r.fully_associative)
                == (4, tex_cache::assoc::Policy::Lru, false, false)
        })
        .expect("the 4-way LRU row");
    let saving = TRILINEAR_BYTES / four.bytes_per_fragment;
    let target = 15.0;
    assert!(saving >= target, "4-way 16 KB, 32x32 tiles: {saving:.1}x, below the issue-4 target {target}x");
    check(
        "cache-closing",
        &wrap(&format!(
            "Conflict misses outnumber capacity misses in every set-associative row in raster order; 32x32 tiled \
             rasterisation removes {lo:.0}% to {hi:.0}% of them. A 4-way 16 KB LRU cache with 32x32 tiles fills \
             {:.2} B per fragment, {saving:.1}x less than the 32 B of uncached trilinear (the issue-4 target is \
             {target}x).",
            four.bytes_per_fragment
        )),
    );
}

/// `tmu cache --tile 16 --layout tiled|linear|morton` and `tmu cache --layout
/// tiled|morton` on the default scene: the layout table of section 12.
#[test]
fn cache_layouts_are_todays() {
    use tex_cache::assoc::Policy::Lru;
    let t0 = std::time::Instant::now();
    let scene = tex_scene::Scene::load(repo().join("scenes/default.json")).unwrap();
    let kbs = [4, 16];
    let rows = [(1, Lru, false), (2, Lru, false), (4, Lru, false), (4, Lru, true)];
    let mut runs: Vec<(Layout, u32, CacheRun)> = Vec::new();
    for layout in [Layout::Tiled, Layout::Linear, Layout::Morton] {
        let pipe = cmd_cache::render(&scene, layout, 3).unwrap_or_else(|e| panic!("{e:#}"));
        for tile in [16, 1] {
            if layout != Layout::Linear || tile == 16 {
                runs.push((layout, tile, cache_run(&pipe, layout, tile, &kbs, &rows)));
            }
        }
    }
    eprintln!("cache layouts: {} streams in {:.1?}", runs.len(), t0.elapsed());
    let get = |layout: Layout, tile: u32| &runs.iter().find(|r| (r.0, r.1) == (layout, tile)).expect("run").2;
    let bpf = |run: &CacheRun, ways: usize, split: bool| {
        run.kinds
            .iter()
            .find(|r| (r.ways, r.policy, r.split_by_level, r.fully_associative) == (ways, Lru, split, false))
            .expect("row")
            .bytes_per_fragment
    };
    // B/fragment: fully associative 4 KB, 16 KB; 16 KB 1, 2, 4 ways, 4 ways split by level.
    let row = |r: &CacheRun| -> [f64; 6] {
        [
            r.sizes[0].bytes_per_fragment,
            r.sizes[1].bytes_per_fragment,
            bpf(r, 1, false),
            bpf(r, 2, false),
            bpf(r, 4, false),
            bpf(r, 4, true),
        ]
    };
    let mut t = String::from(
        "| layout | order | distinct lines | fully associative LRU, 4 KB / 16 KB | 16 KB LRU: 1 way | 2 ways | 4 \
         ways | 4 ways, halves by level |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (tile, order) in [(16, "16x16 tiles"), (1, "raster")] {
        for (layout, name) in [(Layout::Tiled, "tiled"), (Layout::Linear, "linear"), (Layout::Morton, "Morton")] {
            if layout == Layout::Linear && tile != 16 {
                continue;
            }
            let r = get(layout, tile);
            let v = row(r);
            writeln!(
                t,
                "| {name} | {order} | {} | {:.3} / {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                r.distinct, v[0], v[1], v[2], v[3], v[4], v[5]
            )
            .unwrap();
        }
    }
    // What the prose around the table reads from it.
    let (tiled, linear, morton) = (get(Layout::Tiled, 16), get(Layout::Linear, 16), get(Layout::Morton, 16));
    let (tiled_raster, morton_raster) = (get(Layout::Tiled, 1), get(Layout::Morton, 1));
    assert!(linear.distinct > tiled.distinct, "linear lines: {} vs {}", linear.distinct, tiled.distinct);
    for (k, (l, t)) in row(linear).iter().zip(row(tiled)).enumerate() {
        assert!(*l > t, "column {k}: linear {l} B/fragment, tiled {t}");
    }
    assert_eq!(morton.distinct, tiled.distinct, "Morton has the tiled layout's lines");
    assert_eq!(morton_raster.distinct, tiled.distinct);
    assert!(bpf(morton, 2, false) <= bpf(tiled, 4, false), "16x16 tiles: Morton 2-way worse than tiled 4-way");
    for (k, (m, t)) in row(morton_raster).iter().zip(row(tiled_raster)).enumerate().skip(2) {
        assert!(*m > t, "raster order, column {k}: Morton {m} B/fragment does not lose to tiled {t}");
    }
    check("cache-layouts", &t);
}

/// `tmu cache` on the default scene: the one-pass set-associative LRU table of section 12,
/// every geometry checked against its own `simulate` run (also split by level parity,
/// which the table does not show).
#[test]
fn cache_assoc_table_is_todays() {
    use cmd_cache::{assoc_pass, assoc_separate_runs, assoc_sizes, ASSOC_WAYS, SIZES_KB};
    let t0 = std::time::Instant::now();
    let scene = tex_scene::Scene::load(repo().join("scenes/default.json")).unwrap();
    let pipe = cmd_cache::render(&scene, Layout::Tiled, 3).unwrap_or_else(|e| panic!("{e:#}"));
    let s = Stream::new(&pipe, Layout::Tiled, 3, 1);
    let aa = assoc_pass(&s, &SIZES_KB, &ASSOC_WAYS, false);
    let rows = assoc_sizes(&s.counts(), &aa, &SIZES_KB, &ASSOC_WAYS);
    let separate = assoc_separate_runs(&s, &aa, &SIZES_KB, &ASSOC_WAYS).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(rows, separate);
    let split = assoc_pass(&s, &SIZES_KB, &ASSOC_WAYS, true);
    let split_rows = assoc_separate_runs(&s, &split, &SIZES_KB, &ASSOC_WAYS).unwrap_or_else(|e| panic!("split: {e:#}"));
    assert_eq!(split_rows, assoc_sizes(&s.counts(), &split, &SIZES_KB, &ASSOC_WAYS));
    let geometries = |rows: &[cmd_cache::AssocRow]| rows.iter().flat_map(|r| &r.misses).flatten().count();
    eprintln!(
        "cache assoc: {} + {} geometries, each equal to simulate, in {:.1?}",
        geometries(&rows),
        geometries(&split_rows),
        t0.elapsed()
    );
    // Each column is a fully associative size where ways = lines (one set).
    let sd = cmd_cache::one_pass(&s);
    for r in &rows {
        for (w, m) in ASSOC_WAYS.iter().zip(&r.misses) {
            if *w == r.lines {
                assert_eq!(*m, Some(sd.misses(r.lines)), "{} KB, one set of {w} ways", r.kb);
            }
        }
    }
    assert_eq!(aa.refs(), s.lines.len() as u64, "simulate's references are the stream's line references");

    let refs = aa.refs() as f64;
    let mut t = String::from("| cache |");
    for w in ASSOC_WAYS {
        write!(t, " {w} way{} |", if w == 1 { "" } else { "s" }).unwrap();
    }
    t.push_str("\n|---|");
    t.push_str(&"---|".repeat(ASSOC_WAYS.len()));
    t.push('\n');
    for r in &rows {
        write!(t, "| {} KB |", r.kb).unwrap();
        for m in &r.misses {
            match m {
                Some(m) => write!(t, " {m} ({:.3}%) |", 100.0 * *m as f64 / refs).unwrap(),
                None => t.push_str(" - |"),
            }
        }
        t.push('\n');
    }
    t.push('\n');
    t.push_str(&wrap(&format!(
        "{} geometries from one pass over {} line references; each equals its own `simulate` run (LRU), and so \
         do the {} geometries of two halves by level parity. A dash: fewer lines than ways.",
        geometries(&rows),
        aa.refs(),
        geometries(&split_rows)
    )));
    check("cache-assoc", &t);
}

/// Section 15.5: the cache on volume traffic (`tmu volume-cache`, its defaults).
#[test]
fn volume_cache_table_is_todays() {
    use tex_cli::cmd_volume::{table, volume_cache, VolumeCacheRow};
    let t0 = std::time::Instant::now();
    let rows = volume_cache(8, 16, &[8, 32, 128], 4).unwrap();
    eprintln!("volume cache: {} cells in {:.1?}", rows.len(), t0.elapsed());
    check("volume-cache", &table(&rows, 8));

    let at = |layout: &str, view: &str, kb: u64| -> &VolumeCacheRow {
        rows.iter().find(|r| r.layout == layout && r.view == view && r.kb == kb).expect("cell in the study")
    };
    let views = ["normal x", "normal y", "normal z", "oblique"];
    let mean = |layout: &str, kb: u64| views.iter().map(|v| at(layout, v, kb).bytes_per_sample()).sum::<f64>() / 4.0;
    let (brick, tiles, big) = ("bricks 4x4x8", "slice tiles 8x8x1", "bricks 8x8x8");
    // What the closing text says, asserted: bricks fill less than slice tiles on every slice
    // but the one the tiles lie in, and more on that one.
    for v in ["normal x", "normal y", "oblique"] {
        assert!(at(brick, v, 32).bytes_per_sample() < at(tiles, v, 32).bytes_per_sample(), "{v}");
    }
    assert!(at(brick, "normal z", 32).bytes_per_sample() > at(tiles, "normal z", 32).bytes_per_sample());
    let worst = |layout: &str| views.iter().map(|v| at(layout, v, 32).bytes_per_sample()).fold(0.0, f64::max);
    let voxel_hits = |layout: &str| views.iter().map(|v| at(layout, v, 32).voxel_hit_rate()).fold(1.0, f64::min);
    check(
        "volume-cache-closing",
        &wrap(&format!(
            "At 32 KB, 4x4x8 bricks (the default 256-byte line) fill {:.1} B per sample averaged over the \
             four slices, against {:.1} B for 2-D slice tiles of the same line size; their worst slice fills \
             {:.1} B, the tiles' {:.1} B (a slice across the tiles uses one row of each). The tiles win only \
             on the slice they lie in ({:.1} B against {:.1} B). Counted per voxel read, as VoxelCache \
             counts (Kanus et al. 2003, over 98% hits with 4^3 bricks), 4x4x8 bricks hit at least {:.2}% \
             and 8x8x8 bricks (1 KB lines) at least {:.2}% on every slice; per line reference, the table's \
             measure, {:.2}% and {:.2}%.",
            mean(brick, 32),
            mean(tiles, 32),
            worst(brick),
            worst(tiles),
            at(tiles, "normal z", 32).bytes_per_sample(),
            at(brick, "normal z", 32).bytes_per_sample(),
            100.0 * voxel_hits(brick),
            100.0 * voxel_hits(big),
            100.0 * views.iter().map(|v| at(brick, v, 32).hit_rate()).fold(1.0, f64::min),
            100.0 * views.iter().map(|v| at(big, v, 32).hit_rate()).fold(1.0, f64::min),
        )),
    );
}
