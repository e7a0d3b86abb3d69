//! The team supervisor: one tokio task per robot position, each owning its link (UDP socket),
//! sensor cache and agent; the supervisor registers them, watches timeouts and reports.
//!
//! The run ends when every robot has finished or is lost, when Time reaches SimTime (from the
//! Reply), or when the shutdown token is cancelled (SIGINT or SIGTERM in the binary): motors go
//! to zero, then the report.

pub mod report;

use std::net::SocketAddr;
use std::time::Duration;

use tokio::sync::{mpsc, watch};
use tokio::task::JoinSet;
use tokio_util::sync::CancellationToken;

use crate::agent::words::TeamTag;
use crate::agent::{AgentConfig, BehaviourKind, Challenge, Pilot, pilot};
use crate::link::{Link, LinkConfig, LinkError};
use crate::protocol::{Actions, Registration, RobotState, SimMessage, ViewCommand};
use crate::sensors::{Freshness, SensorCache};
use crate::sim::server::{self, ServerConfig, ServerError, Snapshot, StepMode};
use crate::sim::{SimConfig, SimError, SimState, Simulator, TrajectoryPoint};

pub use report::{EndReason, RobotReport, RobotStatus, Source, TeamReport};

/// How to field a team.
#[derive(Debug, Clone)]
pub struct TeamConfig {
    /// Grid positions to take, one robot each.
    pub positions: Vec<u32>,
    /// Robot names are `PREFIX<pos>`.
    pub name_prefix: String,
    /// Base seed; robot k's agent gets `seed + k`.
    pub seed: u64,
    pub behaviours: Vec<BehaviourKind>,
    /// A robot silent this long is lost.
    pub timeout: Duration,
    /// Register a View too and send Start once every robot is registered.
    pub send_start: bool,
    pub link: LinkConfig,
    /// A course challenge to play instead of the classic competition.
    pub challenge: Option<Challenge>,
    /// Where the robots write their challenge files: `BASE.map`, `BASE.path` (`BASE<pos>` when
    /// several robots share it). `None`: each robot's name, in the working directory.
    pub files_base: Option<std::path::PathBuf>,
    /// Keep each robot's position estimate of every running cycle in its report (for pictures).
    pub record_estimates: bool,
}

impl Default for TeamConfig {
    fn default() -> Self {
        TeamConfig {
            positions: (1..=5).collect(),
            name_prefix: "ciberrato".into(),
            seed: 0,
            behaviours: crate::agent::default_behaviours(),
            timeout: Duration::from_millis(2000),
            send_start: false,
            link: LinkConfig::default(),
            challenge: None,
            files_base: None,
            record_estimates: false,
        }
    }
}

/// What a robot task tells the supervisor as it goes.
#[derive(Debug, Clone)]
pub struct RobotProgress {
    pub pos: u32,
    pub time: u32,
    pub behaviour: Option<&'static str>,
    pub status: RobotStatus,
}

/// Where final scores come from when the robots' own Score sensor is off.
#[derive(Debug, Clone, Default)]
pub enum ScoreSource {
    /// Only what the robots measure themselves.
    #[default]
    Robots,
    /// The embedded simulator, directly.
    Embedded(watch::Receiver<Snapshot>),
}

