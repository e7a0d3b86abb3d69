//! One search on the latest window: A* from the start cell to a point goal (the first goal cell
//! closed), or Dijkstra to the cheapest frontier or sweep candidate (each goal cell met is
//! scored: path, turn, pocket, outside the lab; the search stops once no open cell can beat the
//! best). The heap pops in a total order (f, then index), so a search is deterministic.

use std::cmp::Reverse;

use super::covered::Covered;
use super::window::{Window, window};
use super::{PlanGoal, PlanTuning, Planner};
use crate::agent::map::{Cell, OccupancyMap};
use crate::agent::percept::wrap_angle;
use crate::agent::sweep::Sweep;

/// An open-list entry: the f cost and the cell index packed so that plain integer order is
/// (f by `f32::total_cmp`, then index); `Reverse` makes the max-heap pop the smallest first,
/// ties to the lower index, for determinism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct Open(Reverse<u64>);

impl Open {
    fn new(f: f32, index: u32) -> Open {
        // The usual total-order transform of the float's bits: negatives flipped, positives
        // above them.
        let bits = f.to_bits();
        let key = if bits >> 31 == 1 {
            !bits
        } else {
            bits | 0x8000_0000
        };
        Open(Reverse((u64::from(key) << 32) | u64::from(index)))
    }

    fn index(self) -> u32 {
        self.0.0 as u32
    }
}

/// The parent of a cell no path has reached.
pub(super) const NO_PARENT: u32 = u32::MAX;

/// The stretch (units) of a path whose direction counts as where it leaves the robot.
const FIRST_UNIT: f64 = 1.0;

/// Neighbour offsets with their step lengths (cells).
pub(super) const NEIGHBOURS: [(i32, i32, f32); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f32::consts::SQRT_2),
    (1, -1, std::f32::consts::SQRT_2),
    (-1, 1, std::f32::consts::SQRT_2),
    (-1, -1, std::f32::consts::SQRT_2),
];

/// How a frontier or sweep candidate is scored: its path cost plus `turn_cost` per radian its
/// path's first unit turns from `heading`, plus `pocket_cost` when it leads nowhere, plus
/// `outside_cost` when it lies outside every lab size; steps are shaped by `away`.
struct Scoring {
    heading: f64,
    turn_cost: f32,
    min_unknown: usize,
    covered: Option<Covered>,
    outside_cost: f32,
    pocket_cost: f32,
    /// Candidates are scored (else the first goal cell closed is the goal).
    scored: bool,
    /// Step costs are shaped by the potential −away·|c| (c in cells from the origin), so a path
    /// costs its length less `away` times how far out it got. A step is at least as long as it
    /// moves out, so with away ≤ 1 no step costs less than nothing: the search stays a
    /// Dijkstra, and the first frontier it closes is still the best.
    away: f32,
    /// Squared radius (cells) of the first unit round the start.
    branch_radius2: i32,
}

impl Scoring {
    fn new(goal: PlanGoal, t: &PlanTuning, map: &OccupancyMap) -> Scoring {
        let outside_cost = t.frontier_outside_cost.max(0.0) as f32;
        let (heading, turn_cost, min_unknown, covered) = match goal {
            PlanGoal::Frontier {
                heading,
                skip_pockets,
                covered,
                ..
            } => (
                heading.unwrap_or(0.0),
                heading.map_or(0.0, |_| t.frontier_turn_cost.max(0.0) as f32),
                if skip_pockets {
                    t.frontier_min_unknown
                } else {
                    0
                },
                covered.filter(|_| !t.lab_sizes.is_empty() && outside_cost > 0.0),
            ),
            PlanGoal::Sweep { heading, .. } => (
                heading.unwrap_or(0.0),
                heading.map_or(0.0, |_| t.frontier_turn_cost.max(0.0) as f32),
                0,
                None,
            ),
            PlanGoal::Point { .. } => (0.0, 0.0, 0, None),
        };
        let pocket_cost = t.frontier_pocket_cost.max(0.0) as f32;
        let scored = matches!(goal, PlanGoal::Frontier { .. } | PlanGoal::Sweep { .. })
            && (turn_cost > 0.0 || (min_unknown > 0 && pocket_cost > 0.0) || covered.is_some());
        let away = match goal {
            PlanGoal::Frontier { .. } => t.frontier_away_weight.clamp(0.0, 1.0) as f32,
            PlanGoal::Sweep { .. } => -(t.sweep_inward_weight.clamp(0.0, 1.0) as f32),
            PlanGoal::Point { .. } => 0.0,
        };
        Scoring {
            heading,
            turn_cost,
            min_unknown,
            covered,
            outside_cost,
            pocket_cost,
            scored,
            away,
            branch_radius2: (FIRST_UNIT / map.cell_size()).powi(2) as i32,
        }
    }
}

