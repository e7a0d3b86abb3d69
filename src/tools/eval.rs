//! Batch evaluation of the agent: every lab × start position × seed on the step engine,
//! in-process and lockstep ([`super::episode::run_episode`]), spread over threads, summarised per
//! lab and in total, with the path lower bound of every start ([`super::lower_bound`]).
//!
//! # Runs and seeds
//! With one robot per run, every start position of a lab's grid gets `seeds` runs; with N > 1
//! robots, each run fields positions 1..N together and a lab gets `seeds` runs. A run's agent
//! seed and its simulator (noise) seed are SplitMix64 hashes of (base seed, lab index, position,
//! seed index) under two different domain tags (position 0 stands for "1..N together"), so a run
//! is the same whatever the number of threads and whatever else is evaluated beside it.
//!
//! # Outcomes
//! What counts is what the simulator scored (spec §7.1). A robot *reached* the beacon when the
//! simulator had target 0 visited (VisitedMask\[0\]), and completed the *mission* when it had
//! every target visited, accepted the return and the robot ended within
//! [`HOME_TOLERANCE`](crate::sim::engine::HOME_TOLERANCE) of its start. A run goes on until
//! every robot has finished (EndLed) or SimTime. Each robot of each run ends in one outcome:
//! `reached`, `stuck` (not reached, and it stayed within [`STUCK_RADIUS`] of its final position
//! for the last [`STUCK_WINDOW`] cycles), `timeout` (not reached and still moving at the end),
//! `refused` (the simulator refused its registration) or `error` (the run could not start).
//!
//! # JSON schema (`--json`)
//! ```text
//! {
//!   "config": { "labs": [String], "seeds": u32, "robots": u32, "base_seed": u64,
//!               "sim_time": u32, "beacon_sensor": bool, "behaviours": [String],
//!               "group_by": [String] },
//!   "labs":  [Summary],          // one per lab, in input order
//!   "groups": [Summary],         // one per combination of the group_by keys' values (see below)
//!   "total": Summary,            // every robot-run together ("lab": "total")
//!   "runs":  [{ "lab": String, "lab_index": usize, "seed_index": u32,
//!               "agent_seed": u64, "sim_seed": u64, "cycles": u32,
//!               "error": String|null,
//!               "robots": [{ "pos": u32, "outcome": "reached"|"timeout"|"stuck"|"refused"|"error",
//!                            "reached_cycle": u32|null,   // target 0 first visited
//!                            "visited_mask": String, "returned": bool,
//!                            "home_distance": f64, "mission_complete": bool,
//!                            "collisions": u32, "score": i64,   // the official score
//!                            "lower_bound_cycles": f64|null, "ratio": f64|null }] }]
//! }
//! Summary = { "lab": String, "runs": usize,        // robot-runs
//!             "reached": usize, "reached_pct": f64,              // target 0 visited
//!             "mission_complete": usize, "mission_complete_pct": f64,
//!             "mean_score": f64,                   // official score, lower is better
//!             "median_cycles": f64|null, "p90_cycles": f64|null,   // over reached robot-runs
//!             "collisions_per_run": f64,
//!             "failures": { "timeout": usize, "stuck": usize, "refused": usize, "error": usize },
//!             "lower_bound_cycles": f64|null,      // median over the robot-runs' starts
//!             "ratio": f64|null }                  // median_cycles / lower_bound_cycles
//! ```
//! Refused and error robot-runs count in `runs` but not in `mean_score`.
//! Medians are the mean of the two middle values; p90 is the nearest rank (⌈0.9 n⌉-th value).
//! The JSON holds no timing, so the same seeds give byte-identical JSON.
//!
//! # Groups (`--group-by`)
//! An index's third column holds notes: whitespace-separated tokens, of which the `key=value`
//! ones are kept ([`parse_notes`]; `labgen` writes `high=yes radius=1.5 ...`). Grouping by keys
//! K1..Kn sums up the robot-runs of the labs sharing the same values, under a name like
//! `K1=v1 K2=v2` (`Ki=-` for a lab without that key, or whose value is `-`). Groups are ordered by
//! their values, key by key: numbers numerically, before other text, and `-` last. With no keys
//! there are no groups.

use std::cmp::Ordering as CmpOrdering;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

