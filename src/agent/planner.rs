//! Path planning on the occupancy map: A* (8-connected) to a point, or Dijkstra to the nearest
//! frontier (an unobserved cell next to observed free space) for exploring.
//!
//! Unknown cells count as free (optimistic), so a path through unexplored space is a straight
//! line that the map bends as walls appear. Obstacles are inflated by the robot's radius through a
//! clearance cost: cells too close to an obstacle for the robot's disc are very expensive rather
//! than forbidden, so a robot that starts or drifts close to a wall can still leave it. The search
//! runs on a window around the observed part of the map, which keeps its cost bounded by the lab's
//! size, not the grid's.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::map::{Cell, OccupancyMap};
use super::sweep::Sweep;

/// What the search looks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanGoal {
    /// A point (agent frame); reaching within `goal_tolerance` of it is enough.
    Point { x: f64, y: f64 },
    /// The nearest frontier cell at least `min_distance` away from the start. With the robot's
    /// `heading` (agent frame, radians), a frontier costs `PlanTuning::frontier_turn_cost` more
    /// per radian the path's first unit turns away from it: the nearest frontier in time, not
    /// in distance, which also keeps a robot that turned towards one frontier from flipping to
    /// another about as near behind it. Frontiers farther from the frame's origin (where the
    /// robot started) cost less (`PlanTuning::frontier_away_weight`).
    ///
    /// With `skip_pockets`, a frontier that leads nowhere (`PlanTuning::frontier_min_unknown`)
    /// costs `PlanTuning::frontier_pocket_cost` more: for a robot whose beacon sensor reports,
    /// on the bet that a beacon in a small walled-in pocket would have shown from its mouth.
    /// The bet loses when walls above the beacon hide the pocket from everywhere the robot has
    /// been (a small room entered through a side gap); on balance it wins about a point
    /// (generated sets gen1 / gen3: 97.7 / 96.2 % without it). Without the beacon, the target
    /// can be anywhere, pockets included.
    ///
    /// With `covered` (the ground the robot's centre has covered), a frontier cell that no lab
    /// of `PlanTuning::lab_sizes` can hold together with that ground lies outside the lab and
    /// costs `PlanTuning::frontier_outside_cost` more (see [`Covered::admits`]).
    Frontier {
        min_distance: f64,
        heading: Option<f64>,
        skip_pockets: bool,
        covered: Option<Covered>,
    },
    /// The nearest cell where a home area could be centred ([`Sweep::is_candidate`]; only
    /// [`Planner::plan_sweep`] knows the candidates). With `heading`, turning costs as for a
    /// frontier; with `covered`, cells no lab of `PlanTuning::lab_sizes` holds are no goal.
    Sweep {
        heading: Option<f64>,
        covered: Option<Covered>,
    },
}

/// The robot's radius (units): its centre stays this far inside the lab's border wall.
const ROBOT_RADIUS: f64 = 0.5;

/// The box round every position the robot's centre has had (agent frame, whose axes are the
/// lab's: the compass fixes them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covered {
    pub min_x: f64,
    pub max_x: f64,
    pub min_y: f64,
    pub max_y: f64,
}

impl Covered {
    pub fn at(x: f64, y: f64) -> Covered {
        Covered {
            min_x: x,
            max_x: x,
            min_y: y,
            max_y: y,
        }
    }

    pub fn include(&mut self, x: f64, y: f64) {
        self.min_x = self.min_x.min(x);
        self.max_x = self.max_x.max(x);
        self.min_y = self.min_y.min(y);
        self.max_y = self.max_y.max(y);
    }

    /// Whether a lab of one of `sizes` (width along x, height along y; `slack` more each way)
    /// can hold the covered ground, the robot's radius round it, and the point (x, y). Always
    /// when the list is empty, and when no size holds even the covered ground (the lab is
    /// larger than any size given, or dead reckoning has drifted that far).
    pub fn admits(&self, x: f64, y: f64, sizes: &[(f64, f64)], slack: f64) -> bool {
        let r = ROBOT_RADIUS;
        let (own_x, own_y) = (
            self.max_x - self.min_x + 2.0 * r,
            self.max_y - self.min_y + 2.0 * r,
        );
        let (span_x, span_y) = (
            x.max(self.max_x + r) - x.min(self.min_x - r),
            y.max(self.max_y + r) - y.min(self.min_y - r),
        );
        let fits = |w: f64, h: f64, sx: f64, sy: f64| sx <= w + slack && sy <= h + slack;
        sizes.iter().all(|&(w, h)| !fits(w, h, own_x, own_y))
            || sizes.iter().any(|&(w, h)| fits(w, h, span_x, span_y))
    }
}

