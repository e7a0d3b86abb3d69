//! The step engine: the [`Simulator`], its public types, and the order of one step of spec §4.1
//! (actions, check-in, viewer commands, motors, collisions, commit, sensors, scores, Measures,
//! views, state update). The stages live in files of their own beside this one: `actions.rs`,
//! `registration.rs`, `viewers.rs`, `physics.rs`, `sensing.rs` and `scoring.rs`.

use super::SimError;
use super::geometry::Point;
use super::path::{PathField, PathGraph};
use super::rng::SimRng;
use super::robot::{QueuedAction, ROBOT_RADIUS, Robot, idle_noise, run_noise};
use super::scoring::{self, ScoringMode};
use super::world::World;
use crate::protocol::{
    Actions, Grid, Lab, Measures, Parameters, Registration, Reply, RobotState, ScoreReport,
    SimMessage, ViewCommand, ViewRobot,
};
use std::collections::{HashSet, VecDeque};

/// Identifies a registering client or viewer; chosen by the caller.
pub type ClientToken = u64;

/// Everything a simulator is built from.
#[derive(Debug, Clone)]
pub struct SimConfig {
    pub lab: Lab,
    pub grid: Grid,
    pub params: Parameters,
    /// Seeds the only random source (noise and the GPS offset).
    pub seed: u64,
    /// `--scoring N`, 0 to 7 (spec §7.3; see [`ScoringMode`]).
    pub scoring: u32,
}

/// The simulator's state (spec §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimState {
    Init,
    Stopped,
    Running,
    Finished,
}

/// The answer to one registration.
#[derive(Debug, Clone, PartialEq)]
pub enum RegistrationOutcome {
    Accepted {
        robot_id: u32,
        reply: Reply,
    },
    AcceptedView {
        reply: Reply,
    },
    /// The server sends the refusal text; `name` is the refused robot's name.
    Refused {
        name: String,
    },
}

/// What one step produced. The Vecs are reused from step to step.
#[derive(Debug, Clone, Default)]
pub struct StepOutput {
    pub replies: Vec<(ClientToken, RegistrationOutcome)>,
    /// Per non-removed robot, slot order.
    pub measures: Vec<(u32, Measures)>,
    /// Per registered robot including removed ones, slot order; for every viewer.
    pub view_robots: Vec<ViewRobot>,
    /// Lab / Grid answers to LabReq / GridReq.
    pub view_answers: Vec<(ClientToken, SimMessage)>,
    /// Viewers that got `<Restart/>` on Reset; they are forgotten.
    pub restarted_viewers: Vec<ClientToken>,
    /// Sensor requests beyond NRequestsPerCycle, dropped this step.
    pub late_requests_dropped: u32,
    /// Action datagrams that failed to parse, consumed this step.
    pub bad_actions: u32,
    /// The ground-truth map file (name, content) of a MAPPING or PLANNING mode, in the first
    /// running step only; the server writes it.
    pub map_file: Option<(&'static str, String)>,
}

/// A robot as seen from outside, for servers, tests and tools.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSnapshot {
    pub id: u32,
    pub name: String,
    pub x: f64,
    pub y: f64,
    /// Radians in [−π, π].
    pub dir: f64,
    pub state: RobotState,
    pub score: ScoreReport,
    pub collision_wall: bool,
    pub collision_robot: bool,
    /// Wheel outputs of the latest running step.
    pub left_out: f64,
    pub right_out: f64,
    /// Where the robot was placed at registration (its grid position).
    pub start_x: f64,
    pub start_y: f64,
    /// The simulator accepted its return at least once (RUNNING → RETURNING, spec §7.1).
    pub returned: bool,
}

/// A robot that ends this close to its start (centre to centre) is home: its disc covers the
/// start point.
pub const HOME_TOLERANCE: f64 = ROBOT_RADIUS;

impl RobotSnapshot {
    /// Distance from where it stands to its start.
    pub fn home_distance(&self) -> f64 {
        (self.x - self.start_x).hypot(self.y - self.start_y)
    }

    /// Within [`HOME_TOLERANCE`] of its start.
    pub fn home(&self) -> bool {
        self.home_distance() <= HOME_TOLERANCE
    }

    /// Target 0 (the beacon's) is visited: the simulator's VisitedMask\[0\].
    pub fn reached_beacon(&self) -> bool {
        self.score.visited_mask.starts_with('1')
    }

    /// The whole competitive mission of spec §7.1: every target visited, the return accepted,
    /// and home.
    pub fn mission_complete(&self) -> bool {
        !self.score.visited_mask.is_empty()
            && self.score.visited_mask.bytes().all(|b| b == b'1')
            && self.returned
            && self.home()
    }
}

