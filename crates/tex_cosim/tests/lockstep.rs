//! Lock-step co-simulation of every unit against its RTL: 10^5 cycles each, random valid
//! gaps and backpressure, in zero X (every unit, the address generator at three tile
//! sizes) and in unique X (every unit once: whatever reset does not set starts random;
//! the X seed is printed, and named in any failure). Fails (never skips) when Verilator
//! is missing. Writes JUnit XML to target/junit/cosim.xml and cosim-x.xml.

use std::time::Instant;
use tex_cosim::{junit, lockstep, LockstepOptions, RtlModel, XMode};

const CYCLES: u64 = 100_000;

/// One run: a label, the unit, its config (none: the default), unique X or not.
type Run<'a> = (String, &'a str, Option<serde_json::Value>, bool);

/// Runs every case, writes `junit_file`, fails listing every failing case.
fn run_all(runs: &[Run], junit_file: &str) {
    let root = tex_cosim::repo_root();
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    for (label, name, config, unique) in runs {
        let (label, name) = (label.as_str(), *name);
        let t0 = Instant::now();
        let seed = 0xC0517 ^ name.len() as u64;
        let mut unit = tex_vectors::make_unit_with(name, seed, config.as_ref()).unwrap();
        // The same stimulus in both modes; the X seed from TMU_X_SEED or (seed, label).
        let x = if *unique { tex_cosim::x_unique(seed, label).unwrap() } else { XMode::Zero };
        let result = RtlModel::for_unit_x(unit.as_ref(), &root, x).and_then(|mut rtl| {
            let opts = LockstepOptions {
                cycles: CYCLES,
                window: 32,
                vcd_path: Some(tex_cosim::cache_dir().join(format!("mismatch-{label}.vcd"))),
            };
            lockstep(unit.as_mut(), &mut rtl, &opts)
        });
        let failure = match &result {
            Ok(r) => {
                assert_eq!(r.cycles, CYCLES);
                eprintln!(
                    "{label}: {} cycles, {} accepted, {} delivered, {} bits compared [{x}]",
                    r.cycles, r.accepted, r.delivered, r.compared_bits
                );
                // The traffic phases must actually move data through the unit.
                (r.delivered <= CYCLES / 4).then(|| format!("only {} results delivered [{x}]", r.delivered))
            }
            // A mismatch names its X mode and seed itself.
            Err(e) => Some(e.to_string()),
        };
        if let Some(f) = &failure {
            failures.push(format!("{label}: {f}"));
        }
        cases.push(junit::Case { name: format!("lockstep_{label}"), seconds: t0.elapsed().as_secs_f64(), failure });
    }
    let dir = tex_cosim::cache_dir().join("../junit");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(junit_file), junit::to_xml("cosim", &cases)).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The units with one handshake in and one out. The whole pipeline (pipe.rs), the cache
/// and the fetch (units.rs) have their own tests: their traffic is scenes, a memory, or
/// the handshakes with their neighbours, at several geometries.
fn units() -> impl Iterator<Item = &'static str> {
    tex_vectors::UNITS.iter().copied().filter(|n| !["pipe", "cache", "fetch"].contains(n))
}

#[test]
fn every_unit_matches_its_rtl_for_1e5_cycles() {
    // The address generator also at the other tile sizes (4x4 and 16x16 texels).
    let tiles = |t: u32| {
        let c = tex_addr_gen::AddrConfig { tile_bits: t, ..Default::default() };
        (format!("addr_gen_tile_bits{t}"), "addr_gen", Some(serde_json::to_value(c).unwrap()), false)
    };
    let mut runs: Vec<Run> = units().map(|n| (n.to_string(), n, None, false)).collect();
    runs.extend([tiles(2), tiles(4)]);
    run_all(&runs, "cosim.xml");
}

/// The units whose ports the weight and LOD-fraction widths set, at the widths other
/// than the defaults of docs/ARCHITECTURE.md 11's study (`tools/pipe_w8_l8.json`, the
/// former defaults: W = 8, L = 8, address-generator tag 16 bits; the ALU and contour tags
/// as `tex_pipe::PipeConfig` derives them).
#[test]
fn the_w8_l8_widths_match_the_rtl() {
    // tools/pipe_w8_l8.json, the preset `tmu run --config` takes.
    let path = tex_cosim::repo_root().join("tools/pipe_w8_l8.json");
    let pipe: tex_pipe::PipeConfig = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    pipe.validate().unwrap();
    assert_eq!((pipe.addr.weight_bits, pipe.addr.lod_frac_bits, pipe.addr.tag_bits), (8, 8, 16));
    let v = |c: serde_json::Value| Some(c);
    let runs: Vec<Run> = vec![
        ("addr_gen_w8_l8".into(), "addr_gen", v(serde_json::to_value(pipe.addr).unwrap()), false),
        ("trilinear_w8_l8".into(), "trilinear", v(serde_json::to_value(pipe.alu()).unwrap()), false),
        ("contour_l8".into(), "contour", v(serde_json::to_value(pipe.contour()).unwrap()), false),
    ];
    run_all(&runs, "cosim-widths.xml");
}

#[test]
fn every_unit_matches_its_rtl_under_unique_x() {
    let runs: Vec<Run> = units().map(|n| (format!("{n}_x_unique"), n, None, true)).collect();
    for n in ["trilinear", "contour", "addr_gen"] {
        assert!(runs.iter().any(|r| r.1 == n), "{n} has no unique-X run");
    }
    run_all(&runs, "cosim-x.xml");
}

/// The committed log2 ROM is made for L = 10: the address generator built from it at L = 8
/// is refused by Verilator (a WIDTH error on the ROM's port), which is why `rtl_paths`
/// generates the ROMs for the config. The failed build leaves no scratch directory in the
/// cache.
#[test]
fn the_committed_roms_do_not_build_at_other_widths_and_a_failed_build_cleans_up() {
    let root = tex_cosim::repo_root();
    let cfg = tex_addr_gen::AddrConfig { lod_frac_bits: 8, tag_bits: 16, ..Default::default() };
    let unit = tex_vectors::make_unit_with("addr_gen", 1, Some(&serde_json::to_value(cfg).unwrap())).unwrap();
    let spec = tex_cosim::BuildSpec {
        module: unit.module().to_string(),
        files: unit.rtl_files().iter().map(|f| root.join(f)).collect(),
        params: unit.rtl_params(),
        ports: unit.port_defs(),
        x: XMode::Zero,
    };
    let cache = tex_cosim::cache_dir().join("../failed-build-test");
    let _ = std::fs::remove_dir_all(&cache);
    let err = tex_cosim::build(&spec, &cache).expect_err("the L = 10 ROM at L = 8 must not build");
    let msg = err.to_string();
    assert!(msg.contains("WIDTH") && msg.contains("val_o"), "{msg}");
    let left: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.starts_with("tex_addr_gen"))
        .collect();
    assert!(left.is_empty(), "scratch left in {}: {left:?}", cache.display());
    // The generated ROMs are what makes it build (the_w8_l8_widths_match_the_rtl runs it).
    let paths = unit.rtl_paths(&root).unwrap();
    assert!(paths.iter().any(|p| p.starts_with(std::env::temp_dir())), "{paths:?}");
    let _ = std::fs::remove_dir_all(&cache);
}
