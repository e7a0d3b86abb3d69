//! Shared helpers of the simulator tests: the shared-material directory and a minimal reader of
//! the polygon labs and grids used by the traces (Wall/Corner, Beacon, Target, Position).
#![allow(dead_code)]

use ciberrato::protocol::{Beacon, Grid, GridPosition, Lab, Parameters, Target, Wall};
use quick_xml::Reader;
use quick_xml::events::Event;
use std::path::PathBuf;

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

fn attrs(e: &quick_xml::events::BytesStart) -> Vec<(String, String)> {
    e.attributes()
        .flatten()
        .map(|a| (a.key.as_ref().to_string(), a.value.to_string()))
        .collect()
}

fn get(a: &[(String, String)], k: &str, default: f64) -> f64 {
    a.iter()
        .find(|(n, _)| n == k)
        .and_then(|(_, v)| v.trim().parse().ok())
        .unwrap_or(default)
}

pub fn read_lab(text: &str) -> Lab {
    let mut reader = Reader::from_str(text);
    let mut lab = Lab {
        name: String::new(),
        width: 16.0,
        height: 16.0,
        beacons: vec![],
        targets: vec![],
        walls: vec![],
    };
    loop {
        match reader.read_event().expect("lab xml") {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let a = attrs(&e);
                match e.name().as_ref() {
                    "Lab" => {
                        lab.width = get(&a, "Width", 16.0);
                        lab.height = get(&a, "Height", 16.0);
                    }
                    "Beacon" => lab.beacons.push(Beacon {
                        x: get(&a, "X", 0.0),
                        y: get(&a, "Y", 0.0),
                        height: get(&a, "Height", 0.0),
                    }),
                    "Target" => lab.targets.push(Target {
                        x: get(&a, "X", 0.0),
                        y: get(&a, "Y", 0.0),
                        radius: get(&a, "Radius", 2.0),
                    }),
                    "Wall" => lab.walls.push(Wall {
                        height: get(&a, "Height", 4.0),
                        corners: vec![],
                    }),
                    "Corner" => {
                        if let Some(w) = lab.walls.last_mut() {
                            w.corners.push((get(&a, "X", 0.0), get(&a, "Y", 0.0)));
                        }
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    lab
}

pub fn read_grid(text: &str) -> Grid {
    let mut reader = Reader::from_str(text);
    let mut grid = Grid::default();
    loop {
        match reader.read_event().expect("grid xml") {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == "Position" => {
                let a = attrs(&e);
                grid.positions.push(GridPosition {
                    x: get(&a, "X", 0.0),
                    y: get(&a, "Y", 0.0),
                    dir_deg: get(&a, "Dir", 0.0),
                });
            }
            _ => {}
        }
    }
    grid
}

/// Parameters of the zero-noise trace setup (traces README).
pub fn zero_noise_params() -> Parameters {
    Parameters {
        sim_time: 300,
        key_time: 225,
        compass_noise: 0.0,
        beacon_noise: 0.0,
        obstacle_noise: 0.0,
        motors_noise: 0.0,
        gps_lin_noise: 0.0,
        gps_dir_noise: 0.0,
        line_sensor_true_prob: 1.0,
        beacon_sensor: true,
        compass_sensor: true,
        gps: true,
        score_sensor: true,
        ..Parameters::default()
    }
}
