//! FollowPlan: plan a path on the occupancy map (`map`, `planner`) to the beacon — its
//! triangulated estimate, or a point far along its bearing — or, when the beacon tells nothing,
//! to a frontier (the nearest in time, pulled away from the start: `PlanGoal::Frontier`), and
//! follow it through a lookahead waypoint. It wants control whenever it has a path, so the
//! reactive wall followers below it only act when planning fails.
//!
//! Replanning is amortised: every `plan_period` cycles, or at once when the goal moved, a new
//! obstacle lies on the remaining path, or the robot left the path.

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::steer_towards;
use crate::agent::memory::{FinishPhase, Memory};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;
use crate::agent::planner::{PlanGoal, Planner};

#[derive(Debug, Default)]
pub struct FollowPlan {
    planner: Planner,
    /// Waypoints from the robot to the goal (straightened path, agent frame).
    path: Vec<(f64, f64)>,
    /// Index of the waypoint it heads for.
    progress: usize,
    /// Per waypoint: the leg to it crossed no obstacle cell when planned.
    clean_legs: Vec<bool>,
    /// Where the current leg starts (the pose at planning, then each waypoint reached).
    leg_start: (f64, f64),
    planned_at: Option<u32>,
    planned_version: u64,
    planned_goal: Option<PlanGoal>,
    /// After a failed search, the next try waits until this cycle.
    retry_at: u32,
    /// The latest point far along the beacon's bearing and the cycle it was seen.
    bearing_goal: Option<(f64, f64, u32)>,
    /// Searches run (for cost reports).
    pub plans: u64,
}

/// Distance from a point to a segment.
fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let length2 = dx * dx + dy * dy;
    let f = if length2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - f * dx).hypot(p.1 - a.1 - f * dy)
}

impl FollowPlan {
    pub fn new() -> FollowPlan {
        FollowPlan::default()
    }

    /// The waypoints still ahead (agent frame).
    pub fn path(&self) -> &[(f64, f64)] {
        self.path.get(self.progress..).unwrap_or(&[])
    }

    /// The estimate when it agrees with what the beacon sensor shows (or nothing is shown), else
    /// a point far along the bearing (seen now, or within `plan_bearing_memory` cycles), else a
    /// frontier.
    fn goal(&mut self, m: &Memory) -> PlanGoal {
        let t = &m.tuning;
        if let Some((x, y)) = m.beacon_estimate()
            && m.beacon_bearing.is_none_or(|b| {
                crate::agent::percept::wrap_angle(m.pose.bearing_to(x, y) - b).abs()
                    < t.plan_estimate_agreement
            })
        {
            return PlanGoal::Point { x, y };
        }
        if let Some(bearing) = m.beacon_bearing {
            let direction = m.pose.heading + bearing;
            let (x, y) = (
                m.pose.x + t.plan_bearing_distance * direction.cos(),
                m.pose.y + t.plan_bearing_distance * direction.sin(),
            );
            self.bearing_goal = Some((x, y, m.cycle));
            return PlanGoal::Point { x, y };
        }
        if let Some((x, y, seen)) = self.bearing_goal
            && m.cycle.saturating_sub(seen) < t.plan_bearing_memory
        {
            return PlanGoal::Point { x, y };
        }
        PlanGoal::Frontier {
            min_distance: t.plan_frontier_distance,
            heading: Some(m.pose.heading),
            skip_pockets: m.beacon_reporting,
        }
    }

    /// Whether the straight leg crosses an obstacle cell (any, or only solid ones).
    fn leg_crosses(m: &Memory, from: (f64, f64), to: (f64, f64), solid_only: bool) -> bool {
        m.map.cells_along(from, to).any(|c| {
            if solid_only {
                m.map.evidence(c) >= m.map.tuning().solid_at
            } else {
                m.map.occupied(c)
            }
        })
    }

    /// One of the next few legs crosses a solid obstacle, or a clean one crosses any obstacle
    /// now (farther legs wait for the periodic replan: this runs nearly every cycle).
    fn blocked(&self, m: &Memory) -> bool {
        let mut from = self.leg_start;
        for (i, &to) in self
            .path
            .iter()
            .enumerate()
            .skip(self.progress)
            .take(m.tuning.plan_checked_legs)
        {
            let clean = self.clean_legs.get(i).copied().unwrap_or(true);
            if FollowPlan::leg_crosses(m, from, to, !clean) {
                return true;
            }
            from = to;
        }
        false
    }

