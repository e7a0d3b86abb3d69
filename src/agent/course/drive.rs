//! Driving along a route of cells: straight runs at full speed on the line through the cell
//! centres, a stop and a turn in place at each corner.

use crate::agent::percept::wrap_angle;
use crate::agent::pose::Pose;

use super::cells::{Cell, Dir, centre};

/// The driver's knobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveTuning {
    /// Wheel power limit (the simulator clamps at 0.15).
    pub max_power: f64,
    /// Heading error (radians) above which the robot turns in place.
    pub turn_in_place: f64,
    /// Heading gain while driving (power difference per radian).
    pub steer_gain: f64,
    /// Lateral gain: radians of heading towards the line per unit off it.
    pub line_gain: f64,
    /// Speed per unit of distance left before a stop (braking).
    pub brake_gain: f64,
    /// A cell passed straight through counts as reached this close to its centre.
    pub pass_radius: f64,
    /// A corner or the last cell counts as reached this close to its centre.
    pub stop_radius: f64,
}

impl Default for DriveTuning {
    fn default() -> Self {
        DriveTuning {
            max_power: 0.15,
            turn_in_place: 0.35,
            steer_gain: 0.5,
            line_gain: 0.8,
            brake_gain: 0.35,
            pass_radius: 0.35,
            stop_radius: 0.12,
        }
    }
}

/// Whether the robot is done with `route[0]`: near enough its centre for the kind of cell it is.
pub fn reached(t: &DriveTuning, pose: &Pose, from: Cell, route: &[Cell]) -> bool {
    let Some(&next) = route.first() else {
        return false;
    };
    let (cx, cy) = centre(next);
    let radius = if is_corner(from, route) {
        t.stop_radius
    } else {
        t.pass_radius
    };
    pose.distance_to(cx, cy) < radius
}

/// Whether the route turns or ends at `route[0]`, coming from `from`.
fn is_corner(from: Cell, route: &[Cell]) -> bool {
    match (route.first(), route.get(1)) {
        (Some(&a), Some(&b)) => (a.0 - from.0, a.1 - from.1) != (b.0 - a.0, b.1 - a.1),
        _ => true,
    }
}

/// Wheel inputs (left, right) towards `route[0]` from `from` (the cell the last one reached).
pub fn wheels(t: &DriveTuning, pose: &Pose, from: Cell, route: &[Cell]) -> (f64, f64) {
    let Some(&next) = route.first() else {
        return (0.0, 0.0);
    };
    // The straight run: from `from` through `next` and on while the direction holds.
    let step = (next.0 - from.0, next.1 - from.1);
    let mut end = next;
    for pair in route.windows(2) {
        if (pair[1].0 - pair[0].0, pair[1].1 - pair[0].1) != step {
            break;
        }
        end = pair[1];
    }
    let (ex, ey) = centre(end);
    let bearing = (ey - pose.y).atan2(ex - pose.x);
    let (desired, along) = match Dir::ALL.into_iter().find(|d| d.step() == step) {
        Some(dir) => {
            let (ux, uy) = (dir.angle().cos(), dir.angle().sin());
            // Distance left along the run, and how far left of its line the robot is.
            let along = (ex - pose.x) * ux + (ey - pose.y) * uy;
            let left_of_line = (ex - pose.x) * uy - (ey - pose.y) * ux;
            let desired = if along > 0.0 {
                dir.angle() - (t.line_gain * left_of_line).clamp(-0.6, 0.6)
            } else {
                bearing
            };
            (desired, along)
        }
        // Back to the centre of the cell it is in (or any other point): straight at it.
        None => (bearing, pose.distance_to(ex, ey)),
    };
    let error = wrap_angle(desired - pose.heading);
    if error.abs() > t.turn_in_place {
        let w = (0.5 * error).clamp(-t.max_power, t.max_power);
        return (-w, w);
    }
    let v = (t.brake_gain * along.max(0.0)).clamp(0.02, t.max_power) * error.cos();
    let w = t.steer_gain * error;
    let (l, r) = (v - w, v + w);
    let scale = (l.abs().max(r.abs()) / t.max_power).max(1.0);
    (l / scale, r / scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, heading: f64) -> Pose {
        Pose { x, y, heading }
    }

    #[test]
    fn full_speed_on_a_long_run_and_a_turn_in_place_at_a_corner() {
        let t = DriveTuning::default();
        let route = [(1, 0), (2, 0), (3, 0), (3, 1)];
        let (l, r) = wheels(&t, &pose(0.0, 0.0, 0.0), (0, 0), &route);
        assert!((l - 0.15).abs() < 1e-9 && (r - 0.15).abs() < 1e-9);
        // Off the line to the left: steer right.
        let (l, r) = wheels(&t, &pose(0.0, 0.3, 0.0), (0, 0), &route);
        assert!(l > r);
        // At the corner facing east, the next cell is north: turn left in place.
        let (l, r) = wheels(&t, &pose(6.0, 0.0, 0.0), (3, 0), &[(3, 1)]);
        assert!(l < 0.0 && r > 0.0 && (l + r).abs() < 1e-12);
    }

    #[test]
    fn corners_need_the_robot_closer_than_cells_passed_through() {
        let t = DriveTuning::default();
        let route = [(1, 0), (2, 0), (2, 1)];
        assert!(reached(&t, &pose(1.75, 0.0, 0.0), (0, 0), &route));
        assert!(!reached(&t, &pose(3.75, 0.0, 0.0), (1, 0), &route[1..]));
        assert!(reached(&t, &pose(3.95, 0.0, 0.0), (1, 0), &route[1..]));
    }
}
