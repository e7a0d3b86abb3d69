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

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::str::FromStr;
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::task::JoinSet;
use tokio_util::sync::CancellationToken;

use crate::agent::{Agent, AgentConfig};
use crate::link::{Link, LinkConfig, LinkError, LinkStats};
use crate::protocol::{Actions, Registration, SimMessage, ViewCommand};
use crate::sensors::{Freshness, SensorCache};
use crate::sim::server::{self, ServerConfig, ServerError, StepMode};
use crate::sim::{SimConfig, SimError, Simulator};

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

/// Statistics of a set of values (microseconds unless said otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    pub count: usize,
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
    pub min: f64,
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

impl Summary {
    /// Sorts `values` in place; `None` when empty.
    pub fn of(values: &mut [f64]) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        Some(Summary {
            count: n,
            mean,
            std: variance.sqrt(),
            min: values[0],
            p50: percentile(values, 0.50),
            p99: percentile(values, 0.99),
            max: values[n - 1],
        })
    }
}

/// Nearest-rank percentile of sorted, non-empty values.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let rank = (p * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Cycles never received: `missing` Times right after `after`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Gap {
    pub after: u32,
    pub missing: u32,
}

/// A period over 3 × CycleTime, ending with the Measures of `time`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stall {
    pub time: u32,
    pub period_us: f64,
}

/// At most this many gaps and stalls are listed one by one (all are counted).
pub const LISTED_EVENTS: usize = 16;

/// The timing of one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotTiming {
    pub pos: u32,
    pub name: String,
    /// Measures datagrams recorded (repeats included).
    pub measures: usize,
    /// Distinct Times received.
    pub cycles: usize,
    pub first_time: Option<u32>,
    pub last_time: Option<u32>,
    /// Cycles never received between the first and the last Time.
    pub gaps: u32,
    pub gap_list: Vec<Gap>,
    /// Measures with the same Time as the one before.
    pub repeated: u32,
    /// Measures with a Time older than the one before.
    pub out_of_order: u32,
    /// Between first receipts of consecutive distinct Times (µs).
    pub period_us: Option<Summary>,
    /// Measures received → Actions sent (µs).
    pub reaction_us: Option<Summary>,
    /// This robot's receipt of Time t minus the first robot's (µs).
    pub skew_us: Option<Summary>,
    /// Answers sent after this robot's next Measures had already arrived.
    pub missed_deadlines: u32,
    /// Answers the embedded simulator saw arrive after the step they were meant for
    /// (over the whole run, Time 0 included); `None` against another simulator.
    pub late_reported: Option<u64>,
    /// Actions sent over the whole run (Time 0 included).
    pub actions_sent: u64,
    pub stalls: u32,
    pub stall_list: Vec<Stall>,
    /// Distinct cycles per second between the first and the last receipt.
    pub steps_per_s: Option<f64>,
    pub link: LinkCounters,
    pub error: Option<String>,
}

/// The link's counters, as reported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LinkCounters {
    pub sent: u64,
    pub received: u64,
    pub strangers_ignored: u64,
    pub bad_datagrams: u64,
}

impl From<LinkStats> for LinkCounters {
    fn from(s: LinkStats) -> Self {
        LinkCounters {
            sent: s.sent,
            received: s.received,
            strangers_ignored: s.strangers_ignored,
            bad_datagrams: s.bad_datagrams,
        }
    }
}

/// The whole team's timing: every robot's samples taken together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamTiming {
    pub robots: usize,
    pub gaps: u32,
    pub repeated: u32,
    pub out_of_order: u32,
    pub period_us: Option<Summary>,
    pub reaction_us: Option<Summary>,
    /// Skews of every robot but the first.
    pub skew_us: Option<Summary>,
    pub missed_deadlines: u32,
    pub late_reported: Option<u64>,
    pub actions_sent: u64,
    /// Robot stalls, summed.
    pub stalls: u32,
    /// Distinct Times at which at least one robot stalled.
    pub stalled_cycles: u32,
    /// Distinct Times at which every robot that recorded anything stalled.
    pub stalled_cycles_all: u32,
    /// The first robot's distinct cycles per second.
    pub steps_per_s: Option<f64>,
}

