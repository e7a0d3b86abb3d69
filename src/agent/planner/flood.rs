//! The frontier check: whether the unknown region behind a frontier cell is large enough to lead
//! somewhere (`PlanTuning::frontier_min_unknown`), by a bounded flood fill shared by one search.

use super::search::NEIGHBOURS;
use crate::agent::map::{Cell, OccupancyMap};

/// Scratch space of the frontier check: which unknown cells have been classified, per search.
#[derive(Debug, Clone, Default)]
pub(super) struct Flood {
    /// Per map cell: the search generation that classified it, shifted left once, plus 1 when
    /// it leads somewhere.
    stamp: Vec<u32>,
    generation: u32,
    queue: Vec<(Cell, usize)>,
}

impl Flood {
    /// Start a new search: every earlier classification is forgotten.
    pub(super) fn reset(&mut self) {
        self.generation = self.generation.wrapping_add(1);
    }

    /// Whether at least `limit` unknown cells are reachable from `frontier` through unknown
    /// cells that touch no solid obstacle (a bounded 4-connected flood fill; its verdict holds
    /// for every cell it visited, so each pocket is filled once per search, and `limit` must
    /// stay the same within one).
    pub(super) fn leads_somewhere(
        &mut self,
        map: &OccupancyMap,
        frontier: Cell,
        limit: usize,
    ) -> bool {
        if limit == 0 {
            return true;
        }
        let Some(first) = map.slot(frontier) else {
            return false;
        };
        // Sized on first use (searches that never ask cost nothing); a wrapped generation
        // starts the stamps afresh. Zeroed memory comes untouched from the system: only the
        // pages the floods stamp take up room.
        let n = (map.side() * map.side()) as usize;
        if self.stamp.len() != n || self.generation == 0 || self.generation > u32::MAX / 2 {
            self.stamp = vec![0; n];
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
