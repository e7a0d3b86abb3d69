//! The contact guard: the last word on the wheels. Whatever behaviour won, the speed along the
//! heading is capped so that next cycle's output (the motors lag: out = (in + out_prev)/2)
//! cannot close a gap an IR sensor sees in the direction of travel below `guard.margin`.
//!
//! The simulator flags a robot for a collision with another whenever their centres come closer
//! than 1.0 while it moves towards the other, however slowly (spec §5.3): a robot still
//! coasting from its last forward command, or creeping on with the noise of a turn in place,
//! scores one against a team-mate beside it. The guard gives up speed, and turn only where the
//! slower speed leaves no power for it.

use super::memory::Memory;
use super::motion::{Command, Drive, MAX_POWER};
use super::percept::Percept;
use crate::protocol::IR_SENSOR_COUNT;

/// The guard's memory: last cycle's gaps, to tell an obstacle coming closer by itself.
#[derive(Debug, Clone, Default)]
pub struct Guard {
    last: [Option<f64>; IR_SENSOR_COUNT],
}

impl Guard {
    pub fn new() -> Guard {
        Guard::default()
    }

    /// The wheel inputs of `command` with the speed along the heading capped (see the module
    /// comment), given the estimated current wheel `outputs`. Only robots that have heard a
    /// team-mate are guarded: a lone robot meets walls only, and on the competition labs the
    /// guard cost it as many missions as it saved (docs/team.md). A brake is left alone: a
    /// robot told to stand (holding at home, waiting) is not pushed off its place. Called every
    /// running cycle, so that the gaps it compares are a cycle apart.
    pub fn apply(
        &mut self,
        command: &Command,
        outputs: (f64, f64),
        p: &Percept,
        m: &Memory,
    ) -> (f64, f64) {
        let t = &m.tuning.guard;
        let coasting = 0.5 * (outputs.0 + outputs.1);
        let (ahead, behind) = self.room(p, m, coasting);
        let inputs = command.wheel_inputs(outputs.0, outputs.1);
        if !t.enabled || !m.team_mate_heard || command.drive == Drive::Brake {
            return inputs;
        }
        let speed = 0.5 * (inputs.0 + inputs.1);
        let turn = 0.5 * (inputs.1 - inputs.0);
        let next = 0.5 * (speed + coasting);
        // A gap already below the margin asks to back off it, at most `back_off` a cycle; boxed
        // in on both sides, the robot stands.
        let high = ahead.max(-t.back_off);
        let low = (-behind).min(t.back_off);
        let capped = if low > high {
            0.0
        } else {
            next.clamp(low, high)
        };
        if capped == next {
            return inputs;
        }
        // The cap comes first; the turn keeps what power is left.
        let speed = (2.0 * capped - coasting).clamp(-MAX_POWER, MAX_POWER);
        let room = MAX_POWER - speed.abs();
        let turn = turn.clamp(-room, room);
        (speed - turn, speed + turn)
    }

