//! The start positions: cells far from the targets, or points of a lattice around a home area.

use rand::RngExt;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::maze::{Maze, rectangle_distance};
use super::{
    HOME_OUTSIDE_MARGIN, HOME_START_CLEARANCE, HOME_START_MAX, HOME_START_MIN, HOME_START_SPACING,
    LATTICE_STEP, LabGenConfig, LabGenError, Placed, REACH_RADIUS, ROBOT_RADIUS,
    START_TARGET_CLEARANCE, Sites, quantize,
};
use crate::protocol::{GridPosition, Target, Wall};

/// The start points: without a home area, the centres of [`cell_starts`]; with one, its centre
/// (position 1) and then [`home_starts`] around it.
pub(super) fn start_points(
    rng: &mut ChaCha8Rng,
    maze: &Maze,
    walls: &[Wall],
    sites: &Sites,
    config: &LabGenConfig,
) -> Result<Vec<(f64, f64)>, LabGenError> {
    Ok(match sites.home {
        None => {
            let start_cells = cell_starts(maze, sites.first_start, &sites.placed, config, rng)?;
            start_cells
                .into_iter()
                .map(|c| maze.layout.centre(c))
                .collect()
        }
        Some((centre, radius)) => {
            let mut points = vec![centre];
            points.extend(home_starts(
                rng,
                (maze.layout.width, maze.layout.height),
                walls,
                (centre, radius),
                &sites.beacon_targets(),
                config.starts - 1,
            ));
            points
        }
    })
}

/// The start positions at `points`, each with a heading in whole degrees in −180..180.
pub(super) fn headed(points: Vec<(f64, f64)>, rng: &mut ChaCha8Rng) -> Vec<GridPosition> {
    points
        .into_iter()
        .map(|(x, y)| GridPosition {
            x,
            y,
            dir_deg: f64::from(rng.random_range(-180..180i32)),
        })
        .collect()
}

