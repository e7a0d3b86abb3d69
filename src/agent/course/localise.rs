//! The course agents' pose estimate: the motor model predicts (spec §6, from the agent's own last
//! wheel inputs; no translation in a colliding step), the compass corrects the heading, GPS the
//! position when it is on, and without GPS the IR distances to the walls hold the position. The
//! walls lie on even coordinates of the 2 × 2 cell grid (the prior), and a side the map believes
//! open is no wall to measure against. No I/O: one cycle's [`Measurements`] in, a [`Pose`] out.
//!
//! Wall corrections are gated by the innovation and weighted by a Kalman gain: each axis keeps a
//! variance that grows with the distance driven and shrinks with every wall reading, whose own
//! variance follows from the IR noise at that distance (docs/localisation.md has the methods
//! measured).

use std::f64::consts::PI;

use crate::agent::percept::wrap_angle;
use crate::agent::pose::{Pose, PoseEstimator};
use crate::protocol::Parameters;

use super::cells::{Cell, Dir, Passage, cell_at, centre};
use super::{CourseTuning, Ir};

/// IR slots of the course placement.
const FRONT: usize = 0;
const LEFT: usize = 1;
const RIGHT: usize = 2;

/// What one cycle tells the estimate, before the walls.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurements {
    /// The Time of these Measures.
    pub time: u32,
    /// The wheel inputs the agent sent last (they drove every step since).
    pub wheels: (f64, f64),
    /// The step that produced `time` collided.
    pub collided: bool,
    /// Compass heading (degrees) and the Time it was measured.
    pub compass: Option<(f64, u32)>,
    pub gps: Option<(f64, f64)>,
}

/// How the wall readings weigh against the prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallGain {
    /// The same share of every innovation.
    Fixed { side: f64, front: f64 },
    /// Prediction variance against reading variance, per axis.
    Kalman,
}

/// The localiser's knobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocaliseTuning {
    /// While the compass holds the heading the walls need only trim the position; without it
    /// they hold the heading too.
    pub gain_with_compass: WallGain,
    pub gain_without_compass: WallGain,
    /// The compass holds the heading while its last reading is at most this many cycles old.
    pub compass_memory: u32,
    /// Heading correction (radians) per unit of lateral innovation from a side wall.
    pub heading_per_lateral: f64,
    /// Kalman: position variance added per unit driven, and its floor after a reading.
    pub drift_per_unit: f64,
    pub variance_floor: f64,
    /// Kalman: variance of a wall reading beyond the IR noise (the cone's nearest point is not
    /// always the perpendicular distance).
    pub model_variance: f64,
}

impl Default for LocaliseTuning {
    fn default() -> Self {
        LocaliseTuning {
            gain_with_compass: WallGain::Fixed {
                side: 0.06,
                front: 0.1,
            },
            gain_without_compass: WallGain::Fixed {
                side: 0.1,
                front: 0.15,
            },
            compass_memory: 10,
            heading_per_lateral: 0.08,
            drift_per_unit: 0.004,
            variance_floor: 0.0004,
            model_variance: 0.001,
        }
    }
}

/// Which walls the map believes in: a side it knows open is not measured against.
pub trait WallBelief {
    fn passage(&self, cell: Cell, dir: Dir) -> Passage;
}

/// No map: every side may be a wall (the grid prior alone).
pub struct GridOnly;

impl WallBelief for GridOnly {
    fn passage(&self, _: Cell, _: Dir) -> Passage {
        Passage::Unknown
    }
}

impl WallBelief for super::cells::CellMap {
    fn passage(&self, cell: Cell, dir: Dir) -> Passage {
        super::cells::CellMap::passage(self, cell, dir)
    }
}

/// The pose estimate of one course robot.
#[derive(Debug, Clone)]
pub struct Localiser {
    estimator: PoseEstimator,
    tuning: LocaliseTuning,
    compass_gain: f64,
    gps_gain: f64,
    /// Standard deviation of an IR value (the parameters' ObstacleNoise).
    ir_noise: f64,
    /// Kalman: variance of x and y.
    variance: [f64; 2],
    odometer: f64,
    /// The Time of the latest Measures, and of the latest compass reading.
    time: u32,
    compass_time: Option<u32>,
}

impl Localiser {
    pub fn new(params: &Parameters, tuning: LocaliseTuning) -> Localiser {
        let gain = |noise: f64| if noise > 0.0 { 0.2 } else { 1.0 };
        Localiser {
            estimator: PoseEstimator::new(),
            tuning,
            compass_gain: gain(params.compass_noise),
            gps_gain: gain(params.gps_lin_noise),
            ir_noise: params.obstacle_noise.max(0.01),
            variance: [tuning.variance_floor; 2],
            odometer: 0.0,
            time: 0,
            compass_time: None,
        }
    }

