//! Finish: the ground sensor shows a target → stop, VisitingLed on for the visit, then (after
//! leaving room, below) EndLed in a later cycle, once the LED echo shows the visit was applied (spec §7.1: the visit must be
//! scored first, and two intents must never land in the same step).
//!
//! Leaving room: a FINISHED robot never moves again and is an obstacle to the others, and a
//! target of radius 1 holds one robot. By default (`Tuning::vacate_target`) the robot, after
//! the visit, switches ReturningLed on while still on the target (in competitive scoring that
//! starts its return and takes 100 off its penalty), then drives home (`Tuning::return_home`:
//! FollowPlan plans the way to the start pose, Finish brakes there and sends EndLed once the
//! wheels are still). With `return_home` off it instead backs out the way it came until
//! `vacate_clear_cycles` after the ground sensor reads no target (at most `vacate_cycles`), and
//! then sends EndLed. Without `vacate_target`, it parks where it entered (braking at once, so at the edge
//! of the valid disc), or with `Tuning::park_deep` creeps on across the target until the ground
//! sensor says it left, backs in again and parks at the far edge. Either way it then says
//! `FINISHED_MESSAGE` every cycle, which GiveWay listens for.

use crate::agent::arbiter::Behaviour;
use crate::agent::memory::{FinishPhase, Memory};
use crate::agent::motion::Command;
use crate::agent::percept::{Percept, wrap_angle};

/// What a finished robot says (heard within 8 units).
pub const FINISHED_MESSAGE: &str = "ciberrato:finished";

#[derive(Debug, Default)]
pub struct Finish;

impl Finish {
    pub fn new() -> Finish {
        Finish
    }
}

fn creep(m: &Memory) -> Command {
    // Towards the beacon (the target's centre) while it is ahead; straight on once past it, so
    // the far edge is reached instead of circling the centre.
    let turn = m
        .beacon_bearing
        .filter(|b| b.abs() < std::f64::consts::FRAC_PI_2)
        .map_or(0.0, |b| 0.3 * b);
    Command::arc(m.tuning.park_speed, turn.clamp(-0.05, 0.05)).with_visiting(false)
}

/// Wheel outputs below this count as standing still (the run's last step then moves nothing).
const STILL_POWER: f64 = 0.005;

/// Distance within which a remembered target pose counts as reached.
const RETURN_TOLERANCE: f64 = 0.05;
/// Cycles to try reaching it before visiting anyway.
const RETURN_MAX_CYCLES: u32 = 80;

/// Drive slowly to a point, backwards when it is behind.
fn go_to(m: &Memory, x: f64, y: f64) -> Command {
    let distance = m.pose.distance_to(x, y);
    let bearing = m.pose.bearing_to(x, y);
    let speed = (0.5 * distance).min(0.05);
    if bearing.abs() <= std::f64::consts::FRAC_PI_2 {
        Command::arc(speed, (0.5 * bearing).clamp(-0.1, 0.1))
    } else {
        let back = wrap_angle(bearing - std::f64::consts::PI);
        Command::arc(-speed, (0.5 * back).clamp(-0.1, 0.1))
    }
}

/// With ground latency: the middle of the stretch the late readings saw on the target.
fn returning_target(m: &Memory) -> Option<(f64, f64)> {
    let last = m.target_pose.filter(|_| m.params.ground_latency > 0)?;
    let first = m.target_entry.unwrap_or(last);
    Some(((first.x + last.x) / 2.0, (first.y + last.y) / 2.0))
}

fn done(m: &mut Memory) -> Command {
    m.finish = FinishPhase::Done;
    Command::brake().with_end(true).with_say(FINISHED_MESSAGE)
}

