//! The maze: a cell grid laid out in the lab, a randomized spanning tree with loops, and its
//! standing edges as wall rectangles.

use std::ops::RangeInclusive;

use rand::RngExt;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::{LabGenConfig, LabGenError, SIZE_STEP, quantize};
use crate::protocol::Wall;

/// The maze of one lab: its cells' edges, their layout and the values drawn for them.
pub(super) struct Maze {
    pub(super) edges: Edges,
    pub(super) layout: Layout,
    pub(super) cell_size: f64,
    pub(super) thickness: f64,
    pub(super) high_walls: bool,
    pub(super) cols: usize,
    pub(super) rows: usize,
}

impl Maze {
    /// Draws the cell size, wall thickness and wall height, lays the cells out in the
    /// (quantized) lab, then carves a randomized depth-first spanning tree and removes the
    /// configured fraction of the walls left standing (loops and rooms).
    pub(super) fn draw(rng: &mut ChaCha8Rng, config: &LabGenConfig) -> Result<Maze, LabGenError> {
        let (width, height) = (quantize(config.width), quantize(config.height));
        let cell_size = draw_size(rng, &config.cell_size);
        let thickness = draw_size(rng, &config.wall_thickness);
        let high_walls = rng.random_bool(config.high_wall_probability);
        let cols = (width / cell_size).floor() as usize;
        let rows = (height / cell_size).floor() as usize;
        if cols == 0 || rows == 0 || cols * rows < 2 {
            return Err(LabGenError::TooSmall {
                width,
                height,
                cell_size,
                cols,
                rows,
            });
        }
        let layout = Layout {
            xs: lines(width, cols, cell_size),
            ys: lines(height, rows, cell_size),
            thickness,
            width,
            height,
        };
        let mut maze = Maze {
            edges: Edges::full(cols, rows),
            layout,
            cell_size,
            thickness,
            high_walls,
            cols,
            rows,
        };
        maze.carve_tree(rng);
        maze.open_loops(rng, config.removed_wall_fraction);
        Ok(maze)
    }

    /// Randomized depth-first spanning tree from a random cell: every cell reachable.
    fn carve_tree(&mut self, rng: &mut ChaCha8Rng) {
        let root = rng.random_range(0..self.cells());
        let root = self.cell_of(root);
        self.edges.carve_tree(rng, &[root], &|_| true);
    }

    /// Removes `fraction` of the standing internal walls, drawn at random: loops and rooms.
    fn open_loops(&mut self, rng: &mut ChaCha8Rng, fraction: f64) {
        self.edges.open_fraction(rng, fraction, &|_| true);
    }

    /// The number of cells.
    pub(super) fn cells(&self) -> usize {
        self.cols * self.rows
    }

    /// The cell of index `k` (`j·cols + i`).
    pub(super) fn cell_of(&self, k: usize) -> (usize, usize) {
        (k % self.cols, k / self.cols)
    }

    /// The index of cell (i, j).
    pub(super) fn index(&self, (i, j): (usize, usize)) -> usize {
        j * self.cols + i
    }

    /// The centre of cell `k`.
    pub(super) fn centre(&self, k: usize) -> (f64, f64) {
        self.layout.centre(self.cell_of(k))
    }

    /// The distance from cell `k`'s centre to the nearest side of the lab: the largest disc
    /// centred there that stays inside.
    pub(super) fn room(&self, k: usize) -> f64 {
        let (x, y) = self.centre(k);
        x.min(self.layout.width - x)
            .min(y)
            .min(self.layout.height - y)
    }
}

/// A value of `range` on a multiple of [`SIZE_STEP`] (clamped into the range).
fn draw_size(rng: &mut ChaCha8Rng, range: &RangeInclusive<f64>) -> f64 {
    let (lo, hi) = (*range.start(), *range.end());
    let value = if lo < hi {
        rng.random_range(lo..=hi)
    } else {
        lo
    };
    quantize(((value / SIZE_STEP).round() * SIZE_STEP).clamp(lo, hi))
}

/// Grid lines along one axis: `cells + 1` coordinates, the first 0 and the last `side`, the
/// interior ones `c` apart and centred.
fn lines(side: f64, cells: usize, c: f64) -> Vec<f64> {
    let origin = (side - cells as f64 * c) / 2.0;
    (0..=cells)
        .map(|i| match i {
            0 => 0.0,
            i if i == cells => side,
            i => quantize(origin + i as f64 * c),
        })
        .collect()
}

