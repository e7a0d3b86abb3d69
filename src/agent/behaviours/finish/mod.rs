//! Finish: the visit-and-finish sequence of spec §7.1. The ground sensor shows a target the
//! robot has not visited → stop, VisitingLed on; once the LED echo and the ground show the visit
//! scored (`Mission::visited`), VisitingLed off again (one intent per step, the LED off between
//! targets), and the robot goes on with its mission. Once every target is visited as far as it
//! can tell (`Mission::all_visited`) and it stands on one, ReturningLed goes on in a later step
//! (in competitive scoring that starts the return and takes 100 off the penalty), then it drives
//! home (`FinishTuning::return_home`: Plan plans the way to the start pose, Finish brakes there
//! and sends EndLed once the wheels are still). With `finish.return_home` off it instead backs out the
//! way it came until `finish.vacate_clear_cycles` after the ground sensor reads no target (at most
//! `finish.vacate_cycles`), and then sends EndLed. Without `finish.vacate_target`, it parks where it entered
//! (braking at once, so at the edge of the valid disc). Either way it then says
//! `Word::Finished` every cycle, which GiveWay listens for.
//!
//! A FINISHED robot never moves again and is an obstacle to the others, and a target of radius
//! 1 holds one robot: leaving room is why the return drives home, and why a robot with
//! team-mates holds there without EndLed until just before SimTime (`hold`).

use crate::agent::arbiter::Behaviour;
mod hold;

use crate::agent::memory::{FinishPhase, Memory};
use crate::agent::motion::Command;
use crate::agent::percept::{Percept, wrap_angle};
use crate::agent::words::Word;

#[derive(Debug, Default)]
pub struct Finish;

impl Finish {
    pub fn new() -> Finish {
        Finish
    }
}

/// Wheel outputs below this count as standing still (the run's last step then moves nothing).
const STILL_POWER: f64 = 0.005;

/// Distance within which a remembered target pose counts as reached.
const RETURN_TOLERANCE: f64 = 0.05;
/// Cycles to try reaching it before visiting anyway.
const RETURN_MAX_CYCLES: u32 = 80;

/// Beyond this bearing (radians) off the line to a point, `go_to` turns in place first: an arc
/// at creeping speed would circle the point.
const GO_TO_TURN_FIRST: f64 = 0.35;

/// Drive slowly to a point, backwards when it is behind.
fn go_to(m: &Memory, x: f64, y: f64) -> Command {
    let distance = m.pose.distance_to(x, y);
    let bearing = m.pose.bearing_to(x, y);
    let speed = (0.5 * distance).min(0.05);
    let (speed, off) = if bearing.abs() <= std::f64::consts::FRAC_PI_2 {
        (speed, bearing)
    } else {
        (-speed, wrap_angle(bearing - std::f64::consts::PI))
    };
    if off.abs() > GO_TO_TURN_FIRST {
        Command::rotate((0.5 * off).clamp(-0.1, 0.1))
    } else {
        Command::arc(speed, (0.5 * off).clamp(-0.1, 0.1))
    }
}

/// EndLed is sent this many cycles before SimTime at the latest: the Actions answering the
/// Measures of cycle t act in step t + 1, and a datagram may be a step late.
const END_BEFORE_SIMTIME: u32 = 3;

/// On the way home with time running out: EndLed where it stands. A robot still returning at
/// SimTime without EndLed scores 15 more (spec §7.1); ending away from the start costs only the
/// share of the way left.
fn out_of_time(m: &Memory) -> bool {
    let end = m.params.sim_time;
    end > 0 && m.cycle.saturating_add(END_BEFORE_SIMTIME) >= end
}

/// Whether the target under the robot is Finish's business: one it has not visited, or any once
/// every target is visited (to switch ReturningLed on there).
pub fn calls_for_finish(p: &Percept, m: &Memory) -> bool {
    p.on_target()
        .and_then(|k| usize::try_from(k).ok())
        .is_some_and(|k| !m.mission.is_visited(k) || m.mission.all_visited())
}

/// Cycles past the LED echo that a visit may take to show in the ground reading: its latency.
fn confirm_cycles(m: &Memory) -> u32 {
    m.tuning.finish.visit_wait_cycles + m.params.ground_latency
}

