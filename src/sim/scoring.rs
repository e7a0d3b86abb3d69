//! Scoring: which mode `--scoring N` means (spec §7.3), the CONTROL loop, the cells of the LINE
//! CONTROL path, the ground-truth map files of the MAPPING and PLANNING modes, the path distance
//! D of every start (spec §7.2), and each running step's score updates of every mode (the
//! competitive function of spec §7.1 included). What we assumed where the spec is thin is listed
//! in the module docs of [`crate::sim`].

use super::SimError;
use super::course_map::course_map;
use super::engine::Simulator;
use super::geometry::{Point, WorldGeometry};
use super::path::{PathField, PathGraph};
use super::robot::{ROBOT_RADIUS, Robot};
use crate::protocol::{GridPosition, RobotState};
use std::collections::HashSet;

/// `--scoring N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScoringMode {
    /// 0: competitive (lower is better).
    Competitive,
    /// 1: follow the loop of 2×2 cells (higher is better).
    Control,
    /// 2: competitive score with P from 0; `mapping.out` written.
    Mapping,
    /// 3: competitive score with P from 0; `planning.out` written.
    Planning,
    /// 4 (1×1 cells, `diagonal` false) and 7 (0.5 cells, 45° allowed).
    LineControl { diagonal: bool },
    /// 5 (`planning` false) and 6: clearance reward; the line map written.
    LineMapping { planning: bool },
}

impl ScoringMode {
    pub fn from_number(n: u32) -> Result<ScoringMode, SimError> {
        Ok(match n {
            0 => ScoringMode::Competitive,
            1 => ScoringMode::Control,
            2 => ScoringMode::Mapping,
            3 => ScoringMode::Planning,
            4 => ScoringMode::LineControl { diagonal: false },
            5 => ScoringMode::LineMapping { planning: false },
            6 => ScoringMode::LineMapping { planning: true },
            7 => ScoringMode::LineControl { diagonal: true },
            other => return Err(SimError::UnsupportedScoring(other)),
        })
    }

    /// The side of the LINE CONTROL cells: 1 in mode 4, 0.5 in mode 7 (which allows 45° lines).
    pub fn line_cell_size(diagonal: bool) -> f64 {
        if diagonal { 0.5 } else { 1.0 }
    }

    /// The map file written at the first running step, if this mode writes one.
    pub fn map_file_name(self) -> Option<&'static str> {
        match self {
            ScoringMode::Mapping | ScoringMode::LineMapping { planning: false } => {
                Some("mapping.out")
            }
            ScoringMode::Planning | ScoringMode::LineMapping { planning: true } => {
                Some("planning.out")
            }
            _ => None,
        }
    }

    /// Whether P starts at 100 + 100·targets (only the competitive mode) rather than 0.
    pub fn competitive_start(self) -> bool {
        self == ScoringMode::Competitive
    }
}

/// A cell of a square grid of side `size` from the origin: (⌊x/size⌋, ⌊y/size⌋).
pub fn cell_of(p: Point, size: f64) -> (i64, i64) {
    ((p.x / size).floor() as i64, (p.y / size).floor() as i64)
}

fn centre(cell: (i64, i64), size: f64) -> Point {
    Point::new((cell.0 as f64 + 0.5) * size, (cell.1 as f64 + 0.5) * size)
}

/// Whether the segment between two points meets no solid wall other than the border.
fn free_between(geometry: &WorldGeometry, a: Point, b: Point) -> bool {
    geometry
        .solid_walls()
        .filter(|w| !w.is_border)
        .all(|w| !w.crosses_segment(a, b) && !w.contains(a) && !w.contains(b))
}

fn inside_lab(geometry: &WorldGeometry, cell: (i64, i64), size: f64) -> bool {
    let c = centre(cell, size);
    c.x > 0.0 && c.y > 0.0 && c.x < geometry.width && c.y < geometry.height
}

