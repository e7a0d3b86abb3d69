//! Holding at home: a robot that has heard a team-mate stands at home without EndLed until just
//! before SimTime (a FINISHED robot never moves again, a holding one can still step aside), and
//! steps aside for a jammed team-mate close by where standing at home cuts the way
//! (`OccupancyMap::cuts_the_way`). Measured in docs/team.md, "Holding at home".

use super::{done, out_of_time};
use crate::agent::memory::{FinishPhase, Memory, StepAside};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;
use crate::protocol::IR_SENSOR_COUNT;

/// Home: hold (`FinishTuning::hold_at_home`) when team-mates may still need the way, else end.
/// An untimed run never holds: nothing would end it.
pub(super) fn hold_or_end(m: &mut Memory) -> Command {
    let timed = m.params.sim_time > 0;
    if m.tuning.finish.hold_at_home && m.team_mate_heard && timed && !out_of_time(m) {
        m.finish = FinishPhase::Holding;
        return Command::brake();
    }
    done(m)
}

/// The place to step aside to is at least this far from the start, and at most this far by way.
const ASIDE_AWAY: f64 = 1.5;
const ASIDE_REACH: f64 = 6.0;

/// Holding at home: EndLed just before SimTime; before that, step aside for a jammed team-mate
/// close by when standing here cuts the way (Plan drives there and back, as on the way home).
pub(super) fn holding(p: &Percept, m: &mut Memory) -> Command {
    if out_of_time(m) {
        return done(m);
    }
    let t = &m.tuning.finish;
    let asked = m
        .any_jam_heard_at
        .is_some_and(|heard| m.cycle.saturating_sub(heard) <= ASKED_WITHIN);
    let close = (0..IR_SENSOR_COUNT).any(|i| p.distance(i) < t.hold_yield_near);
    let time_left = m.cycle.saturating_add(t.hold_yield_margin) < m.params.sim_time;
    if asked
        && close
        && time_left
        && m.map.cuts_the_way(0.0, 0.0)
        && let Some((x, y)) =
            m.map
                .place_to_wait((m.pose.x, m.pose.y), (0.0, 0.0), ASIDE_AWAY, ASIDE_REACH)
    {
        m.stepping_aside = Some(StepAside {
            x,
            y,
            until: m.cycle.saturating_add(t.hold_yield_cycles),
        });
        m.finish = FinishPhase::Homing { since: m.cycle };
    }
    Command::brake()
}

/// A jam heard this many cycles ago still asks a holding robot to step aside.
const ASKED_WITHIN: u32 = 3;

/// Stepped aside and there: wait.
pub(super) fn aside_there(m: &Memory) -> bool {
    m.stepping_aside
        .is_some_and(|a| m.pose.distance_to(a.x, a.y) < ASIDE_TOLERANCE)
}

/// Within this distance of the place it stepped aside to, it stands still.
const ASIDE_TOLERANCE: f64 = 0.4;

#[cfg(test)]
mod tests {
    use super::super::{END_BEFORE_SIMTIME, Finish};
    use super::*;
    use crate::agent::arbiter::Behaviour;
    use crate::agent::behaviours::testkit::{Scene, wheels};

    /// A map seen all round home: walls where `wall` says, floor elsewhere.
    fn seen(m: &mut Memory, wall: impl Fn(f64, f64) -> bool) {
        for ix in -40..=40 {
            for iy in -40..=40 {
                let (x, y) = m.map.centre((ix, iy));
                m.map.add((ix, iy), if wall(x, y) { 12 } else { -12 });
            }
        }
    }

    /// Home in a corridor 2 wide that opens at x = 3 into a room.
    fn corridor_home(x: f64, y: f64) -> bool {
        let corridor = x <= 3.0 && y.abs() <= 1.0;
        let room = x > 3.0 && x < 9.0 && y.abs() < 4.0;
        !(corridor || room)
    }

    /// Home, still: a team robot holds without EndLed; a lone one ends.
    fn arrived(scene: &Scene, team: bool) -> (Memory, Command) {
        let mut m = scene.memory();
        m.params.sim_time = 1800;
        m.team_mate_heard = team;
        m.finish = FinishPhase::Arriving {
            since: 990,
            braking: true,
        };
        let c = Finish::new().command(&scene.percept(), &mut m);
        (m, c)
    }

