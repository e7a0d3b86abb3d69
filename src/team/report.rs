//! The final report of a team run: a table for people, JSON for scripts.
//!
//! JSON schema (`--json FILE`):
//! ```text
//! { "end_reason": "all_finished" | "sim_time" | "interrupted" | "simulator_vanished" | "no_robot",
//!   "sim_time": u32,            // SimTime from the Reply (0: untimed or never registered)
//!   "cycles": u32,              // the Time at which the last robot ended (finished, timed out, lost)
//!   "robots": [ { "pos": u32, "name": str,
//!                 "status": "finished" | "timed_out" | "lost" | "refused" | "running",
//!                 "reached_target": bool, "arrival_cycle": u32 | null,
//!                 "score": i64 | null, "collisions": u32,
//!                 "behaviours": { "<behaviour>": share of cycles in [0,1], ... },
//!                 "error": str | null } ] }
//! ```

use std::fmt::Write as _;

use serde::Serialize;

use crate::link::LinkStats;

/// Where a robot ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotStatus {
    /// Waiting for the Reply to its registration.
    Registering,
    Running,
    /// Signalled the end (EndLed) after reaching its target.
    Finished,
    /// Still running when Time reached SimTime.
    TimedOut,
    /// Its simulator went silent past the time-out, or the network failed.
    Lost,
    Refused,
}

impl RobotStatus {
    /// Whether the robot has nothing more to do in this run.
    pub fn is_final(self) -> bool {
        !matches!(self, RobotStatus::Registering | RobotStatus::Running)
    }

    pub fn label(self) -> &'static str {
        match self {
            RobotStatus::Registering => "registering",
            RobotStatus::Running => "running",
            RobotStatus::Finished => "finished",
            RobotStatus::TimedOut => "running at time-out",
            RobotStatus::Lost => "lost",
            RobotStatus::Refused => "refused",
        }
    }
}

/// Why the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    AllFinished,
    SimTime,
    Interrupted,
    SimulatorVanished,
    NoRobot,
}

/// One robot's line of the report.
#[derive(Debug, Clone, Serialize)]
pub struct RobotReport {
    pub pos: u32,
    pub name: String,
    pub status: RobotStatus,
    pub reached_target: bool,
    pub arrival_cycle: Option<u32>,
    pub score: Option<i64>,
    pub collisions: u32,
    /// Share of the decided cycles each behaviour acted, in priority order.
    #[serde(serialize_with = "shares_as_map")]
    pub behaviours: Vec<(&'static str, u64)>,
    pub error: Option<String>,
    #[serde(skip)]
    pub cycles: u32,
    #[serde(skip)]
    pub sim_time: u32,
    #[serde(skip)]
    pub collisions_seen: u32,
    #[serde(skip)]
    pub link: LinkStats,
}

fn shares_as_map<S: serde::Serializer>(
    counts: &[(&'static str, u64)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let total: u64 = counts.iter().map(|(_, n)| n).sum();
    let mut map = serializer.serialize_map(Some(counts.len()))?;
    for (name, n) in counts {
        let share = if total == 0 {
            0.0
        } else {
            *n as f64 / total as f64
        };
        map.serialize_entry(name, &((share * 1000.0).round() / 1000.0))?;
    }
    map.end()
}

impl RobotReport {
    pub fn new(pos: u32, name: &str) -> Self {
        RobotReport {
            pos,
            name: name.to_string(),
            status: RobotStatus::Registering,
            reached_target: false,
            arrival_cycle: None,
            score: None,
            collisions: 0,
            behaviours: Vec::new(),
            error: None,
            cycles: 0,
            sim_time: 0,
            collisions_seen: 0,
            link: LinkStats::default(),
        }
    }
}

/// The whole run.
#[derive(Debug, Clone, Serialize)]
pub struct TeamReport {
    pub end_reason: EndReason,
    pub sim_time: u32,
    pub cycles: u32,
    pub robots: Vec<RobotReport>,
    /// Why the View used for Start or scores failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub view_error: Option<String>,
}

impl TeamReport {
    /// Whether the run completed: nobody refused or lost and the simulator stayed.
    pub fn completed(&self) -> bool {
        !self.robots.is_empty()
            && self
                .robots
                .iter()
                .all(|r| !matches!(r.status, RobotStatus::Lost | RobotStatus::Refused))
            && !matches!(
                self.end_reason,
                EndReason::SimulatorVanished | EndReason::NoRobot
            )
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// The table shown at the end of a run.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:>3}  {:<14} {:<20} {:>7} {:>7} {:>5}  behaviours",
            "pos", "name", "status", "arrival", "score", "coll"
        );
        for r in &self.robots {
            let arrival = r.arrival_cycle.map_or("-".into(), |c| c.to_string());
            let score = r.score.map_or("-".into(), |s| s.to_string());
            let total: u64 = r.behaviours.iter().map(|(_, n)| n).sum();
            let shares: Vec<String> = r
                .behaviours
                .iter()
                .filter(|(_, n)| *n > 0)
                .map(|(name, n)| format!("{name} {:.0}%", 100.0 * *n as f64 / total.max(1) as f64))
                .collect();
            let _ = writeln!(
                out,
                "{:>3}  {:<14} {:<20} {:>7} {:>7} {:>5}  {}",
                r.pos,
                r.name,
                r.status.label(),
                arrival,
                score,
                r.collisions,
                shares.join(", ")
            );
            if let Some(e) = &r.error {
                let _ = writeln!(out, "     {e}");
            }
        }
        let reached = self.robots.iter().filter(|r| r.reached_target).count();
        let _ = writeln!(
            out,
            "end: {:?} at cycle {} of {}; {} of {} robots reached the beacon",
            self.end_reason,
            self.cycles,
            self.sim_time,
            reached,
            self.robots.len()
        );
        out
    }
}

/// Put the robots' reports together and say why the run ended.
pub fn assemble(
    mut robots: Vec<RobotReport>,
    interrupted: bool,
    view_error: Option<String>,
) -> TeamReport {
    for r in &mut robots {
        r.reached_target = r.arrival_cycle.is_some();
    }
    let sim_time = robots.iter().map(|r| r.sim_time).max().unwrap_or(0);
    let cycles = robots.iter().map(|r| r.cycles).max().unwrap_or(0);
    let registered: Vec<&RobotReport> = robots
        .iter()
        .filter(|r| r.status != RobotStatus::Refused)
        .collect();
    let end_reason = if interrupted {
        EndReason::Interrupted
    } else if registered.is_empty() {
        EndReason::NoRobot
    } else if registered.iter().all(|r| r.status == RobotStatus::Lost) {
        EndReason::SimulatorVanished
    } else if registered.iter().any(|r| r.status == RobotStatus::TimedOut) {
        EndReason::SimTime
    } else {
        EndReason::AllFinished
    };
    TeamReport {
        end_reason,
        sim_time,
        cycles,
        robots,
        view_error,
    }
}
