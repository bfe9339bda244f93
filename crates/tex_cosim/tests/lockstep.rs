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
    for name in tex_vectors::UNITS.iter().filter(|n| **n != "pipe") {
        let t0 = Instant::now();
        let mut unit = tex_vectors::make_unit(name, 0xC0517 ^ name.len() as u64).unwrap();
        let result = RtlModel::for_unit(unit.as_ref(), &root).and_then(|mut rtl| {
            let opts = LockstepOptions {
                cycles: CYCLES,
                window: 32,
                vcd_path: Some(tex_cosim::cache_dir().join(format!("mismatch-{name}.vcd"))),
            };
            lockstep(unit.as_mut(), &mut rtl, &opts)
        });
        let failure = match &result {
            Ok(r) => {
                assert_eq!(r.cycles, CYCLES);
                // The traffic phases must actually move data through the unit.
                assert!(r.delivered > CYCLES / 4, "{name}: only {} results delivered", r.delivered);
                eprintln!(
                    "{name}: {} cycles, {} accepted, {} delivered, {} bits compared",
                    r.cycles, r.accepted, r.delivered, r.compared_bits
                );
                None
            }
            Err(e) => Some(e.to_string()),
        };
        if let Some(f) = &failure {
            failures.push(format!("{name}: {f}"));
        }
        cases.push(junit::Case { name: format!("lockstep_{name}"), seconds: t0.elapsed().as_secs_f64(), failure });
    }
    let dir = tex_cosim::cache_dir().join("../junit");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("cosim.xml"), junit::to_xml("cosim", &cases)).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
