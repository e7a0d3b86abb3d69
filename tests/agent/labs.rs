//! The agent on real competition labs, closed loop on the embedded simulator (lockstep, default
//! noise, beacon sensor on, the lab's SimTime): one robot per run, on a sample of (lab, start
//! position, seed) drawn from every lab of `INDEX.tsv` by a fixed seed — chosen without looking
//! at results — enforcing the 90 % beacon-reached floor of the acceptance. The full measurement is
//! `cargo run --release --example measure_agent`.

use ciberrato::agent::AgentConfig;
use ciberrato::sim::setup::WorldSpec;
use ciberrato::tools::episode::{Episode, run_episode};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::support::fixtures::fixtures_dir;

/// Runs in the sample.
const SAMPLE: usize = 10;
/// Seed of the draw (fixed once; never re-drawn to make the test pass).
const DRAW_SEED: u64 = 20261214;

fn spec(lab: &str, grid: &str, seed: u64) -> WorldSpec {
    let labs = fixtures_dir().join("labs");
    WorldSpec {
        lab: Some(labs.join(lab)),
        grid: Some(labs.join(grid)),
        param: None,
        gps: false,
        beacon: true,
        compass: false,
        sim_time: None,
        cycle_ms: None,
        seed,
        scoring: 0,
    }
}

#[test]
fn one_robot_reaches_the_beacon_in_at_least_90_percent_of_a_seeded_sample_of_lab_runs() {
    let index = std::fs::read_to_string(fixtures_dir().join("labs").join("INDEX.tsv"))
        .unwrap_or_else(|e| panic!("INDEX.tsv: {e}"));
    let labs: Vec<(&str, &str)> = index
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| {
            let mut cols = l.split('\t');
            Some((cols.next()?, cols.next()?))
        })
        .collect();
    assert!(labs.len() >= 20, "{} labs in the index", labs.len());

    let mut rng = ChaCha8Rng::seed_from_u64(DRAW_SEED);
    let mut outcomes = Vec::new();
    for _ in 0..SAMPLE {
        let (lab, grid) = labs[rng.random_range(0..labs.len())];
        let seed = rng.random_range(0..3u64);
        let sim = spec(lab, grid, seed)
            .load()
            .unwrap_or_else(|e| panic!("{lab}: {e}"));
        let positions = sim.grid.positions.len().clamp(1, 5) as u32;
        let position = rng.random_range(1..=positions);
        let result = run_episode(&Episode {
            sim,
            positions: vec![position],
            agent: AgentConfig {
                seed: seed * 1000,
                ..AgentConfig::default()
            },
            record_trajectories: false,
            stop_when_all_reached: true,
        })
        .unwrap_or_else(|e| panic!("{lab}: {e}"));
        let reached = result.robots.first().and_then(|r| r.reached_cycle);
        outcomes.push((lab, position, seed, reached));
    }
    let reached = outcomes.iter().filter(|o| o.3.is_some()).count();
    assert!(
        reached * 10 >= outcomes.len() * 9,
        "beacon reached in {reached}/{} runs: {outcomes:#?}",
        outcomes.len()
    );
}
