//! In-process lockstep throughput, the unit of `ciberrato eval`: one robot, agent and engine
//! together, 300 cycles on the Ciber2005 final lab (default noise, beacon sensor on), plus the
//! lower-bound path search of that lab's three starts, and `Agent::decide` over the Measures one
//! agent-driven robot received in 300 cycles there (a real sequence, unlike `benches/decision.rs`).

use std::path::PathBuf;

use std::hint::black_box;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::protocol::{Measures, Parameters};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::SimConfig;
use ciberrato::sim::Simulator;
use ciberrato::sim::geometry::Point;
use ciberrato::tools::episode::{Episode, run_episode};
use ciberrato::tools::lower_bound::LowerBound;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const CYCLES: u32 = 300;
const DECIDE_CYCLES: usize = 300;

/// The project's test fixtures (`tests/fixtures/README.md`): real datagrams and labs.
fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn episode(c: &mut Criterion) {
    let labs = fixtures_dir().join("labs/CiberRato2005");
    let lab = load_lab(&labs.join("Ciber2005_FinalLab.xml")).expect("lab");
    let grid = load_grid(&labs.join("Ciber2005_FinalGrid.xml")).expect("grid");
    let episode = Episode {
        sim: SimConfig {
            lab: lab.clone(),
            grid: grid.clone(),
            params: Parameters {
                beacon_sensor: true,
                sim_time: CYCLES,
                ..Parameters::default()
            },
            seed: 1,
            scoring: 0,
        },
        positions: vec![1],
        agent: AgentConfig::default(),
        record_trajectories: true,
        stop_when_all_reached: false,
    };
    let mut group = c.benchmark_group("episode");
    group.sample_size(20);
    group.throughput(Throughput::Elements(u64::from(CYCLES)));
    group.bench_function("1 robot, 300 cycles, Ciber2005 final", |b| {
        b.iter(|| run_episode(&episode).map(|r| r.cycles))
    });
    group.finish();
    // About a second per iteration: few samples.
    let mut group = c.benchmark_group("lower_bound");
    group.sample_size(10);
    group.bench_function("Ciber2005 final, 3 starts", |b| {
        b.iter(|| {
            let search = LowerBound::new(&lab);
            grid.positions
                .iter()
                .map(|p| search.cycles_from(Point::new(p.x, p.y)))
                .collect::<Vec<_>>()
        })
    });
    group.finish();
}

/// The Measures one agent-driven robot receives over `DECIDE_CYCLES` cycles.
fn recorded_measures() -> (Parameters, Vec<Measures>) {
    let labs = fixtures_dir().join("labs/CiberRato2005");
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
    let config = AgentConfig::default();
    sim.queue_registration(1, config.registration("bench", 1));
    let mut agent = Agent::new(config, sim.params());
    sim.step();
    sim.start();
    let mut cache = SensorCache::new();
    let mut recorded = Vec::with_capacity(DECIDE_CYCLES);
    while recorded.len() < DECIDE_CYCLES {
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

fn decide_recorded(c: &mut Criterion) {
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

criterion_group!(benches, episode, decide_recorded);
criterion_main!(benches);
