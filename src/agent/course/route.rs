//! Routes on the cell graph: the quickest drive to a goal (turns cost time), shortest step
//! distances between cells, and the best closed tour through the targets.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, VecDeque};

use super::cells::{Cell, Dir, neighbour};

/// Whether one may step from a cell across a direction.
pub trait Passable {
    fn open(&self, cell: Cell, dir: Dir) -> bool;
}

impl<F: Fn(Cell, Dir) -> bool> Passable for F {
    fn open(&self, cell: Cell, dir: Dir) -> bool {
        self(cell, dir)
    }
}

/// The quickest route from `from` (facing `heading`) to the nearest cell where `goal` holds:
/// the cells after `from`, in order. A step costs `step_cost`, a quarter turn `turn_cost`.
/// `None` when no goal is reachable; `Some(vec![])` when `from` is one.
pub fn quickest(
    graph: &impl Passable,
    from: Cell,
    heading: Dir,
    goal: impl Fn(Cell) -> bool,
    step_cost: u32,
    turn_cost: u32,
) -> Option<Vec<Cell>> {
    if goal(from) {
        return Some(Vec::new());
    }
    let mut best: HashMap<(Cell, Dir), u32> = HashMap::new();
    let mut came: HashMap<(Cell, Dir), (Cell, Dir)> = HashMap::new();
    let mut heap = BinaryHeap::new();
    best.insert((from, heading), 0);
    heap.push(Reverse((0u32, from, heading)));
    while let Some(Reverse((cost, cell, dir))) = heap.pop() {
        if best.get(&(cell, dir)).is_some_and(|&b| b < cost) {
            continue;
        }
        if cell != from && goal(cell) {
            return Some(unwind(&came, (cell, dir)));
        }
        for next_dir in Dir::ALL {
            if !graph.open(cell, next_dir) {
                continue;
            }
            let quarters = (i32::from(next_dir.index()) - i32::from(dir.index())).rem_euclid(4);
            let turns = if quarters == 3 { 1 } else { quarters as u32 };
            let next = (neighbour(cell, next_dir), next_dir);
            let c = cost + step_cost + turns * turn_cost;
            if best.get(&next).is_none_or(|&b| c < b) {
                best.insert(next, c);
                came.insert(next, (cell, dir));
                heap.push(Reverse((c, next.0, next.1)));
            }
        }
    }
    None
}

/// The cells from the start state (which has no predecessor, and is left out) to `end`.
fn unwind(came: &HashMap<(Cell, Dir), (Cell, Dir)>, end: (Cell, Dir)) -> Vec<Cell> {
    let mut cells = vec![end.0];
    let mut at = end;
    while let Some(&prev) = came.get(&at) {
        at = prev;
        if came.contains_key(&at) {
            cells.push(at.0);
        }
    }
    cells.reverse();
    cells
}

/// Step distances from `from` to every cell reachable in at most `limit` steps, with the
/// predecessor of each for the way back.
pub fn distances(
    graph: &impl Passable,
    from: Cell,
    limit: u32,
) -> HashMap<Cell, (u32, Option<Cell>)> {
    let mut dist = HashMap::from([(from, (0, None))]);
    let mut queue = VecDeque::from([from]);
    while let Some(cell) = queue.pop_front() {
        let d = dist[&cell].0;
        if d >= limit {
            continue;
        }
        for dir in Dir::ALL {
            let next = neighbour(cell, dir);
            if graph.open(cell, dir) && !dist.contains_key(&next) {
                dist.insert(next, (d + 1, Some(cell)));
                queue.push_back(next);
            }
        }
    }
    dist
}

/// The cells of a shortest walk from `from` to `to`, both included; `None` if unreachable.
pub fn walk(graph: &impl Passable, from: Cell, to: Cell, limit: u32) -> Option<Vec<Cell>> {
    let dist = distances(graph, from, limit);
    dist.get(&to)?;
    let mut cells = vec![to];
    let mut at = to;
    while let Some(&(_, Some(prev))) = dist.get(&at) {
        cells.push(prev);
        at = prev;
    }
    cells.reverse();
    Some(cells)
}