/// How the simulator under test keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SimulatorKind {
    /// Another process (the reference, or `ciberrato sim`), at `--host`.
    Remote,
    /// The embedded simulator in real time.
    Realtime,
    /// The embedded simulator in lockstep: throughput, not a period.
    Lockstep,
}

/// Everything a stress run found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StressReport {
    pub simulator: SimulatorKind,
    /// From the first robot's Reply.
    pub cycle_time_ms: Option<u32>,
    pub cycles_asked: u32,
    pub agent: AgentKind,
    pub reply_delay_us: u64,
    /// Steps the embedded simulator ran, and per wall second.
    pub server_steps: Option<u64>,
    pub server_steps_per_s: Option<f64>,
    pub wall_s: f64,
    pub robots: Vec<RobotTiming>,
    pub team: TeamTiming,
}

fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

fn since(later: Instant, earlier: Instant) -> f64 {
    micros(later.saturating_duration_since(earlier))
        - micros(earlier.saturating_duration_since(later))
}

/// First receipt of each distinct Time, in Time order.
fn first_receipts(samples: &[Sample]) -> Vec<(u32, Instant)> {
    let mut firsts: Vec<(u32, Instant)> = samples.iter().map(|s| (s.time, s.received)).collect();
    firsts.sort_by_key(|&(time, received)| (time, received));
    firsts.dedup_by_key(|&mut (time, _)| time);
    firsts
}

/// One robot's timing from its samples alone (no skew, no simulator report).
pub fn analyse_robot(pos: u32, name: &str, samples: &[Sample], cycle: Duration) -> RobotTiming {
    let mut gaps = 0;
    let mut gap_list = Vec::new();
    let mut repeated = 0;
    let mut out_of_order = 0;
    let mut periods = Vec::with_capacity(samples.len());
    let mut stalls = 0;
    let mut stall_list = Vec::new();
    let mut cycles = 0;
    let mut latest: Option<(u32, Instant)> = None;
    for s in samples {
        match latest {
            Some((time, _)) if s.time == time => repeated += 1,
            Some((time, _)) if s.time < time => out_of_order += 1,
            Some((time, at)) => {
                if s.time > time + 1 {
                    let missing = s.time - time - 1;
                    gaps += missing;
                    if gap_list.len() < LISTED_EVENTS {
                        gap_list.push(Gap {
                            after: time,
                            missing,
                        });
                    }
                }
                let period = since(s.received, at);
                if period > 3.0 * micros(cycle) {
                    stalls += 1;
                    if stall_list.len() < LISTED_EVENTS {
                        stall_list.push(Stall {
                            time: s.time,
                            period_us: period,
                        });
                    }
                }
                periods.push(period);
                cycles += 1;
                latest = Some((s.time, s.received));
            }
            None => {
                cycles += 1;
                latest = Some((s.time, s.received));
            }
        }
    }
    let mut reactions: Vec<f64> = samples
        .iter()
        .filter_map(|s| s.sent.map(|sent| since(sent, s.received)))
        .collect();
    let missed_deadlines = samples
        .windows(2)
        .filter(|w| w[0].sent.is_some_and(|sent| sent > w[1].received))
        .count() as u32;
    let firsts = first_receipts(samples);
    let steps_per_s = match (firsts.first(), firsts.last()) {
        (Some(&(t0, a)), Some(&(t1, b))) if t1 > t0 && b > a => {
            Some(f64::from(t1 - t0) / b.duration_since(a).as_secs_f64())
        }
        _ => None,
    };
    RobotTiming {
        pos,
        name: name.to_string(),
        measures: samples.len(),
        cycles,
        first_time: samples.first().map(|s| s.time),
        last_time: latest.map(|(t, _)| t),
        gaps,
        gap_list,
        repeated,
        out_of_order,
        period_us: Summary::of(&mut periods),
        reaction_us: Summary::of(&mut reactions),
        skew_us: None,
        missed_deadlines,
        late_reported: None,
        actions_sent: 0,
        stalls,
        stall_list,
        steps_per_s,
        link: LinkCounters::default(),
        error: None,
    }
}