/// ReturningLed on (and VisitingLed off), or the visit over and the mission going on.
fn after_visit(m: &mut Memory, now: u32) -> Command {
    if m.mission.all_visited() && m.tuning.finish.vacate_target {
        m.finish = FinishPhase::Announcing { since: now };
        Command::brake().with_visiting(false).with_returning(true)
    } else if m.mission.all_visited() {
        done(m)
    } else {
        m.finish = FinishPhase::Idle;
        Command::brake().with_visiting(false)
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
    Command::brake().with_end(true).with_say(Word::Finished)
}

impl Behaviour for Finish {
    fn name(&self) -> &'static str {
        "finish"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        match m.finish {
            FinishPhase::Idle => calls_for_finish(p, m),
            // The way home is Plan's; Finish only ends the run there.
            FinishPhase::Homing { .. } if m.stepping_aside.is_some() => {
                hold::aside_there(m) || out_of_time(m)
            }
            FinishPhase::Homing { .. } => {
                m.pose.distance_to(0.0, 0.0) < m.tuning.finish.home_tolerance || out_of_time(m)
            }
            _ => true,
        }
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let now = m.cycle;
        match m.finish {
            FinishPhase::Idle => on_arrival(p, m, now),
            FinishPhase::Returning { since } => returning(m, now, since),
            FinishPhase::Visiting { since, target } => visiting(p, m, now, since, target),
            FinishPhase::Announcing { since } => announcing(p, m, now, since),
            FinishPhase::Vacating { since, off_at } => vacating(p, m, now, since, off_at),
            FinishPhase::Homing { .. } | FinishPhase::Arriving { .. } if out_of_time(m) => done(m),
            FinishPhase::Homing { .. } if m.stepping_aside.is_some() => Command::brake(),
            FinishPhase::Holding => hold::holding(p, m),
            FinishPhase::Homing { .. } => {
                m.finish = FinishPhase::Arriving {
                    since: now,
                    braking: false,
                };
                go_to(m, 0.0, 0.0)
            }
            FinishPhase::Arriving { since, braking } => arriving(m, now, since, braking),
            FinishPhase::Done => Command::idle().with_end(true).with_say(Word::Finished),
        }
    }
}

/// On a target Finish is called for: the return starts here (every target visited), or it
/// goes back to where a late ground reading was taken, or it visits.
fn on_arrival(p: &Percept, m: &mut Memory, now: u32) -> Command {
    let here = p.on_target().and_then(|k| usize::try_from(k).ok());
    if here.is_some_and(|k| m.mission.is_visited(k)) {
        // Every target visited, and on one: the return starts here.
        return after_visit(m, now);
    }
    // With ground latency the reading is L cycles old: go back to where it was taken.
    if let Some((x, y)) = returning_target(m)
        && m.pose.distance_to(x, y) > RETURN_TOLERANCE
    {
        m.finish = FinishPhase::Returning { since: now };
        return go_to(m, x, y);
    }
    m.finish = FinishPhase::Visiting {
        since: now,
        target: here.unwrap_or(0),
    };
    Command::brake().with_visiting(true)
}

/// Driving back to where the late ground reading saw the target, then visiting there.
fn returning(m: &mut Memory, now: u32, since: u32) -> Command {
    match returning_target(m) {
        Some((x, y))
            if m.pose.distance_to(x, y) > RETURN_TOLERANCE
                && now.saturating_sub(since) < RETURN_MAX_CYCLES =>
        {
            go_to(m, x, y)
        }
        _ => {
            let target = m.last_target.unwrap_or(0);
            m.finish = FinishPhase::Visiting { since: now, target };
            Command::brake().with_visiting(true)
        }
    }
}

/// VisitingLed on, braking, until the visit shows (or no echo came in time); starting over
/// when the robot slid off before it scored.
fn visiting(p: &Percept, m: &mut Memory, now: u32, since: u32, target: usize) -> Command {
    if m.mission.is_visited(target) {
        return after_visit(m, now);
    }
    // Off the target in a step the LED was on: slid off before the visit scored; start over
    // when back on it.
    let slid_off = p.ground.is_some_and(|g| {
        g.fresh && g.value < 0 && m.visiting_echo_since.is_some_and(|s| g.measured_at >= s)
    });
    if slid_off {
        m.finish = FinishPhase::Idle;
        return Command::brake().with_visiting(false);
    }
    if now.saturating_sub(since) < confirm_cycles(m) {
        return Command::brake().with_visiting(true);
    }
    // No echo in time (an old simulator, a lost datagram): take the visit as made.
    m.mission.visited(target, now);
    after_visit(m, now)
}

