//! A course challenge over labs × seeds: per lab and in total, what the judge scored.

use std::fmt::Write;
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::agent::Challenge;
use crate::protocol::Parameters;
use crate::tools::eval::runs::parallel_map;
use crate::tools::eval::{Interrupted, LabCase};
use crate::tools::seed::splitmix;
use crate::tools::shard::{Shard, ShardInfo, fingerprint};

use super::{ChallengeError, EstimateError, run_challenge};

/// A share at least this close to 1 counts as perfect (the judge prints six digits).
const PERFECT: f64 = 1.0 - 1e-6;

/// What to evaluate.
pub struct ChallengeEvalConfig {
    pub challenge: Challenge,
    pub labs: Vec<LabCase>,
    pub params: Parameters,
    pub seeds: u32,
    pub base_seed: u64,
    pub jobs: usize,
    /// Make only this part of the runs (`None`: all of them).
    pub shard: Option<Shard>,
}

/// One run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ChallengeRow {
    pub lab: String,
    pub seed: u64,
    /// C1: score / top-speed bound; C2: map score / perfect map's; C3: path score.
    pub share: f64,
    pub score: i64,
    /// C1: laps of the scored loop.
    pub laps: Option<f64>,
    pub cycles_used: u32,
    pub finished: bool,
    pub collisions: u32,
    /// Where it ended, from its start (infinite, `null` in JSON, when the run failed).
    #[serde(deserialize_with = "null_as_infinity")]
    pub home_distance: f64,
    /// The position estimate's error over the run.
    pub estimate_error: Option<EstimateError>,
    pub error: Option<String>,
}

/// Runs or their sum: the mean and worst share, how many were perfect, cycles and collisions.
#[derive(Debug, Clone, Serialize)]
pub struct ChallengeSummary {
    pub name: String,
    pub runs: usize,
    pub mean_share: f64,
    pub worst_share: f64,
    pub perfect_runs: usize,
    /// C1: the mean laps of the scored loop.
    pub mean_laps: Option<f64>,
    pub mean_cycles: f64,
    pub collisions: u32,
    /// Runs that ended within 0.5 of the start (what C4 asks).
    pub home_runs: usize,
    /// The position estimate's error: the worst p99 and the worst maximum of the runs.
    pub estimate_p99: Option<f64>,
    pub estimate_max: Option<f64>,
    pub errors: usize,
}

/// The whole evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct ChallengeEval {
    pub challenge: &'static str,
    /// Which part of the sweep this is (`--shard`; absent from a whole sweep's report).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardInfo>,
    /// Present when a stop (SIGINT, SIGTERM) ended the sweep early.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<Interrupted>,
    pub runs: Vec<ChallengeRow>,
    pub labs: Vec<ChallengeSummary>,
    pub total: ChallengeSummary,
}

/// The number of runs `eval_challenge` will make (of its shard, with one).
pub fn challenge_run_count(config: &ChallengeEvalConfig) -> usize {
    sweep_runs(config).len()
}

/// The runs of the shard (all of them without one): index `i` is seed `i mod seeds` of lab
/// `i / seeds`.
fn sweep_runs(config: &ChallengeEvalConfig) -> Vec<usize> {
    let count = config.labs.len() * config.seeds.max(1) as usize;
    (0..count)
        .filter(|&i| config.shard.is_none_or(|shard| shard.holds(i)))
        .collect()
}

/// Every lab × seed (of the shard), in parallel; `done` hears the count of finished runs.
pub fn eval_challenge(config: &ChallengeEvalConfig, done: impl Fn(usize) + Sync) -> ChallengeEval {
    eval_challenge_until(config, done, &AtomicBool::new(false))
}

/// [`eval_challenge`] that starts no run once `stop` is set: the report is that of the runs
/// made, the sweep's first ones, with [`ChallengeEval::interrupted`] saying how many.
pub fn eval_challenge_until(
    config: &ChallengeEvalConfig,
    done: impl Fn(usize) + Sync,
    stop: &AtomicBool,
) -> ChallengeEval {
    let seeds = config.seeds.max(1) as usize;
    let runs_of_shard = sweep_runs(config);
    let runs = parallel_map(
        runs_of_shard.len(),
        config.jobs.max(1),
        |k| {
            let i = runs_of_shard[k];
            run_one(config, i / seeds, i % seeds)
        },
        done,
        stop,
    );
    let interrupted = (runs.len() < runs_of_shard.len()).then_some(Interrupted {
        runs: runs.len(),
        of: runs_of_shard.len(),
    });
    let names: Vec<String> = config.labs.iter().map(|c| c.name.clone()).collect();
    let mut report = assemble(config.challenge, &names, runs);
    report.interrupted = interrupted;
    report.shard = config.shard.map(|shard| ShardInfo {
        index: shard.index,
        count: shard.count,
        sweep_runs: config.labs.len() * seeds,
        sweep: fingerprint(&format!(
            "{:?}|{:?}|{:?}|{}|{}",
            config.challenge, config.labs, config.params, config.seeds, config.base_seed
        )),
        group_labs: Vec::new(),
    });
    report
}

