//! Shared helpers of the simulator tests.

/// The test fixtures (`tests/fixtures/`).
#[path = "../common/mod.rs"]
mod common;
pub use common::fixtures_dir;