    pub fn pose(&self) -> Pose {
        self.estimator.pose()
    }

    /// Estimated wheel outputs after the latest step.
    pub fn outputs(&self) -> (f64, f64) {
        self.estimator.outputs()
    }

    /// Kalman: the standard deviation of the position along x and y.
    pub fn spread(&self) -> (f64, f64) {
        (self.variance[0].sqrt(), self.variance[1].sqrt())
    }

    /// The motor model up to `m.time`, then the compass and GPS.
    pub fn predict(&mut self, m: &Measurements) {
        let e = &mut self.estimator;
        e.advance(m.time, m.wheels.0, m.wheels.1);
        if m.collided {
            e.refuse_translation(m.time);
        }
        if let Some((deg, measured_at)) = m.compass {
            e.correct_heading(deg * PI / 180.0, measured_at, self.compass_gain);
            self.compass_time = Some(m.time);
        }
        self.time = m.time;
        if let Some(gps) = m.gps {
            e.correct_gps(gps, self.gps_gain);
        }
        let driven = e.odometer() - self.odometer;
        self.odometer = e.odometer();
        for v in &mut self.variance {
            *v += self.tuning.drift_per_unit * driven;
        }
    }

    /// Holds the position to the walls while driving along `dir`: a side wall gives the offset
    /// from the corridor's centre line (and its drift the heading), a wall ahead the distance
    /// along it.
    pub fn hold_to_walls(&mut self, t: &CourseTuning, dir: Dir, ir: &Ir, walls: &dyn WallBelief) {
        let pose = self.estimator.pose();
        if wrap_angle(pose.heading - dir.angle()).abs() > 0.3 {
            return;
        }
        let cell = cell_at(pose.x, pose.y);
        let (cx, cy) = centre(cell);
        let (ux, uy) = (dir.angle().cos(), dir.angle().sin());
        let (nx, ny) = (-uy, ux);
        let along = (pose.x - cx) * ux + (pose.y - cy) * uy;
        let lateral = (pose.x - cx) * nx + (pose.y - cy) * ny;
        let reading = |slot: usize| ir[slot].filter(|&v| v > 0.0);
        // A wall this close is no stray ray from beyond an opening, wherever along the cell.
        let counts =
            |v: f64| v > t.wall_threshold && (along.abs() < t.side_span || v > t.close_wall);
        let believed = |side: Dir| walls.passage(cell, side) != Passage::Open;
        // Side walls: faces 0.9 from the centre line, the sensors 0.5 out from the robot's centre.
        let mut side = Vec::with_capacity(2);
        if let Some(v) = reading(LEFT).filter(|&v| counts(v) && believed(dir.turned(1))) {
            side.push((0.4 - 1.0 / v, v));
        }
        if let Some(v) = reading(RIGHT).filter(|&v| counts(v) && believed(dir.turned(-1))) {
            side.push((1.0 / v - 0.4, v));
        }
        let lateral_axis = usize::from(dir.step().0 != 0);
        for (measured, value) in side {
            let innovation = measured - lateral;
            // A wall this close is no stray ray: believe it even far from the estimate.
            let gate = if value > t.close_wall { 0.5 } else { 0.25 };
            if innovation.abs() < gate {
                let gain = self.gain(lateral_axis, value, true);
                let heading = self.tuning.heading_per_lateral * innovation;
                self.estimator
                    .shift(gain * innovation * nx, gain * innovation * ny, heading);
            }
        }
        // The wall ahead: its face 0.9 before the centre of the cell it closes.
        if let Some(v) = reading(FRONT).filter(|&v| v > 0.9) {
            let d = 1.0 / v;
            let face = 0.9 + 2.0 * ((along + 0.5 + d - 0.9) / 2.0).round();
            let innovation = (face - 0.5 - d) - along;
            if innovation.abs() < 0.3 {
                let gain = self.gain(1 - lateral_axis, v, false);
                self.estimator
                    .shift(gain * innovation * ux, gain * innovation * uy, 0.0);
            }
        }
    }