/// The whole simulated world: lab, robots, viewers and the state machine.
#[derive(Debug)]
pub struct Simulator {
    pub(super) lab: Lab,
    pub(super) grid: Grid,
    pub(super) params: Parameters,
    pub(super) world: World,
    pub(super) rng: SimRng,
    pub(super) seed: u64,
    pub(super) gps_offset: Point,
    pub(super) time: u32,
    pub(super) state: SimState,
    pub(super) next_state: SimState,
    pub(super) slots: Vec<Option<Robot>>,
    pub(super) viewers: Vec<ClientToken>,
    pub(super) registrations: VecDeque<(ClientToken, Registration)>,
    pub(super) view_commands: Vec<(ClientToken, ViewCommand)>,
    pub(super) path_graph: Option<PathGraph>,
    pub(super) path_fields: Vec<Option<PathField>>,
    pub(super) positions_scratch: Vec<Option<(Point, bool)>>,
    pub(super) output: StepOutput,
    pub(super) scoring: ScoringMode,
    /// CONTROL: the loop of every grid position.
    pub(super) control_loops: Vec<Vec<(i64, i64)>>,
    /// LINE CONTROL: the cells of the path.
    pub(super) line_path: HashSet<(i64, i64)>,
    pub(super) map_written: bool,
}

/// The GPS offset: x then y, uniform in [0, 1000).
pub(super) fn draw_gps_offset(rng: &mut SimRng) -> Point {
    let x = rng.uniform(0.0, 1000.0);
    let y = rng.uniform(0.0, 1000.0);
    Point::new(x, y)
}

impl Simulator {
    /// A simulator in INIT with no robot yet, or why `config` cannot make one.
    pub fn new(config: SimConfig) -> Result<Simulator, SimError> {
        let scoring = ScoringMode::from_number(config.scoring)?;
        let lab = config.lab;
        if !(lab.width.is_finite() && lab.height.is_finite() && lab.width > 0.0 && lab.height > 0.0)
        {
            return Err(SimError::InvalidLab(format!(
                "size {} x {} is not positive",
                lab.width, lab.height
            )));
        }
        if config.grid.positions.is_empty() {
            return Err(SimError::EmptyGrid);
        }
        let mut params = config.params;
        params.n_beacons = u32::try_from(lab.beacons.len()).unwrap_or(u32::MAX);
        let mut rng = SimRng::new(config.seed);
        let gps_offset = draw_gps_offset(&mut rng);
        let n = config.grid.positions.len();
        let world = World::new(&lab);
        let control_loops =
            scoring::control_loops(scoring, &world.geometry, &config.grid.positions)?;
        let line_path = scoring::line_path(scoring, &world.geometry);
        Ok(Simulator {
            world,
            lab,
            grid: config.grid,
            params,
            rng,
            seed: config.seed,
            gps_offset,
            time: 0,
            state: SimState::Init,
            next_state: SimState::Init,
            slots: vec![None; n],
            viewers: Vec::new(),
            registrations: VecDeque::new(),
            view_commands: Vec::new(),
            path_graph: None,
            path_fields: vec![None; n],
            positions_scratch: Vec::with_capacity(n),
            output: StepOutput::default(),
            scoring,
            control_loops,
            line_path,
            map_written: false,
        })
    }

    pub fn queue_registration(&mut self, client: ClientToken, registration: Registration) {
        self.registrations.push_back((client, registration));
    }

    pub fn queue_actions(&mut self, robot_id: u32, actions: Actions) {
        if let Some(robot) = self.robot_mut(robot_id) {
            robot.queue.push_back(QueuedAction::Good(actions));
        }
    }

    /// Note an action datagram of this robot that did not decode: it is counted in
    /// [`StepOutput::bad_actions`] of the step that reads it, and the rest of the queue is
    /// still read in that step.
    pub fn queue_bad_actions(&mut self, robot_id: u32) {
        if let Some(robot) = self.robot_mut(robot_id) {
            robot.queue.push_back(QueuedAction::Bad);
        }
    }

    pub fn queue_view_command(&mut self, viewer: ClientToken, command: ViewCommand) {
        self.view_commands.push((viewer, command));
    }

    pub fn pending_actions(&self, robot_id: u32) -> bool {
        self.robot(robot_id).is_some_and(|r| !r.queue.is_empty())
    }

