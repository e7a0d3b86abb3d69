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
//!   "shard": { "index": u32, "count": u32,      // only in a part's report (--shard K/N)
//!              "sweep_runs": usize, "sweep": String,   // the sweep's runs and fingerprint
//!              "group_labs": [[usize]] },       // each group's labs (absent without groups)
//!   "interrupted": { "runs": usize, "of": usize },   // only when a signal stopped the sweep:
//!       // the first `runs` of its `of` runs were made, and everything below is of them
//!   "labs":  [Summary],          // one per lab, in input order
//!   "groups": [Summary],         // one per combination of the group_by keys' values (see below)
//!   "total": Summary,            // every robot-run together ("lab": "total")
//!   "versus_lone": { "team": Figures, "lone": Figures },   // only with --versus-lone
//!       // Figures: robot_runs, reached_pct, median_arrival, collisions_per_run,
//!       //          mission_complete_pct, mean_score (refused robots left out)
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
//! Summary = { "lab": String, "runs": usize,        // robot-runs (refused robots left out)
//!             "reached": usize, "reached_pct": f64,              // target 0 visited
//!             "mission_complete": usize, "mission_complete_pct": f64,
//!             "mean_score": f64,                   // official score, lower is better
//!             "median_cycles": f64|null, "p90_cycles": f64|null,   // over reached robot-runs
//!             "collisions_per_run": f64,
//!             "failures": { "timeout": usize, "stuck": usize, "refused": usize, "error": usize },
//!             "lower_bound_cycles": f64|null,      // median over the robot-runs' starts
//!             "ratio": f64|null }                  // median_cycles / lower_bound_cycles
//! ```
//! A refused robot (a lab with fewer start positions than robots) counts only in
//! `failures.refused`; an error robot-run counts in `runs` and the percentages, not in `mean_score`.
//! Medians are the mean of the two middle values; p90 is the nearest rank (⌈0.9 n⌉-th value).
//! The JSON holds no timing, so the same seeds give byte-identical JSON.
//!
//! # Shards (`--shard K/N`, `--merge`)
//! Part K of N makes the runs whose index in the sweep's order is K − 1 modulo N
//! ([`crate::tools::shard`]); its summaries cover its own runs, and its `shard` object lets
//! [`merge`] check that all N parts of one sweep are there and rebuild the whole report from
//! their runs, byte for byte what one machine writes.
//!
//! # Groups (`--group-by`)
//! An index's third column holds notes: whitespace-separated tokens, of which the `key=value`
//! ones are kept ([`parse_notes`]; `labgen` writes `high=yes radius=1.5 ...`). Grouping by keys
//! K1..Kn sums up the robot-runs of the labs sharing the same values, under a name like
//! `K1=v1 K2=v2` (`Ki=-` for a lab without that key, or whose value is `-`). Groups are ordered by
//! their values, key by key: numbers numerically, before other text, and `-` last. With no keys
//! there are no groups.

mod cases;
mod merge;
pub(crate) mod runs;
mod summary;
mod table;
mod versus;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::agent::BehaviourKind;
use crate::protocol::Parameters;
use crate::protocol::files::{FileError, load_parameters};
use crate::tools::seed::splitmix;
use crate::tools::shard::{Shard, ShardInfo, fingerprint};

pub use crate::tools::stats::{median, percentile};
pub use cases::{LabCase, Notes, load_cases, parse_notes};
pub use merge::merge;
pub use runs::{barely_moved, svg_name};
pub use summary::{Failures, Summary, lab_groups, summarise};
pub use versus::{Figures, Versus, versus_lone, versus_lone_until};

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
    /// Make only this part of the runs (`None`: all of them).
    pub shard: Option<Shard>,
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

/// The seed of one run in one domain: a hash of (base seed, lab index, position, seed index).
pub fn run_seed(domain: u64, base: u64, lab_index: usize, position: u32, seed_index: u32) -> u64 {
    [lab_index as u64, u64::from(position), u64::from(seed_index)]
        .into_iter()
        .fold(splitmix(base ^ domain), |h, v| splitmix(h ^ v))
}

/// How one robot of one run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Reached,
    Timeout,
    Stuck,
    Refused,
    Error,
}

/// One robot of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Serialize, Deserialize)]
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