    #[test]
    fn a_team_robot_holds_at_home_and_ends_just_before_simtime() {
        let scene = Scene::new(1000).distances([2.0, 2.0, 2.0, 2.0]).build();
        let (lone, c) = arrived(&scene, false);
        assert_eq!(c.end_led, Some(true));
        assert_eq!(lone.finish, FinishPhase::Done);
        let (mut m, c) = arrived(&scene, true);
        assert_eq!(c.end_led, None, "no EndLed yet");
        assert_eq!(m.finish, FinishPhase::Holding);
        let mut finish = Finish::new();
        assert!(finish.wants_control(&scene.percept(), &m));
        assert_eq!(
            wheels(&finish.command(&scene.percept(), &mut m)),
            (0.0, 0.0)
        );
        m.cycle = 1800 - END_BEFORE_SIMTIME;
        assert_eq!(finish.command(&scene.percept(), &mut m).end_led, Some(true));
        assert_eq!(m.finish, FinishPhase::Done);
        // An untimed run has no end to hold until.
        let mut m = scene.memory();
        m.params.sim_time = 0;
        m.team_mate_heard = true;
        m.finish = FinishPhase::Arriving {
            since: 990,
            braking: true,
        };
        assert_eq!(finish.command(&scene.percept(), &mut m).end_led, Some(true));
        // With holding off, a team robot ends at once too.
        let mut m = scene.memory();
        m.tuning.finish.hold_at_home = false;
        m.team_mate_heard = true;
        m.finish = FinishPhase::Arriving {
            since: 990,
            braking: true,
        };
        assert_eq!(finish.command(&scene.percept(), &mut m).end_led, Some(true));
    }

    #[test]
    fn holding_where_it_cuts_the_way_it_steps_aside_for_a_jammed_team_mate() {
        let close = Scene::new(1000).distances([0.5, 2.0, 2.0, 2.0]).build();
        let (mut m, _) = arrived(&close, true);
        seen(&mut m, corridor_home);
        let mut finish = Finish::new();
        // Something close but nobody jammed: it holds.
        finish.command(&close.percept(), &mut m);
        assert_eq!(m.finish, FinishPhase::Holding);
        // A jam heard: off to the room, and the way home is Plan's again.
        m.any_jam_heard_at = Some(999);
        finish.command(&close.percept(), &mut m);
        let aside = m.stepping_aside.expect("steps aside");
        assert!(aside.x > 3.0, "in the room: {aside:?}");
        assert_eq!(aside.until, 1000 + m.tuning.finish.hold_yield_cycles);
        assert!(matches!(m.finish, FinishPhase::Homing { .. }));
        m.errand = crate::agent::memory::Errand::Home;
        assert_eq!(m.errand_point(), Some((aside.x, aside.y)));
        assert!(
            !finish.wants_control(&close.percept(), &m),
            "Plan drives there"
        );
        m.pose.x = aside.x;
        m.pose.y = aside.y;
        assert!(finish.wants_control(&close.percept(), &m));
        assert_eq!(
            wheels(&finish.command(&close.percept(), &mut m)),
            (0.0, 0.0)
        );
        assert!(m.stepping_aside.is_some(), "it waits there");
    }

    #[test]
    fn holding_it_stays_where_nothing_is_cut_or_time_is_short() {
        let close = Scene::new(1000).distances([0.5, 2.0, 2.0, 2.0]).build();
        let mut finish = Finish::new();
        // In a room nobody needs it to move.
        let (mut m, _) = arrived(&close, true);
        seen(&mut m, |x, y| x.abs() > 6.0 || y.abs() > 6.0);
        m.any_jam_heard_at = Some(1000);
        finish.command(&close.percept(), &mut m);
        assert_eq!((m.finish, m.stepping_aside), (FinishPhase::Holding, None));
        // In the corridor, too late to go and come back.
        let (mut m, _) = arrived(&close, true);
        seen(&mut m, corridor_home);
        m.cycle = 1800 - m.tuning.finish.hold_yield_margin;
        m.any_jam_heard_at = Some(m.cycle);
        finish.command(&close.percept(), &mut m);
        assert_eq!((m.finish, m.stepping_aside), (FinishPhase::Holding, None));
    }
}