use super::episode::{Episode, EpisodeRobot, run_episode};
use super::lower_bound::LowerBound;
use super::svg::{self, RobotTrack};
use crate::agent::{AgentConfig, BehaviourKind};
use crate::protocol::files::{FileError, load_grid, load_lab, load_parameters};
use crate::protocol::{Grid, Lab, Parameters};
use crate::sim::SimConfig;
use crate::sim::geometry::Point;

/// Cycles at the end of a run over which "barely moved" is judged.
pub const STUCK_WINDOW: u32 = 200;
/// "Barely moved": never farther than this from its final position over the window.
pub const STUCK_RADIUS: f64 = 0.5;

const AGENT_DOMAIN: u64 = 0x6167_656e_7473_6565; // "agentsee"
const SIM_DOMAIN: u64 = 0x7369_6d6e_6f69_7365; // "simnoise"

/// Why an evaluation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error(transparent)]
    File(#[from] FileError),
    #[error("cannot read {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}:{line}: expected `lab<TAB>grid`", path.display())]
    Index { path: PathBuf, line: usize },
    #[error("no grid for {} (give --grid, or put a grid named like the lab beside it)", lab.display())]
    NoGrid { lab: PathBuf },
    #[error("no lab found in {}", path.display())]
    NoLabs { path: PathBuf },
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("--robots must be at least 1")]
    NoRobots,
}

/// The `key=value` pairs of an index line's notes.
pub type Notes = BTreeMap<String, String>;

/// One lab to evaluate.
#[derive(Debug, Clone)]
pub struct LabCase {
    /// Display name: the lab's path relative to the index or directory.
    pub name: String,
    pub lab: Lab,
    pub grid: Grid,
    /// The `key=value` notes of its index line (none for a lab loaded without an index).
    pub notes: Notes,
}

/// The `key=value` tokens of a notes column (whitespace-separated). Tokens without `=` or with an
/// empty key are ignored; the value is everything after the first `=` (possibly empty); a key
/// given twice keeps its last value.
pub fn parse_notes(notes: &str) -> Notes {
    notes
        .split_whitespace()
        .filter_map(|token| token.split_once('='))
        .filter(|(key, _)| !key.is_empty())
        .map(|(key, value)| (key.to_string(), value.to_string()))
        .collect()
}

/// What to evaluate and how.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    pub labs: Vec<LabCase>,
    pub params: Parameters,
    pub seeds: u32,
    /// 1: one robot per run from each start; N > 1: positions 1..N together.
    pub robots: u32,
    pub behaviours: Vec<BehaviourKind>,
    pub base_seed: u64,
    /// Worker threads (at least 1).
    pub jobs: usize,
    /// Write one SVG per run here.
    pub svg_dir: Option<PathBuf>,
    /// Note keys to sum the labs up by (empty: no groups).
    pub group_by: Vec<String>,
}

/// The parameters eval uses unless told otherwise: the reference defaults with the beacon sensor
/// on, then the parameter file, then the SimTime override.
pub fn eval_parameters(
    param: Option<&Path>,
    sim_time: Option<u32>,
) -> Result<Parameters, EvalError> {
    let mut params = Parameters {
        beacon_sensor: true,
        ..Parameters::default()
    };
    if let Some(path) = param {
        load_parameters(path, &mut params)?;
    }
    if let Some(t) = sim_time {
        params.sim_time = t;
    }
    // Eval supplies its own labs and grids.
    params.lab = None;
    params.grid = None;
    Ok(params)
}

