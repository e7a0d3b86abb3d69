//! Where a team's collisions happen: runs teams of N on the first LABS labs of an index
//! (embedded simulator, lockstep, default noise, beacon on) and sorts every collision (a
//! rising edge of the simulator's count, as scored) by what the robot and the nearest other
//! robot were doing.
//!
//! `cargo run --release --example team_collisions -- INDEX.tsv LABS SEEDS [N]`
//!
//! Classes: wall or robot; the robot's phase (`seek` before target 0, `visit` with targets
//! left, `return`); the nearest robot within 1.6 (`parked` once finished); the behaviour that
//! chose the command which ran into it; the cycle band; the distance from its own start.
//! `VERBOSE=1` also prints one line per collision: speeds, the nearest robot's bearing and IR.
//! It also splits the cycles before target 0 by behaviour, and by whether another robot is
//! within 1.6 (`NEAR=d`: d), for the robots that got there after cycle 900 or never and for
//! the others.

use std::collections::BTreeMap;
use std::path::Path;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::protocol::{Grid, Lab, Parameters, RobotState, Wall};
use ciberrato::sensors::SensorCache;
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::sim::path::PathGraph;
use ciberrato::sim::{RobotSnapshot, SimConfig, SimState, Simulator};

#[derive(Default)]
struct Tally {
    classes: BTreeMap<String, u32>,
    /// Robot-runs that missed target 0 or did not end home after their return, by where they
    /// spent their last 600 cycles.
    failures: BTreeMap<String, u32>,
    /// Robot-cycles by the behaviour in control, before the robot ended.
    control: BTreeMap<String, u32>,
    /// Robot-cycles before target 0 by the behaviour in control, of robots that reached it
    /// after cycle 900 or never (`slow`) and of the others.
    slow: BTreeMap<String, u32>,
    fast: BTreeMap<String, u32>,
    collisions: u32,
    robot_runs: u32,
}

type Team = Vec<(u32, Agent, SensorCache)>;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 4, "usage: INDEX.tsv LABS SEEDS [N]");
    let index = Path::new(&args[1]);
    let dir = index.parent().unwrap_or(Path::new("."));
    let labs: usize = args[2].parse()?;
    let seeds: u64 = args[3].parse()?;
    let team: u32 = args.get(4).map_or(Ok(5), |s| s.parse())?;
    let verbose = std::env::var("VERBOSE").is_ok();
    let mut tally = Tally::default();
    let text = std::fs::read_to_string(index)?;
    for line in text.lines().filter(|l| !l.starts_with('#')).take(labs) {
        let mut cols = line.split('\t');
        let (Some(lab_file), Some(grid_file)) = (cols.next(), cols.next()) else {
            continue;
        };
        let lab = load_lab(&dir.join(lab_file))?;
        let grid = load_grid(&dir.join(grid_file))?;
        for seed in 0..seeds {
            let tag = format!("{lab_file} s{seed}");
            run(&lab, &grid, seed, team, &tag, verbose, &mut tally)?;
        }
    }
    println!(
        "{} collisions in {} robot-runs",
        tally.collisions, tally.robot_runs
    );
    let cycles: u32 = tally.control.values().sum();
    for (k, v) in &tally.control {
        let share = 100.0 * f64::from(*v) / f64::from(cycles.max(1));
        println!("{v:8} {share:5.1}% of robot-cycles: {k}");
    }
    for (title, table) in [
        ("slow to target 0", &tally.slow),
        ("the others", &tally.fast),
    ] {
        let cycles: u32 = table.values().sum();
        println!("before target 0, {title}: {cycles} robot-cycles");
        for (k, v) in table {
            let share = 100.0 * f64::from(*v) / f64::from(cycles.max(1));
            println!("{v:8} {share:5.1}%: {k}");
        }
    }
    for (k, v) in &tally.failures {
        println!("{v:6} failures: {k}");
    }
    for (k, v) in &tally.classes {
        let share = 100.0 * f64::from(*v) / f64::from(tally.collisions.max(1));
        println!("{v:6} {share:5.1}%  {k}");
    }
    Ok(())
}

