//! `tmu bench`: speed, measured as ratios in the same run (never asserted in a test).
//!
//! - Each unit's cycle model against the same RTL in Verilator, both replaying the same
//!   recorded inputs (the model through its typed ports, Verilator through the C ABI):
//!   cycles per second and the ratio; and the same RTL built by Verilator at its best
//!   (`-O3`, fast X, `-CFLAGS -O3`, 1 and on the pipe also 2 threads) with a generated C++
//!   main replaying the inputs from memory (tex_cosim::native), whose checksum of every
//!   cycle's outputs must equal the model's.
//! - The functional bit-exact pipeline on a scene, its reference path (the stage
//!   functions) and its fast path (`tex_func::fast`) on the same fragments: trilinear
//!   samples per second on one thread and on all cores, and their ratio; the two outputs
//!   must be equal every repeat, or this fails; and Mesa llvmpipe's trilinear sampling
//!   rate on 1 and all threads (`tools/llvmpipe_bench`, built here with `cc` against EGL
//!   and GLES 3), with the fast path's ratio to it, or a line saying why it could not run.
//!
//! Every figure is the median of `repeats` runs: the machines are shared and noisy.

use anyhow::{anyhow, bail, Result};
use std::path::Path;
use std::time::Instant;
use tex_cosim::RtlModel;
use tex_sim::{Dir, Stimulus, Unit};

/// The fast path's back-to-back calls a timing on `n` fragments: at least 2^22 samples in
/// all, at most 4096 calls.
pub(crate) fn fast_batch(n: usize) -> usize {
    (1usize << 22).div_ceil(n.max(1)).min(1 << 12)
}

/// Seconds a call of `call` on `n` fragments: one untimed call, then [`fast_batch`] calls
/// back to back, as llvmpipe_bench draws its frames. Timed one call at a time, two threads
/// on the default scene measured little faster than one; on this host a sleeping thread
/// sometimes takes milliseconds to run once signalled, longer than such a call
/// (`tools/wake_latency`; docs/ARCHITECTURE.md section 11, "Threads").
pub(crate) fn time_fast(n: usize, mut call: impl FnMut()) -> f64 {
    call();
    let batch = fast_batch(n);
    let t0 = Instant::now();
    for _ in 0..batch {
        call();
    }
    t0.elapsed().as_secs_f64() / batch as f64
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// The units `tmu bench` measures, and the functional pipeline (`functional`).
pub const BENCH_UNITS: [&str; 5] = ["addr_gen", "trilinear", "contour", "pipe", "functional"];

/// One unit's speeds, cycles per second, medians over the repeats.
struct Speeds {
    model: f64,
    harness: f64,
    /// Verilator -O3 with a generated C++ main: (threads, cycles/s).
    native: Vec<(u32, f64)>,
    checksum: u64,
}

/// Records `cycles` inputs of a unit under its stimulus, then times the model, the RTL
/// through the co-simulation harness and the RTL built stand-alone with a generated C++
/// main on each of `threads` (tex_cosim::native), all replaying them. The stand-alone
/// program's checksum of every cycle's outputs (under the model's care masks) must equal
/// the model's, every repeat, or this fails.
#[allow(clippy::too_many_arguments)]
fn unit_speed<U: Unit, S: Stimulus<U>>(
    name: &str,
    mut unit: U,
    mut stim: S,
    cycles: usize,
    repeats: usize,
    config: Option<serde_json::Value>,
    threads: &[u32],
    tmp: &Path,
) -> Result<Speeds> {
    use tex_cosim::native;
    unit.reset();
    let mut inputs = Vec::with_capacity(cycles);
    let mut care = Vec::with_capacity(cycles);
    let mut checksum = native::FOLD_INIT;
    for _ in 0..cycles {
        let i = stim.next();
        let o = unit.eval(&i);
        let c = unit.output_care(&o);
        checksum = native::fold_outputs(checksum, &unit.output_ports(&o), c.as_deref());
        care.push(c);
        stim.observe(&o);
        unit.tick(&i);
        inputs.push(i);
    }
    let model_s = time_model(&mut unit, &inputs, repeats);
    let dynu = tex_vectors::make_unit_with(name, 1, config.as_ref())?;
    let mut rtl = RtlModel::for_unit(dynu.as_ref(), &tex_cosim::repo_root())?;
    let ports = unit.port_defs();
    let in_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::In).collect();
    let out_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::Out).collect();
    let packed: Vec<Vec<tex_sim::Bits>> = inputs.iter().map(|i| unit.input_ports(i)).collect();
    let mut rtl_t = Vec::new();
    for _ in 0..repeats {
        rtl.reset(tex_vectors::RESET_CYCLES);
        let t0 = Instant::now();
        for p in &packed {
            for (k, &i) in in_idx.iter().enumerate() {
                rtl.set_port(i, &p[k]);
            }
            rtl.eval();
            for &i in &out_idx {
                std::hint::black_box(rtl.get_port(i));
            }
            rtl.clock();
        }
        rtl_t.push(t0.elapsed().as_secs_f64());
    }
    drop(rtl);
    let nat = native_speeds(name, &unit, &packed, &care, checksum, config.as_ref(), threads, repeats, tmp)?;
    Ok(Speeds { model: cycles as f64 / model_s, harness: cycles as f64 / median(rtl_t), native: nat, checksum })
}

