//! What every robot senses (spec §6): each step's IR, beacon, compass, ground, collision, GPS and
//! line-sensor readings into the robots' latency FIFOs, and the Measures built from them.
//!
//! The noise of one robot is drawn in a fixed order (IR 0..3, beacons, compass, GPS, line
//! sensor) so that a seed gives the same readings whatever else changes.

use super::SimState;
use super::engine::{Simulator, StepOutput};
use super::geometry::{Point, angle_diff_abs, normalize, wrap_once};
use super::rng::SimRng;
use super::robot::{ROBOT_RADIUS, Robot};
use super::world::{Cone, IR_HALF_CONE, World};
use crate::protocol::{
    Beacon, BeaconMeasure, BeaconReading, Buttons, Gps, HeardMessage, IR_SENSOR_COUNT, Lab,
    Measures, Parameters, RobotState, ScoreReport,
};

/// Robots this far apart or more do not hear each other.
const HEARING_RANGE: f64 = 8.0;
/// How far ahead of the centre the line sensor's row lies.
const LINE_SENSOR_AHEAD: f64 = 0.438;
/// The line sensor's seven points across the heading, left to right.
const LINE_SENSOR_OFFSETS: [f64; 7] = [0.24, 0.16, 0.08, 0.0, -0.08, -0.16, -0.24];

fn round_tenth(v: f64) -> f64 {
    (10.0 * v + 0.5).floor() / 10.0
}

fn round_unit(v: f64) -> f64 {
    (v + 0.5).floor()
}

/// What every robot's readings of one step are computed from.
struct Senses<'a> {
    params: &'a Parameters,
    world: &'a World,
    lab: &'a Lab,
    /// Every slot's robot centre and whether it is removed.
    others: &'a [Option<(Point, bool)>],
    gps_offset: Point,
    obstacle_std: f64,
    beacon_std: f64,
    compass_std: f64,
}

impl Senses<'_> {
    /// Push one step's readings of the robot in slot `index` into its FIFOs.
    fn update(&self, index: usize, robot: &mut Robot, running: bool) {
        let c = robot.pos;
        let theta = robot.dir;
        let rng = if running {
            &mut robot.noise
        } else {
            &mut robot.idle_noise
        };
        for k in 0..IR_SENSOR_COUNT {
            let value = self.ir(index, c, theta + robot.ir_angles[k], rng);
            robot.ir_fifo[k].push(value);
        }
        for (b, beacon) in self.lab.beacons.iter().enumerate() {
            let reading = self.beacon(beacon, c, theta, rng);
            if let Some(fifo) = robot.beacon_fifo.get_mut(b) {
                fifo.push(reading);
            }
        }
        let compass = round_unit(wrap_once(theta + rng.gaussian(self.compass_std)).to_degrees());
        robot.compass_fifo.push(compass);
        robot.ground_fifo.push(self.ground(c));
        let collided = robot.collision_wall || robot.collision_robot;
        robot.collision_fifo.push(collided);
        if self.params.gps {
            robot.gps = self.gps(c, rng);
        }
        for (bit, lateral) in robot.line.iter_mut().zip(LINE_SENSOR_OFFSETS) {
            let point = c.plus(Point::new(LINE_SENSOR_AHEAD, lateral).rotate(theta));
            let truth = self.world.inside_inner_wall(point);
            *bit = if rng.keep(self.params.line_sensor_true_prob) {
                truth
            } else {
                !truth
            };
        }
    }

    /// The IR sensor pointing along `psi` of the robot centred at `c` in slot `index`.
    fn ir(&self, index: usize, c: Point, psi: f64, rng: &mut SimRng) -> f64 {
        let p = c.plus(Point::polar(psi).scale(ROBOT_RADIUS));
        let d = ir_distance(self.world, self.others, index, p, psi);
        let ideal = match d {
            Some(d) if d > 0.01 => 1.0 / d,
            _ => 100.0,
        };
        round_tenth(ideal + rng.gaussian(self.obstacle_std))
    }

    /// The beacon sensor of a robot at `c` heading `theta` (spec §6.2).
    fn beacon(&self, beacon: &Beacon, c: Point, theta: f64, rng: &mut SimRng) -> BeaconReading {
        let target = Point::new(beacon.x, beacon.y);
        let distance = c.dist(target);
        // On the beacon itself the reference's angle of the zero vector is −90°
        // (traces/08-c1-control, the robot starting on beacon 0).
        let bearing = if c == target {
            -std::f64::consts::FRAC_PI_2
        } else {
            c.bearing_to(target)
        };
        let blocked = self.world.blocks(c, bearing, beacon.height, distance);
        let noisy = normalize(bearing - theta) + rng.gaussian(self.beacon_std);
        if !blocked && noisy.abs() <= self.params.beacon_aperture {
            BeaconReading::Visible(round_unit(wrap_once(noisy).to_degrees()))
        } else {
            BeaconReading::NotVisible
        }
    }

    /// The ground sensor: the last target whose area holds the whole disc, or −1.
    fn ground(&self, c: Point) -> i32 {
        self.lab
            .targets
            .iter()
            .rposition(|t| c.dist(Point::new(t.x, t.y)) <= t.radius - ROBOT_RADIUS)
            .and_then(|i| i32::try_from(i).ok())
            .unwrap_or(-1)
    }

    fn gps(&self, c: Point, rng: &mut SimRng) -> Gps {
        let params = self.params;
        let x = round_tenth(c.x + rng.gaussian(params.gps_lin_noise) + self.gps_offset.x);
        let y = round_tenth(c.y + rng.gaussian(params.gps_lin_noise) + self.gps_offset.y);
        // The heading is drawn like the reference does but never sent.
        let _ = rng.gaussian(params.gps_dir_noise);
        Gps { x, y, dir: None }
    }
}

