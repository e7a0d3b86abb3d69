//! Watch one robot's occupancy map: runs the default agent alone from one start position of a
//! lab on the embedded simulator (lockstep, default noise, beacon on) and, at chosen cycles,
//! prints its map over the true walls, one character per map cell (0.25 units), north up.
//!
//! `cargo run --release --example agent_map -- LAB GRID POS SEED CYCLE[,CYCLE...]`
//!
//! Legend: `#` wall the map holds solid, `x` a weak obstacle on a wall, `-` a wall the map
//! holds free, `+` a wall the map has no evidence of, `S`/`s` a solid/weak obstacle where there
//! is no wall, `.` observed free, `o` the path to the planner's goal (`@` on a wall), `R` the
//! true robot, `O` team-mates (`TEAM=n`), `r` where the agent thinks it is, `T` target. A cell
//! is drawn as wall when its centre lies inside one, so a wall thinner than a cell may not
//! show; `MARGIN` cells beyond the lab's edges are drawn too (outside counts as wall).
//!
//! `LOG_FROM=n`: from cycle n on, one line per cycle with the watched robot's IR values, the
//! collision flag, the acting behaviour, the wheel powers, Plan's waypoint, the agent's
//! pose estimate, the end of Plan's path (`end`: its goal), whether the beacon is in sight
//! and whether the agent holds an estimate of the beacon's position, and the true pose.
//!
//! Each printed cycle also says, per target, whether its centre is explored and, if not,
//! whether its unknown region is a pocket the planner puts off (`PlanTuning::
//! frontier_min_unknown`), and how far the robot has driven. `SIM_TIME=n` runs to n cycles
//! instead of the default 1800 (to see what more time would bring).

use ciberrato::agent::planner::{PlanGoal, Planner};
use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::sim::{SimConfig, SimState, Simulator};

