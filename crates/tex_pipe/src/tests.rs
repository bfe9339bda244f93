use super::*;
use tex_addr_gen::Layout;
use tex_cache::assoc::{CacheConfig, Policy};

fn default_scene() -> (tex_scene::LoadedScene, tex_func::pipeline::PipeImage) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene = tex_scene::Scene::load(root.join("scenes/default.json")).unwrap();
    let pipe = tex_func::pipeline::render(&scene, &Default::default()).unwrap();
    (scene, pipe)
}

#[test]
fn cycle_pipeline_equals_the_functional_pipeline_and_meets_throughput() {
    let (_, f) = default_scene();
    let frags = tex_func::pipeline::addr_gen_fragments(&f.fragments, &tex_func::pipeline::tile_order(&f.fragments, 0));
    let cfg = PipeConfig::default();
    let (rgbt, st) = run(cfg, &f.programmed, &frags, |_| {}).unwrap();
    assert_eq!(rgbt.len(), f.rgbt.len());
    for (k, (a, b)) in rgbt.iter().zip(&f.rgbt).enumerate() {
        assert_eq!(a, b, "fragment {k}");
    }
    let fpc = st.fragments as f64 / st.cycles as f64;
    eprintln!("{st:?} fragments/clock {fpc:.4}");
    // Measured in raster order: 321276 cycles (0.8945 fragments/clock), 1659904 bytes
    // filled. Bounds + 0.2%: the model is deterministic, so any real slowdown shows.
    assert!(st.cycles as f64 <= 321_276.0 * 1.002, "{} cycles, {fpc:.4} fragments/clock", st.cycles);
    assert!(st.bytes_filled as f64 <= 1_659_904.0 * 1.002, "{} bytes filled", st.bytes_filled);
}

#[test]
fn all_hits_run_at_one_fragment_per_clock() {
    // One plane textured with a 1x1 texture: after the first miss every reference hits.
    let (_, f) = default_scene();
    let frags: Vec<Fragment> =
        (0..20_000u32).map(|k| Fragment { x: 300 + k % 8, y: 100, plane: 1, ..Fragment::default() }).collect();
    let (_, st) = run(PipeConfig::default(), &f.programmed, &frags, |_| {}).unwrap();
    let misses = st.cold + st.capacity + st.conflict;
    // Fill latency and pipeline depth once, then one per clock.
    let overhead = st.cycles - st.fragments;
    eprintln!("{} fragments in {} cycles, {misses} misses", st.fragments, st.cycles);
    // Measured: 156 cycles of overhead (fill latency 100, the pipeline's depth and the
    // three cold misses' fills), 3 misses. Any extra cycle in the steady state shows.
    assert!(overhead <= 156 && misses <= 3, "overhead {overhead} cycles, {misses} misses");
}

