//! Runs the fast functional path over a scene's fragments `R` times and prints a hash of
//! the colours, so a faster path is seen to give the same bits:
//! `valgrind --tool=callgrind --toggle-collect='*run_avx2*'` of it counts the instructions
//! of the path alone (docs/ARCHITECTURE.md section 11, "The fast functional path").
//!
//! `cargo run --release -p tex_func --example fast_profile -- scenes/default.json 3` (it also
//! prints the runs' samples a second, for alternated runs against another build; a third
//! argument runs that many threads through `Fast::run_threads`; a fourth, `PAUSE_MS`,
//! sleeps that long before each run and prints the median run's time instead, which is how
//! an idle thread pool wakes: docs/ARCHITECTURE.md section 11, "Threads").
use std::hash::{Hash, Hasher};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map(String::as_str).unwrap_or("scenes/default.json");
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    // Optional third argument: threads, through `Fast::run_threads`.
    let threads: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    // Optional fourth argument: a pause in milliseconds before each run.
    let pause: Option<u64> = args.get(4).and_then(|s| s.parse().ok());
    let s = match tex_scene::Scene::load(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(e) => {
            // The loader's errors name the file.
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let cfg = tex_func::pipeline::PipeConfig::default();
    let cfg = tex_func::pipeline::PipeConfig { addr: cfg.addr.fitted_to(s.scene.planes.len()), ..cfg };
    let pipe = match tex_func::pipeline::render(&s, &cfg) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{path}: {e}");
            std::process::exit(1);
        }
    };
    let fast = tex_func::fast::Fast::new(&cfg, &pipe.programmed);
    let mut out = vec![[0u32; 4]; pipe.fragments.len()];
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let run = |out: &mut [[u32; 4]]| {
        if threads > 1 {
            fast.run_threads(&pipe.fragments, out, threads);
        } else {
            fast.run(&pipe.fragments, out);
        }
    };
    if let Some(ms) = pause {
        let mut t: Vec<f64> = (0..reps.max(1))
            .map(|_| {
                std::thread::sleep(std::time::Duration::from_millis(ms));
                let t0 = std::time::Instant::now();
                run(&mut out);
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        out.hash(&mut h);
        println!("{} fragments, hash {:016x}", pipe.fragments.len(), h.finish());
        println!(
            "median run {:.3} ms after a {ms} ms pause, {} runs, {threads} thread(s)",
            t[t.len() / 2] * 1e3,
            t.len()
        );
        return;
    }
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        run(&mut out);
    }
    let secs = t0.elapsed().as_secs_f64();
    // Every run gives the same colours: one hash, outside the runs the profile differences.
    out.hash(&mut h);
    println!("{} fragments, {reps} runs, hash {:016x}", pipe.fragments.len(), h.finish());
    // Wall time is for alternated runs against another build (a benchmark, not a test):
    // `tmu bench --units functional` is the reported figure.
    let on = if threads > 1 { format!("{threads} threads") } else { "one thread".into() };
    println!("{:.2} M samples/s on {on}", (pipe.fragments.len() * reps) as f64 / secs / 1e6);
}
