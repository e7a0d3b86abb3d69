//! Beacon: the beacon is visible and the IR sensors say the way towards it is clear → head
//! for it.

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::steer_towards;
use crate::agent::memory::Memory;
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

#[derive(Debug, Default)]
pub struct Beacon;

impl Beacon {
    pub fn new() -> Beacon {
        Beacon
    }
}

impl Behaviour for Beacon {
    fn name(&self) -> &'static str {
        "beacon"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        if m.exploring() {
            return false;
        }
        let t = &m.tuning;
        m.beacon_bearing.is_some_and(|b| {
            // Turning on the spot towards a beacon behind is always possible.
            b.abs() > t.steer.rotate_bearing || p.clear_towards(b, t.beacon.clear_distance)
        })
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let bearing = m.beacon_bearing.unwrap_or(0.0);
        steer_towards(bearing, p.front(), &m.tuning)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};

    #[test]
    fn heads_for_a_visible_beacon_on_a_clear_way() {
        let scene = Scene::new(5).beacon_deg(20.0).build();
        let mut b = Beacon::new();
        let mut m = scene.memory();
        assert!(b.wants_control(&scene.percept(), &m));
        let (l, r) = wheels(&b.command(&scene.percept(), &mut m));
        let bearing = 20f64.to_radians();
        assert!(
            (r - l - m.tuning.steer.turn_gain * bearing).abs() < 1e-12,
            "turns left by gain·bearing"
        );
        assert!((l + r) / 2.0 > 0.08, "drives on");
    }

    #[test]
    fn blocked_way_or_no_beacon_or_exploring_stands_down() {
        let blocked = Scene::new(5)
            .beacon_deg(50.0)
            .distances([3.0, 0.4, 3.0, 3.0])
            .build();
        assert!(!Beacon::new().wants_control(&blocked.percept(), &blocked.memory()));
        let unseen = Scene::new(5).build();
        assert!(!Beacon::new().wants_control(&unseen.percept(), &unseen.memory()));
        let seen = Scene::new(5).beacon_deg(0.0).build();
        let mut m = seen.memory();
        m.explore_until = 10;
        assert!(!Beacon::new().wants_control(&seen.percept(), &m));
    }

    #[test]
    fn beacon_behind_rotates_in_place() {
        let scene = Scene::new(5)
            .beacon_deg(-150.0)
            .distances([0.5, 3.0, 3.0, 0.3])
            .build();
        let mut b = Beacon::new();
        let mut m = scene.memory();
        assert!(b.wants_control(&scene.percept(), &m));
        assert_eq!(
            wheels(&b.command(&scene.percept(), &mut m)),
            (0.125, -0.125)
        );
    }
}
