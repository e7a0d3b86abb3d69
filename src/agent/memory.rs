//! The small memory shared by all behaviours: pose estimate, beacon estimate, visited-cells grid,
//! wall-following state and counters. The agent fills it each new cycle before arbitration.

use crate::protocol::Parameters;

use super::map::OccupancyMap;
use super::planner::Covered;
use super::pose::Pose;
use super::triangulation::Triangulator;
use super::tuning::Tuning;

/// A side of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// +1 for left, −1 for right (left is the positive angle side).
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    pub fn flipped(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// The side a bearing lies on (ahead counts as left).
    pub fn of_bearing(bearing: f64) -> Side {
        if bearing >= 0.0 {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// A coarse grid of visited places, counting entries into each cell.
#[derive(Debug, Clone, PartialEq)]
pub struct VisitedGrid {
    cell: f64,
    entries: Vec<u16>,
    current: Option<(i32, i32)>,
}

/// Cells per side of the grid; the agent's origin sits in the middle.
const GRID_SIDE: i32 = 64;

impl VisitedGrid {
    pub fn new(cell: f64) -> VisitedGrid {
        VisitedGrid {
            cell: if cell > 0.0 { cell } else { 2.0 },
            entries: vec![0; (GRID_SIDE * GRID_SIDE) as usize],
            current: None,
        }
    }

    pub fn cell_of(&self, x: f64, y: f64) -> (i32, i32) {
        let index = |v: f64| {
            let c = (v / self.cell).floor();
            if c.is_finite() {
                c.clamp(-1e6, 1e6) as i32
            } else {
                0
            }
        };
        (index(x), index(y))
    }

    fn slot(&self, (cx, cy): (i32, i32)) -> Option<usize> {
        let half = GRID_SIDE / 2;
        let (gx, gy) = (cx + half, cy + half);
        ((0..GRID_SIDE).contains(&gx) && (0..GRID_SIDE).contains(&gy))
            .then(|| (gy * GRID_SIDE + gx) as usize)
    }

    /// Entries recorded for a cell.
    pub fn entries(&self, cell: (i32, i32)) -> u16 {
        self.slot(cell)
            .and_then(|i| self.entries.get(i).copied())
            .unwrap_or(0)
    }

    /// The robot is at (x, y). Returns the new entry count when it entered a cell. A cell counts
    /// as entered only once the robot is a quarter unit inside it, so jitter along a border does
    /// not count.
    pub fn visit(&mut self, x: f64, y: f64) -> Option<u16> {
        let cell = self.cell_of(x, y);
        if self.current == Some(cell) {
            return None;
        }
        let margin = 0.25 / self.cell;
        let inside = |v: f64| {
            let f = v / self.cell - (v / self.cell).floor();
            f >= margin && f <= 1.0 - margin
        };
        if !(inside(x) && inside(y)) {
            return None;
        }
        self.current = Some(cell);
        let slot = self.slot(cell)?;
        let count = self.entries.get_mut(slot)?;
        *count = count.saturating_add(1);
        Some(*count)
    }

    /// Centre of the least-entered cell within two cells of the robot's (the nearer ring first
    /// on ties).
    pub fn least_visited_neighbour(&self, x: f64, y: f64) -> (f64, f64) {
        let (cx, cy) = self.cell_of(x, y);
        let mut best = ((cx + 1, cy), u16::MAX);
        for ring in 1i32..=2 {
            for dy in -ring..=ring {
                for dx in -ring..=ring {
                    if dx.abs().max(dy.abs()) != ring {
                        continue;
                    }
                    let cell = (cx + dx, cy + dy);
                    let n = self.entries(cell);
                    if n < best.1 {
                        best = (cell, n);
                    }
                }
            }
        }
        let centre = |c: i32| (f64::from(c) + 0.5) * self.cell;
        (centre(best.0.0), centre(best.0.1))
    }
}

/// Progress of the visit-and-finish sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinishPhase {
    Idle,
    /// Ground latency: driving back to where the (delayed) ground reading saw the target.
    Returning {
        since: u32,
    },
    /// VisitingLed sent at `since`, waiting for its echo.
    Visiting {
        since: u32,
    },
    /// Creeping across the target to park at its far edge.
    Creeping {
        since: u32,
    },
    /// Backing into the target after leaving it.
    Backing {
        since: u32,
    },
    /// ReturningLed sent (on the target, after the visit), waiting for its echo.
    Announcing {
        since: u32,
    },
    /// Backing out of the target along the way it came, to leave room for the team; `off_at`:
    /// the cycle the ground sensor first read no target.
    Vacating {
        since: u32,
        off_at: Option<u32>,
    },
    /// ReturningLed echoed at `since`: on the way back to the start pose (FollowPlan drives),
    /// EndLed there (`Tuning::return_home`).
    Homing {
        since: u32,
    },
    /// Home: braking until the wheels are still (or `Tuning::visit_wait_cycles` passed since
    /// `since`), then EndLed, so the robot ends where it stopped.
    Arriving {
        since: u32,
    },
    /// EndLed sent.
    Done,
}

/// Where the goal (beacon) is, relative to the robot, this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Radians, positive left.
    pub bearing: f64,
    /// Known only from the estimate.
    pub distance: Option<f64>,
    /// Seen by the beacon sensor recently (otherwise from the estimate).
    pub visible: bool,
}

/// The shared memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Memory {
    pub tuning: Tuning,
    pub params: Parameters,
    /// Time of this cycle.
    pub cycle: u32,
    pub pose: Pose,
    /// Estimated wheel outputs (for braking).
    pub wheel_outputs: (f64, f64),
    pub odometer: f64,
    /// The box round the start and every pose estimate since the compass gave the heading
    /// (frontier search tells cells outside the lab by it: `PlanTuning::lab_sizes`).
    pub covered: Option<Covered>,
    pub beacon: Triangulator,
    /// Bearing of the beacon if seen recently, corrected for turning since it was measured.
    pub beacon_bearing: Option<f64>,
    /// The beacon sensor reported this cycle or within `beacon_max_age` (visible or not): a
    /// beacon in sight would show, so frontier search lets walled-in pockets wait (see
    /// `PlanGoal::Frontier`).
    pub beacon_reporting: bool,
    pub visited: VisitedGrid,
    /// What the IR sensors, the footprint and collisions showed of the lab.
    pub map: OccupancyMap,
    /// The side wall followers use when nothing else decides; flipped on loops and give-ups.
    pub side_bias: Side,
    /// Incremented every time a loop is detected.
    pub loops_detected: u32,
    /// Beacon seekers stand down until this cycle (exploring away from a loop).
    pub explore_until: u32,
    /// Where EscapeLoop heads (agent frame).
    pub explore_point: Option<(f64, f64)>,
    /// The wall-following PD controller's previous error.
    pub wall_error: Option<f64>,
    pub finish: FinishPhase,
    /// Estimated pose at the cycle the latest ground reading showing a target describes (with
    /// ground latency that is in the past).
    pub target_pose: Option<Pose>,
    /// The same for the first such reading since Finish was idle: with `target_pose` it spans
    /// the stretch driven on the target.
    pub target_entry: Option<Pose>,
    /// Last cycle a robot was heard saying it finished.
    pub finished_heard_at: Option<u32>,
    /// This robot's id (its grid position) when known: team-mates' messages carry theirs.
    pub id: Option<u32>,
    /// Last cycle of a close call: an obstacle within `avoid_front_distance` ahead, or a
    /// collision.
    pub close_call_at: Option<u32>,
    /// Last cycle a team-mate that outranks this robot (`make_way::outranks`) said it was
    /// jammed.
    pub jam_heard_at: Option<u32>,
    /// A behaviour holds the robot still on purpose until this cycle (MakeWay): Unstick does
    /// not take that for being stuck.
    pub holding_until: u32,
    /// Name of the behaviour that acted last cycle.
    pub last_behaviour: Option<&'static str>,
    /// The waypoint FollowPlan steered to when it last acted (agent frame), for inspecting a run.
    pub waypoint: Option<(f64, f64)>,
    /// The end of FollowPlan's path when it last acted (agent frame), for inspecting a run.
    pub plan_end: Option<(f64, f64)>,
    /// Where this cycle's collision touched (radians, robot frame), when the sensors tell.
    pub contact_bearing: Option<f64>,
}