/// Field the team against the simulator whose reception socket is `simulator`.
/// `progress` receives updates for a live display; the final report is returned.
pub async fn run_team(
    simulator: SocketAddr,
    config: TeamConfig,
    scores: ScoreSource,
    shutdown: CancellationToken,
    progress: Option<mpsc::UnboundedSender<RobotProgress>>,
) -> TeamReport {
    let stop_robots = shutdown.child_token();
    let (events_tx, mut events) = mpsc::unbounded_channel::<(u32, RobotStatus)>();
    let tasks = spawn_robots(simulator, &config, &stop_robots, &progress, events_tx);
    let mut statuses: Statuses = config
        .positions
        .iter()
        .map(|&pos| (pos, RobotStatus::Registering))
        .collect();
    let (viewer, view_error) = if config.send_start {
        start_viewer(simulator, &config, &mut statuses, &mut events).await
    } else {
        (None, None)
    };
    let supervisor = Supervisor {
        tasks,
        viewer,
        events,
        statuses,
        stop_robots,
        timeout: config.timeout,
    };
    let (mut robots, views, interrupted) = supervisor.run(&shutdown).await;
    robots.sort_by_key(|r| r.pos);
    for robot in &mut robots {
        if let Some(view) = views.get(&robot.pos) {
            view.apply(robot);
        }
    }
    if let ScoreSource::Embedded(watch) = &scores {
        let snapshot = watch.borrow().clone();
        apply_snapshot(&mut robots, &snapshot);
    }
    report::assemble(robots, interrupted, view_error)
}

type Statuses = std::collections::HashMap<u32, RobotStatus>;

/// One task per position, each with its agent's seed and file base.
fn spawn_robots(
    simulator: SocketAddr,
    config: &TeamConfig,
    stop: &CancellationToken,
    progress: &Option<mpsc::UnboundedSender<RobotProgress>>,
    events: mpsc::UnboundedSender<(u32, RobotStatus)>,
) -> JoinSet<RobotReport> {
    let mut tasks = JoinSet::new();
    for &pos in &config.positions {
        let robot = RobotTask {
            pos,
            name: format!("{}{}", config.name_prefix, pos),
            agent_config: AgentConfig {
                behaviours: config.behaviours.clone(),
                seed: config.seed.wrapping_add(u64::from(pos)),
                tuning: Default::default(),
                id: Some(pos),
                challenge: config.challenge,
                team: TeamTag::of(&config.name_prefix),
            },
            files_base: files_base(config, pos),
            record_estimates: config.record_estimates,
            timeout: config.timeout,
            link: config.link.clone(),
            stop: stop.clone(),
            progress: progress.clone(),
            events: events.clone(),
        };
        tasks.spawn(robot.run(simulator));
    }
    tasks
}

/// A View that sends Start once every robot has an answer to its registration, and then stays
/// registered for the scores of the viewer stream; or why it could not.
async fn start_viewer(
    simulator: SocketAddr,
    config: &TeamConfig,
    statuses: &mut Statuses,
    events: &mut mpsc::UnboundedReceiver<(u32, RobotStatus)>,
) -> (Option<Link>, Option<String>) {
    while statuses.values().any(|s| *s == RobotStatus::Registering) {
        match events.recv().await {
            Some((pos, status)) => {
                statuses.insert(pos, status);
            }
            None => break,
        }
    }
    if !statuses.values().any(|s| *s == RobotStatus::Running) {
        return (None, None);
    }
    match Link::register(simulator, &Registration::View, &config.link).await {
        Ok(mut link) => match link.send_view_command(ViewCommand::Start).await {
            Ok(()) => (Some(link), None),
            Err(e) => (None, Some(e.to_string())),
        },
        Err(e) => (None, Some(e.to_string())),
    }
}

/// The robot tasks while they run: their reports, what the View saw, and the stop signal once
/// every robot is done or the user interrupts.
struct Supervisor {
    tasks: JoinSet<RobotReport>,
    viewer: Option<Link>,
    events: mpsc::UnboundedReceiver<(u32, RobotStatus)>,
    statuses: Statuses,
    stop_robots: CancellationToken,
    timeout: Duration,
}

