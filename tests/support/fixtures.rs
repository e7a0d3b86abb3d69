//! The data the tests read, all inside the repository: `tests/fixtures/` (real datagrams, labs,
//! course challenges and golden traces: `tests/fixtures/README.md`) and our own `maps/`.

use std::path::PathBuf;

use ciberrato::sim::setup::WorldSpec;
use ciberrato::sim::trace::{Script, Trace};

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

/// The golden traces, the scripts that drove them and their inputs (`tests/fixtures/traces/`).
pub fn traces_dir() -> PathBuf {
    fixtures_dir().join("traces")
}

/// Golden trace `NAME` (`NAME.jsonl`) and the script that drove it (`scripts/NAME.json`).
pub fn golden_trace(name: &str) -> (Trace, Script) {
    let traces = traces_dir();
    let trace_text = std::fs::read_to_string(traces.join(format!("{name}.jsonl"))).unwrap();
    let trace = Trace::from_jsonl(&trace_text).unwrap();
    let script_text = std::fs::read_to_string(traces.join(format!("scripts/{name}.json"))).unwrap();
    let script = Script::from_json(&script_text).unwrap();
    (trace, script)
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
