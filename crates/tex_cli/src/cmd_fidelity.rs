//! `tmu tradeoffs --speed`: the speed of each fidelity level on one scene, beside its
//! error (docs/ARCHITECTURE.md section 11, "Fidelity levels").
//!
//! Four ways to texture the same fragments, in the same order (`tmu run`'s 16x16 screen
//! tiles), rasterisation excluded from every one: the f64 reference (`tex_ref`), the
//! functional bit-exact path (`tex_func::fast`), the cycle model (`tex_pipe::PipeUnit`
//! replaying the recorded port inputs, memory answers included) and the RTL (Verilator -O3
//! with a generated C++ main replaying the same inputs). The last three give the same bits:
//! the fast path's colours equal the cycle model's, output for output, and the Verilator
//! program's checksum of every cycle's outputs equals the model's, every repeat, or the
//! command fails. So they share one error, the default row of the tradeoffs table.

use crate::cmd_bench::{median, native_speeds, time_fast, time_model};
use anyhow::{anyhow, bail, Result};
use std::path::Path;
use std::time::Instant;
use tex_cli::cmd_tradeoffs::Row;
use tex_ref::{ContourForm, RefOptions};
use tex_scene::Scene;
use tex_sim::{Stimulus, Unit};

/// Texturing speed of one level, fragments per second (median of the repeats).
pub struct Level {
    pub name: &'static str,
    pub what: String,
    pub frags_per_s: f64,
    /// Cycles per second, for the cycle-stepped levels.
    pub cycles_per_s: Option<f64>,
    /// Whether its colours are the fixed-point pipeline's (error: the default row's).
    pub fixed: bool,
}

