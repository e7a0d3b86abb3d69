//! `ciberrato stress`: field N robots against a simulator and measure its timing and ours.
//!
//! Each robot is a tokio task that owns its link. It timestamps every Measures right after the
//! receive returns (`std::time::Instant`) and every Actions right after the send returns, into a
//! buffer preallocated for the whole run, so the per-cycle path allocates nothing of its own.
//! Answers held back by `--reply-delay-us` wait in a preallocated queue while the task keeps
//! receiving, so a late answer does not delay the timestamps of the Measures that follow it.
//! Everything else (periods, gaps, skews, percentiles) is computed from the samples at the end.
//!
//! Percentiles are nearest-rank: p of n sorted values is the value at rank ⌈p·n⌉.

mod analysis;
mod report;
mod robot;
mod table;

use std::net::SocketAddr;
use std::str::FromStr;
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::task::JoinSet;
use tokio_util::sync::CancellationToken;

use crate::link::{Link, LinkConfig, LinkStats};
use crate::protocol::{Registration, ViewCommand};
use crate::sim::server::{self, ServerConfig, ServerError, StepMode};
use crate::sim::{SimConfig, SimError, Simulator};

pub use analysis::{
    Gap, LISTED_EVENTS, LinkCounters, RobotTiming, Stall, Summary, analyse_robot, skews,
};
pub use report::{SimulatorKind, StressReport, TeamTiming, assemble};
use robot::RobotTask;

/// What answers the Measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AgentKind {
    /// A fixed `<Actions LeftMotor="0" RightMotor="0"/>`.
    Trivial,
    /// The real agent (sensor cache + behaviours).
    Full,
}

impl FromStr for AgentKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "trivial" => Ok(AgentKind::Trivial),
            "full" => Ok(AgentKind::Full),
            other => Err(format!("unknown agent {other:?} (trivial or full)")),
        }
    }
}

/// How to run the stress test.
#[derive(Debug, Clone)]
pub struct StressConfig {
    /// Grid positions, one robot each; the first is the reference of the skews.
    pub positions: Vec<u32>,
    /// Cycles to record per robot (from the first Measures with Time ≥ 1).
    pub cycles: u32,
    pub agent: AgentKind,
    /// Every answer is sent this long after its Measures arrived (tokio timer: ~1 ms resolution).
    pub reply_delay: Duration,
    /// Register a View and send Start once every robot is registered.
    pub send_start: bool,
    pub name_prefix: String,
    /// Seed of the full agents (robot k gets seed + k).
    pub seed: u64,
    /// A robot that hears nothing for this long stops with an error.
    pub silence: Duration,
    pub link: LinkConfig,
}

impl Default for StressConfig {
    fn default() -> Self {
        StressConfig {
            positions: (1..=5).collect(),
            cycles: 500,
            agent: AgentKind::Trivial,
            reply_delay: Duration::ZERO,
            send_start: false,
            name_prefix: "stress".into(),
            seed: 1,
            silence: Duration::from_millis(2000),
            link: LinkConfig::default(),
        }
    }
}

/// Why a stress run could not happen at all (a single robot's failure is in its report).
#[derive(Debug, thiserror::Error)]
pub enum StressError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Server(#[from] ServerError),
    #[error("no robot to run")]
    NoRobots,
}

/// One received Measures of one robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    pub time: u32,
    /// Right after the receive returned.
    pub received: Instant,
    /// Right after the answer's send returned; `None` if it was never sent.
    pub sent: Option<Instant>,
}

/// What one robot task brings back.
#[derive(Debug, Clone)]
pub struct RobotRecord {
    pub pos: u32,
    pub name: String,
    pub samples: Vec<Sample>,
    pub actions_sent: u64,
    /// CycleTime of the Reply.
    pub cycle_time_ms: Option<u32>,
    pub link: LinkStats,
    pub error: Option<String>,
}

