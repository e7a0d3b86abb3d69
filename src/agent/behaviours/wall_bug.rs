//! WallBug (Bug2-style): once a wall blocks the way to the beacon (or its estimate), keep
//! following it until the robot is closer to the beacon than where it met the wall and the way is
//! clear. Without a distance estimate it leaves Pledge-style: after a minimum time along the wall,
//! when its accumulated turning since the hit is small again and the way is clear. This stops
//! Beacon pulling the robot back against the wall each time wall following lets go.

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::follow_wall::follow_step;
use crate::agent::memory::{Goal, Memory, Side};
use crate::agent::motion::Command;
use crate::agent::percept::{Percept, wrap_angle};

#[derive(Debug, Clone, Copy, PartialEq)]
struct Episode {
    side: Side,
    since: u32,
    /// Where the wall was met (agent frame); compared against the latest beacon estimate, so a
    /// refined estimate does not leave a stale hit distance behind.
    hit_point: (f64, f64),
    turned: f64,
    last_heading: f64,
}

#[derive(Debug, Default)]
pub struct WallBug {
    episode: Option<Episode>,
    /// Set when an episode timed out: the next one follows the other side.
    flip_next: bool,
}

impl WallBug {
    pub fn new() -> WallBug {
        WallBug::default()
    }

    fn may_leave(p: &Percept, m: &Memory, e: &Episode, goal: &Goal) -> bool {
        let t = &m.tuning;
        let along = m.cycle.saturating_sub(e.since);
        // The goal must be clear and not behind the wall side.
        let clear = p.clear_towards(goal.bearing, t.beacon.clear_distance)
            && e.side.sign() * goal.bearing < 0.5;
        if !clear || along < 5 {
            return false;
        }
        match (m.beacon_estimate(), goal.distance) {
            (Some((bx, by)), Some(now)) => {
                let hit = (bx - e.hit_point.0).hypot(by - e.hit_point.1);
                now < hit - t.wall_bug.leave_margin
            }
            _ => along >= t.wall_bug.min_cycles && e.turned.abs() < t.wall_bug.leave_turn,
        }
    }
}

impl Behaviour for WallBug {
    fn name(&self) -> &'static str {
        "wall-bug"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let t = &m.tuning;
        if m.exploring() {
            self.episode = None;
            return false;
        }
        let Some(goal) = m.goal() else {
            self.episode = None;
            return false;
        };
        if m.last_behaviour != Some(self.name())
            && self
                .episode
                .is_some_and(|e| m.cycle.saturating_sub(e.since) > 2 * t.wall_bug.max_cycles)
        {
            self.episode = None;
        }
        if let Some(e) = self.episode {
            if m.cycle.saturating_sub(e.since) > t.wall_bug.max_cycles {
                self.episode = None;
                self.flip_next = !self.flip_next;
                return false;
            }
            if Self::may_leave(p, m, &e, &goal) {
                self.episode = None;
                return false;
            }
            return true;
        }
        let blocked = goal.bearing.abs() < 1.6
            && p.distance_towards(goal.bearing) < t.wall_bug.blocked_distance;
        if !blocked {
            return false;
        }
        // Goal to the right of a wall ahead: turn right, keeping the wall on the left (and vice
        // versa); that is the shorter way round a wall met at an angle.
        let mut side = if goal.bearing.abs() < 0.15 {
            m.side_bias
        } else {
            Side::of_bearing(goal.bearing).flipped()
        };
        if self.flip_next {
            side = side.flipped();
        }
        self.episode = Some(Episode {
            side,
            since: m.cycle,
            hit_point: (m.pose.x, m.pose.y),
            turned: 0.0,
            last_heading: m.pose.heading,
        });
        true
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let Some(e) = self.episode.as_mut() else {
            return Command::idle();
        };
        e.turned += wrap_angle(m.pose.heading - e.last_heading);
        e.last_heading = m.pose.heading;
        // The wall is where the sensors say: after going round an end it may be on the other side.
        let t = &m.tuning;
        let (own, other) = match e.side {
            Side::Left => (p.left(), p.right()),
            Side::Right => (p.right(), p.left()),
        };
        let settled =
            m.cycle.saturating_sub(e.since) >= 10 && p.front() > t.follow_wall.engage_distance;
        if settled
            && own > 2.0 * t.follow_wall.engage_distance
            && other < t.follow_wall.engage_distance
        {
            e.side = e.side.flipped();
        }
        let side = e.side;
        follow_step(p, m, side)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::triangulation::BearingRay;

    #[test]
    fn a_wall_towards_the_beacon_is_followed_round_the_beacon_side() {
        let scene = Scene::new(10)
            .beacon_deg(30.0)
            .distances([0.45, 0.4, 3.0, 3.0])
            .build();
        let mut bug = WallBug::new();
        let mut m = scene.memory();
        assert!(bug.wants_control(&scene.percept(), &m));
        assert_eq!(bug.episode.map(|e| e.side), Some(Side::Right));
        // Front is a corner: rotate left (towards the beacon), away from the wall on the right.
        assert_eq!(
            wheels(&bug.command(&scene.percept(), &mut m)),
            (-0.125, 0.125)
        );
    }

    #[test]
    fn pledge_leave_needs_time_small_turning_and_a_clear_way() {
        let hit = Scene::new(10)
            .beacon_deg(0.0)
            .distances([0.5, 3.0, 3.0, 3.0])
            .build();
        let mut bug = WallBug::new();
        let mut m = hit.memory();
        assert!(bug.wants_control(&hit.percept(), &m));
        m.last_behaviour = Some("wall-bug");
        // Beacon clear ahead but too early: keeps following.
        let clear = Scene::new(20).beacon_deg(0.0).build();
        m.cycle = 20;
        assert!(bug.wants_control(&clear.percept(), &m));
        // Turned far round since the hit: keeps following even when the way is clear.
        m.pose.heading = 1.5;
        bug.command(&clear.percept(), &mut m);
        m.cycle = 45;
        assert!(bug.wants_control(&clear.percept(), &m));
        // Back near the hit heading: leaves.
        m.pose.heading = 0.1;
        bug.command(&clear.percept(), &mut m);
        assert!(!bug.wants_control(&clear.percept(), &m));
    }

    #[test]
    fn bug2_leaves_only_closer_than_the_hit_point() {
        let hit = Scene::new(10).distances([0.5, 3.0, 3.0, 3.0]).build();
        let mut m = hit.memory();
        // Beacon estimate 5 ahead.
        for (x, y) in [(0.0, -4.0), (0.0, 4.0)] {
            m.beacon.add(BearingRay {
                x,
                y,
                direction: (0.0 - y).atan2(5.0 - x),
            });
        }
        let mut bug = WallBug::new();
        assert!(bug.wants_control(&hit.percept(), &m));
        assert_eq!(bug.episode.map(|e| e.hit_point), Some((0.0, 0.0)));
        m.last_behaviour = Some("wall-bug");
        let clear = Scene::new(40).build();
        m.cycle = 40;
        m.pose.x = 1.0;
        m.pose.y = 3.0; // 5.0 from the estimate: not closer.
        m.pose.heading = m.pose.bearing_to(5.0, 0.0);
        assert!(bug.wants_control(&clear.percept(), &m));
        m.pose.x = 2.0;
        m.pose.y = 1.0; // 3.16: closer by more than the margin.
        m.pose.heading = (0.0f64 - 1.0).atan2(5.0 - 2.0);
        assert!(!bug.wants_control(&clear.percept(), &m));
    }
}