fn read(path: &Path) -> Result<String, EvalError> {
    std::fs::read_to_string(path).map_err(|source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn load_index(index: &Path, grid_override: Option<&Path>) -> Result<Vec<LabCase>, EvalError> {
    let dir = index.parent().unwrap_or(Path::new("."));
    let mut cases = Vec::new();
    for (n, line) in read(index)?.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let mut fields = line.split('\t').map(str::trim);
        let (Some(lab), Some(grid)) = (fields.next(), fields.next()) else {
            return Err(EvalError::Index {
                path: index.to_path_buf(),
                line: n + 1,
            });
        };
        if lab.is_empty() || grid.is_empty() {
            return Err(EvalError::Index {
                path: index.to_path_buf(),
                line: n + 1,
            });
        }
        let notes = fields.next().map(parse_notes).unwrap_or_default();
        let grid_path = grid_override.map_or_else(|| dir.join(grid), Path::to_path_buf);
        cases.push(LabCase {
            name: lab.to_string(),
            lab: load_lab(&dir.join(lab))?,
            grid: load_grid(&grid_path)?,
            notes,
        });
    }
    Ok(cases)
}

/// The grid beside a lab: the lab's file name with "Lab"/"lab"/"LAB" replaced by the same-cased
/// "Grid".
fn sibling_grid(lab: &Path) -> Option<PathBuf> {
    let name = lab.file_name()?.to_str()?;
    [("Lab", "Grid"), ("lab", "grid"), ("LAB", "GRID")]
        .iter()
        .filter(|(from, _)| name.contains(from))
        .map(|(from, to)| lab.with_file_name(name.replace(from, to)))
        .find(|p| p.is_file())
}

fn load_single(lab: &Path, name: String, grid: Option<&Path>) -> Result<LabCase, EvalError> {
    let lab_file = load_lab(lab)?;
    let grid_path = match grid {
        Some(g) => g.to_path_buf(),
        None => sibling_grid(lab).ok_or_else(|| EvalError::NoGrid {
            lab: lab.to_path_buf(),
        })?,
    };
    Ok(LabCase {
        name,
        lab: lab_file,
        grid: load_grid(&grid_path)?,
        notes: Notes::new(),
    })
}

/// The labs of `--labs`: an index (`.tsv`, lines `lab<TAB>grid[<TAB>notes]` relative to it, `#`
/// comments; see [`parse_notes`]), a directory (its `INDEX.tsv` if it has one, else every `.xml`
/// file that decodes as a lab, in name order) or one lab file. Without an index the grid is
/// `grid` or the lab's sibling grid, and there are no notes.
pub fn load_cases(spec: &Path, grid: Option<&Path>) -> Result<Vec<LabCase>, EvalError> {
    let cases = if spec.is_dir() {
        let index = spec.join("INDEX.tsv");
        if index.is_file() {
            load_index(&index, grid)?
        } else {
            let mut files: Vec<PathBuf> = std::fs::read_dir(spec)
                .map_err(|source| EvalError::Io {
                    path: spec.to_path_buf(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("xml")))
                .collect();
            files.sort();
            let mut cases = Vec::new();
            for file in files {
                // Grid and parameter files in the directory are not labs.
                if load_lab(&file).is_err() {
                    continue;
                }
                let name = file
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                cases.push(load_single(&file, name, grid)?);
            }
            cases
        }
    } else if spec
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("tsv"))
    {
        load_index(spec, grid)?
    } else {
        vec![load_single(spec, spec.display().to_string(), grid)?]
    };
    if cases.is_empty() {
        return Err(EvalError::NoLabs {
            path: spec.to_path_buf(),
        });
    }
    Ok(cases)
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of one run in one domain: a hash of (base seed, lab index, position, seed index).
pub fn run_seed(domain: u64, base: u64, lab_index: usize, position: u32, seed_index: u32) -> u64 {
    [lab_index as u64, u64::from(position), u64::from(seed_index)]
        .into_iter()
        .fold(splitmix(base ^ domain), |h, v| splitmix(h ^ v))
}

/// How one robot of one run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Reached,
    Timeout,
    Stuck,
    Refused,
    Error,
}

/// One robot of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RobotRun {
    pub pos: u32,
    pub outcome: Outcome,
    pub reached_cycle: Option<u32>,
    pub visited_mask: String,
    pub returned: bool,
    pub home_distance: f64,
    pub mission_complete: bool,
    pub collisions: u32,
    pub score: i64,
    pub lower_bound_cycles: Option<f64>,
    /// reached_cycle / lower_bound_cycles.
    pub ratio: Option<f64>,
}

/// One run.
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    pub lab: String,
    pub lab_index: usize,
    pub seed_index: u32,
    pub agent_seed: u64,
    pub sim_seed: u64,
    pub cycles: u32,
    pub error: Option<String>,
    pub robots: Vec<RobotRun>,
}

/// Failures by cause.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Failures {
    pub timeout: usize,
    pub stuck: usize,
    pub refused: usize,
    pub error: usize,
}

/// Figures of a set of robot-runs.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub lab: String,
    pub runs: usize,
    pub reached: usize,
    pub reached_pct: f64,
    pub mission_complete: usize,
    pub mission_complete_pct: f64,
    pub mean_score: f64,
    pub median_cycles: Option<f64>,
    pub p90_cycles: Option<f64>,
    pub collisions_per_run: f64,
    pub failures: Failures,
    pub lower_bound_cycles: Option<f64>,
    pub ratio: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