/// `other`'s first receipt of each Time minus `reference`'s, for the Times both received (µs).
pub fn skews(reference: &[Sample], other: &[Sample]) -> Vec<f64> {
    let a = first_receipts(reference);
    let b = first_receipts(other);
    let mut out = Vec::with_capacity(a.len().min(b.len()));
    let (mut i, mut j) = (0, 0);
    while let (Some(&(ta, ra)), Some(&(tb, rb))) = (a.get(i), b.get(j)) {
        match ta.cmp(&tb) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                out.push(since(rb, ra));
                i += 1;
                j += 1;
            }
        }
    }
    out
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

/// Robots' records → the report. `late_reported(pos)` is the embedded simulator's count.
pub fn assemble(
    records: &[RobotRecord],
    simulator: SimulatorKind,
    config: &StressConfig,
    late_reported: impl Fn(u32) -> Option<u64>,
    wall: Duration,
) -> StressReport {
    let cycle_time_ms = records.iter().find_map(|r| r.cycle_time_ms);
    let cycle = Duration::from_millis(u64::from(cycle_time_ms.unwrap_or(50)));
    let reference = records.first().map(|r| r.samples.as_slice()).unwrap_or(&[]);
    let mut robots = Vec::with_capacity(records.len());
    let mut team_periods = Vec::new();
    let mut team_reactions = Vec::new();
    let mut team_skews = Vec::new();
    // Time → how many robots saw a stall end with it (every stall, not only the listed ones).
    let mut stalled: Vec<(u32, usize)> = Vec::new();
    let stall_us = 3.0 * micros(cycle);
    for (index, record) in records.iter().enumerate() {
        let mut timing = analyse_robot(record.pos, &record.name, &record.samples, cycle);
        if index > 0 {
            let mut s = skews(reference, &record.samples);
            team_skews.extend_from_slice(&s);
            timing.skew_us = Summary::of(&mut s);
        } else {
            timing.skew_us = Summary::of(&mut skews(reference, reference));
        }
        let firsts = first_receipts(&record.samples);
        for w in firsts.windows(2) {
            let period = since(w[1].1, w[0].1);
            team_periods.push(period);
            if period > stall_us {
                match stalled.iter_mut().find(|(t, _)| *t == w[1].0) {
                    Some((_, n)) => *n += 1,
                    None => stalled.push((w[1].0, 1)),
                }
            }
        }
        team_reactions.extend(
            record
                .samples
                .iter()
                .filter_map(|s| s.sent.map(|sent| since(sent, s.received))),
        );
        timing.late_reported = late_reported(record.pos);
        timing.actions_sent = record.actions_sent;
        timing.link = record.link.into();
        timing.error = record.error.clone();
        robots.push(timing);
    }
    // Robots that recorded anything (a refused robot sees no stall).
    let measuring = records.iter().filter(|r| !r.samples.is_empty()).count();
    let late: Vec<u64> = robots.iter().filter_map(|r| r.late_reported).collect();
    let team = TeamTiming {
        robots: robots.len(),
        gaps: robots.iter().map(|r| r.gaps).sum(),
        repeated: robots.iter().map(|r| r.repeated).sum(),
        out_of_order: robots.iter().map(|r| r.out_of_order).sum(),
        period_us: Summary::of(&mut team_periods),
        reaction_us: Summary::of(&mut team_reactions),
        skew_us: Summary::of(&mut team_skews),
        missed_deadlines: robots.iter().map(|r| r.missed_deadlines).sum(),
        late_reported: (!late.is_empty()).then(|| late.iter().sum()),
        actions_sent: robots.iter().map(|r| r.actions_sent).sum(),
        stalls: robots.iter().map(|r| r.stalls).sum(),
        stalled_cycles: stalled.len() as u32,
        stalled_cycles_all: stalled.iter().filter(|(_, n)| *n == measuring).count() as u32,
        steps_per_s: robots.first().and_then(|r| r.steps_per_s),
    };
    StressReport {
        simulator,
        cycle_time_ms,
        cycles_asked: config.cycles,
        agent: config.agent,
        reply_delay_us: config.reply_delay.as_micros() as u64,
        server_steps: None,
        server_steps_per_s: None,
        wall_s: wall.as_secs_f64(),
        robots,
        team,
    }
}