/// How paths are costed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanTuning {
    /// A cell closer than this to an obstacle cell cannot hold the robot's centre (units).
    pub hard_clearance: f64,
    /// Cells closer than this to an obstacle cost more, the closer the more.
    pub soft_clearance: f64,
    /// Cost factor of a cell at `hard_clearance` from an obstacle (1 = no extra cost).
    pub soft_weight: f64,
    /// Cost factor of a cell inside `hard_clearance`.
    pub hard_weight: f64,
    /// Cost factor of a weak (not solid, see `MapTuning::solid_at`) obstacle cell (half of it within `hard_clearance` of one).
    pub weak_weight: f64,
    /// A cell that is not solid but has solid cells within this distance (units) on both sides,
    /// along a row, a column or a diagonal, is a gap narrower than the robot (diameter 1): it
    /// is crossed only when no other way leads to the goal (0 = off). Measured: variants of the
    /// competition labs (`ciberrato variants --count 8 --seed 2`, `SEEDS=8`) 99.9 → 100 %,
    /// a robot no longer probing a long wall spot by spot towards a beacon seen over it;
    /// generated sets unchanged (98.40 → 98.42 % over five sets).
    pub gap_reach: f64,
    /// A point goal counts as reached within this distance.
    pub goal_tolerance: f64,
    /// Frontier search with a heading: extra cost (cells) per radian between the heading and
    /// the direction in which the path leaves the robot's first unit (0 = nearest frontier).
    pub frontier_turn_cost: f64,
    /// A frontier cell leads somewhere only if at least this many unknown cells can be reached
    /// from it through unknown cells that touch no solid obstacle; smaller pockets (the strip
    /// the IR cones missed along a wall, a corner) are goals only when no frontier leads
    /// anywhere (0 = every frontier leads somewhere).
    pub frontier_min_unknown: usize,
    /// Extra cost (cells) of a frontier that leads nowhere (infinite: only when none leads
    /// anywhere).
    pub frontier_pocket_cost: f64,
    /// A frontier costs this much less per cell it lies farther from the origin of the agent's
    /// frame (the robot's start pose) than the robot does: the search spreads outwards and
    /// leaves the corners left behind near the start for later, on the bet that the beacon
    /// lies far from the start, as lab designers put it. 0 = nearest frontier; at most 1, so
    /// that no step costs less than nothing. Measured, 0 → 1: generated sets gen1–gen5, mean
    /// over the five, 98.70 → 99.04 % (`measure_agent SEEDS=8`, 20000 runs) and 98.68 →
    /// 99.04 % (`eval --seeds 4`), medians 8 % faster; 0.3 / 0.6 / 0.8 gave 98.90 / 98.98 /
    /// 99.04 %.
    pub frontier_away_weight: f64,
    /// A sweep candidate costs this much more per cell it lies farther from the origin of the
    /// agent's frame (the start) than the robot does: the search spirals out from the start
    /// instead of leaving near places behind (0 = nearest candidate; at most 1).
    pub sweep_inward_weight: f64,
    /// A frontier cell is a goal only if its cost factor is at most this: far enough from
    /// obstacles for the robot's centre (not just behind a gap in a half-painted wall). The
    /// default, `soft_weight`, admits any cell outside the hard clearance: 1.5 (only roomy
    /// cells) left no goal in narrow corridors, and robots turned back from them.
    pub frontier_max_factor: f64,
    /// The sizes the lab may have (width along x, height along y), for telling frontier cells
    /// outside the lab (`Covered::admits`): the border wall is seen from afar mostly, the IR
    /// noise leaves gaps in its painting, and the unknown beyond it looks like a way on. The
    /// outward pull (`frontier_away_weight`) makes those cells the cheapest of all, and a robot
    /// toured the border, turning away at `plan_frontier_distance` from each such cell before
    /// it could see the wall there. Default: the classic sizes 28 × 14 and 17.5 × 17.5 (spec
    /// §0); empty: off. Measured on generated sets gen21–gen35 (28 × 14, 30000 runs): misses
    /// 263 → 243 (`measure_agent SEEDS=4`) and 278 → 246 (`eval --seeds 4`); 229 with 28 × 14
    /// alone, 217 with the true border known. On fresh sets gen36–gen50 (`SEEDS=8`, 60000 runs)
    /// 99.11 → 99.12 %: no gain measurable on labs never used for tuning.
    pub lab_sizes: Vec<(f64, f64)>,
    /// Added to each of `lab_sizes` (units), for dead reckoning's drift.
    pub lab_size_slack: f64,
    /// Extra cost (cells) of a frontier cell outside the lab (see `lab_sizes`): large, so such
    /// cells are goals only when no other frontier remains.
    pub frontier_outside_cost: f64,
    /// Cells of margin around the observed area, start and goal.
    pub window_margin: i32,
    /// An unreachable point goal gives the path to the reachable cell nearest it (not within
    /// `hard_clearance` of an obstacle) instead of no path.
    pub nearest_fallback: bool,
    /// The A* heuristic is multiplied by this (1 = shortest paths; more expands fewer cells but
    /// bends paths: it prefers the steps that shrink the heuristic fastest, all the diagonal
    /// ones first — measured worse, so 1).
    pub heuristic_weight: f64,
}

impl Default for PlanTuning {
    fn default() -> Self {
        PlanTuning {
            hard_clearance: 0.40,
            soft_clearance: 0.95,
            soft_weight: 4.0,
            hard_weight: 40.0,
            weak_weight: 30.0,
            gap_reach: 0.5,
            goal_tolerance: 0.5,
            frontier_max_factor: 4.0,
            frontier_turn_cost: 5.0,
            frontier_min_unknown: 320,
            frontier_pocket_cost: 150.0,
            frontier_away_weight: 1.0,
            sweep_inward_weight: 1.0,
            lab_sizes: vec![(28.0, 14.0), (17.5, 17.5)],
            lab_size_slack: 0.0,
            frontier_outside_cost: 1.0e6,
            window_margin: 6,
            heuristic_weight: 1.0,
            nearest_fallback: true,
        }
    }
}

/// An open-list entry: the f cost and the cell index packed so that plain integer order is
/// (f by `f32::total_cmp`, then index); `Reverse` makes the max-heap pop the smallest first,
/// ties to the lower index, for determinism.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Open(Reverse<u64>);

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

/// A planner with reusable scratch space.
#[derive(Debug, Clone, Default)]
pub struct Planner {
    /// Cost factor per window cell (copied from `field`).
    factor: Vec<f32>,
    /// Cost factor per grid cell, kept up to date with the map's change log.
    field: Vec<f32>,
    field_key: Option<FieldKey>,
    /// The map version `field` reflects.
    field_version: u64,
    /// How far (cells, per axis) the kernel reaches.
    reach: i32,
    g: Vec<f32>,
    parent: Vec<u32>,
    /// Per cell: the direction (radians) in which its path leaves the robot's first unit, NaN
    /// within that unit (frontier search with a heading only).
    branch: Vec<f32>,
    closed: Vec<bool>,
    open: BinaryHeap<Open>,
    /// Clearance cost offsets (see `prepare`).
    kernel: Vec<(i32, i32, f32, f32)>,
    /// The window of the latest search (its cost factors stay valid until the next one).
    window: Option<Window>,
    flood: Flood,
    /// The latest search kept out of a narrow gap at least once...
    gap_closed: bool,
    /// ...and reached its goal (not just the reachable cell nearest a point goal).
    goal_reached: bool,
}

const NO_PARENT: u32 = u32::MAX;

/// The stretch (units) of a path whose direction counts as where it leaves the robot.
const FIRST_UNIT: f64 = 1.0;

/// The rectangle of cells a search runs on.
#[derive(Debug, Clone, Copy)]
struct Window {
    lo: Cell,
    width: i32,
    height: i32,
}

impl Window {
    fn index(&self, (cx, cy): Cell) -> Option<usize> {
        let (x, y) = (cx - self.lo.0, cy - self.lo.1);
        ((0..self.width).contains(&x) && (0..self.height).contains(&y))
            .then(|| (y * self.width + x) as usize)
    }

    fn cell(&self, index: usize) -> Cell {
        let i = index as i32;
        (self.lo.0 + i % self.width, self.lo.1 + i / self.width)
    }

    fn len(&self) -> usize {
        (self.width * self.height) as usize
    }
}

impl Planner {
    pub fn new() -> Planner {
        Planner::default()
    }

    /// A path from `start` to the goal as cell centres (start excluded, goal cell last), or
    /// `None` when no cell of the window satisfies the goal. Gaps too narrow for the robot
    /// (`PlanTuning::gap_reach`) are closed unless only they lead to the goal: the map paints
    /// phantom obstacles into real doorways too.
    pub fn plan(
        &mut self,
        map: &OccupancyMap,
        start: (f64, f64),
        goal: PlanGoal,
        t: &PlanTuning,
    ) -> Option<Vec<(f64, f64)>> {
        self.plan_among(map, start, goal, t, None)
    }

    /// [`Planner::plan`] for a `PlanGoal::Sweep`: to the nearest candidate of `sweep` (refresh
    /// it first).
    pub fn plan_sweep(
        &mut self,
        map: &OccupancyMap,
        start: (f64, f64),
        goal: PlanGoal,
        t: &PlanTuning,
        sweep: &Sweep,
    ) -> Option<Vec<(f64, f64)>> {
        self.plan_among(map, start, goal, t, Some(sweep))
    }

