//! The pose estimate: dead reckoning with the simulator's motor model (spec §5.1/§5.2), corrected
//! by the compass (latency-aware) and by GPS differences.
//!
//! The agent knows the wheel inputs it commanded; each running step the simulator computes
//! `out = (in + out_prev)/2` per wheel, `v = (L+R)/2`, `ω = R − L`, translates along the *old*
//! heading and then turns. A collision flag for a step means its translation was refused.

use std::collections::VecDeque;

use super::motion::clamp_power;
use super::percept::wrap_angle;

/// Steps of history kept for latency-aware corrections.
const HISTORY: usize = 64;

/// A position and heading in the agent's own frame (GPS frame minus the first GPS offset when GPS
/// is on; otherwise the start position is the origin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    /// Radians, [−π, π], counter-clockwise from +x.
    pub heading: f64,
}

impl Pose {
    pub fn distance_to(&self, x: f64, y: f64) -> f64 {
        (x - self.x).hypot(y - self.y)
    }

    /// Bearing of a point relative to the heading (radians, positive left).
    pub fn bearing_to(&self, x: f64, y: f64) -> f64 {
        wrap_angle((y - self.y).atan2(x - self.x) - self.heading)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    /// The Time this step produced.
    cycle: u32,
    dx: f64,
    dy: f64,
    refused: bool,
    /// Pose after the step.
    pose: Pose,
}

/// Dead-reckoning estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseEstimator {
    pose: Pose,
    out_left: f64,
    out_right: f64,
    last_cycle: Option<u32>,
    history: VecDeque<Step>,
    heading_known: bool,
    /// GPS reading minus estimated position, fixed at the first GPS reading.
    gps_origin: Option<(f64, f64)>,
    /// Total distance driven (for behaviours that need progress).
    odometer: f64,
}

impl Default for PoseEstimator {
    fn default() -> Self {
        PoseEstimator::new()
    }
}

