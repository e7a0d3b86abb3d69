//! MakeWay: two team-mates jammed against each other (in a doorway, head on in a corridor)
//! each see an obstacle where their map is free, back off, replan the same way and meet again,
//! over and over. Every robot with a close call (an obstacle within `avoid.front_distance` ahead
//! where its map holds no solid wall, or a collision) says so for `make_way.jam_memory` cycles (`Word::Jam`, marked `homing` while it
//! drives home after its visit); one that is jammed itself and hears it from a
//! team-mate that outranks it (within the simulator's 8 units, see `outranks`) gives way: it
//! backs away while its back is clear (until it backs into something the back cone missed) and
//! holds still, `make_way.cycles` in all. Ids are
//! distinct, so of two jammed robots exactly one gives way.
//!
//! A robot driving home outranks every explorer: near a small target the robots that want in
//! block the one that wants out, and while it stays the target holds no room for them.

use crate::agent::arbiter::Behaviour;
use crate::agent::memory::Memory;
use crate::agent::motion::Command;
use crate::agent::percept::Percept;
use crate::agent::words::Word;

/// Whether a jam from robot `from` outranks robot `id` (driving home or not): driving home
/// goes before exploring, and among equals the lower id goes first. Any other word outranks
/// nothing.
pub fn outranks(word: Word, from: u32, id: u32, homing: bool) -> bool {
    let Word::Jam {
        homing: theirs_homing,
    } = word
    else {
        return false;
    };
    (theirs_homing && !homing) || (theirs_homing == homing && from < id)
}

#[derive(Debug, Default)]
pub struct MakeWay {
    /// Giving way since this cycle.
    since: Option<u32>,
    /// It backed into something while giving way: it holds still for the rest.
    backed_into: bool,
}

impl MakeWay {
    pub fn new() -> MakeWay {
        MakeWay::default()
    }
}

