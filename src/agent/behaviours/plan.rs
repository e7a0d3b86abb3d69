//! Plan: plan a path on the occupancy map (`map`, `planner`) to where the mission's
//! errand leads (`Memory::errand`): a point (the start, a target seen, the nearest target to
//! switch ReturningLed on), the nearest place a home area could hide round the start
//! (`PlanGoal::Sweep`), or, seeking a beacon, to the beacon — its
//! triangulated estimate, or a point along its bearing, short of the first wall on it until the
//! beacon has been seen over a wall (`bearing_point`) — or, when the beacon tells nothing,
//! to a frontier (the nearest in time, pulled away from the start: `PlanGoal::Frontier`), and
//! follow it through a lookahead waypoint. It wants control whenever it has a path, so the
//! reactive wall followers below it only act when planning fails.
//!
//! Replanning is amortised: every `plan.period` cycles, or at once when the goal moved, a new
//! obstacle lies on the remaining path, or the robot left the path.

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::finish::calls_for_finish;
use crate::agent::behaviours::steer_towards;
use crate::agent::memory::{Errand, FinishPhase, Memory};
use crate::agent::mission::Home;
use crate::agent::motion::Command;
use crate::agent::percept::{Percept, wrap_angle};
use crate::agent::planner::{PlanGoal, PlanTuning, Planner};

#[derive(Debug, Default)]
pub struct Plan {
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
    /// The beacon has been seen over a wall close ahead: walls here are lower than the beacon,
    /// and the bearing goal is far along the bearing again.
    beacon_over_walls: bool,
    /// The bearing goal short of the first wall along the bearing, kept while the beacon's
    /// bearing points at it (see `bearing_point`).
    short_goal: Option<(f64, f64)>,
    /// The beacon the bearing state above is about.
    beacon: usize,
    /// The latest sweep search found no candidate to reach (told to the memory in `command`).
    sweep_exhausted: bool,
    /// The sweep candidate headed for and the cycle it was first chosen.
    sweep_goal: Option<((f64, f64), u32)>,
    /// Searches run (the tests count replans by it).
    plans: u64,
    /// The planner's tuning with `plan.home_unknown_weight` for the way home, made on first use.
    home_tuning: Option<PlanTuning>,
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

impl Plan {
    pub fn new() -> Plan {
        Plan::default()
    }

    /// The waypoints still ahead (agent frame).
    pub fn path(&self) -> &[(f64, f64)] {
        self.path.get(self.progress..).unwrap_or(&[])
    }

    /// The errand's goal: a point, the sweep, or the beacon's (`beacon_goal`).
    fn goal(&mut self, m: &Memory) -> PlanGoal {
        if let Some((x, y)) = m.errand_point() {
            return PlanGoal::Point { x, y };
        }
        match m.errand {
            Errand::SearchHome => PlanGoal::Sweep {
                heading: Some(m.pose.heading),
                covered: m.covered,
            },
            _ => self.beacon_goal(m),
        }
    }

    /// The estimate when it agrees with what the beacon sensor shows (or nothing is shown), else
    /// a point along the bearing (seen now, or within `plan.bearing_memory` cycles; see
    /// `bearing_point`), else a frontier.
    fn beacon_goal(&mut self, m: &Memory) -> PlanGoal {
        if self.beacon != m.goal_beacon() {
            // Another beacon: what was seen of the last one says nothing of it.
            self.beacon = m.goal_beacon();
            self.bearing_goal = None;
            self.beacon_over_walls = false;
            self.short_goal = None;
        }
        let t = &m.tuning;
        if let Some((x, y)) = m.beacon_estimate()
            && m.beacon_bearing.is_none_or(|b| {
                wrap_angle(m.pose.bearing_to(x, y) - b).abs() < t.plan.estimate_agreement
            })
        {
            return PlanGoal::Point { x, y };
        }
        if let Some(bearing) = m.beacon_bearing {
            let direction = m.pose.heading + bearing;
            let (x, y) = self.bearing_point(m, bearing, direction);
            self.bearing_goal = Some((x, y, m.cycle));
            return PlanGoal::Point { x, y };
        }
        if let Some((x, y, seen)) = self.bearing_goal
            && m.cycle.saturating_sub(seen) < t.plan.bearing_memory
        {
            if m.pose.distance_to(x, y) >= t.plan.short_arrival {
                return PlanGoal::Point { x, y };
            }
            // Reached without the beacon in sight: it was not there.
            self.bearing_goal = None;
        }
        PlanGoal::Frontier {
            min_distance: t.plan.frontier_distance,
            heading: Some(m.pose.heading),
            skip_pockets: m.beacon_reporting,
            covered: m.covered,
        }
    }

