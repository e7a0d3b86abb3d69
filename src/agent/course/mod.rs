//! The course challenges (C1 control, C2 mapping, C3 planning) on Row labs of 2 × 2 cells: one
//! controller per challenge on a shared cell map, route planner and driver.
//!
//! | unit | concept |
//! |---|---|
//! | [`cells`] | cells relative to the start, the sides the robot learnt, the map file |
//! | [`route`] | quickest routes (turns cost), step distances, the best closed tour |
//! | [`drive`] | straight runs at full speed, a stop and a turn in place at corners |
//! | [`explore`] | C2 and C3: where to go next, when the job is done, the files |
//! | [`lap`] | C1: the loop the simulator scores, lap after lap, without GPS or compass |
//! | [`localise`] | the pose estimate: motor model, compass, GPS, the walls on the grid |

pub mod cells;
pub mod drive;
pub mod explore;
pub mod lap;
pub mod localise;
pub mod route;

use crate::protocol::{Actions, Buttons, IrPlacement, Parameters, Registration, RobotRegistration};
use crate::sensors::{Freshness, SensorCache};

use super::pilot::{OutputFile, Pilot};
use drive::DriveTuning;
use explore::{Explorer, Step};
use lap::Lapper;
use localise::{GridOnly, LocaliseTuning, Localiser, Measurements};

/// IR placement of the course agents: front, left, right, back (degrees).
pub const IR_ANGLES_DEG: [f64; 4] = [0.0, 90.0, -90.0, 180.0];

/// One cycle's IR values (when measured), in the order of [`IR_ANGLES_DEG`].
pub type Ir = [Option<f64>; 4];

/// A course challenge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Challenge {
    C1,
    C2,
    C3,
    C4,
}

impl Challenge {
    /// `c1` … `c4` (any case).
    pub fn parse(text: &str) -> Option<Challenge> {
        match text.to_ascii_lowercase().as_str() {
            "c1" => Some(Challenge::C1),
            "c2" => Some(Challenge::C2),
            "c3" => Some(Challenge::C3),
            "c4" => Some(Challenge::C4),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Challenge::C1 => "c1",
            Challenge::C2 => "c2",
            Challenge::C3 => "c3",
            Challenge::C4 => "c4",
        }
    }

    /// The simulator's scoring mode for it (`--scoring`).
    pub fn scoring_mode(self) -> u32 {
        match self {
            Challenge::C1 => 1,
            Challenge::C2 => 2,
            Challenge::C3 | Challenge::C4 => 3,
        }
    }

    /// The sensors it needs that `params` switch off (dead reckoning then stands in).
    pub fn missing_sensors(self, params: &Parameters) -> Vec<&'static str> {
        let mut missing = Vec::new();
        if matches!(self, Challenge::C2 | Challenge::C3) && !params.gps {
            missing.push("GPS");
        }
        if self != Challenge::C1 && !params.compass_sensor {
            missing.push("compass");
        }
        missing
    }
}