/// What one search is after, fixed before its first pop.
struct Query<'a> {
    map: &'a OccupancyMap,
    t: &'a PlanTuning,
    goal: PlanGoal,
    sweep: Option<&'a Sweep>,
    start: (f64, f64),
    start_cell: Cell,
    goal_cell: Option<Cell>,
    /// The unit vector from the start cell to a point goal's cell: ties (many 8-connected paths
    /// are equally short) go to cells nearer that line, so the path does not run all its
    /// diagonal steps first.
    line: Option<(f32, f32)>,
    window: Window,
    /// Gaps narrower than this many cells are closed (0: none).
    gap_cells: i32,
    /// A neighbour at least this costly may be a narrow gap.
    weak_factor: f32,
    score: Scoring,
}

/// The cell of a point goal.
fn goal_cell(map: &OccupancyMap, goal: PlanGoal) -> Option<Cell> {
    match goal {
        PlanGoal::Point { x, y } => Some(map.cell_of(x, y)),
        PlanGoal::Frontier { .. } | PlanGoal::Sweep { .. } => None,
    }
}

/// Squared distance from a cell's centre to a point.
fn distance2(map: &OccupancyMap, c: Cell, (x, y): (f64, f64)) -> f64 {
    let (cx, cy) = map.centre(c);
    (cx - x) * (cx - x) + (cy - y) * (cy - y)
}

/// A cell's distance from the frame's origin (cells).
fn reach(c: Cell) -> f32 {
    (c.0 as f32).hypot(c.1 as f32)
}

impl<'a> Query<'a> {
    fn new(
        map: &'a OccupancyMap,
        t: &'a PlanTuning,
        goal: PlanGoal,
        sweep: Option<&'a Sweep>,
        start: (f64, f64),
        window: Window,
        gap_cells: i32,
    ) -> Query<'a> {
        let start_cell = map.cell_of(start.0, start.1);
        let goal_cell = goal_cell(map, goal);
        let line = goal_cell.map(|g| {
            let (dx, dy) = ((g.0 - start_cell.0) as f32, (g.1 - start_cell.1) as f32);
            let length = dx.hypot(dy).max(1.0);
            (dx / length, dy / length)
        });
        Query {
            map,
            t,
            goal,
            sweep,
            start,
            start_cell,
            goal_cell,
            line,
            window,
            gap_cells,
            weak_factor: t.weak_weight.min(t.hard_weight) as f32,
            score: Scoring::new(goal, t, map),
        }
    }

    /// The octile distance to a point goal (cells) plus the tie-break towards the line; 0 for
    /// the other goals.
    fn heuristic(&self, c: Cell) -> f32 {
        match (self.goal_cell, self.line) {
            (Some(g), Some((ux, uy))) => {
                let (dx, dy) = ((c.0 - g.0).abs() as f32, (c.1 - g.1).abs() as f32);
                let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
                let (ox, oy) = (
                    (c.0 - self.start_cell.0) as f32,
                    (c.1 - self.start_cell.1) as f32,
                );
                let off_line = (ox * uy - oy * ux).abs();
                (hi + (std::f32::consts::SQRT_2 - 1.0) * lo) + 0.01 * off_line
            }
            _ => 0.0,
        }
    }

    /// A cell with this cost factor may be a goal: any for a point, far enough from obstacles
    /// for the robot's centre for a frontier or sweep candidate.
    fn roomy(&self, factor: f32) -> bool {
        match self.goal {
            PlanGoal::Point { .. } => true,
            PlanGoal::Frontier { .. } | PlanGoal::Sweep { .. } => {
                f64::from(factor) <= self.t.frontier_max_factor
            }
        }
    }

    /// The goal test: the point's cell or within `goal_tolerance` of it; an unobserved cell far
    /// enough away next to observed free space; a sweep candidate inside the lab.
    fn is_goal(&self, c: Cell) -> bool {
        let (map, t) = (self.map, self.t);
        match self.goal {
            PlanGoal::Point { x, y } => {
                Some(c) == self.goal_cell || distance2(map, c, (x, y)) <= t.goal_tolerance.powi(2)
            }
            PlanGoal::Frontier { min_distance, .. } => {
                !map.observed(c)
                    && distance2(map, c, self.start) >= min_distance * min_distance.abs()
                    && NEIGHBOURS.iter().any(|&(dx, dy, _)| {
                        let n = (c.0 + dx, c.1 + dy);
                        map.observed(n) && !map.occupied(n)
                    })
            }
            PlanGoal::Sweep { covered, .. } => {
                let (x, y) = map.centre(c);
                self.sweep.is_some_and(|s| s.is_candidate(x, y))
                    && covered.is_none_or(|b| b.admits(x, y, &t.lab_sizes, t.lab_size_slack))
            }
        }
    }
}