struct ConfigEcho {
    labs: Vec<String>,
    seeds: u32,
    robots: u32,
    base_seed: u64,
    sim_time: u32,
    beacon_sensor: bool,
    behaviours: Vec<String>,
    group_by: Vec<String>,
}

/// Everything an evaluation found.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    config: ConfigEcho,
    pub labs: Vec<Summary>,
    /// One per combination of the `group_by` keys' values, in order (empty without keys).
    pub groups: Vec<Summary>,
    pub total: Summary,
    pub runs: Vec<RunRecord>,
}

/// The median of sorted values (mean of the middle two).
pub fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => sorted.get(n / 2).copied(),
        _ => Some((sorted.get(n / 2 - 1)? + sorted.get(n / 2)?) / 2.0),
    }
}

/// The nearest-rank percentile `p` (0..=100) of sorted values.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted.get(rank.clamp(1, sorted.len()) - 1).copied()
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Summarise robot-runs under a name.
pub fn summarise<'a>(name: &str, robots: impl Iterator<Item = &'a RobotRun>) -> Summary {
    let robots: Vec<&RobotRun> = robots.collect();
    let runs = robots.len();
    let cycles = sorted(
        robots
            .iter()
            .filter_map(|r| r.reached_cycle.map(f64::from))
            .collect(),
    );
    let bounds = sorted(robots.iter().filter_map(|r| r.lower_bound_cycles).collect());
    let mut failures = Failures::default();
    for r in &robots {
        match r.outcome {
            Outcome::Reached => {}
            Outcome::Timeout => failures.timeout += 1,
            Outcome::Stuck => failures.stuck += 1,
            Outcome::Refused => failures.refused += 1,
            Outcome::Error => failures.error += 1,
        }
    }
    let median_cycles = median(&cycles);
    let lower_bound_cycles = median(&bounds);
    let pct = |n: usize| {
        if runs == 0 {
            0.0
        } else {
            100.0 * n as f64 / runs as f64
        }
    };
    let complete = robots.iter().filter(|r| r.mission_complete).count();
    let scored: Vec<f64> = robots
        .iter()
        .filter(|r| !matches!(r.outcome, Outcome::Refused | Outcome::Error))
        .map(|r| r.score as f64)
        .collect();
    Summary {
        lab: name.to_string(),
        runs,
        reached: cycles.len(),
        reached_pct: pct(cycles.len()),
        mission_complete: complete,
        mission_complete_pct: pct(complete),
        mean_score: if scored.is_empty() {
            0.0
        } else {
            scored.iter().sum::<f64>() / scored.len() as f64
        },
        median_cycles,
        p90_cycles: percentile(&cycles, 90.0),
        collisions_per_run: if runs == 0 {
            0.0
        } else {
            robots.iter().map(|r| f64::from(r.collisions)).sum::<f64>() / runs as f64
        },
        failures,
        lower_bound_cycles,
        ratio: match (median_cycles, lower_bound_cycles) {
            (Some(m), Some(lb)) if lb > 0.0 => Some(m / lb),
            _ => None,
        },
    }
}

/// A note value ordered numerically when both are numbers, numbers before other text, and a
/// missing value last.
fn cmp_value(a: Option<&str>, b: Option<&str>) -> CmpOrdering {
    let number = |v: &str| v.parse::<f64>().ok().filter(|x| x.is_finite());
    match (a, b) {
        (None, None) => CmpOrdering::Equal,
        (None, Some(_)) => CmpOrdering::Greater,
        (Some(_), None) => CmpOrdering::Less,
        (Some(a), Some(b)) => match (number(a), number(b)) {
            (Some(x), Some(y)) => x.total_cmp(&y).then_with(|| a.cmp(b)),
            (Some(_), None) => CmpOrdering::Less,
            (None, Some(_)) => CmpOrdering::Greater,
            (None, None) => a.cmp(b),
        },
    }
}