#[test]
fn every_bundled_scene_gives_the_functional_pipeline_colours() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut scenes: Vec<std::path::PathBuf> = ["scenes", "scenes/hard"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    scenes.sort();
    assert!(scenes.iter().any(|p| p.ends_with("default_tc1.json")));
    assert!(scenes.len() > 10);
    tex_volume::data::fetched(&root, "example4d.nii.gz").unwrap_or_else(|e| panic!("{e}"));
    for path in scenes {
        let text = std::fs::read_to_string(&path).unwrap();
        tex_volume::data::fetch_for_scene(&root, &text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let scene = tex_scene::Scene::load(&path).unwrap();
        if scene.objects.is_some() {
            // Objects: their coordinate fragments (docs 17.6), checked the same way.
            let r = tex_func::objects::render_objects(&scene, &Default::default(), &Default::default()).unwrap();
            let frags: Vec<_> = r.samples.iter().map(|s| s.frag).collect();
            let cfg = PipeConfig {
                cache: CacheConfig::new(4096, 2, Policy::Plru, true),
                fifo_depth: 8,
                ..Default::default()
            };
            let (rgbt, _) = run(cfg, &r.programmed, &frags, |_| {}).unwrap();
            assert!(
                rgbt == r.fixed_rgbt(),
                "{}: cycle model colours differ from the functional pipeline",
                path.display()
            );
            continue;
        }
        let f = tex_func::pipeline::render(&scene, &Default::default()).unwrap();
        let frags =
            tex_func::pipeline::addr_gen_fragments(&f.fragments, &tex_func::pipeline::tile_order(&f.fragments, 0));
        // A small cache and a short FIFO, so that victims are busy and the FIFO fills.
        let cfg =
            PipeConfig { cache: CacheConfig::new(4096, 2, Policy::Plru, true), fifo_depth: 8, ..Default::default() };
        let (rgbt, _) = run(cfg, &f.programmed, &frags, |_| {}).unwrap();
        assert!(rgbt == f.rgbt, "{}: cycle model colours differ from the functional pipeline", path.display());
    }
}

#[test]
fn every_layout_and_line_size_gives_the_functional_pipeline_colours() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene = tex_scene::Scene::load(root.join("scenes/hard/far_origin.json")).unwrap();
    for layout in [Layout::Tiled, Layout::Morton, Layout::Linear] {
        for tile_bits in 2..=4 {
            let addr = AddrConfig { tile_bits, ..Default::default() };
            let fcfg = tex_func::pipeline::PipeConfig { addr, layout, ..Default::default() };
            let f = tex_func::pipeline::render(&scene, &fcfg).unwrap();
            let order = tex_func::pipeline::tile_order(&f.fragments, 16);
            let frags = tex_func::pipeline::addr_gen_fragments(&f.fragments, &order);
            let cache = CacheConfig { line_texels: addr.line_texels(), ..CacheConfig::new(8192, 2, Policy::Lru, true) };
            let cfg = PipeConfig { addr, cache, fifo_depth: 16, ..Default::default() };
            let (rgbt, st) = run(cfg, &f.programmed, &frags, |_| {}).unwrap();
            assert!(
                (0..rgbt.len()).all(|k| rgbt[k] == f.rgbt[order[k]]),
                "{layout:?}, tile_bits {tile_bits}: colours differ from the functional pipeline"
            );
            // Linear footprints collide in the banks; the tiled and Morton ones never do.
            assert_eq!(st.fetch_bank_conflicts > 0, layout == Layout::Linear, "{layout:?} tile_bits {tile_bits}");
        }
    }
}

/// The clock's two builds, the portable one and the one for AVX2 and BMI2 that the unit
/// runs where the CPU has them, are the same source compiled twice: on random traffic
/// (every layout, TC1 lines, plane rewrites during the run, a stalling memory) they give
/// the same outputs every cycle, the same registers and the same counters, through both
/// entry points (`eval` then `tick`, as the co-simulation drives it, and `step`, as `run`
/// does), each build through each.
#[cfg(target_arch = "x86_64")]
#[test]
fn the_clocks_portable_and_v3_builds_agree_cycle_for_cycle() {
    use crate::unit::PipeStimulus;
    use tex_sim::{Stimulus, Unit};
    let cfg = PipeConfig::default();
    for (seed, v3_steps) in [(7u64, false), (8, true)] {
        let mut v3 = PipeUnit::new(cfg).unwrap();
        assert!(
            v3.runs_v3(),
            "this x86-64 CPU lacks one of AVX2, BMI1, BMI2, LZCNT, POPCNT, FMA: the clock's \
             x86_64_v3 build cannot run here to be compared with the portable one"
        );
        let mut port = PipeUnit::new(cfg).unwrap();
        port.set_portable(true);
        port.reset();
        assert!(!port.runs_v3(), "the portable build survives a reset");
        let (mut sa, mut sb) = (PipeStimulus::random(cfg, seed), PipeStimulus::random(cfg, seed));
        for cycle in 0..20_000 {
            let (ia, ib) = (sa.next(), sb.next());
            assert_eq!(ia, ib, "seed {seed} cycle {cycle}: the stimuli diverged");
            let (oa, ob) = if v3_steps {
                let ob = port.eval(&ib);
                port.tick(&ib);
                (v3.step(&ia), ob)
            } else {
                let oa = v3.eval(&ia);
                v3.tick(&ia);
                (oa, port.step(&ib))
            };
            assert_eq!(oa, ob, "seed {seed} cycle {cycle}: outputs");
            sa.observe(&oa);
            sb.observe(&ob);
            if cycle % 997 == 0 {
                assert_eq!(v3.registers(), port.registers(), "seed {seed} cycle {cycle}: registers");
            }
        }
        let (a, b) = (v3.stats(), port.stats());
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "seed {seed}: counters");
        assert!(a.fragments > 500, "seed {seed}: {} fragments", a.fragments);
    }
}
