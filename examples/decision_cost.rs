//! The cost of each decision on real runs: one robot per start position of the given labs
//! (default noise, beacon on, the lab's SimTime), its Measures recorded, then replayed to a fresh
//! agent with every `decide` timed. The agent is deterministic, so the replay decides exactly as
//! the run did. Prints, per run and overall, the median, p90, p99, max and mean (= amortised) cost.
//!
//! `cargo run --release --example decision_cost [LAB.xml GRID.xml]...` (paths under
//! `tests/fixtures/labs`; default: Ciber2005 final and CiberRTSS06 final).

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::{Measures, Parameters};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::setup::WorldSpec;
use ciberrato::sim::{RegistrationOutcome, Simulator};
use std::path::PathBuf;
use std::time::Instant;

fn record(
    lab: &str,
    grid: &str,
    position: u32,
    seed: u64,
) -> anyhow::Result<(Parameters, Vec<Measures>)> {
    let labs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/labs");
    let config = WorldSpec {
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
    .load()?;
    let sim_time = config.params.sim_time;
    let mut sim = Simulator::new(config)?;
    let config = AgentConfig::default();
    sim.queue_registration(1, config.registration("cost", position));
    let mut agent = Agent::new(config, sim.params());
    let robot_id = sim
        .step()
        .replies
        .iter()
        .find_map(|(_, outcome)| match outcome {
            RegistrationOutcome::Accepted { robot_id, .. } => Some(*robot_id),
            _ => None,
        })
        .ok_or_else(|| anyhow::anyhow!("{lab}: registration refused"))?;
    sim.start();
    let mut cache = SensorCache::new();
    let mut recorded = Vec::new();
    while sim.time() < sim_time && agent.reached_beacon().is_none() {
        let measures: Vec<Measures> = sim
            .step()
            .measures
            .iter()
            .filter(|(id, _)| *id == robot_id)
            .map(|(_, m)| m.clone())
            .collect();
        for m in measures {
            let freshness = cache.update(&m);
            let actions = agent.decide(&cache, freshness);
            sim.queue_actions(robot_id, actions);
            recorded.push(m);
        }
    }
    Ok((sim.params().clone(), recorded))
}

/// Nanoseconds of each decision of a replay.
fn replay(params: &Parameters, recorded: &[Measures]) -> Vec<u64> {
    let mut agent = Agent::new(AgentConfig::default(), params);
    let mut cache = SensorCache::new();
    recorded
        .iter()
        .map(|m| {
            let freshness = cache.update(m);
            let start = Instant::now();
            std::hint::black_box(agent.decide(&cache, freshness));
            start.elapsed().as_nanos() as u64
        })
        .collect()
}

fn summary(name: &str, mut ns: Vec<u64>) {
    ns.sort_unstable();
    let at = |q: f64| ns.get(((ns.len() as f64 * q) as usize).min(ns.len().saturating_sub(1)));
    let us = |v: Option<&u64>| v.map_or(0.0, |&v| v as f64 / 1000.0);
    let mean = ns.iter().sum::<u64>() as f64 / ns.len().max(1) as f64 / 1000.0;
    println!(
        "| {name} | {} | {:.1} | {:.1} | {:.0} | {:.0} | {mean:.1} |",
        ns.len(),
        us(at(0.5)),
        us(at(0.9)),
        us(at(0.99)),
        us(ns.last()),
    );
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let pairs: Vec<(String, String)> = if args.len() >= 2 {
        args.chunks(2)
            .filter_map(|c| Some((c.first()?.clone(), c.get(1)?.clone())))
            .collect()
    } else {
        vec![
            (
                "CiberRato2005/Ciber2005_FinalLab.xml".into(),
                "CiberRato2005/Ciber2005_FinalGrid.xml".into(),
            ),
            (
                "CiberRTSS2006/CiberRTSS06_FinalLab.xml".into(),
                "CiberRTSS2006/CiberRTSS06_FinalGrid.xml".into(),
            ),
        ]
    };
    println!("| run | decisions | median µs | p90 µs | p99 µs | max µs | mean µs |");
    println!("|---|---|---|---|---|---|---|");
    let mut all = Vec::new();
    for (lab, grid) in &pairs {
        for position in 1..=3 {
            let (params, recorded) = record(lab, grid, position, 0)?;
            let ns = replay(&params, &recorded);
            summary(&format!("{lab} pos {position}"), ns.clone());
            all.extend(ns);
        }
    }
    summary("all", all);
    Ok(())
}
