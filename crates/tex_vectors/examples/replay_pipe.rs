//! Replays recorded traffic through the pipeline model, eval then tick each cycle as the
//! lock-step and benchmark loops drive it: the program behind docs/ARCHITECTURE.md 11's
//! instruction counts ("Cycle model speed"), run under callgrind:
//!
//! `valgrind --tool=callgrind target/release/examples/replay_pipe random 20000 3`
//!
//! Arguments: `random` (`PipeStimulus::random` traffic, seed 1, at the default
//! configuration: a memory-bound mix of gaps, backpressure and misses) or a scene file
//! (its fragments in 16x16 screen tiles with the memory model on the port, what `tmu
//! bench` times: the pipeline streams about a fragment a cycle); cycles to record
//! (default 300000); replays (default 10). It prints the speed and a hash of every output
//! port of every replayed cycle, so a faster model can be seen to give the same outputs.

use tex_sim::{Stimulus, Unit};

fn main() {
    if let Err(e) = run() {
        eprintln!("replay_pipe: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: replay_pipe random|SCENE [CYCLES] [REPLAYS] (whole numbers)";
    let num = |k: usize, d: usize| args.get(k).map_or(Ok(d), |a| a.parse::<usize>().map_err(|_| usage.to_string()));
    let (n, reps) = (num(1, 300_000)?, num(2, 10)?);
    let source = args.first().ok_or(usage)?;
    let cfg = tex_pipe::PipeConfig::default();
    let mut stim = if source == "random" {
        tex_pipe::unit::PipeStimulus::random(cfg, 1)
    } else {
        let path = std::path::absolute(source).map_err(|e| format!("{source}: {e}"))?;
        let sc = tex_vectors::PipeSession {
            pipe: cfg,
            scene: Some(path.display().to_string()),
            window: None,
            tile: 16,
            ready_percent: 100,
            layout: Default::default(),
        };
        tex_vectors::units::pipe_stimulus(&sc).map_err(|e| format!("{source}: {e}"))?
    };
    let mut unit = tex_pipe::PipeUnit::new(cfg)?;
    unit.reset();
    let mut inputs = Vec::with_capacity(n);
    for _ in 0..n {
        let i = stim.next();
        let o = unit.eval(&i);
        stim.observe(&o);
        unit.tick(&i);
        inputs.push(i);
    }
    let mut hash = 0u64;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        unit.reset();
        for i in &inputs {
            let o = unit.eval(i);
            let rgbt = o.out_rgbt.iter().enumerate().fold(0u64, |a, (k, &c)| a | (c as u64) << (8 * k));
            for v in [
                o.in_ready as u64,
                o.out_valid as u64,
                rgbt,
                o.out_id as u64,
                o.mem_req_valid as u64,
                o.mem_req_line,
                o.mem_req_id as u64,
                o.mem_rsp_ready as u64,
            ] {
                hash = (hash ^ v).wrapping_mul(0x100_0000_01b3);
            }
            unit.tick(i);
        }
    }
    let s = t0.elapsed().as_secs_f64();
    // The counters too (the last replay's): the miss split, stalls and fills must not move.
    // A closed stdout (`| head -1`) ends the report, not the program with a panic.
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{:.3} M cycles/s, output hash {hash:016x}", (n * reps) as f64 / s / 1e6)
        .and_then(|_| writeln!(out, "{:?}", unit.stats()));
    Ok(())
}
