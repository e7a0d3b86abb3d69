//! Avoid: moving forward with an obstacle very close → stop and rotate towards the freer
//! side, keeping the chosen side until the way ahead is clear.
//!
//! A collision keeps it in control for `avoid.collision_cycles`, backing straight away from the
//! contact: the simulator refuses any move that ends within the robot's radius of a wall, so a
//! robot touching a corner stays pinned while it rotates (motor noise gives every rotation a
//! little translation, often towards the corner) and only a translation away frees it. When the
//! contact's side is unknown (between the cones, while rotating) it rotates as before.

use crate::agent::arbiter::Behaviour;
use crate::agent::memory::{Memory, Side};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

#[derive(Debug, Default)]
pub struct Avoid {
    /// The side it is turning to, kept while it stays in control.
    turning: Option<Side>,
    /// Keeps control until this cycle after a collision.
    hold_until: u32,
    /// After a collision with a known contact: +1 drives forward (contact behind), −1 backs.
    escape: Option<f64>,
}

impl Avoid {
    pub fn new() -> Avoid {
        Avoid::default()
    }
}

impl Behaviour for Avoid {
    fn name(&self) -> &'static str {
        "avoid"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let t = &m.tuning;
        if p.colliding() {
            self.hold_until = m.cycle.saturating_add(t.avoid.collision_cycles);
            self.escape = m
                .contact_bearing
                .map(|b| if b.cos() > 0.0 { -1.0 } else { 1.0 });
        }
        // A disc turning in place does not run into anything: only a robot moving forward
        // needs stopping (and letting it turn avoids undoing the turn of the behaviour below).
        let moving = 0.5 * (m.wheel_outputs.0 + m.wheel_outputs.1) > t.avoid.min_speed;
        let close = (moving
            && (p.front() < t.avoid.front_distance
                || p.left() < t.avoid.side_distance
                || p.right() < t.avoid.side_distance))
            || m.cycle < self.hold_until;
        if !close {
            self.turning = None;
            self.escape = None;
        }
        close
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let t = &m.tuning;
        if m.cycle < self.hold_until
            && let Some(direction) = self.escape
        {
            let room = if direction > 0.0 { p.front() } else { p.back() };
            if room > t.avoid.front_distance {
                m.wall_error = None;
                return Command::forward(direction * t.speed.careful);
            }
        }
        let side = *self.turning.get_or_insert_with(|| {
            if p.left() >= p.right() {
                Side::Left
            } else {
                Side::Right
            }
        });
        m.wall_error = None;
        Command::rotate(side.sign() * m.tuning.avoid.turn_rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};

    #[test]
    fn close_front_rotates_towards_the_freer_side_and_keeps_it() {
        let scene = Scene::new(7).distances([0.2, 0.5, 1.5, 3.0]).build();
        let mut avoid = Avoid::new();
        let mut m = scene.memory();
        m.wheel_outputs = (0.1, 0.1);
        let p = scene.percept();
        assert!(avoid.wants_control(&p, &m));
        assert_eq!(wheels(&avoid.command(&p, &mut m)), (0.125, -0.125));
        // Left becomes freer while turning: it keeps turning right.
        let scene = Scene::new(8).distances([0.22, 2.0, 1.0, 3.0]).build();
        let p = scene.percept();
        assert!(avoid.wants_control(&p, &m));
        assert_eq!(wheels(&avoid.command(&p, &mut m)), (0.125, -0.125));
    }

    #[test]
    fn turning_in_place_by_a_wall_is_left_to_the_behaviour_turning() {
        let scene = Scene::new(7).distances([0.2, 0.1, 1.5, 3.0]).build();
        let mut m = scene.memory();
        m.wheel_outputs = (-0.1, 0.1);
        assert!(!Avoid::new().wants_control(&scene.percept(), &m));
        m.wheel_outputs = (0.02, 0.05);
        assert!(
            Avoid::new().wants_control(&scene.percept(), &m),
            "creeping on"
        );
    }

    #[test]
    fn clear_way_or_a_far_collision_is_not_its_business() {
        let scene = Scene::new(7).distances([0.8, 0.5, 0.5, 0.1]).build();
        let mut m = scene.memory();
        m.wheel_outputs = (0.1, 0.1);
        assert!(!Avoid::new().wants_control(&scene.percept(), &m));
        let scene = Scene::new(7)
            .distances([0.5, 2.0, 0.3, 2.0])
            .collision()
            .build();
        let mut avoid = Avoid::new();
        let mut m = scene.memory();
        assert!(avoid.wants_control(&scene.percept(), &m));
        assert_eq!(
            wheels(&avoid.command(&scene.percept(), &mut m)),
            (-0.125, 0.125)
        );
    }

    #[test]
    fn a_collision_backs_straight_away_from_a_contact_ahead_and_drives_off_one_behind() {
        // Pinned by a corner at the front right: rotating cannot free it, backing does.
        let scene = Scene::new(7)
            .distances([0.6, 2.0, 0.05, 2.0])
            .collision()
            .build();
        let mut m = scene.memory();
        m.contact_bearing = scene.percept().contact_bearing(0.0, 0.01, 0.3);
        let mut avoid = Avoid::new();
        assert!(avoid.wants_control(&scene.percept(), &m));
        assert_eq!(
            wheels(&avoid.command(&scene.percept(), &mut m)),
            (-0.08, -0.08)
        );
        // Free again: it keeps backing for `avoid.collision_cycles`, then lets go.
        let free = Scene::new(8).distances([0.8, 2.0, 0.4, 2.0]).build();
        m.cycle = 8;
        m.contact_bearing = None;
        assert!(avoid.wants_control(&free.percept(), &m));
        assert_eq!(
            wheels(&avoid.command(&free.percept(), &mut m)),
            (-0.08, -0.08)
        );
        m.cycle = 7 + m.tuning.avoid.collision_cycles;
        assert!(!avoid.wants_control(&free.percept(), &m));

        // A contact behind: forward.
        let behind = Scene::new(20)
            .distances([2.0, 2.0, 2.0, 0.02])
            .collision()
            .build();
        let mut m = behind.memory();
        m.contact_bearing = behind.percept().contact_bearing(-0.05, 0.01, 0.3);
        assert!(avoid.wants_control(&behind.percept(), &m));
        assert_eq!(
            wheels(&avoid.command(&behind.percept(), &mut m)),
            (0.08, 0.08)
        );

        // A contact ahead with no room behind: it rotates instead.
        let boxed = Scene::new(30)
            .distances([0.05, 2.0, 0.5, 0.1])
            .collision()
            .build();
        let mut m = boxed.memory();
        m.contact_bearing = boxed.percept().contact_bearing(0.0, 0.01, 0.3);
        assert_eq!(m.contact_bearing, Some(0.0));
        assert!(avoid.wants_control(&boxed.percept(), &m));
        assert_eq!(
            wheels(&avoid.command(&boxed.percept(), &mut m)),
            (-0.125, 0.125)
        );
    }
}