/// The groups of labs by the values of note keys (trimmed; empty and repeated keys dropped):
/// each group's name (`k1=v1 k2=-`, `-` for a lab without the key or with the value `-`) and its
/// labs' indices in input order. Groups are ordered by their values, key by key (see the module
/// docs); no keys give no groups.
pub fn lab_groups(labs: &[LabCase], keys: &[String]) -> Vec<(String, Vec<usize>)> {
    let mut wanted: Vec<&str> = Vec::new();
    for key in keys.iter().map(|k| k.trim()) {
        if !key.is_empty() && !wanted.contains(&key) {
            wanted.push(key);
        }
    }
    if wanted.is_empty() {
        return Vec::new();
    }
    let mut groups: Vec<(Vec<Option<&str>>, Vec<usize>)> = Vec::new();
    for (i, case) in labs.iter().enumerate() {
        let values: Vec<Option<&str>> = wanted
            .iter()
            .map(|&k| case.notes.get(k).map(String::as_str).filter(|v| *v != "-"))
            .collect();
        match groups.iter_mut().find(|(v, _)| *v == values) {
            Some((_, members)) => members.push(i),
            None => groups.push((values, vec![i])),
        }
    }
    groups.sort_by(|(a, _), (b, _)| {
        a.iter()
            .zip(b)
            .map(|(x, y)| cmp_value(*x, *y))
            .find(|o| o.is_ne())
            .unwrap_or(CmpOrdering::Equal)
    });
    groups
        .into_iter()
        .map(|(values, members)| {
            let name = wanted
                .iter()
                .zip(&values)
                .map(|(k, v)| format!("{k}={}", v.unwrap_or("-")))
                .collect::<Vec<_>>()
                .join(" ");
            (name, members)
        })
        .collect()
}

/// Whether a trajectory stayed within [`STUCK_RADIUS`] of its end over the last
/// [`STUCK_WINDOW`] cycles (a run shorter than the window is not judged stuck).
pub fn barely_moved(points: &[crate::sim::TrajectoryPoint]) -> bool {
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

struct Job {
    lab_index: usize,
    /// The position of a one-robot run; 0 for positions 1..N together.
    position: u32,
    positions: Vec<u32>,
    seed_index: u32,
}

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

fn run_job(
    config: &EvalConfig,
    bounds: &[Vec<Option<f64>>],
    job: &Job,
) -> Result<RunRecord, EvalError> {
    let case = config.labs.get(job.lab_index).ok_or(EvalError::NoLabs {
        path: PathBuf::new(),
    })?;
    let agent_seed = run_seed(
        AGENT_DOMAIN,
        config.base_seed,
        job.lab_index,
        job.position,
        job.seed_index,
    );
    let sim_seed = run_seed(
        SIM_DOMAIN,
        config.base_seed,
        job.lab_index,
        job.position,
        job.seed_index,
    );
    let episode = Episode {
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
    };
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
            for robot in &result.robots {
                let lower_bound_cycles = bound_of(robot.pos);
                record.robots.push(RobotRun {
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
                });
            }
            if let Some(dir) = &config.svg_dir {
                let tracks: Vec<RobotTrack> = result
                    .robots
                    .iter()
                    .map(|r| RobotTrack {
                        label: format!("pos {}", r.pos),
                        points: r.trajectory.clone(),
                        arrival_cycle: r.reached_cycle,
                    })
                    .collect();
                let title = format!(
                    "{} seed {} (agent {agent_seed:#x}, sim {sim_seed:#x})",
                    case.name, job.seed_index
                );
                let path = dir.join(svg_name(
                    job.lab_index,
                    &case.name,
                    job.position,
                    job.seed_index,
                ));
                std::fs::write(&path, svg::render(&case.lab, &case.grid, &tracks, &title))
                    .map_err(|source| EvalError::Write { path, source })?;
            }
        }
        Err(e) => {
            record.error = Some(e.to_string());
            for &pos in &job.positions {
                record.robots.push(RobotRun {
                    pos,
                    outcome: Outcome::Error,
                    reached_cycle: None,
                    visited_mask: String::new(),
                    returned: false,
                    home_distance: 0.0,
                    mission_complete: false,
                    collisions: 0,
                    score: 0,
                    lower_bound_cycles: bound_of(pos),
                    ratio: None,
                });
            }
        }
    }
    Ok(record)
}