/// One team run to SimTime, every collision into `tally`.
fn run(
    lab: &Lab,
    grid: &Grid,
    seed: u64,
    team: u32,
    tag: &str,
    verbose: bool,
    tally: &mut Tally,
) -> anyhow::Result<()> {
    let mut sim = Simulator::new(SimConfig {
        lab: lab.clone(),
        grid: grid.clone(),
        params: Parameters {
            beacon_sensor: true,
            ..Parameters::default()
        },
        seed: seed + 17,
        scoring: 0,
    })?;
    let mut agents: Team = Vec::new();
    for p in 1..=team {
        let config = AgentConfig {
            seed: seed * 1000 + u64::from(p),
            id: Some(p),
            ..AgentConfig::default()
        };
        sim.queue_registration(u64::from(p), config.registration(format!("c{p}"), p));
        agents.push((p, Agent::new(config, sim.params()), SensorCache::new()));
    }
    tally.robot_runs += team;
    sim.step();
    sim.start();
    let mut counts: BTreeMap<u32, u32> = BTreeMap::new();
    // Per robot: the behaviours in control before target 0, and the cycle it got there.
    let mut seeking: BTreeMap<u32, BTreeMap<String, u32>> = BTreeMap::new();
    let mut reached: BTreeMap<u32, u32> = BTreeMap::new();
    // Per robot: cycles of the last 600 spent within 1.6 of a parked (finished) robot.
    let mut by_parked: BTreeMap<u32, u32> = BTreeMap::new();
    let last_from = sim.params().sim_time.saturating_sub(600);
    while sim.state() != SimState::Finished {
        // The behaviour that chose the command the coming step executes.
        let acted: BTreeMap<u32, String> = agents
            .iter()
            .map(|(p, a, _)| (*p, format!("{:?}", a.memory().last_behaviour)))
            .collect();
        let output = sim.step();
        let mut answers = Vec::new();
        for (id, measures) in &output.measures {
            if let Some((_, agent, cache)) = agents.iter_mut().find(|(p, _, _)| p == id) {
                let fresh = cache.update(measures);
                answers.push((*id, agent.decide(cache, fresh)));
            }
        }
        for (id, actions) in answers {
            sim.queue_actions(id, actions);
        }
        for (_, agent, _) in &agents {
            if !agent.finished() {
                let name = agent.active_behaviour().unwrap_or("none");
                *tally.control.entry(name.to_string()).or_default() += 1;
            }
        }
        let robots: Vec<RobotSnapshot> = sim.robots().collect();
        for (p, agent, _) in &agents {
            let Some(r) = robots.iter().find(|r| r.id == *p) else {
                continue;
            };
            if r.score.visited_mask.starts_with('1') {
                reached.entry(*p).or_insert(sim.time());
            } else {
                let name = near_name(agent.active_behaviour().unwrap_or("none"), r, &robots);
                *seeking.entry(*p).or_default().entry(name).or_default() += 1;
            }
        }
        if sim.time() >= last_from {
            for r in &robots {
                if robots.iter().any(|o| {
                    o.id != r.id
                        && o.state == RobotState::Finished
                        && (o.x - r.x).hypot(o.y - r.y) < 1.6
                }) {
                    *by_parked.entry(r.id).or_default() += 1;
                }
            }
        }
        for r in &robots {
            let old = counts.insert(r.id, r.score.collisions).unwrap_or(0);
            let new = r.score.collisions.saturating_sub(old);
            if new == 0 {
                continue;
            }
            tally.collisions += new;
            let behaviour = acted.get(&r.id).map_or("?", String::as_str);
            for key in classes(r, &robots, behaviour, sim.time()) {
                *tally.classes.entry(key).or_default() += new;
            }
            if verbose {
                print_collision(tag, sim.time(), r, &robots, behaviour, &agents);
            }
        }
    }
    let end: Vec<RobotSnapshot> = sim.robots().collect();
    for (p, table) in seeking {
        let slow = reached.get(&p).is_none_or(|&t| t > 900);
        let into = if slow {
            &mut tally.slow
        } else {
            &mut tally.fast
        };
        for (k, v) in table {
            *into.entry(k).or_default() += v;
        }
    }
    for r in &end {
        let failure = if !r.score.visited_mask.starts_with('1') {
            "target 0 missed"
        } else if r.returned && (r.x - r.start_x).hypot(r.y - r.start_y) > 0.5 {
            "returned, not home"
        } else {
            continue;
        };
        let parked = by_parked.get(&r.id).copied().unwrap_or(0);
        let place = if parked >= 300 {
            "by a parked robot half the time or more"
        } else {
            "mostly elsewhere"
        };
        let goal = if failure == "target 0 missed" {
            lab.targets.first().map(|t| (t.x, t.y))
        } else {
            Some((r.start_x, r.start_y))
        };
        let cut = goal.is_some_and(|g| cut_off(lab, &end, r, g));
        let place = format!(
            "{place}, way {}",
            if cut {
                "cut off by parked robots"
            } else {
                "open"
            }
        );
        *tally
            .failures
            .entry(format!("{failure}, {place}"))
            .or_default() += 1;
    }
    Ok(())
}