    /// The goal for a beacon seen at `bearing` (robot frame; `direction` in the agent frame).
    ///
    /// Walls at least as high as the beacon hide it, so a beacon in sight lies short of the first
    /// such wall along its bearing: the goal is `plan.short_backoff` short of the first solid
    /// cell on the bearing. Without this, a beacon glimpsed through a door gave a goal far
    /// beyond the wall behind it, the way there led round, and the robot lost sight and came
    /// back, over and over. A wall lower than the beacon does not hide it, though, and the
    /// robot cannot tell the heights apart from afar, so once it sees the beacon over a wall
    /// close ahead (`plan.short_proof` or nearer, the rays of `wall_across_within`), or reaches the
    /// short goal with the beacon still in sight beyond, the goal is
    /// `plan.bearing_distance` along the bearing for the rest of the run. While the bearing
    /// stays within `plan.short_agreement` of the short goal, the short goal stands when the
    /// ray no longer meets a solid cell (the map's walls have gaps; a goal flickering between
    /// short and far made the robot turn back and forth).
    fn bearing_point(&mut self, m: &Memory, bearing: f64, direction: f64) -> (f64, f64) {
        let t = &m.tuning;
        let far = t.plan.bearing_distance;
        let along = |d: f64| {
            (
                m.pose.x + d * direction.cos(),
                m.pose.y + d * direction.sin(),
            )
        };
        if !self.beacon_over_walls && Plan::wall_across_within(m, direction, t.plan.short_proof) {
            self.beacon_over_walls = true;
        }
        if self.beacon_over_walls {
            self.short_goal = None;
            return along(far);
        }
        if let Some(d) = Plan::first_solid(m, direction, far) {
            self.short_goal = Some(along((d - t.plan.short_backoff).max(0.0)));
        } else if let Some((x, y)) = self.short_goal {
            if m.pose.distance_to(x, y) < t.plan.short_arrival {
                self.beacon_over_walls = true;
                self.short_goal = None;
            } else if wrap_angle(m.pose.bearing_to(x, y) - bearing).abs() >= t.plan.short_agreement
            {
                self.short_goal = None;
            }
        }
        self.short_goal.unwrap_or_else(|| along(far))
    }

    /// Ray samples (every half cell, from 0.3 out) along `direction` from `origin` up to
    /// `limit`: their distances and whether each lies in a solid cell.
    fn ray(
        m: &Memory,
        origin: (f64, f64),
        direction: f64,
        limit: f64,
    ) -> impl Iterator<Item = (f64, bool)> + '_ {
        const FIRST: f64 = 0.3;
        let (ux, uy) = (direction.cos(), direction.sin());
        let step = m.map.cell_size() * 0.5;
        let solid_at = m.map.tuning().solid_at;
        let samples = ((limit - FIRST) / step).ceil().max(0.0) as usize;
        (0..samples).map(move |i| {
            let d = FIRST + i as f64 * step;
            let cell = m.map.cell_of(origin.0 + d * ux, origin.1 + d * uy);
            (d, m.map.evidence(cell) >= solid_at)
        })
    }

    /// The distance of the first solid cell along `direction` within `limit`.
    fn first_solid(m: &Memory, direction: f64, limit: f64) -> Option<f64> {
        Plan::ray(m, (m.pose.x, m.pose.y), direction, limit)
            .find(|&(_, solid)| solid)
            .map(|(d, _)| d)
    }

