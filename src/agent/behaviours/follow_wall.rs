//! FollowWall: keeps a set distance to the wall on one side with a PD controller, rotating away
//! at corners (wall ahead) and turning towards the wall side at openings (wall lost). After a long
//! stretch on one wall it lets go for a while, so that the open middle gets explored too.
//! `follow_step` is the controller, shared with WallBug and GiveWay.

use crate::agent::arbiter::Behaviour;
use crate::agent::memory::{Memory, Side};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

/// One cycle of wall following with the wall on `side`.
pub fn follow_step(p: &Percept, m: &mut Memory, side: Side) -> Command {
    let t = &m.tuning;
    let s = side.sign();
    let side_distance = match side {
        Side::Left => p.left(),
        Side::Right => p.right(),
    };
    if p.front() < t.follow_wall.corner_distance {
        m.wall_error = None;
        return Command::rotate(-s * t.avoid.turn_rate);
    }
    if side_distance > 2.0 * t.follow_wall.engage_distance {
        m.wall_error = None;
        // No wall on the side: an obstacle ahead is met by turning away (it becomes the wall),
        // otherwise it is an opening to turn into.
        let away = if p.front() < t.follow_wall.engage_distance {
            -1.0
        } else {
            1.0
        };
        return Command::arc(t.speed.careful, away * s * t.follow_wall.opening_turn);
    }
    let error = side_distance - t.follow_wall.set_distance;
    let change = m.wall_error.map_or(0.0, |previous| error - previous);
    m.wall_error = Some(error);
    let turn = (s * (t.follow_wall.kp * error + t.follow_wall.kd * change))
        .clamp(-t.follow_wall.max_turn, t.follow_wall.max_turn);
    let speed = if p.front() < 2.0 * t.follow_wall.engage_distance {
        t.speed.careful
    } else {
        t.speed.cruise
    };
    Command::arc(speed, turn)
}

#[derive(Debug, Default)]
pub struct FollowWall {
    side: Option<Side>,
    lost_for: u32,
    loops_seen: u32,
    /// Cycle the current stretch of following began.
    since: u32,
    /// Does not engage before this cycle.
    cooldown_until: u32,
}

impl FollowWall {
    pub fn new() -> FollowWall {
        FollowWall::default()
    }
}

impl Behaviour for FollowWall {
    fn name(&self) -> &'static str {
        "follow-wall"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let t = &m.tuning;
        if m.last_behaviour != Some(self.name()) {
            self.side = None;
        }
        if m.loops_detected != self.loops_seen {
            // A loop: follow the other wall from now on.
            self.loops_seen = m.loops_detected;
            self.side = self.side.map(Side::flipped);
        }
        let engage = t.follow_wall.engage_distance;
        let (left, right, front) = (p.left(), p.right(), p.front());
        if self.side.is_some() && m.cycle.saturating_sub(self.since) > t.follow_wall.max_cycles {
            self.side = None;
            self.cooldown_until = m.cycle.saturating_add(t.follow_wall.cooldown_cycles);
        }
        match self.side {
            Some(side) => {
                let wall = match side {
                    Side::Left => left,
                    Side::Right => right,
                };
                if wall < 2.0 * engage || front < engage {
                    self.lost_for = 0;
                } else {
                    self.lost_for += 1;
                }
                if self.lost_for > t.follow_wall.lost_cycles {
                    self.side = None;
                    return false;
                }
                true
            }
            None if left.min(right).min(front) < engage && m.cycle >= self.cooldown_until => {
                self.lost_for = 0;
                self.since = m.cycle;
                self.side = Some(if (left - right).abs() < 0.1 {
                    m.side_bias
                } else if left < right {
                    Side::Left
                } else {
                    Side::Right
                });
                true
            }
            None => false,
        }
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let side = self.side.unwrap_or(m.side_bias);
        follow_step(p, m, side)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};

    #[test]
    fn engages_on_the_nearer_wall_and_steers_back_to_the_set_distance() {
        let scene = Scene::new(3).distances([3.0, 0.6, 3.0, 3.0]).build();
        let mut f = FollowWall::new();
        let mut m = scene.memory();
        assert!(f.wants_control(&scene.percept(), &m));
        let (l, r) = wheels(&f.command(&scene.percept(), &mut m));
        // Left wall 0.15 too far: turn left by kp·0.15.
        assert!((r - l - 0.25 * 0.15).abs() < 1e-12);
        m.last_behaviour = Some("follow-wall");
        // Next cycle the wall is 0.05 closer: the D term brakes the turn.
        let scene = Scene::new(4).distances([3.0, 0.55, 3.0, 3.0]).build();
        assert!(f.wants_control(&scene.percept(), &m));
        let (l, r) = wheels(&f.command(&scene.percept(), &mut m));
        assert!((r - l - (0.25 * 0.1 + 0.6 * -0.05)).abs() < 1e-12);
    }

    #[test]
    fn corner_rotates_away_and_opening_turns_towards_the_wall() {
        let mut m = Scene::new(3).build().memory();
        let corner = Scene::new(3).distances([0.4, 3.0, 0.5, 3.0]).build();
        assert_eq!(
            wheels(&follow_step(&corner.percept(), &mut m, Side::Right)),
            (-0.125, 0.125)
        );
        let opening = Scene::new(3).build();
        let (l, r) = wheels(&follow_step(&opening.percept(), &mut m, Side::Right));
        assert!((l - r - 0.12).abs() < 1e-12, "arcs right");
    }

    #[test]
    fn lets_go_after_losing_the_wall_and_flips_on_loops() {
        let near = Scene::new(3).distances([3.0, 3.0, 0.5, 3.0]).build();
        let mut f = FollowWall::new();
        let mut m = near.memory();
        assert!(f.wants_control(&near.percept(), &m));
        assert_eq!(f.side, Some(Side::Right));
        m.last_behaviour = Some("follow-wall");
        m.loops_detected = 1;
        assert!(f.wants_control(&near.percept(), &m));
        assert_eq!(f.side, Some(Side::Left));
        let open = Scene::new(4).build();
        let kept = (0..30)
            .filter(|_| f.wants_control(&open.percept(), &m))
            .count();
        assert_eq!(kept, 24, "keeps looking for follow_wall.lost_cycles");
    }

    #[test]
    fn lets_go_after_a_long_stretch_and_cools_down() {
        let near = Scene::new(3).distances([3.0, 3.0, 0.5, 3.0]).build();
        let mut f = FollowWall::new();
        let mut m = near.memory();
        m.cycle = 100;
        assert!(f.wants_control(&near.percept(), &m));
        m.last_behaviour = Some("follow-wall");
        m.cycle = 220;
        assert!(f.wants_control(&near.percept(), &m));
        m.cycle = 221;
        assert!(!f.wants_control(&near.percept(), &m));
        m.cycle = 280;
        assert!(!f.wants_control(&near.percept(), &m));
        m.cycle = 281;
        assert!(f.wants_control(&near.percept(), &m));
    }
}