impl Memory {
    pub fn new(tuning: Tuning, params: Parameters) -> Memory {
        Memory {
            beacon: Triangulator::new(
                tuning.triangulation_window,
                tuning.triangulation_baseline,
                tuning.triangulation_min_angle,
            ),
            visited: VisitedGrid::new(tuning.visited_cell),
            map: OccupancyMap::new(tuning.map.clone()),
            tuning,
            params,
            cycle: 0,
            pose: Pose::default(),
            wheel_outputs: (0.0, 0.0),
            odometer: 0.0,
            covered: None,
            beacon_bearing: None,
            beacon_reporting: false,
            side_bias: Side::Left,
            loops_detected: 0,
            explore_until: 0,
            explore_point: None,
            wall_error: None,
            finish: FinishPhase::Idle,
            target_pose: None,
            target_entry: None,
            finished_heard_at: None,
            id: None,
            close_call_at: None,
            jam_heard_at: None,
            holding_until: 0,
            last_behaviour: None,
            contact_bearing: None,
            waypoint: None,
            plan_end: None,
        }
    }

    /// Exploring away from a loop: beacon seekers stand down.
    pub fn exploring(&self) -> bool {
        self.cycle < self.explore_until
    }

    /// The beacon's estimated position, if triangulated.
    pub fn beacon_estimate(&self) -> Option<(f64, f64)> {
        self.beacon.estimate()
    }