/// The goal cells a scored search has met: the cheapest with its cost, and the first that leads
/// nowhere (for when none leads anywhere).
struct Candidates {
    best: (f32, Option<usize>),
    pocket: Option<usize>,
}

/// Where a search ended: the goal cell found, and the closed cell nearest a point goal (not
/// within `hard_clearance` of an obstacle), the start when none.
struct Outcome {
    found: Option<usize>,
    nearest: usize,
}

impl Planner {
    /// One search (see [`Planner::plan`]) with gaps narrower than `gap_cells` closed.
    pub(super) fn search(
        &mut self,
        map: &OccupancyMap,
        start: (f64, f64),
        goal: PlanGoal,
        t: &PlanTuning,
        gap_cells: i32,
        sweep: Option<&Sweep>,
    ) -> Option<Vec<(f64, f64)>> {
        self.gap_closed = false;
        self.goal_reached = false;
        let start_cell = map.cell_of(start.0, start.1);
        let window = window(map, start_cell, goal_cell(map, goal), t.window_margin)?;
        self.window = Some(window);
        let start_index = window.index(start_cell)?;
        self.prepare(map, &window, t);
        self.flood.reset();
        let q = Query::new(map, t, goal, sweep, start, window, gap_cells);
        self.g[start_index] = 0.0;
        self.open
            .push(Open::new(q.heuristic(start_cell), start_index as u32));
        if q.score.turn_cost > 0.0 {
            self.branch.clear();
            self.branch.resize(window.len(), f32::NAN);
        }
        let outcome = self.run(&q, start_index);
        self.goal_reached = outcome.found.is_some();
        let fallback =
            (t.nearest_fallback && outcome.nearest != start_index).then_some(outcome.nearest);
        let at = outcome.found.or(fallback)?;
        self.path_to(map, &window, start_index, at)
    }

    /// Pop cells until a point goal's cell is closed, no open cell can beat the best candidate,
    /// or the window is exhausted.
    fn run(&mut self, q: &Query, start_index: usize) -> Outcome {
        let mut found = None;
        let mut candidates = Candidates {
            best: (f32::INFINITY, None),
            pocket: None,
        };
        // The reached cell nearest a point goal, for when the goal itself cannot be reached
        // (robots parked on the target, painted as obstacles): a path there still gets close.
        let mut nearest = (start_index, f32::INFINITY);
        while let Some(entry) = self.open.pop() {
            let index = entry.index();
            let i = index as usize;
            if self.closed[i] {
                continue;
            }
            self.closed[i] = true;
            let c = q.window.cell(i);
            if q.goal_cell.is_some() && self.factor[i] < q.t.hard_weight as f32 {
                let h = q.heuristic(c);
                if h < nearest.1 {
                    nearest = (i, h);
                }
            }
            let roomy = q.roomy(self.factor[i]);
            if q.score.scored && self.g[i] >= candidates.best.0 {
                break;
            }
            if roomy && q.is_goal(c) {
                if !q.score.scored {
                    found = Some(i);
                    break;
                }
                self.score_candidate(q, i, c, &mut candidates);
                continue;
            }
            self.expand(q, index, c);
        }
        Outcome {
            found: found.or(candidates.best.1).or(candidates.pocket),
            nearest: nearest.0,
        }
    }

    /// Score the goal cell `i` (at `c`) of a frontier or sweep search and keep it if it is the
    /// cheapest so far.
    fn score_candidate(&mut self, q: &Query, i: usize, c: Cell, candidates: &mut Candidates) {
        let s = &q.score;
        let mut total = self.g[i];
        if s.turn_cost > 0.0 {
            let turn = wrap_angle(f64::from(self.branch[i]) - s.heading).abs() as f32;
            total += s.turn_cost * if turn.is_nan() { 0.0 } else { turn };
        }
        if !self.flood.leads_somewhere(q.map, c, s.min_unknown) {
            candidates.pocket = candidates.pocket.or(Some(i));
            total += s.pocket_cost;
        }
        if let Some(covered) = s.covered {
            let (x, y) = q.map.centre(c);
            if !covered.admits(x, y, &q.t.lab_sizes, q.t.lab_size_slack) {
                total += s.outside_cost;
            }
        }
        if total < candidates.best.0 {
            candidates.best = (total, Some(i));
        }
    }

