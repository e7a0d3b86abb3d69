//! Records what a course robot's localiser sees, cycle by cycle, with the true pose: the input of
//! the localiser's replay test (`tests/fixtures/localisation/`).
//!
//! `cargo run --release --example record_localisation -- LAB GRID PARAM CHALLENGE SEED > OUT.tsv`
//!
//! Columns: Time, the wheel inputs sent last, collision (0/1), compass (degrees or `-`), the four
//! IR values (`-` when not measured), and the true position relative to the start.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use ciberrato::agent::course::Challenge;
use ciberrato::agent::{AgentConfig, pilot};
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::{load_grid, load_lab, load_parameters};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::{RegistrationOutcome, SimConfig, SimState, Simulator};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [lab, grid, param, challenge, seed] = args.as_slice() else {
        bail!("usage: record_localisation LAB GRID PARAM CHALLENGE SEED");
    };
    let mut params = Parameters::default();
    load_parameters(&PathBuf::from(param), &mut params)?;
    let challenge = Challenge::parse(challenge).context("challenge: c1..c4")?;
    let seed: u64 = seed.parse().context("seed")?;
    let mut sim = Simulator::new(SimConfig {
        lab: load_lab(&PathBuf::from(lab))?,
        grid: load_grid(&PathBuf::from(grid))?,
        params,
        seed,
        scoring: challenge.scoring_mode(),
    })?;
    let config = AgentConfig {
        seed,
        challenge: Some(challenge),
        id: Some(1),
        ..AgentConfig::default()
    };
    sim.queue_registration(1, pilot::registration(&config, "record", 1));
    let mut agent = pilot::build(config, sim.params());
    let Some((_, RegistrationOutcome::Accepted { robot_id, .. })) = sim.step().replies.first()
    else {
        bail!("the simulator refused the robot");
    };
    let robot_id = *robot_id;
    sim.start();
    let mut cache = SensorCache::new();
    let mut wheels = (0.0, 0.0);
    let mut out =
        String::from("time\tin_left\tin_right\tcollision\tcompass\tir0\tir1\tir2\tir3\tx\ty\n");
    let show = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v}"));
    while sim.state() != SimState::Finished && sim.time() < sim.params().sim_time {
        let measures = sim.step().measures.clone();
        let Some((_, m)) = measures.iter().find(|(id, _)| *id == robot_id) else {
            continue;
        };
        let freshness = cache.update(m);
        let time = cache.time.unwrap_or(0);
        if let Some(robot) = sim.robots().find(|r| r.id == robot_id) {
            let ir: Vec<String> = (0..4).map(|i| show(cache.current(&cache.ir[i]))).collect();
            let collided = cache.current(&cache.collision) == Some(true);
            writeln!(
                out,
                "{time}\t{}\t{}\t{}\t{}\t{}\t{:.5}\t{:.5}",
                wheels.0,
                wheels.1,
                u8::from(collided),
                show(cache.current(&cache.compass)),
                ir.join("\t"),
                robot.x - robot.start_x,
                robot.y - robot.start_y
            )?;
        }
        let actions = agent.decide(&cache, freshness);
        wheels = (
            actions.left_motor.unwrap_or(wheels.0),
            actions.right_motor.unwrap_or(wheels.1),
        );
        sim.queue_actions(robot_id, actions);
        if agent.finished() {
            break;
        }
    }
    print!("{out}");
    Ok(())
}
