//! What the benches replay: the Measures one agent-driven robot receives on the Ciber2005 final
//! lab (default noise, beacon sensor on), a real sequence rather than a synthetic one.

use std::path::PathBuf;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::protocol::{Measures, Parameters};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::{SimConfig, Simulator};

/// The project's test fixtures (`tests/fixtures/README.md`): real datagrams and labs.
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The parameters and the first `cycles` Measures robot 1 receives while its agent drives it.
pub fn measures(cycles: usize) -> (Parameters, Vec<Measures>) {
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
    let mut recorded = Vec::with_capacity(cycles);
    while recorded.len() < cycles {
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
