//! The cost field: one clearance cost factor per grid cell, kept up to date with the map's change
//! log (recomputed only around cells whose class changed), and copied into each search's window.
//!
//! A factor of 1 (no obstacle within reach: most of the grid) is stored as 0, so a new field is
//! zeroed memory, which the system hands out untouched: only the rows near obstacles take room.

use super::search::NO_PARENT;
use super::window::Window;
use super::{PlanTuning, Planner};
use crate::agent::map::{Cell, OccupancyMap};

/// How the field stores a factor of 1 (every factor is at least 1).
const FREE: f32 = 0.0;

/// The factor a field cell stores.
fn factor_of(stored: f32) -> f32 {
    if stored == FREE { 1.0 } else { stored }
}

/// What the cost field was computed for.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FieldKey {
    map: u64,
    side: i32,
    cell: f64,
    occupied_at: i8,
    solid_at: i8,
    clearance: [f64; 5],
}

impl Planner {
    /// Reset the scratch arrays to the window and fill its cost factors from the field.
    pub(super) fn prepare(&mut self, map: &OccupancyMap, window: &Window, t: &PlanTuning) {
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
                Some(cells) => self.factor.extend(cells.iter().map(|&v| factor_of(v))),
                None => self
                    .factor
                    .resize(self.factor.len() + window.width as usize, 1.0),
            }
        }
        if t.unknown_weight != 1.0 {
            self.weigh_unknown(map, window, t.unknown_weight as f32);
        }
    }

    /// Multiply the factor of every unobserved cell of the window by `weight`.
    fn weigh_unknown(&mut self, map: &OccupancyMap, window: &Window, weight: f32) {
        let width = window.width as usize;
        for (i, factor) in self.factor.iter_mut().enumerate() {
            let cell = (
                window.lo.0 + (i % width) as i32,
                window.lo.1 + (i / width) as i32,
            );
            if !map.observed(cell) {
                *factor *= weight;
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
            self.field = vec![FREE; (side * side) as usize];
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
                row.fill(FREE);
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
                    let own = factor_of(*f).max(if solid { f32::INFINITY } else { weak_own });
                    *f = if own == 1.0 { FREE } else { own };
                }
                for &(dx, dy, solid_factor, weak_factor) in &self.kernel {
                    let (nx, ny) = (x + dx, y + dy);
                    if !(lo.0..=hi.0).contains(&nx) || !(lo.1..=hi.1).contains(&ny) {
                        continue;
                    }
                    let factor = if solid { solid_factor } else { weak_factor };
                    if let Some(f) = self.field.get_mut(slot((nx, ny)))
                        && factor_of(*f) < factor
                    {
                        *f = factor;
                    }
                }
            }
        }
    }
}