/// Measures the four levels on `scene_path` and prints the table; `err` is the default
/// row of the tradeoffs table (the error of every fixed-point level).
pub fn fidelity(scene_path: &Path, repeats: usize, err: &Row) -> Result<()> {
    let repeats = repeats.max(1);
    let s = Scene::load(scene_path)?;
    if s.objects.is_some() {
        bail!("{}: --speed takes a scene of planes (the objects' table times its own routes)", scene_path.display());
    }
    let mut pipe_cfg = tex_pipe::PipeConfig::default();
    pipe_cfg.addr = pipe_cfg.addr.fitted_to(s.scene.planes.len());
    let cfg = pipe_cfg.functional(Default::default());
    let programmed = tex_addr_gen::driver::program_scene(&cfg.addr, &s, cfg.layout)
        .map_err(|e| anyhow!("{}: {e}", scene_path.display()))?;
    let tile = 16;
    let frags: Vec<tex_scene::Fragment> = tex_func::frame::bands(s.height(), tile)
        .flat_map(|rows| tex_func::frame::band_fragments(&s, rows, tile))
        .collect();
    if frags.is_empty() {
        bail!("{}: no fragments on screen", scene_path.display());
    }
    let n = frags.len() as f64;
    let mut levels = Vec::new();

    // The f64 reference.
    let opts = RefOptions { contour: ContourForm::Eq5, lod_mode: None };
    let mut t = Vec::new();
    let mut sink = 0.0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        for f in &frags {
            sink += tex_ref::sample_fragment(&s, f, &opts).rgbt[0];
        }
        t.push(t0.elapsed().as_secs_f64());
    }
    std::hint::black_box(sink);
    levels.push(Level {
        name: "f64 reference",
        what: "tex_ref::sample_fragment, 1 thread".into(),
        frags_per_s: n / median(t),
        cycles_per_s: None,
        fixed: false,
    });

    // The functional path, one thread and every core.
    let fast = tex_func::fast::Fast::new(&cfg, &programmed);
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let mut colours = vec![[0u32; 4]; frags.len()];
    let (mut t1, mut tn) = (Vec::new(), Vec::new());
    // Timed as `tmu bench` times this path (`time_fast`).
    for _ in 0..repeats {
        t1.push(time_fast(frags.len(), || fast.run(&frags, &mut colours)));
        tn.push(time_fast(frags.len(), || fast.run_threads(&frags, &mut colours, threads)));
    }
    levels.push(Level {
        name: "functional",
        what: "tex_func::fast, 1 thread".into(),
        frags_per_s: n / median(t1),
        cycles_per_s: None,
        fixed: true,
    });
    levels.push(Level {
        name: "functional",
        what: format!("tex_func::fast, {threads} threads"),
        frags_per_s: n / median(tn),
        cycles_per_s: None,
        fixed: true,
    });

    // The cycle model: record every cycle's inputs until the last colour is out.
    let addr_frags: Vec<_> = frags.iter().map(tex_func::pipeline::addr_gen_fragment).collect();
    let planes: Vec<tex_addr_gen::PlaneState> = programmed.planes.iter().map(|p| p.state.clone()).collect();
    let image: std::sync::Arc<[tex_texture::Rgbt]> = std::sync::Arc::from(programmed.memory.as_slice());
    let tc1 = std::sync::Arc::new(programmed.tc1.clone());
    let mut stim =
        tex_pipe::unit::PipeStimulus::list(pipe_cfg, 1, &planes, &programmed.class_table, image, tc1, addr_frags, 100);
    let mut unit = tex_pipe::PipeUnit::new(pipe_cfg).map_err(|e| anyhow!(e))?;
    unit.reset();
    let (mut inputs, mut care, mut out) = (Vec::new(), Vec::new(), 0usize);
    let mut checksum = tex_cosim::native::FOLD_INIT;
    // A pipeline that stalls for good would loop forever: no frame needs more than a
    // few thousand cycles per fragment (memory latency and jitter are bounded).
    let limit = 4096 * frags.len() + 100_000;
    while out < frags.len() {
        if inputs.len() >= limit {
            bail!("{}: the cycle model gave {out} of {} colours in {limit} cycles", scene_path.display(), frags.len());
        }
        let i = stim.next();
        let o = unit.eval(&i);
        if o.out_valid && i.out_ready {
            if o.out_rgbt != colours[out] {
                bail!(
                    "{}: fragment {out}: the cycle model gives {:?}, the functional path {:?}",
                    scene_path.display(),
                    o.out_rgbt,
                    colours[out]
                );
            }
            out += 1;
        }
        let c = unit.output_care(&o);
        checksum = tex_cosim::native::fold_outputs(checksum, &unit.output_ports(&o), c.as_deref());
        care.push(c);
        stim.observe(&o);
        unit.tick(&i);
        inputs.push(i);
    }
    let cycles = inputs.len() as f64;
    let model = cycles / time_model(&mut unit, &inputs, repeats);
    levels.push(Level {
        name: "cycle model",
        what: "tex_pipe::PipeUnit eval+tick, 1 thread".into(),
        frags_per_s: model * n / cycles,
        cycles_per_s: Some(model),
        fixed: true,
    });

    // The RTL, Verilator at its best.
    let sc = tex_vectors::PipeSession {
        pipe: pipe_cfg,
        scene: Some(std::path::absolute(scene_path)?.display().to_string()),
        window: None,
        tile,
        ready_percent: 100,
        layout: Default::default(),
    };
    let config = serde_json::to_value(&sc)?;
    let packed: Vec<Vec<tex_sim::Bits>> = inputs.iter().map(|i| unit.input_ports(i)).collect();
    drop(inputs);
    let tmp = std::env::temp_dir().join(format!("tmu_fidelity_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| anyhow!("{}: {e}", tmp.display()))?;
    let nat = native_speeds("pipe", &unit, &packed, &care, checksum, Some(&config), &[1, 2], repeats, &tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    let nat = nat?;
    for (th, cps) in nat {
        levels.push(Level {
            name: "RTL",
            what: format!("Verilator -O3 --threads {th}, C++ main"),
            frags_per_s: cps * n / cycles,
            cycles_per_s: Some(cps),
            fixed: true,
        });
    }

    println!(
        "\nfidelity levels on {}: {} fragments in 16x16 tiles, {} cycles; texturing only (no rasteriser), median of {repeats}",
        scene_path.display(),
        frags.len(),
        cycles as u64
    );
    println!(
        "  the fixed-point levels give the same bits: the fast path's colours = the cycle model's, output for output; \
         Verilator's output checksum = the model's, every repeat"
    );
    print!("{}", table(&levels, err));
    Ok(())
}

/// The table: level, how it runs, M fragments/s, M cycles/s, speed against the f64
/// reference, RGB max / mean error (LSB).
pub fn table(levels: &[Level], err: &Row) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let reference = levels.first().map_or(1.0, |l| l.frags_per_s);
    let _ = writeln!(
        s,
        "{:>13} {:<38} {:>11} {:>11} {:>9} {:>16}",
        "level", "how", "M frag/s", "M cycle/s", "x f64", "RGB max/mean LSB"
    );
    for l in levels {
        let cyc = l.cycles_per_s.map_or("-".to_string(), |c| format!("{:.3}", c / 1e6));
        let e = if l.fixed { format!("{:.3} / {:.3}", err.rgb_max, err.rgb_mean) } else { "0 (yardstick)".into() };
        let _ = writeln!(
            s,
            "{:>13} {:<38} {:>11.3} {:>11} {:>8.3}x {:>16}",
            l.name,
            l.what,
            l.frags_per_s / 1e6,
            cyc,
            l.frags_per_s / reference,
            e
        );
    }
    s
}