/// Whether `p` lies on a line (a wall of height ≤ 0).
fn on_line(geometry: &WorldGeometry, p: Point) -> bool {
    geometry
        .walls
        .iter()
        .any(|w| !w.is_border && !w.is_solid() && w.contains(p))
}

/// The CONTROL loop from the start cell of `start` (spec §7.3): 2×2 cells, first east, then at
/// each cell straight, right or left (the first whose centre-to-centre segment is free), until
/// the start cell comes round again. The cells in the order they are to be entered, the start
/// cell last.
pub fn control_loop(geometry: &WorldGeometry, start: Point) -> Option<Vec<(i64, i64)>> {
    const EAST: (i64, i64) = (1, 0);
    let first = cell_of(start, 2.0);
    let step_free = |from: (i64, i64), dir: (i64, i64)| {
        let to = (from.0 + dir.0, from.1 + dir.1);
        (inside_lab(geometry, to, 2.0)
            && free_between(geometry, centre(from, 2.0), centre(to, 2.0)))
        .then_some(to)
    };
    let mut cells = Vec::new();
    let mut at = step_free(first, EAST)?;
    let mut heading = EAST;
    cells.push(at);
    let limit = 4 * (geometry.width as usize / 2 + 1) * (geometry.height as usize / 2 + 1);
    while at != first {
        if cells.len() > limit {
            return None;
        }
        let right = (heading.1, -heading.0);
        let left = (-heading.1, heading.0);
        let (dir, next) = [heading, right, left]
            .into_iter()
            .find_map(|dir| step_free(at, dir).map(|next| (dir, next)))?;
        heading = dir;
        at = next;
        cells.push(at);
    }
    Some(cells)
}

/// The cells of the LINE CONTROL path: side 1 (mode 4) or 0.5 (mode 7), those whose centre lies
/// on a line.
pub fn line_cells(geometry: &WorldGeometry, size: f64) -> HashSet<(i64, i64)> {
    let nx = (geometry.width / size).ceil() as i64;
    let ny = (geometry.height / size).ceil() as i64;
    let mut cells = std::collections::HashSet::new();
    for j in 0..ny.min(1 << 12) {
        for i in 0..nx.min(1 << 12) {
            if on_line(geometry, centre((i, j), size)) {
                cells.insert((i, j));
            }
        }
    }
    cells
}

/// The ground-truth map of a LINE MAPPING or LINE PLANNING mode (5, 6; the course modes 2 and 3
/// are [`super::course_map`]): 1 × 1 cells whose centre lies on a line, `X` on the line between
/// neighbours (see the module docs of [`crate::sim`] for the format).
pub fn ground_truth_map(
    geometry: &WorldGeometry,
    targets: &[Point],
    mode: ScoringMode,
) -> Option<String> {
    let ScoringMode::LineMapping { planning } = mode else {
        return None;
    };
    let size = 1.0;
    let cols = ((geometry.width / size).floor() as i64).clamp(1, 1 << 12);
    let rows = ((geometry.height / size).floor() as i64).clamp(1, 1 << 12);
    let open_cell = |cell: (i64, i64)| on_line(geometry, centre(cell, size));
    let open_link = |a: (i64, i64), b: (i64, i64)| {
        let (pa, pb) = (centre(a, size), centre(b, size));
        on_line(geometry, pa.plus(pb).scale(0.5)) && open_cell(a) && open_cell(b)
    };
    let target_cells: Vec<(i64, i64)> = targets.iter().map(|&t| cell_of(t, size)).collect();
    let mut text = String::new();
    for j in (0..rows).rev() {
        for i in 0..cols {
            let cell = (i, j);
            let mark = match target_cells.iter().position(|&t| t == cell) {
                Some(k) if planning => char::from_digit((k % 10) as u32, 10).unwrap_or('X'),
                _ if open_cell(cell) => 'X',
                _ => ' ',
            };
            text.push(mark);
            if i + 1 < cols {
                text.push(if open_link(cell, (i + 1, j)) {
                    'X'
                } else {
                    ' '
                });
            }
        }
        text.push('\n');
        if j > 0 {
            for i in 0..cols {
                text.push(if open_link((i, j), (i, j - 1)) {
                    'X'
                } else {
                    ' '
                });
                if i + 1 < cols {
                    text.push(' ');
                }
            }
            text.push('\n');
        }
    }
    if planning {
        match best_tour(&target_cells, cols, rows, &open_link) {
            Some((tour, steps)) => {
                let names: Vec<String> = tour.iter().map(|k| k.to_string()).collect();
                text.push_str(&names.join(" "));
                text.push('\n');
                text.push_str(&format!("{}\n", steps as f64 * size));
            }
            None => text.push_str("no tour\n"),
        }
    }
    Some(text)
}

