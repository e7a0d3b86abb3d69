//! Measures the default agent on the embedded simulator: one robot per run from each start
//! position of every lab of `INDEX.tsv` (or of our own maps, or full teams), several seeds,
//! default noise, lockstep. Prints one table row per lab: runs, beacon reached %, median cycles.
//!
//! `cargo run --release --example measure_agent` — environment knobs:
//! `SET=labs|maps|team` (default labs), `LABS=dir` (with `SET=labs`: the `INDEX.tsv` of `dir`,
//! e.g. a `ciberrato labgen` set, instead of the competition labs of `tests/fixtures/labs`),
//! `BEACON=0` (beacon sensor off), `SEEDS=n` (default 3), `ONLY=substring` (labs to run),
//! `DETAIL=1` (one line per run, with the robot's closest approach to a target's centre and its
//! cycle), `THREADS=n` (default 2), `SIM_TIME=n` (default: the lab's, 1800),
//! `BEHAVIOURS=list` (default: the default priority list). The last line is the time per
//! robot-cycle (simulator step share + decision), for comparing agent costs with `THREADS=1`.

use ciberrato::agent::{AgentConfig, default_behaviours, parse_behaviours};
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::sim::setup::WorldSpec;
use ciberrato::tools::episode::{Episode, EpisodeRobot, run_episode};
use std::path::PathBuf;
use std::sync::Mutex;

struct World {
    name: String,
    lab: PathBuf,
    grid: PathBuf,
    param: Option<PathBuf>,
}

/// One robot of one run: world, robots in the run, seed, the robot, and its closest approach to
/// a target's centre (distance, cycle; recorded with `DETAIL` only).
type RunRow = (usize, usize, u64, EpisodeRobot, Option<(f64, u32)>);

struct Job {
    world: usize,
    positions: Vec<u32>,
    seed: u64,
}

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn worlds(set: &str) -> anyhow::Result<Vec<World>> {
    if set == "labs" {
        let labs = std::env::var("LABS").map_or_else(
            |_| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/labs"),
            PathBuf::from,
        );
        let index = std::fs::read_to_string(labs.join("INDEX.tsv"))?;
        Ok(index
            .lines()
            .filter(|l| !l.starts_with('#'))
            .filter_map(|l| {
                let mut cols = l.split('\t');
                let (lab, grid) = (cols.next()?, cols.next()?);
                Some(World {
                    name: lab.to_string(),
                    lab: labs.join(lab),
                    grid: labs.join(grid),
                    param: None,
                })
            })
            .collect())
    } else {
        let names: &[&str] = if set == "team" {
            &["default"]
        } else {
            &["default", "open", "maze"]
        };
        Ok(names
            .iter()
            .map(|n| {
                let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                    .join("maps")
                    .join(n);
                World {
                    name: format!("maps/{n}"),
                    lab: dir.join("lab.xml"),
                    grid: dir.join("grid.xml"),
                    param: Some(dir.join("params.xml")),
                }
            })
            .collect())
    }
}

