//! The small memory shared by all behaviours: pose estimate, beacon estimate, visited-cells grid,
//! wall-following state and counters. The agent fills it each new cycle before arbitration.

use crate::protocol::Parameters;

use super::map::OccupancyMap;
use super::mission::{HOME_POSITION, Home, Mission};
use super::planner::Covered;
use super::pose::Pose;
use super::sweep::Sweep;
use super::triangulation::{BearingRay, Triangulator};
use super::tuning::Tuning;

/// A side of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// +1 for left, −1 for right (left is the positive angle side).
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    pub fn flipped(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// The side a bearing lies on (ahead counts as left).
    pub fn of_bearing(bearing: f64) -> Side {
        if bearing >= 0.0 {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// A coarse grid of visited places, counting entries into each cell.
#[derive(Debug, Clone, PartialEq)]
pub struct VisitedGrid {
    cell: f64,
    entries: Vec<u16>,
    current: Option<(i32, i32)>,
}

/// Cells per side of the grid; the agent's origin sits in the middle.
const GRID_SIDE: i32 = 64;

impl VisitedGrid {
    pub fn new(cell: f64) -> VisitedGrid {
        VisitedGrid {
            cell: if cell > 0.0 { cell } else { 2.0 },
            entries: vec![0; (GRID_SIDE * GRID_SIDE) as usize],
            current: None,
        }
    }

    pub fn cell_of(&self, x: f64, y: f64) -> (i32, i32) {
        let index = |v: f64| {
            let c = (v / self.cell).floor();
            if c.is_finite() {
                c.clamp(-1e6, 1e6) as i32
            } else {
                0
            }
        };
        (index(x), index(y))
    }

    fn slot(&self, (cx, cy): (i32, i32)) -> Option<usize> {
        let half = GRID_SIDE / 2;
        let (gx, gy) = (cx + half, cy + half);
        ((0..GRID_SIDE).contains(&gx) && (0..GRID_SIDE).contains(&gy))
            .then(|| (gy * GRID_SIDE + gx) as usize)
    }

    /// Entries recorded for a cell.
    pub fn entries(&self, cell: (i32, i32)) -> u16 {
        self.slot(cell)
            .and_then(|i| self.entries.get(i).copied())
            .unwrap_or(0)
    }

    /// The robot is at (x, y). Returns the new entry count when it entered a cell. A cell counts
    /// as entered only once the robot is a quarter unit inside it, so jitter along a border does
    /// not count.
    pub fn visit(&mut self, x: f64, y: f64) -> Option<u16> {
        let cell = self.cell_of(x, y);
        if self.current == Some(cell) {
            return None;
        }
        let margin = 0.25 / self.cell;
        let inside = |v: f64| {
            let f = v / self.cell - (v / self.cell).floor();
            f >= margin && f <= 1.0 - margin
        };
        if !(inside(x) && inside(y)) {
            return None;
        }
        self.current = Some(cell);
        let slot = self.slot(cell)?;
        let count = self.entries.get_mut(slot)?;
        *count = count.saturating_add(1);
        Some(*count)
    }

    /// Centre of the least-entered cell within two cells of the robot's (the nearer ring first
    /// on ties).
    pub fn least_visited_neighbour(&self, x: f64, y: f64) -> (f64, f64) {
        let (cx, cy) = self.cell_of(x, y);
        let mut best = ((cx + 1, cy), u16::MAX);
        for ring in 1i32..=2 {
            for dy in -ring..=ring {
                for dx in -ring..=ring {
                    if dx.abs().max(dy.abs()) != ring {
                        continue;
                    }
                    let cell = (cx + dx, cy + dy);
                    let n = self.entries(cell);
                    if n < best.1 {
                        best = (cell, n);
                    }
                }
            }
        }
        let centre = |c: i32| (f64::from(c) + 0.5) * self.cell;
        (centre(best.0.0), centre(best.0.1))
    }
}

/// Progress of the visit-and-finish sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinishPhase {
    Idle,
    /// Ground latency: driving back to where the (delayed) ground reading saw the target.
    Returning {
        since: u32,
    },
    /// VisitingLed sent at `since` on `target`, waiting for the visit to show.
    Visiting {
        since: u32,
        target: usize,
    },
    /// ReturningLed sent (on the target, after the visit), waiting for its echo.
    Announcing {
        since: u32,
    },
    /// Backing out of the target along the way it came, to leave room for the team; `off_at`:
    /// the cycle the ground sensor first read no target.
    Vacating {
        since: u32,
        off_at: Option<u32>,
    },
    /// ReturningLed echoed at `since`: on the way back to the start pose (Plan drives),
    /// EndLed there (`FinishTuning::return_home`).
    Homing {
        since: u32,
    },
    /// Home: creeping onto the start pose (from `since`), then `braking` until the wheels are
    /// still (or `FinishTuning::visit_wait_cycles` passed since `since`), then EndLed, so the robot
    /// ends where it stopped.
    Arriving {
        since: u32,
        braking: bool,
    },
    /// Home, standing still without EndLed while team-mates may still need the way
    /// (`FinishTuning::hold_at_home`); EndLed just before SimTime.
    Holding,
    /// EndLed sent.
    Done,
}

/// Where a robot holding at home waits for a jammed team-mate to pass, and until when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepAside {
    pub x: f64,
    pub y: f64,
    pub until: u32,
}

/// What the robot is about this cycle (outside the visit-and-finish sequence, see
/// [`FinishPhase`]): the mission's next step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Errand {
    /// Find beacon k and visit its target.
    Beacon(usize),
    /// Search the ground round the start for a home area ([`Sweep`]).
    SearchHome,
    /// Drive to where an unvisited target was seen.
    Visit { x: f64, y: f64 },
    /// Every target is visited: drive onto the nearest one seen, to switch ReturningLed on.
    Announce { x: f64, y: f64 },
    /// Drive to the start (after the return started, or with nothing left to try).
    Home,
}