/// Cell steps between every pair of target cells (breadth-first over open links).
fn cell_distances(
    cells: &[(i64, i64)],
    cols: i64,
    rows: i64,
    links: &dyn Fn((i64, i64), (i64, i64)) -> bool,
) -> Vec<Vec<Option<u32>>> {
    let index = |c: (i64, i64)| (c.1 * cols + c.0) as usize;
    cells
        .iter()
        .map(|&from| {
            let mut dist = vec![None; (cols * rows) as usize];
            let mut queue = std::collections::VecDeque::new();
            if from.0 >= 0 && from.1 >= 0 && from.0 < cols && from.1 < rows {
                dist[index(from)] = Some(0u32);
                queue.push_back(from);
            }
            while let Some(at) = queue.pop_front() {
                let d = dist[index(at)].unwrap_or(0);
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let next = (at.0 + dx, at.1 + dy);
                    if next.0 < 0 || next.1 < 0 || next.0 >= cols || next.1 >= rows {
                        continue;
                    }
                    if dist[index(next)].is_none() && links(at, next) {
                        dist[index(next)] = Some(d + 1);
                        queue.push_back(next);
                    }
                }
            }
            cells
                .iter()
                .map(|&to| {
                    (to.0 >= 0 && to.1 >= 0 && to.0 < cols && to.1 < rows)
                        .then(|| dist[index(to)])
                        .flatten()
                })
                .collect()
        })
        .collect()
}

/// The shortest closed tour from target 0 through every target and back (exhaustive up to 9
/// targets, nearest-neighbour beyond), in cell steps.
pub(super) fn best_tour(
    cells: &[(i64, i64)],
    cols: i64,
    rows: i64,
    links: &dyn Fn((i64, i64), (i64, i64)) -> bool,
) -> Option<(Vec<usize>, u32)> {
    if cells.is_empty() {
        return None;
    }
    let dist = cell_distances(cells, cols, rows, links);
    let d = |a: usize, b: usize| dist.get(a).and_then(|row| row.get(b).copied().flatten());
    let length = |order: &[usize]| -> Option<u32> {
        let mut total = 0;
        let mut at = 0;
        for &k in order.iter().chain(std::iter::once(&0)) {
            total += d(at, k)?;
            at = k;
        }
        Some(total)
    };
    let mut rest: Vec<usize> = (1..cells.len()).collect();
    let mut best: Option<(Vec<usize>, u32)> = None;
    if rest.len() <= 8 {
        permutations(&mut rest, 0, &mut |order| {
            if let Some(total) = length(order)
                && best.as_ref().is_none_or(|(_, b)| total < *b)
            {
                best = Some((order.to_vec(), total));
            }
        });
    } else {
        let mut order = Vec::new();
        let mut at = 0;
        while !rest.is_empty() {
            let (i, _) = rest
                .iter()
                .enumerate()
                .filter_map(|(i, &k)| d(at, k).map(|dd| (i, dd)))
                .min_by_key(|&(_, dd)| dd)?;
            at = rest.remove(i);
            order.push(at);
        }
        best = length(&order).map(|total| (order, total));
    }
    best.map(|(order, total)| {
        let mut tour = vec![0];
        tour.extend(order);
        tour.push(0);
        (tour, total)
    })
}