    /// Where to go: the visible beacon first, else the estimate.
    pub fn goal(&self) -> Option<Goal> {
        let distance = self
            .beacon_estimate()
            .map(|(x, y)| self.pose.distance_to(x, y));
        if let Some(bearing) = self.beacon_bearing {
            return Some(Goal {
                bearing,
                distance,
                visible: true,
            });
        }
        self.beacon_estimate().map(|(x, y)| Goal {
            bearing: self.pose.bearing_to(x, y),
            distance,
            visible: false,
        })
    }

    /// Driving home after the visit (FollowPlan drives, Finish ends the run there).
    pub fn homing(&self) -> bool {
        matches!(self.finish, FinishPhase::Homing { .. })
    }

    /// Exploring or driving home: the phases in which the robot moves on its own.
    pub fn on_the_move(&self) -> bool {
        self.finish == FinishPhase::Idle || self.homing()
    }

    /// A close call within `jam_memory` cycles.
    pub fn jammed(&self) -> bool {
        self.close_call_at
            .is_some_and(|t| self.cycle.saturating_sub(t) <= self.tuning.jam_memory)
    }

    /// Jammed, and so is a team-mate within hearing (8 units) that outranks it: this robot is
    /// the one to give way.
    pub fn must_make_way(&self) -> bool {
        self.jammed()
            && self
                .jam_heard_at
                .is_some_and(|t| self.cycle.saturating_sub(t) <= self.tuning.jam_memory)
    }

    /// A robot said it finished within the GiveWay memory.
    pub fn finished_robot_nearby(&self) -> bool {
        self.finished_heard_at
            .is_some_and(|t| self.cycle.saturating_sub(t) <= self.tuning.give_way_memory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visited_grid_counts_entries_not_dwell_or_border_jitter() {
        let mut g = VisitedGrid::new(2.0);
        assert_eq!(g.visit(0.5, 0.5), Some(1));
        assert_eq!(g.visit(1.0, 0.5), None);
        assert_eq!(g.visit(2.1, 0.5), None, "too near the border");
        assert_eq!(g.visit(1.9, 0.5), None);
        assert_eq!(g.visit(2.5, 0.5), Some(1));
        assert_eq!(g.visit(4.5, 0.5), Some(1));
        assert_eq!(g.visit(2.5, 0.5), Some(2));
        assert_eq!(g.visit(0.5, 0.5), Some(2));
        assert_eq!(g.entries((1, 0)), 2);
        assert_eq!(g.visit(1e300, f64::NAN), None, "off the grid: not counted");
    }

    #[test]
    fn least_visited_neighbour_prefers_new_ground() {
        let mut g = VisitedGrid::new(2.0);
        for x in [0.5, 2.5, 4.5, 2.5, 0.5, -1.5] {
            g.visit(x, 0.5);
        }
        // From cell (0,0): neighbours (1,0) and (-1,0) were entered; (-1,-1) is first unvisited.
        assert_eq!(g.least_visited_neighbour(0.5, 0.5), (-1.0, -1.0));
    }
}