/// The course agents' knobs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourseTuning {
    pub drive: DriveTuning,
    pub localise: LocaliseTuning,
    /// An IR value above this means a wall on that side (a wall 0.9 from the centre reads 2.5,
    /// an open side under 0.7).
    pub wall_threshold: f64,
    /// C1, 0.25–0.4 before the centre of the cell ahead: a mean front value above this means a
    /// wall closes it (a wall reads 1.25–1.5 there, an open side under 0.7)...
    pub ahead_threshold: f64,
    /// A mean front value in this range is unsure: 0.16 before the centre the robot creeps on
    /// at `creep_power` until a reading leaves it (above: a wall, below: open) or it is
    /// `creep_limit` past the centre (then open).
    pub ahead_unsure: (f64, f64),
    pub creep_power: f64,
    pub creep_limit: f64,
    /// ...and a side value above this a wall beside it (2–3.3; the walls of the cells beyond
    /// read under 1.3).
    pub side_threshold: f64,
    /// C1: a side value above this (a wall under 0.4 from the sensor) corrects the pose even
    /// far from the estimate.
    pub close_wall: f64,
    /// Readings count within this distance of a cell centre...
    pub sense_radius: f64,
    /// ...and this heading error (radians) from the grid.
    pub sense_heading: f64,
    /// Agreeing votes a side needs.
    pub votes_needed: u32,
    /// Route costs: one step, one quarter turn (about the cycles each takes).
    pub step_cost: u32,
    pub turn_cost: u32,
    /// Cycles turning in place in a cell before its unknown sides are settled by majority.
    pub linger_cycles: u32,
    pub linger_turn: f64,
    /// The course labs' size in cells (bounds the hopeful tour of C3).
    pub lab_cells: (i32, i32),
    /// C1, once the loop is known: a corner counts as reached this close to its centre (the
    /// first lap stops nearer, to read the cell before choosing), and the robot drives on once
    /// its heading is this close (radians) to the next run's, steering back to the centre line
    /// with this gain (the early turn leaves it up to 0.5 off).
    pub lap_stop_radius: f64,
    pub lap_turn_in_place: f64,
    pub lap_line_gain: f64,
    /// Without GPS (C2, C3), the walls hold the pose only this close (radians) to the grid.
    pub wall_fix_heading: f64,
    /// C1 holds the pose to a side wall only within this distance of the cell centre along the
    /// corridor: farther, the sensor's outer rays catch the posts and walls beyond an opening.
    pub side_span: f64,
}

impl Default for CourseTuning {
    fn default() -> Self {
        CourseTuning {
            drive: DriveTuning::default(),
            localise: LocaliseTuning::default(),
            wall_threshold: 1.2,
            ahead_threshold: 1.0,
            ahead_unsure: (0.75, 1.6),
            creep_power: 0.03,
            creep_limit: 0.3,
            side_threshold: 1.6,
            close_wall: 2.5,
            sense_radius: 0.25,
            sense_heading: 0.17,
            votes_needed: 2,
            step_cost: 14,
            turn_cost: 8,
            linger_cycles: 60,
            linger_turn: 0.04,
            lab_cells: (14, 7),
            side_span: 0.35,
            wall_fix_heading: 0.15,
            lap_stop_radius: 0.5,
            lap_turn_in_place: 0.6,
            lap_line_gain: 1.2,
        }
    }
}

enum Brain {
    Explore(Explorer),
    Lap(Lapper),
}

/// One robot playing a course challenge.
pub struct CourseAgent {
    challenge: Challenge,
    tuning: CourseTuning,
    params: Parameters,
    brain: Brain,
    localiser: Localiser,
    last_inputs: (f64, f64),
    last_buttons: Option<Buttons>,
    last_actions: Option<Actions>,
    end_cycle: Option<u32>,
}

impl CourseAgent {
    pub fn new(challenge: Challenge, seed: u64, params: &Parameters) -> CourseAgent {
        let _ = seed;
        let tuning = CourseTuning::default();
        let brain = match challenge {
            Challenge::C1 => Brain::Lap(Lapper::new(tuning)),
            _ => Brain::Explore(Explorer::new(challenge, tuning, params.n_beacons as usize)),
        };
        CourseAgent {
            challenge,
            tuning,
            params: params.clone(),
            brain,
            localiser: Localiser::new(params, tuning.localise),
            last_inputs: (0.0, 0.0),
            last_buttons: None,
            last_actions: None,
            end_cycle: None,
        }
    }

    /// The Robot registration with the course IR placement.
    pub fn registration(name: impl Into<String>, pos: u32) -> Registration {
        Registration::Robot(RobotRegistration {
            name: name.into(),
            id: pos,
            ir_sensors: IR_ANGLES_DEG
                .iter()
                .enumerate()
                .map(|(id, &angle_deg)| IrPlacement {
                    id: id as u8,
                    angle_deg,
                })
                .collect(),
        })
    }

    pub fn challenge(&self) -> Challenge {
        self.challenge
    }

    /// The cycle it lit EndLed in.
    pub fn end_cycle(&self) -> Option<u32> {
        self.end_cycle
    }