impl Supervisor {
    async fn run(
        mut self,
        shutdown: &CancellationToken,
    ) -> (
        Vec<RobotReport>,
        std::collections::HashMap<u32, ViewTrack>,
        bool,
    ) {
        let mut views: std::collections::HashMap<u32, ViewTrack> = Default::default();
        let mut robots = Vec::new();
        let mut interrupted = false;
        loop {
            tokio::select! {
                joined = self.tasks.join_next() => {
                    match joined {
                        Some(Ok(report)) => robots.push(report),
                        Some(Err(e)) => tracing::error!(error = %e, "robot task failed"),
                        None => break,
                    }
                }
                message = async {
                    match self.viewer.as_mut() {
                        Some(link) => link.recv(self.timeout).await.ok(),
                        None => std::future::pending().await,
                    }
                } => {
                    if let Some(SimMessage::ViewRobot(robot)) = message {
                        views.entry(robot.id).or_insert_with(|| ViewTrack::new(&robot)).update(*robot);
                    }
                }
                Some((pos, status)) = self.events.recv() => {
                    self.statuses.insert(pos, status);
                    if self.statuses.values().all(|s| s.is_final()) {
                        self.stop_robots.cancel();
                    }
                }
                _ = shutdown.cancelled(), if !interrupted => {
                    interrupted = true;
                    self.stop_robots.cancel();
                }
            }
        }
        // The robots stop on a child of `shutdown`: they may all have ended before the branch
        // above was chosen, and the run was cut short all the same.
        let interrupted = interrupted || shutdown.is_cancelled();
        (robots, views, interrupted)
    }
}

/// What the View stream showed of one robot: where it stood first (its start), whether it was
/// ever RETURNING, and its latest state.
struct ViewTrack {
    start: (f64, f64),
    returned: bool,
    last: crate::protocol::ViewRobot,
}

impl ViewTrack {
    fn new(first: &crate::protocol::ViewRobot) -> ViewTrack {
        ViewTrack {
            start: (first.x, first.y),
            returned: false,
            last: first.clone(),
        }
    }

    fn update(&mut self, robot: crate::protocol::ViewRobot) {
        self.returned |= robot.state == RobotState::Returning;
        self.last = robot;
    }

    fn apply(&self, robot: &mut RobotReport) {
        let last = &self.last;
        robot.set_score(last.score.score, last.score.collisions, Source::View);
        robot.set_visits(&last.score.visited_mask, Source::View);
        robot.set_returned(self.returned, Source::View);
        let distance = (last.x - self.start.0).hypot(last.y - self.start.1);
        robot.set_home_distance(distance, Source::View);
        if !robot.reached_beacon {
            robot.arrival_cycle = None;
        }
    }
}

/// Take everything the simulator itself knows: scores, collisions, visits, the return, where
/// each robot ended and the finished state.
fn apply_snapshot(robots: &mut [RobotReport], snapshot: &Snapshot) {
    for robot in robots {
        if let Some(sim_robot) = snapshot.robots.iter().find(|r| r.id == robot.pos) {
            robot.set_score(
                sim_robot.score.score,
                sim_robot.score.collisions,
                Source::Embedded,
            );
            robot.set_visits(&sim_robot.score.visited_mask, Source::Embedded);
            robot.set_returned(sim_robot.returned, Source::Embedded);
            robot.set_home_distance(sim_robot.home_distance(), Source::Embedded);
            if !robot.reached_beacon {
                robot.arrival_cycle = None;
            }
            if sim_robot.state == RobotState::Finished {
                robot.status = RobotStatus::Finished;
            }
        }
    }
}

/// Start the embedded simulator in-process on loopback (port 0) and run the team on it over
/// real UDP; a View sends Start once every robot has its registration answer. In lockstep a step waits for the team's
/// answers up to half the robot time-out, so a loaded machine does not change the trajectory.
pub async fn run_embedded(
    sim: SimConfig,
    mode: StepMode,
    config: TeamConfig,
    shutdown: CancellationToken,
    progress: Option<mpsc::UnboundedSender<RobotProgress>>,
) -> Result<TeamReport, EmbeddedError> {
    run_embedded_recorded(sim, mode, config, shutdown, progress, false)
        .await
        .map(|(report, _)| report)
}

