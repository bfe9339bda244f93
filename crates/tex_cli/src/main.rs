//! `tmu`: a thin front end over the crates. Every failure is one line on stderr naming the
//! file and the problem, and a non-zero exit.

mod cmd_bench;
mod cmd_fidelity;
mod cmd_scene;
mod cmd_targets;
mod cmd_units;

// In the library (src/lib.rs), shared with the tests that render the docs' figures.
use tex_cli::{cmd_cache, cmd_sweep, cmd_tradeoffs, cmd_volume, cmd_widths};

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "tmu", version, about = "Texture-mapping unit: model, reference, vectors, co-simulation")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// The main job: a scene through the reference and the bit-exact units, with images
    /// and an error report (text and JSON) in --out.
    Run {
        scene: PathBuf,
        #[arg(long, default_value = "out/default")]
        out: PathBuf,
        /// Rasterisation order of the cycle model: N x N-pixel screen tiles (0: raster order).
        #[arg(long, default_value_t = 16)]
        tile: u32,
        /// Cycle-model configuration (tex_pipe::PipeConfig as JSON; default: the spec's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Texture layout in memory: tiled (8x8 tiles), morton (Z order) or linear (rows;
        /// its 2x2 footprints collide in the cache banks and take two fetch rounds).
        #[arg(long, default_value = "tiled")]
        layout: String,
        /// Also write a VCD of the cycle model (the whole pipeline's ports and registers,
        /// the plane table written through its port first) over a window of cycles.
        #[arg(long)]
        vcd: Option<PathBuf>,
        /// First cycle of the VCD window.
        #[arg(long, default_value_t = 0)]
        vcd_from: u64,
        /// Cycles in the VCD window.
        #[arg(long, default_value_t = 2000)]
        vcd_cycles: u64,
        /// Render at WxH pixels instead of the scene camera's size (same field of view).
        #[arg(long)]
        size: Option<String>,
    },
    /// The texel cache on volume traffic: MPR slices through a cube volume under the
    /// bricked layout (bricks at each line size) and 2-D slice tiles (ARCHITECTURE.md 15.5).
    VolumeCache {
        /// The cube's side is 2^N voxels (3..=9).
        #[arg(long, default_value_t = 8)]
        log2_side: u32,
        /// Screen tiles of N x N samples (1: raster order).
        #[arg(long, default_value_t = 16)]
        tile: u32,
        /// Cache sizes in KB, comma-separated.
        #[arg(long, default_value = "8,32,128", value_delimiter = ',')]
        kb: Vec<u64>,
        #[arg(long, default_value_t = 4)]
        ways: usize,
        /// JSON rows instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// The f64 reference image of a scene.
    Render {
        scene: PathBuf,
        #[arg(short, long, default_value = "out/reference.png")]
        out: PathBuf,
        /// LOD form of eq. 3: exact (D^2) or z2 (the paper's Z^2); default: the scene's.
        #[arg(long)]
        lod: Option<String>,
        /// Contour form: eq5 (exact) or eq7 (the hardware's shift form).
        #[arg(long, default_value = "eq5")]
        contour: String,
        /// Render at WxH pixels instead of the scene camera's size (same field of view).
        #[arg(long)]
        size: Option<String>,
    },
    /// Make a contour texture (T = clamped signed distance field) from a mask PNG or text.
    Contour {
        /// Text in the built-in 5x7 font.
        #[arg(long)]
        text: Option<String>,
        /// A PNG mask: inside where luma x alpha >= --threshold.
        #[arg(long)]
        mask: Option<PathBuf>,
        #[arg(long, default_value_t = 128)]
        threshold: u8,
        /// Mask pixels per font pixel (text only).
        #[arg(long, default_value_t = 8)]
        scale: u32,
        /// Power-of-two factor from mask resolution to texels.
        #[arg(long, default_value_t = 8)]
        downsample: u32,
        /// Distance (texels) over which T ramps from one half to 0 or 1.
        #[arg(long, default_value_t = 2.0)]
        spread: f64,
        /// RGB fill, as R,G,B.
        #[arg(long, default_value = "255,255,255", value_parser = parse_rgb)]
        fill: [u8; 3],
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Write test vectors ($readmemh stimulus and expected, a compare mask for a unit
    /// with undefined outputs, each also as Xilinx .coe and Intel .mif, and a manifest)
    /// for one unit or all, or check the committed ones regenerate byte for byte.
    Vectors {
        /// Unit name (addr_gen, cache, fetch, trilinear, contour, classify, pipe) or "all".
        #[arg(long, default_value = "all")]
        unit: String,
        #[arg(long, default_value_t = cmd_units::DEFAULT_VECTOR_SEED)]
        seed: u64,
        #[arg(long, default_value_t = cmd_units::DEFAULT_VECTOR_CYCLES)]
        cycles: u64,
        /// Output root; each unit goes to <out>/<unit>/.
        #[arg(long, default_value = "vectors")]
        out: PathBuf,
        /// Compare against the files in <out> instead of writing.
        #[arg(long)]
        check: bool,
        /// The unit's config as a JSON file (its config struct; one unit only).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Lock-step co-simulation of the model against the RTL in Verilator.
    Cosim {
        #[arg(long, default_value = "all")]
        unit: String,
        #[arg(long, default_value_t = 100_000)]
        cycles: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory of the RTL tree to use (default: this repository).
        #[arg(long)]
        rtl_root: Option<PathBuf>,
        /// VCD window written here on a mismatch.
        #[arg(long, default_value = "out/mismatch.vcd")]
        vcd: PathBuf,
        /// JUnit XML report.
        #[arg(long)]
        junit: Option<PathBuf>,
        /// The unit's config as a JSON file (its config struct; one unit only).
        #[arg(long)]
        config: Option<PathBuf>,
        /// X mode of the RTL: zero (everything starts at 0) or unique (whatever reset does
        /// not set starts random).
        #[arg(long, default_value = "zero", value_parser = ["zero", "unique"])]
        x: String,
        /// Seed of the unique X values (default: $TMU_X_SEED, else derived from --seed and
        /// the unit); a failure prints the seed it ran with.
        #[arg(long)]
        x_seed: Option<u32>,
    },
    /// VCD trace of a unit model under random traffic, with the RTL's signal names.
    Trace {
        #[arg(long)]
        unit: String,
        #[arg(long, default_value_t = 200)]
        cycles: u64,
        /// First cycle of the window (the cycles before it run unrecorded).
        #[arg(long, default_value_t = 0)]
        from: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(short, long)]
        out: PathBuf,
        /// The unit's config as a JSON file (its config struct; one unit only).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// The cache issue's hardware targets on scenes (default: every bundled scene): cycle
    /// model throughput at 100-cycle latency against latency 1, fill bytes per fragment.
    Targets {
        scenes: Vec<PathBuf>,
        /// Rasterisation order: N x N-pixel screen tiles (0: raster order).
        #[arg(long, default_value_t = 16)]
        tile: u32,
        /// Compare the table with this golden file (e.g. tests/golden/targets.txt) instead
        /// of printing it; fails naming the first line that differs.
        #[arg(long)]
        check: Option<PathBuf>,
    },
    /// The cycle model over a grid of cache geometries on a scene or a workload set
    /// (`{"workloads": [{"scene": ..., "weight": ...}]}`): throughput, hit rate, misses,
    /// fill bandwidth (timed counterpart of `tmu cache`). `--shard i/n --out F` runs one
    /// deterministic share of the grid for `tmu merge`.
    Sweep {
        #[arg(default_value = "scenes/default.json")]
        scene: PathBuf,
        #[arg(long, default_value_t = 16)]
        tile: u32,
        /// Cache sizes in KB.
        #[arg(long, default_value = "4,8,16,32")]
        sizes: String,
        #[arg(long, default_value = "2,4,8")]
        ways: String,
        /// Replacement policies: lru, fifo, plru.
        #[arg(long, default_value = "lru,fifo,plru")]
        policies: String,
        /// Memory latencies in cycles.
        #[arg(long, default_value = "100")]
        latency: String,
        /// Texture layout: tiled, morton or linear.
        #[arg(long, default_value = "tiled")]
        layout: String,
        /// Tile and line sizes, log2 of the side in texels: 2 (4x4, 64-byte lines), 3 (8x8,
        /// 256), 4 (16x16, 1 KB).
        #[arg(long, default_value = "3")]
        tile_bits: String,
        /// Memory return bandwidths in bytes per cycle: 16, 8, 4, 2, 1.
        #[arg(long, default_value = "16")]
        bandwidth: String,
        /// Run only shard i of n (cells whose index is i modulo n); needs --out.
        #[arg(long)]
        shard: Option<String>,
        /// Write the results as a shard file (JSON) for `tmu merge`.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The table's files (whole grid only).
        #[command(flatten)]
        table: TableOut,
    },
    /// Combine `tmu sweep --shard` result files into one table; refuses missing,
    /// duplicated or mismatched shards, naming them.
    Merge {
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        #[command(flatten)]
        table: TableOut,
    },
    /// Benchmarks: each cycle model against Verilator on the same inputs, through the
    /// co-simulation harness and as a stand-alone -O3 build with a generated C++ main whose
    /// output checksum must equal the model's (ratios), and the functional pipeline's
    /// trilinear samples per second on its reference and fast paths, whose outputs must be
    /// equal (ratio). Medians of --repeats runs.
    Bench {
        #[arg(default_value = "scenes/default.json")]
        scene: PathBuf,
        #[arg(long, default_value_t = 200_000)]
        cycles: usize,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Comma-separated subset of addr_gen, trilinear, contour, pipe, functional.
        #[arg(long, default_value = "addr_gen,trilinear,contour,pipe,functional")]
        units: String,
        /// The functional pipeline also runs on this scene, llvmpipe's bench workload drawn
        /// as a scene, for the like-for-like ratio to Mesa llvmpipe.
        #[arg(long, default_value = "scenes/bench/llvmpipe_plane.json")]
        like_llvmpipe: PathBuf,
    },
    /// Peak memory (RSS) and time of `tmu run` (or render) on a scene at growing frame
    /// sizes, each in its own process: memory flat, time linear in the pixels.
    BenchFrames {
        #[arg(default_value = "scenes/default.json")]
        scene: PathBuf,
        /// Frame sizes, WxH, comma-separated.
        #[arg(long, default_value = "640x480,1280x960,2560x1920,4096x4096,8192x8192,16384x16384")]
        sizes: String,
        /// The command measured: run (the main job) or render (the f64 reference alone).
        #[arg(long, default_value = "run")]
        command: String,
        #[arg(long, default_value_t = 1)]
        repeats: usize,
    },
    /// Texel-cache analysis of a scene: miss rates and fill bandwidth for every fully
    /// associative LRU size in one pass (Mattson), and for every size of every
    /// associativity in one pass (Mattson per set count), optional Dinero IV trace. The
    /// frame is walked in bands: memory is flat in its height (ARCHITECTURE.md 12).
    Cache {
        #[arg(default_value = "scenes/default.json")]
        scene: PathBuf,
        /// Write the texel address stream in Dinero IV din format.
        #[arg(long)]
        din: Option<PathBuf>,
        /// Write the line references the caches count (per fragment its distinct fine
        /// lines ascending, then its distinct coarse lines) in din format, one line address
        /// each: the stream to give another cache simulator for the same miss counts.
        #[arg(long)]
        refs: Option<PathBuf>,
        /// Also run one LRU simulation per size (and one set-associative simulation per
        /// geometry) and report the one-pass speed-ups. A benchmark: it holds the whole
        /// address trace (about 100 bytes a fragment) for the separate runs, where the
        /// tables themselves are measured a band of the frame at a time.
        #[arg(long)]
        compare: bool,
        /// Rasterise in screen tiles of this many pixels a side (1: raster order).
        #[arg(long, default_value_t = 1)]
        tile: u32,
        /// Texture layout in memory: tiled (a line is one tile), morton (Z order; a line is
        /// an aligned square block) or linear (a line is consecutive texels of a row).
        #[arg(long, default_value = "tiled")]
        layout: String,
        /// Tiles and lines of 2^N x 2^N texels: 2 (64-byte lines), 3 (256), 4 (1 KB).
        #[arg(long, default_value_t = 3)]
        tile_bits: u32,
        /// Write cache.svg (miss rate and fill bytes against size, a curve per ways) here.
        #[arg(long)]
        plots: Option<PathBuf>,
        /// Render at WxH pixels instead of the scene camera's size (same field of view).
        #[arg(long)]
        size: Option<String>,
    },
    /// Speed (cell count) against error: divider and log2 precision, exact vs Z^2 LOD,
    /// eq. 7 vs eq. 5.
    Tradeoffs {
        #[arg(default_value = "scenes/default.json")]
        scene: PathBuf,
        /// Skip the Yosys cell counts (fast).
        #[arg(long)]
        no_cells: bool,
        /// Print only the first table, in Markdown (as in docs/ARCHITECTURE.md section 11).
        #[arg(long)]
        markdown: bool,
        /// Also time each fidelity level on the scene (f64 reference, functional path,
        /// cycle model, RTL in Verilator -O3 with a C++ main), beside its error.
        #[arg(long)]
        speed: bool,
        /// Timed runs of each fidelity level (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Write an SVG of error against cells (needs the cell counts).
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Colour error (RGB max, as tmu run reports it) of the functional pipeline on scenes
    /// at every combination of weight, LOD-fraction and guard bits, and with --cells their
    /// Yosys cells: the study behind the default widths (docs/ARCHITECTURE.md section 9).
    Widths {
        /// Scenes (default: every bundled scene but the scenes of objects).
        scenes: Vec<PathBuf>,
        /// Weight (alpha, beta) bits to try, comma-separated.
        #[arg(long, default_value = "8,9,10")]
        weights: String,
        /// LOD fraction (gamma) bits to try.
        #[arg(long, default_value = "8,10")]
        lod_frac: String,
        /// Guard bits to try.
        #[arg(long, default_value = "4")]
        guard: String,
        /// Also synthesise tex_addr_gen, tex_trilinear and tex_contour at each combination
        /// (Yosys; minutes a combination).
        #[arg(long)]
        cells: bool,
    },
    /// Regenerate the ROMs (rtl/tex_addr_gen_*_rom.v, rtl/tex_mapping_rom.v) from the models.
    RtlTables {
        #[arg(long, default_value = "rtl")]
        out: PathBuf,
        /// Compare instead of writing.
        #[arg(long)]
        check: bool,
    },
    /// Fixed-point error of an arithmetic unit against f64, and the guard-bit sweep.
    Error {
        #[arg(long, default_value_t = 1_000_000)]
        samples: u64,
        #[arg(long, default_value_t = 0x5eed)]
        seed: u64,
    },
}

fn main() {
    // A closed stdout (`tmu ... | head`) ends the program quietly, as for any Unix tool,
    // instead of a panic on the next print: restore the default SIGPIPE action.
    // SAFETY: called first in main, before any thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let r = match cli.cmd {
        Cmd::Run { scene, out, tile, config, layout, vcd, vcd_from, vcd_cycles, size } => {
            let vcd = vcd.map(|p| (p, vcd_from, vcd_cycles));
            cmd_scene::run_cmd(&scene, &out, tile, config.as_deref(), &layout, vcd, size.as_deref())
        }
        Cmd::Render { scene, out, lod, contour, size } => {
            cmd_scene::render(&scene, &out, lod.as_deref(), &contour, size.as_deref())
        }
        Cmd::Contour { text, mask, threshold, scale, downsample, spread, fill, out } => {
            cmd_scene::contour(text, mask.as_deref(), threshold, scale, downsample, spread, fill, &out)
        }
        Cmd::Vectors { unit, seed, cycles, out, check, config } => {
            cmd_units::vectors(&unit, seed, cycles, &out, check, config.as_deref())
        }
        Cmd::Cosim { unit, cycles, seed, rtl_root, vcd, junit, config, x, x_seed } => {
            cmd_units::cosim(&unit, cycles, seed, rtl_root, &vcd, junit.as_deref(), config.as_deref(), &x, x_seed)
        }
        Cmd::Trace { unit, cycles, from, seed, out, config } => {
            cmd_units::trace(&unit, cycles, from, seed, &out, config.as_deref())
        }
        Cmd::Targets { scenes, tile, check } => cmd_targets::targets(&scenes, tile, check.as_deref()),
        Cmd::Sweep {
            scene,
            tile,
            sizes,
            ways,
            policies,
            latency,
            layout,
            tile_bits,
            bandwidth,
            shard,
            out,
            table: TableOut { csv, json, plots },
        } => {
            let args = cmd_sweep::SweepArgs { tile, sizes, ways, policies, latency, layout, tile_bits, bandwidth };
            cmd_sweep::sweep(&scene, &args, shard.as_deref(), &cmd_sweep::Outputs { out, csv, json, plots })
        }
        Cmd::Merge { shards, table: TableOut { csv, json, plots } } => {
            cmd_sweep::merge(&shards, &cmd_sweep::Outputs { out: None, csv, json, plots })
        }
        Cmd::Bench { scene, cycles, repeats, units, like_llvmpipe } => {
            cmd_bench::bench(&scene, &like_llvmpipe, cycles, repeats, &units)
        }
        Cmd::BenchFrames { scene, sizes, command, repeats } => {
            cmd_bench::frames(&scene, &sizes, &command, repeats).map(|_| ())
        }
        Cmd::Cache { scene, din, refs, compare, tile, layout, tile_bits, plots, size } => {
            cmd_scene::load_sized(&scene, size.as_deref()).and_then(|s| {
                let (din, refs, plots) = (din.as_deref(), refs.as_deref(), plots.as_deref());
                cmd_cache::cache(&scene, &s, din, refs, compare, tile, &layout, tile_bits, plots)
            })
        }
        Cmd::VolumeCache { log2_side, tile, kb, ways, json } => cmd_volume::run(log2_side, tile, &kb, ways, json),
        Cmd::Tradeoffs { scene, no_cells, markdown, speed, repeats, svg } => {
            if speed && tex_scene::Scene::load(&scene).is_ok_and(|s| s.objects.is_some()) {
                Err(anyhow::anyhow!(
                    "{}: --speed takes a scene of planes (the objects' table times its own routes)",
                    scene.display()
                ))
            } else {
                cmd_tradeoffs::tradeoffs(&scene, !no_cells, markdown, svg.as_deref()).and_then(|row| match row {
                    Some(row) if speed => cmd_fidelity::fidelity(&scene, repeats, &row),
                    _ => Ok(()),
                })
            }
        }
        Cmd::Widths { scenes, weights, lod_frac, guard, cells } => {
            cmd_widths::widths(&scenes, &weights, &lod_frac, &guard, cells)
        }
        Cmd::RtlTables { out, check } => cmd_units::rtl_tables(&out, check),
        Cmd::Error { samples, seed } => cmd_units::error(samples, seed),
    };
    if let Err(e) = r {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("tmu: error: {msg}");
        std::process::exit(1);
    }
}

/// Where `tmu sweep` and `tmu merge` write the table.
#[derive(clap::Args)]
struct TableOut {
    /// Write the table as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the table as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write SVG plots into this folder: cache.svg, throughput.svg.
    #[arg(long)]
    plots: Option<PathBuf>,
}

fn parse_rgb(s: &str) -> Result<[u8; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("'{s}': expected R,G,B"));
    }
    let mut out = [0u8; 3];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| format!("'{p}' is not a value 0..255"))?;
    }
    Ok(out)
}
