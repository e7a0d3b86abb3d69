//! A coarse occupancy grid in the agent's odometry frame (origin = the start pose, axes = the
//! compass's), filled from the IR sensors, the robot's own footprint and collisions.
//!
//! Each cell keeps a small clamped evidence count: positive = obstacle, negative = free. An IR
//! reading d is the nearest obstacle anywhere in the sensor's 60° cone (spec §6.1), so the whole
//! cone up to d is free and the obstacle lies somewhere on the arc at d. Many overlapping cones
//! sharpen that: a cell is an obstacle only after several hits outweigh the misses. The clamp
//! keeps every cell revisable, so another robot that moves away is soon erased again.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

use super::pose::Pose;

/// Half-angle of an IR cone.
const CONE_HALF: f64 = PI / 6.0;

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

/// The (sin, cos) of the angle between neighbouring rays, by ray count (even counts 2..=24),
/// computed once: the same values `sin_cos` gives each time.
static RAY_TURNS: std::sync::LazyLock<[Option<(f64, f64)>; 25]> = std::sync::LazyLock::new(|| {
    let mut turns = [None; 25];
    for (rays, turn) in turns.iter_mut().enumerate().skip(2).step_by(2) {
        *turn = Some((2.0 * CONE_HALF / rays as f64).sin_cos());
    }
    turns
});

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

/// One IR reading's cone, in cell units from the grid's origin.
struct Cone {
    /// The reading is trusted: its arc marks an obstacle.
    hit: bool,
    /// The sensor's position (cells).
    scx: f64,
    scy: f64,
    /// Distance of the arc (cells): the reading plus `hit_depth`.
    dc: f64,
    /// How far the cone reaches (cells).
    reach_c: f64,
    /// Whole steps along each ray that are free.
    steps: i32,
    /// Rays across the cone, less one (the directions hold `rays + 1`).
    rays: usize,
    /// Unit direction (cos, sin) of each ray.
    directions: [(f64, f64); 25],
}

impl Cone {
    fn new(t: &MapTuning, pose: Pose, angle: f64, distance: f64, max_range: f64) -> Cone {
        let psi = pose.heading + angle;
        let sx = pose.x + 0.5 * psi.cos();
        let sy = pose.y + 0.5 * psi.sin();
        let hit = distance < t.ir_trust_range;
        let free_to = if hit {
            distance - 0.5 * t.cell
        } else if distance >= max_range {
            t.free_range
        } else {
            // An untrusted obstacle: its distance is uncertain by about a quarter.
            (0.75 * distance).min(t.free_range)
        };
        let cell = t.cell;
        // Rays close enough that neighbouring ones pass through neighbouring cells at free_to;
        // an even count so one ray runs along the axis.
        let reach = free_to.max(distance.min(t.ir_trust_range));
        let rays = 2 * ((CONE_HALF * reach / cell).ceil() as i32).clamp(1, 12);
        // Ray directions by rotating the first one: one sin/cos per reading.
        let first = (psi - CONE_HALF).sin_cos();
        let turn = RAY_TURNS
            .get(rays as usize)
            .copied()
            .flatten()
            .unwrap_or_else(|| (2.0 * CONE_HALF / f64::from(rays)).sin_cos());
        let mut directions = [(0.0, 0.0); 25];
        let (mut s, mut c) = first;
        for d in directions.iter_mut().take(rays as usize + 1) {
            *d = (c, s);
            (s, c) = (s * turn.1 + c * turn.0, c * turn.1 - s * turn.0);
        }
        // Work in cell units: no division per cell.
        Cone {
            hit,
            scx: sx / cell,
            scy: sy / cell,
            dc: (distance + t.hit_depth) / cell,
            reach_c: reach / cell,
            steps: (free_to / cell).floor().max(0.0) as i32,
            rays: rays as usize,
            directions,
        }
    }

    fn directions(&self) -> &[(f64, f64)] {
        self.directions.get(..=self.rays).unwrap_or(&[])
    }

