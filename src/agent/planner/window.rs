//! The rectangle of cells a search runs on: the observed part of the map, the start and the
//! goal, with a margin, so a search costs what the lab's size makes it, not the grid's.

use crate::agent::map::{Cell, OccupancyMap};

/// The rectangle of cells a search runs on.
#[derive(Debug, Clone, Copy)]
pub(super) struct Window {
    pub(super) lo: Cell,
    pub(super) width: i32,
    pub(super) height: i32,
}

impl Window {
    pub(super) fn index(&self, (cx, cy): Cell) -> Option<usize> {
        let (x, y) = (cx - self.lo.0, cy - self.lo.1);
        ((0..self.width).contains(&x) && (0..self.height).contains(&y))
            .then(|| (y * self.width + x) as usize)
    }

    pub(super) fn cell(&self, index: usize) -> Cell {
        let i = index as i32;
        (self.lo.0 + i % self.width, self.lo.1 + i / self.width)
    }

    pub(super) fn len(&self) -> usize {
        (self.width * self.height) as usize
    }
}

/// The observed area, the start and the goal, with a margin, clipped to the grid.
pub(super) fn window(
    map: &OccupancyMap,
    start: Cell,
    goal: Option<Cell>,
    margin: i32,
) -> Option<Window> {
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
