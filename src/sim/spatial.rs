//! A uniform grid over the world that answers the engine's geometric queries by looking only at
//! the walls near the query: the cells a ray crosses (in order, so a ray cast stops at its first
//! hit), the cells around a point, the cells of a box.
//!
//! Everything is registered conservatively (by its bounding box, widened by a small margin), so
//! a query over the grid sees a superset of what can matter, and every answer is computed with
//! the same per-edge arithmetic as a scan of the whole world: the results are the same.

use super::geometry::Point;

/// Compressed lists of item ids per cell (cell k's items are `ids[offsets[k]..offsets[k + 1]]`).
#[derive(Debug, Clone, Default)]
struct CellLists {
    offsets: Vec<u32>,
    ids: Vec<u32>,
}

impl CellLists {
    fn build(cells: usize, mut entries: Vec<(u32, u32)>) -> CellLists {
        entries.sort_unstable();
        let mut offsets = Vec::with_capacity(cells + 1);
        let mut ids = Vec::with_capacity(entries.len());
        let mut next = entries.iter().peekable();
        for cell in 0..cells {
            offsets.push(ids.len() as u32);
            while let Some(&&(c, id)) = next.peek() {
                if c as usize != cell {
                    break;
                }
                ids.push(id);
                next.next();
            }
        }
        offsets.push(ids.len() as u32);
        CellLists { offsets, ids }
    }

    fn of(&self, cell: usize) -> &[u32] {
        let start = self.offsets.get(cell).copied().unwrap_or(0) as usize;
        let end = self.offsets.get(cell + 1).copied().unwrap_or(0) as usize;
        self.ids.get(start..end).unwrap_or(&[])
    }
}

/// An inclusive range of cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellRange {
    i0: usize,
    i1: usize,
    j0: usize,
    j1: usize,
}

/// The grid: edges, corners and wall polygons by cell.
#[derive(Debug, Clone)]
pub struct SpatialGrid {
    origin: Point,
    cell: f64,
    nx: usize,
    ny: usize,
    /// How much every registered box is widened.
    margin: f64,
    edges: CellLists,
    corners: CellLists,
    walls: CellLists,
}

/// ⌊v⌋ without a libm call (exact for |v| < 2⁶³; NaN gives 0, which callers reject first).
fn floor(v: f64) -> f64 {
    let t = v as i64 as f64;
    if t > v { t - 1.0 } else { t }
}

/// Cells at most per side; a huge lab gets bigger cells instead of more.
const MAX_CELLS_PER_SIDE: f64 = 512.0;

impl SpatialGrid {
    /// `edges` and `corners` are indexed by the caller's ids (their position in the slices);
    /// `walls` are bounding boxes (min, max) of polygons, by id.
    pub fn new(
        lab_width: f64,
        lab_height: f64,
        edges: &[(Point, Point)],
        corners: &[Point],
        walls: &[(Point, Point)],
    ) -> SpatialGrid {
        let mut min = Point::new(0.0, 0.0);
        let mut max = Point::new(lab_width, lab_height);
        let mut extend = |p: Point| {
            if p.x.is_finite() && p.y.is_finite() {
                min = Point::new(min.x.min(p.x), min.y.min(p.y));
                max = Point::new(max.x.max(p.x), max.y.max(p.y));
            }
        };
        edges.iter().for_each(|&(a, b)| {
            extend(a);
            extend(b);
        });
        corners.iter().copied().for_each(&mut extend);
        walls.iter().for_each(|&(a, b)| {
            extend(a);
            extend(b);
        });
        let extent = (max.x - min.x).max(max.y - min.y).max(1.0);
        let cell = (extent / MAX_CELLS_PER_SIDE).max(1.0);
        let margin = 1e-6 + 1e-9 * extent;
        let origin = Point::new(min.x - cell, min.y - cell);
        let nx = (((max.x - origin.x) / cell).floor() as usize).saturating_add(2);
        let ny = (((max.y - origin.y) / cell).floor() as usize).saturating_add(2);
        let mut grid = SpatialGrid {
            origin,
            cell,
            nx,
            ny,
            margin,
            edges: CellLists::default(),
            corners: CellLists::default(),
            walls: CellLists::default(),
        };
        let cells = nx * ny;
        let mut entries = Vec::new();
        for (id, &(a, b)) in edges.iter().enumerate() {
            let lo = Point::new(a.x.min(b.x), a.y.min(b.y));
            let hi = Point::new(a.x.max(b.x), a.y.max(b.y));
            grid.register(lo, hi, id, &mut entries);
        }
        grid.edges = CellLists::build(cells, std::mem::take(&mut entries));
        for (id, &c) in corners.iter().enumerate() {
            // A corner belongs to the one cell that holds it: no corner is seen twice.
            if let Some(cell) = grid.cell_index(c) {
                entries.push((cell as u32, id as u32));
            }
        }
        grid.corners = CellLists::build(cells, std::mem::take(&mut entries));
        for (id, &(lo, hi)) in walls.iter().enumerate() {
            grid.register(lo, hi, id, &mut entries);
        }
        grid.walls = CellLists::build(cells, entries);
        grid
    }

