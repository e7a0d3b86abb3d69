//! One run of agents on the step engine, in-process and without UDP: the seam batch evaluation
//! uses. The agents see exactly what they would over the wire (typed Measures through a sensor
//! cache) and answer every step, so the answer to Measures t is applied in step t+1, as with a
//! prompt client of the reference.

use crate::agent::{AgentConfig, OutputFile, Pilot, pilot};
use crate::protocol::{Actions, Lab, RobotState};
use crate::sensors::SensorCache;
use crate::sim::{
    RegistrationOutcome, RobotSnapshot, SimConfig, SimError, SimState, Simulator, TrajectoryPoint,
};

/// What to run.
#[derive(Debug, Clone)]
pub struct Episode {
    pub sim: SimConfig,
    /// Grid positions, one robot each.
    pub positions: Vec<u32>,
    /// Behaviours and tuning; the seed of robot k is `agent.seed + k`.
    pub agent: AgentConfig,
    /// Keep every robot's true pose of every running step.
    pub record_trajectories: bool,
    /// End as soon as every robot has visited target 0 (instead of running to SimTime, or
    /// until every robot has finished, after which nothing changes).
    pub stop_when_all_reached: bool,
}

/// How one robot did, as the simulator scored it.
#[derive(Debug, Clone)]
pub struct EpisodeRobot {
    pub pos: u32,
    /// First cycle at which the simulator had target 0 (the beacon's) visited.
    pub reached_cycle: Option<u32>,
    pub finished: bool,
    /// The simulator's VisitedMask, target 0 first.
    pub visited_mask: String,
    /// The simulator accepted the return (RUNNING → RETURNING).
    pub returned: bool,
    /// Final distance to its start.
    pub home_distance: f64,
    /// Every target visited, the return accepted and home ([`crate::sim::RobotSnapshot::mission_complete`]).
    pub mission_complete: bool,
    pub collisions: u32,
    pub score: i64,
    pub behaviours: Vec<(&'static str, u64)>,
    pub trajectory: Vec<TrajectoryPoint>,
    pub refused: bool,
    /// The cycle the simulator first had it finished.
    pub finished_cycle: Option<u32>,
    /// The challenge files its agent holds at the end (`BASE.map`, `BASE.path`).
    pub files: Vec<OutputFile>,
    /// Each running cycle's distance between its agent's position estimate and the truth (for
    /// agents that give one).
    pub estimate_errors: Vec<f64>,
    /// The position estimate in lab coordinates, cycle by cycle (recorded with trajectories).
    pub estimate_path: Vec<(f64, f64)>,
}

/// How the whole run went.
#[derive(Debug, Clone)]
pub struct EpisodeResult {
    pub robots: Vec<EpisodeRobot>,
    /// The last Time stepped.
    pub cycles: u32,
    pub sim_time: u32,
    /// The ground-truth file of a MAPPING or PLANNING run (`mapping.out`, `planning.out`).
    pub map_file: Option<(&'static str, String)>,
}

/// Why an episode could not run.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("the simulator did not start")]
    NotStarted,
}

/// One robot of the episode: its agent, sensor cache and result so far.
struct Player {
    /// Its grid position until registered, then its robot id.
    pos: u32,
    agent: Box<dyn Pilot>,
    cache: SensorCache,
    result: EpisodeRobot,
}

impl Player {
    /// How far the agent's position estimate is from the truth, in a running, unfinished cycle.
    fn measure_estimate(&mut self, robot: &RobotSnapshot, time: u32, started: bool, record: bool) {
        if !started || time == 0 || robot.state != RobotState::Running {
            return;
        }
        if let Some((x, y)) = self.agent.position_estimate() {
            let (tx, ty) = (robot.x - robot.start_x, robot.y - robot.start_y);
            self.result.estimate_errors.push((x - tx).hypot(y - ty));
            if record {
                let path = &mut self.result.estimate_path;
                path.push((x + robot.start_x, y + robot.start_y));
            }
        }
    }