/// Run the stress test against the simulator whose reception socket is `simulator`.
/// Returns the robots' records in the order of `config.positions`.
pub async fn run_robots(
    simulator: SocketAddr,
    config: &StressConfig,
    stop: CancellationToken,
) -> Vec<RobotRecord> {
    let (registered_tx, registered) = tokio::sync::mpsc::unbounded_channel();
    let mut tasks = JoinSet::new();
    for &pos in &config.positions {
        let task = RobotTask {
            pos,
            name: format!("{}{}", config.name_prefix, pos),
            config: config.clone(),
            stop: stop.clone(),
            registered: registered_tx.clone(),
        };
        tasks.spawn(task.run(simulator));
    }
    drop(registered_tx);
    // Kept registered until the end: a viewer that vanishes is harmless, but keep it tidy.
    let _viewer = if config.send_start {
        start_when_registered(simulator, config, registered).await
    } else {
        None
    };
    let mut records = Vec::with_capacity(config.positions.len());
    while let Some(joined) = tasks.join_next().await {
        match joined {
            Ok(record) => records.push(record),
            Err(e) => tracing::error!(error = %e, "robot task failed"),
        }
    }
    records.sort_by_key(|r| {
        config
            .positions
            .iter()
            .position(|&p| p == r.pos)
            .unwrap_or(usize::MAX)
    });
    records
}

/// Once every robot's registration is over, and if any succeeded, registers a View and sends
/// Start; the viewer's link, if it registered.
async fn start_when_registered(
    simulator: SocketAddr,
    config: &StressConfig,
    mut registered: tokio::sync::mpsc::UnboundedReceiver<bool>,
) -> Option<Link> {
    let mut answered = 0;
    let mut any = false;
    while answered < config.positions.len() {
        match registered.recv().await {
            Some(ok) => {
                answered += 1;
                any |= ok;
            }
            None => break,
        }
    }
    if !any {
        return None;
    }
    match Link::register(simulator, &Registration::View, &config.link).await {
        Ok(mut link) => {
            if let Err(e) = link.send_view_command(ViewCommand::Start).await {
                tracing::warn!(error = %e, "cannot send Start");
            }
            Some(link)
        }
        Err(e) => {
            tracing::warn!(error = %e, "cannot register the viewer");
            None
        }
    }
}

/// Stress a simulator in another process (the reference's timing, or `ciberrato sim`'s).
pub async fn run_remote(
    simulator: SocketAddr,
    config: &StressConfig,
    stop: CancellationToken,
) -> Result<StressReport, StressError> {
    if config.positions.is_empty() {
        return Err(StressError::NoRobots);
    }
    let started = Instant::now();
    let records = run_robots(simulator, config, stop).await;
    Ok(assemble(
        &records,
        SimulatorKind::Remote,
        config,
        |_| None,
        started.elapsed(),
    ))
}

/// Stress the embedded simulator, in-process on 127.0.0.1 port 0. The run is made untimed
/// (SimTime 0) so that it lasts as many cycles as asked; it starts by itself when every robot
/// is registered, unless `config.send_start`.
pub async fn run_embedded(
    mut sim_config: SimConfig,
    mode: StepMode,
    config: &StressConfig,
    stop: CancellationToken,
) -> Result<StressReport, StressError> {
    if config.positions.is_empty() {
        return Err(StressError::NoRobots);
    }
    sim_config.params.sim_time = 0;
    let cycle = Duration::from_millis(u64::from(sim_config.params.cycle_time.max(1)));
    let sim = Simulator::new(sim_config)?;
    let handle = server::spawn(
        sim,
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            mode,
            cycle,
            autostart: (!config.send_start).then_some(config.positions.len()),
            ..ServerConfig::default()
        },
    )
    .await?;
    let started = Instant::now();
    let records = run_robots(handle.addr(), config, stop.clone()).await;
    let wall = started.elapsed();
    // Answers still in flight are counted once the server has stepped twice more.
    let mut steps = handle.watch();
    for _ in 0..2 {
        tokio::select! {
            changed = steps.changed() => if changed.is_err() { break },
            _ = stop.cancelled() => break,
        }
    }
    let counters = handle.counters();
    let simulator = match mode {
        StepMode::RealTime => SimulatorKind::Realtime,
        StepMode::Lockstep => SimulatorKind::Lockstep,
    };
    let mut report = assemble(
        &records,
        simulator,
        config,
        |pos| Some(counters.late_actions_of(pos)),
        wall,
    );
    let server_steps = counters.steps.load(std::sync::atomic::Ordering::Relaxed);
    report.server_steps = Some(server_steps);
    report.server_steps_per_s = Some(server_steps as f64 / wall.as_secs_f64().max(1e-9));
    handle.shutdown().await?;
    Ok(report)
}
