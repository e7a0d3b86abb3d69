//! C1 (control): the loop the simulator scores, lap after lap, with IR only.
//!
//! The simulator's loop starts with a step east from the start cell, then at each cell goes
//! straight on, else right, else left. On the first lap the robot reads the walls of each cell
//! as it comes to it and applies the same rule, so it drives exactly that loop; back in the start
//! cell it knows the whole loop and replays it at full speed. Without GPS or compass the pose is
//! dead reckoning, held to the grid by the side walls (the lateral offset and, through its drift,
//! the heading) and by the wall ahead (the distance along the corridor).

use crate::agent::pose::Pose;

use super::cells::{Cell, Dir, centre, neighbour};
use super::drive;
use super::localise::{GridOnly, Localiser};
use super::{CourseTuning, Ir};

/// IR slots of the course placement.
const FRONT: usize = 0;
const LEFT: usize = 1;
const RIGHT: usize = 2;

/// Readings of one side of the cell ahead: their sum and count.
#[derive(Debug, Clone, Copy, Default)]
struct Votes {
    sum: f64,
    count: u32,
}

impl Votes {
    fn add(&mut self, value: f64) {
        self.sum += value;
        self.count += 1;
    }

    /// Open when the mean reading is under `threshold` (no reading: closed).
    fn open(&self, threshold: f64) -> bool {
        self.count > 0 && self.mean() < threshold
    }

    fn mean(&self) -> f64 {
        self.sum / f64::from(self.count.max(1))
    }
}

pub struct Lapper {
    tuning: CourseTuning,
    /// The loop so far (the start cell first); complete once `closed`.
    cells: Vec<Cell>,
    closed: bool,
    /// Index in `cells` of the cell last reached.
    at: usize,
    /// Votes on the front, left and right sides of the cell ahead (first lap).
    ahead: [Votes; 3],
    /// Creeping towards the cell ahead's centre, the wall ahead still unsure.
    creeping: bool,
}

impl Lapper {
    pub fn new(tuning: CourseTuning) -> Lapper {
        Lapper {
            tuning,
            cells: vec![(0, 0), (1, 0)],
            closed: false,
            at: 0,
            ahead: [Votes::default(); 3],
            creeping: false,
        }
    }

    /// The loop found, once the first lap closed it.
    pub fn loop_cells(&self) -> Option<&[Cell]> {
        self.closed.then_some(&self.cells[..])
    }

    fn from(&self) -> Cell {
        self.cells[self.at]
    }

    /// The cells ahead: the rest of the known loop (wrapping once closed), a few laps' worth.
    fn route(&self) -> Vec<Cell> {
        let n = self.cells.len();
        if self.closed {
            (1..=n.min(16))
                .map(|k| self.cells[(self.at + k) % n])
                .collect()
        } else {
            self.cells[self.at + 1..].to_vec()
        }
    }

    /// One cycle: corrects the pose against the walls, reads the cell ahead, returns the wheels.
    pub fn step(&mut self, localiser: &mut Localiser, ir: &Ir) -> (f64, f64) {
        let next = self.route().first().copied().unwrap_or((1, 0));
        let dir = direction(self.from(), next);
        localiser.hold_to_walls(&self.tuning, dir, ir, &GridOnly);
        let pose = localiser.pose();
        let undecided = |lap: &Lapper| !lap.closed && lap.at + 1 == lap.cells.len() - 1;
        if undecided(self) {
            self.read_ahead(&pose, dir, next, ir);
        }
        if undecided(self) && self.creeping {
            // Unsure of the wall ahead: on along the corridor, slowly, until the front says.
            let w = 0.5 * crate::agent::percept::wrap_angle(dir.angle() - pose.heading);
            let v = self.tuning.creep_power;
            return (v - w, v + w);
        }
        while !undecided(self)
            && drive::reached(&self.tuning.drive, &pose, self.from(), &self.route())
        {
            self.advance();
        }
        let (l, r) = drive::wheels(&self.tuning.drive, &pose, self.from(), &self.route());
        // Known laps: ask for what undoes the motor lag (out = (in + out_prev) / 2), so the
        // wheels reach the driver's power in one cycle where the limit allows.
        if self.closed {
            let (ol, or) = localiser.outputs();
            let max = self.tuning.drive.max_power;
            let undo = |want: f64, out: f64| (2.0 * want - out).clamp(-max, max);
            return (undo(l, ol), undo(r, or));
        }
        (l, r)
    }

    fn advance(&mut self) {
        self.at += 1;
        if self.closed && self.at == self.cells.len() {
            self.at = 0;
        }
    }

    /// First lap, approaching `next` along `dir`: vote on its sides and, once close, choose the
    /// cell after it by the simulator's rule.
    fn read_ahead(&mut self, pose: &Pose, dir: Dir, next: Cell, ir: &Ir) {
        let (nx, ny) = centre(next);
        let (ux, uy) = (dir.angle().cos(), dir.angle().sin());
        let along = (pose.x - nx) * ux + (pose.y - ny) * uy;
        // Farther back, a side sensor's outer rays reach the walls of the cells beyond.
        if !(-0.4..=0.3).contains(&along) {
            return;
        }
        let threshold = |slot: usize| {
            if slot == FRONT {
                self.tuning.ahead_threshold
            } else {
                self.tuning.side_threshold
            }
        };
        for slot in [FRONT, LEFT, RIGHT] {
            if let Some(value) = ir[slot] {
                self.ahead[slot].add(value);
            }
        }
        if along < -0.25 {
            return;
        }
        // Between the readings of a wall and of an opening the front is unsure (the distance
        // along may be off): come closer, creeping on until the reading says wall or open.
        let front = ir[FRONT].unwrap_or(0.0);
        let (low, high) = self.tuning.ahead_unsure;
        if !self.creeping && (low..high).contains(&self.ahead[FRONT].mean()) {
            if along < -0.16 {
                return;
            }
            self.creeping = true;
        }
        if self.creeping && (low..high).contains(&front) && along < self.tuning.creep_limit {
            return;
        }
        let front_open = if self.creeping {
            front < low
        } else {
            self.ahead[FRONT].open(threshold(FRONT))
        };
        self.creeping = false;
        let choice = [(FRONT, 0), (RIGHT, -1), (LEFT, 1)]
            .into_iter()
            .find(|&(slot, _)| {
                if slot == FRONT {
                    front_open
                } else {
                    self.ahead[slot].open(threshold(slot))
                }
            })
            .map(|(_, quarters)| dir.turned(quarters))
            .unwrap_or(dir.turned(2));
        let after = neighbour(next, choice);
        self.ahead = [Votes::default(); 3];
        if after == self.cells[0] {
            self.closed = true;
            // The loop is known: turn a little before each corner's centre.
            self.tuning.drive.stop_radius = self.tuning.lap_stop_radius;
            self.tuning.drive.turn_in_place = self.tuning.lap_turn_in_place;
            self.tuning.drive.line_gain = self.tuning.lap_line_gain;
        } else {
            self.cells.push(after);
        }
    }
}

fn direction(from: Cell, to: Cell) -> Dir {
    let step = (to.0 - from.0, to.1 - from.1);
    Dir::ALL
        .into_iter()
        .find(|d| d.step() == step)
        .unwrap_or(Dir::East)
}