#[derive(Debug, Clone, Serialize, Deserialize)]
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

/// How far a sweep that was stopped got: its first `runs` of `of` runs were made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interrupted {
    pub runs: usize,
    pub of: usize,
}

/// Everything an evaluation found.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    config: ConfigEcho,
    /// Which part of the sweep this is (`--shard`; absent from a whole sweep's report).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardInfo>,
    /// Present when a stop (SIGINT, SIGTERM) ended the sweep early.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<Interrupted>,
    pub labs: Vec<Summary>,
    /// One per combination of the `group_by` keys' values, in order (empty without keys).
    pub groups: Vec<Summary>,
    pub total: Summary,
    /// The team beside lone robots on the same labs, starts and seeds (`--versus-lone`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub versus_lone: Option<Versus>,
    pub runs: Vec<RunRecord>,
}

/// The number of runs `run_eval` will make (of its shard, with one).
pub fn run_count(config: &EvalConfig) -> usize {
    runs::jobs_of(config).len()
}

/// The fingerprint of everything an evaluation's runs depend on.
fn sweep_fingerprint(config: &EvalConfig) -> String {
    fingerprint(&format!(
        "{:?}|{:?}|{}|{}|{:?}|{}|{:?}",
        config.labs,
        config.params,
        config.seeds,
        config.robots,
        config.behaviours,
        config.base_seed,
        config.group_by
    ))
}

/// Run the evaluation; `progress(done, total)` is called after every run, from any thread.
pub fn run_eval(
    config: &EvalConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<EvalReport, EvalError> {
    run_eval_until(config, progress, &AtomicBool::new(false))
}

/// [`run_eval`] that starts no run once `stop` is set: the runs in progress are finished, and
/// the report is that of the runs made, which are the sweep's first ones, with
/// [`EvalReport::interrupted`] saying how many.
pub fn run_eval_until(
    config: &EvalConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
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
    let jobs = runs::jobs_of(config);
    let threads = config.jobs.max(1).min(jobs.len().max(1));
    let bounds = runs::lower_bounds(config, &jobs, threads);
    let runs = runs::run_jobs(config, &bounds, &jobs, threads, progress, stop)?;
    let interrupted = (runs.len() < jobs.len()).then_some(Interrupted {
        runs: runs.len(),
        of: jobs.len(),
    });
    let groups = lab_groups(&config.labs, &config.group_by);
    let shard = config.shard.map(|shard| ShardInfo {
        index: shard.index,
        count: shard.count,
        sweep_runs: runs::sweep_len(config),
        sweep: sweep_fingerprint(config),
        group_labs: groups.iter().map(|(_, labs)| labs.clone()).collect(),
    });
    let names: Vec<String> = config.labs.iter().map(|c| c.name.clone()).collect();
    let mut report = report(config_echo(config), &names, groups, runs);
    report.shard = shard;
    report.interrupted = interrupted;
    Ok(report)
}

/// The runs summed up per lab (`labs`: their names), per group (name, labs) and in total, with
/// the configuration they ran under.
fn report(
    config: ConfigEcho,
    labs: &[String],
    groups: Vec<(String, Vec<usize>)>,
    runs: Vec<RunRecord>,
) -> EvalReport {
    let labs = labs
        .iter()
        .enumerate()
        .map(|(i, name)| summarise(name, robots_of(&runs, |lab| lab == i)))
        .collect();
    let groups = groups
        .into_iter()
        .map(|(name, members)| summarise(&name, robots_of(&runs, |lab| members.contains(&lab))))
        .collect();
    let total = summarise("total", robots_of(&runs, |_| true));
    EvalReport {
        config,
        shard: None,
        interrupted: None,
        labs,
        groups,
        total,
        versus_lone: None,
        runs,
    }
}

/// What the report says of the configuration.
fn config_echo(config: &EvalConfig) -> ConfigEcho {
    ConfigEcho {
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
    }
}

/// The robot-runs of the runs whose lab index `keep` accepts, in run order.
fn robots_of<'a>(
    runs: &'a [RunRecord],
    keep: impl Fn(usize) -> bool + 'a,
) -> impl Iterator<Item = &'a RobotRun> + 'a {
    runs.iter()
        .filter(move |r| keep(r.lab_index))
        .flat_map(|r| r.robots.iter())
}
