//! Runs the fast functional path over a scene's fragments `R` times and prints a hash of
//! the outputs: `valgrind --tool=callgrind` of R = 1 and R = 3 gives the instructions of
//! one sample without the setup (docs/ARCHITECTURE.md section 11).
//!
//! `cargo run --release -p tex_func --example fast_profile -- scenes/default.json 3`
use std::hash::{Hash, Hasher};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map(String::as_str).unwrap_or("scenes/default.json");
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let s = match tex_scene::Scene::load(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{path}: {e}");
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
    if std::env::var_os("STATS").is_some() {
        stats(&pipe.fragments);
    }
    let fast = tex_func::fast::Fast::new(&cfg, &pipe.programmed);
    let mut out = vec![[0u32; 4]; pipe.fragments.len()];
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for _ in 0..reps {
        fast.run(&pipe.fragments, &mut out);
    }
    // Every run gives the same colours: one hash, outside the runs the profile differences.
    out.hash(&mut h);
    println!("{} fragments, {reps} runs, hash {:016x}", pipe.fragments.len(), h.finish());
}
#[allow(dead_code)]
fn stats(f: &[tex_scene::Fragment]) {
    let mut uni = 0;
    for b in f.chunks_exact(8) {
        if b.iter().all(|g| g.plane == b[0].plane) {
            uni += 1;
        }
    }
    let mut counts = std::collections::BTreeMap::new();
    for g in f {
        *counts.entry(g.plane).or_insert(0) += 1;
    }
    eprintln!("uniform blocks {uni} of {}; per plane {counts:?}; first {:?}", f.len() / 8, &f[..4]);
}