    /// Whether the grid covers the world with finite cells (walls with absurd coordinates can
    /// make the extent infinite; then the caller must scan instead).
    pub fn is_sound(&self) -> bool {
        self.cell.is_finite() && self.origin.x.is_finite() && self.origin.y.is_finite()
    }

    fn register(&self, lo: Point, hi: Point, id: usize, entries: &mut Vec<(u32, u32)>) {
        if let Some(range) = self.range(lo, hi) {
            for cell in self.cells(range) {
                entries.push((cell as u32, id as u32));
            }
        }
    }

    fn coords(&self, p: Point) -> Option<(usize, usize)> {
        // Non-negative on the grid, where truncation is the floor.
        let fx = (p.x - self.origin.x) / self.cell;
        let fy = (p.y - self.origin.y) / self.cell;
        if fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64 {
            Some((fx as usize, fy as usize))
        } else {
            None
        }
    }

    fn cell_index(&self, p: Point) -> Option<usize> {
        self.coords(p).map(|(i, j)| j * self.nx + i)
    }

    /// The cells meeting the box `lo`–`hi` widened by the margin, clipped to the grid; `None`
    /// when the box misses the grid (then nothing registered is near it).
    pub fn range(&self, lo: Point, hi: Point) -> Option<CellRange> {
        let clip = |v: f64, origin: f64, n: usize| -> f64 {
            let cells = (v - origin) / self.cell;
            if cells.is_nan() {
                return f64::NAN;
            }
            floor(cells.clamp(-1.0, n as f64))
        };
        let i0 = clip(lo.x - self.margin, self.origin.x, self.nx);
        let i1 = clip(hi.x + self.margin, self.origin.x, self.nx);
        let j0 = clip(lo.y - self.margin, self.origin.y, self.ny);
        let j1 = clip(hi.y + self.margin, self.origin.y, self.ny);
        // NaN fails every comparison: no range.
        let inside = i1 >= 0.0
            && j1 >= 0.0
            && i0 < self.nx as f64
            && j0 < self.ny as f64
            && i0 <= i1
            && j0 <= j1;
        if !inside {
            return None;
        }
        Some(CellRange {
            i0: i0.max(0.0) as usize,
            i1: (i1 as usize).min(self.nx - 1),
            j0: j0.max(0.0) as usize,
            j1: (j1 as usize).min(self.ny - 1),
        })
    }

    /// Every cell of the grid.
    pub fn all(&self) -> CellRange {
        CellRange {
            i0: 0,
            i1: self.nx - 1,
            j0: 0,
            j1: self.ny - 1,
        }
    }

