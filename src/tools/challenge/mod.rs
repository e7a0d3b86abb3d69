//! One course challenge played on the step engine and judged as the course judges it: the
//! control score against the top-speed bound (C1), the map file against `mapping.out` (C2),
//! the path file against `planning.out` (C3).

pub mod eval;
pub mod merge;

use crate::agent::{AgentConfig, Challenge, OutputFile};
use crate::protocol::{Grid, Lab, Parameters};
use crate::sim::SimConfig;
use crate::sim::geometry::{Point, WorldGeometry};
use crate::sim::scoring::control_loop;

use crate::tools::episode::{Episode, EpisodeError, EpisodeRobot, run_episode};
use crate::tools::judge::{self, JudgeError, MapJudgement, PathJudgement};
use crate::tools::stats::percentile;

/// Top speed in units per cycle; a loop cell is 2 units and scores 10.
const TOP_SPEED: f64 = 0.15;

/// How one challenge run went.
#[derive(Debug, Clone)]
pub struct ChallengeRun {
    pub challenge: Challenge,
    /// The simulator's score (C1: the control score).
    pub score: i64,
    /// C1: the score a robot at top speed all the time would reach (10 per 2 units).
    pub control_bound: f64,
    /// C1: the cells of the scored loop, and the laps driven (loop cells entered / cells).
    pub loop_cells: Option<usize>,
    pub laps: Option<f64>,
    /// C2: the map file judged against `mapping.out` (C4: against `planning.out`).
    pub map: Option<MapJudgement>,
    /// C3, C4: the path file judged against `planning.out`.
    pub path: Option<PathJudgement>,
    /// Cycles until EndLed (SimTime when it never ended).
    pub cycles_used: u32,
    /// Where it ended, from its start (C4 must end there).
    pub home_distance: f64,
    pub finished: bool,
    pub collisions: u32,
    /// The files the agent wrote, for a look at them.
    pub files: Vec<OutputFile>,
    /// How far its position estimate was from the truth over the run.
    pub estimate_error: Option<EstimateError>,
}

/// Distances between the agent's position estimate and the true position, over running cycles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EstimateError {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
    /// At the last running cycle.
    pub last: f64,
}

impl EstimateError {
    /// From one error per cycle, in cycle order; `None` without any.
    pub fn from_cycles(errors: &[f64]) -> Option<EstimateError> {
        let last = *errors.last()?;
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(EstimateError {
            p50: percentile(&sorted, 50.0)?,
            p99: percentile(&sorted, 99.0)?,
            max: *sorted.last()?,
            last,
        })
    }
}

impl ChallengeRun {
    /// C1: the score as a share of the bound. C2: the map score as a share of the perfect map's.
    /// C3: the path score. C4: the lower of the map's share and the path score.
    pub fn share(&self) -> f64 {
        match self.challenge {
            Challenge::C1 if self.control_bound > 0.0 => self.score as f64 / self.control_bound,
            Challenge::C2 => self
                .map
                .as_ref()
                .filter(|m| m.perfect > 0.0)
                .map_or(0.0, |m| m.score / m.perfect),
            Challenge::C3 => self.path.as_ref().map_or(0.0, |p| p.score),
            Challenge::C4 => {
                let map = self
                    .map
                    .as_ref()
                    .filter(|m| m.perfect > 0.0)
                    .map_or(0.0, |m| m.score / m.perfect);
                map.min(self.path.as_ref().map_or(0.0, |p| p.score))
            }
            _ => 0.0,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ChallengeError {
    #[error(transparent)]
    Episode(#[from] EpisodeError),
    #[error("the simulator wrote no {0} (is the lab a course lab?)")]
    NoReference(&'static str),
    #[error("judging the {file}: {source}")]
    Judge {
        file: &'static str,
        source: JudgeError,
    },
}

/// Plays `challenge` with one robot at grid position 1 and judges its files.
pub fn run_challenge(
    lab: &Lab,
    grid: &Grid,
    params: &Parameters,
    challenge: Challenge,
    seed: u64,
) -> Result<ChallengeRun, ChallengeError> {
    let episode = Episode {
        sim: SimConfig {
            lab: lab.clone(),
            grid: grid.clone(),
            params: params.clone(),
            seed,
            scoring: challenge.scoring_mode(),
        },
        positions: vec![1],
        agent: AgentConfig {
            seed,
            challenge: Some(challenge),
            ..AgentConfig::default()
        },
        record_trajectories: false,
        stop_when_all_reached: false,
    };
    let result = run_episode(&episode)?;
    let robot = result.robots.into_iter().next();
    let Some(EpisodeRobot {
        estimate_errors,
        score,
        home_distance,
        collisions,
        finished,
        finished_cycle,
        files,
        ..
    }) = robot
    else {
        return Err(ChallengeError::Episode(EpisodeError::NotStarted));
    };
    let file = |ext: &str| {
        files
            .iter()
            .find(|f| f.extension == ext)
            .map_or("", |f| f.text.as_str())
    };
    let reference = result.map_file.as_ref().map(|(_, text)| text.as_str());
    let (map, path) = match challenge {
        Challenge::C1 => (None, None),
        Challenge::C2 => {
            let reference = reference.ok_or(ChallengeError::NoReference("mapping.out"))?;
            (Some(judge::judge_map(reference, file("map"))), None)
        }
        Challenge::C3 | Challenge::C4 => {
            let reference = reference.ok_or(ChallengeError::NoReference("planning.out"))?;
            let judge_err = |source| ChallengeError::Judge {
                file: "path file",
                source,
            };
            let points = judge::parse_path(file("path")).map_err(judge_err)?;
            let path = judge::judge_path(reference, &points).map_err(judge_err)?;
            let map =
                (challenge == Challenge::C4).then(|| judge::judge_map(reference, file("map")));
            (map, Some(path))
        }
    };
    let loop_cells = (challenge == Challenge::C1)
        .then(|| scored_loop(lab, grid))
        .flatten();
    let entered = score as f64 + params.collision_wall_penalty * f64::from(collisions);
    Ok(ChallengeRun {
        challenge,
        score,
        loop_cells,
        laps: loop_cells.map(|n| entered / 10.0 / n as f64),
        control_bound: 10.0 * TOP_SPEED * f64::from(result.sim_time) / 2.0,
        map,
        path,
        cycles_used: finished_cycle.unwrap_or(result.cycles),
        home_distance,
        finished,
        collisions,
        files,
        estimate_error: EstimateError::from_cycles(&estimate_errors),
    })
}

/// The number of cells of the loop the simulator scores in CONTROL mode from grid position 1.
fn scored_loop(lab: &Lab, grid: &Grid) -> Option<usize> {
    let start = grid.positions.first()?;
    let geometry = WorldGeometry::from_lab(lab);
    control_loop(&geometry, Point::new(start.x, start.y)).map(|cells| cells.len())
}
