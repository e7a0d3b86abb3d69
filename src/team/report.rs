//! The final report of a team run: a table for people, JSON for scripts.
//!
//! Every figure says what the simulator scored (spec §7.1), and where it was learnt: the
//! embedded simulator itself, the View stream (`--start` registers one), the robot's Score
//! sensor, or only what the robot observed (its ground sensor with the LED echo, its GPS). A
//! figure nothing observed is `null`, never a guess.
//!
//! JSON schema (`--json FILE`):
//! ```text
//! { "end_reason": "all_finished" | "sim_time" | "interrupted" | "simulator_vanished" | "no_robot",
//!   "sim_time": u32,            // SimTime from the Reply (0: untimed or never registered)
//!   "cycles": u32,              // the Time at which the last robot ended (finished, timed out, lost)
//!   "robots": [ { "pos": u32, "name": str,
//!                 "status": "finished" | "timed_out" | "lost" | "refused" | "running",
//!                 "visited_mask": str | null,   // as VisitedMask: one 0/1 per target, target 0 first
//!                 "reached_beacon": bool,       // target 0 visited
//!                 "reached_target": bool,       // the same, under its old name (until 0.3)
//!                 "arrival_cycle": u32 | null,  // the cycle target 0's visit was seen
//!                 "returned": bool | null,      // the simulator accepted the return
//!                 "home": bool | null,          // ended within 0.5 of its start
//!                 "home_distance": f64 | null,
//!                 "mission_complete": bool | null,   // all three
//!                 "score": i64 | null, "collisions": u32,
//!                 "sources": { "visits": Source, "returned": Source, "home": Source,
//!                              "score": Source },
//!                 "behaviours": { "<behaviour>": share of cycles in [0,1], ... },
//!                 "error": str | null } ] }
//! Source = "embedded" | "view" | "score_sensor" | "robot" | "gps" | "none"
//! ```

use std::fmt::Write as _;

use serde::Serialize;

use crate::link::LinkStats;
use crate::sim::engine::HOME_TOLERANCE;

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

/// Where a figure of the report was learnt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The embedded simulator's own state.
    Embedded,
    /// The reference simulator's View stream.
    View,
    /// The robot's Score sensor.
    ScoreSensor,
    /// The robot's own readings: the ground sensor with the LED echo.
    Robot,
    /// The robot's GPS.
    Gps,
    /// Nothing observed it.
    #[default]
    None,
}

/// Where each figure came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Sources {
    pub visits: Source,
    pub returned: Source,
    pub home: Source,
    pub score: Source,
}

