//! One simulated robot: pose, motors, LEDs, sensor requests, score state, its noise streams and
//! the latency FIFOs its sensors report through (spec §2.3).

use super::engine::RobotSnapshot;
use super::geometry::Point;
use super::rng::SimRng;
use crate::protocol::{
    Actions, BeaconReading, Gps, IR_SENSOR_COUNT, Lab, Leds, Parameters, RobotState, ScoreReport,
};
use std::collections::{HashSet, VecDeque};
use std::f64::consts::FRAC_PI_2;

/// The robot's disc radius.
pub(super) const ROBOT_RADIUS: f64 = 0.5;

/// Added to the seed for the noise streams of the running steps.
const RUN_SEED_OFFSET: u64 = 0x9E37_79B9_7F4A_7C15;
/// Added to the seed for the noise streams of the steps that are not running.
const IDLE_SEED_OFFSET: u64 = 0xD1B5_4A32_D192_ED03;

/// Slot `slot`'s noise stream of the running steps (stream 0 is the world's own).
pub(super) fn run_noise(seed: u64, slot: usize) -> SimRng {
    SimRng::stream(seed.wrapping_add(RUN_SEED_OFFSET), slot as u64 + 1)
}

/// Slot `slot`'s noise stream of the steps that are not running.
pub(super) fn idle_noise(seed: u64, slot: usize) -> SimRng {
    SimRng::stream(seed.wrapping_add(IDLE_SEED_OFFSET), slot as u64 + 1)
}

/// A latency line of L+1 slots (spec §2.3): the oldest measurement is reported, the default
/// until L+1 measurements were made.
#[derive(Debug, Clone)]
pub(super) struct Fifo<T> {
    slots: VecDeque<T>,
    capacity: usize,
    default: T,
}

impl<T: Clone> Fifo<T> {
    fn new(latency: u32, default: T) -> Fifo<T> {
        let capacity = (latency as usize).saturating_add(1).min(1 << 16);
        Fifo {
            slots: VecDeque::with_capacity(capacity),
            capacity,
            default,
        }
    }

    pub(super) fn push(&mut self, value: T) {
        if self.slots.len() == self.capacity {
            self.slots.pop_front();
        }
        self.slots.push_back(value);
    }

    pub(super) fn read(&self) -> T {
        if self.slots.len() == self.capacity {
            self.slots
                .front()
                .cloned()
                .unwrap_or_else(|| self.default.clone())
        } else {
            self.default.clone()
        }
    }
}

/// One action datagram waiting for the next step: decoded, or one that failed to decode.
#[derive(Debug, Clone)]
pub(super) enum QueuedAction {
    Good(Actions),
    Bad,
}

/// The sensors requested in this step's actions.
#[derive(Debug, Clone, Default)]
pub(super) struct Requested {
    pub(super) collision: bool,
    pub(super) ground: bool,
    pub(super) compass: bool,
    pub(super) ir: [bool; IR_SENSOR_COUNT],
    pub(super) beacons: Vec<bool>,
}

/// Where and as whom a robot enters the world, as its registration decided.
#[derive(Debug, Clone)]
pub(super) struct Placement {
    pub(super) id: u32,
    pub(super) name: String,
    pub(super) pos: Point,
    pub(super) dir: f64,
    pub(super) ir_angles: [f64; IR_SENSOR_COUNT],
    /// P at the start: it depends on the scoring mode.
    pub(super) penalty: i64,
}

#[derive(Debug, Clone)]
pub(super) struct Robot {
    pub(super) id: u32,
    pub(super) name: String,
    pub(super) pos: Point,
    pub(super) dir: f64,
    pub(super) next_pos: Point,
    pub(super) next_dir: f64,
    pub(super) ir_angles: [f64; IR_SENSOR_COUNT],
    pub(super) in_left: f64,
    pub(super) in_right: f64,
    pub(super) out_left: f64,
    pub(super) out_right: f64,
    pub(super) leds: Leds,
    pub(super) returning_led_received: bool,
    /// The grid position it was placed at.
    pub(super) start: Point,
    /// The state has been RETURNING at least once.
    pub(super) returned: bool,
    pub(super) say: Option<String>,
    pub(super) requested: Requested,
    pub(super) requests_granted: u32,
    pub(super) queue: VecDeque<QueuedAction>,
    pub(super) collision_wall: bool,
    pub(super) collision_robot: bool,
    pub(super) previous_collision: bool,
    pub(super) state: RobotState,
    pub(super) resume_state: RobotState,
    pub(super) remove_requested: bool,
    pub(super) penalty: i64,
    pub(super) score: i64,
    pub(super) arrival_time: u32,
    pub(super) returning_time: u32,
    pub(super) return_start: u32,
    pub(super) collisions: u32,
    pub(super) visited: Vec<bool>,
    pub(super) visited_mask: String,
    pub(super) d_arrival: f64,
    pub(super) ir_fifo: [Fifo<f64>; IR_SENSOR_COUNT],
    pub(super) beacon_fifo: Vec<Fifo<BeaconReading>>,
    pub(super) compass_fifo: Fifo<f64>,
    pub(super) ground_fifo: Fifo<i32>,
    pub(super) collision_fifo: Fifo<bool>,
    pub(super) gps: Gps,
    pub(super) line: [bool; 7],
    /// The noise of running steps: this robot's stream, restarted at the first running step.
    pub(super) noise: SimRng,
    /// The noise of steps that are not running (see the module docs of [`crate::sim`]).
    pub(super) idle_noise: SimRng,
    /// CONTROL: loop cells entered in order so far (laps included).
    pub(super) loop_entered: usize,
    /// LINE CONTROL: the path cells entered so far.
    pub(super) line_entered: HashSet<(i64, i64)>,
}

