//! The runs of an evaluation: which runs there are, the path lower bounds of their starts, one
//! run on the step engine and what it becomes in the report, spread over threads.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::cases::LabCase;
use super::{
    AGENT_DOMAIN, EvalConfig, EvalError, Outcome, RobotRun, RunRecord, SIM_DOMAIN, STUCK_RADIUS,
    STUCK_WINDOW, run_seed,
};
use crate::agent::AgentConfig;
use crate::sim::SimConfig;
use crate::sim::TrajectoryPoint;
use crate::sim::geometry::Point;
use crate::tools::episode::{Episode, EpisodeResult, EpisodeRobot, run_episode};
use crate::tools::lower_bound::LowerBound;
use crate::tools::svg::{self, RobotTrack};

/// One run to make.
pub(super) struct Job {
    lab_index: usize,
    /// The position of a one-robot run; 0 for positions 1..N together.
    position: u32,
    positions: Vec<u32>,
    seed_index: u32,
}

/// The runs of the evaluation's shard (all of them without one), in the sweep's order.
pub(super) fn jobs_of(config: &EvalConfig) -> Vec<Job> {
    let jobs = sweep_of(config);
    match config.shard {
        Some(shard) => jobs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| shard.holds(*i))
            .map(|(_, job)| job)
            .collect(),
        None => jobs,
    }
}

/// The number of runs of the whole sweep, whatever the shard.
pub(super) fn sweep_len(config: &EvalConfig) -> usize {
    sweep_of(config).len()
}

/// Every run of the sweep, lab by lab: each start × seed with one robot per run, or each seed
/// with positions 1..N together.
fn sweep_of(config: &EvalConfig) -> Vec<Job> {
    let mut jobs = Vec::new();
    for (lab_index, case) in config.labs.iter().enumerate() {
        let starts = case.grid.positions.len() as u32;
        if config.robots <= 1 {
            for position in 1..=starts {
                for seed_index in 0..config.seeds {
                    jobs.push(Job {
                        lab_index,
                        position,
                        positions: vec![position],
                        seed_index,
                    });
                }
            }
        } else {
            for seed_index in 0..config.seeds {
                jobs.push(Job {
                    lab_index,
                    position: 0,
                    positions: (1..=config.robots).collect(),
                    seed_index,
                });
            }
        }
    }
    jobs
}

/// `work(i)` for every `i` in `0..count` on `threads` scoped threads, each claiming the next
/// index; `done(n)` after each, with the number finished so far. The results in index order, so
/// they do not depend on the number of threads. Once `stop` is set no index is claimed and the
/// ones claimed are finished: the results are those of `0..k` for some `k <= count`.
pub(crate) fn parallel_map<R: Send>(
    count: usize,
    threads: usize,
    work: impl Fn(usize) -> R + Sync,
    done: impl Fn(usize) + Sync,
    stop: &AtomicBool,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(count));
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    // Every index claimed is worked, so the results are a prefix.
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= count {
                        break;
                    }
                    let result = work(i);
                    if let Ok(mut r) = results.lock() {
                        r.push((i, result));
                    }
                    done(finished.fetch_add(1, Ordering::Relaxed) + 1);
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}

/// The path lower bound of every start position of every lab some job runs on (one lab per
/// claim); none for the other labs.
pub(super) fn lower_bounds(
    config: &EvalConfig,
    jobs: &[Job],
    threads: usize,
) -> Vec<Vec<Option<f64>>> {
    parallel_map(
        config.labs.len(),
        threads,
        |i| {
            if !jobs.iter().any(|job| job.lab_index == i) {
                return Vec::new();
            }
            let case = &config.labs[i];
            let search = LowerBound::new(&case.lab);
            case.grid
                .positions
                .iter()
                .map(|p| search.cycles_from(Point::new(p.x, p.y)))
                .collect()
        },
        |_| {},
        // Every lab's bounds, or the runs' indices would not match.
        &AtomicBool::new(false),
    )
}

/// The records of the jobs, in job order; `progress(done, total)` after every run. Once `stop`
/// is set no job starts: the records are those of the first jobs. The first job that failed
/// (in job order) is the error.
pub(super) fn run_jobs(
    config: &EvalConfig,
    bounds: &[Vec<Option<f64>>],
    jobs: &[Job],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
) -> Result<Vec<RunRecord>, EvalError> {
    parallel_map(
        jobs.len(),
        threads,
        |i| run_job(config, bounds, &jobs[i]),
        |done| progress(done, jobs.len()),
        stop,
    )
    .into_iter()
    .collect()
}

/// One run on the step engine, its robots' outcomes, and its SVG when asked for.
fn run_job(
    config: &EvalConfig,
    bounds: &[Vec<Option<f64>>],
    job: &Job,
) -> Result<RunRecord, EvalError> {
    let case = config.labs.get(job.lab_index).ok_or(EvalError::NoLabs {
        path: PathBuf::new(),
    })?;
    let seed = |domain| {
        run_seed(
            domain,
            config.base_seed,
            job.lab_index,
            job.position,
            job.seed_index,
        )
    };
    let (agent_seed, sim_seed) = (seed(AGENT_DOMAIN), seed(SIM_DOMAIN));
    let episode = episode_of(config, case, job, agent_seed, sim_seed);
    let bound_of = |pos: u32| {
        bounds
            .get(job.lab_index)
            .and_then(|b| b.get((pos as usize).checked_sub(1)?))
            .copied()
            .flatten()
    };
    let mut record = RunRecord {
        lab: case.name.clone(),
        lab_index: job.lab_index,
        seed_index: job.seed_index,
        agent_seed,
        sim_seed,
        cycles: 0,
        error: None,
        robots: Vec::new(),
    };
    match run_episode(&episode) {
        Ok(result) => {
            record.cycles = result.cycles;
            record.robots = result
                .robots
                .iter()
                .map(|robot| robot_run(robot, bound_of(robot.pos)))
                .collect();
            if let Some(dir) = &config.svg_dir {
                write_svg(dir, case, job, &record, &result)?;
            }
        }
        Err(e) => {
            record.error = Some(e.to_string());
            record.robots = job
                .positions
                .iter()
                .map(|&pos| failed_run(pos, bound_of(pos)))
                .collect();
        }
    }
    Ok(record)
}