/// How the search for a home area round the start has gone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HomeSearch {
    /// The cycle it began.
    pub started: Option<u32>,
    /// Times no candidate was left to reach (in the current sweep).
    pub exhausted: u32,
    /// A home area heard of was not found before setting out: sought again after the beacons.
    pub deferred: bool,
    /// Sought again after the beacons.
    pub again: bool,
    /// Given up: not found after the beacons either.
    pub abandoned: bool,
    /// No one told of a home area and the first search ran out of time with candidates left
    /// (at this cycle): the question stays open until a second search after the beacons.
    pub unsettled_at: Option<u32>,
    /// The cycle the search after the beacons began, when it had to fit in the time left.
    pub again_since: Option<u32>,
    /// The cycle the search after the beacons began (its candidates are new: see
    /// `HomeSearchTuning::again_unseen_reach`).
    pub again_at: Option<u32>,
}

/// Where the goal (beacon) is, relative to the robot, this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Radians, positive left.
    pub bearing: f64,
    /// Known only from the estimate.
    pub distance: Option<f64>,
    /// Seen by the beacon sensor recently (otherwise from the estimate).
    pub visible: bool,
}

/// The shared memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Memory {
    pub tuning: Tuning,
    pub params: Parameters,
    /// Time of this cycle.
    pub cycle: u32,
    pub pose: Pose,
    /// Estimated wheel outputs (for braking).
    pub wheel_outputs: (f64, f64),
    pub odometer: f64,
    /// The box round the start and every pose estimate since the compass gave the heading
    /// (frontier search tells cells outside the lab by it: `PlanTuning::lab_sizes`).
    pub covered: Option<Covered>,
    /// The triangulation of the beacon sought now ([`Memory::goal_beacon`]).
    pub beacon: Triangulator,
    /// Which beacon `beacon` triangulates; the others' rays wait in `other_beacons`.
    goal_beacon: usize,
    other_beacons: Vec<(usize, Triangulator)>,
    /// Targets known, visited and where they were seen.
    pub mission: Mission,
    /// The mission's next step, decided each cycle (see [`Memory::decide_errand`]).
    pub errand: Errand,
    /// The ground covered round the start, for the home-area search.
    pub sweep: Sweep,
    pub home_search: HomeSearch,
    /// Bearing of the beacon if seen recently, corrected for turning since it was measured.
    pub beacon_bearing: Option<f64>,
    /// The beacon sensor reported this cycle or within `beacon.max_age` (visible or not): a
    /// beacon in sight would show, so frontier search lets walled-in pockets wait (see
    /// `PlanGoal::Frontier`).
    pub beacon_reporting: bool,
    pub visited: VisitedGrid,
    /// What the IR sensors, the footprint and collisions showed of the lab.
    pub map: OccupancyMap,
    /// The side wall followers use when nothing else decides; flipped on loops and give-ups.
    pub side_bias: Side,
    /// Incremented every time a loop is detected.
    pub loops_detected: u32,
    /// Beacon seekers stand down until this cycle (exploring away from a loop).
    pub explore_until: u32,
    /// Where EscapeLoop heads (agent frame).
    pub explore_point: Option<(f64, f64)>,
    /// The wall-following PD controller's previous error.
    pub wall_error: Option<f64>,
    pub finish: FinishPhase,
    /// Estimated pose at the cycle the latest ground reading showing a target describes (with
    /// ground latency that is in the past).
    pub target_pose: Option<Pose>,
    /// The same for the first such reading since Finish was idle: with `target_pose` it spans
    /// the stretch driven on the target.
    pub target_entry: Option<Pose>,
    /// The target the latest ground reading showing one showed.
    pub last_target: Option<usize>,
    /// The first cycle of the current run of Measures whose LED echo shows VisitingLed on.
    pub visiting_echo_since: Option<u32>,
    /// Last cycle a robot was heard saying it finished.
    pub finished_heard_at: Option<u32>,
    /// This robot's id (its grid position) when known: team-mates' messages carry theirs.
    pub id: Option<u32>,
    /// Last cycle of a close call: an obstacle within `avoid.front_distance` ahead where the
    /// map holds no solid wall, or a collision.
    pub close_call_at: Option<u32>,
    /// Last cycle a team-mate that outranks this robot (`make_way::outranks`) said it was
    /// jammed.
    pub jam_heard_at: Option<u32>,
    /// A team-mate's word has been heard: the robot is not alone.
    pub team_mate_heard: bool,
    /// A behaviour holds the robot still on purpose until this cycle (MakeWay): Unstick does
    /// not take that for being stuck.
    pub holding_until: u32,
    /// Name of the behaviour that acted last cycle.
    pub last_behaviour: Option<&'static str>,
    /// The waypoint Plan steered to when it last acted (agent frame), for inspecting a run.
    pub waypoint: Option<(f64, f64)>,
    /// The end of Plan's path when it last acted (agent frame), for inspecting a run.
    pub plan_end: Option<(f64, f64)>,
    /// Where this cycle's collision touched (radians, robot frame), when the sensors tell.
    pub contact_bearing: Option<f64>,
    /// The last cycle any team-mate said it was jammed (`Word::Jam`, whatever its rank).
    pub any_jam_heard_at: Option<u32>,
    /// Holding at home, stepped aside for a jammed team-mate (`FinishPhase::Holding`).
    pub stepping_aside: Option<StepAside>,
}