impl Robot {
    /// A robot standing still at its placement in slot `slot`, its FIFOs empty.
    pub(super) fn new(
        placement: Placement,
        params: &Parameters,
        lab: &Lab,
        seed: u64,
        slot: usize,
    ) -> Robot {
        let Placement {
            id,
            name,
            pos,
            dir,
            ir_angles,
            penalty,
        } = placement;
        let p = params;
        let n_targets = lab.targets.len();
        let mut robot = Robot {
            id,
            name,
            pos,
            dir,
            next_pos: pos,
            next_dir: dir,
            ir_angles,
            in_left: 0.0,
            in_right: 0.0,
            out_left: 0.0,
            out_right: 0.0,
            leds: Leds::default(),
            returning_led_received: false,
            start: pos,
            returned: false,
            say: None,
            requested: Requested {
                beacons: vec![false; lab.beacons.len()],
                ..Requested::default()
            },
            requests_granted: 0,
            queue: VecDeque::new(),
            collision_wall: false,
            collision_robot: false,
            previous_collision: false,
            state: RobotState::Stopped,
            resume_state: RobotState::Running,
            remove_requested: false,
            penalty,
            score: 0,
            arrival_time: 0,
            returning_time: 0,
            return_start: 0,
            collisions: 0,
            visited: vec![false; n_targets],
            visited_mask: String::new(),
            d_arrival: 0.0,
            ir_fifo: std::array::from_fn(|_| Fifo::new(p.obstacle_latency, 0.0)),
            beacon_fifo: (0..lab.beacons.len())
                .map(|_| Fifo::new(p.beacon_latency, BeaconReading::NotVisible))
                .collect(),
            compass_fifo: Fifo::new(p.compass_latency, 0.0),
            ground_fifo: Fifo::new(p.ground_latency, -1),
            collision_fifo: Fifo::new(p.collision_latency, false),
            gps: Gps {
                x: 0.0,
                y: 0.0,
                dir: None,
            },
            line: [false; 7],
            noise: run_noise(seed, slot),
            idle_noise: idle_noise(seed, slot),
            loop_entered: 0,
            line_entered: Default::default(),
        };
        robot.refresh_mask();
        robot
    }

    pub(super) fn collided(&self) -> bool {
        self.collision_wall || self.collision_robot
    }

    /// The collision rule common to every mode (spec §7.1 step 1): on a rising edge of the
    /// collision flags, count it and return its penalty; otherwise 0.
    pub(super) fn collision_edge(&mut self, wall_penalty: i64, robot_penalty: i64) -> i64 {
        let collided = self.collided();
        let rising = collided && !self.previous_collision;
        self.previous_collision = collided;
        if !rising {
            return 0;
        }
        self.collisions += 1;
        wall_penalty * i64::from(self.collision_wall)
            + robot_penalty * i64::from(self.collision_robot)
    }

    pub(super) fn score_report(&self) -> ScoreReport {
        ScoreReport {
            score: self.score,
            arrival_time: self.arrival_time,
            returning_time: self.returning_time,
            collisions: self.collisions,
            collision: self.collided(),
            visited_mask: self.visited_mask.clone(),
        }
    }

    /// [`Robot::score_report`] into `out`, reusing its string.
    pub(super) fn write_score(&self, out: &mut ScoreReport) {
        out.score = self.score;
        out.arrival_time = self.arrival_time;
        out.returning_time = self.returning_time;
        out.collisions = self.collisions;
        out.collision = self.collided();
        out.visited_mask.clone_from(&self.visited_mask);
    }

    pub(super) fn all_visited(&self) -> bool {
        self.visited.iter().all(|&v| v)
    }

    pub(super) fn refresh_mask(&mut self) {
        self.visited_mask.clear();
        self.visited_mask
            .extend(self.visited.iter().map(|&v| if v { '1' } else { '0' }));
    }

    /// Whether its wheels drive it towards `p`: only such a robot is flagged when two touch.
    pub(super) fn moving_towards(&self, p: Point) -> bool {
        if self.pos == p {
            return false;
        }
        let alpha = (self.pos.bearing_to(p) - self.dir).abs();
        let v = (self.out_left + self.out_right) / 2.0;
        if v > 0.0 {
            !(FRAC_PI_2..=3.0 * FRAC_PI_2).contains(&alpha)
        } else if v < 0.0 {
            alpha > FRAC_PI_2 && alpha < 3.0 * FRAC_PI_2
        } else {
            false
        }
    }

    /// How it looks from outside.
    pub(super) fn snapshot(&self) -> RobotSnapshot {
        RobotSnapshot {
            id: self.id,
            name: self.name.clone(),
            x: self.pos.x,
            y: self.pos.y,
            dir: self.dir,
            state: self.state,
            score: self.score_report(),
            collision_wall: self.collision_wall,
            collision_robot: self.collision_robot,
            left_out: self.out_left,
            right_out: self.out_right,
            start_x: self.start.x,
            start_y: self.start.y,
            returned: self.returned,
        }
    }

    /// [`Robot::snapshot`] into `s`, reusing its strings.
    pub(super) fn write_snapshot(&self, s: &mut RobotSnapshot) {
        s.id = self.id;
        s.name.clone_from(&self.name);
        s.x = self.pos.x;
        s.y = self.pos.y;
        s.dir = self.dir;
        s.state = self.state;
        self.write_score(&mut s.score);
        s.collision_wall = self.collision_wall;
        s.collision_robot = self.collision_robot;
        s.left_out = self.out_left;
        s.right_out = self.out_right;
        s.start_x = self.start.x;
        s.start_y = self.start.y;
        s.returned = self.returned;
    }
}
