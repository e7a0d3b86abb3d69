//! The C1 loop of a course lab: a random simple cycle of cells through the start and its east
//! neighbour, walled so that the simulator's trace (from the start east, then at every cell
//! straight, else right, else left) follows it, and the other cells carved as a maze that joins
//! the loop only where the trace prefers the loop's own way.

use rand::RngExt;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::maze::{Edge, Edges};

type Cell = (usize, usize);
type Dir = (i64, i64);

const EAST: Dir = (1, 0);

/// The neighbour of `cell` in direction `d`, if it is inside a grid of `cols` × `rows`.
fn step((i, j): Cell, (di, dj): Dir, (cols, rows): (usize, usize)) -> Option<Cell> {
    let i = usize::try_from(i as i64 + di).ok().filter(|&i| i < cols)?;
    let j = usize::try_from(j as i64 + dj).ok().filter(|&j| j < rows)?;
    Some((i, j))
}

/// The direction from `a` to its neighbour `b`.
fn direction(a: Cell, b: Cell) -> Dir {
    (b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64)
}

/// A simple cycle of cells, `start` first and its east neighbour second (the trace's first
/// step), grown from a 2 × 2 square by bumps (an edge of the cycle replaced by a detour through
/// the two cells beside it) until it has `length` cells or no bump is found in many tries.
/// `start` must have an east neighbour and the grid at least two rows.
pub(super) fn grow_cycle(
    rng: &mut ChaCha8Rng,
    size: (usize, usize),
    start: Cell,
    length: usize,
) -> Vec<Cell> {
    let (cols, rows) = size;
    let east = (start.0 + 1, start.1);
    let side = if start.1 + 1 < rows && (start.1 == 0 || rng.random_bool(0.5)) {
        start.1 + 1
    } else {
        start.1 - 1
    };
    let mut cycle = vec![start, east, (east.0, side), (start.0, side)];
    let mut on_cycle = vec![false; cols * rows];
    for &(i, j) in &cycle {
        on_cycle[j * cols + i] = true;
    }
    let mut tries = 0;
    while cycle.len() + 2 <= length && tries < 100 * length {
        tries += 1;
        // Edge n joins cycle[n] to the next cell; edge 0 (start → east) stays.
        let n = rng.random_range(1..cycle.len());
        let (a, b) = (cycle[n], cycle[(n + 1) % cycle.len()]);
        let d = direction(a, b);
        let beside = if rng.random_bool(0.5) {
            (d.1, -d.0)
        } else {
            (-d.1, d.0)
        };
        let (Some(c), Some(e)) = (step(a, beside, size), step(b, beside, size)) else {
            continue;
        };
        if on_cycle[c.1 * cols + c.0] || on_cycle[e.1 * cols + e.0] {
            continue;
        }
        on_cycle[c.1 * cols + c.0] = true;
        on_cycle[e.1 * cols + e.0] = true;
        cycle.splice(n + 1..n + 1, [c, e]);
    }
    cycle
}

/// The edges that must stay walls for the trace to follow `cycle`: at every cell after the
/// start, the directions the trace tries before the cycle's own (straight, then right, then
/// left of the way it came in).
pub(super) fn locked_edges(edges: &Edges, cycle: &[Cell]) -> Vec<Edge> {
    let size = edges.size();
    let mut locked = Vec::new();
    for n in 1..cycle.len() {
        let (previous, at, next) = (cycle[n - 1], cycle[n], cycle[(n + 1) % cycle.len()]);
        let heading = direction(previous, at);
        let out = direction(at, next);
        let right = (heading.1, -heading.0);
        let left = (-heading.1, heading.0);
        for d in [heading, right, left] {
            if d == out {
                break;
            }
            if let Some(edge) = step(at, d, size).and_then(|b| edges.between(at, b)) {
                locked.push(edge);
            }
        }
    }
    locked
}

/// Walls `edges` (all standing) for a C1 lab: the cycle's own edges opened, then the cells off
/// it carved from the cycle as a randomized depth-first forest (never through one of
/// [`locked_edges`]), and `fraction` of the walls between two cells off the cycle then removed,
/// so the loop stays a corridor with a few side doors. Cells that only a locked edge could join
/// stay unreachable.
pub(super) fn carve_loop(rng: &mut ChaCha8Rng, edges: &mut Edges, cycle: &[Cell], fraction: f64) {
    debug_assert_eq!(cycle.get(1).map(|&b| direction(cycle[0], b)), Some(EAST));
    for n in 0..cycle.len() {
        if let Some(edge) = edges.between(cycle[n], cycle[(n + 1) % cycle.len()]) {
            edges.remove(edge);
        }
    }
    let locked = locked_edges(edges, cycle);
    let allowed = |edge: Edge| !locked.contains(&edge);
    let mut roots = cycle.to_vec();
    roots.shuffle(rng);
    edges.carve_tree(rng, &roots, &allowed);
    let off_cycle = |edge: Edge| {
        let (a, b) = edge.cells();
        !cycle.contains(&a) && !cycle.contains(&b)
    };
    edges.open_fraction(rng, fraction, &off_cycle);
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn cycles_are_simple_closed_and_leave_the_start_east() {
        for seed in 0..40 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let start = (rng.random_range(0..13), rng.random_range(0..7));
            let length = rng.random_range(4..=90);
            let cycle = grow_cycle(&mut rng, (14, 7), start, length);
            assert_eq!(cycle[..2], [start, (start.0 + 1, start.1)]);
            assert!(cycle.len() <= length.max(4) && cycle.len().is_multiple_of(2));
            let mut seen = cycle.clone();
            seen.sort();
            seen.dedup();
            assert_eq!(seen.len(), cycle.len(), "a cell twice: {cycle:?}");
            for n in 0..cycle.len() {
                let d = direction(cycle[n], cycle[(n + 1) % cycle.len()]);
                assert_eq!(d.0.abs() + d.1.abs(), 1, "not neighbours: {cycle:?}");
            }
        }
    }

    #[test]
    fn long_cycles_are_reached_on_the_course_grid() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let cycle = grow_cycle(&mut rng, (14, 7), (1, 5), 60);
        assert!(cycle.len() >= 50, "only {} cells", cycle.len());
    }
}
