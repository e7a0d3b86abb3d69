//! The agent on real competition labs, closed loop on the embedded simulator (lockstep, default
//! noise, beacon sensor on): one robot per run, a small seeded subset of labs × start positions,
//! enforcing the 90 % beacon-reached floor of the acceptance. The full measurement is
//! `cargo run --release --example measure_agent`.

mod common;
use common::shared_dir;

use ciberrato::agent::AgentConfig;
use ciberrato::sim::setup::WorldSpec;
use ciberrato::tools::episode::{Episode, run_episode};

/// (lab, grid, start position, seed, SimTime): labs where the beacon is reached in a few hundred
/// cycles, so a shortened SimTime keeps the debug run short.
const SUBSET: &[(&str, &str, u32, u64, u32)] = &[
    (
        "CiberRato2004/Ciber2004_Manga1Lab.xml",
        "CiberRato2004/Ciber2004_Manga1Grid.xml",
        1,
        0,
        1200,
    ),
    (
        "CiberRato2004/Ciber2004_Manga3Lab.xml",
        "CiberRato2004/Ciber2004_Manga3Grid.xml",
        2,
        1,
        1200,
    ),
    (
        "CiberRato2005/Ciber2005_Manga2Lab.xml",
        "CiberRato2005/Ciber2005_Manga2Grid.xml",
        3,
        0,
        900,
    ),
    (
        "CiberRTSS2006/CiberRTSS06_Stage2Lab.xml",
        "CiberRTSS2006/CiberRTSS06_Stage2Grid.xml",
        1,
        1,
        1200,
    ),
    (
        "CiberRTSS2007/CiberRTSS07_Stage1Lab.xml",
        "CiberRTSS2007/CiberRTSS07_Stage1Grid.xml",
        2,
        0,
        900,
    ),
    (
        "CiberRTSS2006/CiberRTSS06_Stage1Lab.xml",
        "CiberRTSS2006/CiberRTSS06_Stage1Grid.xml",
        3,
        0,
        900,
    ),
    (
        "CiberRato2001/Ciber2001Final.xml",
        "CiberRato2001/Ciber2001Grid.xml",
        2,
        0,
        900,
    ),
    (
        "CiberRTSS2007/CiberRTSS07_FinalLab.xml",
        "CiberRTSS2007/CiberRTSS07_FinalGrid.xml",
        3,
        1,
        1200,
    ),
    (
        "CiberRato2005/Ciber2005_Manga3Lab.xml",
        "CiberRato2005/Ciber2005_Manga3Grid.xml",
        1,
        1,
        1200,
    ),
    (
        "CiberRato2004/Ciber2004_Manga1Lab.xml",
        "CiberRato2004/Ciber2004_Manga1Grid.xml",
        3,
        1,
        1200,
    ),
];

#[test]
fn one_robot_from_each_sampled_start_reaches_the_beacon_in_at_least_90_percent_of_runs() {
    let labs = shared_dir().join("labs");
    let mut outcomes = Vec::new();
    for &(lab, grid, position, seed, sim_time) in SUBSET {
        let sim = WorldSpec {
            lab: Some(labs.join(lab)),
            grid: Some(labs.join(grid)),
            param: None,
            gps: false,
            beacon: true,
            compass: false,
            sim_time: Some(sim_time),
            cycle_ms: None,
            seed,
            scoring: 0,
        }
        .load()
        .unwrap_or_else(|e| panic!("{lab}: {e}"));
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
        "beacon reached in {reached}/{} runs: {outcomes:?}",
        outcomes.len()
    );
}