/// The maze's walls as cell edges: `vertical[i][j]` is the edge on x-line i (1..cols) beside
/// row j, `horizontal[j][i]` the edge on y-line j (1..rows) beside column i. Index 0 unused.
#[derive(Clone)]
pub(super) struct Edges {
    cols: usize,
    rows: usize,
    vertical: Vec<Vec<bool>>,
    horizontal: Vec<Vec<bool>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Edge {
    /// x-line i, row j.
    Vertical(usize, usize),
    /// y-line j, column i.
    Horizontal(usize, usize),
}

impl Edge {
    /// The two cells the edge lies between (west or south first).
    pub(super) fn cells(self) -> ((usize, usize), (usize, usize)) {
        match self {
            Edge::Vertical(i, j) => ((i - 1, j), (i, j)),
            Edge::Horizontal(j, i) => ((i, j - 1), (i, j)),
        }
    }
}

impl Edges {
    pub(super) fn full(cols: usize, rows: usize) -> Edges {
        Edges {
            cols,
            rows,
            vertical: vec![vec![true; rows]; cols],
            horizontal: vec![vec![true; cols]; rows],
        }
    }

    /// The grid's columns and rows of cells.
    pub(super) fn size(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    pub(super) fn present(&self, edge: Edge) -> bool {
        match edge {
            Edge::Vertical(i, j) => self.vertical[i][j],
            Edge::Horizontal(j, i) => self.horizontal[j][i],
        }
    }

    pub(super) fn remove(&mut self, edge: Edge) {
        match edge {
            Edge::Vertical(i, j) => self.vertical[i][j] = false,
            Edge::Horizontal(j, i) => self.horizontal[j][i] = false,
        }
    }

    /// Every internal edge still standing, in a fixed order.
    fn standing(&self) -> Vec<Edge> {
        let vertical = (1..self.cols)
            .flat_map(|i| (0..self.rows).map(move |j| Edge::Vertical(i, j)))
            .filter(|e| self.present(*e));
        let horizontal = (1..self.rows)
            .flat_map(|j| (0..self.cols).map(move |i| Edge::Horizontal(j, i)))
            .filter(|e| self.present(*e));
        vertical.chain(horizontal).collect()
    }

    /// The neighbours of cell (i, j) with the edge between.
    pub(super) fn neighbours(&self, i: usize, j: usize) -> Vec<((usize, usize), Edge)> {
        let mut out = Vec::with_capacity(4);
        if i > 0 {
            out.push(((i - 1, j), Edge::Vertical(i, j)));
        }
        if i + 1 < self.cols {
            out.push(((i + 1, j), Edge::Vertical(i + 1, j)));
        }
        if j > 0 {
            out.push(((i, j - 1), Edge::Horizontal(j, i)));
        }
        if j + 1 < self.rows {
            out.push(((i, j + 1), Edge::Horizontal(j + 1, i)));
        }
        out
    }

    /// Randomized depth-first carving from `roots` (already part of the maze, the last one first)
    /// into the cells not reached yet, through the edges `allowed` lets go: a spanning forest of
    /// every cell those edges join to a root.
    pub(super) fn carve_tree(
        &mut self,
        rng: &mut ChaCha8Rng,
        roots: &[(usize, usize)],
        allowed: &dyn Fn(Edge) -> bool,
    ) {
        let cols = self.cols;
        let mut visited = vec![false; self.cols * self.rows];
        for &(i, j) in roots {
            visited[j * cols + i] = true;
        }
        let mut stack = roots.to_vec();
        while let Some(&(i, j)) = stack.last() {
            let fresh: Vec<((usize, usize), Edge)> = self
                .neighbours(i, j)
                .into_iter()
                .filter(|((ni, nj), edge)| !visited[nj * cols + ni] && allowed(*edge))
                .collect();
            if fresh.is_empty() {
                stack.pop();
                continue;
            }
            let ((ni, nj), edge) = fresh[rng.random_range(0..fresh.len())];
            self.remove(edge);
            visited[nj * cols + ni] = true;
            stack.push((ni, nj));
        }
    }

    /// Removes `fraction` of the standing internal walls that `allowed` lets go, drawn at
    /// random: loops and rooms.
    pub(super) fn open_fraction(
        &mut self,
        rng: &mut ChaCha8Rng,
        fraction: f64,
        allowed: &dyn Fn(Edge) -> bool,
    ) {
        let mut standing: Vec<Edge> = self
            .standing()
            .into_iter()
            .filter(|e| allowed(*e))
            .collect();
        standing.shuffle(rng);
        let removed = (fraction * standing.len() as f64).round() as usize;
        for &edge in standing.iter().take(removed) {
            self.remove(edge);
        }
    }

    /// The edge between two neighbouring cells, if they are neighbours inside the grid.
    pub(super) fn between(&self, a: (usize, usize), b: (usize, usize)) -> Option<Edge> {
        self.neighbours(a.0, a.1)
            .into_iter()
            .find(|(cell, _)| *cell == b)
            .map(|(_, edge)| edge)
    }

    /// These edges less those whose wall rectangle comes within `radius` of `centre` (a small
    /// margin against rounding).
    pub(super) fn cleared(&self, layout: &Layout, centre: (f64, f64), radius: f64) -> Edges {
        let mut opened = self.clone();
        for edge in self.standing() {
            if rectangle_distance(layout.rectangle(edge, edge), centre) < radius + 1e-3 {
                opened.remove(edge);
            }
        }
        opened
    }

    /// Maze steps from `from` to every cell (`usize::MAX` if unreachable), indexed `j·cols + i`.
    pub(super) fn distances(&self, from: (usize, usize)) -> Vec<usize> {
        let mut dist = vec![usize::MAX; self.cols * self.rows];
        let mut queue = std::collections::VecDeque::new();
        dist[from.1 * self.cols + from.0] = 0;
        queue.push_back(from);
        while let Some((i, j)) = queue.pop_front() {
            let d = dist[j * self.cols + i];
            for ((ni, nj), edge) in self.neighbours(i, j) {
                let slot = &mut dist[nj * self.cols + ni];
                if !self.present(edge) && *slot == usize::MAX {
                    *slot = d + 1;
                    queue.push_back((ni, nj));
                }
            }
        }
        dist
    }
}

/// Geometry of the cell grid in lab coordinates.
pub(super) struct Layout {
    xs: Vec<f64>,
    ys: Vec<f64>,
    thickness: f64,
    pub(super) width: f64,
    pub(super) height: f64,
}

impl Layout {
    /// The centre of cell (i, j).
    pub(super) fn centre(&self, (i, j): (usize, usize)) -> (f64, f64) {
        (
            quantize((self.xs[i] + self.xs[i + 1]) / 2.0),
            quantize((self.ys[j] + self.ys[j + 1]) / 2.0),
        )
    }