/// [`run_embedded`], also returning every robot's true trajectory when `record` is set
/// (for `run --svg`).
pub async fn run_embedded_recorded(
    sim: SimConfig,
    mode: StepMode,
    config: TeamConfig,
    shutdown: CancellationToken,
    progress: Option<mpsc::UnboundedSender<RobotProgress>>,
    record: bool,
) -> Result<(TeamReport, Vec<(u32, Vec<TrajectoryPoint>)>), EmbeddedError> {
    let cycle = match mode {
        StepMode::RealTime => Duration::from_millis(u64::from(sim.params.cycle_time.max(1))),
        StepMode::Lockstep => config.timeout / 2,
    };
    let mut simulator = Simulator::new(sim)?;
    simulator.prepare_path_distances();
    let handle = server::spawn(
        simulator,
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            mode,
            cycle,
            autostart: None,
            record_trajectories: record,
            ..ServerConfig::default()
        },
    )
    .await?;
    // Start as a viewer would, once every position has its answer: refused positions must not
    // keep the others waiting.
    let config = TeamConfig {
        send_start: true,
        ..config
    };
    let scores = ScoreSource::Embedded(handle.watch());
    let mut report = run_team(handle.addr(), config, scores, shutdown, progress).await;
    // The robots' last Actions (answers to the last Measures they saw) are applied in the next
    // step; score from that step, so the report does not depend on when the team stopped.
    let mut watch = handle.watch();
    let settled = |s: &Snapshot| {
        s.time > report.cycles
            || s.state == Some(SimState::Finished)
            || (report.sim_time > 0 && s.time >= report.sim_time)
    };
    let _ = tokio::time::timeout(cycle, async {
        while !settled(&watch.borrow_and_update()) {
            if watch.changed().await.is_err() {
                break;
            }
        }
    })
    .await;
    apply_snapshot(&mut report.robots, &handle.snapshot());
    // The simulator may have run on a few steps before it was shut down; the run ended with
    // the step that applied the team's last Actions.
    let last_step = report.cycles.saturating_add(1);
    let mut trajectories = handle.trajectories();
    for (_, track) in &mut trajectories {
        track.retain(|point| point.time <= last_step);
    }
    handle.shutdown().await?;
    Ok((report, trajectories))
}

/// Why the embedded simulator of a run could not start.
#[derive(Debug, thiserror::Error)]
pub enum EmbeddedError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Server(#[from] ServerError),
}

/// Robot `pos`'s file base: the configured one (with the position when several robots share
/// it), else its name.
fn files_base(config: &TeamConfig, pos: u32) -> std::path::PathBuf {
    match &config.files_base {
        Some(base) if config.positions.len() > 1 => {
            let mut name = base.as_os_str().to_owned();
            name.push(pos.to_string());
            name.into()
        }
        Some(base) => base.clone(),
        None => format!("{}{}", config.name_prefix, pos).into(),
    }
}

/// A robot task's state between Measures.
#[derive(Default)]
struct Play {
    cache: SensorCache,
    started: bool,
    last_collision: bool,
    observed: Observed,
    files_written: u64,
}

struct RobotTask {
    pos: u32,
    name: String,
    agent_config: AgentConfig,
    files_base: std::path::PathBuf,
    record_estimates: bool,
    timeout: Duration,
    link: LinkConfig,
    stop: CancellationToken,
    progress: Option<mpsc::UnboundedSender<RobotProgress>>,
    events: mpsc::UnboundedSender<(u32, RobotStatus)>,
}

impl RobotTask {
    fn tell(&self, time: u32, behaviour: Option<&'static str>, status: RobotStatus) {
        if let Some(progress) = &self.progress {
            let _ = progress.send(RobotProgress {
                pos: self.pos,
                time,
                behaviour,
                status,
            });
        }
    }