/// What a robot of a run that did run becomes in the report.
fn robot_run(robot: &EpisodeRobot, lower_bound_cycles: Option<f64>) -> RobotRun {
    RobotRun {
        pos: robot.pos,
        outcome: outcome_of(robot),
        reached_cycle: robot.reached_cycle,
        visited_mask: robot.visited_mask.clone(),
        returned: robot.returned,
        home_distance: (robot.home_distance * 1e4).round() / 1e4,
        mission_complete: robot.mission_complete,
        collisions: robot.collisions,
        score: robot.score,
        lower_bound_cycles,
        ratio: match (robot.reached_cycle, lower_bound_cycles) {
            (Some(c), Some(lb)) if lb > 0.0 => Some(f64::from(c) / lb),
            _ => None,
        },
    }
}

/// A robot of a run that could not start.
fn failed_run(pos: u32, lower_bound_cycles: Option<f64>) -> RobotRun {
    RobotRun {
        pos,
        outcome: Outcome::Error,
        reached_cycle: None,
        visited_mask: String::new(),
        returned: false,
        home_distance: 0.0,
        mission_complete: false,
        collisions: 0,
        score: 0,
        lower_bound_cycles,
        ratio: None,
    }
}

/// The run's episode: the lab with the evaluation's parameters, the job's robots with the
/// evaluation's behaviours, trajectories recorded for the outcomes.
fn episode_of(
    config: &EvalConfig,
    case: &LabCase,
    job: &Job,
    agent_seed: u64,
    sim_seed: u64,
) -> Episode {
    Episode {
        sim: SimConfig {
            lab: case.lab.clone(),
            grid: case.grid.clone(),
            params: config.params.clone(),
            seed: sim_seed,
            scoring: 0,
        },
        positions: job.positions.clone(),
        agent: AgentConfig {
            behaviours: config.behaviours.clone(),
            seed: agent_seed,
            ..AgentConfig::default()
        },
        record_trajectories: true,
        stop_when_all_reached: false,
    }
}

/// The run's lab with every robot's trajectory, as an SVG file in `dir`.
fn write_svg(
    dir: &Path,
    case: &LabCase,
    job: &Job,
    record: &RunRecord,
    result: &EpisodeResult,
) -> Result<(), EvalError> {
    let title = format!(
        "{} seed {} (agent {:#x}, sim {:#x})",
        case.name, job.seed_index, record.agent_seed, record.sim_seed
    );
    let path = dir.join(svg_name(
        job.lab_index,
        &case.name,
        job.position,
        job.seed_index,
    ));
    let tracks: Vec<RobotTrack> = result
        .robots
        .iter()
        .map(|r| RobotTrack {
            label: format!("pos {}", r.pos),
            points: r.trajectory.clone(),
            arrival_cycle: r.reached_cycle,
            estimate: r.estimate_path.clone(),
        })
        .collect();
    std::fs::write(&path, svg::render(&case.lab, &case.grid, &tracks, &title))
        .map_err(|source| EvalError::Write { path, source })
}

/// Whether a trajectory stayed within [`STUCK_RADIUS`] of its end over the last
/// [`STUCK_WINDOW`] cycles (a run shorter than the window is not judged stuck).
pub fn barely_moved(points: &[TrajectoryPoint]) -> bool {
    let Some(last) = points.last() else {
        return false;
    };
    let Some(first) = points.first() else {
        return false;
    };
    if last.time.saturating_sub(first.time) < STUCK_WINDOW {
        return false;
    }
    let from = last.time - STUCK_WINDOW;
    points
        .iter()
        .rev()
        .take_while(|p| p.time >= from)
        .all(|p| (p.x - last.x).hypot(p.y - last.y) <= STUCK_RADIUS)
}

/// How a robot of a run that did run ended.
fn outcome_of(robot: &EpisodeRobot) -> Outcome {
    if robot.refused {
        Outcome::Refused
    } else if robot.reached_cycle.is_some() {
        Outcome::Reached
    } else if barely_moved(&robot.trajectory) {
        Outcome::Stuck
    } else {
        Outcome::Timeout
    }
}

/// A lab name's file stem with every character but ASCII alphanumerics, `-` and `_` as `_`.
fn file_stem(name: &str) -> String {
    let stem = Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "lab".into());
    stem.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The file name of a run's SVG in `--svg-dir`.
pub fn svg_name(lab_index: usize, lab_name: &str, position: u32, seed_index: u32) -> String {
    let who = if position == 0 {
        "team".to_string()
    } else {
        format!("p{position}")
    };
    format!(
        "{:02}_{}_{who}_s{seed_index}.svg",
        lab_index,
        file_stem(lab_name)
    )
}
