//! A coarse occupancy grid in the agent's odometry frame (origin = the start pose, axes = the
//! compass's), filled from the IR sensors, the robot's own footprint and collisions.
//!
//! Each cell keeps a small clamped evidence count: positive = obstacle, negative = free. An IR
//! reading d is the nearest obstacle anywhere in the sensor's 60° cone (spec §6.1), so the whole
//! cone up to d is free and the obstacle lies somewhere on the arc at d. Many overlapping cones
//! sharpen that: a cell is an obstacle only after several hits outweigh the misses. The clamp
//! keeps every cell revisable, so another robot that moves away is soon erased again.
//! `passage.rs` tells from the map whether a robot standing at a point cuts the way.

mod ir;
mod passage;

use std::sync::atomic::{AtomicU64, Ordering};

use super::pose::Pose;

/// How the map turns readings into evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct MapTuning {
    /// Cell side (units).
    pub cell: f64,
    /// The grid covers ±this around the start, in both axes (units).
    pub half_extent: f64,
    /// An IR distance below this (from the sensor) marks an obstacle; farther ones are too noisy.
    pub ir_trust_range: f64,
    /// Free space is marked at most this far from the sensor.
    pub free_range: f64,
    /// The arc of a trusted reading is marked this far beyond the reading (units): the
    /// obstacle's surface is at the reading, its cells lie behind it.
    pub hit_depth: f64,
    /// Evidence added to a known obstacle cell on the arc of a trusted reading.
    pub hit: i8,
    /// Evidence added to every cell on the arc of a trusted reading with no known obstacle on it.
    pub spread_hit: i8,
    /// Evidence removed from a cell inside a cone.
    pub miss: i8,
    /// Evidence at or above which a cell is an obstacle.
    pub occupied_at: i8,
    /// Evidence at or above which an obstacle is solid: the planner never crosses it. Weaker
    /// ones may be crossed at a high cost: a 60° cone that reports a door jamb also paints the
    /// doorway beside it, and only driving through clears it.
    pub solid_at: i8,
    /// Evidence clamp (both signs).
    pub clamp: i8,
}

impl Default for MapTuning {
    fn default() -> Self {
        MapTuning {
            cell: 0.25,
            half_extent: 64.0,
            ir_trust_range: 1.3,
            free_range: 1.6,
            hit_depth: 0.125,
            hit: 2,
            spread_hit: 2,
            miss: 1,
            occupied_at: 5,
            solid_at: 9,
            clamp: 12,
        }
    }
}

/// Floor of a coordinate in cell units, without calling `floor` (a libm call on baseline x86-64,
/// and this runs a few hundred times a cycle): shifted positive, truncation is the floor.
/// Far-off or non-finite values land off any grid.
fn floor_index(scaled: f64) -> i32 {
    if scaled.is_finite() && scaled.abs() < FLOOR_LIMIT {
        floor_near(scaled)
    } else {
        i32::MIN / 2
    }
}

/// `floor_index` may shift by this much.
const FLOOR_LIMIT: f64 = 1e6;

/// Added before truncating, so that truncation is the floor for any value above −`FLOOR_SHIFT`
/// (a power of two: the sum keeps 2⁻³² of precision).
const FLOOR_SHIFT: f64 = 1_048_576.0;

/// `floor_index` for a value the caller knows finite and below `FLOOR_LIMIT` in size.
#[inline]
fn floor_near(scaled: f64) -> i32 {
    ((scaled + FLOOR_SHIFT) as i64 - FLOOR_SHIFT as i64) as i32
}

/// A cell's stored evidence after adding `delta` (clamped; unobserved counts as 0), and whether
/// its class (obstacle, solid obstacle) changed.
fn evidence_step(t: &MapTuning, stored: i8, delta: i8) -> (i8, bool) {
    let clamp = t.clamp.max(1);
    let before = if stored == UNOBSERVED { 0 } else { stored };
    let after = before.saturating_add(delta).clamp(-clamp, clamp);
    let class = |v: i8| (v >= t.occupied_at, v >= t.solid_at);
    (after, class(after) != class(before))
}

/// A cell, by signed column and row (cell (0, 0) spans [0, cell) × [0, cell)).
pub type Cell = (i32, i32);

/// The evidence of a cell no reading has touched (it counts as 0).
const UNOBSERVED: i8 = i8::MIN;

/// Identities of maps (see `OccupancyMap::id`).
static NEXT_MAP_ID: AtomicU64 = AtomicU64::new(1);

/// The change log keeps at most this many cells; older ones are dropped (a reader that far
/// behind recomputes from scratch).
const CHANGE_LOG_CAP: usize = 1 << 16;