/// The runs summed up per lab (by name) and in total.
pub(super) fn assemble(
    challenge: Challenge,
    labs: &[String],
    runs: Vec<ChallengeRow>,
) -> ChallengeEval {
    let labs = labs
        .iter()
        .map(|name| summarise(name, runs.iter().filter(|r| &r.lab == name)))
        .collect();
    let total = summarise("total", runs.iter());
    ChallengeEval {
        challenge: challenge.name(),
        shard: None,
        interrupted: None,
        runs,
        labs,
        total,
    }
}

/// A non-finite distance is written as `null`; read it back as infinite.
fn null_as_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

fn run_one(config: &ChallengeEvalConfig, lab: usize, k: usize) -> ChallengeRow {
    let case = &config.labs[lab];
    let seed = splitmix(splitmix(config.base_seed ^ lab as u64).wrapping_add(k as u64));
    let result = run_challenge(
        &case.lab,
        &case.grid,
        &config.params,
        config.challenge,
        seed,
    );
    match result {
        Ok(run) => ChallengeRow {
            lab: case.name.clone(),
            seed,
            share: run.share(),
            score: run.score,
            laps: run.laps,
            cycles_used: run.cycles_used,
            home_distance: run.home_distance,
            estimate_error: run.estimate_error,
            finished: run.finished,
            collisions: run.collisions,
            error: None,
        },
        Err(e) => failed(case, seed, &e),
    }
}

fn failed(case: &LabCase, seed: u64, e: &ChallengeError) -> ChallengeRow {
    ChallengeRow {
        lab: case.name.clone(),
        seed,
        share: 0.0,
        score: 0,
        laps: None,
        cycles_used: 0,
        home_distance: f64::INFINITY,
        estimate_error: None,
        finished: false,
        collisions: 0,
        error: Some(e.to_string()),
    }
}

fn summarise<'a>(name: &str, rows: impl Iterator<Item = &'a ChallengeRow>) -> ChallengeSummary {
    let rows: Vec<&ChallengeRow> = rows.collect();
    let n = rows.len().max(1) as f64;
    ChallengeSummary {
        name: name.to_string(),
        runs: rows.len(),
        mean_share: rows.iter().map(|r| r.share).sum::<f64>() / n,
        worst_share: rows
            .iter()
            .map(|r| r.share)
            .fold(f64::INFINITY, f64::min)
            .min(1.0),
        perfect_runs: rows.iter().filter(|r| r.share >= PERFECT).count(),
        mean_laps: rows
            .iter()
            .map(|r| r.laps)
            .sum::<Option<f64>>()
            .map(|total| total / n),
        mean_cycles: rows.iter().map(|r| f64::from(r.cycles_used)).sum::<f64>() / n,
        collisions: rows.iter().map(|r| r.collisions).sum(),
        home_runs: rows.iter().filter(|r| r.home_distance <= 0.5).count(),
        estimate_p99: worst(rows.iter().filter_map(|r| r.estimate_error.map(|e| e.p99))),
        estimate_max: worst(rows.iter().filter_map(|r| r.estimate_error.map(|e| e.max))),
        errors: rows.iter().filter(|r| r.error.is_some()).count(),
    }
}

fn worst(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.reduce(f64::max)
}

impl ChallengeEval {
    /// One line per lab, then the total.
    pub fn table(&self) -> String {
        let share = match self.challenge {
            "c1" => "of bound",
            "c2" => "of perfect",
            "c4" => "map, path",
            _ => "path",
        };
        let mut out = format!(
            "{:<28} {:>4} {:>10} {:>7} {:>7} {:>5} {:>8} {:>5} {:>7} {:>4}\n",
            "lab", "runs", share, "worst", "perfect", "laps", "cycles", "coll", "pos p99", "err"
        );
        for s in self.labs.iter().chain(std::iter::once(&self.total)) {
            let _ = writeln!(
                out,
                "{:<28} {:>4} {:>9.1}% {:>6.1}% {:>7} {:>5} {:>8.0} {:>5} {:>7} {:>4}",
                s.name,
                s.runs,
                100.0 * s.mean_share,
                100.0 * s.worst_share,
                format!("{}/{}", s.perfect_runs, s.runs),
                s.mean_laps.map_or("-".to_string(), |l| format!("{l:.2}")),
                s.mean_cycles,
                s.collisions,
                s.estimate_p99
                    .map_or("-".to_string(), |e| format!("{e:.2}")),
                s.errors
            );
        }
        out
    }
}
