//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The test fixtures: real datagrams, labs and golden traces (`tests/fixtures/README.md`).
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The bytes of one captured datagram.
pub fn wire(name: &str) -> Vec<u8> {
    let path = fixtures_dir().join("wire").join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
