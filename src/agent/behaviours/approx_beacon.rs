//! ApproxBeacon: when the beacon is not visible, head for its triangulated estimate (see
//! `triangulation`), while the way there is clear and the estimate is not reached.

use crate::agent::arbiter::Behaviour;
use crate::agent::behaviours::steer_towards;
use crate::agent::memory::Memory;
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

#[derive(Debug, Default)]
pub struct ApproxBeacon;

impl ApproxBeacon {
    pub fn new() -> ApproxBeacon {
        ApproxBeacon
    }
}

impl Behaviour for ApproxBeacon {
    fn name(&self) -> &'static str {
        "approx-beacon"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        if m.exploring() || m.beacon_bearing.is_some() {
            return false;
        }
        let t = &m.tuning;
        m.goal().is_some_and(|g| {
            g.distance
                .is_some_and(|d| d > t.approx_beacon.arrive_distance)
                && (g.bearing.abs() > t.steer.rotate_bearing
                    || p.clear_towards(g.bearing, t.beacon.clear_distance))
        })
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let bearing = m.goal().map_or(0.0, |g| g.bearing);
        steer_towards(bearing, p.front(), &m.tuning)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::triangulation::BearingRay;

    fn with_estimate_at(m: &mut Memory, x: f64, y: f64) {
        for (rx, ry) in [(0.0, -4.0), (0.0, 4.0)] {
            m.beacon.add(BearingRay {
                x: rx,
                y: ry,
                direction: (y - ry).atan2(x - rx),
            });
        }
    }

    #[test]
    fn heads_for_the_estimate_when_the_beacon_is_hidden() {
        let scene = Scene::new(5).build();
        let mut m = scene.memory();
        with_estimate_at(&mut m, 5.0, 5.0);
        let mut b = ApproxBeacon::new();
        assert!(b.wants_control(&scene.percept(), &m));
        // Estimate at 45° to the left: arc left.
        let (l, r) = wheels(&b.command(&scene.percept(), &mut m));
        assert!((r - l - m.tuning.steer.turn_gain * std::f64::consts::FRAC_PI_4).abs() < 1e-9);
    }

    #[test]
    fn visible_beacon_reached_estimate_or_blocked_way_stand_down() {
        let seen = Scene::new(5).beacon_deg(10.0).build();
        let mut m = seen.memory();
        with_estimate_at(&mut m, 5.0, 0.0);
        assert!(!ApproxBeacon::new().wants_control(&seen.percept(), &m));

        let hidden = Scene::new(5).build();
        let mut m = hidden.memory();
        with_estimate_at(&mut m, 0.3, 0.0);
        assert!(!ApproxBeacon::new().wants_control(&hidden.percept(), &m));

        let blocked = Scene::new(5).distances([0.5, 3.0, 3.0, 3.0]).build();
        let mut m = blocked.memory();
        with_estimate_at(&mut m, 6.0, 0.0);
        assert!(!ApproxBeacon::new().wants_control(&blocked.percept(), &m));
    }
}
