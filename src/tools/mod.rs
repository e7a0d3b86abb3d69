//! Tools on top of the team and the simulator: stress, eval (sharded and merged), seeded lab
//! generation, variants of existing labs, SVG, the course judge.

pub mod challenge;
pub mod episode;
pub mod eval;
pub mod judge;
pub mod labgen;
pub mod lower_bound;
mod seed;
pub mod shard;
pub mod stats;
pub mod stress;
pub mod svg;
pub mod variants;
