//! GiveWay: robots that finished park on the target for good and say so (see `finish`). When such
//! a message was heard recently and an obstacle sits between the robot and the beacon, it is
//! taken for parked robots: go round them (wall following around the cluster) until the way to
//! the beacon opens from another side; after a long time without an opening, wait in place rather
//! than keep bumping (every robot collision costs penalty points).

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::follow_wall::follow_step;
use crate::agent::memory::{Memory, Side};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

/// Near the target means within this distance of the estimate, when there is one.
const NEAR_TARGET: f64 = 4.0;

#[derive(Debug, Default)]
pub struct GiveWay {
    going_round: Option<(Side, u32)>,
}

impl GiveWay {
    pub fn new() -> GiveWay {
        GiveWay::default()
    }
}

impl Behaviour for GiveWay {
    fn name(&self) -> &'static str {
        "give-way"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        let t = &m.tuning;
        let goal = m.goal();
        let Some(goal) = goal.filter(|_| m.finished_robot_nearby() && p.on_target().is_none())
        else {
            self.going_round = None;
            return false;
        };
        let towards_goal = goal.bearing.abs() < t.steer.rotate_bearing;
        let obstacle = p.distance_towards(goal.bearing);
        if self.going_round.is_some() {
            if towards_goal && obstacle > t.beacon.clear_distance {
                self.going_round = None;
                return false;
            }
            return true;
        }
        let near = goal.distance.is_none_or(|d| d < NEAR_TARGET);
        if near && towards_goal && obstacle < t.give_way.distance {
            self.going_round = Some((m.side_bias, m.cycle));
            return true;
        }
        false
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let Some((side, since)) = self.going_round else {
            return Command::idle();
        };
        if m.cycle.saturating_sub(since) > m.tuning.give_way.max_cycles {
            return Command::brake();
        }
        follow_step(p, m, side)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::motion::Drive;
    use crate::agent::words::{TeamTag, Word, encode};

    #[test]
    fn goes_round_a_parked_robot_only_after_hearing_it_finished() {
        let scene = Scene::new(50)
            .beacon_deg(5.0)
            .distances([0.6, 3.0, 3.0, 3.0])
            .build();
        let mut g = GiveWay::new();
        let mut m = scene.memory();
        assert!(!g.wants_control(&scene.percept(), &m), "nobody finished");
        m.finished_heard_at = Some(45);
        assert!(g.wants_control(&scene.percept(), &m));
        // Going round with the parked robot on the left, turning out right at first.
        let (l, r) = wheels(&g.command(&scene.percept(), &mut m));
        assert!(l > r);
        // The way opens: it lets Beacon drive in.
        let open = Scene::new(51).beacon_deg(5.0).build();
        m.cycle = 51;
        assert!(!g.wants_control(&open.percept(), &m));
    }

    #[test]
    fn waits_after_going_round_too_long() {
        let scene = Scene::new(50)
            .beacon_deg(0.0)
            .distances([0.5, 3.0, 3.0, 3.0])
            .heard(3, &encode(TeamTag::default(), Word::Finished))
            .build();
        let mut g = GiveWay::new();
        let mut m = scene.memory();
        m.finished_heard_at = Some(50);
        assert!(g.wants_control(&scene.percept(), &m));
        m.cycle = 351;
        m.finished_heard_at = Some(350);
        assert!(g.wants_control(&scene.percept(), &m));
        assert_eq!(g.command(&scene.percept(), &mut m).drive, Drive::Brake);
    }
}
