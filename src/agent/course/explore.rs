//! C2 (mapping), C3 (planning) and C4 (both, back home, without GPS): visit cells until the map
//! is complete (C2) or until every target is found and no unknown side could shorten the best
//! tour (C3, C4), then end (C4 at the start).
//!
//! Each cycle the pose comes from GPS (relative to its first reading) and the compass; near a
//! cell centre, facing along the grid, each IR sensor votes on the side of the cell it faces.
//! The route leads to the nearest reachable cell with a side still unknown.

use std::collections::HashSet;

use crate::agent::pose::Pose;

use super::cells::{Cell, CellMap, Dir, Passage, cell_at, centre, neighbour};
use super::drive;
use super::route;
use super::{Challenge, CourseTuning, IR_ANGLES_DEG, Ir};

/// Longest route considered, in steps (more than any 14 × 7 lab needs).
const ROUTE_LIMIT: u32 = 400;
/// A cell is visited once the estimated centre is this close to its centre: the ground sensor
/// shows a target only while the robot's whole disc (radius 0.5) lies in it (radius 1), and the
/// estimate may be 0.2 off.
const VISIT_RADIUS: f64 = 0.3;

/// What the explorer does this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Wheel inputs.
    Drive(f64, f64),
    /// The job is done: end the run.
    Done,
}

pub struct Explorer {
    challenge: Challenge,
    tuning: CourseTuning,
    pub map: CellMap,
    targets_expected: usize,
    /// The cell last reached, and the cells still to drive through.
    from: Cell,
    route: Vec<Cell>,
    planned_revision: Option<u64>,
    /// Cycles spent in the current cell without completing it.
    lingering: u32,
    /// Cells whose target disc the robot's centre has crossed (the ground sensor has seen them).
    visited: HashSet<Cell>,
}

impl Explorer {
    pub fn new(challenge: Challenge, tuning: CourseTuning, targets_expected: usize) -> Explorer {
        Explorer {
            challenge,
            tuning,
            map: CellMap::new(tuning.votes_needed),
            targets_expected: targets_expected.max(1),
            from: (0, 0),
            route: Vec::new(),
            planned_revision: None,
            lingering: 0,
            visited: HashSet::from([(0, 0)]),
        }
    }

    /// IR readings (sensor angle in radians, value) near a cell centre vote on its sides; the
    /// ground shows a target's cell.
    pub fn sense(&mut self, pose: &Pose, ir: &Ir, ground: Option<i32>) {
        let cell = cell_at(pose.x, pose.y);
        if let Some(id) = ground.and_then(|g| usize::try_from(g).ok()) {
            self.map.set_target(id, cell);
        }
        let (cx, cy) = centre(cell);
        if pose.distance_to(cx, cy) < VISIT_RADIUS && self.visited.insert(cell) {
            self.planned_revision = None;
        }
        let (_, off) = Dir::nearest(pose.heading);
        if pose.distance_to(cx, cy) > self.tuning.sense_radius
            || off.abs() > self.tuning.sense_heading
        {
            return;
        }
        for (&deg, value) in IR_ANGLES_DEG.iter().zip(ir) {
            let Some(value) = *value else { continue };
            let (dir, _) = Dir::nearest(pose.heading + deg.to_radians());
            self.map.vote(cell, dir, value > self.tuning.wall_threshold);
        }
    }

    /// The next move from `pose`.
    pub fn step(&mut self, pose: &Pose) -> Step {
        let t = &self.tuning.drive;
        while drive::reached(t, pose, self.from, &self.route) {
            self.from = self.route.remove(0);
            self.planned_revision = None;
        }
        if self.planned_revision != Some(self.map.revision()) {
            self.plan(pose);
        }
        if self.route.is_empty() {
            if self.finished() && (self.challenge != Challenge::C4 || self.from == (0, 0)) {
                return Step::Done;
            }
            // Here and still unsure of a side: turn slowly for more readings, then settle.
            self.lingering += 1;
            if self.lingering > self.tuning.linger_cycles {
                self.map.settle(self.from);
                self.lingering = 0;
            }
            let w = self.tuning.linger_turn;
            return Step::Drive(-w, w);
        }
        self.lingering = 0;
        let (l, r) = drive::wheels(&self.tuning.drive, pose, self.from, &self.route);
        Step::Drive(l, r)
    }