    async fn run(self, simulator: SocketAddr) -> RobotReport {
        let mut report = RobotReport::new(self.pos, &self.name);
        let Some(mut link) = self.register(simulator, &mut report).await else {
            return report;
        };
        let _ = self.events.send((self.pos, RobotStatus::Running));
        let params = link.parameters().clone();
        report.sim_time = params.sim_time;
        if let Some(challenge) = self.agent_config.challenge {
            let missing = challenge.missing_sensors(&params);
            if !missing.is_empty() {
                tracing::warn!(
                    pos = self.pos,
                    "{}: the parameters switch off {}; dead reckoning stands in",
                    challenge.name(),
                    missing.join(", ")
                );
            }
        }
        let mut agent = pilot::build(self.agent_config.clone(), &params);
        report.status = RobotStatus::Running;
        let mut play = Play::default();
        self.play(&mut link, agent.as_mut(), &params, &mut play, &mut report)
            .await;
        if report.status != RobotStatus::Finished {
            report.behaviours = agent.behaviour_cycles();
        }
        report.link = link.stats();
        report.collisions = report.collisions_seen;
        play.observed.apply(&mut report, agent.as_ref());
        report
    }

    /// The robot's link once registered; `None` (and the report says why) when cancelled,
    /// refused or unanswered.
    async fn register(&self, simulator: SocketAddr, report: &mut RobotReport) -> Option<Link> {
        let registration = pilot::registration(&self.agent_config, self.name.clone(), self.pos);
        let registering = tokio::select! {
            r = Link::register(simulator, &registration, &self.link) => r,
            _ = self.stop.cancelled() => {
                report.status = RobotStatus::Lost;
                report.error = Some("cancelled before registration".into());
                let _ = self.events.send((self.pos, report.status));
                return None;
            }
        };
        match registering {
            Ok(link) => Some(link),
            Err(e) => {
                report.status = match e {
                    LinkError::RobotRefused { .. } => RobotStatus::Refused,
                    _ => RobotStatus::Lost,
                };
                report.error = Some(e.to_string());
                let _ = self.events.send((self.pos, report.status));
                self.tell(0, None, report.status);
                None
            }
        }
    }

    /// Measures in, Actions out, until the run ends, the link is lost or the task is stopped.
    async fn play(
        &self,
        link: &mut Link,
        agent: &mut dyn Pilot,
        params: &crate::protocol::Parameters,
        play: &mut Play,
        report: &mut RobotReport,
    ) {
        // Waited on across cycles: a wait made afresh every cycle takes the token's lock twice.
        let stopped = self.stop.cancelled();
        tokio::pin!(stopped);
        loop {
            let received = tokio::select! {
                r = link.recv(self.timeout) => r,
                () = &mut stopped => {
                    // Interrupted: motors to zero, then report what we have.
                    let _ = link.send_actions(&Actions { left_motor: Some(0.0), right_motor: Some(0.0), ..Actions::default() }).await;
                    return;
                }
            };
            let measures = match received {
                Ok(SimMessage::Measures(m)) => m,
                Ok(_) => continue,
                Err(LinkError::BadDatagram(e)) => {
                    tracing::warn!(pos = self.pos, error = %e, "bad datagram dropped");
                    continue;
                }
                Err(e) => {
                    report.status = RobotStatus::Lost;
                    report.error = Some(e.to_string());
                    let _ = self.events.send((self.pos, report.status));
                    return;
                }
            };
            let freshness = play.cache.update(&measures);
            if freshness == Freshness::Stale {
                continue;
            }
            play.started |= play.cache.started();
            let actions = agent.decide(&play.cache, freshness);
            if let Err(e) = link.send_actions(&actions).await {
                report.status = RobotStatus::Lost;
                report.error = Some(e.to_string());
                return;
            }
            if self.record(&measures, freshness, agent, params, play, report) {
                return;
            }
        }
    }