impl Behaviour for MakeWay {
    fn name(&self) -> &'static str {
        "make-way"
    }

    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool {
        if !m.on_the_move() || crate::agent::behaviours::finish::calls_for_finish(p, m) {
            self.since = None;
            return false;
        }
        if let Some(since) = self.since {
            if m.cycle.saturating_sub(since) < m.tuning.make_way.cycles {
                return true;
            }
            self.since = None;
        }
        if m.must_make_way() {
            self.since = Some(m.cycle);
            self.backed_into = false;
            return true;
        }
        false
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let t = &m.tuning;
        let since = self.since.unwrap_or(m.cycle);
        m.holding_until = since.saturating_add(t.make_way.cycles);
        m.wall_error = None;
        // The back cone misses a wall at the back's side: a collision ends the backing, or the
        // robot would back into it every cycle and stay jammed by its own contact.
        self.backed_into |= p.colliding() && m.cycle > since;
        if m.cycle.saturating_sub(since) < t.make_way.back_cycles
            && !self.backed_into
            && p.back() > t.beacon.clear_distance
        {
            Command::forward(-t.speed.careful)
        } else {
            Command::brake()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};
    use crate::agent::memory::FinishPhase;
    use crate::agent::motion::Drive;

    #[test]
    fn driving_home_outranks_exploring_and_the_lower_id_goes_first_among_equals() {
        // Robot 3 exploring.
        let (jam, homing_jam) = (Word::Jam { homing: false }, Word::Jam { homing: true });
        assert!(outranks(jam, 1, 3, false));
        assert!(!outranks(jam, 4, 3, false));
        assert!(outranks(homing_jam, 4, 3, false), "any robot driving home");
        // Robot 3 driving home.
        assert!(!outranks(jam, 1, 3, true), "explorers wait for it");
        assert!(outranks(homing_jam, 1, 3, true));
        assert!(!outranks(homing_jam, 4, 3, true));
        // Its own echo and other words.
        assert!(!outranks(jam, 3, 3, false));
        assert!(!outranks(Word::Finished, 1, 3, false));
    }

    /// Robot 3, jammed at `cycle` and hearing a lower id jammed at the same time.
    fn jammed_against_a_lower_id(m: &mut Memory, cycle: u32) {
        m.id = Some(3);
        m.cycle = cycle;
        m.close_call_at = Some(cycle);
        m.jam_heard_at = Some(cycle);
    }

    #[test]
    fn jammed_against_a_lower_id_it_backs_away_then_holds_still_then_goes_on() {
        let scene = Scene::new(100).distances([0.2, 2.0, 2.0, 3.0]).build();
        let p = scene.percept();
        let mut m = scene.memory();
        let mut w = MakeWay::new();
        jammed_against_a_lower_id(&mut m, 100);
        assert!(w.wants_control(&p, &m));
        let back = m.tuning.speed.careful;
        assert_eq!(wheels(&w.command(&p, &mut m)), (-back, -back));
        assert_eq!(m.holding_until, 100 + m.tuning.make_way.cycles);
        // The jam is over (nothing heard, no close call) but the hold runs its course.
        m.close_call_at = None;
        m.jam_heard_at = None;
        m.cycle = 100 + m.tuning.make_way.back_cycles;
        assert!(w.wants_control(&p, &m));
        assert_eq!(
            w.command(&p, &mut m).wheel_inputs(0.1, 0.1),
            (-0.1, -0.1),
            "brakes"
        );
        m.cycle = 100 + m.tuning.make_way.cycles;
        assert!(!w.wants_control(&p, &m), "released");
    }

    #[test]
    fn backing_into_something_it_holds_still_for_the_rest() {
        let mut w = MakeWay::new();
        let free = Scene::new(100).distances([0.2, 2.0, 2.0, 3.0]).build();
        let mut m = free.memory();
        jammed_against_a_lower_id(&mut m, 100);
        assert!(w.wants_control(&free.percept(), &m));
        assert!(wheels(&w.command(&free.percept(), &mut m)).0 < 0.0, "backs");
        let hit = Scene::new(101)
            .distances([0.6, 0.1, 2.0, 3.0])
            .collision()
            .build();
        m.cycle = 101;
        assert!(w.wants_control(&hit.percept(), &m));
        assert_eq!(w.command(&hit.percept(), &mut m).drive, Drive::Brake);
        m.cycle = 102;
        assert!(w.wants_control(&free.percept(), &m));
        assert_eq!(w.command(&free.percept(), &mut m).drive, Drive::Brake);
    }

    #[test]
    fn with_its_back_against_something_it_only_holds_still() {
        let scene = Scene::new(100).distances([0.2, 2.0, 2.0, 0.3]).build();
        let p = scene.percept();
        let mut m = scene.memory();
        let mut w = MakeWay::new();
        jammed_against_a_lower_id(&mut m, 100);
        assert!(w.wants_control(&p, &m));
        assert_eq!(w.command(&p, &mut m).drive, Drive::Brake);
    }

    #[test]
    fn the_lowest_id_a_robot_not_jammed_and_a_finishing_robot_go_on() {
        let scene = Scene::new(100).distances([0.2, 2.0, 2.0, 3.0]).build();
        let p = scene.percept();
        let mut w = MakeWay::new();
        // Jammed, but no lower id was heard: it is the one that goes first.
        let mut m = scene.memory();
        jammed_against_a_lower_id(&mut m, 100);
        m.jam_heard_at = None;
        assert!(!w.wants_control(&p, &m));
        // A lower id heard, but this robot had no close call: not its jam.
        m.jam_heard_at = Some(100);
        m.close_call_at = Some(100 - m.tuning.make_way.jam_memory - 1);
        assert!(!w.wants_control(&p, &m));
        // Visiting the target: never.
        m.close_call_at = Some(100);
        m.finish = FinishPhase::Visiting {
            since: 90,
            target: 0,
        };
        assert!(!w.wants_control(&p, &m));
        // Driving home it gives way like an explorer.
        m.finish = FinishPhase::Homing { since: 90 };
        assert!(w.wants_control(&p, &m));
    }
}
