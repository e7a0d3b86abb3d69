//! Reading the actions each robot queued since the last step (spec §4.1 step 1): motors, LEDs,
//! sensor requests (at most NRequestsPerCycle granted) and Say. Datagrams that failed to decode
//! are counted and skipped; the rest of the queue is still read.

use super::engine::Simulator;
use super::robot::{QueuedAction, Robot};
use crate::protocol::{Actions, IR_SENSOR_COUNT, MAX_SAY_LEN, RobotState, SensorId};

/// The largest wheel power (either sign).
const MAX_POWER: f64 = 0.15;

/// A wheel power as the simulator takes it: NaN is 0, the rest clamped to ±[`MAX_POWER`].
fn motor_power(value: f64) -> f64 {
    if value.is_nan() {
        0.0
    } else {
        value.clamp(-MAX_POWER, MAX_POWER)
    }
}

impl Simulator {
    /// Empty every robot's queue into its state for this step.
    pub(super) fn read_actions(&mut self) {
        let limit = self.params.n_requests_per_cycle;
        let n_beacons = self.lab.beacons.len();
        let mut bad = 0;
        let mut dropped = 0;
        for robot in self.slots.iter_mut().flatten() {
            robot.begin_step(n_beacons);
            while let Some(action) = robot.queue.pop_front() {
                let actions = match action {
                    // The reference stops reading the queue for the step here; we only count.
                    QueuedAction::Bad => {
                        bad += 1;
                        continue;
                    }
                    QueuedAction::Good(actions) => actions,
                };
                if robot.state == RobotState::Removed {
                    continue;
                }
                robot.apply_motors_and_leds(&actions);
                dropped += robot.grant_requests(&actions.sensor_requests, limit);
                if let Some(text) = &actions.say
                    && text.chars().count() <= MAX_SAY_LEN
                {
                    robot.say = Some(text.clone());
                }
            }
        }
        self.output.bad_actions = bad;
        self.output.late_requests_dropped = dropped;
    }
}

impl Robot {
    /// Forget the previous step's Say, ReturningLed receipt and sensor requests.
    fn begin_step(&mut self, n_beacons: usize) {
        self.say = None;
        self.returning_led_received = false;
        self.requests_granted = 0;
        let r = &mut self.requested;
        r.collision = false;
        r.ground = false;
        r.compass = false;
        r.ir = [false; IR_SENSOR_COUNT];
        r.beacons.clear();
        r.beacons.resize(n_beacons, false);
    }

    fn apply_motors_and_leds(&mut self, actions: &Actions) {
        if let Some(l) = actions.left_motor {
            self.in_left = motor_power(l);
        }
        if let Some(r) = actions.right_motor {
            self.in_right = motor_power(r);
        }
        if let Some(on) = actions.end_led {
            self.leds.end = on;
        }
        if let Some(on) = actions.returning_led {
            self.leds.returning = on;
            self.returning_led_received = true;
        }
        if let Some(on) = actions.visiting_led {
            self.leds.visiting = on;
        }
    }

    /// Grant requests in order while fewer than `limit` were granted this step; returns how
    /// many known requests were dropped beyond it. Unknown ids do not count; GPS and the line
    /// sensor are never requestable but still count.
    fn grant_requests(&mut self, requests: &[SensorId], limit: u32) -> u32 {
        let mut dropped = 0;
        for request in requests {
            let slot: Option<&mut bool> = match request {
                SensorId::Collision => Some(&mut self.requested.collision),
                SensorId::Ground => Some(&mut self.requested.ground),
                SensorId::Compass => Some(&mut self.requested.compass),
                SensorId::Ir(i) => self.requested.ir.get_mut(usize::from(*i)),
                SensorId::Beacon(b) => usize::try_from(*b)
                    .ok()
                    .and_then(|b| self.requested.beacons.get_mut(b)),
                SensorId::Gps | SensorId::LineSensor => None,
                SensorId::Unknown(_) => continue,
            };
            let known = slot.is_some() || matches!(request, SensorId::Gps | SensorId::LineSensor);
            if !known {
                continue;
            }
            if self.requests_granted < limit {
                self.requests_granted += 1;
                if let Some(flag) = slot {
                    *flag = true;
                }
            } else {
                dropped += 1;
            }
        }
        dropped
    }
}
