//! The tools on top: evaluation (sharded and merged), lab generation, variants, the timing
//! stress test, SVG pictures and the course judge.

#[path = "../support/mod.rs"]
mod support;

mod eval;
mod interrupt;
mod judge;
mod labgen;
mod score_cli;
mod shard;
mod stress;
mod svg;
mod variants;
