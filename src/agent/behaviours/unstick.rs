//! Unstick: the robot has not moved out of a small disc for a while (two behaviours undoing each
//! other's rotation at a corner, a beacon pulling it back against the wall Avoid turns it away
//! from, a wedge against a corner): turn to the freest direction, drive out, and let the beacon
//! seekers stand down for a while so the explorers take it elsewhere. Driving out ends early
//! when the front closes in or the robot collides (a team-mate beside it that the front sensor
//! does not see): Avoid below knows how to back away from a contact.

use crate::agent::arbiter::Behaviour;
use crate::agent::memory::{Memory, Side};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Watching: the pose and cycle where the robot last left the stuck disc.
    Watching,
    /// Rotating in place towards the freer side, since the cycle.
    Turning { side: Side, since: u32 },
    /// Driving out, since the cycle.
    Driving { since: u32 },
}

#[derive(Debug)]
pub struct Unstick {
    phase: Phase,
    anchor: (f64, f64, u32),
    escapes: u32,
}

impl Default for Unstick {
    fn default() -> Self {
        Unstick {
            phase: Phase::Watching,
            anchor: (0.0, 0.0, 0),
            escapes: 0,
        }
    }
}

impl Unstick {
    pub fn new() -> Unstick {
        Unstick::default()
    }

    fn rearm(&mut self, m: &Memory) {
        self.phase = Phase::Watching;
        self.anchor = (m.pose.x, m.pose.y, m.cycle);
    }
}

impl Behaviour for Unstick {
    fn name(&self) -> &'static str {
        "unstick"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let t = &m.tuning;
        if !m.on_the_move() || m.cycle <= m.holding_until {
            self.rearm(m);
            return false;
        }
        match self.phase {
            Phase::Watching => {
                let (ax, ay, since) = self.anchor;
                if m.pose.distance_to(ax, ay) > t.unstick.stuck_radius {
                    self.rearm(m);
                    return false;
                }
                if m.cycle.saturating_sub(since) < t.unstick.stuck_cycles {
                    return false;
                }
                self.escapes += 1;
                let freer = if p.left() >= p.right() {
                    Side::Left
                } else {
                    Side::Right
                };
                // Alternate the side on repeated escapes so a symmetric trap cannot hold it.
                let side = if self.escapes.is_multiple_of(2) {
                    freer.flipped()
                } else {
                    freer
                };
                self.phase = Phase::Turning {
                    side,
                    since: m.cycle,
                };
                true
            }
            Phase::Turning { .. } => true,
            Phase::Driving { since } => {
                if m.cycle.saturating_sub(since) >= t.unstick.drive_cycles
                    || p.front() < t.avoid.front_distance
                    || p.colliding()
                {
                    self.rearm(m);
                    return false;
                }
                true
            }
        }
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let t = m.tuning.clone();
        if let Phase::Turning { side, since } = self.phase {
            let turned_enough = m.cycle.saturating_sub(since) >= t.unstick.min_turn_cycles;
            if (turned_enough && p.front() > t.unstick.clear_distance)
                || m.cycle.saturating_sub(since) >= t.unstick.max_turn_cycles
            {
                self.phase = Phase::Driving { since: m.cycle };
                m.side_bias = m.side_bias.flipped();
                m.explore_until = m.cycle.saturating_add(t.unstick.explore_cycles);
                m.explore_point = None;
            } else {
                m.wall_error = None;
                return Command::rotate(side.sign() * t.avoid.turn_rate);
            }
        }
        m.wall_error = None;
        Command::forward(t.speed.careful)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::memory::FinishPhase;

