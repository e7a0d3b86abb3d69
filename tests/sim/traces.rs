//! Fidelity: replay every golden trace of the reference simulator on the engine and compare
//! record by record with the tolerances of the traces README.

use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::{load_grid, load_lab, load_parameters};
use ciberrato::sim::trace::{first_mismatch, replay_on_engine};
use ciberrato::sim::{SimConfig, Simulator};

use crate::support::fixtures::{golden_trace, traces_dir};

fn check(name: &str) {
    let traces = traces_dir();
    let (trace, script) = golden_trace(name);
    let header = &trace.header;
    let lab_path = traces.join(header["lab"].as_str().unwrap());
    let grid_path = traces.join(header["grid"].as_str().unwrap());
    let lab = load_lab(&lab_path).unwrap();
    let grid = load_grid(&grid_path).unwrap();
    let mut params = Parameters::default();
    load_parameters(&traces.join(header["param"].as_str().unwrap()), &mut params).unwrap();
    let sim_time = params.sim_time;
    let scoring = header["script"]["scoring"].as_u64().unwrap_or(0) as u32;
    let mut sim = Simulator::new(SimConfig {
        lab,
        grid,
        params,
        seed: 1,
        scoring,
    })
    .unwrap();
    let ours = replay_on_engine(&mut sim, &script, sim_time).unwrap();
    if let Some(((t, id), diffs)) = first_mismatch(&trace.records, &ours) {
        let e = &trace.records.get(&(t, id));
        let a = &ours.get(&(t, id));
        panic!(
            "{name}: first mismatch at Time {t} robot {id}:\n  {}\nexpected: {}\nactual:   {}",
            diffs.join("\n  "),
            e.map(|v| v.to_string()).unwrap_or_default(),
            a.map(|v| v.to_string()).unwrap_or_default()
        );
    }
}

#[test]
fn trace_01_kinematics() {
    check("01-kinematics");
}
#[test]
fn trace_02_walls() {
    check("02-walls");
}
#[test]
fn trace_03_robots_say() {
    check("03-robots-say");
}
#[test]
fn trace_04_beacons() {
    check("04-beacons");
}
#[test]
fn trace_05_targets_score() {
    check("05-targets-score");
}
#[test]
fn trace_06_ciber2005_final() {
    check("06-ciber2005-final");
}
#[test]
fn trace_07_ciber2003_final() {
    check("07-ciber2003-final");
}
#[test]
fn trace_08_c1_control() {
    check("08-c1-control");
}
