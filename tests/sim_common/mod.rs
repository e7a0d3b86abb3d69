//! Shared helpers of the simulator tests.

/// The shared material: `CIBERRATO_SHARED`, else `<crate>/../shared`, else `/work/shared`.
#[path = "../common/mod.rs"]
mod common;
pub use common::shared_dir;