struct PendingAnswer {
    due: Instant,
    /// Index of the sample it answers, if that Measures was recorded.
    sample: Option<usize>,
    actions: Actions,
}

enum Answerer {
    Trivial(Actions),
    Full(Box<FullAgent>),
}

struct FullAgent {
    agent: Agent,
    cache: SensorCache,
    last: Actions,
}

impl Answerer {
    fn answer(&mut self, measures: &crate::protocol::Measures) -> Actions {
        match self {
            Answerer::Trivial(fixed) => fixed.clone(),
            Answerer::Full(full) => {
                let freshness = full.cache.update(measures);
                // Every Measures gets an answer, so that answers and Measures pair one to one.
                if freshness != Freshness::Stale {
                    full.last = full.agent.decide(&full.cache, freshness);
                }
                full.last.clone()
            }
        }
    }
}

fn zero_motors() -> Actions {
    Actions {
        left_motor: Some(0.0),
        right_motor: Some(0.0),
        ..Actions::default()
    }
}

struct RobotTask {
    pos: u32,
    name: String,
    config: StressConfig,
    stop: CancellationToken,
    registered: tokio::sync::mpsc::UnboundedSender<bool>,
}

impl RobotTask {
    async fn run(self, simulator: SocketAddr) -> RobotRecord {
        let capacity = (self.config.cycles as usize)
            .saturating_mul(2)
            .saturating_add(16);
        let mut record = RobotRecord {
            pos: self.pos,
            name: self.name.clone(),
            samples: Vec::with_capacity(capacity),
            actions_sent: 0,
            cycle_time_ms: None,
            link: LinkStats::default(),
            error: None,
        };
        let agent_config = AgentConfig {
            seed: self.config.seed.wrapping_add(u64::from(self.pos)),
            id: Some(self.pos),
            ..AgentConfig::default()
        };
        let registration = agent_config.registration(self.name.clone(), self.pos);
        let registering = tokio::select! {
            r = Link::register(simulator, &registration, &self.config.link) => r,
            _ = self.stop.cancelled() => Err(LinkError::Unexpected("cancelled before registration")),
        };
        let mut link = match registering {
            Ok(link) => link,
            Err(e) => {
                let _ = self.registered.send(false);
                record.error = Some(e.to_string());
                return record;
            }
        };
        let _ = self.registered.send(true);
        let params = link.parameters().clone();
        record.cycle_time_ms = Some(params.cycle_time);
        let mut answerer = match self.config.agent {
            AgentKind::Trivial => Answerer::Trivial(zero_motors()),
            AgentKind::Full => Answerer::Full(Box::new(FullAgent {
                agent: Agent::new(agent_config, &params),
                cache: SensorCache::new(),
                last: zero_motors(),
            })),
        };
        let delay = self.config.reply_delay;
        let mut pending: VecDeque<PendingAnswer> = VecDeque::with_capacity(capacity.min(4096));
        let mut first_time: Option<u32> = None;
        let mut done = false;
        while !done {
            let next_due = pending.front().map(|p| p.due);
            enum Event {
                Received(Result<SimMessage, LinkError>, Instant),
                Due,
                Stop,
            }
            let event = tokio::select! {
                biased;
                _ = self.stop.cancelled() => Event::Stop,
                r = link.recv(self.config.silence), if !done => {
                    let at = Instant::now();
                    Event::Received(r, at)
                }
                _ = tokio::time::sleep_until(tokio::time::Instant::from_std(next_due.unwrap_or_else(Instant::now))), if next_due.is_some() => Event::Due,
            };
            match event {
                Event::Stop => break,
                Event::Due => {
                    let Some(answer) = pending.pop_front() else {
                        continue;
                    };
                    if let Err(e) = link.send_actions(&answer.actions).await {
                        record.error = Some(e.to_string());
                        break;
                    }
                    let sent = Instant::now();
                    record.actions_sent += 1;
                    if let Some(sample) = answer.sample.and_then(|i| record.samples.get_mut(i)) {
                        sample.sent = Some(sent);
                    }
                }
                Event::Received(Ok(SimMessage::Measures(measures)), received) => {
                    let time = measures.time;
                    let recording = first_time.is_some() || time >= 1;
                    let mut sample = None;
                    if recording {
                        let first = *first_time.get_or_insert(time);
                        if record.samples.len() < capacity {
                            sample = Some(record.samples.len());
                            record.samples.push(Sample {
                                time,
                                received,
                                sent: None,
                            });
                        }
                        let enough =
                            time >= first.saturating_add(self.config.cycles.saturating_sub(1));
                        let frozen = params.sim_time > 0 && time >= params.sim_time;
                        done = enough || frozen || record.samples.len() >= capacity;
                    }
                    let actions = answerer.answer(&measures);
                    if delay.is_zero() {
                        if let Err(e) = link.send_actions(&actions).await {
                            record.error = Some(e.to_string());
                            break;
                        }
                        let sent = Instant::now();
                        record.actions_sent += 1;
                        if let Some(s) = sample.and_then(|i| record.samples.get_mut(i)) {
                            s.sent = Some(sent);
                        }
                    } else if !done {
                        pending.push_back(PendingAnswer {
                            due: received + delay,
                            sample,
                            actions,
                        });
                    }
                }
                Event::Received(Ok(_), _) => {}
                Event::Received(Err(LinkError::BadDatagram(_)), _) => {}
                Event::Received(Err(e), _) => {
                    record.error = Some(e.to_string());
                    break;
                }
            }
            // The last answers of a delayed run are dropped, not waited for.
        }
        record.link = link.stats();
        record
    }
}

