//! Lock-step co-simulation of every unit against its RTL: 10^5 cycles each, random valid
//! gaps and backpressure. Fails (never skips) when Verilator is missing. Writes JUnit XML
//! to target/junit/cosim.xml.

use std::time::Instant;
use tex_cosim::{junit, lockstep, LockstepOptions, RtlModel};

const CYCLES: u64 = 100_000;

#[test]
fn every_unit_matches_its_rtl_for_1e5_cycles() {
    let root = tex_cosim::repo_root();
    let mut cases = Vec::new();
    let mut failures = Vec::new();
    // The whole pipeline has its own, longer test (pipe.rs): its traffic is scenes and a
    // memory, not only handshake phases.
    // The address generator also at the other tile sizes (4x4 and 16x16 texels).
    let tiles = |t: u32| {
        let c = tex_addr_gen::AddrConfig { tile_bits: t, ..Default::default() };
        (format!("addr_gen_tile_bits{t}"), "addr_gen", Some(serde_json::to_value(c).unwrap()))
    };
    let mut runs: Vec<(String, &str, Option<serde_json::Value>)> =
        tex_vectors::UNITS.iter().filter(|n| **n != "pipe").map(|n| (n.to_string(), *n, None)).collect();
    runs.extend([tiles(2), tiles(4)]);
    for (label, name, config) in &runs {
        let (label, name) = (label.as_str(), *name);
        let t0 = Instant::now();
        let mut unit = tex_vectors::make_unit_with(name, 0xC0517 ^ name.len() as u64, config.as_ref()).unwrap();
        let result = RtlModel::for_unit(unit.as_ref(), &root).and_then(|mut rtl| {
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
                // The traffic phases must actually move data through the unit.
                assert!(r.delivered > CYCLES / 4, "{label}: only {} results delivered", r.delivered);
                eprintln!(
                    "{label}: {} cycles, {} accepted, {} delivered, {} bits compared",
                    r.cycles, r.accepted, r.delivered, r.compared_bits
                );
                None
            }
            Err(e) => Some(e.to_string()),
        };
        if let Some(f) = &failure {
            failures.push(format!("{label}: {f}"));
        }
        cases.push(junit::Case { name: format!("lockstep_{label}"), seconds: t0.elapsed().as_secs_f64(), failure });
    }
    let dir = tex_cosim::cache_dir().join("../junit");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("cosim.xml"), junit::to_xml("cosim", &cases)).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