fn jobs_of(config: &EvalConfig) -> Vec<Job> {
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

/// The number of runs `run_eval` will make.
pub fn run_count(config: &EvalConfig) -> usize {
    jobs_of(config).len()
}

/// Run the evaluation; `progress(done, total)` is called after every run, from any thread.
pub fn run_eval(
    config: &EvalConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<EvalReport, EvalError> {
    if config.robots == 0 {
        return Err(EvalError::NoRobots);
    }
    if let Some(dir) = &config.svg_dir {
        std::fs::create_dir_all(dir).map_err(|source| EvalError::Write {
            path: dir.clone(),
            source,
        })?;
    }
    let jobs = jobs_of(config);
    let threads = config.jobs.max(1).min(jobs.len().max(1));
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<RunRecord, EvalError>)>> =
        Mutex::new(Vec::with_capacity(jobs.len()));

    // Lower bounds per lab and start position, computed by the workers too (one lab per claim).
    let next_lab = AtomicUsize::new(0);
    let bounds: Mutex<Vec<Vec<Option<f64>>>> = Mutex::new(vec![Vec::new(); config.labs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next_lab.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = config.labs.get(i) else {
                        break;
                    };
                    let search = LowerBound::new(&case.lab);
                    let per_start: Vec<Option<f64>> = case
                        .grid
                        .positions
                        .iter()
                        .map(|p| search.cycles_from(Point::new(p.x, p.y)))
                        .collect();
                    if let Ok(mut b) = bounds.lock()
                        && let Some(slot) = b.get_mut(i)
                    {
                        *slot = per_start;
                    }
                }
            });
        }
    });
    let bounds = bounds.into_inner().unwrap_or_default();

    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let record = run_job(config, &bounds, job);
                    if let Ok(mut r) = results.lock() {
                        r.push((i, record));
                    }
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(i, _)| *i);
    let mut runs = Vec::with_capacity(results.len());
    for (_, record) in results {
        runs.push(record?);
    }

    let labs = config
        .labs
        .iter()
        .enumerate()
        .map(|(i, case)| {
            summarise(
                &case.name,
                runs.iter()
                    .filter(|r| r.lab_index == i)
                    .flat_map(|r| r.robots.iter()),
            )
        })
        .collect();
    let groups = lab_groups(&config.labs, &config.group_by)
        .into_iter()
        .map(|(name, members)| {
            summarise(
                &name,
                runs.iter()
                    .filter(|r| members.contains(&r.lab_index))
                    .flat_map(|r| r.robots.iter()),
            )
        })
        .collect();
    let total = summarise("total", runs.iter().flat_map(|r| r.robots.iter()));
    Ok(EvalReport {
        config: ConfigEcho {
            labs: config.labs.iter().map(|c| c.name.clone()).collect(),
            seeds: config.seeds,
            robots: config.robots,
            base_seed: config.base_seed,
            sim_time: config.params.sim_time,
            beacon_sensor: config.params.beacon_sensor,
            behaviours: config
                .behaviours
                .iter()
                .map(|b| b.name().to_string())
                .collect(),
            group_by: config.group_by.clone(),
        },
        labs,
        groups,
        total,
        runs,
    })
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.decimals$}"))
}

impl EvalReport {
    /// The report as JSON (schema in the module docs).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// A fixed-width table: one line per lab, then one per group (if any), then the total, each
    /// part after a separator line.
    pub fn table(&self) -> String {
        let width = self
            .labs
            .iter()
            .chain(&self.groups)
            .map(|s| s.lab.chars().count())
            .max()
            .unwrap_or(5)
            .max(5);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:<width$}  {:>4}  {:>6}  {:>8}  {:>6}  {:>6}  {:>6}  {:>5}  {:>4} {:>4} {:>4} {:>4}  {:>6}  {:>5}",
            "lab",
            "runs",
            "reach%",
            "mission%",
            "score",
            "median",
            "p90",
            "coll",
            "tout",
            "stuk",
            "refu",
            "err",
            "LB",
            "ratio"
        );
        let line = |out: &mut String, s: &Summary| {
            let _ = writeln!(
                out,
                "{:<width$}  {:>4}  {:>6.1}  {:>8.1}  {:>6.1}  {:>6}  {:>6}  {:>5.2}  {:>4} {:>4} {:>4} {:>4}  {:>6}  {:>5}",
                s.lab,
                s.runs,
                s.reached_pct,
                s.mission_complete_pct,
                s.mean_score,
                opt(s.median_cycles, 0),
                opt(s.p90_cycles, 0),
                s.collisions_per_run,
                s.failures.timeout,
                s.failures.stuck,
                s.failures.refused,
                s.failures.error,
                opt(s.lower_bound_cycles, 0),
                opt(s.ratio, 2),
            );
        };
        let separator = "-".repeat(width + 92);
        for s in &self.labs {
            line(&mut out, s);
        }
        if !self.groups.is_empty() {
            let _ = writeln!(out, "{separator}");
            for s in &self.groups {
                line(&mut out, s);
            }
        }
        let _ = writeln!(out, "{separator}");
        line(&mut out, &self.total);
        out
    }
}