    pub fn cells(&self, range: CellRange) -> impl Iterator<Item = usize> + '_ {
        (range.j0..=range.j1).flat_map(move |j| (range.i0..=range.i1).map(move |i| j * self.nx + i))
    }

    pub fn edges_in(&self, cell: usize) -> &[u32] {
        self.edges.of(cell)
    }

    pub fn corners_in(&self, cell: usize) -> &[u32] {
        self.corners.of(cell)
    }

    /// Walls (by id) whose box may hold `p`.
    pub fn walls_at(&self, p: Point) -> &[u32] {
        match self.cell_index(p) {
            Some(cell) => self.walls.of(cell),
            None => &[],
        }
    }

    /// Walk the cells the ray `p + t·d` (t ≥ 0) crosses, nearest first, calling
    /// `visit(cell, t_exit)` with the ray parameter at which the ray leaves the cell; `visit`
    /// returns true to stop. Returns false (and visits nothing) when `p` is off the grid.
    ///
    /// A hit at parameter t lies in a cell visited no later than the one whose `t_exit` is the
    /// first ≥ t (up to rounding, which the registration margin absorbs), so a caller may stop
    /// once its nearest hit so far is below `t_exit`.
    pub fn walk_ray(&self, p: Point, d: Point, mut visit: impl FnMut(usize, f64) -> bool) -> bool {
        let Some((mut i, mut j)) = self.coords(p) else {
            return false;
        };
        let axis = |pos: f64, dir: f64, origin: f64, index: usize| -> (isize, f64, f64) {
            if dir > 0.0 {
                let boundary = origin + (index + 1) as f64 * self.cell;
                (1, (boundary - pos) / dir, self.cell / dir)
            } else if dir < 0.0 {
                let boundary = origin + index as f64 * self.cell;
                (-1, (boundary - pos) / dir, -self.cell / dir)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (step_i, mut next_x, delta_x) = axis(p.x, d.x, self.origin.x, i);
        let (step_j, mut next_y, delta_y) = axis(p.y, d.y, self.origin.y, j);
        loop {
            let t_exit = next_x.min(next_y);
            if visit(j * self.nx + i, t_exit) {
                return true;
            }
            if next_x < next_y {
                let Some(n) = i.checked_add_signed(step_i).filter(|&n| n < self.nx) else {
                    return true;
                };
                i = n;
                next_x += delta_x;
            } else {
                if step_j == 0 {
                    return true;
                }
                let Some(n) = j.checked_add_signed(step_j).filter(|&n| n < self.ny) else {
                    return true;
                };
                j = n;
                next_y += delta_y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_with_edge(a: Point, b: Point) -> SpatialGrid {
        SpatialGrid::new(10.0, 10.0, &[(a, b)], &[a], &[])
    }

    #[test]
    fn a_ray_visits_cells_in_order_until_told_to_stop() {
        let grid = grid_with_edge(Point::new(7.5, 0.0), Point::new(7.5, 10.0));
        let mut exits = Vec::new();
        grid.walk_ray(Point::new(0.5, 0.5), Point::new(1.0, 0.0), |cell, t| {
            exits.push(t);
            !grid.edges_in(cell).is_empty()
        });
        // Cells of size 1 from x = −1: the ray leaves them at x = 1, 2, …, 7, 8; the edge at
        // x = 7.5 is in the cell 7 ≤ x < 8.
        assert_eq!(exits, vec![0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5]);
    }

    #[test]
    fn registration_is_by_widened_box() {
        let grid = grid_with_edge(Point::new(2.0, 2.0), Point::new(4.0, 2.0));
        // y = 2 is a cell boundary: both rows hold the edge, thanks to the margin.
        let range = grid
            .range(Point::new(3.0, 1.5), Point::new(3.0, 1.5))
            .unwrap();
        let below: Vec<usize> = grid.cells(range).collect();
        assert_eq!(grid.edges_in(below[0]), &[0]);
        let range = grid
            .range(Point::new(3.0, 2.5), Point::new(3.0, 2.5))
            .unwrap();
        let above: Vec<usize> = grid.cells(range).collect();
        assert_eq!(grid.edges_in(above[0]), &[0]);
        assert_eq!(
            grid.range(Point::new(50.0, 50.0), Point::new(60.0, 60.0)),
            None
        );
        assert!(grid.walls_at(Point::new(-30.0, 3.0)).is_empty());
    }

    #[test]
    fn absurd_coordinates_make_an_unsound_grid_not_a_panic() {
        let far = Point::new(-1e308, 1e308);
        let grid = grid_with_edge(far, Point::new(1e308, -1e308));
        assert!(!grid.is_sound());
        assert!(!grid.walk_ray(Point::new(1.0, 1.0), Point::new(1.0, 0.0), |_, _| true));
        assert!(grid_with_edge(Point::new(1.0, 1.0), Point::new(2.0, 1.0)).is_sound());
    }
}