    fn update_pose(&mut self, cache: &SensorCache, time: u32) {
        let compass = cache.current(&cache.compass).map(|deg| {
            let measured_at = time.saturating_sub(self.params.compass_latency);
            (deg, measured_at)
        });
        self.localiser.predict(&Measurements {
            time,
            wheels: self.last_inputs,
            collided: cache.current(&cache.collision) == Some(true),
            compass,
            gps: cache.current(&cache.gps).map(|g| (g.x, g.y)),
        });
    }

    /// This cycle's IR values, in the order of [`IR_ANGLES_DEG`].
    fn ir(cache: &SensorCache) -> Ir {
        std::array::from_fn(|i| cache.current(&cache.ir[i]))
    }

    /// The wheel inputs of a running cycle, or `None` when the job is done.
    fn think(&mut self, cache: &SensorCache) -> Option<(f64, f64)> {
        let ir = Self::ir(cache);
        if !self.params.gps {
            // No GPS: the walls hold the dead-reckoned pose.
            let (dir, off) = cells::Dir::nearest(self.localiser.pose().heading);
            if off.abs() < self.tuning.wall_fix_heading {
                let walls: &dyn localise::WallBelief = match &self.brain {
                    Brain::Explore(explorer) => &explorer.map,
                    Brain::Lap(_) => &GridOnly,
                };
                self.localiser.hold_to_walls(&self.tuning, dir, &ir, walls);
            }
        }
        let pose = self.localiser.pose();
        match &mut self.brain {
            Brain::Explore(explorer) => {
                explorer.sense(&pose, &ir, cache.current(&cache.ground));
                match explorer.step(&pose) {
                    Step::Drive(l, r) => Some((l, r)),
                    Step::Done => None,
                }
            }
            Brain::Lap(lapper) => Some(lapper.step(&mut self.localiser, &ir)),
        }
    }
}

impl Pilot for CourseAgent {
    fn decide(&mut self, cache: &SensorCache, freshness: Freshness) -> Actions {
        let buttons = cache.buttons.map(|b| b.value);
        let buttons_changed = buttons != self.last_buttons;
        self.last_buttons = buttons;
        if freshness != Freshness::NewCycle
            && !buttons_changed
            && let Some(previous) = &self.last_actions
        {
            return previous.clone();
        }
        let time = cache.time.unwrap_or(0);
        self.update_pose(cache, time);
        let timed_out = self.params.sim_time > 0 && time >= self.params.sim_time;
        let mut inputs = (0.0, 0.0);
        if cache.started() && !timed_out && self.end_cycle.is_none() {
            match self.think(cache) {
                Some(wheels) => inputs = wheels,
                None => self.end_cycle = Some(time),
            }
        }
        self.last_inputs = inputs;
        let actions = Actions {
            left_motor: Some(inputs.0),
            right_motor: Some(inputs.1),
            end_led: Some(self.end_cycle.is_some()),
            ..Actions::default()
        };
        self.last_actions = Some(actions.clone());
        actions
    }

    fn finished(&self) -> bool {
        self.end_cycle.is_some()
    }

    fn reached_beacon(&self) -> Option<u32> {
        None
    }

    fn visited_mask(&self) -> String {
        String::new()
    }

    fn active_behaviour(&self) -> Option<&'static str> {
        Some(self.challenge.name())
    }

    fn behaviour_cycles(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }

    fn position_estimate(&self) -> Option<(f64, f64)> {
        let pose = self.localiser.pose();
        Some((pose.x, pose.y))
    }

    fn files_revision(&self) -> u64 {
        match &self.brain {
            Brain::Explore(explorer) => explorer.map.revision(),
            Brain::Lap(_) => 0,
        }
    }

    fn files(&self) -> Vec<OutputFile> {
        match &self.brain {
            Brain::Explore(explorer) => explorer
                .files()
                .into_iter()
                .map(|(extension, text)| OutputFile { extension, text })
                .collect(),
            Brain::Lap(_) => Vec::new(),
        }
    }
}