/// Whether the robots finished at the end (drawn as square walls of side 1) leave no way for
/// robot `r`'s disc from where it stands to `goal`, where the lab alone leaves one.
fn cut_off(lab: &Lab, end: &[RobotSnapshot], r: &RobotSnapshot, goal: (f64, f64)) -> bool {
    let open = |lab: &Lab| {
        let graph = PathGraph::build(&WorldGeometry::from_lab(lab));
        let field = graph.field_from(Point::new(goal.0, goal.1));
        graph.distance(&field, Point::new(r.x, r.y)).is_finite()
    };
    let mut blocked = lab.clone();
    for o in end
        .iter()
        .filter(|o| o.id != r.id && o.state == RobotState::Finished)
    {
        blocked.walls.push(Wall {
            height: 4.0,
            corners: vec![
                (o.x - 0.5, o.y - 0.5),
                (o.x + 0.5, o.y - 0.5),
                (o.x + 0.5, o.y + 0.5),
                (o.x - 0.5, o.y + 0.5),
            ],
        });
    }
    open(lab) && !open(&blocked)
}

/// The behaviour's name, with whether another robot is within 1.6 (`NEAR=d`: within d).
fn near_name(behaviour: &str, r: &RobotSnapshot, robots: &[RobotSnapshot]) -> String {
    let within = std::env::var("NEAR")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1.6);
    let near = nearest(r, robots).is_some_and(|(d, _)| d < within);
    format!("{behaviour}{}", if near { " near a robot" } else { "" })
}

fn nearest<'a>(r: &RobotSnapshot, robots: &'a [RobotSnapshot]) -> Option<(f64, &'a RobotSnapshot)> {
    robots
        .iter()
        .filter(|o| o.id != r.id)
        .map(|o| ((o.x - r.x).hypot(o.y - r.y), o))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

fn classes(r: &RobotSnapshot, robots: &[RobotSnapshot], behaviour: &str, time: u32) -> Vec<String> {
    let kind = match (r.collision_wall, r.collision_robot) {
        (true, true) => "both",
        (true, false) => "wall",
        (false, true) => "robot",
        _ => "?",
    };
    let phase = if r.state == RobotState::Returning {
        "return"
    } else if r.score.visited_mask.starts_with('1') {
        "visit"
    } else {
        "seek"
    };
    let near = match nearest(r, robots) {
        Some((d, o)) if d < 1.6 && o.state == RobotState::Finished => "near-parked",
        Some((d, _)) if d < 1.6 => "near-moving",
        _ => "alone",
    };
    let band = match time {
        0..=60 => "t<=60",
        61..=300 => "t<=300",
        _ => "t>300",
    };
    let home = if (r.x - r.start_x).hypot(r.y - r.start_y) < 3.0 {
        "home<3"
    } else {
        "home>=3"
    };
    vec![
        format!("kind {kind}"),
        format!("phase {phase}"),
        format!("near {near}"),
        format!("kind+near {kind} {near}"),
        format!("phase+near {phase} {near}"),
        format!("behaviour {behaviour}"),
        format!("band {band}"),
        format!("home {home} {phase}"),
    ]
}

fn print_collision(
    tag: &str,
    time: u32,
    r: &RobotSnapshot,
    robots: &[RobotSnapshot],
    behaviour: &str,
    agents: &Team,
) {
    let speed = |s: &RobotSnapshot| 0.5 * (s.left_out + s.right_out);
    let near = nearest(r, robots).map_or(String::new(), |(d, o)| {
        let bearing = ((o.y - r.y).atan2(o.x - r.x) - r.dir).to_degrees();
        let bearing = (bearing + 540.0) % 360.0 - 180.0;
        format!(
            " | nearest r{} d {d:.2} at {bearing:.0}° {:?} v {:.3}",
            o.id,
            o.state,
            speed(o)
        )
    });
    let ir = agents
        .iter()
        .find(|(p, _, _)| *p == r.id)
        .map(|(_, _, c)| {
            c.ir.iter()
                .map(|v| v.map_or("-".to_string(), |s| format!("{:.2}", s.value)))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .unwrap_or_default();
    println!(
        "{tag} t{time} r{} at ({:.2},{:.2}) wall {} robot {} {behaviour} v {:.3} w {:.3}{near} | ir {ir}",
        r.id,
        r.x,
        r.y,
        r.collision_wall,
        r.collision_robot,
        speed(r),
        r.right_out - r.left_out,
    );
}