/// Start cells without a home area: the first start, then cells far from their nearest target
/// (at least half the largest such maze distance) in random order, then the remaining cells in
/// random order; none in a target's cell or within its radius plus [`START_TARGET_CLEARANCE`].
fn cell_starts(
    maze: &Maze,
    first_start: (usize, usize),
    placed: &[Placed],
    config: &LabGenConfig,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<(usize, usize)>, LabGenError> {
    let cells = maze.cells();
    let cell_of = |k: usize| maze.cell_of(k);
    let mut from_target = vec![usize::MAX; cells];
    for &(cell, _, _) in placed {
        for (slot, d) in from_target.iter_mut().zip(maze.edges.distances(cell)) {
            *slot = (*slot).min(d);
        }
    }
    let reach = from_target
        .iter()
        .filter(|d| **d != usize::MAX)
        .max()
        .copied()
        .unwrap_or(0);
    let clear_of_target = |k: usize| {
        let (x, y) = maze.centre(k);
        placed
            .iter()
            .all(|&(_, (tx, ty), radius)| (x - tx).hypot(y - ty) >= radius + START_TARGET_CLEARANCE)
    };
    let in_target_cell = |k: usize| placed.iter().any(|p| p.0 == cell_of(k));
    let first_index = maze.index(first_start);
    let eligible = |k: usize| k != first_index && !in_target_cell(k) && clear_of_target(k);
    let mut far: Vec<usize> = (0..cells)
        .filter(|&k| eligible(k) && 2 * from_target[k] >= reach)
        .collect();
    let mut near: Vec<usize> = (0..cells)
        .filter(|&k| eligible(k) && 2 * from_target[k] < reach)
        .collect();
    far.shuffle(rng);
    near.shuffle(rng);
    let mut start_cells = Vec::with_capacity(config.starts.min(cells));
    if clear_of_target(first_index) && !in_target_cell(first_index) {
        start_cells.push(first_start);
    }
    start_cells.extend(far.into_iter().chain(near).map(cell_of));
    start_cells.truncate(config.starts);
    if start_cells.is_empty() {
        return Err(LabGenError::NoRoomForStarts { cells });
    }
    Ok(start_cells)
}

/// Up to `count` starts around a home area (`centre`, `radius`) besides position 1 at its centre:
/// lattice points as the module docs say, taken in random order while they keep
/// [`HOME_START_SPACING`] from the starts already taken.
fn home_starts(
    rng: &mut ChaCha8Rng,
    (width, height): (f64, f64),
    walls: &[Wall],
    (centre, radius): ((f64, f64), f64),
    targets: &[Target],
    count: usize,
) -> Vec<(f64, f64)> {
    let rects: Vec<(f64, f64, f64, f64)> = walls.iter().map(bounds).collect();
    let lattice = Lattice::new(width, height, &rects);
    let reached = lattice.reached_from(centre);
    let distance = |(ax, ay): (f64, f64), (bx, by): (f64, f64)| (ax - bx).hypot(ay - by);
    let inside = radius - ROBOT_RADIUS + HOME_OUTSIDE_MARGIN;
    let within_lab =
        |v: f64, side: f64| (HOME_START_CLEARANCE..=side - HOME_START_CLEARANCE).contains(&v);
    let mut points: Vec<(f64, f64)> = (0..lattice.free.len())
        .filter(|&k| reached[k])
        .map(|k| lattice.point(k))
        .filter(|&p| {
            let d = distance(p, centre);
            (HOME_START_MIN..=HOME_START_MAX).contains(&d)
                && d > inside
                && within_lab(p.0, width)
                && within_lab(p.1, height)
                && rects
                    .iter()
                    .all(|r| rectangle_distance(*r, p) >= HOME_START_CLEARANCE)
                && targets
                    .iter()
                    .all(|t| distance(p, (t.x, t.y)) >= t.radius + START_TARGET_CLEARANCE)
        })
        .collect();
    points.shuffle(rng);
    let mut taken: Vec<(f64, f64)> = Vec::with_capacity(count);
    for p in points {
        if taken.len() == count {
            break;
        }
        if std::iter::once(centre)
            .chain(taken.iter().copied())
            .all(|q| distance(p, q) >= HOME_START_SPACING)
        {
            taken.push(p);
        }
    }
    taken
}

/// A wall's bounding rectangle (x0, y0, x1, y1); the generated walls are rectangles.
fn bounds(wall: &Wall) -> (f64, f64, f64, f64) {
    wall.corners.iter().fold(
        (f64::MAX, f64::MAX, f64::MIN, f64::MIN),
        |(x0, y0, x1, y1), &(x, y)| (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
    )
}

/// Robot-centre points of a [`LATTICE_STEP`] lattice whose disc of [`REACH_RADIUS`] touches no
/// wall and stays inside the lab, indexed `j·nx + i` for the point (i, j)·step.
struct Lattice {
    nx: usize,
    ny: usize,
    free: Vec<bool>,
}

impl Lattice {
    fn new(width: f64, height: f64, rects: &[(f64, f64, f64, f64)]) -> Lattice {
        let nx = (width / LATTICE_STEP).round() as usize + 1;
        let ny = (height / LATTICE_STEP).round() as usize + 1;
        let mut lattice = Lattice {
            nx,
            ny,
            free: Vec::new(),
        };
        lattice.free = (0..nx * ny)
            .map(|k| {
                let (x, y) = lattice.point(k);
                x >= REACH_RADIUS
                    && x <= width - REACH_RADIUS
                    && y >= REACH_RADIUS
                    && y <= height - REACH_RADIUS
            })
            .collect();
        let index = |v: f64, n: usize| ((v / LATTICE_STEP).max(0.0) as usize).min(n - 1);
        for &rect in rects {
            let (x0, y0, x1, y1) = rect;
            let (i0, i1) = (
                index(x0 - REACH_RADIUS, nx),
                index(x1 + REACH_RADIUS + LATTICE_STEP, nx),
            );
            let (j0, j1) = (
                index(y0 - REACH_RADIUS, ny),
                index(y1 + REACH_RADIUS + LATTICE_STEP, ny),
            );
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let k = j * nx + i;
                    if rectangle_distance(rect, lattice.point(k)) < REACH_RADIUS {
                        lattice.free[k] = false;
                    }
                }
            }
        }
        lattice
    }

    fn point(&self, k: usize) -> (f64, f64) {
        (
            quantize((k % self.nx) as f64 * LATTICE_STEP),
            quantize((k / self.nx) as f64 * LATTICE_STEP),
        )
    }

    /// The free points joined to the one nearest `from` by 4-connected steps of free points
    /// (none if that one is not free).
    fn reached_from(&self, (x, y): (f64, f64)) -> Vec<bool> {
        let mut reached = vec![false; self.free.len()];
        let i = ((x / LATTICE_STEP).round().max(0.0) as usize).min(self.nx - 1);
        let j = ((y / LATTICE_STEP).round().max(0.0) as usize).min(self.ny - 1);
        let from = j * self.nx + i;
        if !self.free[from] {
            return reached;
        }
        reached[from] = true;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(k) = queue.pop_front() {
            let (i, j) = (k % self.nx, k / self.nx);
            let next = [
                (i > 0).then(|| k - 1),
                (i + 1 < self.nx).then(|| k + 1),
                (j > 0).then(|| k - self.nx),
                (j + 1 < self.ny).then(|| k + self.nx),
            ];
            for n in next.into_iter().flatten() {
                if self.free[n] && !reached[n] {
                    reached[n] = true;
                    queue.push_back(n);
                }
            }
        }
        reached
    }
}
