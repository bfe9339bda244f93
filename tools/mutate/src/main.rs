//! `tmu-mutate`: runs every mutant of tools/mutate/mutants.json and reports how many the
//! co-simulation caught. Exits non-zero unless every mutant is caught.

use clap::Parser;
use std::path::PathBuf;
use tmu_mutate::{describe, load_mutants, run_one_x, summary, work_dir, XKind};

#[derive(Parser)]
#[command(about = "Mutation testing of the RTL co-simulation")]
struct Args {
    /// Mutant list (JSON).
    #[arg(long, default_value = "tools/mutate/mutants.json")]
    mutants: PathBuf,
    /// Lock-step cycles per mutant.
    #[arg(long, default_value_t = 20_000)]
    cycles: u64,
    /// Stimulus seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Only mutants whose id contains this.
    #[arg(long)]
    only: Option<String>,
    /// Write JUnit XML here.
    #[arg(long)]
    junit: Option<PathBuf>,
    /// X mode: each mutant's own ("x" in the list, default zero), or zero or unique for
    /// all (e.g. `--x zero` shows which mutants only unique X catches).
    #[arg(long, default_value = "auto", value_parser = ["auto", "zero", "unique"])]
    x: String,
}

fn main() {
    let a = Args::parse();
    if let Err(e) = real_main(a) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}

fn real_main(a: Args) -> anyhow::Result<()> {
    let root = tex_cosim::repo_root();
    tex_cosim::verilator_version()?;
    let list: Vec<_> = load_mutants(&a.mutants)?
        .into_iter()
        .filter(|m| a.only.as_ref().is_none_or(|s| m.id.contains(s.as_str())))
        .collect();
    let work = work_dir();
    let mut outcomes = Vec::new();
    for m in &list {
        let x = match a.x.as_str() {
            "zero" => XKind::Zero,
            "unique" => XKind::Unique,
            _ => m.x,
        };
        let o = run_one_x(&root, &work, m, a.cycles, a.seed, x);
        println!("{}", describe(&o));
        outcomes.push(o);
    }
    let (caught, total) = summary(&outcomes);
    println!("{caught} of {total} mutants caught");
    if let Some(p) = &a.junit {
        let cases: Vec<_> = outcomes
            .iter()
            .map(|o| tex_cosim::junit::Case {
                name: o.mutant.id.clone(),
                seconds: o.seconds,
                failure: match &o.verdict {
                    tmu_mutate::Verdict::Caught { .. } => None,
                    _ => Some(describe(o)),
                },
            })
            .collect();
        std::fs::write(p, tex_cosim::junit::to_xml("mutants", &cases))?;
    }
    if caught != total {
        anyhow::bail!("{} of {total} mutants not caught", total - caught);
    }
    Ok(())
}