fn permutations(items: &mut Vec<usize>, k: usize, visit: &mut dyn FnMut(&[usize])) {
    if k >= items.len() {
        visit(items);
        return;
    }
    for i in k..items.len() {
        items.swap(k, i);
        permutations(items, k + 1, visit);
        items.swap(k, i);
    }
}

/// CONTROL: every grid position's loop; empty in the other modes.
pub(super) fn control_loops(
    mode: ScoringMode,
    geometry: &WorldGeometry,
    positions: &[GridPosition],
) -> Result<Vec<Vec<(i64, i64)>>, SimError> {
    let mut loops = Vec::new();
    if mode == ScoringMode::Control {
        for (k, start) in positions.iter().enumerate() {
            let start = Point::new(start.x, start.y);
            match control_loop(geometry, start) {
                Some(cells) => loops.push(cells),
                None => return Err(SimError::NoControlLoop { position: k + 1 }),
            }
        }
    }
    Ok(loops)
}

/// LINE CONTROL: the cells of the path; empty in the other modes.
pub(super) fn line_path(mode: ScoringMode, geometry: &WorldGeometry) -> HashSet<(i64, i64)> {
    match mode {
        ScoringMode::LineControl { diagonal } => {
            line_cells(geometry, ScoringMode::line_cell_size(diagonal))
        }
        _ => Default::default(),
    }
}

/// CONTROL: 10 for entering the next cell of the loop, laps going on round it.
fn follow_loop(robot: &mut Robot, cells: Option<&Vec<(i64, i64)>>) {
    if let Some(cells) = cells
        && !cells.is_empty()
    {
        let next = cells.get(robot.loop_entered % cells.len()).copied();
        if next == Some(cell_of(robot.pos, 2.0)) {
            robot.loop_entered += 1;
            robot.penalty += 10;
        }
    }
}

/// LINE CONTROL: −10 off the path, 10 for a path cell not entered before.
fn follow_line(robot: &mut Robot, path: &HashSet<(i64, i64)>, diagonal: bool) {
    let size = ScoringMode::line_cell_size(diagonal);
    let cell = cell_of(robot.pos, size);
    if !path.contains(&cell) {
        robot.penalty -= 10;
    } else if robot.line_entered.insert(cell) {
        robot.penalty += 10;
    }
}

/// LINE MAPPING / PLANNING: 10 for a step with the centre more than the radius from every
/// wall, line and border.
fn keep_clear(robot: &mut Robot, geometry: &WorldGeometry) {
    let clear = !geometry
        .walls
        .iter()
        .any(|w| w.distance_to(robot.pos) <= ROBOT_RADIUS);
    if clear {
        robot.penalty += 10;
    }
}

/// VisitingLed: on a target not visited yet, mark it and take 100 off P; off every target,
/// add 5.
fn visit(robot: &mut Robot, on_target: Option<usize>) {
    match on_target {
        Some(k) => {
            if let Some(v) = robot.visited.get_mut(k)
                && !*v
            {
                *v = true;
                robot.penalty -= 100;
                robot.refresh_mask();
            }
        }
        None => robot.penalty += 5,
    }
}