/// Cells drawn beyond the lab's edges on every side (outside the lab counts as wall).
const MARGIN: i32 = 4;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() == 6, "usage: LAB GRID POS SEED CYCLE[,CYCLE...]");
    let lab = load_lab(std::path::Path::new(&args[1]))?;
    let grid = load_grid(std::path::Path::new(&args[2]))?;
    let pos: u32 = args[3].parse()?;
    let seed: u64 = args[4].parse()?;
    let cycles: Vec<u32> = args[5]
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    // BEACON=0: beacon sensor off; AGENT_SEED=n: the agents' base seed (default SEED × 1000,
    // as `measure_agent` uses).
    let params = Parameters {
        beacon_sensor: std::env::var("BEACON").map_or(true, |v| v != "0"),
        sim_time: std::env::var("SIM_TIME")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(Parameters::default().sim_time),
        ..Parameters::default()
    };
    let mut sim = Simulator::new(SimConfig {
        lab: lab.clone(),
        grid,
        params,
        seed,
        scoring: 0,
    })?;
    // TEAM=n: positions 1..=n run together (the watched one among them).
    let team: u32 = std::env::var("TEAM")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let positions: Vec<u32> = if team > 0 {
        (1..=team).collect()
    } else {
        vec![pos]
    };
    let agent_seed: u64 = std::env::var("AGENT_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(seed.wrapping_mul(1000));
    let mut agents = Vec::new();
    for &p in &positions {
        let config = AgentConfig {
            seed: agent_seed.wrapping_add(u64::from(p)),
            id: Some(p),
            ..AgentConfig::default()
        };
        sim.queue_registration(u64::from(p), config.registration(format!("map{p}"), p));
        let agent = Agent::new(config, sim.params());
        agents.push((p, agent, SensorCache::new()));
    }
    sim.step();
    sim.start();
    // FACTORS=1: print the planner's cost factors instead (`#` solid, `H` within the hard
    // clearance, `w` weak obstacle, digits the soft clearance factor, `o` free path cells).
    let factors = std::env::var("FACTORS").is_ok();
    // LOG_FROM=n: the per-cycle log described at the top.
    let log_from: Option<u32> = std::env::var("LOG_FROM").ok().and_then(|v| v.parse().ok());
    let geometry = WorldGeometry::from_lab(&lab);
    let mut origin: Option<(f64, f64)> = None;
    let last = cycles.iter().copied().max().unwrap_or(0);
    while sim.time() <= last && sim.state() != SimState::Finished {
        let output = sim.step();
        let mut answers = Vec::new();
        let mut log_line = String::new();
        for (robot_id, measures) in &output.measures {
            if let Some((_, agent, cache)) = agents.iter_mut().find(|(p, _, _)| p == robot_id) {
                let freshness = cache.update(measures);
                let actions = agent.decide(cache, freshness);
                if *robot_id == pos && log_from.is_some_and(|f| measures.time >= f) {
                    let ir: Vec<String> = measures
                        .ir
                        .iter()
                        .map(|v| v.map_or("-".into(), |v| format!("{v:.2}")))
                        .collect();
                    log_line = format!(
                        "{} ir {} coll {:?} {:?} wheels {:?} {:?} waypoint {:?} pose ({:.2},{:.2}) end {:?} beacon {} estimate {}",
                        measures.time,
                        ir.join(" "),
                        measures.collision,
                        agent.memory().last_behaviour,
                        actions.left_motor,
                        actions.right_motor,
                        agent
                            .memory()
                            .waypoint
                            .map(|(x, y)| (format!("{x:.2}"), format!("{y:.2}"))),
                        agent.memory().pose.x,
                        agent.memory().pose.y,
                        agent
                            .memory()
                            .plan_end
                            .map(|(x, y)| (format!("{x:.2}"), format!("{y:.2}"))),
                        agent.memory().beacon_bearing.is_some(),
                        agent.memory().beacon_estimate().is_some(),
                    );
                }
                answers.push((*robot_id, actions));
            }
        }
        for (robot_id, actions) in answers {
            sim.queue_actions(robot_id, actions);
        }
        let Some(truth) = sim.robots().find(|r| r.id == pos) else {
            anyhow::bail!("no robot");
        };
        if !log_line.is_empty() {
            println!(
                "{log_line} at ({:.2},{:.2}) {:.0}°",
                truth.x,
                truth.y,
                truth.dir.to_degrees()
            );
        }
        let others: Vec<(f64, f64)> = sim
            .robots()
            .filter(|r| r.id != pos)
            .map(|r| (r.x, r.y))
            .collect();
        let Some((_, agent, _)) = agents.iter().find(|(p, _, _)| *p == pos) else {
            anyhow::bail!("no agent");
        };
        let pose = agent.memory().pose;
        if origin.is_none() {
            origin = Some((truth.x - pose.x, truth.y - pose.y));
        }
        if cycles.contains(&sim.time()) {
            let (ox, oy) = origin.unwrap_or((0.0, 0.0));
            let map = &agent.memory().map;
            let cell = map.cell_size();
            let solid_at = map.tuning().solid_at;
            let memory = agent.memory();
            let mut planner = Planner::new();
            // Roughly the goal Plan picks: the estimate, else a point far along the beacon's
            // bearing, else the nearest frontier (without its estimate-agreement check and its
            // memory of a bearing seen in the last `plan.bearing_memory` cycles).
            let t = &memory.tuning;
            let goal = match (memory.beacon_estimate(), memory.beacon_bearing) {
                (Some((x, y)), _) => PlanGoal::Point { x, y },
                (None, Some(bearing)) => {
                    let direction = pose.heading + bearing;
                    PlanGoal::Point {
                        x: pose.x + t.plan.bearing_distance * direction.cos(),
                        y: pose.y + t.plan.bearing_distance * direction.sin(),
                    }
                }
                (None, None) => PlanGoal::Frontier {
                    min_distance: t.plan.frontier_distance,
                    heading: Some(pose.heading),
                    skip_pockets: memory.beacon_reporting,
                    covered: memory.covered,
                },
            };
            println!("goal {goal:?}");
            let path_cells: Vec<(i32, i32)> = planner
                .plan(map, (pose.x, pose.y), goal, &t.planner)
                .unwrap_or_default()
                .into_iter()
                .map(|(x, y)| map.cell_of(x, y))
                .collect();
            // A frontier goal that leads nowhere is a pocket (`PlanTuning::frontier_min_unknown`).
            let pocket = matches!(goal, PlanGoal::Frontier { .. })
                && path_cells.last().is_some_and(|&c| {
                    !planner.leads_somewhere(map, c, t.planner.frontier_min_unknown)
                });
            println!(
                "estimate {:?} path {} cells{}",
                memory.beacon_estimate(),
                path_cells.len(),
                if pocket { " to a pocket" } else { "" }
            );
            // Whether the target centre is still unexplored, and if so whether Plan would
            // treat its unknown region as a pocket (see `PlanTuning::frontier_min_unknown`).
            for (k, target) in lab.targets.iter().enumerate() {
                let centre = map.cell_of(target.x - ox, target.y - oy);
                let status = if map.observed(centre) {
                    "explored"
                } else if planner.leads_somewhere(map, centre, t.planner.frontier_min_unknown) {
                    "unexplored, in an open region"
                } else {
                    "unexplored, in a pocket"
                };
                println!("target {k}: {status}; odometer {:.1}", memory.odometer);
            }
            println!(
                "cycle {} behaviour {:?} true ({:.2},{:.2}) estimate ({:.2},{:.2}) dir {:.0}° est {:.0}°",
                sim.time(),
                agent.active_behaviour(),
                truth.x,
                truth.y,
                pose.x + ox,
                pose.y + oy,
                truth.dir.to_degrees(),
                pose.heading.to_degrees()
            );
            // Cells inside the lab, then `MARGIN` more on every side.
            let (cols, rows) = (
                (lab.width / cell).ceil() as i32,
                (lab.height / cell).ceil() as i32,
            );
            for row in (-MARGIN..rows + MARGIN).rev() {
                let line: String = (-MARGIN..cols + MARGIN)
                    .map(|col| {
                        let x = (f64::from(col) + 0.5) * cell;
                        let y = (f64::from(row) + 0.5) * cell;
                        let wall = x < 0.0
                            || y < 0.0
                            || x > lab.width
                            || y > lab.height
                            || geometry.inside_any_wall(Point::new(x, y));
                        let c = map.cell_of(x - ox, y - oy);
                        let evidence = map.evidence(c);
                        if (truth.x - x).abs() < cell / 2.0 && (truth.y - y).abs() < cell / 2.0 {
                            return 'R';
                        }
                        if others.iter().any(|&(rx, ry)| {
                            (rx - x).abs() < cell / 2.0 && (ry - y).abs() < cell / 2.0
                        }) {
                            return 'O';
                        }
                        if (pose.x + ox - x).abs() < cell / 2.0
                            && (pose.y + oy - y).abs() < cell / 2.0
                        {
                            return 'r';
                        }
                        if factors {
                            return match planner.factor_at(c) {
                                Some(f) if f.is_infinite() => '#',
                                Some(f) if f >= 40.0 => 'H',
                                Some(f) if f >= 10.0 => 'w',
                                Some(f) if f > 1.0 => (b'0' + (f as u8).min(9)) as char,
                                Some(_) if path_cells.contains(&c) => 'o',
                                Some(_) => '.',
                                None => ' ',
                            };
                        }
                        if path_cells.contains(&c) {
                            return if wall { '@' } else { 'o' };
                        }
                        match (wall, map.occupied(c), evidence >= solid_at) {
                            (true, true, true) => '#',
                            (true, true, false) => 'x',
                            (true, false, _) if map.observed(c) => '-',
                            (true, false, _) => '+',
                            (false, true, true) => 'S',
                            (false, true, false) => 's',
                            (false, false, _)
                                if lab
                                    .targets
                                    .iter()
                                    .any(|t| (t.x - x).hypot(t.y - y) < t.radius) =>
                            {
                                'T'
                            }
                            (false, false, _) if map.observed(c) => '.',
                            _ => ' ',
                        }
                    })
                    .collect();
                println!("{line}");
            }
        }
    }
    Ok(())
}
