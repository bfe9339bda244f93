//! Lock-step co-simulation of the whole pipeline (`rtl/tex_pipe.v`) against its cycle
//! model: every output, the memory request port included, compared on every cycle. The
//! harness's memory model answers the memory port of both. Traffic: random planes and
//! fragments with random gaps, output backpressure and jittered memory latency, at five
//! cache geometries (one per replacement policy, two other line sizes); and every bundled scene's whole fragment
//! stream (the TC1-compressed ones included), at the default configuration with fixed
//! latency, tiled, and with jitter, backpressure and the Morton or linear layout. All of
//! it in zero X; random traffic and a TC1 scene also in unique X (whatever reset does not
//! set, the FIFO's and banks' memories above all, starts random; the X seed is printed and
//! named in any failure). Fails (never skips) when Verilator is missing. JUnit XML in
//! target/junit/cosim-pipe-*.xml.

use std::time::Instant;
use tex_cosim::{junit, lockstep, LockstepOptions, RtlModel, XMode};
use tex_vectors::PipeSession;

/// One run in zero X.
fn run_case(
    name: &str,
    sc: &PipeSession,
    seed: u64,
    cycles: u64,
    expect: Option<u64>,
    cases: &mut Vec<junit::Case>,
) -> Option<String> {
    run_case_x(name, sc, seed, cycles, expect, XMode::Zero, cases)
}

/// One run in X mode `x`.
fn run_case_x(
    name: &str,
    sc: &PipeSession,
    seed: u64,
    cycles: u64,
    expect: Option<u64>,
    x: XMode,
    cases: &mut Vec<junit::Case>,
) -> Option<String> {
    let t0 = Instant::now();
    let root = tex_cosim::repo_root();
    let cfg = serde_json::to_value(sc).unwrap();
    let result = tex_vectors::make_unit_with("pipe", seed, Some(&cfg))
        .map_err(|e| tex_cosim::CosimError::Tool(e.to_string()))
        .and_then(|mut unit| {
            let mut rtl = RtlModel::for_unit_x(unit.as_ref(), &root, x)?;
            let opts = LockstepOptions {
                cycles,
                window: 48,
                vcd_path: Some(tex_cosim::cache_dir().join(format!("mismatch-pipe-{name}.vcd"))),
            };
            lockstep(unit.as_mut(), &mut rtl, &opts)
        });
    let failure = match &result {
        Ok(r) => {
            eprintln!(
                "{name}: {} cycles, {} fragments in, {} out, {:.1} s [{x}]",
                r.cycles,
                r.accepted,
                r.delivered,
                t0.elapsed().as_secs_f64()
            );
            match expect {
                // A scene: every fragment comes out.
                Some(n) => {
                    (r.delivered != n).then(|| format!("{name}: {} of {n} fragments delivered [{x}]", r.delivered))
                }
                // Random traffic must move fragments through the whole pipeline.
                None => (r.delivered < cycles / 100)
                    .then(|| format!("{name}: only {} fragments delivered [{x}]", r.delivered)),
            }
        }
        // A mismatch names its X mode and seed itself.
        Err(e) => Some(format!("{name}: {e}")),
    };
    cases.push(junit::Case {
        name: format!("pipe_{name}"),
        seconds: t0.elapsed().as_secs_f64(),
        failure: failure.clone(),
    });
    failure
}

fn write_junit(cases: &[junit::Case], file: &str) {
    let dir = tex_cosim::cache_dir().join("../junit");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(file), junit::to_xml("cosim-pipe", cases)).unwrap();
}