    /// The cells of the arc of a trusted reading, each once (none for an untrusted one).
    fn arc_cells(&self) -> ([Cell; 25], usize) {
        let mut hits = [(0, 0); 25];
        let mut hit_count = 0;
        if self.hit {
            for &(dx, dy) in self.directions() {
                let c = (
                    floor_index(self.scx + self.dc * dx),
                    floor_index(self.scy + self.dc * dy),
                );
                let seen = hits.get(..hit_count).is_some_and(|h| h.contains(&c));
                if !seen && let Some(slot) = hits.get_mut(hit_count) {
                    *slot = c;
                    hit_count += 1;
                }
            }
        }
        (hits, hit_count)
    }
}

/// Marks the free cells of one cone: each cell once per ray, not the arc's cells.
struct FreeMarker<'a> {
    evidence: &'a mut [i8],
    /// `bump(_, -miss)` by stored byte (see `OccupancyMap::miss_step`).
    miss: &'a [(i8, bool)],
    arc: &'a [Cell],
    /// Steps up to this one cannot land on the arc.
    clear_steps: i32,
    /// The cells whose class changed, to be logged.
    changed: Vec<Cell>,
}

impl FreeMarker<'_> {
    #[inline]
    fn mark(&mut self, c: Cell, slot: usize, s: i32) {
        if (s <= self.clear_steps || !self.arc.contains(&c))
            && let Some(value) = self.evidence.get_mut(slot)
        {
            let (after, class_changed) = self
                .miss
                .get(*value as u8 as usize)
                .copied()
                .unwrap_or((*value, false));
            *value = after;
            if class_changed {
                self.changed.push(c);
            }
        }
    }

    /// Every point is in range and on the grid: walk each ray in 32.32 fixed point (an add and
    /// a shift per cell instead of a float-to-int conversion per axis).
    fn walk_fixed_point(&mut self, cone: &Cone, side: i32, half: i32) {
        const ONE: f64 = (1u64 << 32) as f64;
        let origin = |v: f64| ((v + FLOOR_SHIFT) * ONE) as i64;
        let (ox, oy) = (origin(cone.scx), origin(cone.scy));
        let unshift = FLOOR_SHIFT as i64;
        for &(dx, dy) in cone.directions() {
            // Rounded, as the float sums round: a ray along an axis whose cosine came out
            // as 1 − 2⁻⁵³ still steps whole cells.
            let (step_x, step_y) = ((dx * ONE).round() as i64, (dy * ONE).round() as i64);
            let (mut fx, mut fy) = (ox, oy);
            let mut last_free = usize::MAX;
            for s in 1..=cone.steps {
                fx += step_x;
                fy += step_y;
                let c = (((fx >> 32) - unshift) as i32, ((fy >> 32) - unshift) as i32);
                let slot = ((c.1 + half) * side + c.0 + half) as usize;
                if slot != last_free {
                    self.mark(c, slot, s);
                }
                last_free = slot;
            }
        }
    }

    /// Near the grid's edge or the shift limit: every cell in floating point, range-checked.
    fn walk_checked(&mut self, cone: &Cone, side: i32, half: i32) {
        for &(dx, dy) in cone.directions() {
            let mut last_free = usize::MAX;
            for s in 1..=cone.steps {
                let r = f64::from(s);
                let c = (
                    floor_index(cone.scx + r * dx),
                    floor_index(cone.scy + r * dy),
                );
                let (gx, gy) = (c.0.wrapping_add(half) as u32, c.1.wrapping_add(half) as u32);
                if gx >= side as u32 || gy >= side as u32 {
                    last_free = usize::MAX;
                    continue;
                }
                let slot = gy as usize * side as usize + gx as usize;
                if slot != last_free {
                    self.mark(c, slot, s);
                }
                last_free = slot;
            }
        }
    }
}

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

    /// One IR reading: `distance` (units from the sensor, as the percept reports it; `max_range`
    /// means nothing seen) of the sensor at `angle` (radians from the heading) of a robot at
    /// `pose`. The cone up to the obstacle is free; a trusted obstacle marks the arc at `distance`.
    pub fn integrate_ir(&mut self, pose: Pose, angle: f64, distance: f64, max_range: f64) {
        if !(distance.is_finite() && pose.x.is_finite() && pose.y.is_finite()) {
            return;
        }
        let cone = Cone::new(&self.tuning, pose, angle, distance, max_range);
        let (hits, hit_count) = cone.arc_cells();
        let arc = hits.get(..hit_count).unwrap_or(&[]);
        self.mark_arc(arc);
        self.mark_free(&cone, arc);
        let sensor = (floor_index(cone.scx), floor_index(cone.scy));
        let span = cone.reach_c.max(cone.dc).ceil() as i32 + 1;
        self.extend_bounds(
            (sensor.0 - span, sensor.1 - span),
            (sensor.0 + span, sensor.1 + span),
        );
    }

    /// A reading explained by a known obstacle on its arc (a door jamb) reinforces it and
    /// leaves the rest of the arc (the doorway) alone. An unexplained one spreads weak
    /// evidence over the whole arc, except on cells some cone already showed free (the arc
    /// also sweeps free space, e.g. ahead in a corridor).
    fn mark_arc(&mut self, arc: &[Cell]) {
        let (hit_delta, spread) = (self.tuning.hit, self.tuning.spread_hit);
        let explained = arc.iter().any(|&c| self.occupied(c));
        for &c in arc {
            if explained {
                if self.occupied(c) {
                    self.add(c, hit_delta);
                }
            } else if self.evidence(c) >= -2 {
                self.add(c, spread);
            }
        }
    }

    /// `bump(c, -miss)` on every free cell of the cone that is not on the arc, through the
    /// precomputed table (the hot loop of a decision); the class changes are logged after it.
    fn mark_free(&mut self, cone: &Cone, arc: &[Cell]) {
        let steps = cone.steps;
        // Every free-cell point is within `steps` of the sensor: when that square is far from
        // the shift limit, the floor needs no range check.
        let near = f64::from(steps) + 2.0;
        let unchecked = cone.scx.abs() + near < FLOOR_LIMIT && cone.scy.abs() + near < FLOOR_LIMIT;
        // A free cell can only be an arc cell when its point is within √2 cells of the arc.
        let arc_from = cone.dc - 2.0;
        let mut changed = std::mem::take(&mut self.changed_scratch);
        changed.clear();
        let (side, half) = (self.side, self.side / 2);
        // The cells lie within `near` of the sensor's: all on the grid, or check each.
        let sensor = (floor_index(cone.scx), floor_index(cone.scy));
        let margin = steps.saturating_add(2);
        let on_grid =
            |v: i32| v.saturating_sub(margin) >= -half && v.saturating_add(margin) < side - half;
        let fast = unchecked && on_grid(sensor.0) && on_grid(sensor.1);
        let mut marker = FreeMarker {
            evidence: &mut self.evidence[..],
            miss: &self.miss_step,
            arc,
            // Steps up to this one cannot land on the arc (integer compare, same as
            // `r <= arc_from`).
            clear_steps: arc_from.floor().max(-1.0) as i32,
            changed,
        };
        if fast {
            marker.walk_fixed_point(cone, side, half);
        } else {
            marker.walk_checked(cone, side, half);
        }
        let changed = marker.changed;
        for &c in &changed {
            self.log_change(c);
        }
        self.changed_scratch = changed;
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
    fn a_wall_ahead_is_marked_at_its_distance_and_the_cone_before_it_is_free() {
        let mut m = map();
        let pose = Pose::default();
        // Front sensor at (0.5, 0): a wall 1.0 ahead of it, i.e. at x = 1.5.
        for _ in 0..3 {
            m.integrate_ir(pose, 0.0, 1.0, 4.0);
        }
        // The arc at 1.0 from the sensor, each cell hit once per reading: 3 × 2 = 6 ≥ 5.
        assert!(m.occupied(m.cell_of(1.5, 0.0)));
        assert_eq!(m.evidence(m.cell_of(1.5, 0.0)), 6);
        // The arc ends, 30° off the axis, `hit_depth` behind the reading:
        // (0.5 + 1.125 cos 30°, ± 1.125 sin 30°).
        assert_eq!(m.tuning().hit_depth, 0.125);
        assert!(m.occupied(m.cell_of(0.5 + 0.974, 0.55)));
        assert!(m.occupied(m.cell_of(0.5 + 0.974, -0.55)));
        // Inside the cone: free, observed, not an obstacle.
        for x in [0.8, 1.0, 1.2] {
            let c = m.cell_of(x, 0.05);
            assert!(m.observed(c) && m.evidence(c) < 0, "{x}");
        }
        // Outside the cone (behind the sensor, and beyond the wall): untouched.
        assert!(!m.observed(m.cell_of(-0.5, 0.0)));
        assert!(!m.observed(m.cell_of(2.0, 0.0)));
        // The bounds cover the cone (a square around the sensor, per reading).
        let (lo, hi) = m.bounds().expect("observed");
        assert!(
            lo.0 <= 2 && hi.0 >= 6 && lo.1 <= -2 && hi.1 >= 1,
            "{lo:?} {hi:?}"
        );
    }

    #[test]
    fn a_reading_explained_by_a_known_obstacle_leaves_the_rest_of_its_arc_alone() {
        let mut m = map();
        let jamb = m.cell_of(1.5, 0.0);
        m.add(jamb, 6);
        m.integrate_ir(Pose::default(), 0.0, 1.0, 4.0);
        assert_eq!(m.evidence(jamb), 8);
        // The arc's ends (the doorway beside the jamb) get nothing.
        assert_eq!(m.evidence(m.cell_of(0.5 + 0.866, 0.49)), 0);
        assert_eq!(m.evidence(m.cell_of(0.5 + 0.866, -0.49)), 0);
    }

    #[test]
    fn far_and_untrusted_readings_only_free_space() {
        let mut m = map();
        let pose = Pose {
            x: 0.0,
            y: 0.0,
            heading: PI / 2.0,
        };
        let version = m.version();
        m.integrate_ir(pose, 0.0, 4.0, 4.0);
        // Facing +y: the sensor at (0, 0.5), free for 1.6 (up to y = 2.1).
        assert!(m.evidence(m.cell_of(0.0, 2.0)) < 0);
        assert!(!m.observed(m.cell_of(0.0, 2.3)));
        m.integrate_ir(pose, 0.0, 2.0, 4.0);
        // 2.0 is beyond the trusted range: free up to 1.5 from the sensor, no obstacle at 2.5.
        assert!(!m.observed(m.cell_of(0.0, 2.5)));
        assert_eq!(m.version(), version, "no cell became an obstacle");
    }

    #[test]
    fn misses_erase_an_obstacle_that_moved_away() {
        let mut m = map();
        let pose = Pose::default();
        for _ in 0..3 {
            m.integrate_ir(pose, 0.0, 0.5, 4.0);
        }
        let c = m.cell_of(1.0, 0.0);
        assert!(m.occupied(c));
        let marked = m.version();
        for _ in 0..5 {
            m.integrate_ir(pose, 0.0, 4.0, 4.0);
        }
        assert!(!m.occupied(c));
        assert!(m.version() > marked);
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

    #[test]
    fn the_fixed_point_walk_marks_the_cells_of_the_float_walk() {
        // Near the grid's edge every cell is range-checked in floating point; 16 cells (4 units)
        // further in, the same readings take the fixed-point walk. The evidence must be the same
        // pattern, shifted by 16 cells.
        let (mut edge, mut inner) = (map(), map());
        let mut k = 0.0f64;
        for i in 0..200 {
            k = (k + 0.618_034) % 1.0;
            // Every third reading from a cell corner along whole degrees (as at the start,
            // with the compass's integer headings), where rays run along cell edges.
            let pose = if i % 3 == 0 {
                Pose {
                    x: -7.5,
                    y: 0.0,
                    heading: f64::from((i % 7) as i32 - 3).to_radians(),
                }
            } else {
                Pose {
                    x: -7.6 + 0.2 * k,
                    y: -1.0 + 2.0 * ((k * 7.0) % 1.0),
                    heading: (k - 0.5) * 2.0,
                }
            };
            let distance = [0.45, 0.8, 1.2, 2.0, 4.0][i % 5];
            edge.integrate_ir(pose, 0.0, distance, 4.0);
            inner.integrate_ir(
                Pose {
                    x: pose.x + 4.0,
                    ..pose
                },
                0.0,
                distance,
                4.0,
            );
        }
        let mut compared = 0;
        for cy in -20..20 {
            for cx in -32..16 {
                assert_eq!(
                    edge.evidence((cx, cy)),
                    inner.evidence((cx + 16, cy)),
                    "cell {cx},{cy}"
                );
                compared += usize::from(edge.observed((cx, cy)));
            }
        }
        assert!(compared > 100, "{compared}");
    }
}
