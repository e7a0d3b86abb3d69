//! The binary's subcommands, one module each, and what they share: the world files, the signal
//! token, the live progress line, the team thread's scheduling slice and the one-line error
//! message.

pub mod challenge;
pub mod error_line;
pub mod eval;
pub mod labgen;
pub mod progress;
pub mod run;
pub mod score;
pub mod shutdown;
pub mod sim;
pub mod slice;
pub mod stress;
pub mod variants;
pub mod world;

use std::path::Path;

use anyhow::{Context, Result};

/// Writes a report's JSON to `path`, naming the file if that fails.
fn write_json(path: &Path, json: String) -> Result<()> {
    std::fs::write(path, json).with_context(|| format!("cannot write {}", path.display()))
}