    fn plan_among(
        &mut self,
        map: &OccupancyMap,
        start: (f64, f64),
        goal: PlanGoal,
        t: &PlanTuning,
        sweep: Option<&Sweep>,
    ) -> Option<Vec<(f64, f64)>> {
        let gap_cells = (t.gap_reach / map.cell_size()).round() as i32;
        let path = self.search(map, start, goal, t, gap_cells, sweep);
        // A search that closed no gap went exactly as one without the rule would.
        if self.goal_reached || !self.gap_closed {
            return path;
        }
        self.search(map, start, goal, t, 0, sweep)
    }

    fn search(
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
        let goal_cell = match goal {
            PlanGoal::Point { x, y } => Some(map.cell_of(x, y)),
            PlanGoal::Frontier { .. } | PlanGoal::Sweep { .. } => None,
        };
        let window = window(map, start_cell, goal_cell, t.window_margin)?;
        self.window = Some(window);
        let start_index = window.index(start_cell)?;
        self.prepare(map, &window, t);
        self.flood.reset();

        let weight = t.heuristic_weight.max(1.0) as f32;
        // Ties (many 8-connected paths are equally short) go to cells nearer the straight line
        // from start to goal, so the path does not run all its diagonal steps first.
        let line = goal_cell.map(|g| {
            let (dx, dy) = ((g.0 - start_cell.0) as f32, (g.1 - start_cell.1) as f32);
            let length = dx.hypot(dy).max(1.0);
            (dx / length, dy / length)
        });
        let heuristic = |c: Cell| -> f32 {
            match (goal_cell, line) {
                (Some(g), Some((ux, uy))) => {
                    let (dx, dy) = ((c.0 - g.0).abs() as f32, (c.1 - g.1).abs() as f32);
                    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
                    let (ox, oy) = ((c.0 - start_cell.0) as f32, (c.1 - start_cell.1) as f32);
                    let off_line = (ox * uy - oy * ux).abs();
                    weight * (hi + (std::f32::consts::SQRT_2 - 1.0) * lo) + 0.01 * off_line
                }
                _ => 0.0,
            }
        };
        let distance2 = |c: Cell, (x, y): (f64, f64)| {
            let (cx, cy) = map.centre(c);
            (cx - x) * (cx - x) + (cy - y) * (cy - y)
        };
        let is_goal = |c: Cell| match goal {
            PlanGoal::Point { x, y } => {
                Some(c) == goal_cell || distance2(c, (x, y)) <= t.goal_tolerance.powi(2)
            }
            PlanGoal::Frontier { min_distance, .. } => {
                !map.observed(c)
                    && distance2(c, start) >= min_distance * min_distance.abs()
                    && NEIGHBOURS.iter().any(|&(dx, dy, _)| {
                        let n = (c.0 + dx, c.1 + dy);
                        map.observed(n) && !map.occupied(n)
                    })
            }
            PlanGoal::Sweep { covered, .. } => {
                let (x, y) = map.centre(c);
                sweep.is_some_and(|s| s.is_candidate(x, y))
                    && covered.is_none_or(|b| b.admits(x, y, &t.lab_sizes, t.lab_size_slack))
            }
        };

        self.g[start_index] = 0.0;
        self.open
            .push(Open::new(heuristic(start_cell), start_index as u32));
        let mut found = None;
        // Frontier search: a frontier costs its path plus its turn (with a heading) plus
        // `frontier_pocket_cost` when it leads nowhere plus `frontier_outside_cost` when it lies
        // outside the lab; the best so far and its cost.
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
        if turn_cost > 0.0 {
            self.branch.clear();
            self.branch.resize(window.len(), f32::NAN);
        }
        let pocket_cost = t.frontier_pocket_cost.max(0.0) as f32;
        let weak_factor = t.weak_weight.min(t.hard_weight) as f32;
        let scored = matches!(goal, PlanGoal::Frontier { .. } | PlanGoal::Sweep { .. })
            && (turn_cost > 0.0 || (min_unknown > 0 && pocket_cost > 0.0) || covered.is_some());
        let mut best = (f32::INFINITY, None);
        // Frontier search: step costs shaped by the potential −away·|c| (c in cells from the
        // origin), so a path costs its length less `away` times how far out it got. A step is
        // at least as long as it moves out, so with away ≤ 1 no step costs less than nothing:
        // the search stays a Dijkstra, and the first frontier it closes is still the best.
        let away = match goal {
            PlanGoal::Frontier { .. } => t.frontier_away_weight.clamp(0.0, 1.0) as f32,
            PlanGoal::Sweep { .. } => -(t.sweep_inward_weight.clamp(0.0, 1.0) as f32),
            PlanGoal::Point { .. } => 0.0,
        };
        let reach = |c: Cell| (c.0 as f32).hypot(c.1 as f32);
        // The nearest frontier that leads nowhere, for when none leads anywhere.
        let mut pocket = None;
        let branch_radius2 = (FIRST_UNIT / map.cell_size()).powi(2) as i32;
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
            let c = window.cell(i);
            if goal_cell.is_some() && self.factor[i] < t.hard_weight as f32 {
                let h = heuristic(c);
                if h < nearest.1 {
                    nearest = (i, h);
                }
            }
            let roomy = match goal {
                PlanGoal::Point { .. } => true,
                PlanGoal::Frontier { .. } | PlanGoal::Sweep { .. } => {
                    f64::from(self.factor[i]) <= t.frontier_max_factor
                }
            };
            let g_here = self.g[i];
            if scored && g_here >= best.0 {
                break;
            }
            if roomy && is_goal(c) {
                if !scored {
                    found = Some(i);
                    break;
                }
                let mut total = g_here;
                if turn_cost > 0.0 {
                    let turn = crate::agent::percept::wrap_angle(
                        f64::from(self.branch[i]) - heading,
                    )
                    .abs() as f32;
                    total += turn_cost * if turn.is_nan() { 0.0 } else { turn };
                }
                if !self.flood.leads_somewhere(map, c, min_unknown) {
                    pocket = pocket.or(Some(i));
                    total += pocket_cost;
                }
                if let Some(covered) = covered {
                    let (x, y) = map.centre(c);
                    if !covered.admits(x, y, &t.lab_sizes, t.lab_size_slack) {
                        total += outside_cost;
                    }
                }
                if total < best.0 {
                    best = (total, Some(i));
                }
                continue;
            }
            let factor_here = self.factor[i];
            let reach_here = if away != 0.0 { reach(c) } else { 0.0 };
            let (w, h) = (window.width, window.height);
            let (x, y) = (c.0 - window.lo.0, c.1 - window.lo.1);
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
                if factor_there >= weak_factor && narrow_gap(map, (c.0 + dx, c.1 + dy), gap_cells) {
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
                    g_new -= away * (reach((c.0 + dx, c.1 + dy)) - reach_here);
                }
                if g_new < self.g[j] {
                    self.g[j] = g_new;
                    self.parent[j] = index;
                    if turn_cost > 0.0 {
                        let (ox, oy) = (c.0 + dx - start_cell.0, c.1 + dy - start_cell.1);
                        self.branch[j] = if self.branch[i].is_nan() {
                            if ox * ox + oy * oy >= branch_radius2 {
                                (oy as f32).atan2(ox as f32)
                            } else {
                                f32::NAN
                            }
                        } else {
                            self.branch[i]
                        };
                    }
                    self.open
                        .push(Open::new(g_new + heuristic((c.0 + dx, c.1 + dy)), j as u32));
                }
            }
        }
        let found = found.or(best.1).or(pocket);
        self.goal_reached = found.is_some();
        let fallback = (t.nearest_fallback && nearest.0 != start_index).then_some(nearest.0);
        let mut at = found.or(fallback)?;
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

    /// Whether a frontier cell leads somewhere (see `PlanTuning::frontier_min_unknown`).
    pub fn leads_somewhere(&mut self, map: &OccupancyMap, cell: Cell, limit: usize) -> bool {
        self.flood.reset();
        self.flood.leads_somewhere(map, cell, limit)
    }

    /// The cost factor of a cell in the latest search's window (1 = free, infinite = solid), for
    /// inspecting a plan.
    pub fn factor_at(&self, cell: Cell) -> Option<f32> {
        let index = self.window?.index(cell)?;
        self.factor.get(index).copied()
    }

    /// Straighten a path of the latest search into waypoints: from each anchor, the farthest path
    /// point among the next `max_scan` reachable in a straight line that passes no costlier cell
    /// than the stretch of path it replaces gives the direction; the waypoint is that point, or
    /// the point `max_leg` along the line to it when it is farther (short legs follow the path
    /// closely, the far point keeps them off the 8-connected staircase).
    pub fn simplify(
        &self,
        map: &OccupancyMap,
        start: (f64, f64),
        path: &[(f64, f64)],
        max_scan: usize,
        max_leg: f64,
    ) -> Vec<(f64, f64)> {
        if self.window.is_none() {
            return path.to_vec();
        }
        let factor_of = |c: Cell| self.factor_at(c).unwrap_or(f32::INFINITY);
        let factor_at = |(x, y): (f64, f64)| factor_of(map.cell_of(x, y));
        let straight_is_fine = |a: (f64, f64), b: (f64, f64), worst: f32| {
            map.cells_along(a, b).all(|c| factor_of(c) <= worst)
        };
        let max_leg = max_leg.max(map.cell_size());
        let mut waypoints = Vec::new();
        let mut anchor = start;
        let mut i = 0;
        while i < path.len() && waypoints.len() < 4 * path.len() {
            let mut worst = factor_at(anchor).max(1.0);
            let mut best = i;
            for (j, &p) in path.iter().enumerate().skip(i).take(max_scan.max(1)) {
                worst = worst.max(factor_at(p));
                if straight_is_fine(anchor, p, worst) {
                    best = j;
                } else if j > best + 4 {
                    break;
                }
            }
            let Some(&p) = path.get(best) else { break };
            let length = (p.0 - anchor.0).hypot(p.1 - anchor.1);
            if length > max_leg {
                let f = max_leg / length;
                anchor = (
                    anchor.0 + f * (p.0 - anchor.0),
                    anchor.1 + f * (p.1 - anchor.1),
                );
                waypoints.push(anchor);
            } else {
                waypoints.push(p);
                anchor = p;
                i = best + 1;
            }
        }
        waypoints
    }

    /// Reset the scratch arrays to the window and fill its cost factors from the field.
    fn prepare(&mut self, map: &OccupancyMap, window: &Window, t: &PlanTuning) {
        let n = window.len();
        self.open.clear();
        self.g.clear();
        self.g.resize(n, f32::INFINITY);
        self.parent.clear();
        self.parent.resize(n, NO_PARENT);
        self.closed.clear();
        self.closed.resize(n, false);
        self.update_field(map, t);
        self.factor.clear();
        self.factor.reserve(n);
        let (side, half) = (map.side(), map.side() / 2);
        for y in 0..window.height {
            let row = (window.lo.1 + y + half) * side + window.lo.0 + half;
            let row = row as usize;
            match self.field.get(row..row + window.width as usize) {
                Some(cells) => self.factor.extend_from_slice(cells),
                None => self
                    .factor
                    .resize(self.factor.len() + window.width as usize, 1.0),
            }
        }
    }

    /// Bring the cost field up to date with the map: from scratch for a new map or tuning,
    /// else only around the cells whose class changed since the field was computed.
    fn update_field(&mut self, map: &OccupancyMap, t: &PlanTuning) {
        let mt = map.tuning();
        let key = FieldKey {
            map: map.id(),
            side: map.side(),
            cell: map.cell_size(),
            occupied_at: mt.occupied_at,
            solid_at: mt.solid_at,
            clearance: [
                t.hard_clearance,
                t.soft_clearance,
                t.soft_weight,
                t.hard_weight,
                t.weak_weight,
            ],
        };
        let side = map.side();
        let same =
            self.field_key.as_ref() == Some(&key) && self.field.len() == (side * side) as usize;
        if !same {
            self.build_kernel(map, t);
            self.field.clear();
            self.field.resize((side * side) as usize, 1.0);
            self.field_key = Some(key);
            self.field_version = map.version();
            if let Some(bounds) = map.bounds() {
                self.recompute_around(map, t, bounds);
            }
            return;
        }
        if self.field_version == map.version() {
            return;
        }
        let dirty = map.changes_since(self.field_version).and_then(|changes| {
            let first = *changes.first()?;
            Some(changes.iter().fold((first, first), |(lo, hi), &c| {
                (
                    (lo.0.min(c.0), lo.1.min(c.1)),
                    (hi.0.max(c.0), hi.1.max(c.1)),
                )
            }))
        });
        self.field_version = map.version();
        // Without a log that reaches back, everything observed may have changed.
        if let Some(changed) = dirty.or(map.bounds()) {
            self.recompute_around(map, t, changed);
        }
    }

    /// Recompute the field wherever an obstacle on the cells `lo..=hi` reaches.
    fn recompute_around(&mut self, map: &OccupancyMap, t: &PlanTuning, (lo, hi): (Cell, Cell)) {
        let (grid_lo, grid_hi) = map.limits();
        let r = self.reach;
        let lo = ((lo.0 - r).max(grid_lo.0), (lo.1 - r).max(grid_lo.1));
        let hi = ((hi.0 + r).min(grid_hi.0), (hi.1 + r).min(grid_hi.1));
        if lo.0 <= hi.0 && lo.1 <= hi.1 {
            self.recompute(map, t, lo, hi);
        }
    }

    /// The clearance cost around one obstacle cell, by offset: (dx, dy, solid, weak).
    fn build_kernel(&mut self, map: &OccupancyMap, t: &PlanTuning) {
        let cell = map.cell_size();
        let reach = (t.soft_clearance / cell).ceil() as i32;
        let soft = t.soft_clearance.max(t.hard_clearance + 1e-6);
        let soft_span = soft - t.hard_clearance;
        self.kernel.clear();
        self.reach = 0;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let clearance = (f64::from(dx).hypot(f64::from(dy)) - 0.5).max(0.0) * cell;
                let (solid, weak) = if clearance < t.hard_clearance {
                    (t.hard_weight, 0.5 * t.weak_weight)
                } else if clearance < soft {
                    let f = 1.0 + (t.soft_weight - 1.0) * (soft - clearance) / soft_span;
                    (f, f)
                } else {
                    continue;
                };
                self.reach = self.reach.max(dx.abs()).max(dy.abs());
                self.kernel.push((dx, dy, solid as f32, weak as f32));
            }
        }
    }

    /// Recompute the field on the cells `lo..=hi` (inside the grid): each is the largest cost
    /// any obstacle cell puts on it (its own, or the clearance cost of one within reach), 1 if none.
    fn recompute(&mut self, map: &OccupancyMap, t: &PlanTuning, lo: Cell, hi: Cell) {
        let side = map.side();
        let half = side / 2;
        let (grid_lo, grid_hi) = map.limits();
        let (occupied_at, solid_at) = (map.tuning().occupied_at, map.tuning().solid_at);
        let evidence = map.evidence_slots();
        let slot = |(cx, cy): Cell| ((cy + half) * side + cx + half) as usize;
        for y in lo.1..=hi.1 {
            let (a, b) = (slot((lo.0, y)), slot((hi.0, y)));
            if let Some(row) = self.field.get_mut(a..=b) {
                row.fill(1.0);
            }
        }
        let r = self.reach;
        let (src_lo, src_hi) = (
            ((lo.0 - r).max(grid_lo.0), (lo.1 - r).max(grid_lo.1)),
            ((hi.0 + r).min(grid_hi.0), (hi.1 + r).min(grid_hi.1)),
        );
        let weak_own = t.weak_weight as f32;
        for y in src_lo.1..=src_hi.1 {
            for x in src_lo.0..=src_hi.0 {
                let value = evidence.get(slot((x, y))).copied().unwrap_or(0);
                if value < occupied_at {
                    continue;
                }
                let solid = value >= solid_at;
                if (lo.0..=hi.0).contains(&x)
                    && (lo.1..=hi.1).contains(&y)
                    && let Some(f) = self.field.get_mut(slot((x, y)))
                {
                    *f = f.max(if solid { f32::INFINITY } else { weak_own });
                }
                for &(dx, dy, solid_factor, weak_factor) in &self.kernel {
                    let (nx, ny) = (x + dx, y + dy);
                    if !(lo.0..=hi.0).contains(&nx) || !(lo.1..=hi.1).contains(&ny) {
                        continue;
                    }
                    let factor = if solid { solid_factor } else { weak_factor };
                    if let Some(f) = self.field.get_mut(slot((nx, ny)))
                        && *f < factor
                    {
                        *f = factor;
                    }
                }
            }
        }
    }
}

