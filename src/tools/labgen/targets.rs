//! Where the first start, the home area and the beacon targets go in a maze.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::maze::{Edges, Maze};
use super::{
    HOME_START_MAX, Home, LabGenConfig, LabGenError, Placed, START_TARGET_CLEARANCE, TARGET_GAP,
};

/// The first start: a random cell; with a home area (its radius drawn), a random cell with room
/// for the home's disc inside the lab (the next smaller radius of the list when none has room
/// for the one drawn), and the disc is cleared of walls.
pub(super) fn first_start(
    rng: &mut ChaCha8Rng,
    maze: &mut Maze,
    home_drawn: Option<f64>,
    config: &LabGenConfig,
) -> Result<((usize, usize), Option<Home>), LabGenError> {
    let cells = maze.cells();
    let Some(drawn) = home_drawn else {
        return Ok((maze.cell_of(rng.random_range(0..cells)), None));
    };
    let mut radii: Vec<f64> = config
        .home_radii
        .iter()
        .copied()
        .filter(|r| *r <= drawn)
        .collect();
    radii.sort_by(f64::total_cmp);
    let mut found = None;
    for &radius in radii.iter().rev() {
        let candidates: Vec<usize> = (0..cells).filter(|&k| maze.room(k) >= radius).collect();
        if !candidates.is_empty() {
            found = Some((candidates[rng.random_range(0..candidates.len())], radius));
            break;
        }
    }
    let Some((k, radius)) = found else {
        return Err(LabGenError::NoRoomForHome {
            radius: radii.first().copied().unwrap_or(drawn),
            width: maze.layout.width,
            height: maze.layout.height,
            cell_size: maze.cell_size,
        });
    };
    let centre = maze.centre(k);
    maze.edges = maze.edges.cleared(&maze.layout, centre, radius);
    Ok((maze.cell_of(k), Some((centre, radius))))
}

/// Beacon targets, each with its radius drawn first. Target 0 is the cell farthest (in maze
/// steps, after clearing its disc, which may open shortcuts) from the first start among the
/// cells with room for the disc inside the lab (ties drawn); each later one is the cell farthest
/// from the nearest of the first start and the targets placed, among the cells whose disc also
/// keeps [`TARGET_GAP`] from theirs and from the home's, and whose disc leaves the first start
/// clear ([`START_TARGET_CLEARANCE`]) for a start. Later targets, and every target of a lab with
/// a home area, are first sought among the far cells only ([`Siting::far`]). When no cell
/// qualifies for the radius drawn, the next smaller radius is tried; when none qualifies for
/// any, target 0 is an error and a later target is left out, with those after.
pub(super) fn beacon_targets(
    rng: &mut ChaCha8Rng,
    maze: &mut Maze,
    first_start: (usize, usize),
    home: Option<Home>,
    count: usize,
    config: &LabGenConfig,
) -> Result<Vec<Placed>, LabGenError> {
    let mut radii: Vec<f64> = config.target_radii.clone();
    radii.sort_by(f64::total_cmp);
    let mut placed: Vec<Placed> = Vec::new();
    for b in 0..count {
        let drawn = rng.random_range(0..radii.len());
        let reach = maze
            .edges
            .distances(first_start)
            .iter()
            .filter(|d| **d != usize::MAX)
            .max()
            .copied()
            .unwrap_or(0);
        let siting = Siting {
            maze,
            first_start,
            home,
            placed: &placed,
            later: b > 0,
            reach,
        };
        match siting.choose(rng, &radii[..=drawn]) {
            Some((k, radius, opened)) => {
                let centre = maze.centre(k);
                maze.edges = opened;
                placed.push((maze.cell_of(k), centre, radius));
            }
            // Every cell is reachable, so no cell qualified for target 0 only when none has room
            // (beside the home area, if any).
            None if b == 0 => return Err(no_room_for_target(maze, home, radii[0])),
            None => break,
        }
    }
    Ok(placed)
}