/// ReturningLed sent: braking until it is echoed, then home or backing out.
fn announcing(p: &Percept, m: &mut Memory, now: u32, since: u32) -> Command {
    let echoed = p.leds.is_some_and(|l| l.returning);
    if !(echoed || now.saturating_sub(since) >= m.tuning.finish.visit_wait_cycles) {
        Command::brake()
    } else if m.tuning.finish.return_home {
        m.finish = FinishPhase::Homing { since: now };
        Command::brake()
    } else {
        m.finish = FinishPhase::Vacating {
            since: now,
            off_at: None,
        };
        Command::forward(-m.tuning.speed.careful)
    }
}

/// Backing out of the target until just off it (or blocked, or out of time), then EndLed.
fn vacating(p: &Percept, m: &mut Memory, now: u32, since: u32, off_at: Option<u32>) -> Command {
    let t = &m.tuning;
    let left_target = p.ground.is_some_and(|g| g.fresh && g.value < 0);
    let off_at = off_at.or(left_target.then_some(now));
    if now.saturating_sub(since) >= t.finish.vacate_cycles
        || off_at.is_some_and(|off| now.saturating_sub(off) >= t.finish.vacate_clear_cycles)
        || p.back() < t.avoid.front_distance
        || p.colliding()
    {
        done(m)
    } else {
        let speed = t.speed.careful;
        m.finish = FinishPhase::Vacating { since, off_at };
        Command::forward(-speed)
    }
}

