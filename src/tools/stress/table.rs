//! The stress report as JSON and as a readable table.

use std::fmt::Write;

use super::analysis::{RobotTiming, Summary};
use super::report::{SimulatorKind, StressReport, TeamTiming};

/// `f` of a summary in milliseconds (3 decimals), or `-`.
fn ms(summary: &Option<Summary>, f: impl Fn(&Summary) -> f64) -> String {
    summary
        .as_ref()
        .map(|s| format!("{:.3}", f(s) / 1000.0))
        .unwrap_or_else(|| "-".into())
}

/// `f` of a summary in whole microseconds, or `-`.
fn us(summary: &Option<Summary>, f: impl Fn(&Summary) -> f64) -> String {
    summary
        .as_ref()
        .map(|s| format!("{:.0}", f(s)))
        .unwrap_or_else(|| "-".into())
}

/// One line of the table: a robot's figures or the team's.
struct Row<'a> {
    label: String,
    cycles: String,
    gaps: u32,
    repeated: u32,
    period: &'a Option<Summary>,
    steps_per_s: Option<f64>,
    reaction: &'a Option<Summary>,
    skew: &'a Option<Summary>,
    missed: u32,
    late: Option<u64>,
    stalls: u32,
}

impl<'a> Row<'a> {
    fn robot(r: &'a RobotTiming) -> Row<'a> {
        Row {
            label: r.pos.to_string(),
            cycles: r.cycles.to_string(),
            gaps: r.gaps,
            repeated: r.repeated,
            period: &r.period_us,
            steps_per_s: r.steps_per_s,
            reaction: &r.reaction_us,
            skew: &r.skew_us,
            missed: r.missed_deadlines,
            late: r.late_reported,
            stalls: r.stalls,
        }
    }

    /// The team's line; `cycles` is the robots' distinct cycles summed.
    fn team(t: &'a TeamTiming, cycles: usize) -> Row<'a> {
        Row {
            label: "team".into(),
            cycles: cycles.to_string(),
            gaps: t.gaps,
            repeated: t.repeated,
            period: &t.period_us,
            steps_per_s: t.steps_per_s,
            reaction: &t.reaction_us,
            skew: &t.skew_us,
            missed: t.missed_deadlines,
            late: t.late_reported,
            stalls: t.stalls,
        }
    }

    /// The line, with the throughput in place of the period figures in lockstep.
    fn write(&self, out: &mut String, lockstep: bool) {
        let timing = if lockstep {
            format!(
                "{:>41}",
                self.steps_per_s
                    .map(|s| format!("{s:.0}"))
                    .unwrap_or_else(|| "-".into())
            )
        } else {
            let period = self.period;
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
            self.label,
            self.cycles,
            self.gaps,
            self.repeated,
            timing,
            us(self.reaction, |s| s.p50),
            us(self.reaction, |s| s.p99),
            us(self.reaction, |s| s.max),
            us(self.skew, |s| s.p50),
            us(self.skew, |s| s.max),
            self.missed,
            self.late
                .map(|l| l.to_string())
                .unwrap_or_else(|| "-".into()),
            self.stalls
        );
    }
}

impl StressReport {
    /// The report as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// A readable table: one line per robot and one for the team.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let lockstep = self.simulator == SimulatorKind::Lockstep;
        self.write_header(&mut out, lockstep);
        for r in &self.robots {
            Row::robot(r).write(&mut out, lockstep);
        }
        let cycles = self.robots.iter().map(|r| r.cycles).sum::<usize>();
        Row::team(&self.team, cycles).write(&mut out, lockstep);
        self.write_footer(&mut out);
        out
    }

    /// The run's settings, then the column titles.
    fn write_header(&self, out: &mut String, lockstep: bool) {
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
    }

    /// The stalls seen, the server's steps and every robot's error, each when there is one.
    fn write_footer(&self, out: &mut String) {
        let t = &self.team;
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
    }
}
