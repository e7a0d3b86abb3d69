//! What a course challenge run scored, after the team's table: the control score against the
//! top-speed bound (C1), the files judged against the simulator's `mapping.out` /
//! `planning.out` when it wrote one in the working directory (C2, C3), and the cycles used.

use std::fmt::Write;
use std::path::Path;

use ciberrato::agent::Challenge;
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::{load_grid, load_lab, load_parameters};
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::sim::scoring::control_loop;
use ciberrato::team::{RobotStatus, TeamReport};
use ciberrato::tools::judge::{awk_number, judge_map, judge_path, parse_path};

use super::world::WorldArgs;

/// Top speed in units per cycle; a loop cell is 2 units and scores 10.
const TOP_SPEED: f64 = 0.15;

/// The lines after the table; `world` gives C1's loop and collision penalty (for the laps).
pub fn summary(challenge: Challenge, report: &TeamReport, world: &WorldArgs) -> String {
    let control = (challenge == Challenge::C1)
        .then(|| control_loop_of(world))
        .flatten();
    let mut out = String::new();
    let reference_name = match challenge {
        Challenge::C1 => None,
        Challenge::C2 => Some("mapping.out"),
        Challenge::C3 | Challenge::C4 => Some("planning.out"),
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
                    if let Some((cells, penalty)) = control {
                        let entered = score as f64 + penalty * f64::from(robot.collisions);
                        let laps = entered / 10.0 / cells as f64;
                        let _ = write!(out, ", {laps:.2} laps of the {cells}-cell loop");
                    }
                }
                _ => out.push_str(" control score not observed"),
            }
        } else if robot.status == RobotStatus::Finished {
            let _ = write!(out, " ended at cycle {}", robot.cycles);
            if let Some(d) = robot.home_distance.filter(|_| challenge == Challenge::C4) {
                let _ = write!(out, ", {d:.2} from its start");
            }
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
        (Challenge::C2 | Challenge::C4, Some("map")) => {
            let j = judge_map(reference, &text);
            format!(
                " (mapping score:{} of {})",
                awk_number(j.score),
                awk_number(j.perfect)
            )
        }
        (Challenge::C3 | Challenge::C4, Some("path")) => {
            match parse_path(&text).and_then(|points| judge_path(reference, &points)) {
                Ok(j) => format!(" (Planning score: {})", awk_number(j.score)),
                Err(e) => format!(" (not judged: {e})"),
            }
        }
        _ => String::new(),
    }
}

/// The cells of the loop CONTROL scores from grid position 1, and the wall collision penalty,
/// when the world's files load.
fn control_loop_of(world: &WorldArgs) -> Option<(usize, f64)> {
    let lab = load_lab(world.lab.as_deref()?).ok()?;
    let grid = load_grid(world.grid.as_deref()?).ok()?;
    let mut params = Parameters::default();
    if let Some(path) = &world.param {
        load_parameters(path, &mut params).ok()?;
    }
    let start = grid.positions.first()?;
    let cells = control_loop(&WorldGeometry::from_lab(&lab), Point::new(start.x, start.y))?;
    Some((cells.len(), params.collision_wall_penalty))
}