impl Memory {
    pub fn new(tuning: Tuning, params: Parameters) -> Memory {
        let beacons = usize::try_from(params.n_beacons).unwrap_or(1);
        Memory {
            beacon: Triangulator::new(
                tuning.triangulation.window,
                tuning.triangulation.baseline,
                tuning.triangulation.min_angle,
            ),
            goal_beacon: 0,
            other_beacons: Vec::new(),
            mission: Mission::new(beacons),
            errand: Errand::Beacon(0),
            sweep: Sweep::new(tuning.home_search.radius),
            home_search: HomeSearch::default(),
            visited: VisitedGrid::new(tuning.escape_loop.visited_cell),
            map: OccupancyMap::new(tuning.map.clone()),
            tuning,
            params,
            cycle: 0,
            pose: Pose::default(),
            wheel_outputs: (0.0, 0.0),
            odometer: 0.0,
            covered: None,
            beacon_bearing: None,
            beacon_reporting: false,
            side_bias: Side::Left,
            loops_detected: 0,
            explore_until: 0,
            explore_point: None,
            wall_error: None,
            finish: FinishPhase::Idle,
            target_pose: None,
            target_entry: None,
            last_target: None,
            visiting_echo_since: None,
            finished_heard_at: None,
            id: None,
            close_call_at: None,
            jam_heard_at: None,
            team_mate_heard: false,
            holding_until: 0,
            last_behaviour: None,
            contact_bearing: None,
            waypoint: None,
            plan_end: None,
            any_jam_heard_at: None,
            stepping_aside: None,
        }
    }