impl Simulator {
    /// The map file of a MAPPING or PLANNING mode into [`super::StepOutput::map_file`], in the first
    /// running step only.
    pub(super) fn emit_map_file_once(&mut self) {
        if self.map_written {
            return;
        }
        self.map_written = true;
        self.output.map_file = self.scoring.map_file_name().and_then(|name| {
            let targets: Vec<Point> = self
                .lab
                .targets
                .iter()
                .map(|t| Point::new(t.x, t.y))
                .collect();
            let start = self
                .grid
                .positions
                .first()
                .map_or(Point::new(0.0, 0.0), |p| Point::new(p.x, p.y));
            let geometry = &self.world.geometry;
            let text = match self.scoring {
                ScoringMode::Mapping => Some(course_map(geometry, start, &targets, false)),
                ScoringMode::Planning => Some(course_map(geometry, start, &targets, true)),
                mode => ground_truth_map(geometry, &targets, mode),
            };
            text.map(|text| (name, text))
        });
    }

    /// This running step's scores, by the mode's rules.
    pub(super) fn update_scores(&mut self) {
        match self.scoring {
            ScoringMode::Competitive | ScoringMode::Mapping | ScoringMode::Planning => {
                self.update_competitive_scores()
            }
            _ => self.update_other_scores(),
        }
    }

    /// Build the path graph and the distance field of every start position now, instead of
    /// lazily at the first step that needs D (a real-time server should call this before
    /// running, so that the first return does not stall a cycle).
    pub fn prepare_path_distances(&mut self) {
        for slot in 0..self.path_fields.len() {
            let _ = self.path_field(slot);
        }
    }

    /// Slot `slot`'s distance field, built at the first use.
    fn path_field(&mut self, slot: usize) -> Option<(&PathGraph, &PathField)> {
        let graph = self
            .path_graph
            .get_or_insert_with(|| PathGraph::build(&self.world.geometry));
        let start = self.grid.positions.get(slot)?;
        let start = Point::new(start.x, start.y);
        let field = self
            .path_fields
            .get_mut(slot)?
            .get_or_insert_with(|| graph.field_from(start));
        Some((graph, field))
    }

    /// D of spec §7.2 from slot `slot`'s start to `query`.
    fn path_distance(&mut self, slot: usize, query: Point) -> f64 {
        match self.path_field(slot) {
            Some((graph, field)) => graph.distance(field, query),
            None => f64::MAX,
        }
    }

    /// f of spec §7.2: the path distance from the start now, in percent of D at arrival.
    fn path_ratio(&mut self, slot: usize) -> i64 {
        let Some((pos, d_arrival)) = self.slots[slot].as_ref().map(|r| (r.pos, r.d_arrival)) else {
            return 0;
        };
        let current = self.path_distance(slot, pos) as f32 as f64;
        let ratio = (100.0 * current / d_arrival).floor();
        if ratio.is_finite() && ratio >= 0.0 && ratio <= u32::MAX as f64 {
            ratio as i64
        } else {
            0
        }
    }

    /// The first target whose area holds the whole disc centred at `p`.
    pub(super) fn on_target_lowest(&self, p: Point) -> Option<usize> {
        self.lab
            .targets
            .iter()
            .position(|t| p.dist(Point::new(t.x, t.y)) <= t.radius - ROBOT_RADIUS)
    }

    /// The competitive score function (modes 0, 2 and 3; spec §7.1).
    fn update_competitive_scores(&mut self) {
        let t = self.time;
        let sim_time = self.params.sim_time;
        let wall_penalty = self.params.collision_wall_penalty as i64;
        let robot_penalty = self.params.collision_robot_penalty as i64;
        for slot in 0..self.slots.len() {
            let Some(robot) = self.slots[slot].as_mut() else {
                continue;
            };
            if matches!(robot.state, RobotState::Finished | RobotState::Removed) {
                continue;
            }
            robot.penalty += robot.collision_edge(wall_penalty, robot_penalty);
            let state = robot.state;
            let pos = robot.pos;
            let on_target = self.on_target_lowest(pos);
            match state {
                RobotState::Running => self.score_running(slot, t, on_target),
                RobotState::Returning => self.score_returning(slot, t, sim_time, on_target),
                _ => {}
            }
        }
    }

