//! Integrating one IR reading: the sensor's 60° cone up to the reading is free, the arc at
//! a trusted reading an obstacle. The hot loop of a decision, so the cone is walked in fixed
//! point where it may be.

use std::f64::consts::PI;

use super::{Cell, FLOOR_LIMIT, FLOOR_SHIFT, MapTuning, OccupancyMap, floor_index};
use crate::agent::pose::Pose;

/// Half-angle of an IR cone.
const CONE_HALF: f64 = PI / 6.0;

/// The (sin, cos) of the angle between neighbouring rays, by ray count (even counts 2..=24),
/// computed once: the same values `sin_cos` gives each time.
static RAY_TURNS: std::sync::LazyLock<[Option<(f64, f64)>; 25]> = std::sync::LazyLock::new(|| {
    let mut turns = [None; 25];
    for (rays, turn) in turns.iter_mut().enumerate().skip(2).step_by(2) {
        *turn = Some((2.0 * CONE_HALF / rays as f64).sin_cos());
    }
    turns
});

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

impl OccupancyMap {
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
