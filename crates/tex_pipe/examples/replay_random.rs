//! Replays recorded random traffic through the pipeline model, eval then tick each cycle
//! as the lock-step and benchmark loops drive it: the program behind docs/ARCHITECTURE.md
//! 11's instruction counts ("Cycle model speed"), run under
//! `valgrind --tool=callgrind target/release/examples/replay_random 20000 3`.
//! Arguments: cycles to record (default 300000), replays (default 10).

use tex_sim::{Stimulus, Unit};

fn main() {
    let arg = |k: usize, d: usize| std::env::args().nth(k).map_or(Ok(d), |a| a.parse::<usize>());
    let (Ok(n), Ok(reps)) = (arg(1, 300_000), arg(2, 10)) else {
        eprintln!("replay_random: usage: replay_random [CYCLES] [REPLAYS] (whole numbers)");
        std::process::exit(2);
    };
    let cfg = tex_pipe::PipeConfig::default();
    let mut stim = tex_pipe::unit::PipeStimulus::random(cfg, 1);
    let mut unit = tex_pipe::PipeUnit::new(cfg).expect("the default config is valid");
    unit.reset();
    let mut inputs = Vec::with_capacity(n);
    for _ in 0..n {
        let i = stim.next();
        let o = unit.eval(&i);
        stim.observe(&o);
        unit.tick(&i);
        inputs.push(i);
    }
    let mut sink = 0u64;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        unit.reset();
        for i in &inputs {
            let o = unit.eval(i);
            // Every output port folded in: a change of any output on any cycle shows.
            for v in [
                o.in_ready as u64,
                o.out_valid as u64,
                o.out_rgbt[0] as u64
                    | (o.out_rgbt[1] as u64) << 8
                    | (o.out_rgbt[2] as u64) << 16
                    | (o.out_rgbt[3] as u64) << 24,
                o.out_id as u64,
                o.mem_req_valid as u64,
                o.mem_req_line,
                o.mem_req_id as u64,
                o.mem_rsp_ready as u64,
            ] {
                sink = (sink ^ v).wrapping_mul(0x100_0000_01b3);
            }
            unit.tick(i);
        }
    }
    let s = t0.elapsed().as_secs_f64();
    println!("{:.3} M cycles/s, output hash {sink:016x}", (n * reps) as f64 / s / 1e6);
}