    /// Whether a wall lies across `direction` nearer than `limit`: the centre ray and the rays
    /// 0.3 to either side all meet a solid cell within 0.75 of one distance (a wall the ray
    /// grazes, or a stray solid cell, does not count).
    fn wall_across_within(m: &Memory, direction: f64, limit: f64) -> bool {
        const OFFSETS: [f64; 3] = [-0.3, 0.0, 0.3];
        const SPAN: f64 = 0.75;
        let (ux, uy) = (direction.cos(), direction.sin());
        let hits = OFFSETS.map(|offset| {
            let origin = (m.pose.x - uy * offset, m.pose.y + ux * offset);
            Plan::ray(m, origin, direction, limit + SPAN)
                .filter(|&(_, solid)| solid)
                .map(|(d, _)| d)
                .collect::<Vec<f64>>()
        });
        hits.iter().flatten().any(|&d| {
            d < limit
                && hits
                    .iter()
                    .all(|ray| ray.iter().any(|&h| (d..=d + SPAN).contains(&h)))
        })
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
            .take(m.tuning.plan.checked_legs)
        {
            let clean = self.clean_legs.get(i).copied().unwrap_or(true);
            if Plan::leg_crosses(m, from, to, !clean) {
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
        if m.cycle.saturating_sub(at) >= t.plan.period {
            return true;
        }
        let goal_moved = match (self.planned_goal, goal) {
            (Some(PlanGoal::Point { x: a, y: b }), PlanGoal::Point { x, y }) => {
                let far = m.pose.distance_to(x, y);
                (x - a).hypot(y - b) > (0.2 * far).max(1.0)
            }
            (Some(PlanGoal::Frontier { .. }), PlanGoal::Frontier { .. }) => false,
            // The candidate it heads for was covered on the way.
            (Some(PlanGoal::Sweep { .. }), PlanGoal::Sweep { .. }) => self
                .path
                .last()
                .is_none_or(|&(x, y)| !m.sweep.is_candidate(x, y)),
            _ => true,
        };
        if goal_moved {
            return true;
        }
        if distance_to_segment((m.pose.x, m.pose.y), self.leg_start, next) > t.plan.off_path {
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
        let planned = match goal {
            PlanGoal::Sweep { .. } => {
                self.planner
                    .plan_sweep(&m.map, start, goal, &m.tuning.planner, &m.sweep)
            }
            _ => {
                let t = if Plan::keeps_to_seen_ground(m) {
                    &*self.home_tuning.get_or_insert_with(|| PlanTuning {
                        unknown_weight: m.tuning.plan.home_unknown_weight,
                        ..m.tuning.planner.clone()
                    })
                } else {
                    &m.tuning.planner
                };
                self.planner.plan(&m.map, start, goal, t)
            }
        };
        self.sweep_exhausted = matches!(goal, PlanGoal::Sweep { .. }) && planned.is_none();
        match planned {
            Some(cells) if !cells.is_empty() => {
                self.path = self.planner.simplify(
                    &m.map,
                    start,
                    &cells,
                    m.tuning.plan.scan_cells,
                    m.tuning.plan.max_leg,
                );
                let mut from = start;
                self.clean_legs.clear();
                for &to in &self.path {
                    self.clean_legs.push(!Plan::leg_crosses(m, from, to, false));
                    from = to;
                }
            }
            _ => {
                self.path.clear();
                self.retry_at = m.cycle.saturating_add(m.tuning.plan.period);
            }
        }
    }

    /// On the way home the path keeps to ground the map has seen (`plan.home_unknown_weight`),
    /// unless something the map does not hold came close within `plan.home_unknown_memory`
    /// cycles, which only a way round through the unknown avoids. A robot that has heard a
    /// team-mate plans as before: the way it knows is where team-mates drive and park, and
    /// keeping to it cost teams visits of target 0 (docs/mission.md).
    fn keeps_to_seen_ground(m: &Memory) -> bool {
        let t = &m.tuning.plan;
        m.errand == Errand::Home
            && t.home_unknown_weight != 1.0
            && !m.team_mate_heard
            && m.close_call_at
                .is_none_or(|c| m.cycle.saturating_sub(c) > t.home_unknown_memory)
    }

    /// A sweep candidate headed for `home_search.give_up_cycles` without being reached lies beyond a
    /// wall the map has not shown yet (or outside the lab): it is ruled out.
    fn give_up_unreachable_candidate(&mut self, m: &mut Memory) {
        let Some(&goal) = self.path.last() else {
            return;
        };
        let since = match self.sweep_goal {
            Some((g, since)) if (g.0 - goal.0).hypot(g.1 - goal.1) < 1.0 => since,
            _ => m.cycle,
        };
        self.sweep_goal = Some((goal, since));
        if m.cycle.saturating_sub(since) >= m.tuning.home_search.give_up_cycles {
            m.sweep.cover(goal.0, goal.1, 1.0);
            self.sweep_goal = None;
        }
    }

    /// Waypoints within reach count as reached.
    fn track(&mut self, m: &Memory) {
        while let Some(&(x, y)) = self.path.get(self.progress)
            && m.pose.distance_to(x, y) < m.tuning.plan.reach
        {
            self.leg_start = (x, y);
            self.progress += 1;
        }
    }
}

impl Behaviour for Plan {
    fn name(&self) -> &'static str {
        "plan"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let homing = m.homing();
        if !homing && (m.finish != FinishPhase::Idle || calls_for_finish(p, m)) {
            self.path.clear();
            return false;
        }
        self.track(m);
        let goal = self.goal(m);
        if m.cycle >= self.retry_at && self.needs_plan(goal, m) {
            self.replan(goal, m);
            self.track(m);
        }
        self.sweep_exhausted || !self.path().is_empty()
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        if self.sweep_exhausted {
            // No place left where a home area could be: the mission decides anew next cycle.
            self.sweep_exhausted = false;
            self.retry_at = m.cycle;
            m.home_search.exhausted += 1;
            if matches!(m.mission.home(), Home::Present(_)) {
                // It exists: look again with fresh eyes.
                m.sweep.uncover();
            }
            return Command::brake();
        }
        let Some(&(x, y)) = self.path().first() else {
            return Command::idle();
        };
        if m.errand == Errand::SearchHome {
            self.give_up_unreachable_candidate(m);
        }
        m.wall_error = None;
        m.waypoint = Some((x, y));
        m.plan_end = self.path.last().copied();
        let t = &m.tuning;
        let bearing = m.pose.bearing_to(x, y);
        // The path keeps clear of the walls it knows: full speed unless something is close ahead.
        let front = if p.front() < t.plan.slow_distance {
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

    /// A Plan that has seen the beacon over a wall: its bearing goals are far.
    fn over_low_walls() -> Plan {
        Plan {
            beacon_over_walls: true,
            ..Plan::new()
        }
    }

    /// A solid wall across x = `x` from y = −3 to y = 3 (a column of cells).
    fn solid_wall_at(m: &mut Memory, x: f64) {
        let mut y = -3.0;
        while y <= 3.0 {
            let c = m.map.cell_of(x, y);
            m.map.add(c, m.map.tuning().clamp);
            y += 0.1;
        }
    }

    #[test]
    fn a_beacon_in_sight_lies_short_of_the_first_wall_on_its_bearing() {
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        m.beacon_bearing = Some(0.0);
        // The wall behind the beacon's room, 6 ahead (its cells span x 6.0–6.25).
        solid_wall_at(&mut m, 6.1);
        let mut b = Plan::new();
        let backoff = m.tuning.plan.short_backoff;
        let PlanGoal::Point { x, y } = b.goal(&m) else {
            panic!("a point goal")
        };
        assert!(
            (x - (6.0 - backoff)).abs() <= 0.13 && y.abs() < 1e-9,
            "({x}, {y})"
        );
        // The robot went halfway; the wall's cells on the ray have faded from the map (gaps
        // in a wall seen from afar), the bearing still points at the short goal: it stands.
        m.pose.x = 2.0;
        for y in [-0.1, 0.0, 0.1] {
            let c = m.map.cell_of(6.1, y);
            m.map.add(c, -m.map.tuning().clamp);
        }
        assert_eq!(b.goal(&m), PlanGoal::Point { x, y });
        // The bearing swings away from it (the robot turned, the beacon is elsewhere): the goal
        // is far along the new bearing.
        m.beacon_bearing = Some(1.0);
        let PlanGoal::Point { x: fx, y: fy } = b.goal(&m) else {
            panic!("a point goal")
        };
        let far = m.tuning.plan.bearing_distance;
        assert!((fx - (2.0 + far * 1f64.cos())).abs() < 1e-9);
        assert!((fy - far * 1f64.sin()).abs() < 1e-9);
        assert!(!b.beacon_over_walls);
    }

    #[test]
    fn the_beacon_seen_over_a_wall_close_ahead_makes_bearing_goals_far_for_good() {
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        m.beacon_bearing = Some(0.0);
        let far = m.tuning.plan.bearing_distance;
        // A wall across the bearing 1.0 ahead, and the beacon in sight: it is lower than the
        // beacon.
        solid_wall_at(&mut m, 1.1);
        let mut b = Plan::new();
        assert_eq!(b.goal(&m), PlanGoal::Point { x: far, y: 0.0 });
        assert!(b.beacon_over_walls);
        // Later, 5 back from the same wall (too far to prove anything, near enough to cut a
        // bearing goal short): the goal stays far.
        m.pose.x = -4.0;
        assert_eq!(
            b.goal(&m),
            PlanGoal::Point {
                x: far - 4.0,
                y: 0.0
            }
        );

        // One stray solid cell on the bearing proves nothing: it only cuts the goal short.
        let mut m = scene.memory();
        m.beacon_bearing = Some(0.0);
        let stray = m.map.cell_of(1.0, 0.0);
        m.map.add(stray, m.map.tuning().clamp);
        let mut b = Plan::new();
        let PlanGoal::Point { x, .. } = b.goal(&m) else {
            panic!("a point goal")
        };
        assert!(x < 1.0, "short of the stray cell: {x}");
        assert!(!b.beacon_over_walls);

        // Reaching the short goal with the beacon still in sight beyond: lower walls too. (The
        // stray cell is cleared, from +clamp down past 0, so that the held goal is what counts.)
        m.map.add(stray, -m.map.tuning().clamp);
        m.map.add(stray, -m.map.tuning().clamp);
        m.pose.x = x - 0.5;
        assert_eq!(
            b.goal(&m),
            PlanGoal::Point {
                x: x - 0.5 + far,
                y: 0.0
            }
        );
        assert!(b.beacon_over_walls);
    }

    #[test]
    fn a_remembered_bearing_goal_reached_without_the_beacon_gives_way_to_frontiers() {
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        m.beacon_bearing = Some(0.0);
        solid_wall_at(&mut m, 4.1);
        let mut b = Plan::new();
        let PlanGoal::Point { x, y } = b.goal(&m) else {
            panic!("a point goal")
        };
        // Out of sight, the robot went there: nothing.
        m.beacon_bearing = None;
        let arrival = m.tuning.plan.short_arrival;
        m.pose.x = x - arrival - 0.1;
        m.cycle += 10;
        assert_eq!(b.goal(&m), PlanGoal::Point { x, y }, "not yet");
        m.pose.x = x - arrival + 0.1;
        assert!(matches!(b.goal(&m), PlanGoal::Frontier { .. }));
        assert!(b.bearing_goal.is_none());
    }

    #[test]
    fn plans_round_a_wall_to_the_beacon_bearing_and_steers_to_the_first_waypoint() {
        // The beacon straight ahead, a wall between: the path leaves the straight line. The
        // beacon was seen over a wall before (walls lower than it), so the goal is far.
        let scene = Scene::new(5).beacon_deg(0.0).build();
        let mut m = scene.memory();
        wall_ahead(&mut m);
        let mut b = over_low_walls();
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
        let mut b = over_low_walls();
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
        let mut b = Plan::new();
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
        let mut b = Plan::new();
        let seen = b.goal(&m);
        assert_eq!(seen, PlanGoal::Point { x: 20.0, y: 0.0 });
        // Out of sight (behind a corner), the robot turned and moved: same goal.
        m.beacon_bearing = None;
        m.pose = Pose {
            x: 1.0,
            y: 0.5,
            heading: 2.0,
        };
        m.cycle = 5 + m.tuning.plan.bearing_memory - 1;
        assert_eq!(b.goal(&m), seen);
        m.cycle += 1;
        assert!(matches!(b.goal(&m), PlanGoal::Frontier { .. }));
    }

    #[test]
    fn stands_down_on_the_target_and_explores_frontiers_without_a_beacon() {
        let on_target = Scene::new(5).ground(0).beacon_deg(0.0).build();
        let m = on_target.memory();
        assert!(!Plan::new().wants_control(&on_target.percept(), &m));

        // No beacon: the nearest frontier of the observed free disc around the robot.
        let blind = Scene::new(5).build();
        let mut m = blind.memory();
        m.pose = Pose::default();
        m.map.integrate_footprint(m.pose);
        for angle in [0.0, 1.0, -1.0, std::f64::consts::PI] {
            m.map.integrate_ir(m.pose, angle, 4.0, 4.0);
        }
        let mut b = Plan::new();
        assert!(b.wants_control(&blind.percept(), &m));
        let &(x, y) = b.path().last().expect("a frontier");
        let goal = m.map.cell_of(x, y);
        assert!(!m.map.observed(goal));
        assert!(m.pose.distance_to(x, y) >= m.tuning.plan.frontier_distance);
    }

    /// Seen floor in the band of half-width 0.5 along the segment from `a` to `b`.
    fn seen_floor(m: &mut Memory, a: (f64, f64), b: (f64, f64)) {
        let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 0.1).ceil() as i32;
        for i in 0..=steps {
            let f = f64::from(i) / f64::from(steps);
            let (x, y) = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            for d in [-0.5, -0.25, 0.0, 0.25, 0.5] {
                for c in [m.map.cell_of(x + d, y), m.map.cell_of(x, y + d)] {
                    if !m.map.observed(c) {
                        m.map.add(c, -1);
                    }
                }
            }
        }
    }

    #[test]
    fn the_way_home_keeps_to_seen_ground_until_something_unmapped_comes_close() {
        // The robot 6 east of its start; the floor it drove on is a detour 3 north of the
        // straight way home (12 against 6), and nothing of the straight way has been seen.
        let scene = Scene::new(5).build();
        let mut m = scene.memory();
        m.errand = Errand::Home;
        m.pose = Pose {
            x: 6.0,
            ..Pose::default()
        };
        seen_floor(&mut m, (6.0, 0.0), (6.0, 3.0));
        seen_floor(&mut m, (6.0, 3.0), (0.0, 3.0));
        seen_floor(&mut m, (0.0, 3.0), (0.0, 0.0));
        let highest = |b: &Plan| b.path().iter().map(|&(_, y)| y).fold(f64::MIN, f64::max);
        let mut b = Plan::new();
        assert!(b.wants_control(&scene.percept(), &m));
        assert!(highest(&b) > 2.5, "by the detour: {:?}", b.path());
        // A close call: something the map does not hold is in the way (a team-mate, say), and
        // the straight way through the unknown is tried.
        m.cycle = 200;
        m.close_call_at = Some(200);
        let mut b = Plan::new();
        assert!(b.wants_control(&scene.percept(), &m));
        assert!(highest(&b) < 0.5, "straight: {:?}", b.path());
        // Long after it, the known way again.
        m.cycle = 200 + m.tuning.plan.home_unknown_memory + 1;
        let mut b = Plan::new();
        assert!(b.wants_control(&scene.percept(), &m));
        assert!(highest(&b) > 2.5, "by the detour again: {:?}", b.path());
    }
}