impl PoseEstimator {
    pub fn new() -> PoseEstimator {
        PoseEstimator {
            pose: Pose::default(),
            out_left: 0.0,
            out_right: 0.0,
            last_cycle: None,
            history: VecDeque::with_capacity(HISTORY),
            heading_known: false,
            gps_origin: None,
            odometer: 0.0,
        }
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Estimated wheel outputs after the latest step.
    pub fn outputs(&self) -> (f64, f64) {
        (self.out_left, self.out_right)
    }

    pub fn odometer(&self) -> f64 {
        self.odometer
    }

    pub fn heading_known(&self) -> bool {
        self.heading_known
    }

    /// The run reached Time `cycle`; every step since the last one was driven with the given
    /// inputs (actions persist in the simulator). The first call only sets the clock.
    pub fn advance(&mut self, cycle: u32, in_left: f64, in_right: f64) {
        let Some(last) = self.last_cycle else {
            self.last_cycle = Some(cycle);
            return;
        };
        let in_left = clamp_power(in_left);
        let in_right = clamp_power(in_right);
        // A big jump means lost datagrams; integrating a bounded number of steps keeps it cheap.
        let steps = cycle.saturating_sub(last).min(HISTORY as u32);
        for k in 0..steps {
            self.out_left = (in_left + self.out_left) / 2.0;
            self.out_right = (in_right + self.out_right) / 2.0;
            let v = (self.out_left + self.out_right) / 2.0;
            let omega = self.out_right - self.out_left;
            let dx = v * self.pose.heading.cos();
            let dy = v * self.pose.heading.sin();
            self.pose.x += dx;
            self.pose.y += dy;
            self.pose.heading = wrap_angle(self.pose.heading + omega);
            self.odometer += v.abs();
            if self.history.len() == HISTORY {
                self.history.pop_front();
            }
            self.history.push_back(Step {
                cycle: cycle - steps + k + 1,
                dx,
                dy,
                refused: false,
                pose: self.pose,
            });
        }
        self.last_cycle = Some(cycle.max(last));
    }

    /// The step that produced Time `cycle` collided: its translation did not happen.
    pub fn refuse_translation(&mut self, cycle: u32) {
        let Some(index) = self.history.iter().position(|s| s.cycle == cycle) else {
            return;
        };
        let (dx, dy) = match self.history.get_mut(index) {
            Some(step) if !step.refused => {
                step.refused = true;
                (step.dx, step.dy)
            }
            _ => return,
        };
        for step in self.history.range_mut(index..) {
            step.pose.x -= dx;
            step.pose.y -= dy;
        }
        self.pose.x -= dx;
        self.pose.y -= dy;
        self.odometer -= dx.hypot(dy);
    }

    /// The estimated pose at Time `cycle` (the current pose for now or later).
    pub fn pose_at(&self, cycle: u32) -> Pose {
        if self.last_cycle.is_none_or(|last| cycle >= last) {
            return self.pose;
        }
        self.history
            .iter()
            .rev()
            .find(|s| s.cycle <= cycle)
            .map_or_else(
                || self.history.front().map_or(self.pose, |s| s.pose),
                |s| s.pose,
            )
    }

    /// A compass heading measured at Time `measured_at`. The first reading sets the heading;
    /// later ones pull it by `gain` times the error against the estimate of that time.
    pub fn correct_heading(&mut self, compass: f64, measured_at: u32, gain: f64) {
        let error = if self.heading_known {
            gain * wrap_angle(compass - self.pose_at(measured_at).heading)
        } else {
            self.heading_known = true;
            wrap_angle(compass - self.pose_at(measured_at).heading)
        };
        self.pose.heading = wrap_angle(self.pose.heading + error);
        for step in &mut self.history {
            step.pose.heading = wrap_angle(step.pose.heading + error);
        }
    }

    /// Moves the current estimate (a correction from a measurement of the lab's walls).
    pub fn shift(&mut self, dx: f64, dy: f64, dheading: f64) {
        self.pose.x += dx;
        self.pose.y += dy;
        self.pose.heading = wrap_angle(self.pose.heading + dheading);
    }

    /// A GPS position (unknown offset frame) measured now. The first reading fixes the offset;
    /// later ones pull the position by `gain`.
    pub fn correct_gps(&mut self, gps: (f64, f64), gain: f64) {
        let Some((ox, oy)) = self.gps_origin else {
            self.gps_origin = Some((gps.0 - self.pose.x, gps.1 - self.pose.y));
            return;
        };
        let dx = gain * (gps.0 - ox - self.pose.x);
        let dy = gain * (gps.1 - oy - self.pose.y);
        self.pose.x += dx;
        self.pose.y += dy;
        for step in &mut self.history {
            step.pose.x += dx;
            step.pose.y += dy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn full_speed_from_rest_follows_the_motor_lag() {
        let mut est = PoseEstimator::new();
        est.advance(0, 0.15, 0.15);
        let mut expected = Vec::new();
        for t in 1..=4 {
            est.advance(t, 0.15, 0.15);
            expected.push(est.pose().x);
        }
        let want = [0.075, 0.075 + 0.1125, 0.075 + 0.1125 + 0.13125];
        for (got, want) in expected.iter().zip(want) {
            assert!(close(*got, want), "{got} vs {want}");
        }
        assert!(close(est.pose().y, 0.0));
        assert!(close(est.pose().heading, 0.0));
    }

    #[test]
    fn translation_uses_the_old_heading() {
        let mut est = PoseEstimator::new();
        est.advance(0, 0.0, 0.0);
        est.advance(1, 0.05, 0.15);
        // out = 0.025 / 0.075: v = 0.05 along heading 0, then ω = 0.05.
        assert!(close(est.pose().x, 0.05));
        assert!(close(est.pose().y, 0.0));
        assert!(close(est.pose().heading, 0.05));
        est.advance(2, 0.05, 0.15);
        // out = 0.0375 / 0.1125: v = 0.075 along heading 0.05, ω = 0.075.
        assert!(close(est.pose().x, 0.05 + 0.075 * 0.05f64.cos()));
        assert!(close(est.pose().y, 0.075 * 0.05f64.sin()));
        assert!(close(est.pose().heading, 0.125));
    }

    #[test]
    fn missed_cycles_are_integrated_and_collisions_refuse_translation() {
        let mut est = PoseEstimator::new();
        est.advance(10, 0.0, 0.0);
        est.advance(12, 0.15, 0.15);
        assert!(close(est.pose().x, 0.075 + 0.1125));
        est.refuse_translation(12);
        assert!(close(est.pose().x, 0.075));
        est.refuse_translation(12);
        assert!(close(est.pose().x, 0.075), "a step is refused once");
        assert!(close(est.pose_at(11).x, 0.075));
    }

    #[test]
    fn compass_corrects_against_the_heading_of_its_time() {
        let mut est = PoseEstimator::new();
        est.advance(0, 0.0, 0.0);
        est.correct_heading(0.0, 0, 0.5);
        for t in 1..=3 {
            est.advance(t, -0.05, 0.05);
        }
        // ω per step: 0.025·2, 0.0375·2, 0.04375·2 → 0.05, 0.125, 0.2125.
        assert!(close(est.pose_at(1).heading, 0.05));
        assert!(close(est.pose().heading, 0.2125));
        // A compass reading of cycle 1 saying 0.15 (estimate there 0.05): +0.5·0.1 everywhere.
        est.correct_heading(0.15, 1, 0.5);
        assert!(close(est.pose().heading, 0.2625));
        assert!(close(est.pose_at(1).heading, 0.1));
        // The same reading again finds a smaller error: no run-away double correction.
        est.correct_heading(0.15, 1, 0.5);
        assert!(close(est.pose().heading, 0.2875));
    }

    #[test]
    fn gps_fixes_the_offset_then_corrects() {
        let mut est = PoseEstimator::new();
        est.advance(0, 0.0, 0.0);
        est.correct_gps((840.2, 394.4), 1.0);
        est.advance(1, 0.15, 0.15);
        assert!(close(est.pose().x, 0.075));
        est.correct_gps((840.3, 394.4), 1.0);
        assert!((est.pose().x - 0.1).abs() < 1e-9);
    }
}