    #[test]
    fn standing_still_for_too_long_turns_to_the_freer_side_then_drives_out() {
        let scene = Scene::new(0).distances([0.3, 0.4, 2.0, 3.0]).build();
        let mut u = Unstick::new();
        let mut m = scene.memory();
        let p = scene.percept();
        let stuck = m.tuning.unstick.stuck_cycles;
        assert!(!u.wants_control(&p, &m));
        m.cycle = stuck - 1;
        assert!(!u.wants_control(&p, &m), "not yet");
        m.cycle = stuck;
        assert!(u.wants_control(&p, &m));
        assert_eq!(
            wheels(&u.command(&p, &mut m)),
            (0.125, -0.125),
            "right is freer"
        );
        // Front opens after the minimum turn: drive out, beacon seekers stand down.
        let open = Scene::new(0).distances([2.0, 0.4, 2.0, 3.0]).build();
        m.cycle = stuck + m.tuning.unstick.min_turn_cycles;
        assert!(u.wants_control(&open.percept(), &m));
        assert_eq!(wheels(&u.command(&open.percept(), &mut m)), (0.08, 0.08));
        assert!(m.exploring());
        m.cycle += m.tuning.unstick.drive_cycles;
        assert!(!u.wants_control(&open.percept(), &m), "done driving");
    }

    #[test]
    fn driving_out_stops_at_a_collision() {
        // Driving out into a team-mate beside it (the front sensor sees nothing): it once kept
        // pushing for the whole drive; a collision hands over to Avoid at once.
        let boxed = Scene::new(0).distances([0.3, 0.4, 2.0, 3.0]).build();
        let mut u = Unstick::new();
        let mut m = boxed.memory();
        m.cycle = m.tuning.unstick.stuck_cycles;
        assert!(u.wants_control(&boxed.percept(), &m));
        u.command(&boxed.percept(), &mut m);
        let open = Scene::new(0).distances([2.0, 0.4, 2.0, 3.0]).build();
        m.cycle += m.tuning.unstick.min_turn_cycles;
        assert!(u.wants_control(&open.percept(), &m));
        assert_eq!(wheels(&u.command(&open.percept(), &mut m)), (0.08, 0.08));
        m.cycle += 1;
        assert!(u.wants_control(&open.percept(), &m), "still driving out");
        let bumped = Scene::new(0)
            .distances([2.0, 0.4, 2.0, 3.0])
            .collision()
            .build();
        m.cycle += 1;
        assert!(
            !u.wants_control(&bumped.percept(), &m),
            "a collision ends it"
        );
    }

    #[test]
    fn holding_still_on_purpose_is_not_being_stuck() {
        let scene = Scene::new(0).distances([0.3, 0.4, 2.0, 3.0]).build();
        let mut u = Unstick::new();
        let mut m = scene.memory();
        let stuck = m.tuning.unstick.stuck_cycles;
        // MakeWay holds the robot still until cycle `stuck + 10`.
        m.holding_until = stuck + 10;
        for cycle in 0..=stuck + 10 {
            m.cycle = cycle;
            assert!(!u.wants_control(&scene.percept(), &m), "cycle {cycle}");
        }
        // The stuck clock starts when the hold ends.
        m.cycle = 2 * stuck + 9;
        assert!(!u.wants_control(&scene.percept(), &m));
        m.cycle = 2 * stuck + 10;
        assert!(u.wants_control(&scene.percept(), &m));
    }

    #[test]
    fn moving_robot_or_finishing_robot_is_left_alone() {
        let scene = Scene::new(0).build();
        let mut u = Unstick::new();
        let mut m = scene.memory();
        let p = scene.percept();
        for step in 0..200u32 {
            m.cycle = step;
            m.pose.x = f64::from(step) * 0.05;
            assert!(!u.wants_control(&p, &m));
        }
        m.finish = FinishPhase::Visiting {
            since: 200,
            target: 0,
        };
        m.cycle = 1000;
        assert!(!u.wants_control(&p, &m));
    }

    #[test]
    fn a_teammate_that_finished_does_not_keep_it_stuck() {
        // Two robots face to face near the target, one of them hearing a third that finished:
        // it must still break the standoff (it once stood down for good after such a message).
        let scene = Scene::new(0).distances([0.3, 0.4, 2.0, 3.0]).build();
        let mut u = Unstick::new();
        let mut m = scene.memory();
        m.finished_heard_at = Some(0);
        assert!(!u.wants_control(&scene.percept(), &m));
        m.cycle = m.tuning.unstick.stuck_cycles;
        assert!(u.wants_control(&scene.percept(), &m));
    }
}
