//! EscapeLoop: a coarse memory of visited places breaks loops. The agent counts entries into
//! cells of a coarse grid; when a cell has been entered `escape_loop.entries` times (and every multiple),
//! a loop is declared: the wall followers flip side, the beacon seekers stand down for a while,
//! and this behaviour heads for the least-entered neighbouring cell whenever the way is open.

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::steer_towards;
use crate::agent::memory::Memory;
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

#[derive(Debug, Default)]
pub struct EscapeLoop;

impl EscapeLoop {
    pub fn new() -> EscapeLoop {
        EscapeLoop
    }
}

/// Record the robot's position in the visited grid; on a loop, switch the memory to exploring.
/// Called by the agent every new cycle.
pub fn note_visit(m: &mut Memory) {
    let Some(entries) = m.visited.visit(m.pose.x, m.pose.y) else {
        return;
    };
    let every = m.tuning.escape_loop.entries.max(1);
    if entries >= every && entries % every == 0 {
        m.loops_detected += 1;
        m.side_bias = m.side_bias.flipped();
        m.explore_until = m.cycle.saturating_add(m.tuning.escape_loop.explore_cycles);
        m.explore_point = Some(m.visited.least_visited_neighbour(m.pose.x, m.pose.y));
    }
}

impl Behaviour for EscapeLoop {
    fn name(&self) -> &'static str {
        "escape-loop"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let t = &m.tuning;
        let Some((x, y)) = m.explore_point else {
            return false;
        };
        m.exploring() && p.clear_towards(m.pose.bearing_to(x, y), t.follow_wall.engage_distance)
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        if let Some((x, y)) = m.explore_point
            && m.pose.distance_to(x, y) < 0.5 * m.tuning.escape_loop.visited_cell
        {
            // Reached: on to the next least-visited place.
            m.explore_point = Some(m.visited.least_visited_neighbour(m.pose.x, m.pose.y));
        }
        let bearing = m
            .explore_point
            .map_or(0.0, |(x, y)| m.pose.bearing_to(x, y));
        steer_towards(bearing, p.front(), &m.tuning)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::memory::Side;

    #[test]
    fn fourth_entry_declares_a_loop_and_points_to_new_ground() {
        let scene = Scene::new(100).build();
        let mut m = scene.memory();
        let mut loops = Vec::new();
        // Orbit between two cells; every entry of (0,0) counts.
        for k in 0..8 {
            m.pose.x = if k % 2 == 0 { 1.0 } else { 3.0 };
            m.pose.y = 1.0;
            note_visit(&mut m);
            loops.push(m.loops_detected);
        }
        assert_eq!(loops, vec![0, 0, 0, 0, 0, 0, 1, 2]);
        assert_eq!(m.side_bias, Side::Left, "flipped twice");
        assert_eq!(m.explore_until, 250);
        // From cell (1,0) the first never-entered neighbour is (0,-1).
        assert_eq!(m.explore_point, Some((1.0, -1.0)));
    }

    #[test]
    fn heads_for_the_explore_point_while_exploring_on_an_open_way() {
        let scene = Scene::new(100).build();
        let mut m = scene.memory();
        m.explore_until = 200;
        m.explore_point = Some((0.0, 3.0));
        let mut e = EscapeLoop::new();
        assert!(e.wants_control(&scene.percept(), &m));
        // 90° left: beyond the rotate bearing, so it turns in place.
        assert_eq!(
            wheels(&e.command(&scene.percept(), &mut m)),
            (-0.125, 0.125)
        );
        m.cycle = 200;
        assert!(!e.wants_control(&scene.percept(), &m), "exploring over");
        m.cycle = 150;
        let walled = Scene::new(150).distances([3.0, 0.3, 3.0, 3.0]).build();
        assert!(
            !e.wants_control(&walled.percept(), &m),
            "a wall beside: FollowWall's job"
        );
    }
}