    fn plan(&mut self, pose: &Pose) {
        self.planned_revision = Some(self.map.revision());
        let map = &self.map;
        let known = |cell: Cell, dir: Dir| map.passage(cell, dir) == Passage::Open;
        let heading = Dir::nearest(pose.heading).0;
        // C3 also looks into every cell while a target is missing: a cell whose sides are all
        // known from its neighbours may still hold one.
        let looking =
            matches!(self.challenge, Challenge::C3 | Challenge::C4) && self.stops().is_none();
        let visited = &self.visited;
        let goal = |cell: Cell| !map.complete(cell) || (looking && !visited.contains(&cell));
        let route = if self.finished() && self.challenge == Challenge::C4 {
            // C4 ends where it started.
            let home = |cell: Cell| cell == (0, 0);
            let (step, turn) = (self.tuning.step_cost, self.tuning.turn_cost);
            route::quickest(&known, self.from, heading, home, step, turn)
        } else if self.finished() {
            Some(Vec::new())
        } else {
            route::quickest(
                &known,
                self.from,
                heading,
                goal,
                self.tuning.step_cost,
                self.tuning.turn_cost,
            )
        };
        let mut route = route.unwrap_or_default();
        // Leaving the line to the old next cell: back to the centre of the last one first.
        let (fx, fy) = centre(self.from);
        if route.first() != self.route.first()
            && pose.distance_to(fx, fy) > self.tuning.drive.pass_radius
        {
            route.insert(0, self.from);
        }
        self.route = route;
    }

    /// C2: every reachable cell complete. C3: every target found and the best tour on the
    /// known sides as short as the best one with every unknown side open. C4: every target
    /// found and every reachable cell complete.
    pub fn finished(&self) -> bool {
        let reachable = self.map.reachable();
        let complete = reachable.iter().all(|&c| self.map.complete(c));
        match self.challenge {
            Challenge::C3 if self.stops().is_some() => complete || self.tour_is_sure(&reachable),
            // C4's map is judged too: it is complete before the robot heads home.
            Challenge::C4 if self.stops().is_some() => complete,
            Challenge::C3 | Challenge::C4 => {
                complete && reachable.iter().all(|c| self.visited.contains(c))
            }
            _ => complete,
        }
    }

    fn tour_is_sure(&self, reachable: &[Cell]) -> bool {
        let Some(stops) = self.stops() else {
            return false;
        };
        let map = &self.map;
        let known = |cell: Cell, dir: Dir| map.passage(cell, dir) == Passage::Open;
        let Some((_, known_length)) = route::best_tour(&known, &stops, ROUTE_LIMIT) else {
            return false;
        };
        let bounds = Bounds::around(reachable, self.tuning.lab_cells);
        let hopeful = |cell: Cell, dir: Dir| {
            map.passage(cell, dir) != Passage::Wall
                && bounds.contains(cell)
                && bounds.contains(neighbour(cell, dir))
        };
        route::best_tour(&hopeful, &stops, ROUTE_LIMIT)
            .is_some_and(|(_, hopeful_length)| hopeful_length >= known_length)
    }

    /// The start and every target's cell, target 0 first, once all are found.
    fn stops(&self) -> Option<Vec<Cell>> {
        let targets = self.map.targets();
        let mut stops = vec![(0, 0)];
        for id in 1..self.targets_expected {
            stops.push(*targets.get(&id)?);
        }
        Some(stops)
    }

    /// The path file: the best closed tour through the targets found, on the known sides, one
    /// `x y` line (units relative to the start) per cell.
    pub fn path_text(&self) -> String {
        let map = &self.map;
        let known = |cell: Cell, dir: Dir| map.passage(cell, dir) == Passage::Open;
        let mut stops = vec![(0, 0)];
        stops.extend(
            self.map
                .targets()
                .iter()
                .filter(|(id, _)| **id > 0)
                .map(|(_, c)| *c),
        );
        stops.dedup();
        let mut cells = vec![(0, 0)];
        if let Some((order, _)) = route::best_tour(&known, &stops, ROUTE_LIMIT) {
            for pair in order.windows(2) {
                if let Some(walk) = route::walk(&known, stops[pair[0]], stops[pair[1]], ROUTE_LIMIT)
                {
                    cells.extend(walk.into_iter().skip(1));
                }
            }
        }
        let mut text = String::new();
        for (x, y) in cells {
            text.push_str(&format!("{} {}\n", 2 * x, 2 * y));
        }
        text
    }

    /// The files this challenge writes: (extension, text).
    pub fn files(&self) -> Vec<(&'static str, String)> {
        match self.challenge {
            Challenge::C3 => vec![("path", self.path_text())],
            Challenge::C4 => vec![
                ("map", self.map.map_text('0', true)),
                ("path", self.path_text()),
            ],
            _ => vec![("map", self.map.map_text('I', false))],
        }
    }
}

/// The cells a lab of `size` cells can span, given cells known to be in it.
struct Bounds {
    x: (i32, i32),
    y: (i32, i32),
}

impl Bounds {
    fn around(cells: &[Cell], size: (i32, i32)) -> Bounds {
        let span = |values: Vec<i32>, n: i32| {
            let lo = values.iter().copied().min().unwrap_or(0);
            let hi = values.iter().copied().max().unwrap_or(0);
            (hi - (n - 1), lo + (n - 1))
        };
        Bounds {
            x: span(cells.iter().map(|c| c.0).collect(), size.0),
            y: span(cells.iter().map(|c| c.1).collect(), size.1),
        }
    }

    fn contains(&self, cell: Cell) -> bool {
        (self.x.0..=self.x.1).contains(&cell.0) && (self.y.0..=self.y.1).contains(&cell.1)
    }
}