    pub fn time(&self) -> u32 {
        self.time
    }
    pub fn state(&self) -> SimState {
        self.state
    }
    pub fn params(&self) -> &Parameters {
        &self.params
    }
    pub fn lab(&self) -> &Lab {
        &self.lab
    }
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// Every robot the simulator holds (removed ones included), in slot order.
    pub fn robots(&self) -> impl Iterator<Item = RobotSnapshot> + '_ {
        self.slots.iter().flatten().map(Robot::snapshot)
    }

    /// How many robots the simulator holds (removed ones included).
    pub fn robot_count(&self) -> usize {
        self.slots.iter().flatten().count()
    }

    /// [`Simulator::robots`] into `out`, reusing its entries (and their strings).
    pub fn write_robots(&self, out: &mut Vec<RobotSnapshot>) {
        let mut count = 0;
        for r in self.slots.iter().flatten() {
            match out.get_mut(count) {
                Some(s) => r.write_snapshot(s),
                None => out.push(r.snapshot()),
            }
            count += 1;
        }
        out.truncate(count);
    }

    /// Like a viewer `<Start/>`: acts only when STOPPED.
    pub fn start(&mut self) {
        if self.state == SimState::Stopped {
            self.next_state = SimState::Running;
        }
    }

    /// Like a viewer `<Stop/>`: acts only when RUNNING.
    pub fn stop(&mut self) {
        if self.state == SimState::Running {
            self.next_state = SimState::Stopped;
        }
    }

    fn robot(&self, id: u32) -> Option<&Robot> {
        let index = usize::try_from(id).ok()?.checked_sub(1)?;
        self.slots.get(index)?.as_ref()
    }

    pub(super) fn robot_mut(&mut self, id: u32) -> Option<&mut Robot> {
        let index = usize::try_from(id).ok()?.checked_sub(1)?;
        self.slots.get_mut(index)?.as_mut()
    }

    /// What the latest [`Simulator::step`] produced.
    pub fn last_output(&self) -> &StepOutput {
        &self.output
    }

    /// Exactly one step of spec §4.1.
    pub fn step(&mut self) -> &StepOutput {
        let out = &mut self.output;
        out.replies.clear();
        out.view_answers.clear();
        out.restarted_viewers.clear();
        out.late_requests_dropped = 0;
        out.bad_actions = 0;
        out.map_file = None;

        self.read_actions();
        self.check_in();
        self.run_view_commands();
        if self.state == SimState::Running {
            self.running_step();
        } else {
            self.idle_step();
        }
        self.send_sensors();
        self.update_views();
        self.update_state();
        &self.output
    }

    /// Time advances, robots move, sense and are scored.
    fn running_step(&mut self) {
        if self.time == 0 {
            // The steps before Start depend on when clients registered (wall-clock timing);
            // restarting every robot's stream here makes a run depend only on the seed.
            for (slot, robot) in self.slots.iter_mut().enumerate() {
                if let Some(robot) = robot {
                    robot.noise = run_noise(self.seed, slot);
                }
            }
        }
        self.time = self.time.saturating_add(1);
        self.emit_map_file_once();
        self.move_robots();
        self.update_sensors(true);
        self.update_scores();
    }

    /// Nothing moves; the sensors still read, with the idle noise.
    fn idle_step(&mut self) {
        if self.time == 0 {
            // Before the first running step every step draws the same noise, however many
            // of them there are.
            for (slot, robot) in self.slots.iter_mut().enumerate() {
                if let Some(robot) = robot {
                    robot.idle_noise = idle_noise(self.seed, slot);
                }
            }
        }
        self.update_sensors(false);
    }

    /// The simulator's state, then every robot's (spec §4.3): removals, Stop, EndLed,
    /// ReturningLed (RETURNING only on a target with every target visited), resume after Stop.
    fn update_state(&mut self) {
        let timed = self.params.sim_time > 0;
        if timed && self.time >= self.params.sim_time && self.state != SimState::Init {
            self.next_state = SimState::Finished;
        }
        self.state = self.next_state;
        let sim_state = self.state;
        for slot in 0..self.slots.len() {
            let Some(robot) = self.slots[slot].as_ref() else {
                continue;
            };
            if robot.remove_requested {
                if let Some(robot) = self.slots[slot].as_mut() {
                    robot.state = RobotState::Removed;
                }
                continue;
            }
            if sim_state == SimState::Finished {
                continue;
            }
            let new_state = match robot.state {
                RobotState::Running | RobotState::Returning if sim_state == SimState::Stopped => {
                    Some(RobotState::Stopped)
                }
                RobotState::Running if robot.leds.end => Some(RobotState::Finished),
                RobotState::Running if robot.leds.returning => {
                    let on_target = self.on_target_lowest(robot.pos).is_some();
                    if on_target && robot.all_visited() {
                        Some(RobotState::Returning)
                    } else {
                        Some(RobotState::Finished)
                    }
                }
                RobotState::Returning if robot.leds.end => Some(RobotState::Finished),
                RobotState::Stopped if sim_state != SimState::Stopped => Some(robot.resume_state),
                _ => None,
            };
            if let (Some(new_state), Some(robot)) = (new_state, self.slots[slot].as_mut()) {
                if new_state == RobotState::Stopped {
                    robot.resume_state = robot.state;
                }
                robot.returned |= new_state == RobotState::Returning;
                robot.state = new_state;
            }
        }
    }
}