    /// The largest output speed forward and backward that keeps every gap seen in that
    /// direction above the margin (negative when a gap is already below it). The margin grows
    /// by what a gap closed last cycle beyond the robot's own move: a team-mate coming on.
    fn room(&mut self, p: &Percept, m: &Memory, coasting: f64) -> (f64, f64) {
        let t = &m.tuning.guard;
        let mut ahead = f64::INFINITY;
        let mut behind = f64::INFINITY;
        for (i, &angle) in p.ir_angles.iter().enumerate() {
            let reading = p.obstacle.get(i).copied().flatten();
            let last = std::mem::replace(&mut self.last[i], reading.map(|r| r.value));
            let Some(reading) = reading else {
                continue;
            };
            let along = angle.cos();
            if along.abs() < t.min_cosine {
                continue;
            }
            let coming = last.map_or(0.0, |l| {
                (l - reading.value - coasting * along).clamp(0.0, t.max_coming)
            });
            // How fast the gap closes per unit of speed, taken along the sensor's axis: a side
            // sensor's nearest reading is often a team-mate beside, which a move ahead barely
            // nears (the cone's edge nearest the heading would stop robots passing each other).
            let rate = along.abs();
            let limit = (reading.value - t.margin - coming) / rate;
            if along > 0.0 {
                ahead = ahead.min(limit);
            } else {
                behind = behind.min(limit);
            }
        }
        (ahead, behind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::Scene;
    use crate::agent::tuning::GuardTuning;

    fn speed(w: (f64, f64)) -> f64 {
        0.5 * (w.0 + w.1)
    }

    /// Wheel inputs as a command.
    fn wheels(inputs: (f64, f64)) -> Command {
        let (speed, turn) = (0.5 * (inputs.0 + inputs.1), inputs.1 - inputs.0);
        Command::arc(speed, turn)
    }

    /// The guarded inputs for `inputs` at `outputs` with the IR gaps `gaps` (front, left,
    /// right, back), by a guard that saw nothing before.
    fn guarded(gaps: [f64; 4], inputs: (f64, f64), outputs: (f64, f64)) -> (f64, f64) {
        let scene = Scene::new(7).distances(gaps).build();
        Guard::new().apply(&wheels(inputs), outputs, &scene.percept(), &team(&scene))
    }

    /// The scene's memory, of a robot that has heard a team-mate.
    fn team(scene: &Scene) -> Memory {
        let mut m = scene.memory();
        m.team_mate_heard = true;
        m
    }

    #[test]
    fn a_free_way_leaves_the_wheels_alone() {
        let w = guarded([2.0; 4], (0.15, 0.15), (0.1, 0.1));
        assert_eq!(w, (0.15, 0.15));
    }

    #[test]
    fn coasting_into_something_close_is_braked_and_the_turn_kept() {
        // Something 0.06 ahead: next cycle's output may close at most 0.06 − margin.
        let margin = GuardTuning::default().margin;
        let w = guarded([0.06, 2.0, 2.0, 2.0], (-0.1, 0.1), (0.1, 0.1));
        let next = 0.5 * (speed(w) + 0.1);
        assert!((next - (0.06 - margin)).abs() < 1e-9, "next {next}");
        assert!((w.1 - w.0 - 0.2).abs() < 1e-9, "the turn is kept: {w:?}");
        // No power left for the whole turn: the cap comes first.
        let w = guarded([0.06, 2.0, 2.0, 2.0], (-0.15, 0.15), (0.1, 0.1));
        let next = 0.5 * (speed(w) + 0.1);
        assert!((next - (0.06 - margin)).abs() < 1e-9, "next {next}");
        assert!((w.0 + 0.15).abs() < 1e-9 && w.1 > w.0, "{w:?}");
    }

    #[test]
    fn a_contact_ahead_backs_off_a_little_if_the_way_behind_is_clear() {
        let back_off = GuardTuning::default().back_off;
        let w = guarded([0.01, 2.0, 2.0, 2.0], (-0.125, 0.125), (0.0, 0.0));
        let next = 0.5 * speed(w);
        assert!((next + back_off).abs() < 1e-9, "next {next}");
        let w = guarded([0.01, 2.0, 2.0, 0.01], (-0.125, 0.125), (0.0, 0.0));
        assert!(speed(w).abs() < 1e-9, "boxed in: no way to go, {w:?}");
    }

    #[test]
    fn a_side_obstacle_caps_the_speed_only_when_close() {
        let w = guarded([2.0, 0.3, 2.0, 2.0], (0.15, 0.15), (0.15, 0.15));
        assert_eq!(w, (0.15, 0.15));
        // At 0.05 by the sensor at 60°: the gap closes by cos 60° of the speed.
        let margin = GuardTuning::default().margin;
        let w = guarded([2.0, 0.05, 2.0, 2.0], (0.15, 0.15), (0.15, 0.15));
        let next = 0.5 * (speed(w) + 0.15);
        let cap = (0.05 - margin) / 0.5;
        assert!((next - cap).abs() < 1e-9, "next {next}, cap {cap}");
    }

    #[test]
    fn backing_is_capped_by_the_rear_sensor() {
        let margin = GuardTuning::default().margin;
        let w = guarded([2.0, 2.0, 2.0, 0.05], (-0.08, -0.08), (-0.08, -0.08));
        let next = 0.5 * (speed(w) - 0.08);
        assert!((next + (0.05 - margin)).abs() < 1e-9, "next {next}");
    }

    #[test]
    fn a_gap_closing_by_itself_widens_the_margin() {
        // Standing still, the gap ahead went from 0.4 to 0.25: something comes on at 0.15 a
        // cycle, so the robot may not drive on into it.
        let t = GuardTuning::default();
        let mut guard = Guard::new();
        let before = Scene::new(7).distances([0.4, 2.0, 2.0, 2.0]).build();
        let m = team(&before);
        let brake = Command::brake();
        assert_eq!(
            guard.apply(&brake, (0.0, 0.0), &before.percept(), &m),
            (0.0, 0.0)
        );
        let now = Scene::new(8).distances([0.25, 2.0, 2.0, 2.0]).build();
        let w = guard.apply(&wheels((0.15, 0.15)), (0.0, 0.0), &now.percept(), &m);
        let next = 0.5 * speed(w);
        assert!(
            (next - (0.25 - t.margin - 0.15)).abs() < 1e-9,
            "next {next}"
        );
        // A guard that did not see it coming lets it on.
        assert_eq!(
            Guard::new().apply(&wheels((0.15, 0.15)), (0.0, 0.0), &now.percept(), &m),
            (0.15, 0.15)
        );
    }

    #[test]
    fn switched_off_it_changes_nothing() {
        let scene = Scene::new(7).distances([0.01, 2.0, 2.0, 2.0]).build();
        let mut m = team(&scene);
        m.tuning.guard.enabled = false;
        let w = Guard::new().apply(&wheels((0.1, 0.1)), (0.1, 0.1), &scene.percept(), &m);
        assert_eq!(w, (0.1, 0.1));
    }

    #[test]
    fn a_lone_robot_is_not_guarded() {
        let scene = Scene::new(7).distances([0.01, 2.0, 2.0, 2.0]).build();
        let m = scene.memory();
        assert!(!m.team_mate_heard);
        let w = Guard::new().apply(&wheels((0.1, 0.1)), (0.1, 0.1), &scene.percept(), &m);
        assert_eq!(w, (0.1, 0.1));
    }

    #[test]
    fn a_brake_is_left_alone_whatever_comes_close() {
        // Holding at home with a team-mate pressing in: it stands, it does not back off.
        let scene = Scene::new(7).distances([0.01, 2.0, 2.0, 2.0]).build();
        let w = Guard::new().apply(
            &Command::brake(),
            (0.02, 0.0),
            &scene.percept(),
            &team(&scene),
        );
        assert_eq!(w, (-0.02, 0.0));
    }
}