    /// The result so far from the simulator's view of the robot after the step of `time`, with
    /// its pose added to the trajectory if recorded.
    fn update(&mut self, robot: &RobotSnapshot, time: u32, record_trajectory: bool) {
        let r = &mut self.result;
        r.collisions = robot.score.collisions;
        r.score = robot.score.score;
        r.finished = robot.state == RobotState::Finished;
        if r.finished && r.finished_cycle.is_none() {
            r.finished_cycle = Some(time);
        }
        r.returned = robot.returned;
        r.home_distance = robot.home_distance();
        r.mission_complete = robot.mission_complete();
        if r.reached_cycle.is_none() && robot.reached_beacon() {
            r.reached_cycle = Some(time);
        }
        r.visited_mask.clone_from(&robot.score.visited_mask);
        if record_trajectory && time > 0 && r.trajectory.last().is_none_or(|p| p.time != time) {
            r.trajectory.push(TrajectoryPoint {
                time,
                x: robot.x,
                y: robot.y,
                collision: robot.collision_wall || robot.collision_robot,
            });
        }
    }
}

/// Whether a robot's disc (radius 0.5) centred at (x, y) is fully inside one of the lab's targets.
pub fn inside_a_target(lab: &Lab, x: f64, y: f64) -> bool {
    lab.targets.iter().any(|t| {
        let d = ((x - t.x).powi(2) + (y - t.y).powi(2)).sqrt();
        d <= t.radius - 0.5
    })
}

/// The first cycle of a trajectory at which the disc is fully inside a target.
pub fn first_arrival(lab: &Lab, trajectory: &[TrajectoryPoint]) -> Option<u32> {
    trajectory
        .iter()
        .find(|p| inside_a_target(lab, p.x, p.y))
        .map(|p| p.time)
}

/// One robot's answer in one step, for [`run_episode_observed`]: the Actions its agent sent in
/// answer to the Measures of `time`, and the simulator's VisitedMask for it then.
#[derive(Debug, Clone, Copy)]
pub struct Answer<'a> {
    pub time: u32,
    pub pos: u32,
    pub actions: &'a Actions,
    pub visited_mask: &'a str,
}

/// Run one episode to SimTime (or until every robot reached its target, if asked).
pub fn run_episode(episode: &Episode) -> Result<EpisodeResult, EpisodeError> {
    run(episode, None)
}