    fn needs_plan(&self, goal: PlanGoal, m: &Memory) -> bool {
        let t = &m.tuning;
        let Some(at) = self.planned_at else {
            return true;
        };
        let Some(&next) = self.path().first() else {
            return true;
        };
        if m.cycle.saturating_sub(at) >= t.plan_period {
            return true;
        }
        let goal_moved = match (self.planned_goal, goal) {
            (Some(PlanGoal::Point { x: a, y: b }), PlanGoal::Point { x, y }) => {
                let far = m.pose.distance_to(x, y);
                (x - a).hypot(y - b) > (0.2 * far).max(1.0)
            }
            (Some(PlanGoal::Frontier { .. }), PlanGoal::Frontier { .. }) => false,
            _ => true,
        };
        if goal_moved {
            return true;
        }
        if distance_to_segment((m.pose.x, m.pose.y), self.leg_start, next) > t.plan_off_path {
            return true;
        }
        m.map.version() != self.planned_version && self.blocked(m)
    }

    fn replan(&mut self, goal: PlanGoal, m: &Memory) {
        self.plans += 1;
        self.planned_at = Some(m.cycle);
        self.planned_version = m.map.version();
        self.planned_goal = Some(goal);
        self.progress = 0;
        let start = (m.pose.x, m.pose.y);
        self.leg_start = start;
        match self.planner.plan(&m.map, start, goal, &m.tuning.plan) {
            Some(cells) if !cells.is_empty() => {
                self.path = self.planner.simplify(
                    &m.map,
                    start,
                    &cells,
                    m.tuning.plan_scan_cells,
                    m.tuning.plan_max_leg,
                );
                let mut from = start;
                self.clean_legs.clear();
                for &to in &self.path {
                    self.clean_legs
                        .push(!FollowPlan::leg_crosses(m, from, to, false));
                    from = to;
                }
            }
            _ => {
                self.path.clear();
                self.retry_at = m.cycle.saturating_add(m.tuning.plan_period);
            }
        }
    }

    /// Waypoints within reach count as reached.
    fn track(&mut self, m: &Memory) {
        while let Some(&(x, y)) = self.path.get(self.progress)
            && m.pose.distance_to(x, y) < m.tuning.plan_reach
        {
            self.leg_start = (x, y);
            self.progress += 1;
        }
    }
}