    /// Relax the neighbours of the closed cell `index` (at `c`): no solid cell, no narrow gap
    /// (noted in `gap_closed`), no diagonal cutting a solid corner.
    fn expand(&mut self, q: &Query, index: u32, c: Cell) {
        let i = index as usize;
        let g_here = self.g[i];
        let factor_here = self.factor[i];
        let away = q.score.away;
        let reach_here = if away != 0.0 { reach(c) } else { 0.0 };
        let (w, h) = (q.window.width, q.window.height);
        let (x, y) = (c.0 - q.window.lo.0, c.1 - q.window.lo.1);
        for &(dx, dy, step) in &NEIGHBOURS {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w || ny >= h {
                continue;
            }
            let j = (ny * w + nx) as usize;
            let factor_there = self.factor[j];
            if self.closed[j] || factor_there.is_infinite() {
                continue;
            }
            let n = (c.0 + dx, c.1 + dy);
            if factor_there >= q.weak_factor && narrow_gap(q.map, n, q.gap_cells) {
                self.gap_closed = true;
                continue;
            }
            // A diagonal step may not cut the corner of a solid obstacle (the only cells
            // with an infinite factor; both corners lie in the window with c and n).
            if dx != 0
                && dy != 0
                && (self.factor[(y * w + nx) as usize].is_infinite()
                    || self.factor[(ny * w + x) as usize].is_infinite())
            {
                continue;
            }
            let mut g_new = g_here + step * 0.5 * (factor_here + factor_there);
            if away != 0.0 {
                g_new -= away * (reach(n) - reach_here);
            }
            if g_new < self.g[j] {
                self.g[j] = g_new;
                self.parent[j] = index;
                if q.score.turn_cost > 0.0 {
                    self.branch[j] = self.branch_towards(q, i, n);
                }
                self.open.push(Open::new(g_new + q.heuristic(n), j as u32));
            }
        }
    }

    /// The direction (radians) in which the path to `n` through cell `i` leaves the robot's
    /// first unit: inherited from `i`, or the direction to `n` once it lies beyond; NaN within.
    fn branch_towards(&self, q: &Query, i: usize, n: Cell) -> f32 {
        if !self.branch[i].is_nan() {
            return self.branch[i];
        }
        let (ox, oy) = (n.0 - q.start_cell.0, n.1 - q.start_cell.1);
        if ox * ox + oy * oy >= q.score.branch_radius2 {
            (oy as f32).atan2(ox as f32)
        } else {
            f32::NAN
        }
    }

    /// The path from the start to cell `at` through the parents (start excluded), `None` when a
    /// cell on the way has none.
    fn path_to(
        &self,
        map: &OccupancyMap,
        window: &Window,
        start_index: usize,
        mut at: usize,
    ) -> Option<Vec<(f64, f64)>> {
        let mut path = Vec::new();
        while at != start_index {
            path.push(map.centre(window.cell(at)));
            let parent = self.parent[at];
            if parent == NO_PARENT {
                return None;
            }
            at = parent as usize;
        }
        path.reverse();
        Some(path)
    }
}

/// A cell in a gap too narrow for the robot: not solid itself, solid cells within `reach`
/// cells on both sides of it, along a row, a column or a diagonal.
fn narrow_gap(map: &OccupancyMap, c: Cell, reach: i32) -> bool {
    let t = map.tuning();
    if reach <= 0 || map.evidence(c) >= t.solid_at {
        return false;
    }
    let solid_within = |dx: i32, dy: i32| {
        (1..=reach).any(|k| map.evidence((c.0 + k * dx, c.1 + k * dy)) >= t.solid_at)
    };
    [(1, 0), (0, 1), (1, 1), (1, -1)]
        .iter()
        .any(|&(dx, dy)| solid_within(dx, dy) && solid_within(-dx, -dy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BinaryHeap;

    #[test]
    fn open_entries_pop_in_total_order_of_f_then_index() {
        let mut heap = BinaryHeap::new();
        for (f, i) in [
            (2.5f32, 7),
            (0.0, 3),
            (2.5, 1),
            (-1.0, 9),
            (f32::INFINITY, 0),
            (1e-3, 4),
        ] {
            heap.push(Open::new(f, i));
        }
        let order: Vec<u32> = std::iter::from_fn(|| heap.pop()).map(Open::index).collect();
        assert_eq!(order, vec![9, 3, 4, 1, 7, 0]);
    }
}