#[test]
fn pipe_matches_its_rtl_on_random_traffic_at_five_geometries() {
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    let base = PipeSession::default();
    let mut fifo = base.clone();
    fifo.pipe.cache = tex_pipe::CacheConfig::new(8192, 2, tex_pipe::Policy::Fifo, true);
    fifo.pipe.fifo_depth = 4;
    fifo.pipe.mem.queue = 3;
    let mut plru = base.clone();
    plru.pipe.cache = tex_pipe::CacheConfig::new(16384, 8, tex_pipe::Policy::Plru, true);
    plru.pipe.mem = tex_pipe::mem::MemConfig { latency: 2, queue: 16, jitter: 8, seed: 9, bytes_per_cycle: 4 };
    // Lines of 4x4 and 16x16 texels (the address generator's tiles follow).
    let with_tiles = |sc: &PipeSession, tile_bits: u32, ways: usize| {
        let mut t = sc.clone();
        t.pipe.addr.tile_bits = tile_bits;
        t.pipe.cache = tex_pipe::CacheConfig {
            line_texels: t.pipe.addr.line_texels(),
            ..tex_pipe::CacheConfig::new(16384, ways, tex_pipe::Policy::Lru, true)
        };
        t
    };
    let tile4 = with_tiles(&base, 2, 4);
    let tile16 = with_tiles(&base, 4, 2);
    for (name, sc, seed) in [
        ("random_lru", &base, 11),
        ("random_fifo", &fifo, 12),
        ("random_plru", &plru, 13),
        ("random_tile4", &tile4, 14),
        ("random_tile16", &tile16, 15),
    ] {
        failures.extend(run_case(name, sc, seed, 100_000, None, &mut cases));
    }
    write_junit(&cases, "cosim-pipe-random.xml");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Unique X: random traffic at the default geometry (10^5 cycles, random_lru's stimulus)
/// and the whole TC1 scene (its decoder) with that memory's jitter: one RTL build, every
/// output compared every cycle.
#[test]
fn pipe_matches_its_rtl_under_unique_x() {
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    let random = PipeSession::default();
    let x = tex_cosim::x_unique(11, "random_lru_x_unique").unwrap();
    failures.extend(run_case_x("random_lru_x_unique", &random, 11, 100_000, None, x, &mut cases));
    let path = "scenes/default_tc1.json";
    let scene = PipeSession { scene: Some(path.to_string()), tile: 0, ..PipeSession::default() };
    let n = scene_fragments(path);
    let x = tex_cosim::x_unique(1, "default_tc1_x_unique").unwrap();
    // Jittered memory: about 0.6 fragments a clock.
    failures.extend(run_case_x("default_tc1_x_unique", &scene, 1, n * 2 + 20_000, Some(n), x, &mut cases));
    write_junit(&cases, "cosim-pipe-x.xml");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every bundled scene (`scenes/*.json`, `scenes/hard/*.json`), sorted; the run of scene `k`
/// (its rough run's layout, whether it has one) depends on `k` alone.
fn bundled_scenes() -> Vec<String> {
    let root = tex_cosim::repo_root();
    let mut scenes: Vec<String> = ["scenes", "scenes/hard"]
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(root.join(d))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .map(move |p| format!("{d}/{}", p.file_name().unwrap().to_string_lossy()))
        })
        .collect();
    scenes.sort();
    assert!(scenes.iter().any(|p| p == "scenes/default_tc1.json"));
    // offset_tc1 (TC1 with grid offsets) must get a Morton (rough) run: even position.
    assert_eq!(scenes.iter().position(|p| p == "scenes/offset_tc1.json").map(|k| k % 2), Some(0));
    assert!(scenes.len() > 10);
    assert!(
        scenes.iter().any(|p| p == "scenes/volume_slices.json") && scenes.iter().any(|p| p == "scenes/volume_mpr.json")
    );
    tex_volume::data::fetched(&root, "example4d.nii.gz").unwrap_or_else(|e| panic!("{e}"));
    for s in &scenes {
        let text = std::fs::read_to_string(root.join(s)).unwrap();
        tex_volume::data::fetch_for_scene(&root, &text).unwrap_or_else(|e| panic!("{s}: {e}"));
    }
    assert!(scenes.iter().any(|p| p == "scenes/objects.json") && scenes.iter().any(|p| p == "scenes/globe.json"));
    scenes
}

/// The scenes go in two tests that the harness runs side by side (the machine's two
/// cores): scene `k` in part `(k / 2) % 2`, so each part has half the rough runs.
#[test]
fn pipe_matches_its_rtl_on_every_bundled_scene_part_0() {
    run_scenes(0);
}

#[test]
fn pipe_matches_its_rtl_on_every_bundled_scene_part_1() {
    run_scenes(1);
}

fn run_scenes(part: usize) {
    let root = tex_cosim::repo_root();
    let scenes = bundled_scenes();
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    for (k, path) in scenes.iter().enumerate().filter(|(k, _)| (k / 2) % 2 == part) {
        // The default configuration, fixed latency, output always ready (the run of
        // `tmu run`); every other scene also with jitter and 70% output readiness. Raster
        // order, but scenes with volumes in 16x16 tiles (as `tmu run`): in raster order a
        // volume slice refetches its bricks row after row, at a twentieth of a fragment a
        // clock.
        let loaded = tex_scene::Scene::load(root.join(path)).unwrap();
        let volume = !loaded.volumes.is_empty();
        let tile = if volume { 16 } else { 0 };
        let plain = PipeSession {
            pipe: tex_pipe::PipeConfig::default(),
            scene: Some(path.clone()),
            window: None,
            tile,
            ready_percent: 100,
            layout: tex_addr_gen::Layout::Tiled,
        };
        // The rough runs store the textures in the Morton layout (its bank function, its
        // TC1 texel positions) or the linear one (bank conflicts, fetch rounds): Morton
        // for every other one and for TC1 scenes (TC1 needs 8x8 lines).
        let mut rough = plain.clone();
        rough.pipe.mem.jitter = 150;
        rough.ready_percent = 70;
        let tc1 = !loaded.scene.compressed.is_empty();
        rough.layout =
            if tc1 || (k / 2) % 2 == 1 { tex_addr_gen::Layout::Morton } else { tex_addr_gen::Layout::Linear };
        let stem = path.trim_start_matches("scenes/").replace(['/', '.'], "_");
        // Enough cycles for the whole stream (the stimulus stops offering at its end): a
        // quarter over the model's own run of it, at least one fragment a clock (volume
        // scenes run at a fifth of that).
        let (n, model_cycles) = scene_fragments_and_cycles(path, tile);
        let cycles = (n.max(model_cycles)) * 5 / 4 + 20_000;
        failures.extend(run_case(&format!("{stem}_plain"), &plain, 1, cycles, Some(n), &mut cases));
        if k % 2 == 0 {
            let name = format!("{stem}_rough_{}", format!("{:?}", rough.layout).to_lowercase());
            // Linear fetches take up to two rounds a fragment.
            failures.extend(run_case(&name, &rough, 2, cycles * 4, Some(n), &mut cases));
        }
    }
    write_junit(&cases, &format!("cosim-pipe-scenes-{part}.xml"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Other line sizes on whole scenes: 4x4-texel lines with Morton textures, 16x16 with
/// linear ones.
#[test]
fn pipe_matches_its_rtl_on_scenes_at_other_line_sizes() {
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    // Cycle budgets: the default scene runs near one fragment a clock; 1 KB linear lines
    // (64 beats, up to four lines a level) near one in six.
    for (path, tile_bits, layout, per_fragment) in [
        ("scenes/default.json", 2, tex_addr_gen::Layout::Morton, 1.5),
        ("scenes/hard/far_origin.json", 4, tex_addr_gen::Layout::Linear, 8.0),
    ] {
        let mut sc = scene_session(path, layout);
        sc.pipe.addr.tile_bits = tile_bits;
        sc.pipe.cache.line_texels = sc.pipe.addr.line_texels();
        let n = scene_fragments(path);
        let stem = path.trim_start_matches("scenes/").replace(['/', '.'], "_");
        let name = format!("{stem}_tile_bits{tile_bits}_{}", format!("{layout:?}").to_lowercase());
        let cycles = (n as f64 * per_fragment) as u64 + 20_000;
        failures.extend(run_case(&name, &sc, 3, cycles, Some(n), &mut cases));
    }
    write_junit(&cases, "cosim-pipe-line-sizes.xml");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The former default widths of docs/ARCHITECTURE.md 11's study (weights W = 8, LOD
/// fraction L = 8, tag 16 bits) through the whole pipeline and its RTL on the default
/// scene: the widths are parameters end to end, not only at the defaults.
#[test]
fn pipe_matches_its_rtl_at_the_w8_l8_widths() {
    let path = "scenes/default.json";
    let mut sc = scene_session(path, tex_addr_gen::Layout::Tiled);
    sc.pipe = w8_l8_preset();
    let mut cases = Vec::new();
    let n = scene_fragments(path);
    let failure = run_case("default_w8_l8_tag16", &sc, 4, n * 3 / 2 + 20_000, Some(n), &mut cases);
    write_junit(&cases, "cosim-pipe-widths.xml");
    assert!(failure.is_none(), "{}", failure.unwrap_or_default());
}

/// A whole scene in 16x16 tiles at 90% output readiness, the default configuration.
fn scene_session(path: &str, layout: tex_addr_gen::Layout) -> PipeSession {
    PipeSession {
        pipe: tex_pipe::PipeConfig::default(),
        scene: Some(path.to_string()),
        window: None,
        tile: 16,
        ready_percent: 90,
        layout,
    }
}

/// `tools/pipe_w8_l8.json`, the preset `tmu run --config` takes (tex_cli's widths test
/// holds it equal to the study's W 8, L 8, G 4 column).
fn w8_l8_preset() -> tex_pipe::PipeConfig {
    let path = tex_cosim::repo_root().join("tools/pipe_w8_l8.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let c: tex_pipe::PipeConfig = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    c.validate().unwrap();
    assert_eq!((c.addr.weight_bits, c.addr.lod_frac_bits, c.addr.tag_bits), (8, 8, 16), "{}", path.display());
    c
}

fn scene_fragments(path: &str) -> u64 {
    let scene = tex_scene::Scene::load(tex_cosim::repo_root().join(path)).unwrap();
    tex_func::pipeline::render(&scene, &Default::default()).unwrap().fragments.len() as u64
}

/// The scene's fragments and the cycles the model takes for them in `tile` x `tile` screen
/// tiles (0: raster order) at the default configuration.
fn scene_fragments_and_cycles(path: &str, tile: u32) -> (u64, u64) {
    let scene = tex_scene::Scene::load(tex_cosim::repo_root().join(path)).unwrap();
    if let Some(os) = scene.objects.as_ref() {
        // Objects: the coordinate fragments of their textured hits (docs 17.6), in the
        // order of the session's stimulus (tex_vectors' scene traffic).
        let r = tex_func::objects::render_objects(&scene, &Default::default(), &Default::default()).unwrap();
        let order = tex_func::pipeline::tile_order(&r.reference_image(os).fragments, tile);
        let frags: Vec<_> = order.iter().map(|&k| r.samples[k].frag).collect();
        let (_, st) = tex_pipe::run(tex_pipe::PipeConfig::default(), &r.programmed, &frags, |_| {}).unwrap();
        return (frags.len() as u64, st.cycles);
    }
    let f = tex_func::pipeline::render(&scene, &Default::default()).unwrap();
    let frags =
        tex_func::pipeline::addr_gen_fragments(&f.fragments, &tex_func::pipeline::tile_order(&f.fragments, tile));
    let (_, st) = tex_pipe::run(tex_pipe::PipeConfig::default(), &f.programmed, &frags, |_| {}).unwrap();
    (f.fragments.len() as u64, st.cycles)
}
