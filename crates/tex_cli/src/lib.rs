//! The parts of `tmu` that tests share with the binary: the cycle-model sweep and the
//! speed-against-error table (their measurements render the generated figure blocks of
//! docs/ARCHITECTURE.md, `crates/tex_cli/tests/figures.rs`), and the texture-layout
//! option they parse.

pub mod cmd_cache;
pub mod cmd_sweep;
pub mod cmd_tradeoffs;