    /// What one answered Measures adds to the report; whether the run is over (SimTime).
    fn record(
        &self,
        measures: &crate::protocol::Measures,
        freshness: Freshness,
        agent: &dyn Pilot,
        params: &crate::protocol::Parameters,
        play: &mut Play,
        report: &mut RobotReport,
    ) -> bool {
        // A finished robot keeps answering until the whole team is done, but its report
        // stops at its own end, so the report does not depend on when the others end.
        if report.status == RobotStatus::Running {
            report.cycles = measures.time;
        }
        if freshness == Freshness::NewCycle {
            let collision = measures.collision.unwrap_or(false);
            if collision && !play.last_collision {
                report.collisions_seen += 1;
            }
            play.last_collision = collision;
            if self.record_estimates
                && play.started
                && report.status == RobotStatus::Running
                && let Some(estimate) = agent.position_estimate()
            {
                report.estimated_path.push(estimate);
            }
        }
        play.observed.update(measures);
        report.words_ignored = agent.words_ignored();
        play.files_written = self.write_files(agent, play.files_written, report);
        if report.arrival_cycle.is_none() {
            report.arrival_cycle = agent.reached_beacon();
        }
        if agent.finished() && report.status == RobotStatus::Running {
            report.status = RobotStatus::Finished;
            report.behaviours = agent.behaviour_cycles();
            let _ = self.events.send((self.pos, report.status));
        }
        self.tell(measures.time, agent.active_behaviour(), report.status);
        // The run is over at SimTime (Time then freezes and both buttons go Off).
        let both_off = measures.buttons.is_some_and(|b| !b.start && !b.stop);
        if params.sim_time > 0 && measures.time >= params.sim_time && (both_off || play.started) {
            if report.status == RobotStatus::Running {
                report.status = RobotStatus::TimedOut;
            }
            let _ = self.events.send((self.pos, report.status));
            return true;
        }
        false
    }

    /// Writes the agent's files when their revision moved past `written`; the new revision.
    fn write_files(&self, agent: &dyn Pilot, written: u64, report: &mut RobotReport) -> u64 {
        let revision = agent.files_revision();
        if revision == written {
            return written;
        }
        let files = agent.files();
        if files.is_empty() {
            return written;
        }
        for file in files {
            let mut path = self.files_base.as_os_str().to_owned();
            path.push(format!(".{}", file.extension));
            let path = std::path::PathBuf::from(path);
            match std::fs::write(&path, &file.text) {
                Ok(()) => {
                    if !report.files.contains(&path) {
                        report.files.push(path);
                    }
                }
                Err(e) => {
                    tracing::warn!(pos = self.pos, path = %path.display(), error = %e, "cannot write");
                    report.error = Some(format!("cannot write {}: {e}", path.display()));
                }
            }
        }
        revision
    }
}

/// What a robot's own Measures showed of its mission: the Score sensor, and the GPS at the
/// start and at the end.
#[derive(Debug, Default)]
struct Observed {
    score: Option<crate::protocol::ScoreReport>,
    returned: bool,
    gps_start: Option<(f64, f64)>,
    gps_last: Option<(f64, f64)>,
}

impl Observed {
    fn update(&mut self, measures: &crate::protocol::Measures) {
        if let Some(score) = &measures.score {
            self.returned |= score.returning_time > 0;
            self.score = Some(score.clone());
        }
        if let Some(gps) = measures.gps {
            self.gps_start.get_or_insert((gps.x, gps.y));
            self.gps_last = Some((gps.x, gps.y));
        }
    }

    fn apply(&self, report: &mut RobotReport, agent: &dyn Pilot) {
        match &self.score {
            Some(score) => {
                report.set_visits(&score.visited_mask, Source::ScoreSensor);
                report.set_score(score.score, score.collisions, Source::ScoreSensor);
                report.set_returned(self.returned, Source::ScoreSensor);
            }
            None => report.set_visits(&agent.visited_mask(), Source::Robot),
        }
        if let (Some(a), Some(b)) = (self.gps_start, self.gps_last) {
            report.set_home_distance((b.0 - a.0).hypot(b.1 - a.1), Source::Gps);
        }
    }
}
