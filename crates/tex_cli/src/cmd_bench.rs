//! `tmu bench`: speed, measured as ratios in the same run (never asserted in a test).
//!
//! - Each unit's cycle model against the same RTL in Verilator, both replaying the same
//!   recorded inputs (the model through its typed ports, Verilator through the C ABI):
//!   cycles per second and the ratio.
//! - The functional bit-exact pipeline on a scene: fragments (trilinear samples) per
//!   second on one thread and on all cores.
//!
//! Every figure is the median of `repeats` runs: the machines are shared and noisy.

use anyhow::{anyhow, Result};
use std::path::Path;
use std::time::Instant;
use tex_cosim::RtlModel;
use tex_sim::{Dir, Stimulus, Unit};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Records `cycles` inputs of a unit under its stimulus, then times the model and the RTL
/// replaying them. Returns (model cycles/s, RTL cycles/s).
fn unit_speed<U: Unit, S: Stimulus<U>>(
    name: &str,
    mut unit: U,
    mut stim: S,
    cycles: usize,
    repeats: usize,
    config: Option<serde_json::Value>,
) -> Result<(f64, f64)> {
    unit.reset();
    let mut inputs = Vec::with_capacity(cycles);
    for _ in 0..cycles {
        let i = stim.next();
        let o = unit.eval(&i);
        stim.observe(&o);
        unit.tick(&i);
        inputs.push(i);
    }
    let mut model_t = Vec::new();
    let mut sink = 0u64;
    for _ in 0..repeats {
        unit.reset();
        let t0 = Instant::now();
        for i in &inputs {
            let o = unit.eval(i);
            sink = sink.wrapping_add(std::hint::black_box(&o) as *const _ as u64 & 1);
            unit.tick(i);
        }
        model_t.push(t0.elapsed().as_secs_f64());
    }
    std::hint::black_box(sink);
    let dynu = tex_vectors::make_unit_with(name, 1, config.as_ref())?;
    let mut rtl = RtlModel::for_unit(dynu.as_ref(), &tex_cosim::repo_root())?;
    let ports = unit.port_defs();
    let in_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::In).collect();
    let out_idx: Vec<usize> = (0..ports.len()).filter(|&i| ports[i].dir == Dir::Out).collect();
    let packed: Vec<Vec<tex_sim::Bits>> = inputs.iter().map(|i| unit.input_ports(i)).collect();
    let mut rtl_t = Vec::new();
    for _ in 0..repeats {
        rtl.reset(4);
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
    Ok((cycles as f64 / median(model_t), cycles as f64 / median(rtl_t)))
}

pub fn bench(scene: &Path, cycles: usize, repeats: usize) -> Result<()> {
    crate::cmd_units::check_cycles(cycles as u64, true)?;
    let repeats = repeats.max(1);
    println!(
        "cycle models against {} on the same recorded inputs ({cycles} cycles, median of {repeats}):",
        tex_cosim::verilator_version()?
    );
    println!("{:>10} {:>16} {:>16} {:>8}", "unit", "model_cyc/s", "verilator_cyc/s", "ratio");
    let rows = [
        ("addr_gen", {
            let c = tex_addr_gen::AddrConfig::default();
            unit_speed(
                "addr_gen",
                tex_addr_gen::unit::AddrGenUnit::new(c),
                tex_addr_gen::unit::RandomStimulus::new(c, 1),
                cycles,
                repeats,
                None,
            )?
        }),
        ("trilinear", {
            let c = tex_trilinear::AluConfig::default();
            unit_speed(
                "trilinear",
                tex_trilinear::TrilinearUnit::new(c),
                tex_trilinear::unit::RandomStimulus::new(c, 1),
                cycles,
                repeats,
                None,
            )?
        }),
        ("contour", {
            let c = tex_contour::ContourConfig::default();
            unit_speed(
                "contour",
                tex_contour::ContourUnit::new(c),
                tex_contour::unit::RandomStimulus::new(c, 1),
                cycles,
                repeats,
                None,
            )?
        }),
        ("pipe", {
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
            unit_speed(
                "pipe",
                tex_pipe::PipeUnit::new(sc.pipe).map_err(|e| anyhow!(e))?,
                stim,
                cycles,
                repeats,
                Some(cfg),
            )?
        }),
    ];
    for (n, (m, r)) in rows {
        println!("{n:>10} {m:>16.0} {r:>16.0} {:>7.1}x", m / r);
    }

    let s = tex_scene::Scene::load(scene)?;
    let cfg = tex_func::pipeline::PipeConfig::default();
    let pipe = tex_func::pipeline::render(&s, &cfg).map_err(|e| anyhow!("{}: {e}", scene.display()))?;
    let frags: Vec<(u32, u32, usize)> = pipe.fragments.iter().map(|f| (f.x, f.y, f.plane as usize)).collect();
    let planes: Vec<tex_addr_gen::PlaneState> = pipe.programmed.planes.iter().map(|p| p.state.clone()).collect();
    let mem = &pipe.programmed.memory;
    let table = &pipe.programmed.class_table;
    let run = |chunk: &[(u32, u32, usize)]| -> u64 {
        let mut acc = 0u64;
        for &(x, y, p) in chunk {
            let a = tex_addr_gen::addr_gen(&cfg.addr, &planes[p], x, y);
            let c = tex_func::pipeline::shade(&cfg, mem, table, &a);
            acc = acc.wrapping_add(c[0] as u64 + c[3] as u64);
        }
        acc
    };
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let mut one = Vec::new();
    let mut all = Vec::new();
    for _ in 0..repeats {
        let t0 = Instant::now();
        std::hint::black_box(run(&frags));
        one.push(t0.elapsed().as_secs_f64());
        let t1 = Instant::now();
        let per = frags.len().div_ceil(threads);
        std::thread::scope(|sc| {
            let hs: Vec<_> = frags.chunks(per).map(|c| sc.spawn(move || run(c))).collect();
            for h in hs {
                std::hint::black_box(h.join().expect("worker"));
            }
        });
        all.push(t1.elapsed().as_secs_f64());
    }
    let n = frags.len() as f64;
    let (r1, rn) = (n / median(one), n / median(all));
    println!(
        "\nfunctional bit-exact pipeline (address generator + texel memory + trilinear ALU + contour unit), {}: {} fragments, median of {repeats}:",
        scene.display(),
        frags.len()
    );
    println!("  1 thread : {:.2} M trilinear samples/s", r1 / 1e6);
    println!("  {threads} threads: {:.2} M trilinear samples/s ({:.2}x)", rn / 1e6, rn / r1);
    Ok(())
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
