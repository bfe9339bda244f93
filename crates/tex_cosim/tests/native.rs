//! The stand-alone Verilator build of `tmu bench` (tex_cosim::native): the generated C++
//! main replays a recorded input file and its checksum of every cycle's outputs equals the
//! cycle model's, computed the same way (correctness, not speed: no timing is checked).
//! A replay of other inputs gives another checksum, so the check has teeth. Fails (never
//! skips) when Verilator is missing.

use tex_cosim::native::{build_native, fold_outputs, run_native, write_replay, FOLD_INIT};
use tex_cosim::{BuildSpec, XMode};
use tex_sim::Bits;

const CYCLES: usize = 400;

/// `CYCLES` recorded cycles of the contour unit under stimulus `seed`: inputs, care masks
/// and the model's checksum.
#[allow(clippy::type_complexity)]
fn record(seed: u64) -> (Vec<Vec<Bits>>, Vec<Option<Vec<Bits>>>, u64) {
    let mut u = tex_vectors::make_unit_with("contour", seed, None).expect("contour unit");
    u.reset();
    let (mut inputs, mut care, mut h) = (Vec::new(), Vec::new(), FOLD_INIT);
    for _ in 0..CYCLES {
        let r = u.step(false);
        h = fold_outputs(h, &r.outputs, r.care.as_deref());
        inputs.push(r.inputs);
        care.push(r.care);
    }
    (inputs, care, h)
}

#[test]
fn verilator_o3_main_replays_the_model_outputs() {
    let root = tex_cosim::repo_root();
    let u = tex_vectors::make_unit_with("contour", 1, None).expect("contour unit");
    let spec = BuildSpec {
        module: u.module().to_string(),
        files: u.rtl_paths(&root).unwrap(),
        params: u.rtl_params(),
        ports: u.port_defs(),
        x: XMode::Zero,
    };
    let exe = build_native(&spec, &tex_cosim::cache_dir(), 1).unwrap_or_else(|e| panic!("{e}"));
    let dir = tex_cosim::cache_dir().join(format!("native-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (inputs, care, model) = record(3);
    let f = dir.join("contour.replay");
    write_replay(&f, &spec.ports, &inputs, &care, tex_vectors::RESET_CYCLES).unwrap();
    let runs = run_native(&exe, &f, 2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(runs.len(), 2);
    for r in &runs {
        assert_eq!(r.checksum, model, "replay checksum {:016x}, model {model:016x}", r.checksum);
    }
    // Other inputs (another stimulus seed) under the same care masks: another checksum.
    let (other, _, other_model) = record(4);
    assert_ne!(other_model, model);
    write_replay(&f, &spec.ports, &other, &care, tex_vectors::RESET_CYCLES).unwrap();
    let runs = run_native(&exe, &f, 1).unwrap_or_else(|e| panic!("{e}"));
    assert_ne!(runs[0].checksum, model, "a replay of other inputs gave the model's checksum");
    let _ = std::fs::remove_dir_all(&dir);
}
