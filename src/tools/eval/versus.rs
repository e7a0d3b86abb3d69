//! A team beside lone robots: the same labs, starts and seed indices, once with positions 1..N
//! together and once one robot per run from each of those starts (`eval --versus-lone`).
//! Refused robots (a lab with fewer starts than the team) are left out of both.

use std::fmt::Write as _;
use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::{EvalConfig, EvalError, EvalReport, Outcome, RobotRun, run_eval_until};
use crate::tools::stats::{median, sorted};

/// The figures compared, over robot-runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figures {
    pub robot_runs: usize,
    /// Target 0 visited (the simulator's VisitedMask\[0\]).
    pub reached_pct: f64,
    pub median_arrival: Option<f64>,
    pub collisions_per_run: f64,
    pub mission_complete_pct: f64,
    pub mean_score: f64,
}

impl Figures {
    pub fn of<'a>(robots: impl Iterator<Item = &'a RobotRun>) -> Figures {
        let robots: Vec<&RobotRun> = robots
            .filter(|r| !matches!(r.outcome, Outcome::Refused | Outcome::Error))
            .collect();
        let n = robots.len();
        let share = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        let arrivals = sorted(
            robots
                .iter()
                .filter_map(|r| r.reached_cycle.map(f64::from))
                .collect(),
        );
        let sum = |f: &dyn Fn(&RobotRun) -> f64| robots.iter().map(|r| f(r)).sum::<f64>();
        Figures {
            robot_runs: n,
            reached_pct: 100.0 * share(arrivals.len()),
            median_arrival: median(&arrivals),
            collisions_per_run: share(1) * sum(&|r| f64::from(r.collisions)),
            mission_complete_pct: 100.0
                * share(robots.iter().filter(|r| r.mission_complete).count()),
            mean_score: share(1) * sum(&|r| r.score as f64),
        }
    }
}

/// The team's figures and the lone robots'.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Versus {
    pub team: Figures,
    pub lone: Figures,
}

/// Runs the lone robots of `team_config`'s team (N > 1 robots) and compares them with its
/// report.
pub fn versus_lone(
    team_config: &EvalConfig,
    team: &EvalReport,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Versus, EvalError> {
    let lone = lone_runs(team_config, progress, &AtomicBool::new(false))?;
    Ok(compare(team_config, team, &lone))
}

/// [`versus_lone`] that starts no lone run once `stop` is set; `None` if it was set before
/// every lone run was made (a comparison with part of them would mislead).
pub fn versus_lone_until(
    team_config: &EvalConfig,
    team: &EvalReport,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
) -> Result<Option<Versus>, EvalError> {
    let lone = lone_runs(team_config, progress, stop)?;
    Ok(lone
        .interrupted
        .is_none()
        .then(|| compare(team_config, team, &lone)))
}

/// One robot per run from each of the team's starts, on the same labs and seeds.
fn lone_runs(
    team_config: &EvalConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
) -> Result<EvalReport, EvalError> {
    let lone_config = EvalConfig {
        robots: 1,
        svg_dir: None,
        shard: None,
        ..team_config.clone()
    };
    run_eval_until(&lone_config, progress, stop)
}

fn compare(team_config: &EvalConfig, team: &EvalReport, lone: &EvalReport) -> Versus {
    let in_team = |r: &&RobotRun| r.pos <= team_config.robots;
    Versus {
        team: Figures::of(team.runs.iter().flat_map(|r| r.robots.iter())),
        lone: Figures::of(
            lone.runs
                .iter()
                .flat_map(|r| r.robots.iter())
                .filter(in_team),
        ),
    }
}

impl Versus {
    /// Two lines under a header.
    pub fn table(&self) -> String {
        let mut out = String::from(
            "team vs lone robots (same labs, starts and seeds; refused robots left out)\n",
        );
        let _ = writeln!(
            out,
            "{:<6} {:>10} {:>9} {:>8} {:>11} {:>9} {:>7}",
            "", "robot-runs", "reached", "median", "coll/run", "mission", "score"
        );
        for (name, f) in [("team", &self.team), ("lone", &self.lone)] {
            let median = f.median_arrival.map_or("-".into(), |m| format!("{m:.0}"));
            let _ = writeln!(
                out,
                "{name:<6} {:>10} {:>8.1}% {median:>8} {:>11.2} {:>8.1}% {:>7.1}",
                f.robot_runs,
                f.reached_pct,
                f.collisions_per_run,
                f.mission_complete_pct,
                f.mean_score
            );
        }
        out
    }
}