    /// The share of an innovation on `axis` from an IR `value` to take (Kalman: and the
    /// variance it leaves).
    fn gain(&mut self, axis: usize, value: f64, side: bool) -> f64 {
        let compass = self
            .compass_time
            .is_some_and(|t| self.time.saturating_sub(t) <= self.tuning.compass_memory);
        let method = if compass {
            self.tuning.gain_with_compass
        } else {
            self.tuning.gain_without_compass
        };
        match method {
            WallGain::Fixed { side: s, front: f } => {
                if side {
                    s
                } else {
                    f
                }
            }
            WallGain::Kalman => {
                // d = 1/v: an error of σ in v is one of σ·d² in distance.
                let d = 1.0 / value;
                let r = (self.ir_noise * d * d).powi(2) + self.tuning.model_variance;
                let p = self.variance[axis];
                let k = p / (p + r);
                self.variance[axis] = ((1.0 - k) * p).max(self.tuning.variance_floor);
                k
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn localiser(gain: WallGain) -> Localiser {
        let tuning = LocaliseTuning {
            gain_with_compass: gain,
            gain_without_compass: gain,
            ..LocaliseTuning::default()
        };
        Localiser::new(&Parameters::default(), tuning)
    }

    /// Drives east at `power` from Time 0 to `to`, with the compass saying 0°.
    fn drive_east(l: &mut Localiser, to: u32, power: f64) {
        for time in 0..=to {
            l.predict(&Measurements {
                time,
                wheels: (power, power),
                compass: Some((0.0, time)),
                ..Measurements::default()
            });
        }
    }

    /// Left and right walls of a corridor whose centre line is `offset` to the robot's right.
    fn side_readings(offset: f64) -> Ir {
        [
            None,
            Some(1.0 / (0.4 + offset)),
            Some(1.0 / (0.4 - offset)),
            None,
        ]
    }

    #[test]
    fn the_motor_model_predicts_and_a_collision_refuses_the_translation() {
        let mut l = localiser(WallGain::Kalman);
        drive_east(&mut l, 10, 0.1);
        let x = l.pose().x;
        assert!(x > 0.8 && x < 1.0, "x {x}");
        l.predict(&Measurements {
            time: 11,
            wheels: (0.1, 0.1),
            collided: true,
            compass: Some((0.0, 11)),
            ..Measurements::default()
        });
        assert!((l.pose().x - x).abs() < 1e-12);
    }

    #[test]
    fn side_walls_pull_the_estimate_to_the_measured_offset() {
        let mut l = localiser(WallGain::Fixed {
            side: 0.25,
            front: 0.3,
        });
        // The robot is truly 0.1 right of the centre line (y = −0.1); the estimate says 0.
        for _ in 0..40 {
            l.hold_to_walls(
                &CourseTuning::default(),
                Dir::East,
                &side_readings(0.1),
                &GridOnly,
            );
        }
        assert!((l.pose().y + 0.1).abs() < 0.005, "y {}", l.pose().y);
    }

    #[test]
    fn a_side_the_map_knows_open_is_not_measured_against() {
        struct OpenLeft;
        impl WallBelief for OpenLeft {
            fn passage(&self, _: Cell, dir: Dir) -> Passage {
                if dir == Dir::North {
                    Passage::Open
                } else {
                    Passage::Unknown
                }
            }
        }
        let mut l = localiser(WallGain::Fixed {
            side: 0.25,
            front: 0.3,
        });
        // A stray reading on the left says 0.2 right; there is no right wall.
        let ir = [None, Some(1.0 / 0.6), None, None];
        l.hold_to_walls(&CourseTuning::default(), Dir::East, &ir, &OpenLeft);
        assert_eq!(l.pose().y, 0.0);
    }

    #[test]
    fn the_wall_ahead_fixes_the_distance_along_the_corridor() {
        let mut l = localiser(WallGain::Fixed {
            side: 0.25,
            front: 0.3,
        });
        // Truly 0.2 before the centre: the wall's face is 0.9 + 0.2 away, the sensor 0.5 out.
        let ir = [Some(1.0 / 0.6), None, None, None];
        for _ in 0..40 {
            l.hold_to_walls(&CourseTuning::default(), Dir::East, &ir, &GridOnly);
        }
        assert!((l.pose().x + 0.2).abs() < 0.005, "x {}", l.pose().x);
    }

    #[test]
    fn kalman_trusts_a_wall_more_after_a_long_drive_and_less_once_fixed() {
        let mut l = localiser(WallGain::Kalman);
        drive_east(&mut l, 100, 0.15);
        let before = l.spread().1;
        let mut gains = Vec::new();
        for _ in 0..3 {
            let y = l.pose().y;
            l.hold_to_walls(
                &CourseTuning::default(),
                Dir::East,
                &side_readings(0.1),
                &GridOnly,
            );
            gains.push((l.pose().y - y) / (-0.1 - y));
        }
        assert!(l.spread().1 < before);
        assert!(
            gains[0] > gains[1] && gains[1] > gains[2],
            "gains {gains:?}"
        );
    }
}
