//! `Simulator::step()` alone: the Ciber2005 final lab with 5 robots driving arcs, default noise.

use ciberrato::protocol::{
    Actions, Beacon, Grid, GridPosition, Lab, Parameters, Registration, RobotRegistration, Target,
    ViewCommand, Wall,
};
use ciberrato::sim::{SimConfig, Simulator};
use criterion::{Criterion, criterion_group, criterion_main};
use std::path::PathBuf;

fn shared_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("CIBERRATO_SHARED") {
        return PathBuf::from(dir);
    }
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared");
    if beside.exists() {
        return beside;
    }
    PathBuf::from("/work/shared")
}

/// Minimal reader of a polygon lab (enough for this bench).
fn read_lab(text: &str) -> Lab {
    let attr = |tag: &str, name: &str| -> Option<f64> {
        let key = format!("{name}=\"");
        let start = tag.find(&key)? + key.len();
        let end = tag[start..].find('"')? + start;
        tag[start..end].trim().parse().ok()
    };
    let mut lab = Lab {
        name: "bench".into(),
        width: 28.0,
        height: 14.0,
        beacons: vec![],
        targets: vec![],
        walls: vec![],
    };
    for tag in text.split('<').skip(1) {
        let name = tag
            .split([' ', '/', '>', '\t', '\r', '\n'])
            .next()
            .unwrap_or("");
        match name {
            "Lab" => {
                lab.width = attr(tag, "Width").unwrap_or(16.0);
                lab.height = attr(tag, "Height").unwrap_or(16.0);
            }
            "Beacon" => lab.beacons.push(Beacon {
                x: attr(tag, "X").unwrap_or(0.0),
                y: attr(tag, "Y").unwrap_or(0.0),
                height: attr(tag, "Height").unwrap_or(0.0),
            }),
            "Target" => lab.targets.push(Target {
                x: attr(tag, "X").unwrap_or(0.0),
                y: attr(tag, "Y").unwrap_or(0.0),
                radius: attr(tag, "Radius").unwrap_or(2.0),
            }),
            "Wall" => lab.walls.push(Wall {
                height: attr(tag, "Height").unwrap_or(4.0),
                corners: vec![],
            }),
            "Corner" => {
                if let Some(w) = lab.walls.last_mut() {
                    w.corners
                        .push((attr(tag, "X").unwrap_or(0.0), attr(tag, "Y").unwrap_or(0.0)));
                }
            }
            _ => {}
        }
    }
    lab
}

fn bench_step(c: &mut Criterion) {
    let path = shared_dir().join("labs/CiberRato2005/Ciber2005_FinalLab.xml");
    let lab = read_lab(&std::fs::read_to_string(path).expect("lab file"));
    let grid = Grid {
        positions: [
            (2.0, 12.5, -15.0),
            (1.75, 1.5, 15.0),
            (26.25, 12.5, -165.0),
            (2.0, 7.0, 0.0),
            (26.0, 1.5, 165.0),
        ]
        .iter()
        .map(|&(x, y, dir_deg)| GridPosition { x, y, dir_deg })
        .collect(),
    };
    let params = Parameters {
        sim_time: 0,
        beacon_sensor: true,
        gps: true,
        score_sensor: true,
        ..Parameters::default()
    };
    let mut sim = Simulator::new(SimConfig {
        lab,
        grid,
        params,
        seed: 1,
        scoring: 0,
    })
    .expect("simulator");
    for id in 1..=5u32 {
        sim.queue_registration(
            u64::from(id),
            Registration::Robot(RobotRegistration {
                name: format!("R{id}"),
                id,
                ir_sensors: vec![],
            }),
        );
    }
    sim.queue_registration(0, Registration::View);
    sim.step();
    sim.queue_view_command(0, ViewCommand::Start);
    sim.step();
    let mut t = 0u32;
    c.bench_function("step_5_robots_ciber2005_final", |b| {
        b.iter(|| {
            t = t.wrapping_add(1);
            for id in 1..=5u32 {
                let turn = if (t / 40 + id).is_multiple_of(2) {
                    0.05
                } else {
                    -0.05
                };
                sim.queue_actions(
                    id,
                    Actions {
                        left_motor: Some(0.1 - turn),
                        right_motor: Some(0.1 + turn),
                        ..Actions::default()
                    },
                );
            }
            std::hint::black_box(sim.step().measures.len())
        })
    });
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
