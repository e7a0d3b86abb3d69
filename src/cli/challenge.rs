//! What a course challenge run scored, after the team's table: the control score against the
//! top-speed bound (C1), the files judged against the simulator's `mapping.out` /
//! `planning.out` when it wrote one in the working directory (C2, C3), and the cycles used.

use std::fmt::Write;
use std::path::Path;

use ciberrato::agent::Challenge;
use ciberrato::team::{RobotStatus, TeamReport};
use ciberrato::tools::judge::{awk_number, judge_map, judge_path, parse_path};

/// Top speed in units per cycle; a loop cell is 2 units and scores 10.
const TOP_SPEED: f64 = 0.15;

/// The lines after the table.
pub fn summary(challenge: Challenge, report: &TeamReport) -> String {
    let mut out = String::new();
    let reference_name = match challenge {
        Challenge::C1 => None,
        Challenge::C2 => Some("mapping.out"),
        Challenge::C3 => Some("planning.out"),
    };
    let reference = reference_name.and_then(|name| std::fs::read_to_string(name).ok());
    for robot in &report.robots {
        let _ = write!(out, "{} ({}):", robot.name, challenge.name());
        if challenge == Challenge::C1 {
            let bound = 10.0 * TOP_SPEED * f64::from(report.sim_time) / 2.0;
            match robot.score {
                Some(score) if bound > 0.0 => {
                    let share = 100.0 * score as f64 / bound;
                    let _ = write!(out, " control score {score} ({share:.1} % of {bound:.0})");
                }
                _ => out.push_str(" control score not observed"),
            }
        } else if robot.status == RobotStatus::Finished {
            let _ = write!(out, " ended at cycle {}", robot.cycles);
        } else {
            out.push_str(" did not end");
        }
        for file in &robot.files {
            let _ = write!(out, "; wrote {}", file.display());
            if let Some(reference) = &reference {
                out.push_str(&judged(challenge, reference, file));
            }
        }
        out.push('\n');
    }
    if let (Some(name), None) = (reference_name, &reference) {
        let _ = writeln!(
            out,
            "(no {name} in the working directory to judge the files by)"
        );
    }
    out
}

/// The judge's figure for one file, as the course's scripts print it.
fn judged(challenge: Challenge, reference: &str, file: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(file) else {
        return String::new();
    };
    match (challenge, file.extension().and_then(|e| e.to_str())) {
        (Challenge::C2, Some("map")) => {
            let j = judge_map(reference, &text);
            format!(
                " (mapping score:{} of {})",
                awk_number(j.score),
                awk_number(j.perfect)
            )
        }
        (Challenge::C3, Some("path")) => {
            match parse_path(&text).and_then(|points| judge_path(reference, &points)) {
                Ok(j) => format!(" (Planning score: {})", awk_number(j.score)),
                Err(e) => format!(" (not judged: {e})"),
            }
        }
        _ => String::new(),
    }
}
