//! In-process lockstep throughput, the unit of `ciberrato eval`: one robot, agent and engine
//! together, 300 cycles on the Ciber2005 final lab (default noise, beacon sensor on), plus the
//! lower-bound path search of that lab's three starts, and `Agent::decide` over the Measures one
//! agent-driven robot received in 300 cycles there (a real sequence, unlike `benches/decision.rs`).

#[path = "support/recorded.rs"]
mod recorded;

use std::hint::black_box;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::SimConfig;
use ciberrato::sim::geometry::Point;
use ciberrato::tools::episode::{Episode, run_episode};
use ciberrato::tools::lower_bound::LowerBound;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const CYCLES: u32 = 300;
const DECIDE_CYCLES: usize = 300;

fn episode(c: &mut Criterion) {
    let labs = recorded::fixtures_dir().join("labs/CiberRato2005");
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

fn decide_recorded(c: &mut Criterion) {
    let (params, measures) = recorded::measures(DECIDE_CYCLES);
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