/// [`run_episode`], showing every answer to `observe` before it is applied.
pub fn run_episode_observed(
    episode: &Episode,
    observe: &mut dyn FnMut(Answer<'_>),
) -> Result<EpisodeResult, EpisodeError> {
    run(episode, Some(observe))
}

/// Registers the robots, starts the simulator and steps it until it finishes, SimTime, every
/// robot reached (if asked) or finished, or (untimed) 100 000 cycles.
fn run(
    episode: &Episode,
    mut observe: Option<&mut dyn FnMut(Answer<'_>)>,
) -> Result<EpisodeResult, EpisodeError> {
    let mut sim = Simulator::new(episode.sim.clone())?;
    let sim_time = sim.params().sim_time;
    let mut players = register(&mut sim, episode);
    sim.start();
    let mut started = false;
    let mut steps_before_start = 0u32;
    let mut answers = Vec::with_capacity(players.len());
    let mut map_file = None;
    loop {
        let output = sim.step();
        if output.map_file.is_some() {
            map_file.clone_from(&output.map_file);
        }
        for (robot_id, measures) in &output.measures {
            if let Some(player) = players.iter_mut().find(|p| p.pos == *robot_id) {
                let freshness = player.cache.update(measures);
                answers.push((*robot_id, player.agent.decide(&player.cache, freshness)));
            }
        }
        for (robot_id, actions) in answers.drain(..) {
            if let Some(observe) = observe.as_mut() {
                show(&sim, robot_id, &actions, &mut **observe);
            }
            sim.queue_actions(robot_id, actions);
        }
        let time = sim.time();
        if sim.state() == SimState::Running {
            started = true;
        }
        for robot in sim.robots() {
            if let Some(player) = players.iter_mut().find(|p| p.pos == robot.id) {
                player.update(&robot, time, episode.record_trajectories);
                player.measure_estimate(&robot, time, started, episode.record_trajectories);
            }
        }
        if over(&sim, sim_time, episode, &players, started) {
            break;
        }
        steps_before_start += u32::from(!started);
        if steps_before_start > 10 {
            return Err(EpisodeError::NotStarted);
        }
        // An untimed run (SimTime 0) still needs an end.
        if sim_time == 0 && time >= 100_000 {
            break;
        }
    }
    let cycles = sim.time();
    Ok(EpisodeResult {
        robots: players
            .into_iter()
            .map(|mut p| {
                p.result.behaviours = p.agent.behaviour_cycles();
                p.result.files = p.agent.files();
                p.result
            })
            .collect(),
        cycles,
        sim_time,
        map_file,
    })
}

/// One player per position, registered in one step: robot k's agent gets seed `agent.seed + k`;
/// a player stays `refused` unless the simulator accepted it, and then goes by its robot id.
fn register(sim: &mut Simulator, episode: &Episode) -> Vec<Player> {
    let mut players: Vec<Player> = Vec::with_capacity(episode.positions.len());
    for &pos in &episode.positions {
        let config = AgentConfig {
            seed: episode.agent.seed.wrapping_add(u64::from(pos)),
            id: Some(pos),
            ..episode.agent.clone()
        };
        sim.queue_registration(
            u64::from(pos),
            pilot::registration(&config, format!("eval{pos}"), pos),
        );
        players.push(Player {
            pos,
            agent: pilot::build(config, sim.params()),
            cache: SensorCache::new(),
            result: EpisodeRobot {
                pos,
                reached_cycle: None,
                finished: false,
                visited_mask: String::new(),
                returned: false,
                home_distance: 0.0,
                mission_complete: false,
                collisions: 0,
                score: 0,
                behaviours: Vec::new(),
                trajectory: Vec::new(),
                refused: true,
                finished_cycle: None,
                files: Vec::new(),
                estimate_errors: Vec::new(),
                estimate_path: Vec::new(),
            },
        });
    }
    let replies = sim.step().replies.clone();
    for (token, outcome) in replies {
        if let RegistrationOutcome::Accepted { robot_id, .. } = outcome
            && let Some(player) = players.iter_mut().find(|p| u64::from(p.pos) == token)
        {
            player.result.refused = false;
            player.pos = robot_id;
        }
    }
    players
}

/// Shows robot `robot_id`'s answer to `observe`, with the simulator's VisitedMask for it.
fn show(sim: &Simulator, robot_id: u32, actions: &Actions, observe: &mut dyn FnMut(Answer<'_>)) {
    let mask = sim
        .robots()
        .find(|r| r.id == robot_id)
        .map(|r| r.score.visited_mask)
        .unwrap_or_default();
    observe(Answer {
        time: sim.time(),
        pos: robot_id,
        actions,
        visited_mask: &mask,
    });
}

/// Whether the episode is over after this step: the simulator finished, SimTime is reached,
/// every robot reached (if that ends it), or every robot has finished once started (scores and
/// poses of finished robots never change again).
fn over(
    sim: &Simulator,
    sim_time: u32,
    episode: &Episode,
    players: &[Player],
    started: bool,
) -> bool {
    let all_reached = players
        .iter()
        .all(|p| p.result.refused || p.result.reached_cycle.is_some());
    let all_finished = players
        .iter()
        .all(|p| p.result.refused || p.result.finished);
    sim.state() == SimState::Finished
        || (sim_time > 0 && sim.time() >= sim_time)
        || (episode.stop_when_all_reached && all_reached)
        || (started && all_finished)
}
