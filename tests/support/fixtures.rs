//! The data the tests read, all inside the repository: `tests/fixtures/` (real datagrams, labs,
//! course challenges and golden traces: `tests/fixtures/README.md`) and our own `maps/`.

use std::path::PathBuf;

use ciberrato::sim::setup::WorldSpec;

/// The test fixtures: real datagrams, labs and golden traces (`tests/fixtures/README.md`).
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The bytes of one captured datagram.
pub fn wire(name: &str) -> Vec<u8> {
    let path = fixtures_dir().join("wire").join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The course challenges of 2024/25 (`tests/fixtures/challenges/README.md`).
pub fn challenges_dir() -> PathBuf {
    fixtures_dir().join("challenges")
}

/// One of our own maps, `maps/NAME` (`lab.xml`, `grid.xml`, `params.xml`).
pub fn map_dir(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name)
}

/// The world of `maps/NAME` with its lab, grid and parameters, the rest as `WorldSpec`'s
/// defaults (seed, SimTime, cycle: set them with struct update syntax, then `load`).
pub fn map_spec(name: &str) -> WorldSpec {
    let dir = map_dir(name);
    WorldSpec {
        lab: Some(dir.join("lab.xml")),
        grid: Some(dir.join("grid.xml")),
        param: Some(dir.join("params.xml")),
        ..WorldSpec::default()
    }
}
