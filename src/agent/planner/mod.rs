//! Path planning on the occupancy map: A* (8-connected) to a point, or Dijkstra to the nearest
//! frontier (an unobserved cell next to observed free space) for exploring.
//!
//! Unknown cells count as free (optimistic), so a path through unexplored space is a straight
//! line that the map bends as walls appear. Obstacles are inflated by the robot's radius through a
//! clearance cost: cells too close to an obstacle for the robot's disc are very expensive rather
//! than forbidden, so a robot that starts or drifts close to a wall can still leave it. The search
//! runs on a window around the observed part of the map, which keeps its cost bounded by the lab's
//! size, not the grid's.

mod covered;
mod field;
mod flood;
mod search;
mod simplify;
#[cfg(test)]
mod tests;
mod window;

use std::collections::BinaryHeap;

use super::map::{Cell, OccupancyMap};
use super::sweep::Sweep;
pub use covered::Covered;
use field::FieldKey;
use flood::Flood;
use search::Open;
use window::Window;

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
    /// been (a small room entered through a side gap); on balance it wins. Without the beacon,
    /// the target can be anywhere, pockets included.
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
    /// Cost factor of a weak (not solid, see `MapTuning::solid_at`) obstacle cell (half of it
    /// within `hard_clearance` of one).
    pub weak_weight: f64,
    /// A cell that is not solid but has solid cells within this distance (units) on both sides,
    /// along a row, a column or a diagonal, is a gap narrower than the robot (diameter 1): it
    /// is crossed only when no other way leads to the goal (0 = off): the map paints phantom
    /// obstacles into real doorways, and without the rule a robot probes a long wall spot by
    /// spot towards a beacon seen over it.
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
    /// that no step costs less than nothing (1, the full pull, measured best).
    pub frontier_away_weight: f64,
    /// A sweep candidate costs this much more per cell it lies farther from the origin of the
    /// agent's frame (the start) than the robot does: the search spirals out from the start
    /// instead of leaving near places behind (0 = nearest candidate; at most 1).
    pub sweep_inward_weight: f64,
    /// A frontier cell is a goal only if its cost factor is at most this: far enough from
    /// obstacles for the robot's centre (not just behind a gap in a half-painted wall). The
    /// default, `soft_weight`, admits any cell outside the hard clearance: a stricter one
    /// leaves no goal in narrow corridors.
    pub frontier_max_factor: f64,
    /// The sizes the lab may have (width along x, height along y), for telling frontier cells
    /// outside the lab (`Covered::admits`): the border wall is seen from afar mostly, the IR
    /// noise leaves gaps in its painting, and the unknown beyond it looks like a way on. The
    /// outward pull (`frontier_away_weight`) makes those cells the cheapest of all, and a robot
    /// toured the border, turning away at `plan.frontier_distance` from each such cell before
    /// it could see the wall there. Default: the classic sizes 28 × 14 and 17.5 × 17.5 (spec
    /// §0); empty: off.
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
    /// Cost factor of an unobserved cell (1 = optimistic: unknown space is free). Above 1 a
    /// path keeps to ground the map has seen unless the way through the unknown is that much
    /// shorter.
    pub unknown_weight: f64,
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

            nearest_fallback: true,
            unknown_weight: 1.0,
        }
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
}
