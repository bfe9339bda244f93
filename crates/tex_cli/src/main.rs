//! `tmu`: a thin front end over the crates. Every failure is one line on stderr naming the
//! file and the problem, and a non-zero exit.

mod cmd_units;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "tmu", version, about = "Texture-mapping unit: model, reference, vectors, co-simulation")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Write test vectors ($readmemh + manifest) for one unit or all, or check the
    /// committed ones regenerate byte for byte.
    Vectors {
        /// Unit name (trilinear, contour) or "all".
        #[arg(long, default_value = "all")]
        unit: String,
        #[arg(long, default_value_t = cmd_units::DEFAULT_VECTOR_SEED)]
        seed: u64,
        #[arg(long, default_value_t = cmd_units::DEFAULT_VECTOR_CYCLES)]
        cycles: u64,
        /// Output root; each unit goes to <out>/<unit>/.
        #[arg(long, default_value = "vectors")]
        out: PathBuf,
        /// Compare against the files in <out> instead of writing.
        #[arg(long)]
        check: bool,
    },
    /// Lock-step co-simulation of the model against the RTL in Verilator.
    Cosim {
        #[arg(long, default_value = "all")]
        unit: String,
        #[arg(long, default_value_t = 100_000)]
        cycles: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory of the RTL tree to use (default: this repository).
        #[arg(long)]
        rtl_root: Option<PathBuf>,
        /// VCD window written here on a mismatch.
        #[arg(long, default_value = "out/mismatch.vcd")]
        vcd: PathBuf,
        /// JUnit XML report.
        #[arg(long)]
        junit: Option<PathBuf>,
    },
    /// VCD trace of a unit model under random traffic, with the RTL's signal names.
    Trace {
        #[arg(long)]
        unit: String,
        #[arg(long, default_value_t = 200)]
        cycles: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Fixed-point error of an arithmetic unit against f64, and the guard-bit sweep.
    Error {
        #[arg(long, default_value_t = 1_000_000)]
        samples: u64,
        #[arg(long, default_value_t = 0x5eed)]
        seed: u64,
    },
}

fn main() {
    let cli = Cli::parse();
    let r = match cli.cmd {
        Cmd::Vectors { unit, seed, cycles, out, check } => cmd_units::vectors(&unit, seed, cycles, &out, check),
        Cmd::Cosim { unit, cycles, seed, rtl_root, vcd, junit } => {
            cmd_units::cosim(&unit, cycles, seed, rtl_root, &vcd, junit.as_deref())
        }
        Cmd::Trace { unit, cycles, seed, out } => cmd_units::trace(&unit, cycles, seed, &out),
        Cmd::Error { samples, seed } => cmd_units::error(samples, seed),
    };
    if let Err(e) = r {
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("tmu: error: {msg}");
        std::process::exit(1);
    }
}
