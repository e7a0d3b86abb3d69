//! Figures of a set of robot-runs (per lab, per group of labs, in total), and the groups of labs
//! by the values of their notes.

use std::cmp::Ordering as CmpOrdering;

use serde::Serialize;

use super::cases::LabCase;
use super::{Outcome, RobotRun};
use crate::tools::stats::{median, percentile, sorted};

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

/// Summarise robot-runs under a name. A robot the simulator refused (a lab with fewer start
/// positions than the team has robots) is no robot-run: it counts in `failures.refused` only.
pub fn summarise<'a>(name: &str, robots: impl Iterator<Item = &'a RobotRun>) -> Summary {
    let all: Vec<&RobotRun> = robots.collect();
    let robots: Vec<&RobotRun> = all
        .iter()
        .copied()
        .filter(|r| r.outcome != Outcome::Refused)
        .collect();
    let runs = robots.len();
    let cycles = sorted(
        robots
            .iter()
            .filter_map(|r| r.reached_cycle.map(f64::from))
            .collect(),
    );
    let bounds = sorted(robots.iter().filter_map(|r| r.lower_bound_cycles).collect());
    let mut failures = Failures::default();
    for r in &all {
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
        .filter(|r| r.outcome != Outcome::Error)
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