/// Run the stress test against the simulator whose reception socket is `simulator`.
/// Returns the robots' records in the order of `config.positions`.
pub async fn run_robots(
    simulator: SocketAddr,
    config: &StressConfig,
    stop: CancellationToken,
) -> Vec<RobotRecord> {
    let (registered_tx, mut registered) = tokio::sync::mpsc::unbounded_channel();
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
    let mut _viewer = None;
    if config.send_start {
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
        if any {
            match Link::register(simulator, &Registration::View, &config.link).await {
                Ok(mut link) => {
                    if let Err(e) = link.send_view_command(ViewCommand::Start).await {
                        tracing::warn!(error = %e, "cannot send Start");
                    }
                    _viewer = Some(link);
                }
                Err(e) => tracing::warn!(error = %e, "cannot register the viewer"),
            }
        }
    }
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

fn ms(summary: &Option<Summary>, f: impl Fn(&Summary) -> f64) -> String {
    summary
        .as_ref()
        .map(|s| format!("{:.3}", f(s) / 1000.0))
        .unwrap_or_else(|| "-".into())
}

fn us(summary: &Option<Summary>, f: impl Fn(&Summary) -> f64) -> String {
    summary
        .as_ref()
        .map(|s| format!("{:.0}", f(s)))
        .unwrap_or_else(|| "-".into())
}

impl StressReport {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// A readable table: one line per robot and one for the team.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let cycle = self
            .cycle_time_ms
            .map(|c| format!("{c} ms"))
            .unwrap_or_else(|| "?".into());
        let _ = writeln!(
            out,
            "stress: {:?} simulator, CycleTime {cycle}, {} robots, {} cycles asked, agent {:?}, reply delay {} µs, {:.2} s",
            self.simulator,
            self.robots.len(),
            self.cycles_asked,
            self.agent,
            self.reply_delay_us,
            self.wall_s
        );
        let lockstep = self.simulator == SimulatorKind::Lockstep;
        let _ = writeln!(
            out,
            "{:<6} {:>6} {:>5} {:>4} {}  {:>20}  {:>17} {:>6} {:>6} {:>6}",
            "robot",
            "cycles",
            "gaps",
            "rep",
            if lockstep {
                format!("{:>41}", "throughput (steps/s)")
            } else {
                format!("{:>41}", "period ms: mean std p50 p99 max")
            },
            "reaction µs: p50 p99 max",
            "skew µs: p50 max",
            "missed",
            "late",
            "stalls"
        );
        let line = |out: &mut String,
                    label: &str,
                    cycles: String,
                    gaps: u32,
                    repeated: u32,
                    period: &Option<Summary>,
                    steps_per_s: Option<f64>,
                    reaction: &Option<Summary>,
                    skew: &Option<Summary>,
                    missed: u32,
                    late: Option<u64>,
                    stalls: u32| {
            let timing = if lockstep {
                format!(
                    "{:>41}",
                    steps_per_s
                        .map(|s| format!("{s:.0}"))
                        .unwrap_or_else(|| "-".into())
                )
            } else {
                format!(
                    "{:>7} {:>7} {:>7} {:>8} {:>8}",
                    ms(period, |s| s.mean),
                    ms(period, |s| s.std),
                    ms(period, |s| s.p50),
                    ms(period, |s| s.p99),
                    ms(period, |s| s.max)
                )
            };
            let _ = writeln!(
                out,
                "{:<6} {:>6} {:>5} {:>4} {}  {:>6} {:>6} {:>6}  {:>8} {:>8} {:>6} {:>6} {:>6}",
                label,
                cycles,
                gaps,
                repeated,
                timing,
                us(reaction, |s| s.p50),
                us(reaction, |s| s.p99),
                us(reaction, |s| s.max),
                us(skew, |s| s.p50),
                us(skew, |s| s.max),
                missed,
                late.map(|l| l.to_string()).unwrap_or_else(|| "-".into()),
                stalls
            );
        };
        for r in &self.robots {
            line(
                &mut out,
                &r.pos.to_string(),
                r.cycles.to_string(),
                r.gaps,
                r.repeated,
                &r.period_us,
                r.steps_per_s,
                &r.reaction_us,
                &r.skew_us,
                r.missed_deadlines,
                r.late_reported,
                r.stalls,
            );
        }
        let t = &self.team;
        line(
            &mut out,
            "team",
            self.robots
                .iter()
                .map(|r| r.cycles)
                .sum::<usize>()
                .to_string(),
            t.gaps,
            t.repeated,
            &t.period_us,
            t.steps_per_s,
            &t.reaction_us,
            &t.skew_us,
            t.missed_deadlines,
            t.late_reported,
            t.stalls,
        );
        if t.stalls > 0 {
            let _ = writeln!(
                out,
                "stalls (> 3 × CycleTime): {} cycles, {} of them seen by every robot",
                t.stalled_cycles, t.stalled_cycles_all
            );
        }
        if let (Some(steps), Some(rate)) = (self.server_steps, self.server_steps_per_s) {
            let _ = writeln!(out, "server: {steps} steps, {rate:.0} steps/s over the run");
        }
        for r in &self.robots {
            if let Some(e) = &r.error {
                let _ = writeln!(out, "robot {}: {e}", r.pos);
            }
        }
        out
    }
}