impl Behaviour for Finish {
    fn name(&self) -> &'static str {
        "finish"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        match m.finish {
            FinishPhase::Idle => p.on_target().is_some(),
            // The way home is FollowPlan's; Finish only ends the run there.
            FinishPhase::Homing { .. } => m.pose.distance_to(0.0, 0.0) < m.tuning.home_tolerance,
            _ => true,
        }
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let t = m.tuning.clone();
        let now = m.cycle;
        let left_target = p.ground.is_some_and(|g| g.fresh && g.value < 0);
        match m.finish {
            FinishPhase::Idle => {
                // With ground latency the reading is L cycles old: go back to where it was taken.
                if let Some((x, y)) = returning_target(m)
                    && m.pose.distance_to(x, y) > RETURN_TOLERANCE
                {
                    m.finish = FinishPhase::Returning { since: now };
                    return go_to(m, x, y);
                }
                m.finish = FinishPhase::Visiting { since: now };
                Command::brake().with_visiting(true)
            }
            FinishPhase::Returning { since } => match returning_target(m) {
                Some((x, y))
                    if m.pose.distance_to(x, y) > RETURN_TOLERANCE
                        && now.saturating_sub(since) < RETURN_MAX_CYCLES =>
                {
                    go_to(m, x, y)
                }
                _ => {
                    m.finish = FinishPhase::Visiting { since: now };
                    Command::brake().with_visiting(true)
                }
            },
            FinishPhase::Visiting { since } => {
                let echoed = p.leds.is_some_and(|l| l.visiting);
                let waited = now.saturating_sub(since) >= t.visit_wait_cycles;
                if !(echoed || waited) {
                    return Command::brake().with_visiting(true);
                }
                if left_target {
                    // Slid off before the visit registered: start over when back on it.
                    m.finish = FinishPhase::Idle;
                    return Command::brake().with_visiting(false);
                }
                if t.vacate_target {
                    m.finish = FinishPhase::Announcing { since: now };
                    Command::brake().with_visiting(false).with_returning(true)
                } else if t.park_deep && m.params.ground_latency == 0 {
                    m.finish = FinishPhase::Creeping { since: now };
                    creep(m)
                } else {
                    done(m)
                }
            }
            FinishPhase::Creeping { since } => {
                if left_target {
                    m.finish = FinishPhase::Backing { since: now };
                    Command::forward(-t.park_speed)
                } else if p.front() < t.follow_corner_distance
                    || p.colliding()
                    || now.saturating_sub(since) > t.park_max_cycles
                {
                    done(m)
                } else {
                    creep(m)
                }
            }
            FinishPhase::Backing { since } => {
                if p.on_target().is_some() {
                    done(m)
                } else if now.saturating_sub(since) > t.park_max_cycles {
                    m.finish = FinishPhase::Idle;
                    Command::brake()
                } else {
                    Command::forward(-t.park_speed)
                }
            }
            FinishPhase::Announcing { since } => {
                let echoed = p.leds.is_some_and(|l| l.returning);
                if !(echoed || now.saturating_sub(since) >= t.visit_wait_cycles) {
                    Command::brake()
                } else if t.return_home {
                    m.finish = FinishPhase::Homing { since: now };
                    Command::brake()
                } else {
                    m.finish = FinishPhase::Vacating {
                        since: now,
                        off_at: None,
                    };
                    Command::forward(-t.careful_speed)
                }
            }
            FinishPhase::Vacating { since, off_at } => {
                let off_at = off_at.or(left_target.then_some(now));
                if now.saturating_sub(since) >= t.vacate_cycles
                    || off_at.is_some_and(|off| now.saturating_sub(off) >= t.vacate_clear_cycles)
                    || p.back() < t.avoid_front_distance
                    || p.colliding()
                {
                    done(m)
                } else {
                    m.finish = FinishPhase::Vacating { since, off_at };
                    Command::forward(-t.careful_speed)
                }
            }
            FinishPhase::Homing { .. } => {
                m.finish = FinishPhase::Arriving { since: now };
                Command::brake()
            }
            FinishPhase::Arriving { since } => {
                let (left, right) = m.wheel_outputs;
                if left.abs().max(right.abs()) < STILL_POWER
                    || now.saturating_sub(since) >= t.visit_wait_cycles
                {
                    done(m)
                } else {
                    Command::brake()
                }
            }
            FinishPhase::Done => Command::idle().with_end(true).with_say(FINISHED_MESSAGE),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::motion::Drive;
    use crate::protocol::Leds;

    #[test]
    fn visit_first_then_creep_back_in_and_end() {
        let mut finish = Finish::new();
        let off = Scene::new(9).build();
        let mut m = off.memory();
        m.tuning.park_deep = true;
        m.tuning.vacate_target = false;
        assert!(!finish.wants_control(&off.percept(), &m));

        let on = Scene::new(10).ground(0).build();
        m.cycle = 10;
        assert!(finish.wants_control(&on.percept(), &m));
        let c = finish.command(&on.percept(), &mut m);
        assert_eq!(c.drive, Drive::Brake);
        assert_eq!((c.visiting_led, c.end_led), (Some(true), None));

        // The echo shows the visit: VisitingLed off, creep on.
        let echoed = Scene::new(11)
            .ground(0)
            .leds(Leds {
                visiting: true,
                ..Leds::default()
            })
            .build();
        m.cycle = 11;
        assert!(finish.wants_control(&echoed.percept(), &m));
        let c = finish.command(&echoed.percept(), &mut m);
        assert_eq!(c.visiting_led, Some(false));
        assert_eq!(c.end_led, None, "never EndLed together with the visit");
        assert_eq!(wheels(&c), (0.03, 0.03));
        // Past the centre the beacon is behind: straight on, no circling back.
        m.cycle = 12;
        m.beacon_bearing = Some(3.0);
        let inside = Scene::new(12).ground(0).build();
        assert_eq!(
            wheels(&finish.command(&inside.percept(), &mut m)),
            (0.03, 0.03)
        );

        // Off the far edge: back up; back on: EndLed.
        m.cycle = 20;
        let off = Scene::new(20).build();
        assert_eq!(
            wheels(&finish.command(&off.percept(), &mut m)),
            (-0.03, -0.03)
        );
        m.cycle = 21;
        let back = Scene::new(21).ground(0).build();
        let c = finish.command(&back.percept(), &mut m);
        assert_eq!((c.drive, c.end_led), (Drive::Brake, Some(true)));
        assert_eq!(c.say.as_deref(), Some(FINISHED_MESSAGE));
        assert_eq!(m.finish, FinishPhase::Done);
    }

    #[test]
    fn without_vacating_or_parking_it_ends_after_the_echo() {
        let mut finish = Finish::new();
        let on = Scene::new(10).ground(1).build();
        let mut m = on.memory();
        m.tuning.park_deep = false;
        m.tuning.vacate_target = false;
        finish.command(&on.percept(), &mut m);
        // No echo yet at 11: keep visiting and braking.
        m.cycle = 11;
        let c = finish.command(&Scene::new(11).ground(1).build().percept(), &mut m);
        assert_eq!((c.visiting_led, c.end_led), (Some(true), None));
        // Three cycles without echo: end anyway.
        m.cycle = 13;
        let c = finish.command(&Scene::new(13).ground(1).build().percept(), &mut m);
        assert_eq!(c.end_led, Some(true));
    }

    #[test]
    fn with_ground_latency_it_backs_to_where_the_reading_was_taken_then_visits() {
        let on = Scene::new(10).ground(0).build();
        let mut m = on.memory();
        m.params.ground_latency = 2;
        m.pose.x = 0.3;
        m.target_pose = Some(Default::default());
        let mut finish = Finish::new();
        assert!(finish.wants_control(&on.percept(), &m));
        let (l, r) = wheels(&finish.command(&on.percept(), &mut m));
        assert!(
            (l - -0.05).abs() < 1e-12 && (r - -0.05).abs() < 1e-12,
            "reverses"
        );
        assert_eq!(m.finish, FinishPhase::Returning { since: 10 });
        m.cycle = 11;
        m.pose.x = 0.04;
        let c = finish.command(&Scene::new(11).build().percept(), &mut m);
        assert_eq!((c.drive, c.visiting_led), (Drive::Brake, Some(true)));
    }

    #[test]
    fn vacating_announces_returning_after_the_visit_then_backs_out_and_ends() {
        let mut finish = Finish::new();
        let on = Scene::new(10).ground(0).build();
        let mut m = on.memory();
        assert!(m.tuning.vacate_target, "on by default");
        m.tuning.return_home = false;
        let c = finish.command(&on.percept(), &mut m);
        assert_eq!((c.visiting_led, c.returning_led), (Some(true), None));
        let visited = Leds {
            visiting: true,
            ..Leds::default()
        };
        m.cycle = 11;
        let c = finish.command(
            &Scene::new(11).ground(0).leds(visited).build().percept(),
            &mut m,
        );
        assert_eq!(
            (c.visiting_led, c.returning_led, c.end_led),
            (Some(false), Some(true), None),
            "ReturningLed a step after the visit, never with it"
        );
        let returning = Leds {
            returning: true,
            ..Leds::default()
        };
        m.cycle = 12;
        let c = finish.command(
            &Scene::new(12).ground(0).leds(returning).build().percept(),
            &mut m,
        );
        assert_eq!(wheels(&c), (-0.08, -0.08));
        // Still on the target at 13; the ground sensor first reads no target at 20: it backs on
        // for `vacate_clear_cycles` more, then ends.
        let clear = m.tuning.vacate_clear_cycles;
        let mut after_max = m.clone();
        m.cycle = 13;
        let c = finish.command(&Scene::new(13).ground(0).build().percept(), &mut m);
        assert_eq!((wheels(&c), c.end_led), ((-0.08, -0.08), None));
        for cycle in 20..20 + clear {
            m.cycle = cycle;
            let c = finish.command(&Scene::new(cycle).build().percept(), &mut m);
            assert_eq!((wheels(&c), c.end_led), ((-0.08, -0.08), None), "{cycle}");
        }
        m.cycle = 20 + clear;
        let c = finish.command(&Scene::new(20 + clear).build().percept(), &mut m);
        assert_eq!((c.drive, c.end_led), (Drive::Brake, Some(true)));
        assert_eq!(m.finish, FinishPhase::Done);
        // A ground sensor that never reads off the target: it ends after `vacate_cycles`.
        let end = 12 + after_max.tuning.vacate_cycles;
        after_max.cycle = end - 1;
        let c = finish.command(
            &Scene::new(end - 1).ground(0).build().percept(),
            &mut after_max,
        );
        assert_eq!(c.end_led, None);
        after_max.cycle = end;
        let c = finish.command(&Scene::new(end).ground(0).build().percept(), &mut after_max);
        assert_eq!(c.end_led, Some(true));
    }

    #[test]
    fn after_returning_led_it_leaves_the_way_home_to_others_and_ends_at_the_start() {
        let mut finish = Finish::new();
        let on = Scene::new(10).ground(0).build();
        let mut m = on.memory();
        assert!(m.tuning.return_home, "on by default");
        m.pose.x = 6.0;
        m.finish = FinishPhase::Announcing { since: 10 };
        let returning = Leds {
            returning: true,
            ..Leds::default()
        };
        m.cycle = 11;
        let echoed = Scene::new(11).ground(0).leds(returning).build();
        assert!(finish.wants_control(&echoed.percept(), &m));
        let c = finish.command(&echoed.percept(), &mut m);
        assert_eq!((c.drive, c.end_led), (Drive::Brake, None));
        assert_eq!(m.finish, FinishPhase::Homing { since: 11 });
        // On the target still, or anywhere away from the start: not Finish's to drive.
        m.cycle = 12;
        assert!(!finish.wants_control(&Scene::new(12).ground(0).build().percept(), &m));
        m.pose.x = 0.6;
        assert!(!finish.wants_control(&Scene::new(12).build().percept(), &m));
        // Home, still moving: brake first; EndLed once the wheels are still.
        m.pose.x = 0.4;
        m.wheel_outputs = (0.1, 0.1);
        let home = Scene::new(12).build();
        assert!(finish.wants_control(&home.percept(), &m));
        let c = finish.command(&home.percept(), &mut m);
        assert_eq!((c.drive, c.end_led), (Drive::Brake, None));
        m.cycle = 13;
        let c = finish.command(&Scene::new(13).build().percept(), &mut m);
        assert_eq!((c.drive, c.end_led), (Drive::Brake, None));
        m.cycle = 14;
        m.wheel_outputs = (0.0, 0.001);
        let c = finish.command(&Scene::new(14).build().percept(), &mut m);
        assert_eq!(c.end_led, Some(true));
        assert_eq!(m.finish, FinishPhase::Done);
    }

    #[test]
    fn stale_ground_does_not_trigger() {
        let mut scene = Scene::new(10).ground(0).build();
        scene.cache.update(&crate::protocol::Measures {
            time: 11,
            ..Default::default()
        });
        assert!(!Finish::new().wants_control(&scene.percept(), &scene.memory()));
    }
}