pub fn bench(scene: &Path, like: &Path, cycles: usize, repeats: usize, units: &str) -> Result<()> {
    crate::cmd_units::check_cycles(cycles as u64, true)?;
    let units: Vec<&str> = units.split(',').map(str::trim).collect();
    if let Some(u) = units.iter().find(|u| !BENCH_UNITS.contains(u)) {
        bail!("--units: no unit {u:?} (expected a comma-separated list of {})", BENCH_UNITS.join(", "));
    }
    let repeats = repeats.max(1);
    let tmp = std::env::temp_dir().join(format!("tmu_bench_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| anyhow!("{}: {e}", tmp.display()))?;
    let r = bench_in(scene, like, cycles, repeats, &units, &tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    r
}

fn bench_in(scene: &Path, like: &Path, cycles: usize, repeats: usize, units: &[&str], tmp: &Path) -> Result<()> {
    let want = |u: &str| units.contains(&u);
    // Both functional scenes load before anything is timed: a bad one fails at once, by name.
    let loaded =
        if want("functional") { Some((tex_scene::Scene::load(scene)?, tex_scene::Scene::load(like)?)) } else { None };
    let version = tex_cosim::verilator_version()?;
    let mut rows: Vec<(&str, Speeds)> = Vec::new();
    if want("addr_gen") {
        let c = tex_addr_gen::AddrConfig::default();
        let s = unit_speed(
            "addr_gen",
            tex_addr_gen::unit::AddrGenUnit::new(c),
            tex_addr_gen::unit::RandomStimulus::new(c, 1),
            cycles,
            repeats,
            None,
            &[1],
            tmp,
        )?;
        rows.push(("addr_gen", s));
    }
    if want("trilinear") {
        let c = tex_trilinear::AluConfig::default();
        let s = unit_speed(
            "trilinear",
            tex_trilinear::TrilinearUnit::new(c),
            tex_trilinear::unit::RandomStimulus::new(c, 1),
            cycles,
            repeats,
            None,
            &[1],
            tmp,
        )?;
        rows.push(("trilinear", s));
    }
    if want("contour") {
        let c = tex_contour::ContourConfig::default();
        let s = unit_speed(
            "contour",
            tex_contour::ContourUnit::new(c),
            tex_contour::unit::RandomStimulus::new(c, 1),
            cycles,
            repeats,
            None,
            &[1],
            tmp,
        )?;
        rows.push(("contour", s));
    }
    if want("pipe") {
        // The whole pipeline on the bench scene's fragments (16x16 screen tiles, the
        // main job's order), default configuration, memory model on the port.
        let sc = tex_vectors::PipeSession {
            pipe: tex_pipe::PipeConfig::default(),
            scene: Some(std::path::absolute(scene)?.display().to_string()),
            window: None,
            tile: 16,
            ready_percent: 100,
            layout: Default::default(),
        };
        let cfg = serde_json::to_value(&sc)?;
        let stim = tex_vectors::units::pipe_stimulus(&sc).map_err(|e| anyhow!("{}: {e}", scene.display()))?;
        let s = unit_speed(
            "pipe",
            tex_pipe::PipeUnit::new(sc.pipe).map_err(|e| anyhow!(e))?,
            stim,
            cycles,
            repeats,
            Some(cfg),
            &[1, 2],
            tmp,
        )?;
        rows.push(("pipe", s));
    }
    if !rows.is_empty() {
        println!("cycle models against {version} on the same recorded inputs ({cycles} cycles, median of {repeats}):");
        println!("  harness: the co-simulation library (verilator -O3, g++ -O1), an FFI call per port per cycle");
        println!(
            "  vl_O3_Nt: verilator {} (make {}), a generated C++ main replaying the inputs from memory",
            tex_cosim::native::verilator_flags(0).join(" ").replace("--threads 0", "--threads N"),
            tex_cosim::native::MAKE_OPT.join(" ")
        );
        println!(
            "{:>10} {:>13} {:>13} {:>13} {:>13} {:>13} {:>13}",
            "unit", "model_cyc/s", "harness_cyc/s", "vl_O3_1t", "vl_O3_2t", "model/harness", "model/best"
        );
        for (n, s) in &rows {
            let nat = |t: u32| s.native.iter().find(|x| x.0 == t).map(|x| x.1);
            let col = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.0}"));
            let best = s.native.iter().map(|x| x.1).fold(s.harness, f64::max);
            println!(
                "{n:>10} {:>13.0} {:>13.0} {:>13} {:>13} {:>12.2}x {:>12.2}x",
                s.model,
                s.harness,
                col(nat(1)),
                col(nat(2)),
                s.model / s.harness,
                s.model / best
            );
        }
        for (n, s) in &rows {
            let t: Vec<String> = s.native.iter().map(|x| format!("{}t", x.0)).collect();
            println!(
                "  {n}: replay checksum {:016x} of the model's outputs = Verilator -O3 C++ main ({}), every repeat",
                s.checksum,
                t.join(", ")
            );
        }
    }
    let Some((main_scene, like_scene)) = loaded else {
        return Ok(());
    };
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let d = functional_speeds(scene, &main_scene, repeats, threads)?;
    println!(
        "\nfunctional bit-exact pipeline (address generator + texel memory + trilinear ALU + contour unit), {}: {} fragments, median of {repeats}:",
        scene.display(),
        d.fragments
    );
    d.print(threads);
    // llvmpipe's own workload, drawn by this pipeline: the like-for-like ratio.
    let l = functional_speeds(like, &like_scene, repeats, threads)?;
    println!(
        "\nthe same on {}, the scene for the like-for-like ratio to llvmpipe (--like-llvmpipe): {} fragments:",
        like.display(),
        l.fragments
    );
    l.print(threads);
    match llvmpipe_speed(tmp, threads, repeats) {
        Ok((renderer, l1, ln)) => {
            println!(
                "  Mesa {renderer}, GL_LINEAR_MIPMAP_LINEAR, one sample a pixel of a 2048x2048 receding plane (tools/llvmpipe_bench): {l1:.2} M/s on 1 thread, {ln:.2} M/s on {threads}"
            );
            println!(
                "  fast / llvmpipe, the same workload ({}): {:.2}x on 1 thread, {:.2}x on {threads}; with the fast path on {}: {:.2}x, {:.2}x (llvmpipe samples in its own f32 and 8-bit arithmetic, not these widths)",
                like.display(),
                l.fast.0 / l1,
                l.fast.1 / ln,
                scene.display(),
                d.fast.0 / l1,
                d.fast.1 / ln
            );
        }
        Err(why) => println!("  Mesa llvmpipe: not measured: {why}"),
    }
    Ok(())
}

/// The functional pipeline's reference and fast paths on one scene's fragments: samples
/// per second (millions) on 1 and `threads` threads, medians of `repeats`.
struct FuncSpeeds {
    fragments: usize,
    /// The fast path's back-to-back calls a timing, after one untimed.
    batch: usize,
    reference: (f64, f64),
    fast: (f64, f64),
}

impl FuncSpeeds {
    fn print(&self, threads: usize) {
        let ((r1, rn), (f1, fnn)) = (self.reference, self.fast);
        println!("{:>22} {:>16} {:>16} {:>8}", "path", "1 thread M/s", format!("{threads} threads M/s"), "scaling");
        println!("{:>22} {r1:>16.2} {rn:>16.2} {:>7.2}x", "reference (stages)", rn / r1);
        println!("{:>22} {f1:>16.2} {fnn:>16.2} {:>7.2}x", "fast (tex_func::fast)", fnn / f1);
        println!(
            "  fast / reference: {:.2}x on 1 thread, {:.2}x on {threads}; outputs equal bit for bit, every repeat",
            f1 / r1,
            fnn / rn
        );
        println!(
            "  (the fast path: each timing {} back-to-back call{} after one untimed, as llvmpipe_bench draws its frames)",
            self.batch,
            if self.batch == 1 { "" } else { "s" }
        );
    }
}

/// Times both paths on the fragments of `s` (loaded from `scene`), one after the other
/// each repeat (the fast path in batches of back-to-back calls); fails unless their outputs
/// are equal every repeat.
fn functional_speeds(scene: &Path, s: &tex_scene::LoadedScene, repeats: usize, threads: usize) -> Result<FuncSpeeds> {
    let cfg = tex_func::pipeline::PipeConfig::default();
    let cfg = tex_func::pipeline::PipeConfig { addr: cfg.addr.fitted_to(s.scene.planes.len()), ..cfg };
    let pipe = tex_func::pipeline::render(s, &cfg).map_err(|e| anyhow!("{}: {e}", scene.display()))?;
    let frags = &pipe.fragments;
    if frags.is_empty() {
        bail!("{}: no fragments on screen: the functional pipeline has nothing to time", scene.display());
    }
    let planes: Vec<&tex_addr_gen::PlaneState> = pipe.programmed.planes.iter().map(|p| &p.state).collect();
    let mem = &pipe.programmed.memory;
    let table = &pipe.programmed.class_table;
    // The reference path: the stage functions the cycle models and the RTL follow.
    let reference = |chunk: &[tex_scene::Fragment], out: &mut [[u32; 4]]| {
        for (f, o) in chunk.iter().zip(out.iter_mut()) {
            let a = tex_addr_gen::addr_gen(&cfg.addr, planes[f.plane as usize], f.x, f.y);
            *o = tex_func::pipeline::shade(&cfg, mem, table, &a);
        }
    };
    let fast = tex_func::fast::Fast::new(&cfg, &pipe.programmed);
    let mut want = vec![[0u32; 4]; frags.len()];
    let mut got = vec![[0u32; 4]; frags.len()];
    // Times [reference 1 thread, reference all, fast 1 thread, fast all]; the fast path's
    // by `time_fast`.
    let mut t: [Vec<f64>; 4] = Default::default();
    for _ in 0..repeats {
        let t0 = Instant::now();
        reference(frags, &mut want);
        t[0].push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        let per = frags.len().div_ceil(threads).max(1);
        std::thread::scope(|sc| {
            for (f, o) in frags.chunks(per).zip(want.chunks_mut(per)) {
                sc.spawn(move || reference(f, o));
            }
        });
        t[1].push(t0.elapsed().as_secs_f64());
        got.fill([0; 4]);
        t[2].push(time_fast(frags.len(), || fast.run(frags, &mut got)));
        if got != want {
            bail!("{}: the fast path differs from the reference path (1 thread)", scene.display());
        }
        got.fill([0; 4]);
        t[3].push(time_fast(frags.len(), || fast.run_threads(frags, &mut got, threads)));
        if got != want {
            bail!("{}: the fast path differs from the reference path ({threads} threads)", scene.display());
        }
    }
    std::hint::black_box(&got);
    let n = frags.len() as f64;
    let [r1, rn, f1, fnn] = t.map(|v| n / median(v) / 1e6);
    Ok(FuncSpeeds { fragments: frags.len(), batch: fast_batch(frags.len()), reference: (r1, rn), fast: (f1, fnn) })
}

/// Mesa llvmpipe's trilinear samples per second (millions) on 1 and `threads` threads,
/// medians of `repeats` runs of `tools/llvmpipe_bench/llvmpipe_bench.c` (built here with
/// the system C compiler against EGL and GLES 3), and its GL_RENDERER. Err says why it
/// could not run.
fn llvmpipe_speed(tmp: &Path, threads: usize, repeats: usize) -> Result<(String, f64, f64), String> {
    let src = tmp.join("llvmpipe_bench.c");
    let exe = tmp.join("llvmpipe_bench");
    std::fs::write(&src, include_str!("../../../tools/llvmpipe_bench/llvmpipe_bench.c"))
        .map_err(|e| format!("{}: {e}", src.display()))?;
    let cc = std::process::Command::new("cc")
        .args(["-O2", "-o"])
        .arg(&exe)
        .arg(&src)
        .args(["-lEGL", "-lGLESv2"])
        .output()
        .map_err(|e| format!("cannot run cc: {e}"))?;
    if !cc.status.success() {
        let err = String::from_utf8_lossy(&cc.stderr);
        let first = err.lines().find(|l| l.contains("error")).unwrap_or("cc failed").trim().to_string();
        return Err(format!(
            "{first} (Debian: apt-get install -y libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri)"
        ));
    }
    let mut renderer = String::new();
    let mut rate = |t: usize| -> Result<f64, String> {
        let mut v = Vec::new();
        for _ in 0..repeats {
            let o = std::process::Command::new(&exe)
                .args(["2048", "2048", "20"])
                .env("GALLIUM_DRIVER", "llvmpipe")
                // 0: rasterise on the calling thread, one thread in all (1 would add a
                // worker thread beside it).
                .env("LP_NUM_THREADS", if t == 1 { "0".to_string() } else { t.to_string() })
                .output()
                .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
            let out = String::from_utf8_lossy(&o.stdout);
            if !o.status.success() {
                return Err(String::from_utf8_lossy(&o.stderr).trim().to_string());
            }
            for l in out.lines() {
                if let Some(r) = l.strip_prefix("renderer ") {
                    renderer = r.to_string();
                }
                if let Some(r) = l.strip_prefix("samples_per_s ") {
                    v.push(r.parse::<f64>().map_err(|e| format!("llvmpipe_bench printed {r:?}: {e}"))? / 1e6);
                }
            }
        }
        if v.len() != repeats {
            return Err("llvmpipe_bench printed no rate".into());
        }
        Ok(median(v))
    };
    let l1 = rate(1)?;
    let ln = rate(threads)?;
    if !renderer.starts_with("llvmpipe") {
        return Err(format!("the GL renderer is {renderer:?}, not llvmpipe"));
    }
    Ok((renderer, l1, ln))
}

/// One frame size of `tmu bench-frames`: medians over the repeats.
#[derive(Clone, Debug)]
pub struct FrameRow {
    pub seconds: f64,
    pub peak_rss_bytes: u64,
}

/// Runs `tmu <command> scene --size WxH` as a child process and returns its wall time and
/// peak resident set (the kernel's `ru_maxrss` of that child alone, from `wait4`).
fn child_run(command: &str, scene: &Path, size: (u32, u32), out: &Path) -> Result<(f64, u64)> {
    let exe = std::env::current_exe().map_err(|e| anyhow!("cannot find the tmu binary: {e}"))?;
    let mut cmd = std::process::Command::new(exe);
    cmd.arg(command).arg(scene).arg("--size").arg(format!("{}x{}", size.0, size.1));
    match command {
        "run" => cmd.arg("--out").arg(out),
        _ => cmd.arg("-o").arg(out.join("reference.png")),
    };
    cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped());
    let t = Instant::now();
    let child = cmd.spawn().map_err(|e| anyhow!("cannot start tmu {command}: {e}"))?;
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value; wait4 fills it for the child it reaps.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: pid is our own child, not yet waited for; status and ru outlive the call.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    let secs = t.elapsed().as_secs_f64();
    if r != pid {
        anyhow::bail!("wait4 on tmu {command}: {}", std::io::Error::last_os_error());
    }
    if !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        let mut err = String::new();
        if let Some(mut e) = child.stderr {
            use std::io::Read as _;
            let _ = e.read_to_string(&mut err);
        }
        anyhow::bail!("tmu {command} at {}x{} failed: {}", size.0, size.1, err.trim());
    }
    // Linux gives ru_maxrss in KiB.
    Ok((secs, ru.ru_maxrss as u64 * 1024))
}