/// The IR distance candidates of spec §6.1 for a sensor at `p` pointing along `psi`.
fn ir_distance(
    world: &World,
    robots: &[Option<(Point, bool)>],
    own: usize,
    p: Point,
    psi: f64,
) -> Option<f64> {
    let cone = Cone::new(p, psi);
    let mut best = world.nearest_wall_in_cone(&cone);
    let consider = |best: &mut Option<f64>, d: f64| {
        if best.is_none_or(|b| d < b) {
            *best = Some(d);
        }
    };
    for (k, other) in robots.iter().enumerate() {
        let Some((q, removed)) = other else { continue };
        if k == own || *removed {
            continue;
        }
        let distance = q.dist(p);
        // Every candidate of another robot is at least D − 0.5 (its nearest point): one that
        // far cannot win, so skip its trigonometry.
        if best.is_some_and(|b| distance - ROBOT_RADIUS > b + 1e-6) {
            continue;
        }
        let delta = angle_diff_abs(p.bearing_to(*q), psi);
        let margin = (ROBOT_RADIUS / distance).asin();
        // A sensor inside the other disc reads 100 whatever its direction (03-robots-say).
        if delta <= IR_HALF_CONE || distance < ROBOT_RADIUS {
            consider(&mut best, distance - ROBOT_RADIUS);
        } else if delta <= IR_HALF_CONE + margin {
            let off = delta - IR_HALF_CONE;
            let l = distance * off.sin();
            consider(&mut best, distance * off.cos() - (0.25 - l * l).sqrt());
        }
    }
    best
}

/// Fill `m` with what `robot` is sent: its requested (or unrequestable) sensors as their FIFOs
/// report them, its score, LEDs and the buttons.
fn fill_measures(m: &mut Measures, robot: &Robot, params: &Parameters, buttons: Buttons) {
    let req = &robot.requested;
    m.collision =
        (!params.collision_requestable || req.collision).then(|| robot.collision_fifo.read());
    m.compass = (params.compass_sensor && (!params.compass_requestable || req.compass))
        .then(|| robot.compass_fifo.read());
    m.ground = (!params.ground_requestable || req.ground).then(|| robot.ground_fifo.read());
    for k in 0..IR_SENSOR_COUNT {
        m.ir[k] = (!params.obstacle_requestable || req.ir[k]).then(|| robot.ir_fifo[k].read());
    }
    m.beacons.clear();
    if params.beacon_sensor {
        for (b, fifo) in robot.beacon_fifo.iter().enumerate() {
            let requested = req.beacons.get(b).copied().unwrap_or(false);
            if !params.beacon_requestable || requested {
                m.beacons.push(BeaconMeasure {
                    id: u32::try_from(b).unwrap_or(u32::MAX),
                    reading: fifo.read(),
                });
            }
        }
    }
    m.gps = params.gps.then_some(robot.gps);
    m.line_sensor = Some(robot.line);
    if params.score_sensor {
        let score = m.score.get_or_insert_with(ScoreReport::default);
        robot.write_score(score);
    } else {
        m.score = None;
    }
    m.leds = Some(robot.leds);
    m.buttons = Some(buttons);
}

/// Fill `m.messages` with what `listener` hears: this step's Say of every robot in range,
/// itself included, in slot order.
fn fill_messages(m: &mut Measures, listener: &Robot, slots: &[Option<Robot>]) {
    m.messages.clear();
    for speaker in slots.iter().flatten() {
        if speaker.state == RobotState::Removed {
            continue;
        }
        if let Some(text) = &speaker.say
            && !text.is_empty()
            && speaker.pos.dist(listener.pos) < HEARING_RANGE
        {
            m.messages.push(HeardMessage {
                from: speaker.id,
                text: text.clone(),
            });
        }
    }
}

impl Simulator {
    /// Every robot's readings of this step into its FIFOs, with the running or the idle noise.
    pub(super) fn update_sensors(&mut self, running: bool) {
        self.positions_scratch.clear();
        self.positions_scratch.extend(
            self.slots
                .iter()
                .map(|s| s.as_ref().map(|r| (r.pos, r.state == RobotState::Removed))),
        );
        let params = &self.params;
        let senses = Senses {
            params,
            world: &self.world,
            lab: &self.lab,
            others: &self.positions_scratch,
            gps_offset: self.gps_offset,
            obstacle_std: params.obstacle_noise,
            beacon_std: params.beacon_noise.to_radians(),
            compass_std: params.compass_noise.to_radians(),
        };
        for (index, slot) in self.slots.iter_mut().enumerate() {
            let Some(robot) = slot.as_mut() else { continue };
            if robot.state == RobotState::Removed {
                continue;
            }
            senses.update(index, robot, running);
        }
    }

    /// The Measures of every robot not removed, in slot order, into [`StepOutput::measures`].
    pub(super) fn send_sensors(&mut self) {
        let buttons = Buttons {
            start: self.next_state == SimState::Running,
            stop: self.next_state == SimState::Stopped,
        };
        let StepOutput { measures: out, .. } = &mut self.output;
        let mut count = 0;
        for robot in self.slots.iter().flatten() {
            if robot.state == RobotState::Removed {
                continue;
            }
            if out.len() <= count {
                out.push((0, Measures::default()));
            }
            let (id, m) = &mut out[count];
            count += 1;
            *id = robot.id;
            m.time = self.time;
            fill_measures(m, robot, &self.params, buttons);
            fill_messages(m, robot, &self.slots);
        }
        out.truncate(count);
    }
}