/// The best closed tour from `stops[0]` through every other stop and back, by step distance:
/// the visiting order (indices into `stops`, starting and ending with 0) and its length in steps.
/// Ties keep the first order in lexicographic order. `None` when some stop is unreachable.
pub fn best_tour(graph: &impl Passable, stops: &[Cell], limit: u32) -> Option<(Vec<usize>, u32)> {
    let n = stops.len();
    if n == 0 {
        return None;
    }
    let mut matrix = vec![vec![0u32; n]; n];
    for (i, &a) in stops.iter().enumerate() {
        let dist = distances(graph, a, limit);
        for (j, b) in stops.iter().enumerate() {
            matrix[i][j] = dist.get(b)?.0;
        }
    }
    let mut order: Vec<usize> = (1..n).collect();
    let mut best: Option<(Vec<usize>, u32)> = None;
    loop {
        let mut length = 0;
        let mut at = 0;
        for &k in &order {
            length += matrix[at][k];
            at = k;
        }
        length += matrix[at][0];
        if best.as_ref().is_none_or(|(_, b)| length < *b) {
            let mut tour = vec![0];
            tour.extend(&order);
            tour.push(0);
            best = Some((tour, length));
        }
        if !next_permutation(&mut order) {
            return best;
        }
    }
}

/// Lexicographic next permutation in place; `false` after the last one.
fn next_permutation(v: &mut [usize]) -> bool {
    let Some(i) = (1..v.len()).rev().find(|&i| v[i - 1] < v[i]) else {
        return false;
    };
    let Some(j) = (i..v.len()).rev().find(|&j| v[j] > v[i - 1]) else {
        return false;
    };
    v.swap(i - 1, j);
    v[i..].reverse();
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 × 2 block of cells (0..3, 0..2) with a wall between (0,0) and (1,0).
    fn block(cell: Cell, dir: Dir) -> bool {
        let next = neighbour(cell, dir);
        let inside = |c: Cell| (0..3).contains(&c.0) && (0..2).contains(&c.1);
        let wall = matches!((cell, dir), ((0, 0), Dir::East) | ((1, 0), Dir::West));
        inside(cell) && inside(next) && !wall
    }

    #[test]
    fn quickest_goes_round_the_wall() {
        let route = quickest(&block, (0, 0), Dir::East, |c| c == (2, 0), 10, 5);
        assert_eq!(route, Some(vec![(0, 1), (1, 1), (2, 1), (2, 0)]));
        assert_eq!(
            quickest(&block, (0, 0), Dir::East, |c| c == (0, 0), 10, 5),
            Some(vec![])
        );
        assert_eq!(
            quickest(&block, (0, 0), Dir::East, |c| c == (5, 5), 10, 5),
            None
        );
    }

    #[test]
    fn turns_cost_so_the_straighter_of_two_equal_routes_wins() {
        let open = |cell: Cell, dir: Dir| {
            let n = neighbour(cell, dir);
            (0..3).contains(&n.0) && (0..3).contains(&n.1)
        };
        // (0,0) east-facing to (2,2): straight east then north (one turn) beats a staircase.
        let route = quickest(&open, (0, 0), Dir::East, |c| c == (2, 2), 10, 5);
        assert_eq!(route, Some(vec![(1, 0), (2, 0), (2, 1), (2, 2)]));
    }

    #[test]
    fn the_tour_visits_every_stop_in_the_best_order() {
        let stops = [(0, 0), (2, 1), (1, 0)];
        let (tour, length) = best_tour(&block, &stops, 100).expect("tour");
        assert_eq!(length, 8);
        assert_eq!(tour.first(), Some(&0));
        assert_eq!(tour.last(), Some(&0));
        // Round the wall: (0,0) (0,1) (1,1) (1,0).
        assert_eq!(walk(&block, (0, 0), (1, 0), 100).map(|w| w.len()), Some(4));
    }
}
