//! The parts of `tmu` that tests share with the binary: the untimed cache analysis
//! (`tmu cache`, which also parses the texture-layout option), the cycle-model sweep and
//! the speed-against-error table. Their measurements render the generated figure blocks of
//! docs/ARCHITECTURE.md (`crates/tex_cli/tests/figures.rs`), so the docs and the CLI
//! cannot compute a figure two ways.

pub mod cmd_cache;
pub mod cmd_objects;
pub mod cmd_sweep;
pub mod cmd_tradeoffs;
pub mod cmd_volume;
pub mod cmd_widths;
