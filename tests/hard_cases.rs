//! Hard cases for the fixed-point pipeline (issue 3): every scene in `scenes/hard/` through
//! the f64 reference and the bit-exact pipeline (address generator -> texel memory ->
//! trilinear ALU -> contour unit).
//!
//! For every scene: no NaN or infinity in the reference, every pipeline channel <= 255,
//! every generated address inside the texel memory, inside the region of its own level of
//! its own plane's texture and on a real texel (not tile padding), the metrics finite.
//! Then per scene the issue-3 targets where they are met, and where they are missed a
//! documented bound a little above the measured value (the targets themselves are never
//! loosened; each miss says by how much and why).
//!
//! Targets (issue 3): texture coordinate <= 2^-8 texel at the selected level, LOD <= 2^-6
//! levels, colour (worst of R, G, B per fragment) max <= 1 LSB and mean <= 0.3 LSB.
//!
//! `scenes/hard/gen_scenes.py` writes the scenes; each plane's `name` says what it tests.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use tex_addr_gen::driver::level_layout;
use tex_addr_gen::{AddrOut, PlaneState};
use tex_func::pipeline::{self, PipeConfig, PipeImage};
use tex_ref::{ContourForm, RefImage, RefOptions};
use tex_scene::{LoadedScene, Scene};

const COORD_TARGET: f64 = 1.0 / 256.0;
const LOD_TARGET: f64 = 1.0 / 64.0;
const COLOUR_MAX_TARGET: f64 = 1.0;
const COLOUR_MEAN_TARGET: f64 = 0.3;

fn hard_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/hard")
}

fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(hard_dir())
        .expect("scenes/hard exists")
        .map(|e| e.expect("readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

fn file_name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

/// Scenes the pipeline is known to reject, with a piece of the expected error. A strict
/// expected failure: once the pipeline renders the scene the test says so, and the entry
/// goes. (Empty: the driver once refused edge-on planes; see
/// [`edge_on_plane_does_not_stop_the_pipeline`].)
const KNOWN_PIPELINE_FAILURES: &[(&str, &str)] = &[];

struct Run {
    scene: LoadedScene,
    reference: RefImage,
    pipe: PipeImage,
    cfg: PipeConfig,
}

fn load(path: &Path) -> LoadedScene {
    Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn reference_of(scene: &LoadedScene) -> RefImage {
    tex_ref::render(scene, &RefOptions { contour: ContourForm::Eq5, lod_mode: None })
}

fn run(path: &Path) -> Result<Run, String> {
    let scene = load(path);
    let reference = reference_of(&scene);
    let cfg = PipeConfig::default();
    let pipe = pipeline::render(&scene, &cfg)?;
    Ok(Run { scene, reference, pipe, cfg })
}

fn run_ok(name: &str) -> Run {
    let p = hard_dir().join(name);
    run(&p).unwrap_or_else(|e| panic!("{name}: pipeline: {e}"))
}

/// The metrics of one run (colour: worst of R, G, B; T separately).
#[derive(Debug, Default)]
struct Metrics {
    fragments: usize,
    coord_max: f64,
    coord_mean: f64,
    lod_max: f64,
    lod_mean: f64,
    rgb_max: f64,
    rgb_mean: f64,
    t_max: f64,
    psnr: f64,
}

fn metrics(r: &Run) -> Metrics {
    let c = pipeline::coord_report(&r.cfg, &r.reference, &r.pipe);
    let e = tex_func::error_report_of(&r.reference, &r.pipe.rgbt, &r.pipe.pixels);
    Metrics {
        fragments: e.fragments,
        coord_max: c.coord_max_texels,
        coord_mean: c.coord_mean_texels,
        lod_max: c.lod_max_levels,
        lod_mean: c.lod_mean_levels,
        rgb_max: e.rgb_max_lsb,
        rgb_mean: e.rgb_mean_lsb,
        t_max: e.max_lsb[3],
        psnr: e.image_psnr_db.unwrap_or(f64::INFINITY),
    }
}

/// End (exclusive) of every level's region of a plane's texture, from the driver's own
/// layout function and the plane's level 0 base.
fn level_ends(s: &PlaneState) -> Vec<(u32, u32)> {
    let (bases, used) = level_layout(&Default::default(), s.log2_w, s.log2_h, s.layout, s.level_base[0] as u64);
    let last = s.last_level() as usize;
    assert_eq!(&bases[..=last], &s.level_base[..=last], "level_base as programmed = level_layout");
    (0..=last)
        .map(|l| {
            let end = if l < last { bases[l + 1] as u64 } else { s.level_base[0] as u64 + used };
            (bases[l], end as u32)
        })
        .collect()
}

/// Addresses of the real texels of every level of a plane's texture (the rest of a
/// level's region is tile padding).
fn real_texels(cfg: &PipeConfig, s: &PlaneState) -> std::collections::HashSet<u32> {
    let mut set = std::collections::HashSet::new();
    for l in 0..=s.last_level() {
        let (w, h) = (1u32 << s.log2_w.saturating_sub(l), 1u32 << s.log2_h.saturating_sub(l));
        for y in 0..h {
            for x in 0..w {
                set.insert(tex_addr_gen::texel_address(&cfg.addr, s, l, x, y));
            }
        }
    }
    set
}

/// One address generator output is in range for its plane: levels within the pyramid,
/// each of the eight addresses inside the memory, inside its level's region, on a real
/// texel. Returns the first violation.
fn check_addr(
    a: &AddrOut,
    s: &PlaneState,
    ends: &[(u32, u32)],
    real: &std::collections::HashSet<u32>,
    mem: usize,
) -> Result<(), String> {
    let last = s.last_level();
    if a.fine > last || a.coarse > last || a.coarse < a.fine {
        return Err(format!("levels fine {} coarse {} (last {last})", a.fine, a.coarse));
    }
    for (k, &addr) in a.addr.iter().enumerate() {
        let l = if k < 4 { a.fine } else { a.coarse };
        let (lo, hi) = ends[l as usize];
        if addr as usize >= mem {
            return Err(format!("address {k} = {addr} outside the memory ({mem} texels)"));
        }
        if !(lo..hi).contains(&addr) {
            return Err(format!("address {k} = {addr} outside level {l}'s region [{lo}, {hi})"));
        }
        if !real.contains(&addr) {
            return Err(format!("address {k} = {addr} of level {l} is tile padding, not a texel"));
        }
    }
    Ok(())
}

/// The checks every scene must pass, whatever its precision.
fn check_invariants(name: &str, r: &Run) {
    let (reference, pipe) = (&r.reference, &r.pipe);
    for (k, s) in reference.samples.iter().enumerate() {
        let f = &reference.fragments[k];
        let vals = [s.u, s.v, s.w, s.lod, s.gamma, s.alpha_f, s.beta_f, s.alpha_c, s.beta_c];
        assert!(
            s.rgbt.iter().chain(&s.filtered).chain(&vals).all(|x| x.is_finite()),
            "{name}: fragment {k} ({}, {}) plane {}: reference not finite: {s:?}",
            f.x,
            f.y,
            f.plane
        );
    }
    assert_eq!(pipe.fragments, reference.fragments, "{name}: the pipeline shades the reference's fragments");
    assert_eq!(pipe.rgbt.len(), reference.samples.len());
    assert_eq!(pipe.addr.len(), reference.samples.len());
    for (k, c) in pipe.rgbt.iter().enumerate() {
        assert!(c.iter().all(|&x| x <= 255), "{name}: fragment {k}: channel above 255: {c:?}");
    }
    let mem = pipe.programmed.memory.len();
    let mut per_plane = HashMap::new();
    for (k, (f, a)) in pipe.fragments.iter().zip(&pipe.addr).enumerate() {
        let s = &pipe.programmed.planes[f.plane as usize].state;
        let (ends, real) = per_plane.entry(f.plane).or_insert_with(|| (level_ends(s), real_texels(&r.cfg, s)));
        if let Err(e) = check_addr(a, s, ends, real, mem) {
            panic!("{name}: fragment {k} pixel ({}, {}) plane {}: {e}", f.x, f.y, f.plane);
        }
    }
    let m = metrics(r);
    for (what, v) in [
        ("coord max", m.coord_max),
        ("coord mean", m.coord_mean),
        ("lod max", m.lod_max),
        ("lod mean", m.lod_mean),
        ("rgb max", m.rgb_max),
        ("rgb mean", m.rgb_mean),
        ("T max", m.t_max),
    ] {
        assert!(v.is_finite() && v >= 0.0, "{name}: {what} = {v}");
    }
    // PSNR is +inf exactly when the composed 8-bit images are identical.
    assert!(m.psnr > 0.0 && !m.psnr.is_nan(), "{name}: PSNR {}", m.psnr);
    if m.psnr.is_infinite() {
        assert_eq!(r.reference.to_rgba8(), tex_scene::quantize(&r.pipe.pixels), "{name}: PSNR inf but images differ");
    }
}

#[test]
fn every_hard_scene_loads_renders_and_stays_in_range() {
    let files = scene_files();
    assert!(files.len() >= 12, "scenes/hard/ holds the hard cases: {files:?}");
    let mut table = String::from(
        "| scene | fragments | coord max / mean (texel) | LOD max / mean (levels) | RGB max / mean (LSB) | T max | PSNR dB |\n|---|---|---|---|---|---|---|\n",
    );
    for path in &files {
        let name = file_name(path);
        let scene = load(path);
        assert!(!scene.scene.planes.is_empty(), "{name}: no planes");
        for (k, p) in scene.scene.planes.iter().enumerate() {
            assert!(!p.name.trim().is_empty(), "{name}: planes[{k}] has no name saying what it tests");
        }
        let known = KNOWN_PIPELINE_FAILURES.iter().find(|(n, _)| *n == name);
        match (run(path), known) {
            (Ok(r), None) => {
                check_invariants(&name, &r);
                let m = metrics(&r);
                println!("{name}: {m:?}");
                table.push_str(&table_row(&name, &m));
            }
            (Err(e), Some((_, expect))) => {
                assert!(e.contains(expect), "{name}: known failure, but a different error: {e}");
                // The reference side of the scene still has to be sound.
                let reference = reference_of(&scene);
                for s in &reference.samples {
                    assert!(s.rgbt.iter().all(|x| x.is_finite()), "{name}: reference not finite");
                }
            }
            (Ok(_), Some(_)) => {
                panic!("{name}: listed in KNOWN_PIPELINE_FAILURES but now renders: remove it")
            }
            (Err(e), None) => panic!("{name}: pipeline: {e}"),
        }
    }
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "hard-cases", &table);
}

/// One row of the docs' hard-case table (`docs/ARCHITECTURE.md`, block `hard-cases`).
fn table_row(name: &str, m: &Metrics) -> String {
    let psnr = if m.psnr.is_infinite() { "identical".to_string() } else { format!("{:.2}", m.psnr) };
    format!(
        "| {} | {} | {:.5} / {:.5} | {:.5} / {:.5} | {:.3} / {:.3} | {:.1} | {psnr} |\n",
        name.trim_end_matches(".json"),
        m.fragments,
        m.coord_max,
        m.coord_mean,
        m.lod_max,
        m.lod_mean,
        m.rgb_max,
        m.rgb_mean,
        m.t_max
    )
}

/// Addresses stay in range for every pixel of the screen and every plane, fragment or
/// not (the hardware sees whatever the rasteriser sends; W <= 0 off the plane must
/// still give a defined, in-range result).
#[test]
fn addresses_in_range_for_every_pixel_of_every_plane() {
    for path in scene_files() {
        let name = file_name(&path);
        let scene = load(&path);
        let cfg = PipeConfig::default();
        let Ok(prog) = tex_addr_gen::driver::program_scene(&cfg.addr, &scene, cfg.layout) else {
            assert!(KNOWN_PIPELINE_FAILURES.iter().any(|(n, _)| *n == name), "{name}: driver failed");
            continue;
        };
        let mem = prog.memory.len();
        for (p, dp) in prog.planes.iter().enumerate() {
            let s = &dp.state;
            let (ends, real) = (level_ends(s), real_texels(&cfg, s));
            for y in 0..scene.height() {
                for x in 0..scene.width() {
                    let a = tex_addr_gen::addr_gen(&cfg.addr, s, x, y);
                    if let Err(e) = check_addr(&a, s, &ends, &real, mem) {
                        panic!("{name}: plane {p} pixel ({x}, {y}): {e}");
                    }
                }
            }
        }
    }
}

/// A measured figure against its limit: the issue-3 target itself, or for a documented
/// miss a bound a little above the measured value (the comment at the call says which).
fn within(name: &str, what: &str, v: f64, limit: f64) {
    assert!(v <= limit, "{name}: {what} = {v:.6} over {limit:.6}");
}

/// Today's measured figures of every hard case (`cargo test -p tex_tests --test hard_cases
/// every_hard -- --nocapture` prints them): coordinate max and mean (texel), LOD max and
/// mean (levels), RGB max and mean (LSB, the one colour metric), T max (codes). Each is a
/// bound with the margin of [`limit`]: a regression fails, an improvement is written here.
const MEASURED: &[(&str, [f64; 7])] = &[
    ("behind_and_edge_on", [0.00098, 0.000641, 0.003094, 0.000911, 0.691281, 0.121074, 0.0]),
    ("behind_camera", [0.00098, 0.000641, 0.003094, 0.000911, 0.691281, 0.121074, 0.0]),
    ("contour_x1000", [0.000879, 0.000684, 0.000977, 0.000977, 0.0, 0.0, 92.3448]),
    ("contour_x1e6", [0.000412, 0.000291, 0.000977, 0.000977, 0.0, 0.0, 128.0]),
    ("far_origin", [0.000781, 0.000558, 0.002059, 0.000958, 0.727691, 0.144412, 0.0]),
    ("far_origin_clamp", [0.177734, 0.177734, 0.002059, 0.000958, 0.641628, 0.342304, 0.0]),
    ("fov_1", [0.000968, 0.000641, 0.002505, 0.001316, 0.623216, 0.007606, 0.0]),
    ("fov_179", [0.000958, 0.000474, 0.002812, 0.001063, 0.507928, 0.013024, 0.0]),
    ("grazing_89", [0.000976, 0.000646, 0.002754, 0.000783, 0.723097, 0.111658, 0.0]),
    ("grazing_89_9", [0.000976, 0.000625, 0.003164, 0.000935, 0.742616, 0.22389, 0.0]),
    ("horizon", [0.009548, 0.000736, 0.002604, 0.000743, 0.740655, 0.086773, 0.0]),
    ("horizon_z2", [0.009548, 0.000731, 0.001652, 0.000674, 0.70767, 0.084231, 0.0]),
    ("lod_bias_minus20", [0.003718, 0.000671, 0.002989, 0.000873, 0.668874, 0.031491, 0.0]),
    ("lod_bias_plus20", [0.000976, 0.00065, 0.002989, 0.000873, 0.0, 0.0, 0.0]),
    ("texel_centres", [0.0, 0.0, 0.000977, 0.000977, 0.0, 0.0, 0.0]),
    ("texel_centres_lod0", [0.0, 0.0, 0.000977, 0.000977, 0.0, 0.0, 0.0]),
    ("texel_edges", [0.0, 0.0, 0.000977, 0.000977, 0.5, 0.25, 0.5]),
    ("tiny_textures", [0.000978, 0.000546, 0.003701, 0.001241, 0.808952, 0.078314, 0.763048]),
];

const FIGURES: [&str; 7] = ["coordinate max", "coordinate mean", "LOD max", "LOD mean", "RGB max", "RGB mean", "T max"];

/// The bound on a figure measured as `m`: 1% above it, plus a floor that only matters
/// for figures at or near zero (1e-5 texel or level; 0.002 LSB of colour; 0.1 code of T).
fn limit(figure: usize, m: f64) -> f64 {
    let floor = match figure {
        0..=3 => 1e-5,
        4 | 5 => 0.002,
        _ => 0.1,
    };
    m * 1.01 + floor
}

/// Every hard case holds every figure it measures today (within [`limit`]), the targets
/// that it meets and the misses alike: a loss of precision anywhere in the pipeline
/// (a smaller log2 table, a narrower divider, a weight bit) fails here.
#[test]
fn every_hard_scene_holds_its_measured_figures() {
    let names: Vec<String> = scene_files().iter().map(|p| file_name(p).trim_end_matches(".json").to_string()).collect();
    let listed: Vec<&str> = MEASURED.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, listed, "MEASURED lists every scene of scenes/hard/, in order");
    let mut over = Vec::new();
    for (name, measured) in MEASURED {
        let m = metrics(&run_ok(&format!("{name}.json")));
        let now = [m.coord_max, m.coord_mean, m.lod_max, m.lod_mean, m.rgb_max, m.rgb_mean, m.t_max];
        eprintln!("    (\"{name}\", [{}]),", now.map(|v| format!("{v:.6}")).join(", "));
        for (k, (&v, &was)) in now.iter().zip(measured).enumerate() {
            if v > limit(k, was) {
                over.push(format!("{name}: {} = {v:.6}, over {:.6} (measured {was})", FIGURES[k], limit(k, was)));
            }
        }
    }
    assert!(over.is_empty(), "figures got worse:\n{}", over.join("\n"));
}

/// A documented miss of a target: strict, so that the day it is met the test says so and
/// the miss's explanation (here and in the docs) goes. Its bound is in [`MEASURED`].
fn misses(name: &str, what: &str, v: f64, target: f64) {
    assert!(v > target, "{name}: {what} = {v:.6} now meets its target {target}: drop the documented miss");
}

fn meets_all_targets(name: &str) -> Metrics {
    let r = run_ok(name);
    let m = metrics(&r);
    within(name, "coordinate max (texels)", m.coord_max, COORD_TARGET);
    within(name, "LOD max (levels)", m.lod_max, LOD_TARGET);
    within(name, "RGB max (LSB)", m.rgb_max, COLOUR_MAX_TARGET);
    within(name, "RGB mean (LSB)", m.rgb_mean, COLOUR_MEAN_TARGET);
    m
}

#[test]
fn grazing_89() {
    // All targets met since the 10-bit log2 table (RGB max was 1.078 with the 8-bit one);
    // the measured figures are in MEASURED.
    let _ = meets_all_targets("grazing_89.json");
}

#[test]
fn grazing_89_9() {
    let m = meets_all_targets("grazing_89_9.json");
    assert!(m.fragments > 1000, "the sliver has fragments: {}", m.fragments);
}

/// Per-plane breakdown of every scene, and the worst colour fragment of each plane, for
/// the analysis of the misses: `cargo test -p tex_tests --test hard_cases -- --ignored
/// --nocapture per_plane_breakdown`.
#[test]
#[ignore = "diagnostic print-out"]
fn per_plane_breakdown() {
    for path in scene_files() {
        let name = file_name(&path);
        let Ok(r) = run(&path) else { continue };
        let wscale = (1u64 << r.cfg.addr.weight_bits) as f64;
        let lscale = (1u64 << r.cfg.addr.lod_frac_bits) as f64;
        println!("== {name}");
        for p in 0..r.scene.scene.planes.len() {
            let (mut n, mut cmax, mut lmax, mut emax, mut esum, mut worst) = (0, 0.0f64, 0.0f64, 0.0f64, 0.0, None);
            for (k, (f, s)) in r.reference.fragments.iter().zip(&r.reference.samples).enumerate() {
                if f.plane as usize != p {
                    continue;
                }
                let (a, pr) = (&r.pipe.addr[k], &r.pipe.probes[k]);
                let dp = &r.pipe.programmed.planes[p];
                let l = 2f64.powi(a.fine as i32);
                let eu = (pr.val_u as f64 / wscale - ((s.u - dp.u_shift) / l - 0.5)).abs();
                let ev = (pr.val_v as f64 / wscale - ((s.v - dp.v_shift) / l - 0.5)).abs();
                let el = (pr.lod_raw as f64 / lscale - s.lod).abs();
                let e = (0..3).map(|c| (r.pipe.rgbt[k][c] as f64 - s.rgbt[c]).abs()).fold(0.0, f64::max);
                n += 1;
                cmax = cmax.max(eu.max(ev));
                lmax = lmax.max(el);
                esum += e;
                if e > emax {
                    emax = e;
                    worst = Some(k);
                }
            }
            println!(
                "  plane {p}: {n} fragments, coord max {cmax:.5}, LOD max {lmax:.5}, RGB max {emax:.3} mean {:.4}  [{}]",
                esum / n.max(1) as f64,
                r.scene.scene.planes[p].name
            );
            if let Some(k) = worst {
                let (s, a, f) = (&r.reference.samples[k], &r.pipe.addr[k], &r.reference.fragments[k]);
                println!(
                    "    worst at ({}, {}): ref rgbt {:.3?} pipe {:?}; ref lod {:.5} fine {} gamma {:.5} alpha {:.5} beta {:.5} | pipe lod_raw {} fine {} gamma {} alpha {} beta {} alpha_c {} beta_c {}; texels f {:?} c {:?}",
                    f.x, f.y, s.rgbt, r.pipe.rgbt[k], s.lod, s.fine, s.gamma, s.alpha_f, s.beta_f,
                    r.pipe.probes[k].lod_raw, a.fine, a.gamma, a.alpha_f, a.beta_f, a.alpha_c, a.beta_c, s.texels[0], s.texels[1]
                );
            }
        }
    }
}

/// Per-fragment coordinate error at the selected (fine) level, as
/// `tex_func::pipeline::coord_report` computes it.
fn coord_errors(r: &Run) -> Vec<f64> {
    let wscale = (1u64 << r.cfg.addr.weight_bits) as f64;
    r.reference
        .fragments
        .iter()
        .zip(&r.reference.samples)
        .zip(r.pipe.addr.iter().zip(&r.pipe.probes))
        .map(|((f, s), (a, pr))| {
            let dp = &r.pipe.programmed.planes[f.plane as usize];
            let l = 2f64.powi(a.fine as i32);
            let eu = (pr.val_u as f64 / wscale - ((s.u - dp.u_shift) / l - 0.5)).abs();
            let ev = (pr.val_v as f64 / wscale - ((s.v - dp.v_shift) / l - 0.5)).abs();
            eu.max(ev)
        })
        .collect()
}

/// T (contour coverage) error per fragment, codes. Colour (RGB) error comes from
/// `tex_func::error_report_of` only, the one definition.
fn t_errors(r: &Run) -> Vec<f64> {
    r.reference.samples.iter().zip(&r.pipe.rgbt).map(|(s, p)| (p[3] as f64 - s.rgbt[3]).abs()).collect()
}

fn texel(scene: &LoadedScene, plane: usize, level: usize, x: u32, y: u32) -> [u8; 4] {
    let t = &scene.pyramid_of(plane).levels[level];
    t.texels[(y * t.width + x) as usize]
}

/// The coordinate misses at the horizon are all on fragments whose fine level is the
/// clamped last level, a 1x1 level of this 256x256 texture: any coordinate reads the same
/// texel there, so the miss cannot change a colour. Below the last level the target holds.
fn horizon_coordinate_misses_are_on_the_1x1_level(name: &str, r: &Run) {
    let errs = coord_errors(r);
    let mut over = 0;
    for (k, e) in errs.iter().enumerate() {
        let (f, a) = (&r.pipe.fragments[k], &r.pipe.addr[k]);
        let s = &r.pipe.programmed.planes[f.plane as usize].state;
        if *e > COORD_TARGET {
            over += 1;
            assert_eq!(a.fine, s.last_level(), "{name}: ({}, {}) misses {e:.5} below the last level", f.x, f.y);
            assert_eq!(s.log2_w.max(s.log2_h), s.last_level());
            assert_eq!((s.log2_w.saturating_sub(a.fine), s.log2_h.saturating_sub(a.fine)), (0, 0), "1x1 level");
            assert_eq!(f.y, 96, "{name}: only the row next to the horizon");
        }
    }
    assert_eq!(over, 256, "{name}: the misses are exactly the 256 pixels of row 96");
}

#[test]
fn horizon_exact_lod() {
    let name = "horizon.json";
    let r = run_ok(name);
    let m = metrics(&r);
    // Met (figures in MEASURED): LOD max (exact form: 2 x LOG2(W), one LOG2 of the D^2
    // sum and the rounding of lod_k, each LOG2 within about a code), RGB mean.
    within(name, "LOD max", m.lod_max, LOD_TARGET);
    within(name, "RGB mean", m.rgb_mean, COLOUR_MEAN_TARGET);
    // MISS: coordinates, on row 96, z = 9e5, W = 1.8e-4. The W form is scaled by 2^S_W
    // with S_W = 30, capped by COEF_BITS (the W step per pixel is ~1), so W there is an
    // integer of only 198376 ~ 2^17.6 units: its rounding (relative 2.1e-7) plus the
    // reciprocal (4.6e-8) times |v| = 1.44e7 / 2^8 = 5.6e4 texels at level 8. Invisible:
    // that level is 1x1 (see the helper).
    misses(name, "coordinate max", m.coord_max, COORD_TARGET);
    horizon_coordinate_misses_are_on_the_1x1_level(name, &r);
    // Met since W 9, L 10: RGB max (1.197 at W 8, L 8, at LOD 3.62: gamma off by the LOD
    // error times the 100-code contrast between levels 3 and 4, plus the weights' rounding).
    within(name, "RGB max", m.rgb_max, COLOUR_MAX_TARGET);
}

#[test]
fn horizon_z2_lod() {
    let name = "horizon_z2.json";
    let r = run_ok(name);
    let m = metrics(&r);
    // Met: LOD (Z^2 form: 2 x LOG2(W) + lod_k rounding), RGB max and mean.
    within(name, "LOD max", m.lod_max, LOD_TARGET);
    within(name, "RGB max", m.rgb_max, COLOUR_MAX_TARGET);
    within(name, "RGB mean", m.rgb_mean, COLOUR_MEAN_TARGET);
    // MISS: coordinates, as horizon.json (the LOD form does not change u, v).
    misses(name, "coordinate max", m.coord_max, COORD_TARGET);
    horizon_coordinate_misses_are_on_the_1x1_level(name, &r);
}

#[test]
fn far_origin() {
    let name = "far_origin.json";
    let r = run_ok(name);
    let m = metrics(&r);
    // The driver re-anchors repeat and mirror planes by whole periods, so the pipeline
    // divides small coordinates: that is why the far origin costs nothing.
    for (p, dp) in r.pipe.programmed.planes.iter().enumerate() {
        assert!(dp.u_shift.abs() >= 2.5e6, "{name}: plane {p} not re-anchored in u: {}", dp.u_shift);
    }
    // Met: coordinates, LOD, RGB max and mean. RGB max missed at W 8, L 8 (1.153): the
    // labelled grid's 1-texel lines differ from their level-1 average by up to 130 codes,
    // so gamma's and the LOD's 2^-8 steps moved the colour; 2^-10 brings it to 0.728.
    within(name, "coordinate max", m.coord_max, COORD_TARGET);
    within(name, "LOD max", m.lod_max, LOD_TARGET);
    within(name, "RGB max", m.rgb_max, COLOUR_MAX_TARGET);
    within(name, "RGB mean", m.rgb_mean, COLOUR_MEAN_TARGET);
}

#[test]
fn far_origin_clamp() {
    let name = "far_origin_clamp.json";
    let r = run_ok(name);
    let m = metrics(&r);
    let dp = &r.pipe.programmed.planes[0];
    assert_eq!((dp.u_shift, dp.v_shift), (0.0, 0.0), "clamp has no period: no re-anchoring");
    // Met: LOD. RGB max too (since the 10-bit log2 table).
    within(name, "RGB max", m.rgb_max, COLOUR_MAX_TARGET);
    within(name, "LOD max", m.lod_max, LOD_TARGET);
    // MISS: coordinates, 46/256 texel, the same on every fragment (W is constant on a
    // fronto-parallel plane): relative error 7.0e-8 of the block-floating-point division
    // (24-bit reciprocal after one Newton step, truncated) times |u| = 2.56e6 texels, not
    // re-anchored because clamp has no period.
    misses(name, "coordinate max", m.coord_max, COORD_TARGET);
    // The miss is invisible: u < -2.5e6 clamps to column 0 on every level, in the pipeline
    // as in the reference.
    for (k, (f, a)) in r.pipe.fragments.iter().zip(&r.pipe.addr).enumerate() {
        let s = &r.pipe.programmed.planes[f.plane as usize].state;
        for (j, &addr) in a.addr.iter().enumerate() {
            let l = if j < 4 { a.fine } else { a.coarse };
            let hv = 1u32 << s.log2_h.saturating_sub(l);
            let col0 = (0..hv).any(|y| tex_addr_gen::texel_address(&r.cfg.addr, s, l, 0, y) == addr);
            assert!(col0, "{name}: fragment {k} address {j} not in column 0 of level {l}");
        }
        assert!(r.reference.samples[k].quad_f.iter().all(|q| q[0] == 0));
    }
    // MISS: RGB mean: every fragment samples column 0, the grid line (20, 20, 80), whose
    // level-1 average (110, 110, 120) differs by 90 codes, so the LOD error shows on every
    // fragment through gamma, in R and G (90 codes of level contrast; B has 40), plus the
    // ALU rounding.
    misses(name, "RGB mean", m.rgb_mean, COLOUR_MEAN_TARGET);
}

#[test]
fn tiny_textures() {
    let name = "tiny_textures.json";
    let r = run_ok(name);
    let m = metrics(&r);
    // Met: coordinates, LOD (exact form), RGB max and mean. RGB max missed at W 8, L 8
    // (1.150), on the 64x1 one-texel checker (0 / 255) seen receding: near LOD 0.8 the fine
    // level and level 1 differ by about 120 codes, so the LOD error moved gamma by that
    // contrast, plus the weight rounding on a 255-code edge; 0.809 at W 9, L 10.
    within(name, "coordinate max", m.coord_max, COORD_TARGET);
    within(name, "LOD max", m.lod_max, LOD_TARGET);
    within(name, "RGB max", m.rgb_max, COLOUR_MAX_TARGET);
    within(name, "RGB mean", m.rgb_mean, COLOUR_MEAN_TARGET);
    // 1x1 and the planes with no fragment.
    let counts = |p: u16| r.pipe.fragments.iter().filter(|f| f.plane == p).count();
    assert!((0..6).all(|p| counts(p) > 0), "{name}: every visible plane has fragments");
    assert_eq!(counts(6), 0, "{name}: the off-screen plane");
    for (k, f) in r.pipe.fragments.iter().enumerate() {
        if f.plane == 0 {
            let t = texel(&r.scene, 0, 0, 0, 0).map(u32::from);
            assert_eq!(r.pipe.rgbt[k], t, "{name}: the 1x1 texture is its only texel");
            assert_eq!((r.pipe.addr[k].fine, r.pipe.addr[k].coarse), (0, 0));
        }
    }
}

#[test]
fn contour_x1000() {
    let name = "contour_x1000.json";
    let r = run_ok(name);
    let m = metrics(&r);
    // Met: RGB (the fill colour is constant: 0 error), coordinates, LOD.
    let _ = meets_all_targets(name);
    // T (the contour coverage) is not one of the targets but decides the image (PSNR
    // 36.0 dB). The weights have 9 bits: the position is resolved to 2^-9 texel = 2 pixels
    // at 1024 pixels per texel, so the pipeline's T steps every 2 pixels by 2 x 47 codes
    // while the reference ramps 47 codes per pixel (the 'L' field: 47 codes per texel,
    // times the eq. 5 slope 2^10): a 2-pixel staircase along the edge. Measured 1493 of
    // 49152 fragments (3.0%) off by more than 8 codes, max 92.3 (1691 and 142.8 with the
    // 8-bit weights' 4-pixel staircase).
    let bad = t_errors(&r).iter().filter(|e| **e > 8.0).count();
    println!("{name}: {bad} of {} fragments with T off by more than 8 codes", m.fragments);
    assert!(bad <= 1508, "{name}: {bad} fragments with T off by > 8 (measured 1493, bound + 1%)");
    assert!(bad > 0, "{name}: the staircase is expected with 9-bit weights");
    // The weights really step every 4 pixels along a row.
    for (k, f) in r.pipe.fragments.iter().enumerate().skip(1) {
        let prev = &r.pipe.fragments[k - 1];
        if prev.y == f.y {
            let (a, b) = (r.pipe.addr[k - 1].alpha_f as i64, r.pipe.addr[k].alpha_f as i64);
            assert!((b - a).rem_euclid(1 << r.cfg.addr.weight_bits) <= 1, "{name}: alpha steps by <= 1 code per pixel");
        }
    }
}

#[test]
fn contour_x1e6_saturated_lod() {
    let name = "contour_x1e6.json";
    let r = run_ok(name);
    let _ = meets_all_targets(name);
    // LOD -20 is outside the 5-bit LOD: the contour unit gets -16 (saturated).
    let sat = 1u32 << (r.cfg.addr.lod_bits() - 1);
    assert!(r.pipe.addr.iter().all(|a| a.lod == sat), "{name}: lod saturated to -16");
    // MISS (T): the screen spans 2.4e-4 texel, less than one 2^-9 weight step, so every
    // fragment gets the same weights and the same T: the pipeline shows the whole screen at
    // one T, the reference the edge through the middle. At W 9 the common sample falls on
    // the contour itself, T = 128, off by 127 or 128 wherever the reference has settled
    // to 0 or 255: every fragment is off by more than 8 (at W 8 it fell on one side, T =
    // 255, off by 255 on the other half, 25152 fragments).
    let t0 = r.pipe.rgbt[0][3];
    assert!(r.pipe.rgbt.iter().all(|c| c[3] == t0), "{name}: one T over the screen");
    assert_eq!(t0, 128, "{name}: the common T");
    let bad = t_errors(&r).iter().filter(|e| **e > 8.0).count();
    assert_eq!(bad, r.pipe.rgbt.len(), "{name}: {bad} fragments with T off by > 8 (measured: all)");
}

#[test]
fn behind_camera_pipeline() {
    // Met: coordinates, LOD, RGB max and mean.
    let name = "behind_camera.json";
    let _ = meets_all_targets(name);
    let r = run_ok(name);
    assert_eq!(r.pipe.fragments.iter().filter(|f| f.plane == 1).count(), 0, "{name}: behind the camera");
    assert!(r.pipe.fragments.iter().all(|f| f.depth > 0.0), "{name}: only points in front of the eye");
}

/// A plane behind the camera and an edge-on plane (one containing the eye) produce no
/// fragments; the ordinary plane and the floor crossing z = 0 do.
#[test]
fn behind_and_edge_on_planes_make_no_fragments() {
    let name = "behind_and_edge_on.json";
    let scene = load(&hard_dir().join(name));
    assert!(scene.setups[2].edge_on, "{name}: plane 2 contains the eye");
    assert!(!scene.setups[1].edge_on);
    // Row 48 of the 97-row image: its centre rays lie in the edge-on plane y = 0.
    assert_eq!(scene.setups[2].ray(10.0, 48.0)[1], 0.0);
    // Plane 1 is behind the eye: W <= 0 at every pixel.
    for y in 0..scene.height() {
        for x in 0..scene.width() {
            assert!(scene.setups[1].uvw(x as f64, y as f64)[2] < 0.0, "{name}: W > 0 at ({x}, {y})");
        }
    }
    let frags = tex_scene::fragments(&scene);
    let count = |p: u16| frags.iter().filter(|f| f.plane == p).count();
    assert_eq!(count(1), 0, "{name}: plane behind the camera");
    assert_eq!(count(2), 0, "{name}: edge-on plane");
    assert!(count(0) > 0 && count(3) > 0, "{name}: the ordinary wall and the floor are seen");
    assert!(frags.iter().all(|f| f.depth > 0.0));
    let reference = reference_of(&scene);
    assert_eq!(reference.fragments, frags);
}

/// The fix of the driver bug in [`KNOWN_PIPELINE_FAILURES`]: a valid scene with an edge-on
/// plane must go through the pipeline (the plane just makes no fragments).
#[test]
fn edge_on_plane_does_not_stop_the_pipeline() {
    let r = run_ok("behind_and_edge_on.json");
    check_invariants("behind_and_edge_on.json", &r);
    assert_eq!(r.pipe.fragments.iter().filter(|f| f.plane == 2).count(), 0);
}

/// Texel centres: with one texel per pixel and u = i + 1/2, v = j + 1/2 at pixel (i, j),
/// u_l = u - 1/2 is an integer, so alpha = beta = 0; the LOD is -0.5 (magnification:
/// gamma = 0). The filter then returns texel (i, j) exactly. The pipeline's weights are
/// exactly 0 and its colours are the texels, bit for bit. The f64 reference reaches the
/// same texel only to 1e-12: u = UW/W lands a few ulps below the integer on some pixels,
/// so floor() takes the neighbour with a weight of 1 - 1e-14 (measured max 1.3e-12 codes).
fn check_texel_centres(name: &str) {
    let r = run_ok(name);
    let m = metrics(&r);
    assert!(m.coord_max < 1e-9, "{name}: coordinates exact: {}", m.coord_max);
    let mut near_one = 0;
    for (k, f) in r.pipe.fragments.iter().enumerate() {
        let a = &r.pipe.addr[k];
        assert_eq!((a.alpha_f, a.beta_f, a.gamma, a.fine), (0, 0, 0, 0), "{name}: ({}, {})", f.x, f.y);
        // The texel, from the geometry alone: plane 0 repeat (128x128), u = x + 1/2;
        // plane 1 clamp (32x32), u = x - 79.5, v = y - 7.5.
        let (tx, ty) = match f.plane {
            0 => (f.x % 128, f.y % 128),
            _ => ((f.x as i64 - 80).clamp(0, 31) as u32, (f.y as i64 - 8).clamp(0, 31) as u32),
        };
        let t = texel(&r.scene, f.plane as usize, 0, tx, ty);
        assert_eq!(r.pipe.rgbt[k], t.map(u32::from), "{name}: ({}, {}) plane {}", f.x, f.y, f.plane);
        let s = &r.reference.samples[k];
        for (c, &code) in t.iter().enumerate() {
            assert!((s.rgbt[c] - code as f64).abs() < 1e-9, "{name}: reference ({}, {})", f.x, f.y);
        }
        near_one += [s.alpha_f, s.beta_f].iter().filter(|w| **w > 0.5).count();
    }
    // The reference's weights are 0 or 1 - epsilon, never 0 < w < 1 - 1e-9.
    println!("{name}: {near_one} reference weights at 1 - epsilon instead of 0");
    assert!(m.rgb_max < 1e-9 && m.rgb_mean < 1e-9);
    assert!(m.psnr.is_infinite());
}

#[test]
fn texel_centres_exact() {
    // LOD met: 0.0039 (1/256: the pipeline's LOD is -129/256 for -0.5).
    let m = meets_all_targets("texel_centres.json");
    assert_eq!(m.fragments, 128 * 96);
    check_texel_centres("texel_centres.json");
}

/// LOD exactly 0 is the boundary between magnification and level 0 -> 1 blending. The
/// reference has gamma = 0 there; the pipeline's LOD lands at -1/256 (magnification), so
/// it is exact too. Had the LOG2 tables rounded the other way (+1/256) it would blend
/// 1/256 of level 1, a colour error up to 127.5/256 = 0.5 LSB on the 1-texel checker.
#[test]
fn texel_centres_at_lod_0_exact() {
    let name = "texel_centres_lod0.json";
    let _ = meets_all_targets(name);
    let r = run_ok(name);
    assert!(r.pipe.probes.iter().all(|p| p.lod_raw == -1), "{name}: the pipeline's LOD is -1/256");
    check_texel_centres(name);
}

/// Texel edges: u = i, v = j at pixel (i, j): alpha = beta = 1/2 exactly, the average of
/// the four texels. With a + b even it is a code (0 error); with a + b odd it is x.5 and
/// the ALU rounds half up: 0.5 LSB on every fragment of that plane, which no 8-bit output
/// can avoid (the mean target 0.3 is met only because the other half of the screen is
/// exact: the odd plane alone has mean 0.5).
#[test]
fn texel_edges_half_weights() {
    let name = "texel_edges.json";
    let m = meets_all_targets(name);
    assert_eq!((m.rgb_max, m.rgb_mean), (0.5, 0.25), "{name}: measured 0.5 max, 0.25 mean");
    let r = run_ok(name);
    for (k, f) in r.pipe.fragments.iter().enumerate() {
        let a = &r.pipe.addr[k];
        let half = 1 << (r.cfg.addr.weight_bits - 1);
        assert_eq!((a.alpha_f, a.beta_f, a.gamma, a.fine), (half, half, 0, 0), "{name}: ({}, {})", f.x, f.y);
        let (ta, tb) = (texel(&r.scene, f.plane as usize, 0, 0, 0), texel(&r.scene, f.plane as usize, 0, 1, 0));
        for c in 0..4 {
            let exact = (ta[c] as f64 + tb[c] as f64) / 2.0;
            let want = (exact + 0.5).floor() as u32; // round half up
            assert_eq!(r.pipe.rgbt[k][c], want, "{name}: ({}, {}) channel {c}", f.x, f.y);
            assert!((r.reference.samples[k].rgbt[c] - exact).abs() < 1e-9);
        }
    }
}

/// Contour error at step edges as the edge's displacement (`tex_func::edges`, issue 14
/// item 4): `(scene, edges, max px, max texels, lost, spurious)` as measured at this
/// commit. The edge count is exact; displacement bounds 1% above the measured maxima
/// (plus 0.001 px, 1e-5 texel); lost and spurious crossings at most as many as measured.
const EDGES_MEASURED: &[(&str, usize, f64, f64, usize, usize)] = &[
    // The letters of the default scene: a fraction of a pixel (weights, the LOD's slope).
    ("../default.json", 1146, 0.12995, 0.022470, 0, 0),
    // 1024 px per texel: one 2^-9 weight step is 2 px; edges move by 1.09 px on average
    // and at most 3.52 px (0.0034 texel; 1.37 and 3.81 px with 8-bit weights); 3 edges
    // move further (or leave the row) and count as lost.
    ("contour_x1000.json", 362, 3.5168, 0.0034344, 3, 3),
    // LOD -20 (saturated to -16 in the unit): T is 0 or 255 everywhere and on the same
    // side as the reference's at every pixel.
    ("lod_bias_minus20.json", 290, 0.0, 0.0, 0, 0),
    // The screen spans less than one weight step: no fixed-point edge at all, so the
    // reference's edge (one per row) is lost on every row.
    ("contour_x1e6.json", 192, 0.0, 0.0, 192, 0),
];

#[test]
fn contour_edges_hold_their_measured_displacement() {
    let mut over = Vec::new();
    for &(name, edges, max_px, max_tx, lost, spurious) in EDGES_MEASURED {
        let r = run_ok(name);
        let d = tex_func::error_report_of(&r.reference, &r.pipe.rgbt, &r.pipe.pixels).contour_edges;
        println!("{name}: {d:?}");
        if d.edges != edges {
            over.push(format!("{name}: {} edges, measured {edges}", d.edges));
        }
        if d.max_px > max_px * 1.01 + 0.001 || d.max_texels > max_tx * 1.01 + 1e-5 {
            over.push(format!(
                "{name}: displacement {:.4} px / {:.4} texels, measured {max_px} / {max_tx}",
                d.max_px, d.max_texels
            ));
        }
        if d.lost > lost || d.spurious > spurious {
            over.push(format!("{name}: lost {} spurious {}, measured {lost} {spurious}", d.lost, d.spurious));
        }
    }
    assert!(over.is_empty(), "edge displacement got worse:\n{}", over.join("\n"));
}