impl Behaviour for FollowPlan {
    fn name(&self) -> &'static str {
        "plan"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        if m.finish != FinishPhase::Idle || p.on_target().is_some() {
            self.path.clear();
            return false;
        }
        self.track(m);
        let goal = self.goal(m);
        if m.cycle >= self.retry_at && self.needs_plan(goal, m) {
            self.replan(goal, m);
            self.track(m);
        }
        !self.path().is_empty()
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let Some(&(x, y)) = self.path().first() else {
            return Command::idle();
        };
        m.wall_error = None;
        m.waypoint = Some((x, y));
        m.plan_end = self.path.last().copied();
        let t = &m.tuning;
        let bearing = m.pose.bearing_to(x, y);
        // The path keeps clear of the walls it knows: full speed unless something is close ahead.
        let front = if p.front() < t.plan_slow_distance {
            0.0
        } else {
            f64::INFINITY
        };
        steer_towards(bearing, front, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::pose::Pose;

    /// A wall across x = 2 from y = −3 to y = 3, painted into the map as obstacle cells.
    fn wall_ahead(m: &mut Memory) {
        let mut y = -3.0;
        while y <= 3.0 {
            let c = m.map.cell_of(2.1, y);
            m.map.add(c, 12);
            y += 0.1;
        }
    }

    #[test]
    fn plans_round_a_wall_to_the_beacon_bearing_and_steers_to_the_first_waypoint() {
        // The beacon straight ahead, a wall between: the path leaves the straight line.
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        wall_ahead(&mut m);
        let mut b = FollowPlan::new();
        assert!(b.wants_control(&scene.percept(), &m));
        let path = b.path().to_vec();
        assert!(
            path.iter()
                .all(|&(x, y)| !m.map.occupied(m.map.cell_of(x, y)))
        );
        // A waypoint passes an end of the wall (3) with clearance.
        assert!(
            path.iter()
                .any(|&(x, y)| y.abs() > 3.4 && (1.5..2.8).contains(&x)),
            "{path:?}"
        );
        let &(gx, gy) = path.last().expect("a path");
        assert!(
            (gx - 20.0).abs() < 0.5 && gy.abs() < 0.5,
            "ends at the bearing goal"
        );
        // The first waypoint is off the axis: the robot turns towards the end of the wall.
        let command = b.command(&scene.percept(), &mut m);
        let (l, r) = wheels(&command);
        assert!((l - r).abs() > 0.01, "turns: {l} {r}");
        assert_eq!(
            m.plan_end,
            Some((gx, gy)),
            "the path's end, for inspecting a run"
        );
        assert_eq!(b.plans, 1);
        // Next cycle: no replanning (same goal, same map, on the path).
        m.cycle = 6;
        assert!(b.wants_control(&scene.percept(), &m));
        assert_eq!(b.plans, 1);
    }

    #[test]
    fn a_new_obstacle_on_the_path_forces_a_replan() {
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        let mut b = FollowPlan::new();
        assert!(b.wants_control(&scene.percept(), &m));
        // Free space: straight along y = 0 (cell centres at y = 0.125), ending within the goal
        // tolerance (0.5) of the goal at x = 20.
        assert!(b.path().iter().all(|&(_, y)| (y - 0.125).abs() < 1e-9));
        assert_eq!(b.path().last(), Some(&(19.625, 0.125)));
        wall_ahead(&mut m);
        m.cycle = 6;
        assert!(b.wants_control(&scene.percept(), &m));
        assert_eq!(b.plans, 2);
        assert!(b.path().iter().any(|&(_, y)| y.abs() > 3.4));
    }

    #[test]
    fn a_leg_planned_across_a_weak_obstacle_is_blocked_only_once_it_turns_solid() {
        let scene = Scene::new(5).build();
        let mut m = scene.memory();
        let doorway = m.map.cell_of(1.5, 0.0);
        m.map.add(doorway, m.map.tuning().occupied_at + 1);
        let mut b = FollowPlan::new();
        b.path = vec![(3.0, 0.0)];
        b.leg_start = (0.0, 0.0);
        // Planned through the weak cell (a half-painted doorway): not blocked by it.
        b.clean_legs = vec![false];
        assert!(!b.blocked(&m));
        // A leg that was clean when planned is blocked by any obstacle appearing on it.
        b.clean_legs = vec![true];
        assert!(b.blocked(&m));
        // The doorway is a wall after all: the weak leg is blocked too.
        b.clean_legs = vec![false];
        m.map.add(doorway, m.map.tuning().clamp);
        assert!(m.map.evidence(doorway) >= m.map.tuning().solid_at);
        assert!(b.blocked(&m));
    }

    #[test]
    fn a_beacon_just_lost_from_sight_keeps_its_bearing_goal_for_a_while() {
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        m.beacon_bearing = Some(0.0);
        let mut b = FollowPlan::new();
        let seen = b.goal(&m);
        assert_eq!(seen, PlanGoal::Point { x: 20.0, y: 0.0 });
        // Out of sight (behind a corner), the robot turned and moved: same goal.
        m.beacon_bearing = None;
        m.pose = Pose {
            x: 1.0,
            y: 0.5,
            heading: 2.0,
        };
        m.cycle = 5 + m.tuning.plan_bearing_memory - 1;
        assert_eq!(b.goal(&m), seen);
        m.cycle += 1;
        assert!(matches!(b.goal(&m), PlanGoal::Frontier { .. }));
    }

    #[test]
    fn stands_down_on_the_target_and_explores_frontiers_without_a_beacon() {
        let on_target = Scene::new(5).ground(0).beacon_deg(0.0).build();
        let m = on_target.memory();
        assert!(!FollowPlan::new().wants_control(&on_target.percept(), &m));

        // No beacon: the nearest frontier of the observed free disc around the robot.
        let blind = Scene::new(5).build();
        let mut m = blind.memory();
        m.pose = Pose::default();
        m.map.integrate_footprint(m.pose);
        for angle in [0.0, 1.0, -1.0, std::f64::consts::PI] {
            m.map.integrate_ir(m.pose, angle, 4.0, 4.0);
        }
        let mut b = FollowPlan::new();
        assert!(b.wants_control(&blind.percept(), &m));
        let &(x, y) = b.path().last().expect("a frontier");
        let goal = m.map.cell_of(x, y);
        assert!(!m.map.observed(goal));
        assert!(m.pose.distance_to(x, y) >= m.tuning.plan_frontier_distance);
    }
}