/// Home: creep onto the start pose (the return term falls to 0 only there), then brake until
/// the wheels are still and end.
fn arriving(m: &mut Memory, now: u32, since: u32, braking: bool) -> Command {
    let t = &m.tuning;
    if !braking
        && m.pose.distance_to(0.0, 0.0) > t.finish.home_arrive_distance
        && now.saturating_sub(since) < t.finish.home_arrive_cycles
    {
        return go_to(m, 0.0, 0.0);
    }
    let wait = t.finish.visit_wait_cycles;
    let since = if braking { since } else { now };
    m.finish = FinishPhase::Arriving {
        since,
        braking: true,
    };
    let (left, right) = m.wheel_outputs;
    if left.abs().max(right.abs()) < STILL_POWER || now.saturating_sub(since) >= wait {
        hold::hold_or_end(m)
    } else {
        Command::brake()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::motion::Drive;
    use crate::protocol::Leds;

    #[test]
    fn on_the_way_home_it_ends_where_it_stands_just_before_simtime() {
        let mut finish = Finish::new();
        let scene = Scene::new(1790).distances([2.0, 2.0, 2.0, 2.0]).build();
        let mut m = scene.memory();
        m.params.sim_time = 1800;
        m.cycle = 1790;
        m.pose.x = 6.0;
        m.finish = FinishPhase::Homing { since: 900 };
        assert!(
            !finish.wants_control(&scene.percept(), &m),
            "Plan drives on"
        );
        m.cycle = 1800 - END_BEFORE_SIMTIME;
        assert!(finish.wants_control(&scene.percept(), &m));
        let c = finish.command(&scene.percept(), &mut m);
        assert_eq!(
            c.end_led,
            Some(true),
            "15 saved, the share of the way left paid"
        );
        assert_eq!(m.finish, FinishPhase::Done);
        // Creeping onto the start when time runs out: the same.
        m.finish = FinishPhase::Arriving {
            since: 1790,
            braking: false,
        };
        let c = finish.command(&scene.percept(), &mut m);
        assert_eq!(c.end_led, Some(true));
        // An untimed run never runs out.
        m.params.sim_time = 0;
        m.finish = FinishPhase::Homing { since: 900 };
        assert!(!finish.wants_control(&scene.percept(), &m));
    }

    #[test]
    fn without_vacating_or_parking_it_ends_after_the_echo() {
        let mut finish = Finish::new();
        let on = Scene::new(10).ground(0).build();
        let mut m = on.memory();
        m.tuning.finish.vacate_target = false;
        finish.command(&on.percept(), &mut m);
        // No echo yet at 11: keep visiting and braking.
        m.cycle = 11;
        let c = finish.command(&Scene::new(11).ground(0).build().percept(), &mut m);
        assert_eq!((c.visiting_led, c.end_led), (Some(true), None));
        // Three cycles without echo: the visit is taken as made, and it ends.
        m.cycle = 13;
        let c = finish.command(&Scene::new(13).ground(0).build().percept(), &mut m);
        assert_eq!(c.end_led, Some(true));
        assert!(m.mission.is_visited(0));
    }

    #[test]
    fn with_a_target_left_it_visits_switches_the_led_off_and_goes_on() {
        let mut finish = Finish::new();
        let on = Scene::new(10).ground(0).build();
        let mut m = on.memory();
        m.mission = crate::agent::mission::Mission::new(2);
        m.mission
            .heard_start(crate::agent::mission::HOME_POSITION, None);
        assert!(finish.wants_control(&on.percept(), &m));
        let c = finish.command(&on.percept(), &mut m);
        assert_eq!((c.visiting_led, c.returning_led), (Some(true), None));
        m.cycle = 11;
        m.mission.visited(0, 11);
        let c = finish.command(&Scene::new(11).ground(0).build().percept(), &mut m);
        assert_eq!(
            (c.visiting_led, c.returning_led, c.end_led),
            (Some(false), None, None),
            "beacon 1's target is still to visit: no return"
        );
        assert_eq!(m.finish, FinishPhase::Idle);
        m.cycle = 12;
        let still_on = Scene::new(12).ground(0).build();
        assert!(
            !finish.wants_control(&still_on.percept(), &m),
            "a visited target is no business of Finish while targets are left"
        );
        // On target 1 later: visited, and now the return starts there.
        m.cycle = 40;
        let on_one = Scene::new(40).ground(1).build();
        assert!(finish.wants_control(&on_one.percept(), &m));
        finish.command(&on_one.percept(), &mut m);
        m.cycle = 41;
        m.mission.visited(1, 41);
        let c = finish.command(&Scene::new(41).ground(1).build().percept(), &mut m);
        assert_eq!((c.visiting_led, c.returning_led), (Some(false), Some(true)));
    }

    #[test]
    fn sliding_off_before_the_visit_scored_starts_over() {
        let mut finish = Finish::new();
        let on = Scene::new(10).ground(0).build();
        let mut m = on.memory();
        finish.command(&on.percept(), &mut m);
        // The LED echoes at 11, but the ground of that step shows no target.
        m.cycle = 11;
        m.visiting_echo_since = Some(11);
        let c = finish.command(&Scene::new(11).ground(-1).build().percept(), &mut m);
        assert_eq!(c.visiting_led, Some(false), "no +5 a step off the target");
        assert_eq!(m.finish, FinishPhase::Idle);
        assert!(!m.mission.is_visited(0));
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
        assert!(m.tuning.finish.vacate_target, "on by default");
        m.tuning.finish.return_home = false;
        let c = finish.command(&on.percept(), &mut m);
        assert_eq!((c.visiting_led, c.returning_led), (Some(true), None));
        let visited = Leds {
            visiting: true,
            ..Leds::default()
        };
        m.cycle = 11;
        m.mission.visited(0, 11);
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
        // for `finish.vacate_clear_cycles` more, then ends.
        let clear = m.tuning.finish.vacate_clear_cycles;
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
        // A ground sensor that never reads off the target: it ends after `finish.vacate_cycles`.
        let end = 12 + after_max.tuning.finish.vacate_cycles;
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
        assert!(m.tuning.finish.return_home, "on by default");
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
        // Near home: it creeps onto the start pose (behind it: backwards).
        m.pose.x = 0.4;
        m.wheel_outputs = (0.1, 0.1);
        let home = Scene::new(12).build();
        assert!(finish.wants_control(&home.percept(), &m));
        let (l, r) = wheels(&finish.command(&home.percept(), &mut m));
        assert!(l < 0.0 && r < 0.0, "{l} {r}");
        assert_eq!(
            m.finish,
            FinishPhase::Arriving {
                since: 12,
                braking: false
            }
        );
        // On it: brake; EndLed once the wheels are still.
        m.cycle = 13;
        m.pose.x = 0.03;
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
