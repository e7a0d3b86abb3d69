//! The agent's decision step (`Agent::decide`) over Measures recorded from a real run: one robot
//! driven by the agent for 300 cycles on the Ciber2005 final lab, default noise, beacon sensor on.

use std::hint::black_box;
use std::path::PathBuf;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::protocol::{IrPlacement, Measures, Parameters, Registration, RobotRegistration};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::{SimConfig, Simulator};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const CYCLES: usize = 300;

fn shared_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("CIBERRATO_SHARED") {
        return PathBuf::from(dir);
    }
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared");
    if beside.is_dir() {
        return beside;
    }
    PathBuf::from("/work/shared")
}

/// The Measures one agent-driven robot receives over `CYCLES` cycles.
fn recorded_measures() -> (Parameters, Vec<Measures>) {
    let labs = shared_dir().join("labs/CiberRato2005");
    let params = Parameters {
        beacon_sensor: true,
        ..Parameters::default()
    };
    let mut sim = Simulator::new(SimConfig {
        lab: load_lab(&labs.join("Ciber2005_FinalLab.xml")).expect("lab"),
        grid: load_grid(&labs.join("Ciber2005_FinalGrid.xml")).expect("grid"),
        params: params.clone(),
        seed: 1,
        scoring: 0,
    })
    .expect("simulator");
    let mut agent = Agent::new(AgentConfig::default(), sim.params());
    let ir_sensors = agent
        .ir_angles_deg()
        .iter()
        .enumerate()
        .map(|(id, &angle_deg)| IrPlacement {
            id: id as u8,
            angle_deg,
        })
        .collect();
    sim.queue_registration(
        1,
        Registration::Robot(RobotRegistration {
            name: "bench".into(),
            id: 1,
            ir_sensors,
        }),
    );
    sim.step();
    sim.start();
    let mut cache = SensorCache::new();
    let mut recorded = Vec::with_capacity(CYCLES);
    while recorded.len() < CYCLES {
        let measures: Vec<Measures> = sim.step().measures.iter().map(|(_, m)| m.clone()).collect();
        for m in measures {
            let freshness = cache.update(&m);
            let actions = agent.decide(&cache, freshness);
            sim.queue_actions(1, actions);
            recorded.push(m);
        }
    }
    (params, recorded)
}

fn decision(c: &mut Criterion) {
    let (params, measures) = recorded_measures();
    let mut group = c.benchmark_group("decide");
    group.throughput(Throughput::Elements(measures.len() as u64));
    group.bench_function("300 recorded cycles, Ciber2005 final", |b| {
        b.iter(|| {
            let mut agent = Agent::new(AgentConfig::default(), &params);
            let mut cache = SensorCache::new();
            let mut last = None;
            for m in &measures {
                let freshness = cache.update(m);
                last = Some(agent.decide(&cache, black_box(freshness)));
            }
            last
        })
    });
    group.finish();
}

criterion_group!(benches, decision);
criterion_main!(benches);