/// Why target 0 found no cell with room for the smallest radius.
fn no_room_for_target(maze: &Maze, home: Option<Home>, radius: f64) -> LabGenError {
    match home {
        Some((_, home_radius)) if (0..maze.cells()).any(|k| maze.room(k) >= radius) => {
            LabGenError::NoRoomBesideHome {
                radius,
                home_radius,
            }
        }
        _ => LabGenError::NoRoomForTarget {
            radius,
            width: maze.layout.width,
            height: maze.layout.height,
            cell_size: maze.cell_size,
        },
    }
}

/// The search for one beacon target's cell, given what is placed already.
struct Siting<'a> {
    maze: &'a Maze,
    first_start: (usize, usize),
    home: Option<Home>,
    placed: &'a [Placed],
    /// Whether a target before this one is placed (this is not target 0).
    later: bool,
    /// The largest maze distance from the first start.
    reach: usize,
}

impl Siting<'_> {
    /// The cell, radius and cleared edges of the target: over the passes (far cells first,
    /// unless this is target 0 of a lab without a home area), the largest of `radii` some cell
    /// qualifies for, a cell drawn among the farthest.
    fn choose(&self, rng: &mut ChaCha8Rng, radii: &[f64]) -> Option<(usize, f64, Edges)> {
        let passes: &[bool] = if !self.later && self.home.is_none() {
            &[false]
        } else {
            &[true, false]
        };
        for &far_only in passes {
            for &radius in radii.iter().rev() {
                let mut best = self.farthest(radius, far_only);
                if !best.is_empty() {
                    let (k, opened) = best.swap_remove(rng.random_range(0..best.len()));
                    return Some((k, radius, opened));
                }
            }
        }
        None
    }

    /// The qualifying cells (room for the disc, [`Siting::apart`], [`Siting::far`] if
    /// `far_only`) at the largest maze distance from the nearest of the first start and the
    /// targets placed, each with the edges its cleared disc leaves.
    fn farthest(&self, radius: f64, far_only: bool) -> Vec<(usize, Edges)> {
        let maze = self.maze;
        let candidates: Vec<usize> = (0..maze.cells())
            .filter(|&k| maze.room(k) >= radius && self.apart(k, radius))
            .collect();
        let mut best: Vec<(usize, Edges)> = Vec::new();
        let mut best_distance = 0;
        for k in candidates {
            let opened = maze.edges.cleared(&maze.layout, maze.centre(k), radius);
            // Maze steps are symmetric: from k to the first start and the targets placed.
            let from_k = opened.distances(maze.cell_of(k));
            let d = std::iter::once(self.first_start)
                .chain(self.placed.iter().map(|p| p.0))
                .map(|cell| from_k[maze.index(cell)])
                .min()
                .unwrap_or(usize::MAX);
            if d == usize::MAX || d < best_distance {
                continue;
            }
            let steps = from_k[maze.index(self.first_start)];
            if far_only && !self.far(k, radius, steps) {
                continue;
            }
            if d > best_distance {
                best.clear();
                best_distance = d;
            }
            best.push((k, opened));
        }
        best
    }

    /// Whether cell `k`'s disc keeps [`TARGET_GAP`] from the home's and the placed targets'
    /// discs, and (for a later target) leaves the first start a start.
    fn apart(&self, k: usize, radius: f64) -> bool {
        let (x, y) = self.maze.centre(k);
        let clear =
            |(ox, oy): (f64, f64), r: f64| (x - ox).hypot(y - oy) >= radius + r + TARGET_GAP;
        let (fx, fy) = self.maze.layout.centre(self.first_start);
        let spares_first = !self.later || (x - fx).hypot(y - fy) >= radius + START_TARGET_CLEARANCE;
        spares_first
            && self.home.is_none_or(|(centre, r)| clear(centre, r))
            && self.placed.iter().all(|&(_, centre, r)| clear(centre, r))
    }

    /// Far: at least half the largest maze distance from the first start (`steps`, after
    /// clearing the candidate's disc) and, with a home area, far enough from its centre that no
    /// start around it comes near the disc.
    fn far(&self, k: usize, radius: f64, steps: usize) -> bool {
        let (x, y) = self.maze.centre(k);
        2 * steps >= self.reach
            && self.home.is_none_or(|((hx, hy), _)| {
                (x - hx).hypot(y - hy) >= HOME_START_MAX + radius + START_TARGET_CLEARANCE
            })
    }
}