/// What the cost field was computed for.
#[derive(Debug, Clone, PartialEq)]
struct FieldKey {
    map: u64,
    side: i32,
    cell: f64,
    occupied_at: i8,
    solid_at: i8,
    clearance: [f64; 5],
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

/// Neighbour offsets with their step lengths (cells).
const NEIGHBOURS: [(i32, i32, f32); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f32::consts::SQRT_2),
    (1, -1, std::f32::consts::SQRT_2),
    (-1, 1, std::f32::consts::SQRT_2),
    (-1, -1, std::f32::consts::SQRT_2),
];

/// Scratch space of the frontier check: which unknown cells have been classified, per search.
#[derive(Debug, Clone, Default)]
struct Flood {
    /// Per map cell: the search generation that classified it, shifted left once, plus 1 when
    /// it leads somewhere.
    stamp: Vec<u32>,
    generation: u32,
    queue: Vec<(Cell, usize)>,
}

impl Flood {
    /// Start a new search: every earlier classification is forgotten.
    fn reset(&mut self) {
        self.generation = self.generation.wrapping_add(1);
    }

    /// Whether at least `limit` unknown cells are reachable from `frontier` through unknown
    /// cells that touch no solid obstacle (a bounded 4-connected flood fill; its verdict holds
    /// for every cell it visited, so each pocket is filled once per search, and `limit` must
    /// stay the same within one).
    fn leads_somewhere(&mut self, map: &OccupancyMap, frontier: Cell, limit: usize) -> bool {
        if limit == 0 {
            return true;
        }
        let Some(first) = map.slot(frontier) else {
            return false;
        };
        // Sized on first use (searches that never ask cost nothing); a wrapped generation
        // starts the stamps afresh.
        let n = (map.side() * map.side()) as usize;
        if self.stamp.len() != n || self.generation == 0 || self.generation > u32::MAX / 2 {
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.generation = 1;
        }
        let mark = self.generation << 1;
        if let Some(&stamp) = self.stamp.get(first)
            && stamp & !1 == mark
        {
            return stamp & 1 == 1;
        }
        let solid_at = map.tuning().solid_at;
        let passable = |c: Cell| {
            !map.observed(c)
                && NEIGHBOURS
                    .iter()
                    .all(|&(dx, dy, _)| map.evidence((c.0 + dx, c.1 + dy)) < solid_at)
        };
        self.queue.clear();
        self.queue.push((frontier, first));
        self.stamp[first] = mark;
        let mut next = 0;
        let mut open = false;
        'flood: while let Some(&(c, _)) = self.queue.get(next) {
            next += 1;
            for &(dx, dy, _) in NEIGHBOURS.iter().take(4) {
                let n = (c.0 + dx, c.1 + dy);
                let Some(k) = map.slot(n) else { continue };
                // A cell an earlier flood of this search found open: so is this one's region.
                if self.stamp[k] == mark | 1 {
                    open = true;
                    break 'flood;
                }
                if self.stamp[k] & !1 == mark || !passable(n) {
                    continue;
                }
                self.stamp[k] = mark;
                self.queue.push((n, k));
                if self.queue.len() >= limit {
                    open = true;
                    break 'flood;
                }
            }
        }
        if open {
            for &(_, k) in &self.queue {
                self.stamp[k] = mark | 1;
            }
        }
        open
    }
}