    /// The score of modes 1 and 4–7 (spec §7.3; our reading in the module docs of
    /// [`crate::sim`]).
    fn update_other_scores(&mut self) {
        let wall_penalty = self.params.collision_wall_penalty as i64;
        let robot_penalty = self.params.collision_robot_penalty as i64;
        let mode = self.scoring;
        for slot in 0..self.slots.len() {
            let Some(robot) = self.slots[slot].as_mut() else {
                continue;
            };
            if matches!(robot.state, RobotState::Finished | RobotState::Removed) {
                continue;
            }
            let collision_cost = robot.collision_edge(wall_penalty, robot_penalty);
            match mode {
                ScoringMode::Control => {
                    robot.penalty -= collision_cost;
                    follow_loop(robot, self.control_loops.get(slot));
                }
                ScoringMode::LineControl { diagonal } => {
                    follow_line(robot, &self.line_path, diagonal);
                }
                ScoringMode::LineMapping { .. } => {
                    robot.penalty -= collision_cost;
                    keep_clear(robot, &self.world.geometry);
                }
                _ => {}
            }
            robot.score = robot.penalty;
            if mode == ScoringMode::Control && robot.leds.end {
                // EndLed leaves the penalties alone: the loop points are dropped
                // (traces/08-c1-control).
                robot.score = robot.penalty - 10 * i64::try_from(robot.loop_entered).unwrap_or(0);
            }
        }
    }

    /// A RUNNING robot's score: EndLed (arrival) or ReturningLed (the return begins, P − 100)
    /// on a target with every target visited fixes D there and scores P + f; otherwise
    /// VisitingLed visits.
    fn score_running(&mut self, slot: usize, t: u32, on_target: Option<usize>) {
        let Some(robot) = self.slots[slot].as_mut() else {
            return;
        };
        robot.score = robot.penalty;
        let all = robot.all_visited();
        if robot.leds.end && on_target.is_some() && all {
            let pos = robot.pos;
            let d = self.path_distance(slot, pos);
            let f = {
                let Some(robot) = self.slots[slot].as_mut() else {
                    return;
                };
                robot.d_arrival = d;
                robot.arrival_time = t;
                robot.returning_time = 0;
                self.path_ratio(slot)
            };
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        } else if robot.leds.returning && on_target.is_some() && all {
            let pos = robot.pos;
            let d = self.path_distance(slot, pos);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.d_arrival = d;
                robot.return_start = t;
                robot.returning_time = 0;
                robot.penalty -= 100;
            }
            let f = self.path_ratio(slot);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        } else if robot.leds.visiting {
            visit(robot, on_target);
            robot.score = 100 + robot.penalty;
        }
        if let Some(robot) = self.slots[slot].as_mut()
            && !robot.visited.iter().any(|&v| v)
        {
            robot.arrival_time = t;
        }
    }

    /// A RETURNING robot's score P + f, with 15 more at SimTime without EndLed; ReturningLed
    /// received again on a target with every target visited restarts the return there.
    fn score_returning(&mut self, slot: usize, t: u32, sim_time: u32, on_target: Option<usize>) {
        let Some(robot) = self.slots[slot].as_mut() else {
            return;
        };
        if t == sim_time && !robot.leds.end {
            robot.penalty += 15;
        }
        robot.returning_time = t.saturating_sub(robot.return_start);
        let f = self.path_ratio(slot);
        let Some(robot) = self.slots[slot].as_mut() else {
            return;
        };
        robot.score = robot.penalty + f;
        let all = robot.all_visited();
        if robot.leds.returning && robot.returning_led_received && on_target.is_some() && all {
            let pos = robot.pos;
            let d = self.path_distance(slot, pos);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.d_arrival = d;
                robot.return_start = t;
                robot.returning_time = 0;
            }
            let f = self.path_ratio(slot);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        } else if robot.leds.visiting {
            visit(robot, on_target);
            let f = self.path_ratio(slot);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        }
    }
}
