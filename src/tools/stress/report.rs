//! The stress report: every robot's timing, the team's, and what the simulator said.

use std::time::Duration;

use serde::Serialize;

use super::analysis::{
    RobotTiming, Summary, analyse_robot, first_receipts, reactions, since, skews, stall_threshold,
};
use super::{AgentKind, RobotRecord, Sample, StressConfig};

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

/// The team's samples gathered robot by robot, before they are summed up.
#[derive(Default)]
struct TeamSamples {
    periods: Vec<f64>,
    reactions: Vec<f64>,
    /// Skews of every robot but the first.
    skews: Vec<f64>,
    /// Time → how many robots saw a stall end with it (every stall, not only the listed ones).
    stalled: Vec<(u32, usize)>,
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
    let mut team = TeamSamples::default();
    let mut robots = Vec::with_capacity(records.len());
    for (index, record) in records.iter().enumerate() {
        let mut timing = robot_timing(index == 0, record, reference, cycle, &mut team);
        timing.late_reported = late_reported(record.pos);
        timing.actions_sent = record.actions_sent;
        timing.link = record.link.into();
        timing.error = record.error.clone();
        robots.push(timing);
    }
    // Robots that recorded anything (a refused robot sees no stall).
    let measuring = records.iter().filter(|r| !r.samples.is_empty()).count();
    let team = team_timing(&robots, team, measuring);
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

/// One robot's timing with its skews against the `reference` robot's samples; its periods,
/// stalls, reactions and (unless it is the reference) skews join the team's.
fn robot_timing(
    is_reference: bool,
    record: &RobotRecord,
    reference: &[Sample],
    cycle: Duration,
    team: &mut TeamSamples,
) -> RobotTiming {
    let mut timing = analyse_robot(record.pos, &record.name, &record.samples, cycle);
    if is_reference {
        timing.skew_us = Summary::of(&mut skews(reference, reference));
    } else {
        let mut s = skews(reference, &record.samples);
        team.skews.extend_from_slice(&s);
        timing.skew_us = Summary::of(&mut s);
    }
    let firsts = first_receipts(&record.samples);
    for w in firsts.windows(2) {
        let period = since(w[1].1, w[0].1);
        team.periods.push(period);
        if period > stall_threshold(cycle) {
            match team.stalled.iter_mut().find(|(t, _)| *t == w[1].0) {
                Some((_, n)) => *n += 1,
                None => team.stalled.push((w[1].0, 1)),
            }
        }
    }
    team.reactions.extend(reactions(&record.samples));
    timing
}

/// The team's timing from the robots' and their samples taken together; `measuring` robots
/// recorded anything.
fn team_timing(robots: &[RobotTiming], mut team: TeamSamples, measuring: usize) -> TeamTiming {
    let late: Vec<u64> = robots.iter().filter_map(|r| r.late_reported).collect();
    TeamTiming {
        robots: robots.len(),
        gaps: robots.iter().map(|r| r.gaps).sum(),
        repeated: robots.iter().map(|r| r.repeated).sum(),
        out_of_order: robots.iter().map(|r| r.out_of_order).sum(),
        period_us: Summary::of(&mut team.periods),
        reaction_us: Summary::of(&mut team.reactions),
        skew_us: Summary::of(&mut team.skews),
        missed_deadlines: robots.iter().map(|r| r.missed_deadlines).sum(),
        late_reported: (!late.is_empty()).then(|| late.iter().sum()),
        actions_sent: robots.iter().map(|r| r.actions_sent).sum(),
        stalls: robots.iter().map(|r| r.stalls).sum(),
        stalled_cycles: team.stalled.len() as u32,
        stalled_cycles_all: team.stalled.iter().filter(|(_, n)| *n == measuring).count() as u32,
        steps_per_s: robots.first().and_then(|r| r.steps_per_s),
    }
}