/// One robot's line of the report.
#[derive(Debug, Clone, Serialize)]
pub struct RobotReport {
    pub pos: u32,
    pub name: String,
    pub status: RobotStatus,
    pub visited_mask: Option<String>,
    pub reached_beacon: bool,
    /// `reached_beacon` under its old name, kept for one release.
    pub reached_target: bool,
    pub arrival_cycle: Option<u32>,
    pub returned: Option<bool>,
    pub home: Option<bool>,
    pub home_distance: Option<f64>,
    pub mission_complete: Option<bool>,
    pub score: Option<i64>,
    pub collisions: u32,
    pub sources: Sources,
    /// Texts heard that were no team-mate's word (another team, another client, garbage).
    pub words_ignored: u64,
    /// Share of the decided cycles each behaviour acted, in priority order.
    #[serde(serialize_with = "shares_as_map")]
    pub behaviours: Vec<(&'static str, u64)>,
    pub error: Option<String>,
    /// The challenge files it wrote (course challenges only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<std::path::PathBuf>,
    #[serde(skip)]
    pub cycles: u32,
    #[serde(skip)]
    pub sim_time: u32,
    #[serde(skip)]
    pub collisions_seen: u32,
    #[serde(skip)]
    pub link: LinkStats,
    /// The agent's position estimate (relative to its start) of every running cycle, when the
    /// team was asked to record it.
    #[serde(skip)]
    pub estimated_path: Vec<(f64, f64)>,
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
    /// The visits as `source` saw them (target 0 first).
    pub fn set_visits(&mut self, mask: &str, source: Source) {
        self.visited_mask = Some(mask.to_string());
        self.reached_beacon = mask.starts_with('1');
        self.sources.visits = source;
    }

    pub fn set_returned(&mut self, returned: bool, source: Source) {
        self.returned = Some(returned);
        self.sources.returned = source;
    }

    /// The final distance to its start as `source` measured it.
    pub fn set_home_distance(&mut self, distance: f64, source: Source) {
        self.home_distance = Some((distance * 1e4).round() / 1e4);
        self.home = Some(distance <= HOME_TOLERANCE);
        self.sources.home = source;
    }

    pub fn set_score(&mut self, score: i64, collisions: u32, source: Source) {
        self.score = Some(score);
        self.collisions = collisions;
        self.sources.score = source;
    }

    /// The mission is complete when every target is visited (as far as the source's mask
    /// tells: a robot's own mask holds only the targets it knows of), the return was accepted and
    /// it is home; unknown while any of those is.
    fn judge_mission(&mut self) {
        self.reached_target = self.reached_beacon;
        let visited_all = self
            .visited_mask
            .as_ref()
            .map(|m| !m.is_empty() && m.bytes().all(|b| b == b'1'));
        self.mission_complete = match (visited_all, self.returned, self.home) {
            (Some(false), _, _) | (_, Some(false), _) | (_, _, Some(false)) => Some(false),
            (Some(true), Some(true), Some(true)) => Some(true),
            _ => None,
        };
    }

    pub fn new(pos: u32, name: &str) -> Self {
        RobotReport {
            pos,
            name: name.to_string(),
            status: RobotStatus::Registering,
            visited_mask: None,
            reached_beacon: false,
            reached_target: false,
            arrival_cycle: None,
            returned: None,
            home: None,
            home_distance: None,
            mission_complete: None,
            score: None,
            collisions: 0,
            sources: Sources::default(),
            words_ignored: 0,
            behaviours: Vec::new(),
            error: None,
            files: Vec::new(),
            cycles: 0,
            sim_time: 0,
            collisions_seen: 0,
            link: LinkStats::default(),
            estimated_path: Vec::new(),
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

    /// The table shown at the end of a competition run: a line per robot, then the end and
    /// what the robots scored of the mission.
    pub fn table(&self) -> String {
        let mut out = self.rows();
        let _ = write!(out, "{}", self.end_line());
        let reached = self.robots.iter().filter(|r| r.reached_beacon).count();
        let complete = self
            .robots
            .iter()
            .filter(|r| r.mission_complete == Some(true))
            .count();
        let unknown = self
            .robots
            .iter()
            .filter(|r| r.status != RobotStatus::Refused && r.mission_complete.is_none())
            .count();
        let _ = write!(
            out,
            "; {} of {} robots reached the beacon, {} completed the mission",
            reached,
            self.robots.len(),
            complete,
        );
        if unknown > 0 {
            let _ = write!(out, " ({unknown} not observed)");
        }
        let _ = writeln!(out);
        out
    }

    /// The table of a course challenge: the robots and the end; the challenge's own figures
    /// follow it (`tools::challenge::summary`), a beacon and a mission mean nothing there.
    pub fn challenge_table(&self) -> String {
        let mut out = self.rows();
        let _ = writeln!(out, "{}", self.end_line());
        out
    }

    fn end_line(&self) -> String {
        format!(
            "end: {:?} at cycle {} of {}",
            self.end_reason, self.cycles, self.sim_time
        )
    }

    /// The header and a line per robot.
    fn rows(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:>3}  {:<14} {:<20} {:>7} {:>4} {:>4} {:>7} {:>7} {:>7} {:>5}  behaviours",
            "pos",
            "name",
            "status",
            "visited",
            "ret",
            "home",
            "mission",
            "arrival",
            "score",
            "coll"
        );
        let yes_no = |v: Option<bool>| match v {
            Some(true) => "yes",
            Some(false) => "no",
            None => "?",
        };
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
                "{:>3}  {:<14} {:<20} {:>7} {:>4} {:>4} {:>7} {:>7} {:>7} {:>5}  {}",
                r.pos,
                r.name,
                r.status.label(),
                r.visited_mask.as_deref().unwrap_or("?"),
                yes_no(r.returned),
                yes_no(r.home),
                yes_no(r.mission_complete),
                arrival,
                score,
                r.collisions,
                shares.join(", ")
            );
            if let Some(e) = &r.error {
                let _ = writeln!(out, "     {e}");
            }
        }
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
        r.judge_mission();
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

#[cfg(test)]
mod tests {
    use super::*;

    fn finished(pos: u32, cycles: u32) -> RobotReport {
        let mut r = RobotReport::new(pos, &format!("r{pos}"));
        r.status = RobotStatus::Finished;
        r.cycles = cycles;
        r.sim_time = 5000;
        r
    }

    #[test]
    fn a_challenge_table_ends_without_the_competitions_figures() {
        let report = assemble(vec![finished(1, 2216)], false, None);
        let table = report.challenge_table();
        assert!(
            table.ends_with("end: AllFinished at cycle 2216 of 5000\n"),
            "{table}"
        );
        assert!(!table.contains("beacon"), "{table}");
        let table = report.table();
        assert!(
            table.ends_with(
                "0 of 1 robots reached the beacon, 0 completed the mission (1 not observed)\n"
            ),
            "{table}"
        );
        assert!(
            table.contains("end: AllFinished at cycle 2216 of 5000; "),
            "{table}"
        );
    }
}