/// The observed area, the start and the goal, with a margin, clipped to the grid.
fn window(map: &OccupancyMap, start: Cell, goal: Option<Cell>, margin: i32) -> Option<Window> {
    let (grid_lo, grid_hi) = map.limits();
    let inside =
        |c: Cell| (grid_lo.0..=grid_hi.0).contains(&c.0) && (grid_lo.1..=grid_hi.1).contains(&c.1);
    if !inside(start) {
        return None;
    }
    let (mut lo, mut hi) = map.bounds().unwrap_or((start, start));
    for c in [Some(start), goal.filter(|&g| inside(g))]
        .into_iter()
        .flatten()
    {
        lo = (lo.0.min(c.0), lo.1.min(c.1));
        hi = (hi.0.max(c.0), hi.1.max(c.1));
    }
    let lo = (
        (lo.0 - margin).max(grid_lo.0),
        (lo.1 - margin).max(grid_lo.1),
    );
    let hi = (
        (hi.0 + margin).min(grid_hi.0),
        (hi.1 + margin).min(grid_hi.1),
    );
    Some(Window {
        lo,
        width: hi.0 - lo.0 + 1,
        height: hi.1 - lo.1 + 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::map::MapTuning;

    /// A map with 1-unit cells; `rows` top first, `#` obstacle, `w` weak obstacle, `.` observed
    /// free, ` ` unknown;
    /// row 0 of the list is the highest y. Cell (col, row-from-bottom).
    fn grid(rows: &[&str]) -> OccupancyMap {
        let mut m = OccupancyMap::new(MapTuning {
            cell: 1.0,
            half_extent: 16.0,
            ..MapTuning::default()
        });
        let height = rows.len() as i32;
        for (r, row) in rows.iter().enumerate() {
            for (c, ch) in row.chars().enumerate() {
                let cell = (c as i32, height - 1 - r as i32);
                match ch {
                    '#' => m.add(cell, 12),
                    'w' => m.add(cell, 6),
                    '.' => m.add(cell, -1),
                    _ => {}
                }
            }
        }
        m
    }

    fn cells(m: &OccupancyMap, path: &[(f64, f64)]) -> Vec<Cell> {
        path.iter().map(|&(x, y)| m.cell_of(x, y)).collect()
    }

    /// No clearance costs and no pull outwards: the bare grid search.
    fn bare() -> PlanTuning {
        PlanTuning {
            hard_clearance: 0.0,
            soft_clearance: 0.0,
            goal_tolerance: 0.0,
            frontier_away_weight: 0.0,
            window_margin: 1,
            ..PlanTuning::default()
        }
    }

    #[test]
    fn goes_round_a_wall_by_the_shortest_way() {
        // A wall at column 3 from row 0 to row 3; start (1,1), goal (5,1).
        let m = grid(&[
            ".......", // row 4
            "...#...", // row 3
            "...#...", // row 2
            "...#...", // row 1
            "...#...", // row 0
        ]);
        let mut p = Planner::new();
        let t = PlanTuning {
            window_margin: 0,
            ..bare()
        };
        let path = p
            .plan(&m, (1.5, 1.5), PlanGoal::Point { x: 5.5, y: 1.5 }, &t)
            .expect("a path");
        let cells = cells(&m, &path);
        assert_eq!(cells.last(), Some(&(5, 1)));
        assert!(
            cells.contains(&(3, 4)),
            "over the top of the wall: {cells:?}"
        );
        assert!(cells.iter().all(|&c| !m.occupied(c)));
        // Up to (2, 4) (a diagonal, two straight), across the top (two), down alike: 6 + 2·√2.
        let length: f64 = std::iter::once((1.5, 1.5))
            .chain(path.iter().copied())
            .collect::<Vec<_>>()
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        assert!(
            (length - (6.0 + 2.0 * 2f64.sqrt())).abs() < 1e-9,
            "{length}"
        );
    }

    #[test]
    fn a_gap_narrower_than_the_robot_is_crossed_only_when_nothing_else_leads_there() {
        // A wall at column 3 from row 0 to row 12 with one weak cell at row 1 between solid
        // ones; open above it, at row 13. Start (1, 1), goal (5, 1).
        let mut rows = vec!["......."];
        rows.extend(std::iter::repeat_n("...#...", 11));
        rows.extend(["...w...", "...#..."]);
        let m = grid(&rows);
        assert!(m.occupied((3, 1)) && m.evidence((3, 1)) < m.tuning().solid_at);
        let t = PlanTuning {
            window_margin: 0,
            weak_weight: 10.0,
            gap_reach: 1.0,
            ..bare()
        };
        let goal = PlanGoal::Point { x: 5.5, y: 1.5 };
        let mut p = Planner::new();
        let round = p.plan(&m, (1.5, 1.5), goal, &t).expect("a path");
        assert!(!cells(&m, &round).contains(&(3, 1)), "{round:?}");
        assert!(
            cells(&m, &round).contains(&(3, 13)),
            "over the top: {round:?}"
        );
        // Without the rule the weak cell (cost 10) is cheaper than the way round (about 26).
        let open = PlanTuning {
            gap_reach: 0.0,
            ..t.clone()
        };
        let through = p.plan(&m, (1.5, 1.5), goal, &open).expect("a path");
        assert!(cells(&m, &through).contains(&(3, 1)), "{through:?}");
        // The way round closed: the gap is all there is, so it is crossed after all.
        let mut closed = rows.clone();
        closed[0] = "...#...";
        let m = grid(&closed);
        let only = p.plan(&m, (1.5, 1.5), goal, &t).expect("the gap");
        assert!(cells(&m, &only).contains(&(3, 1)), "{only:?}");
        assert_eq!(cells(&m, &only).last(), Some(&(5, 1)));
    }

    #[test]
    fn unknown_space_is_free_and_a_closed_box_has_no_path() {
        // Unknown everywhere but a wall segment: the path goes straight through the unknown.
        let m = grid(&["#", " "]);
        let mut p = Planner::new();
        let path = p
            .plan(&m, (3.5, 0.5), PlanGoal::Point { x: 6.5, y: 0.5 }, &bare())
            .expect("a path");
        assert_eq!(cells(&m, &path), vec![(4, 0), (5, 0), (6, 0)]);
        // The start sealed in a box of obstacles: no path.
        let boxed = grid(&["###", "#.#", "###"]);
        let goal = PlanGoal::Point { x: 10.5, y: 1.5 };
        assert_eq!(p.plan(&boxed, (1.5, 1.5), goal, &bare()), None);
    }

    #[test]
    fn an_unreachable_goal_gives_the_path_to_the_nearest_reachable_cell() {
        // The goal (5, 1) sealed in a box of obstacles; the start at (0, 1), west of it.
        let m = grid(&[
            "....###", // row 2
            "....#.#", // row 1
            "....###", // row 0
        ]);
        let t = PlanTuning {
            window_margin: 0,
            ..bare()
        };
        let mut p = Planner::new();
        let path = p
            .plan(&m, (0.5, 1.5), PlanGoal::Point { x: 5.5, y: 1.5 }, &t)
            .expect("a path towards it");
        assert_eq!(cells(&m, &path), vec![(1, 1), (2, 1), (3, 1)]);
        let without = PlanTuning {
            nearest_fallback: false,
            ..t
        };
        assert_eq!(
            p.plan(&m, (0.5, 1.5), PlanGoal::Point { x: 5.5, y: 1.5 }, &without),
            None
        );
    }

    #[test]
    fn clearance_keeps_the_path_off_the_walls_when_there_is_room() {
        // A corridor of 5 free rows between two walls; the path keeps to the middle row.
        let m = grid(&[
            "##########",
            "..........",
            "..........",
            "..........",
            "..........",
            "..........",
            "##########",
        ]);
        let t = PlanTuning {
            hard_clearance: 0.6,
            soft_clearance: 2.6,
            goal_tolerance: 0.0,
            window_margin: 0,
            ..PlanTuning::default()
        };
        let mut p = Planner::new();
        let path = p
            .plan(&m, (0.5, 3.5), PlanGoal::Point { x: 9.5, y: 3.5 }, &t)
            .expect("a path");
        assert!(cells(&m, &path).iter().all(|c| c.1 == 3), "{path:?}");
    }

    #[test]
    fn simplify_keeps_the_corners_and_drops_the_cells_between() {
        let m = grid(&[
            ".......", // row 4
            "...#...", // row 3
            "...#...", // row 2
            "...#...", // row 1
            "...#...", // row 0
        ]);
        let t = PlanTuning {
            window_margin: 0,
            ..bare()
        };
        let mut p = Planner::new();
        let start = (1.5, 1.5);
        let path = p
            .plan(&m, start, PlanGoal::Point { x: 5.5, y: 1.5 }, &t)
            .expect("a path");
        let waypoints = p.simplify(&m, start, &path, 80, 100.0);
        assert!(waypoints.len() < path.len());
        assert_eq!(waypoints.last(), Some(&(5.5, 1.5)));
        // Every leg stays off the wall.
        let mut from = start;
        for &to in &waypoints {
            for k in 0..=20 {
                let f = f64::from(k) / 20.0;
                let c = m.cell_of(from.0 + f * (to.0 - from.0), from.1 + f * (to.1 - from.1));
                assert!(!m.occupied(c), "{from:?} → {to:?}");
            }
            from = to;
        }
        // Open space: one leg, unless the scan or the legs are shorter than the path.
        let open = grid(&["."]);
        let path = p
            .plan(
                &open,
                (0.5, 0.5),
                PlanGoal::Point { x: 6.5, y: 3.5 },
                &bare(),
            )
            .expect("a path");
        assert_eq!(
            p.simplify(&open, (0.5, 0.5), &path, 80, 100.0),
            vec![(6.5, 3.5)]
        );
        assert_eq!(p.simplify(&open, (0.5, 0.5), &path, 2, 100.0).len(), 3);
        // Legs of at most 2.5 along the same straight line.
        let legs = p.simplify(&open, (0.5, 0.5), &path, 80, 2.5);
        assert_eq!(legs.len(), 3);
        assert_eq!(legs.last(), Some(&(6.5, 3.5)));
        assert!(
            legs.iter()
                .all(|&(x, y)| ((y - 0.5) * 6.0 - (x - 0.5) * 3.0).abs() < 1e-9)
        );
    }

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

    #[test]
    fn the_cost_field_updated_from_the_change_log_equals_one_computed_afresh() {
        let mut m = grid(&[
            "..............",
            "..####........",
            "..............",
            "......#####...",
            "..............",
            "..#...........",
        ]);
        let t = PlanTuning {
            hard_clearance: 0.6,
            soft_clearance: 2.6,
            ..PlanTuning::default()
        };
        let (start, goal) = ((0.5, 0.5), PlanGoal::Point { x: 13.5, y: 5.5 });
        let mut kept = Planner::new();
        kept.plan(&m, start, goal, &t).expect("a path");
        let before = kept.factor.clone();
        // A new wall, an erased one, a solid cell weakened.
        for x in 8..12 {
            m.add((x, 0), 12);
        }
        m.add((2, 0), -24);
        m.add((7, 2), -4);
        kept.plan(&m, start, goal, &t).expect("a path");
        let mut fresh = Planner::new();
        fresh.plan(&m, start, goal, &t).expect("a path");
        assert_eq!(kept.factor, fresh.factor);
        assert_ne!(kept.factor, before);
    }

    #[test]
    fn frontier_search_finds_the_nearest_unknown_next_to_free_space() {
        let m = grid(&[
            "#####",  // row 3
            "#...#",  // row 2
            "#.... ", // row 1: open to the east at column 5
            "#####",  // row 0
        ]);
        let mut p = Planner::new();
        let goal = PlanGoal::Frontier {
            min_distance: 1.0,
            heading: None,
            skip_pockets: true,
            covered: None,
        };
        let path = p.plan(&m, (1.5, 1.5), goal, &bare()).expect("a frontier");
        assert_eq!(cells(&m, &path).last(), Some(&(5, 1)));
        assert_eq!(path.len(), 4);
    }

    #[test]
    fn with_a_heading_a_frontier_behind_costs_the_turn_towards_it() {
        let m = grid(&[
            "  ########", // row 2
            "  ........", // row 1: unknown at column 1 (behind) and 10 (ahead)
            "  ########", // row 0
        ]);
        let frontier = |heading| PlanGoal::Frontier {
            min_distance: 1.0,
            heading,
            skip_pockets: false,
            covered: None,
        };
        let mut p = Planner::new();
        // From column 5: the frontier behind is 4 steps away, the one ahead 5.
        let nearest = p.plan(&m, (5.5, 1.5), frontier(None), &bare());
        assert_eq!(
            cells(&m, &nearest.expect("a frontier")).last(),
            Some(&(1, 1))
        );
        // Facing east, turning round costs more than the extra step.
        let east = p.plan(&m, (5.5, 1.5), frontier(Some(0.0)), &bare());
        assert_eq!(cells(&m, &east.expect("a frontier")).last(), Some(&(10, 1)));
        // Facing west, the nearer one is ahead too.
        let west = p.plan(&m, (5.5, 1.5), frontier(Some(3.0)), &bare());
        assert_eq!(cells(&m, &west.expect("a frontier")).last(), Some(&(1, 1)));
        // Without a turn cost the heading changes nothing.
        let no_turn_cost = PlanTuning {
            frontier_turn_cost: 0.0,
            ..bare()
        };
        let east = p.plan(&m, (5.5, 1.5), frontier(Some(0.0)), &no_turn_cost);
        assert_eq!(cells(&m, &east.expect("a frontier")).last(), Some(&(1, 1)));
    }

    #[test]
    fn a_lab_size_admits_a_point_when_it_can_hold_it_with_the_ground_covered() {
        let sizes = [(28.0, 14.0), (17.5, 17.5)];
        let mut covered = Covered::at(1.0, 1.0);
        covered.include(15.0, 10.0);
        // 15 units high with the robot's radius: too high for 28 × 14, not for 17.5 × 17.5.
        assert!(covered.admits(8.0, 15.5, &sizes, 0.0));
        assert!(!covered.admits(8.0, 15.5, &sizes[..1], 0.0));
        assert!(covered.admits(8.0, 15.5, &sizes[..1], 1.0));
        // Covered 20 wide: only 28 × 14 is left.
        covered.include(20.0, 10.0);
        assert!(!covered.admits(8.0, 15.5, &sizes, 0.0));
        assert!(covered.admits(8.0, 13.0, &sizes, 0.0));
        assert!(!covered.admits(-8.0, 5.0, &sizes, 0.0));
        // No size list, or ground already wider than any size: everything is admitted.
        assert!(covered.admits(-8.0, 5.0, &[], 0.0));
        assert!(covered.admits(-8.0, 5.0, &[(10.0, 10.0)], 0.0));
    }

    #[test]
    fn a_frontier_outside_every_lab_size_is_a_goal_only_when_no_other_is() {
        let m = grid(&[
            "#############", // row 2
            "#  .......   ", // row 1: unknown at columns 1-2 (near the origin) and 10-12
            "#############", // row 0
        ]);
        let mut covered = Covered::at(3.5, 1.5);
        covered.include(5.5, 1.5);
        let goal = |covered| PlanGoal::Frontier {
            min_distance: 1.0,
            heading: None,
            skip_pockets: false,
            covered,
        };
        let last = |t: &PlanTuning, covered| {
            let path = Planner::new()
                .plan(&m, (5.5, 1.5), goal(covered), t)
                .expect("a frontier");
            cells(&m, &path).last().copied()
        };
        let pulled = |lab_sizes| PlanTuning {
            frontier_away_weight: 1.0,
            lab_sizes,
            ..bare()
        };
        // Pulled outwards, the far frontier (column 10) wins...
        assert_eq!(last(&pulled(vec![]), Some(covered)), Some((10, 1)));
        assert_eq!(last(&pulled(vec![(7.0, 4.0)]), None), Some((10, 1)));
        // ...unless a lab 7 wide that holds x 3 to 6 cannot reach column 10 (x 10.5).
        assert_eq!(last(&pulled(vec![(7.0, 4.0)]), Some(covered)), Some((2, 1)));
        // Both outside a lab 3.2 wide: still a goal, the one the pull prefers.
        assert_eq!(
            last(&pulled(vec![(3.2, 4.0)]), Some(covered)),
            Some((10, 1))
        );
    }

    #[test]
    fn the_away_weight_prefers_the_frontier_farther_from_the_start() {
        let m = grid(&[
            "#############", // row 2
            "#  .......   ", // row 1: unknown at columns 1-2 (near the origin) and 10-12
            "#############", // row 0
        ]);
        let goal = PlanGoal::Frontier {
            min_distance: 1.0,
            heading: None,
            skip_pockets: false,
            covered: None,
        };
        let mut p = Planner::new();
        let last = |p: &mut Planner, t: &PlanTuning| {
            let path = p.plan(&m, (5.5, 1.5), goal, t).expect("a frontier");
            cells(&m, &path).last().copied()
        };
        // From column 5 the frontier at column 2 is 3 steps away, the one at column 10, 5.
        assert_eq!(last(&mut p, &bare()), Some((2, 1)));
        // Going out costs half: about 5 − 0.5·5 = 2.5 against 3 + 0.5·3 = 4.5.
        let half = PlanTuning {
            frontier_away_weight: 0.5,
            ..bare()
        };
        assert_eq!(last(&mut p, &half), Some((10, 1)));
        // A little pull does not outweigh two steps more.
        let little = PlanTuning {
            frontier_away_weight: 0.1,
            ..bare()
        };
        assert_eq!(last(&mut p, &little), Some((2, 1)));
        // Above 1 steps would cost less than nothing; the weight is held at 1.
        let over = PlanTuning {
            frontier_away_weight: 5.0,
            ..bare()
        };
        assert_eq!(last(&mut p, &over), Some((10, 1)));
        // A point goal is not pulled anywhere.
        let point = PlanGoal::Point { x: 2.5, y: 1.5 };
        let path = p.plan(&m, (5.5, 1.5), point, &over).expect("a path");
        assert_eq!(path.len(), 3);
    }

    #[test]
    fn a_pocket_walled_in_is_a_goal_only_when_no_frontier_leads_anywhere() {
        let rows = [
            "#######", // row 4
            "# #....", // row 3: the unknown cell (1, 3) is walled in on three sides
            "#......", // row 2
            "#......", // row 1: unknown to the east of column 6
            "#######", // row 0
        ];
        let t = PlanTuning {
            frontier_min_unknown: 10,
            ..bare()
        };
        let goal = PlanGoal::Frontier {
            min_distance: 1.0,
            heading: None,
            skip_pockets: true,
            covered: None,
        };
        let m = grid(&rows);
        let mut p = Planner::new();
        assert!(!p.leads_somewhere(&m, (1, 3), 10));
        assert!(p.leads_somewhere(&m, (7, 2), 10));
        // Every frontier counts: the pocket is nearer than the way east.
        let all = PlanTuning {
            frontier_min_unknown: 0,
            ..t.clone()
        };
        let path = p.plan(&m, (3.5, 1.5), goal, &all).expect("a frontier");
        assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
        // The pocket leads nowhere: east first.
        let path = p.plan(&m, (3.5, 1.5), goal, &t).expect("a frontier");
        assert_eq!(cells(&m, &path).last().map(|c| c.0), Some(7));
        // A pocket cost below the difference lets the nearer pocket win again.
        let cheap = PlanTuning {
            frontier_pocket_cost: 0.1,
            ..t.clone()
        };
        let path = p.plan(&m, (3.5, 1.5), goal, &cheap).expect("a frontier");
        assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
        // Without the beacon sensor a pocket can hide the target: nearest first again.
        let blind = PlanGoal::Frontier {
            min_distance: 1.0,
            heading: None,
            skip_pockets: false,
            covered: None,
        };
        let path = p.plan(&m, (3.5, 1.5), blind, &t).expect("a frontier");
        assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
        // The east walled off: the pocket is all that is left.
        let closed: Vec<String> = rows.iter().map(|r| format!("{r}#")).collect();
        let closed: Vec<&str> = closed.iter().map(String::as_str).collect();
        let m = grid(&closed);
        let path = p.plan(&m, (3.5, 1.5), goal, &t).expect("the pocket");
        assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
    }

    #[test]
    fn a_flood_that_meets_cells_already_found_open_leads_somewhere_too() {
        // 15 unknown cells touch no wall (columns 2-6, rows 2-4). From the centre a limit of 10
        // is reached before the corner (2, 2); a flood from that corner runs into them.
        let m = grid(&[
            "#########",
            "#       #",
            "#       #",
            "#       #",
            "#       #",
            "#       #",
            "#########",
        ]);
        let mut flood = Flood::default();
        flood.reset();
        assert!(flood.leads_somewhere(&m, (4, 3), 10));
        assert!(flood.leads_somewhere(&m, (2, 2), 10));
        // A fresh search agrees.
        flood.reset();
        assert!(flood.leads_somewhere(&m, (2, 2), 10));
        flood.reset();
        assert!(!flood.leads_somewhere(&m, (2, 2), 16));
    }
}