    /// Exploring away from a loop: beacon seekers stand down.
    pub fn exploring(&self) -> bool {
        self.cycle < self.explore_until
    }

    /// The index of the beacon whose readings the percept holds (the one sought, or the last).
    pub fn goal_beacon(&self) -> usize {
        self.goal_beacon
    }

    /// Seek beacon `k` from now on: its triangulation comes back, the previous one waits.
    pub fn set_goal_beacon(&mut self, k: usize) {
        if k == self.goal_beacon {
            return;
        }
        let fresh = self.triangulator();
        let restored = match self.other_beacons.iter().position(|(b, _)| *b == k) {
            Some(i) => self.other_beacons.swap_remove(i).1,
            None => fresh,
        };
        let previous = std::mem::replace(&mut self.beacon, restored);
        self.other_beacons.push((self.goal_beacon, previous));
        self.goal_beacon = k;
    }

    fn triangulator(&self) -> Triangulator {
        Triangulator::new(
            self.tuning.triangulation.window,
            self.tuning.triangulation.baseline,
            self.tuning.triangulation.min_angle,
        )
    }

    /// A bearing of beacon `k`, not the one sought now.
    pub fn add_beacon_ray(&mut self, k: usize, ray: BearingRay) {
        if k == self.goal_beacon {
            self.beacon.add(ray);
            return;
        }
        let fresh = self.triangulator();
        let slot = match self.other_beacons.iter().position(|(b, _)| *b == k) {
            Some(i) => i,
            None => {
                self.other_beacons.push((k, fresh));
                self.other_beacons.len() - 1
            }
        };
        if let Some((_, t)) = self.other_beacons.get_mut(slot) {
            t.add(ray);
        }
    }