/// The occupancy grid.
#[derive(Debug)]
pub struct OccupancyMap {
    tuning: MapTuning,
    /// Cells per side; the origin sits at the centre.
    side: i32,
    /// Evidence per cell, `UNOBSERVED` where no reading has touched it (one array: the IR
    /// update reads and writes one byte per cell).
    evidence: Vec<i8>,
    /// Smallest and largest observed column and row.
    bounds: Option<(Cell, Cell)>,
    /// Incremented whenever a cell becomes or stops being an obstacle.
    version: u64,
    /// The cells whose class changed, in order: `changes[k]` took the version from
    /// `changes_base + k` to `changes_base + k + 1`.
    changes: Vec<Cell>,
    changes_base: u64,
    /// Reused by `integrate_ir` (no allocation per reading).
    changed_scratch: Vec<Cell>,
    /// `bump(_, -miss)` by the cell's stored byte: the new byte and whether the class changed.
    miss_step: Vec<(i8, bool)>,
    /// Unique per map and per clone, so a cache keyed by (id, version) cannot mix up two maps.
    id: u64,
}

impl Clone for OccupancyMap {
    fn clone(&self) -> Self {
        OccupancyMap {
            tuning: self.tuning.clone(),
            side: self.side,
            evidence: self.evidence.clone(),
            bounds: self.bounds,
            version: self.version,
            changes: self.changes.clone(),
            changes_base: self.changes_base,
            changed_scratch: Vec::new(),
            miss_step: self.miss_step.clone(),
            id: NEXT_MAP_ID.fetch_add(1, Ordering::Relaxed),
        }
    }
}

impl PartialEq for OccupancyMap {
    fn eq(&self, other: &Self) -> bool {
        self.tuning == other.tuning
            && self.side == other.side
            && self.evidence == other.evidence
            && self.bounds == other.bounds
            && self.version == other.version
    }
}

impl OccupancyMap {
    pub fn new(tuning: MapTuning) -> OccupancyMap {
        let cell = if tuning.cell > 0.01 {
            tuning.cell
        } else {
            0.25
        };
        let cells = (2.0 * tuning.half_extent.clamp(1.0, 512.0) / cell).ceil() as i32;
        let side = cells.max(2);
        let miss_step = (0..=255u8)
            .map(|byte| evidence_step(&tuning, byte as i8, tuning.miss.saturating_neg()))
            .collect();
        OccupancyMap {
            miss_step,
            tuning: MapTuning { cell, ..tuning },
            side,
            evidence: vec![UNOBSERVED; (side * side) as usize],
            bounds: None,
            version: 0,
            changes: Vec::new(),
            changes_base: 0,
            changed_scratch: Vec::new(),
            id: NEXT_MAP_ID.fetch_add(1, Ordering::Relaxed),
        }
    }

    /// Unique among the maps of this process (a clone gets a new one).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The cells whose class (obstacle, solid obstacle) changed since `version`, oldest first
    /// (a cell may appear more than once), or `None` when the log no longer reaches that far back
    /// or `version` is not one of this map's.
    pub fn changes_since(&self, version: u64) -> Option<&[Cell]> {
        let skip = usize::try_from(version.checked_sub(self.changes_base)?).ok()?;
        self.changes.get(skip..)
    }

    /// Cells per side of the grid; the grid slot of cell (cx, cy) is
    /// `(cy + side / 2) * side + cx + side / 2` in `evidence_slots`.
    pub fn side(&self) -> i32 {
        self.side
    }

    /// The evidence of every cell, by grid slot (see `side`); unobserved cells hold
    /// `UNOBSERVED` (below any threshold).
    pub fn evidence_slots(&self) -> &[i8] {
        &self.evidence
    }

    pub fn tuning(&self) -> &MapTuning {
        &self.tuning
    }

    pub fn cell_size(&self) -> f64 {
        self.tuning.cell
    }

    /// The cell holding a point (far-off or non-finite points map to a cell off the grid).
    pub fn cell_of(&self, x: f64, y: f64) -> Cell {
        (self.index(x), self.index(y))
    }

    fn index(&self, v: f64) -> i32 {
        floor_index(v / self.tuning.cell)
    }

    /// The cells of points every half cell along the segment from `a` to `b`, both ends
    /// included (a cell may repeat).
    pub fn cells_along(&self, a: (f64, f64), b: (f64, f64)) -> impl Iterator<Item = Cell> + '_ {
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let samples = (2.0 * length / self.tuning.cell).ceil().max(1.0) as usize;
        (0..=samples).map(move |k| {
            let f = k as f64 / samples as f64;
            self.cell_of(a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
        })
    }

    /// Centre of a cell.
    pub fn centre(&self, (cx, cy): Cell) -> (f64, f64) {
        (
            (f64::from(cx) + 0.5) * self.tuning.cell,
            (f64::from(cy) + 0.5) * self.tuning.cell,
        )
    }

    /// The columns and rows the grid covers (inclusive).
    pub fn limits(&self) -> (Cell, Cell) {
        let half = self.side / 2;
        ((-half, -half), (self.side - half - 1, self.side - half - 1))
    }

    /// The grid slot of a cell (see `side`), `None` off the grid.
    #[inline]
    pub fn slot(&self, (cx, cy): Cell) -> Option<usize> {
        let half = self.side / 2;
        // Wrapping: a cell far off the grid wraps to a negative, i.e. huge unsigned, index.
        let (gx, gy) = (cx.wrapping_add(half) as u32, cy.wrapping_add(half) as u32);
        let side = self.side as u32;
        (gx < side && gy < side).then(|| (gy as usize) * (side as usize) + gx as usize)
    }

