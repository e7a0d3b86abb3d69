//! Shared helpers of the simulator tests.

use std::path::PathBuf;

/// The shared material: `CIBERRATO_SHARED`, else `<crate>/../shared`, else `/work/shared`.
pub fn shared_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("CIBERRATO_SHARED") {
        return PathBuf::from(dir);
    }
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared");
    if beside.exists() {
        return beside;
    }
    PathBuf::from("/work/shared")
}