    /// The unvisited beacon to seek next: the one sought now until its target is visited, then
    /// the one whose estimate lies nearest (a beacon without an estimate counts as
    /// `far`), the lowest index on ties.
    fn choose_beacon(&self) -> Option<usize> {
        let m = &self.mission;
        if self.goal_beacon < m.beacons() && !m.is_visited(self.goal_beacon) {
            return Some(self.goal_beacon);
        }
        const FAR: f64 = 1e6;
        let distance = |k: usize| {
            self.other_beacons
                .iter()
                .find(|(b, _)| *b == k)
                .and_then(|(_, t)| t.estimate())
                .map_or(FAR, |(x, y)| self.pose.distance_to(x, y))
        };
        (0..m.beacons())
            .filter(|&k| !m.is_visited(k))
            .min_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(a.cmp(&b)))
    }

    /// Seeking a beacon this cycle (so the beacon seekers may act).
    pub fn seeking_beacon(&self) -> bool {
        matches!(self.errand, Errand::Beacon(_))
    }

    /// The sought beacon's estimated position, if triangulated (none while the robot is about
    /// something else).
    pub fn beacon_estimate(&self) -> Option<(f64, f64)> {
        self.beacon.estimate().filter(|_| self.seeking_beacon())
    }

    /// The next step of the mission, for a robot that is exploring (the finish sequence decides
    /// for itself while it runs). Updates the home search's bookkeeping.
    pub fn decide_errand(&mut self) -> Errand {
        let errand = self.next_errand();
        if let Errand::Beacon(k) = errand {
            self.set_goal_beacon(k);
        }
        self.errand = errand;
        errand
    }

    fn next_errand(&mut self) -> Errand {
        let here = (self.pose.x, self.pose.y);
        if self.homing() {
            return Errand::Home;
        }
        if self.mission.all_visited() {
            return match self.mission.nearest_place(here) {
                Some((x, y)) => Errand::Announce { x, y },
                None => Errand::Home,
            };
        }
        if let Some((x, y)) = self.mission.unvisited_place(here) {
            return Errand::Visit { x, y };
        }
        // A home area round the start is visited before setting out, so the return starts at
        // a beacon's target, far away (the return term is the share of that distance still to
        // go). Searched for again once the beacons are done if it was heard of but not found.
        if self.search_home_first() {
            return Errand::SearchHome;
        }
        if let Some(k) = self.choose_beacon() {
            return Errand::Beacon(k);
        }
        if self.search_home_last() {
            return Errand::SearchHome;
        }
        if self.mission.all_visited()
            && let Some((x, y)) = self.mission.nearest_place(here)
        {
            // The last search settled it: every target is visited after all.
            return Errand::Announce { x, y };
        }
        Errand::Home
    }

    /// The search round the start, before the beacons: while a home area may exist (robot 1
    /// knows from its own start) or one was heard of and not found, within the budget.
    fn search_home_first(&mut self) -> bool {
        let unknown = self.mission.home() == Home::Unknown && self.id != Some(HOME_POSITION);
        let wanted = unknown || (self.mission.home_unplaced() && !self.home_search.deferred);
        if !wanted {
            return false;
        }
        let started = *self.home_search.started.get_or_insert(self.cycle);
        let over_budget = self.cycle.saturating_sub(started) >= self.tuning.home_search.cycles;
        let exhausted = self.home_search.exhausted >= if unknown { 1 } else { 2 };
        if !(over_budget || exhausted) {
            return true;
        }
        // Out of time with candidates left, or out of candidates with much of the disc never
        // seen: only a robot alone, as in a team the second search cost more time than it won
        // (robot 1 tells the robots near it, and congestion leaves less time after the beacons).
        if unknown && self.home_search.unsettled_at.is_some() {
            // Settled nothing, for good: what the robot sees later does not undo it.
            return false;
        }
        if unknown && !self.team_mate_heard && (!exhausted || self.much_hidden()) {
            self.home_search.unsettled_at.get_or_insert(self.cycle);
            return false;
        }
        if unknown {
            // Nothing round the start: no home area.
            self.mission.searched_home_in_vain();
        } else {
            self.home_search.deferred = true;
        }
        false
    }

    /// More of the disc round the start than `home_search.hidden_area` was never seen, nor
    /// floor next to it, inside any lab the covered ground allows.
    fn much_hidden(&self) -> bool {
        let t = &self.tuning.planner;
        let inside = |x: f64, y: f64| {
            self.covered
                .is_none_or(|c| c.admits(x, y, &t.lab_sizes, t.lab_size_slack))
        };
        self.sweep.hidden_area(inside) > self.tuning.home_search.hidden_area
    }

    /// The search round the start once the beacons are done, for a home area heard of but not
    /// found first; given up after two fruitless sweeps.
    fn search_home_last(&mut self) -> bool {
        let unsettled =
            self.home_search.unsettled_at.is_some() && self.mission.home() == Home::Unknown;
        if !(self.mission.home_unplaced() || unsettled) || self.home_search.abandoned {
            return false;
        }
        if unsettled && !self.time_for_a_second_search() {
            // Out of time (or it ran out of it): take it there is none.
            self.home_search.abandoned = true;
            self.mission.searched_home_in_vain();
            return false;
        }
        if !self.home_search.again {
            // What was covered long ago rests on an older pose estimate.
            self.home_search.again = true;
            self.home_search.again_at = Some(self.cycle);
            self.home_search.exhausted = 0;
            self.sweep.uncover();
        }
        if self.home_search.exhausted >= 2 {
            self.home_search.abandoned = true;
            if unsettled {
                // Nothing round the start this time either: no home area.
                self.mission.searched_home_in_vain();
            }
            return false;
        }
        true
    }

    /// For an unsettled first search: whether a second one still fits (decided when it would
    /// begin), and then whether its budget lasts.
    fn time_for_a_second_search(&mut self) -> bool {
        let t = &self.tuning.home_search;
        let Some(since) = self.home_search.again_since else {
            let out = self
                .cycle
                .saturating_sub(self.home_search.unsettled_at.unwrap_or(0));
            let left = self.params.sim_time.saturating_sub(self.cycle);
            let needed = f64::from(t.again_cycles) + t.again_time_factor * f64::from(out);
            if self.params.sim_time > 0 && f64::from(left) < needed {
                return false;
            }
            self.home_search.again_since = Some(self.cycle);
            return true;
        };
        self.cycle.saturating_sub(since) < t.again_cycles
    }

    /// Where to go: the visible beacon first, else the estimate.
    pub fn goal(&self) -> Option<Goal> {
        if !self.seeking_beacon() {
            return None;
        }
        let distance = self
            .beacon_estimate()
            .map(|(x, y)| self.pose.distance_to(x, y));
        if let Some(bearing) = self.beacon_bearing {
            return Some(Goal {
                bearing,
                distance,
                visible: true,
            });
        }
        self.beacon_estimate().map(|(x, y)| Goal {
            bearing: self.pose.bearing_to(x, y),
            distance,
            visible: false,
        })
    }

    /// The errand's goal point, for the planner (`None`: the beacon seekers' or a search's).
    pub fn errand_point(&self) -> Option<(f64, f64)> {
        match self.errand {
            Errand::Visit { x, y } | Errand::Announce { x, y } => Some((x, y)),
            Errand::Home => Some(
                self.stepping_aside
                    .map_or((0.0, 0.0), |aside| (aside.x, aside.y)),
            ),
            Errand::Beacon(_) | Errand::SearchHome => None,
        }
    }

    /// Driving home after the visit (Plan drives, Finish ends the run there).
    pub fn homing(&self) -> bool {
        matches!(self.finish, FinishPhase::Homing { .. })
    }

    /// Exploring or driving home: the phases in which the robot moves on its own.
    pub fn on_the_move(&self) -> bool {
        self.finish == FinishPhase::Idle || self.homing()
    }

    /// A close call within `make_way.jam_memory` cycles.
    pub fn jammed(&self) -> bool {
        self.close_call_at
            .is_some_and(|t| self.cycle.saturating_sub(t) <= self.tuning.make_way.jam_memory)
    }

    /// Jammed, and so is a team-mate within hearing (8 units) that outranks it: this robot is
    /// the one to give way.
    pub fn must_make_way(&self) -> bool {
        self.jammed()
            && self
                .jam_heard_at
                .is_some_and(|t| self.cycle.saturating_sub(t) <= self.tuning.make_way.jam_memory)
    }

    /// A robot said it finished within the GiveWay memory.
    pub fn finished_robot_nearby(&self) -> bool {
        self.finished_heard_at
            .is_some_and(|t| self.cycle.saturating_sub(t) <= self.tuning.give_way.memory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::map::{MapTuning, OccupancyMap};

    #[test]
    fn visited_grid_counts_entries_not_dwell_or_border_jitter() {
        let mut g = VisitedGrid::new(2.0);
        assert_eq!(g.visit(0.5, 0.5), Some(1));
        assert_eq!(g.visit(1.0, 0.5), None);
        assert_eq!(g.visit(2.1, 0.5), None, "too near the border");
        assert_eq!(g.visit(1.9, 0.5), None);
        assert_eq!(g.visit(2.5, 0.5), Some(1));
        assert_eq!(g.visit(4.5, 0.5), Some(1));
        assert_eq!(g.visit(2.5, 0.5), Some(2));
        assert_eq!(g.visit(0.5, 0.5), Some(2));
        assert_eq!(g.entries((1, 0)), 2);
        assert_eq!(g.visit(1e300, f64::NAN), None, "off the grid: not counted");
    }

    #[test]
    fn least_visited_neighbour_prefers_new_ground() {
        let mut g = VisitedGrid::new(2.0);
        for x in [0.5, 2.5, 4.5, 2.5, 0.5, -1.5] {
            g.visit(x, 0.5);
        }
        // From cell (0,0): neighbours (1,0) and (-1,0) were entered; (-1,-1) is first unvisited.
        assert_eq!(g.least_visited_neighbour(0.5, 0.5), (-1.0, -1.0));
    }

    /// Robot 3, alone (no word from robot 1), on a one-beacon lab with SimTime `sim_time`.
    fn lone_robot(sim_time: u32) -> Memory {
        let params = Parameters {
            sim_time,
            ..Parameters::default()
        };
        let mut m = Memory::new(Tuning::default(), params);
        m.id = Some(3);
        m
    }

    /// Cycles on until the errand changes from `from`; the new errand and its cycle.
    fn errand_after(m: &mut Memory, from: Errand, limit: u32) -> (Errand, u32) {
        for _ in 0..limit {
            m.cycle += 1;
            let errand = m.decide_errand();
            if errand != from {
                return (errand, m.cycle);
            }
        }
        (from, m.cycle)
    }

    #[test]
    fn an_unsettled_home_search_is_taken_up_again_after_the_beacon_when_time_allows() {
        let mut m = lone_robot(1800);
        assert_eq!(m.decide_errand(), Errand::SearchHome);
        // Candidates never run out here: the first search ends on its budget, settling nothing.
        let (errand, at) = errand_after(&mut m, Errand::SearchHome, 1000);
        assert_eq!(errand, Errand::Beacon(0));
        assert_eq!(at, m.tuning.home_search.cycles);
        assert_eq!(m.mission.home(), Home::Unknown);
        // At the beacon 100 cycles later: 1500 left, more than 300 + 2 × 100.
        m.cycle += 100;
        m.mission.saw(0, Pose::default());
        m.mission.visited(0, m.cycle);
        assert_eq!(m.decide_errand(), Errand::SearchHome);
        let (errand, _) = errand_after(&mut m, Errand::SearchHome, 1000);
        assert_eq!(
            m.mission.home(),
            Home::Absent,
            "nothing found the second time either"
        );
        assert!(matches!(errand, Errand::Announce { .. }), "{errand:?}");
    }

    #[test]
    fn a_search_out_of_candidates_settles_nothing_while_much_round_the_start_is_unseen() {
        let map = OccupancyMap::new(MapTuning::default());
        // Nothing seen: the whole disc round the start is hidden.
        let mut m = lone_robot(1800);
        m.decide_errand();
        m.sweep.refresh(&map, m.tuning.home_search.clearance, 1.0);
        m.home_search.exhausted = 1;
        m.cycle += 1;
        assert_eq!(m.decide_errand(), Errand::Beacon(0));
        assert_eq!(m.mission.home(), Home::Unknown);
        assert_eq!(m.home_search.unsettled_at, Some(m.cycle));
        // Later sight of the disc does not undo it.
        m.sweep
            .refresh(&map, m.tuning.home_search.clearance, f64::INFINITY);
        m.cycle += 1;
        assert_eq!(m.decide_errand(), Errand::Beacon(0));
        assert_eq!(m.mission.home(), Home::Unknown);
        // With nothing hidden (every cell counted as seen), running out of candidates settles it.
        let mut m = lone_robot(1800);
        m.decide_errand();
        m.sweep
            .refresh(&map, m.tuning.home_search.clearance, f64::INFINITY);
        m.home_search.exhausted = 1;
        m.cycle += 1;
        assert_eq!(m.decide_errand(), Errand::Beacon(0));
        assert_eq!(m.mission.home(), Home::Absent);
    }

    #[test]
    fn without_time_for_a_second_search_the_robot_announces_at_the_beacon() {
        let mut m = lone_robot(1800);
        m.decide_errand();
        errand_after(&mut m, Errand::SearchHome, 1000);
        // At the beacon at 1200: 600 left, less than 300 + 2 × 900.
        m.cycle = 1200;
        m.mission.saw(0, Pose::default());
        m.mission.visited(0, m.cycle);
        assert!(matches!(m.decide_errand(), Errand::Announce { .. }));
        assert_eq!(m.mission.home(), Home::Absent);
    }
}