    /// Evidence of a cell (0 off the grid).
    pub fn evidence(&self, cell: Cell) -> i8 {
        self.slot(cell)
            .and_then(|i| self.evidence.get(i).copied())
            .map_or(0, |v| if v == UNOBSERVED { 0 } else { v })
    }

    /// The cell is an obstacle.
    pub fn occupied(&self, cell: Cell) -> bool {
        self.evidence(cell) >= self.tuning.occupied_at
    }

    /// Some reading has touched the cell.
    pub fn observed(&self, cell: Cell) -> bool {
        self.slot(cell)
            .and_then(|i| self.evidence.get(i).copied())
            .is_some_and(|v| v != UNOBSERVED)
    }

    /// Smallest and largest observed cells, if any.
    pub fn bounds(&self) -> Option<(Cell, Cell)> {
        self.bounds
    }

    /// Changes whenever a cell becomes or stops being an obstacle, or a solid one.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Add evidence to one cell (clamped); off-grid cells are ignored.
    pub fn add(&mut self, cell: Cell, delta: i8) {
        if self.bump(cell, delta) {
            self.extend_bounds(cell, cell);
        }
    }

    /// `add` without the bounds (the caller extends them once for many cells). Returns whether
    /// the cell is on the grid.
    #[inline]
    fn bump(&mut self, cell: Cell, delta: i8) -> bool {
        let Some(i) = self.slot(cell) else {
            return false;
        };
        let Some(value) = self.evidence.get_mut(i) else {
            return false;
        };
        let (after, class_changed) = evidence_step(&self.tuning, *value, delta);
        *value = after;
        if class_changed {
            self.log_change(cell);
        }
        true
    }

    fn log_change(&mut self, cell: Cell) {
        if self.changes.len() >= CHANGE_LOG_CAP {
            self.changes_base += self.changes.len() as u64;
            self.changes.clear();
        }
        self.changes.push(cell);
        self.version += 1;
    }

    fn extend_bounds(&mut self, lo: Cell, hi: Cell) {
        self.bounds = Some(match self.bounds {
            None => (lo, hi),
            Some((a, b)) => (
                (a.0.min(lo.0), a.1.min(lo.1)),
                (b.0.max(hi.0), b.1.max(hi.1)),
            ),
        });
    }

    /// The robot's own disc is free space.
    pub fn integrate_footprint(&mut self, pose: Pose) {
        if !(pose.x.is_finite() && pose.y.is_finite()) {
            return;
        }
        let r = 0.3;
        let (lo, hi) = (
            self.cell_of(pose.x - r, pose.y - r),
            self.cell_of(pose.x + r, pose.y + r),
        );
        let miss = self.tuning.miss.saturating_mul(2);
        for cy in lo.1..=hi.1 {
            for cx in lo.0..=hi.0 {
                let (x, y) = self.centre((cx, cy));
                if pose.distance_to(x, y) <= r {
                    self.add((cx, cy), -miss);
                }
            }
        }
    }

    /// A collision whose contact lies in `direction` (radians, agent frame): the obstacle is just
    /// beyond the robot's edge that way. That way is certain (the cell becomes fully solid),
    /// either side of it less so.
    pub fn integrate_collision(&mut self, pose: Pose, direction: f64) {
        let hit = self.tuning.hit.saturating_mul(2);
        for (spread, delta) in [(-0.4, hit), (0.0, self.tuning.clamp), (0.4, hit)] {
            let a = direction + spread;
            let c = self.cell_of(pose.x + 0.6 * a.cos(), pose.y + 0.6 * a.sin());
            self.add(c, delta);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> OccupancyMap {
        OccupancyMap::new(MapTuning {
            half_extent: 8.0,
            ..MapTuning::default()
        })
    }

    #[test]
    fn cells_and_centres() {
        let m = map();
        assert_eq!(m.cell_of(0.1, -0.1), (0, -1));
        assert_eq!(m.cell_of(1.0, 0.99), (4, 3));
        assert_eq!(m.centre((4, -1)), (1.125, -0.125));
        assert_eq!(m.limits(), ((-32, -32), (31, 31)));
        assert_eq!(m.evidence((1000, 0)), 0, "off the grid");
        assert!(!m.observed(m.cell_of(f64::NAN, 0.0)));
    }

    #[test]
    fn collisions_mark_ahead_and_the_footprint_is_free() {
        let mut m = map();
        let pose = Pose::default();
        m.integrate_collision(pose, 0.0);
        assert_eq!(m.evidence(m.cell_of(0.6, 0.0)), 12);
        assert_eq!(
            m.evidence(m.cell_of(0.6 * 0.4f64.cos(), -0.6 * 0.4f64.sin())),
            4
        );
        m.integrate_footprint(pose);
        assert_eq!(m.evidence(m.cell_of(0.0, 0.0)), -2);
        assert_eq!(m.evidence(m.cell_of(0.2, 0.0)), -2);
        assert_eq!(m.evidence(m.cell_of(0.3, 0.0)), 0);
        assert!(!m.observed(m.cell_of(0.0, 0.6)));
    }
}
