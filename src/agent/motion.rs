//! Motion: intent-level commands (forward, arc, rotate, brake) mapped to wheel powers
//! clamped to ±0.15, plus the three LEDs and an optional Say.

/// Largest wheel power the simulator accepts.
pub const MAX_POWER: f64 = 0.15;

/// How the wheels should move this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Input powers for the left and right wheel.
    Wheels { left: f64, right: f64 },
    /// Stop now: inputs that cancel the wheels' lagged output, so the robot does not coast
    /// (out = (in + out_prev)/2 = 0 needs in = −out_prev).
    Brake,
}

/// One behaviour's decision for this cycle. LEDs left `None` keep their previous state.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    pub drive: Drive,
    pub visiting_led: Option<bool>,
    pub returning_led: Option<bool>,
    pub end_led: Option<bool>,
    pub say: Option<super::words::Word>,
}

impl Command {
    fn wheels(left: f64, right: f64) -> Command {
        Command {
            drive: Drive::Wheels {
                left: clamp_power(left),
                right: clamp_power(right),
            },
            visiting_led: None,
            returning_led: None,
            end_led: None,
            say: None,
        }
    }

    /// Straight ahead (negative = backwards).
    pub fn forward(speed: f64) -> Command {
        Command::arc(speed, 0.0)
    }

    /// Move at `speed` while turning `turn` rad/cycle (positive = left). The turn is kept and the
    /// speed reduced when both do not fit in the power limit.
    pub fn arc(speed: f64, turn: f64) -> Command {
        let half_turn = finite(turn / 2.0).clamp(-MAX_POWER, MAX_POWER);
        let room = MAX_POWER - half_turn.abs();
        let speed = finite(speed).clamp(-room, room);
        Command::wheels(speed - half_turn, speed + half_turn)
    }

    /// Turn in place at `rate` rad/cycle (positive = left).
    pub fn rotate(rate: f64) -> Command {
        Command::arc(0.0, rate)
    }

    /// Wheels to zero input (the robot coasts to a stop).
    pub fn idle() -> Command {
        Command::wheels(0.0, 0.0)
    }

    /// Stop at once (see [`Drive::Brake`]).
    pub fn brake() -> Command {
        Command {
            drive: Drive::Brake,
            ..Command::idle()
        }
    }

    pub fn with_visiting(mut self, on: bool) -> Command {
        self.visiting_led = Some(on);
        self
    }

    pub fn with_returning(mut self, on: bool) -> Command {
        self.returning_led = Some(on);
        self
    }

    pub fn with_end(mut self, on: bool) -> Command {
        self.end_led = Some(on);
        self
    }

    pub fn with_say(mut self, word: super::words::Word) -> Command {
        self.say = Some(word);
        self
    }

    /// The wheel inputs, given the estimated current outputs (used by `Brake`).
    pub fn wheel_inputs(&self, out_left: f64, out_right: f64) -> (f64, f64) {
        match self.drive {
            Drive::Wheels { left, right } => (left, right),
            Drive::Brake => (clamp_power(-out_left), clamp_power(-out_right)),
        }
    }
}

fn finite(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// Clamp a wheel power to ±0.15 (NaN becomes 0).
pub fn clamp_power(p: f64) -> f64 {
    finite(p).clamp(-MAX_POWER, MAX_POWER)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheels(c: &Command) -> (f64, f64) {
        c.wheel_inputs(0.0, 0.0)
    }

    #[test]
    fn forward_and_rotate_map_to_wheels() {
        assert_eq!(wheels(&Command::forward(0.1)), (0.1, 0.1));
        assert_eq!(wheels(&Command::forward(0.4)), (0.15, 0.15));
        assert_eq!(wheels(&Command::rotate(0.2)), (-0.1, 0.1));
        assert_eq!(wheels(&Command::rotate(-1.0)), (0.15, -0.15));
    }

    #[test]
    fn arc_keeps_the_turn_and_gives_up_speed() {
        let (l, r) = wheels(&Command::arc(0.15, 0.1));
        assert!((r - l - 0.1).abs() < 1e-12);
        assert!((r - 0.15).abs() < 1e-12 && (l - 0.05).abs() < 1e-12);
        let (l, r) = wheels(&Command::arc(0.05, -0.04));
        assert!((l - 0.07).abs() < 1e-12 && (r - 0.03).abs() < 1e-12);
    }

    #[test]
    fn brake_cancels_the_lagged_output() {
        let c = Command::brake();
        assert_eq!(c.wheel_inputs(0.12, -0.05), (-0.12, 0.05));
        assert_eq!(c.wheel_inputs(0.3, 0.0), (-0.15, 0.0));
    }

    #[test]
    fn nan_never_reaches_the_wheels() {
        assert_eq!(wheels(&Command::arc(f64::NAN, f64::INFINITY)), (0.0, 0.0));
    }
}
