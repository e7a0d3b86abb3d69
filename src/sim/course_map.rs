//! The ground-truth files of the course challenges (`tests/fixtures/challenges/README.md`):
//! `mapping.out` (MAPPING, `--scoring 2`) and `planning.out` (PLANNING, `--scoring 3`), written at
//! the first running step, byte for byte as the reference writes them.
//!
//! The lab's 2 × 2 cells are drawn on (2W − 1) columns × (2H − 1) lines (55 × 27 for 28 × 14:
//! room for the lab on either side) **centred on the start cell** of grid position 1: cell centres reachable from the start are
//! `X` (the start `I`, or in planning `0` and target k's cell the digit k); between neighbouring
//! centres `X` where the way is open, `|` (east–west) or `-` (north–south) where a wall cuts it,
//! space where no reachable cell touches it; corners and everything else are spaces. Planning
//! adds the best closed tour from target 0 through every target (` 0 1 2 0`) and its length with
//! six decimals, when there is more than one target and every target can be reached.

use std::collections::VecDeque;

use super::geometry::{Point, WorldGeometry};
use super::scoring::best_tour;

/// Side of a course cell.
const CELL: f64 = 2.0;

type Cell = (i64, i64);

/// The lab's cells and which links between neighbours are open.
struct Cells<'a> {
    geometry: &'a WorldGeometry,
    cols: i64,
    rows: i64,
}

impl Cells<'_> {
    fn inside(&self, (i, j): Cell) -> bool {
        (0..self.cols).contains(&i) && (0..self.rows).contains(&j)
    }

    fn centre((i, j): Cell) -> Point {
        Point::new((i as f64 + 0.5) * CELL, (j as f64 + 0.5) * CELL)
    }

    /// Both cells in the lab and no solid wall (other than the border) on the segment between
    /// their centres.
    fn open(&self, a: Cell, b: Cell) -> bool {
        if !(self.inside(a) && self.inside(b)) {
            return false;
        }
        let (pa, pb) = (Cells::centre(a), Cells::centre(b));
        self.geometry
            .solid_walls()
            .filter(|w| !w.is_border)
            .all(|w| !w.crosses_segment(pa, pb) && !w.contains(pa) && !w.contains(pb))
    }

    /// Steps from `from` to every cell (`None`: unreachable), breadth first over open links.
    fn steps_from(&self, from: Cell) -> Vec<Option<u32>> {
        let index = |(i, j): Cell| (j * self.cols + i) as usize;
        let mut steps = vec![None; (self.cols * self.rows).max(0) as usize];
        if !self.inside(from) {
            return steps;
        }
        steps[index(from)] = Some(0);
        let mut queue = VecDeque::from([from]);
        while let Some(at) = queue.pop_front() {
            let d = steps[index(at)].unwrap_or(0);
            for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let next = (at.0 + di, at.1 + dj);
                if self.open(at, next) && steps[index(next)].is_none() {
                    steps[index(next)] = Some(d + 1);
                    queue.push_back(next);
                }
            }
        }
        steps
    }

    fn steps_to(&self, steps: &[Option<u32>], (i, j): Cell) -> Option<u32> {
        self.inside((i, j))
            .then(|| steps.get((j * self.cols + i) as usize).copied().flatten())
            .flatten()
    }
}

fn cell_of(p: Point) -> Cell {
    ((p.x / CELL).floor() as i64, (p.y / CELL).floor() as i64)
}

/// The file of a MAPPING (`planning` false) or PLANNING run: the map, and for planning the tour.
pub fn course_map(
    geometry: &WorldGeometry,
    start: Point,
    targets: &[Point],
    planning: bool,
) -> String {
    let cells = Cells {
        geometry,
        cols: ((geometry.width / CELL).floor() as i64).clamp(1, 1 << 12),
        rows: ((geometry.height / CELL).floor() as i64).clamp(1, 1 << 12),
    };
    let start_cell = cell_of(start);
    let reach = cells.steps_from(start_cell);
    let reachable = |c: Cell| cells.steps_to(&reach, c).is_some();
    let target_cells: Vec<Cell> = targets.iter().map(|&t| cell_of(t)).collect();
    let cell_mark = |c: Cell| {
        if !reachable(c) {
            return ' ';
        }
        match target_cells.iter().position(|&t| t == c) {
            Some(k) if planning => char::from_digit((k % 10) as u32, 10).unwrap_or('X'),
            _ if c == start_cell && !planning => 'I',
            _ => 'X',
        }
    };
    let link_mark =
        |a: Cell, b: Cell, wall: char| match (reachable(a) || reachable(b), cells.open(a, b)) {
            (false, _) => ' ',
            (true, true) => 'X',
            (true, false) => wall,
        };
    // Room for the lab on either side of the start, wherever in the lab it is.
    let (width, height) = (4 * cells.cols - 1, 4 * cells.rows - 1);
    let mut text = String::new();
    for line in 0..height {
        let hy = (2 * cells.rows - 1) - line;
        for column in 0..width {
            let hx = column - (2 * cells.cols - 1);
            let at = |h: i64, s: i64| s + h.div_euclid(2);
            let c = match (hx.rem_euclid(2), hy.rem_euclid(2)) {
                (0, 0) => cell_mark((at(hx, start_cell.0), at(hy, start_cell.1))),
                (1, 0) => {
                    let west = (at(hx, start_cell.0), at(hy, start_cell.1));
                    link_mark(west, (west.0 + 1, west.1), '|')
                }
                (0, 1) => {
                    let south = (at(hx, start_cell.0), at(hy, start_cell.1));
                    link_mark(south, (south.0, south.1 + 1), '-')
                }
                _ => ' ',
            };
            text.push(c);
        }
        text.push('\n');
    }
    if planning
        && target_cells.len() > 1
        && let Some((tour, steps)) = best_tour(&target_cells, cells.cols, cells.rows, &|a, b| {
            cells.open(a, b)
        })
    {
        for k in &tour {
            text.push_str(&format!(" {k}"));
        }
        text.push('\n');
        text.push_str(&format!("{:.6}\n", f64::from(steps) * CELL));
    }
    text
}