/// `tmu bench-frames`: peak memory and time of a whole command at growing frame sizes, each
/// run in its own process (the median of `repeats`). Memory must stay flat and time grow
/// with the pixels; the table says so in its last columns.
pub fn frames(scene: &Path, sizes: &str, command: &str, repeats: usize) -> Result<Vec<FrameRow>> {
    if !["run", "render"].contains(&command) {
        anyhow::bail!("--command {command}: expected run or render");
    }
    let sizes: Vec<(u32, u32)> =
        sizes.split(',').map(|s| crate::cmd_scene::parse_size(s.trim())).collect::<Result<_>>()?;
    let out = std::env::temp_dir().join(format!("tmu_bench_frames_{}", std::process::id()));
    std::fs::create_dir_all(&out).map_err(|e| anyhow!("{}: {e}", out.display()))?;
    println!(
        "tmu {command} {} at each size, its own process, median of {} (the machine is shared: read ratios)",
        scene.display(),
        repeats.max(1)
    );
    println!(
        "{:>12} {:>10} {:>9} {:>12} {:>13} {:>10}",
        "size", "Mpixels", "seconds", "s/Mpixel", "peak RSS MiB", "B/pixel"
    );
    let mut rows = Vec::new();
    for &size in &sizes {
        let mut t = Vec::new();
        let mut m = Vec::new();
        for _ in 0..repeats.max(1) {
            let (s, rss) = child_run(command, scene, size, &out)?;
            t.push(s);
            m.push(rss as f64);
        }
        let row = FrameRow { seconds: median(t), peak_rss_bytes: median(m) as u64 };
        let mp = size.0 as f64 * size.1 as f64 / 1e6;
        println!(
            "{:>12} {:>10.2} {:>9.2} {:>12.3} {:>13.1} {:>10.2}",
            format!("{}x{}", size.0, size.1),
            mp,
            row.seconds,
            row.seconds / mp,
            row.peak_rss_bytes as f64 / (1 << 20) as f64,
            row.peak_rss_bytes as f64 / (mp * 1e6)
        );
        rows.push(row);
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(rows)
}

/// Median seconds of `repeats` runs of the model from reset over the recorded `inputs`
/// (eval and tick each cycle, nothing else).
pub(crate) fn time_model<U: Unit>(unit: &mut U, inputs: &[U::Inputs], repeats: usize) -> f64 {
    let mut t = Vec::new();
    let mut sink = 0u64;
    for _ in 0..repeats.max(1) {
        unit.reset();
        let t0 = Instant::now();
        for i in inputs {
            let o = unit.eval(i);
            sink = sink.wrapping_add(std::hint::black_box(&o) as *const _ as u64 & 1);
            unit.tick(i);
        }
        t.push(t0.elapsed().as_secs_f64());
    }
    std::hint::black_box(sink);
    median(t)
}

/// The unit's RTL built stand-alone by Verilator -O3 with a generated C++ main
/// (tex_cosim::native) on each of `threads`, replaying `packed` (every cycle's input
/// ports) `repeats` times: (threads, median cycles/s). The program's checksum of every
/// cycle's outputs under `care` must equal `checksum` (the model's), every repeat, or
/// this fails.
#[allow(clippy::too_many_arguments)]
pub(crate) fn native_speeds<U: Unit>(
    name: &str,
    unit: &U,
    packed: &[Vec<tex_sim::Bits>],
    care: &[Option<Vec<tex_sim::Bits>>],
    checksum: u64,
    config: Option<&serde_json::Value>,
    threads: &[u32],
    repeats: usize,
    tmp: &Path,
) -> Result<Vec<(u32, f64)>> {
    use tex_cosim::native;
    let cycles = packed.len();
    let dynu = tex_vectors::make_unit_with(name, 1, config)?;
    let ports = unit.port_defs();
    let replay = tmp.join(format!("{name}.replay"));
    native::write_replay(&replay, &ports, packed, care, tex_vectors::RESET_CYCLES)?;
    let root = tex_cosim::repo_root();
    let spec = tex_cosim::BuildSpec {
        module: dynu.module().to_string(),
        files: dynu.rtl_paths(&root).map_err(|e| anyhow!("{name}: generated RTL: {e}"))?,
        params: dynu.rtl_params(),
        ports: ports.clone(),
        x: tex_cosim::XMode::Zero,
    };
    let mut nat = Vec::new();
    for &t in threads {
        let exe = native::build_native(&spec, &tex_cosim::cache_dir(), t)?;
        let runs = native::run_native(&exe, &replay, repeats)?;
        if let Some((r, bad)) = runs.iter().enumerate().find(|(_, r)| r.checksum != checksum) {
            bail!(
                "{name}: Verilator -O3 --threads {t} replay {} of {repeats}: output checksum {:016x}, the model's is {checksum:016x} ({cycles} cycles)",
                r + 1,
                bad.checksum
            );
        }
        nat.push((t, median(runs.iter().map(|r| r.cycles_per_s).collect())));
    }
    let _ = std::fs::remove_file(&replay);
    Ok(nat)
}
