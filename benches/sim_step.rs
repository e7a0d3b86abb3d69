//! `Simulator::step()` alone, 5 robots driving arcs, default noise: the Ciber2005 final lab
//! (32 walls, 132 solid edges: the uniform grid of `sim::spatial` answers the queries) and
//! `maps/default` (8 walls, 36 edges: a scan of every edge is quicker).
//!
//! `cargo bench --bench sim_step`, or `SIM_STEP_CPU=20000 cargo bench --bench sim_step` for CPU
//! time per step (robust on a loaded machine). Measured on the 2-core machine under a load
//! average of 3 (README, Performance), before the grid (7e669f3) → after:
//! CPU per step 67–70 µs → 35 µs (final lab) and 24 µs → 20.5 µs (maps/default); criterion
//! (wall) 107.7 µs → 53.6 µs and 42.6 µs → 24.7 µs.

use ciberrato::protocol::files::load_lab;
use ciberrato::protocol::{
    Actions, Grid, GridPosition, Parameters, Registration, RobotRegistration, ViewCommand,
};
use ciberrato::sim::{SimConfig, Simulator};
use criterion::{Criterion, criterion_group};
use std::path::PathBuf;

/// The project's test fixtures (`tests/fixtures/README.md`): real datagrams and labs.
fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn running_simulator() -> Simulator {
    let path = fixtures_dir().join("labs/CiberRato2005/Ciber2005_FinalLab.xml");
    simulator_on(&path, final_lab_grid())
}

fn default_map_simulator() -> Simulator {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps/default");
    let grid = ciberrato::protocol::files::load_grid(&dir.join("grid.xml")).expect("grid file");
    simulator_on(&dir.join("lab.xml"), grid)
}

/// The final lab's own grid has 3 places; these 5 are free corridor spots.
fn final_lab_grid() -> Grid {
    Grid {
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
    }
}

fn simulator_on(path: &std::path::Path, grid: Grid) -> Simulator {
    let lab = load_lab(path).expect("lab file");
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
    sim
}

fn one_step(sim: &mut Simulator, t: u32) -> usize {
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
    sim.step().measures.len()
}

fn bench_step(c: &mut Criterion) {
    let mut sim = running_simulator();
    let mut t = 0u32;
    c.bench_function("step_5_robots_ciber2005_final", |b| {
        b.iter(|| {
            t = t.wrapping_add(1);
            std::hint::black_box(one_step(&mut sim, t))
        })
    });
    let mut sim = default_map_simulator();
    let mut t = 0u32;
    c.bench_function("step_5_robots_maps_default", |b| {
        b.iter(|| {
            t = t.wrapping_add(1);
            std::hint::black_box(one_step(&mut sim, t))
        })
    });
}

/// This thread's CPU time (user + system) in seconds, from /proc (Linux only).
fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let user: f64 = fields.get(11)?.parse().ok()?;
    let system: f64 = fields.get(12)?.parse().ok()?;
    Some((user + system) / 100.0)
}

criterion_group!(benches, bench_step);

fn main() {
    // On a loaded shared machine wall-clock figures mislead; `SIM_STEP_CPU=N` runs N steps and
    // reports CPU time per step instead.
    if let Some(n) = std::env::var("SIM_STEP_CPU")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    {
        for (name, mut sim) in [
            ("Ciber2005_FinalLab", running_simulator()),
            ("maps/default", default_map_simulator()),
        ] {
            let wall = std::time::Instant::now();
            let cpu0 = thread_cpu_seconds().unwrap_or(0.0);
            let mut sink = 0;
            for t in 0..n {
                sink += one_step(&mut sim, t);
            }
            let cpu = thread_cpu_seconds().unwrap_or(0.0) - cpu0;
            println!(
                "{name}: {n} steps ({sink} measures): CPU {:.1} us/step, wall {:.1} us/step",
                cpu * 1e6 / f64::from(n),
                wall.elapsed().as_secs_f64() * 1e6 / f64::from(n)
            );
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