    /// The rectangle (x0, y0, x1, y1) of the edges from `first` to `last` along one grid line.
    fn rectangle(&self, first: Edge, last: Edge) -> (f64, f64, f64, f64) {
        let half = self.thickness / 2.0;
        let (x0, y0, x1, y1) = match (first, last) {
            (Edge::Vertical(i, j0), Edge::Vertical(_, j1)) => (
                self.xs[i] - half,
                self.ys[j0] - half,
                self.xs[i] + half,
                self.ys[j1 + 1] + half,
            ),
            (Edge::Horizontal(j, i0), Edge::Horizontal(_, i1)) => (
                self.xs[i0] - half,
                self.ys[j] - half,
                self.xs[i1 + 1] + half,
                self.ys[j] + half,
            ),
            // Callers always pass two edges of one line.
            _ => (0.0, 0.0, 0.0, 0.0),
        };
        (
            quantize(x0.max(0.0)),
            quantize(y0.max(0.0)),
            quantize(x1.min(self.width)),
            quantize(y1.min(self.height)),
        )
    }
}

/// The distance from a point to a rectangle (x0, y0, x1, y1); 0 inside.
pub(super) fn rectangle_distance(
    (x0, y0, x1, y1): (f64, f64, f64, f64),
    (px, py): (f64, f64),
) -> f64 {
    let dx = (x0 - px).max(px - x1).max(0.0);
    let dy = (y0 - py).max(py - y1).max(0.0);
    dx.hypot(dy)
}

/// Merge runs of standing edges along every grid line into wall rectangles.
pub(super) fn walls_of(edges: &Edges, layout: &Layout, height: f64) -> Vec<Wall> {
    let mut runs: Vec<(Edge, Edge)> = Vec::new();
    let mut along = |line: Vec<Edge>| {
        let mut open: Option<(Edge, Edge)> = None;
        for edge in line {
            if edges.present(edge) {
                open = Some(match open {
                    Some((first, _)) => (first, edge),
                    None => (edge, edge),
                });
            } else if let Some(run) = open.take() {
                runs.push(run);
            }
        }
        if let Some(run) = open {
            runs.push(run);
        }
    };
    for i in 1..edges.cols {
        along((0..edges.rows).map(|j| Edge::Vertical(i, j)).collect());
    }
    for j in 1..edges.rows {
        along((0..edges.cols).map(|i| Edge::Horizontal(j, i)).collect());
    }
    runs.into_iter()
        .map(|(first, last)| {
            let (x0, y0, x1, y1) = layout.rectangle(first, last);
            Wall {
                height,
                corners: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
            }
        })
        .collect()
}