/// `TRACE=lab:pos:seed`: one run with its trajectory drawn over the lab (3 chars per unit); with
/// `SET=team` the whole team runs, the others' last positions drawn as their position numbers'
/// letters (`a` = 1).
fn trace(spec: &str, worlds: &[World], beacon: bool, team: bool) -> anyhow::Result<()> {
    let parts: Vec<&str> = spec.split(':').collect();
    let (name, pos, seed) = (parts[0], parts[1].parse::<u32>()?, parts[2].parse::<u64>()?);
    let w = worlds
        .iter()
        .find(|w| w.name.contains(name))
        .ok_or(anyhow::anyhow!("no lab"))?;
    let mut sim = WorldSpec {
        lab: Some(w.lab.clone()),
        grid: Some(w.grid.clone()),
        param: w.param.clone(),
        gps: false,
        beacon,
        compass: false,
        sim_time: None,
        cycle_ms: None,
        seed,
        scoring: 0,
    }
    .load()?;
    sim.params.beacon_sensor = beacon;
    let lab = sim.lab.clone();
    let positions = if team {
        (1..=sim.grid.positions.len().min(5) as u32).collect()
    } else {
        vec![pos]
    };
    let r = run_episode(&Episode {
        sim,
        positions,
        agent: AgentConfig {
            seed: seed.wrapping_mul(1000),
            ..AgentConfig::default()
        },
        record_trajectories: true,
        stop_when_all_reached: !team,
    })?;
    let robot = r
        .robots
        .iter()
        .find(|r| r.pos == pos)
        .ok_or(anyhow::anyhow!("no such position"))?;
    let scale = 3.0;
    let (cols, rows) = (
        (lab.width * scale) as usize + 1,
        (lab.height * scale / 2.0) as usize + 1,
    );
    let geometry = WorldGeometry::from_lab(&lab);
    let mut canvas = vec![vec![' '; cols]; rows];
    for (row, line) in canvas.iter_mut().enumerate() {
        for (col, ch) in line.iter_mut().enumerate() {
            let x = (col as f64 + 0.5) / scale;
            let y = lab.height - (row as f64 + 0.5) * 2.0 / scale;
            if geometry.inside_any_wall(Point::new(x, y)) {
                *ch = '#';
            }
            if lab
                .targets
                .iter()
                .any(|t| (t.x - x).hypot(t.y - y) < t.radius)
            {
                *ch = 'T';
            }
        }
    }
    for (i, p) in robot.trajectory.iter().enumerate() {
        let col = (p.x * scale) as usize;
        let row = ((lab.height - p.y) * scale / 2.0) as usize;
        if let Some(ch) = canvas.get_mut(row).and_then(|l| l.get_mut(col)) {
            let digit = (i * 10 / robot.trajectory.len().max(1)) as u8;
            *ch = (b'0' + digit) as char;
        }
    }
    for other in r.robots.iter().filter(|o| o.pos != pos) {
        if let Some(p) = other.trajectory.last() {
            let col = (p.x * scale) as usize;
            let row = ((lab.height - p.y) * scale / 2.0) as usize;
            if let Some(ch) = canvas.get_mut(row).and_then(|l| l.get_mut(col)) {
                *ch = (b'a' + (other.pos as u8).saturating_sub(1)) as char;
            }
            println!(
                "robot {} ends at ({:.2},{:.2}) reached {:?}",
                other.pos, p.x, p.y, other.reached_cycle
            );
        }
    }
    for line in canvas {
        println!("{}", line.into_iter().collect::<String>());
    }
    for p in robot.trajectory.iter().step_by(50) {
        print!("{}:({:.1},{:.1}) ", p.time, p.x, p.y);
    }
    println!();
    println!("reached {:?} {:?}", robot.reached_cycle, robot.behaviours);
    let steps: Vec<f64> = robot
        .trajectory
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .collect();
    let share = |lo: f64, hi: f64| {
        100.0 * steps.iter().filter(|&&d| d >= lo && d < hi).count() as f64
            / steps.len().max(1) as f64
    };
    println!(
        "speed: mean {:.3} units/cycle; cycles below 0.02: {:.0} %, 0.02-0.1: {:.0} %, 0.1-0.14: {:.0} %, above: {:.0} %",
        steps.iter().sum::<f64>() / steps.len().max(1) as f64,
        share(0.0, 0.02),
        share(0.02, 0.1),
        share(0.1, 0.14),
        share(0.14, 1.0)
    );
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let set = std::env::var("SET").unwrap_or_else(|_| "labs".into());
    let beacon = std::env::var("BEACON").map_or(true, |v| v != "0");
    let seeds: u64 = env_or("SEEDS", 3);
    let threads: usize = env_or("THREADS", 2);
    let detail = std::env::var("DETAIL").is_ok();
    let only = std::env::var("ONLY").ok();
    let sim_time: Option<u32> = std::env::var("SIM_TIME").ok().and_then(|v| v.parse().ok());
    let behaviours = match std::env::var("BEHAVIOURS") {
        Ok(list) => parse_behaviours(&list)?,
        Err(_) => default_behaviours(),
    };
    let worlds: Vec<World> = worlds(&set)?
        .into_iter()
        .filter(|w| only.as_ref().is_none_or(|o| w.name.contains(o.as_str())))
        .collect();
    if let Ok(spec) = std::env::var("TRACE") {
        return trace(&spec, &worlds, beacon, set == "team");
    }

    let mut jobs = Vec::new();
    for (wi, w) in worlds.iter().enumerate() {
        let spec = WorldSpec {
            lab: Some(w.lab.clone()),
            grid: Some(w.grid.clone()),
            param: w.param.clone(),
            gps: false,
            beacon: false,
            compass: false,
            sim_time,
            cycle_ms: None,
            seed: 0,
            scoring: 0,
        };
        let n = spec.load()?.grid.positions.len().min(5) as u32;
        for seed in 0..seeds {
            if set == "team" {
                jobs.push(Job {
                    world: wi,
                    positions: (1..=n).collect(),
                    seed,
                });
            } else {
                for pos in 1..=n {
                    jobs.push(Job {
                        world: wi,
                        positions: vec![pos],
                        seed,
                    });
                }
            }
        }
    }

    let queue = Mutex::new(jobs.into_iter().enumerate().collect::<Vec<_>>());
    let results: Mutex<Vec<RunRow>> = Mutex::new(Vec::new());
    let robot_cycles = std::sync::atomic::AtomicU64::new(0);
    let clock = std::time::Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                while let Some((_, job)) = queue.lock().ok().and_then(|mut q| q.pop()) {
                    let w = &worlds[job.world];
                    let spec = WorldSpec {
                        lab: Some(w.lab.clone()),
                        grid: Some(w.grid.clone()),
                        param: w.param.clone(),
                        gps: false,
                        beacon,
                        compass: false,
                        sim_time,
                        cycle_ms: None,
                        seed: job.seed,
                        scoring: 0,
                    };
                    let Ok(mut sim) = spec.load() else { continue };
                    sim.params.beacon_sensor = beacon;
                    let targets: Vec<(f64, f64)> =
                        sim.lab.targets.iter().map(|t| (t.x, t.y)).collect();
                    let episode = Episode {
                        sim,
                        positions: job.positions.clone(),
                        agent: AgentConfig {
                            seed: job.seed * 1000,
                            behaviours: behaviours.clone(),
                            ..AgentConfig::default()
                        },
                        record_trajectories: detail,
                        stop_when_all_reached: set != "team",
                    };
                    let Ok(r) = run_episode(&episode) else {
                        continue;
                    };
                    robot_cycles.fetch_add(
                        u64::from(r.cycles) * r.robots.len() as u64,
                        std::sync::atomic::Ordering::Relaxed,
                    );
                    let n = r.robots.len();
                    if let Ok(mut out) = results.lock() {
                        for mut robot in r.robots {
                            let closest = robot
                                .trajectory
                                .iter()
                                .filter_map(|p| {
                                    targets
                                        .iter()
                                        .map(|&(x, y)| (p.x - x).hypot(p.y - y))
                                        .min_by(f64::total_cmp)
                                        .map(|d| (d, p.time))
                                })
                                .min_by(|a, b| a.0.total_cmp(&b.0));
                            // Thousands of runs: the trajectories are not kept.
                            robot.trajectory = Vec::new();
                            out.push((job.world, n, job.seed, robot, closest));
                        }
                    }
                }
            });
        }
    });

    let elapsed = clock.elapsed();
    let robot_cycles = robot_cycles.into_inner();
    let mut results = results.into_inner()?;
    results.sort_by_key(|(w, _, seed, r, _)| (*w, *seed, r.pos));
    println!(
        "set={set} beacon={beacon} seeds={seeds} sim_time={}",
        sim_time.map_or("lab".into(), |t| t.to_string())
    );
    println!("| lab | runs | beacon reached % | median cycles to reach |");
    println!("|---|---|---|---|");
    let (mut all_runs, mut all_reached, mut all_cycles) = (0usize, 0usize, Vec::new());
    for (wi, w) in worlds.iter().enumerate() {
        let rows: Vec<_> = results.iter().filter(|(x, ..)| *x == wi).collect();
        if detail {
            for (_, _, seed, r, closest) in &rows {
                let top: Vec<_> = r.behaviours.iter().filter(|(_, c)| *c > 0).collect();
                let closest = closest.map_or(String::new(), |(d, time)| {
                    format!(" closest {d:.1} at cycle {time}")
                });
                println!(
                    "  {} pos {} seed {seed}: reached {:?} finished {} collisions {}{closest} {:?}",
                    w.name, r.pos, r.reached_cycle, r.finished, r.collisions, top
                );
            }
        }
        let mut cycles: Vec<u32> = rows
            .iter()
            .filter_map(|(.., r, _)| r.reached_cycle)
            .collect();
        cycles.sort_unstable();
        let median = cycles
            .get(cycles.len() / 2)
            .map_or("-".into(), |c| c.to_string());
        println!(
            "| {} | {} | {:.0} | {} |",
            w.name,
            rows.len(),
            100.0 * cycles.len() as f64 / rows.len().max(1) as f64,
            median
        );
        all_runs += rows.len();
        all_reached += cycles.len();
        all_cycles.extend(cycles);
    }
    all_cycles.sort_unstable();
    println!(
        "| TOTAL | {all_runs} | {:.1} | {} |",
        100.0 * all_reached as f64 / all_runs.max(1) as f64,
        all_cycles.get(all_cycles.len() / 2).map_or(0, |c| *c)
    );
    println!(
        "{robot_cycles} robot-cycles in {:.2} s wall on {threads} thread(s): {:.1} µs per robot-cycle",
        elapsed.as_secs_f64(),
        elapsed.as_secs_f64() * 1e6 * threads.max(1) as f64 / robot_cycles.max(1) as f64
    );
    Ok(())
}
