//! Whether a robot standing at a point would cut the way: the floor a passing robot's centre
//! may take around it (a ring from one to two robot diameters out, where the map shows floor
//! with room for a disc) falls apart into two or more pieces. A robot standing in a corridor
//! cuts it; one in a room or at a dead end does not. A robot holding at home where it cuts the
//! way steps aside for a jammed team-mate (`FinishPhase::Holding`).

use std::collections::{HashSet, VecDeque};

use super::{Cell, OccupancyMap};

/// A passing robot's centre keeps at least this far from the standing one's (two radii).
const RING_INNER: f64 = 1.0;
/// How far out the ring reaches (units).
const RING_OUTER: f64 = 2.0;
/// A centre keeps this far from every obstacle cell (a robot's radius).
const CLEARANCE: f64 = 0.5;
/// Pieces of the ring smaller than this many cells are noise, not a way.
const MIN_PIECE: usize = 3;

impl OccupancyMap {
    /// Seen as floor with room for a robot's disc: observed, and no obstacle cell within its
    /// radius.
    pub fn room_for_robot(&self, cell: Cell) -> bool {
        let reach = (CLEARANCE / self.cell_size()).round() as i32;
        (-reach..=reach).all(|dx| {
            (-reach..=reach).all(|dy| {
                let c = (cell.0 + dx, cell.1 + dy);
                dx * dx + dy * dy > reach * reach || (self.observed(c) && !self.occupied(c))
            })
        })
    }

    /// A robot standing at `(x, y)` would split the floor around it into separate ways.
    pub fn cuts_the_way(&self, x: f64, y: f64) -> bool {
        let open = self.ring_floor(self.cell_of(x, y));
        let mut seen = vec![false; open.len()];
        let mut pieces = 0;
        for first in 0..open.len() {
            if seen[first] {
                continue;
            }
            seen[first] = true;
            let mut size = 0;
            let mut queue = VecDeque::from([first]);
            while let Some(i) = queue.pop_front() {
                size += 1;
                let (cx, cy) = open[i];
                for (j, &(ox, oy)) in open.iter().enumerate() {
                    if !seen[j] && (ox - cx).abs() <= 1 && (oy - cy).abs() <= 1 {
                        seen[j] = true;
                        queue.push_back(j);
                    }
                }
            }
            pieces += usize::from(size >= MIN_PIECE);
        }
        pieces >= 2
    }

    /// The ring's cells around `centre` with room for a passing robot.
    fn ring_floor(&self, centre: Cell) -> Vec<Cell> {
        let size = self.cell_size();
        let outer = (RING_OUTER / size).ceil() as i32;
        let (inner2, outer2) = ((RING_INNER / size).powi(2), (RING_OUTER / size).powi(2));
        let mut open = Vec::new();
        for dx in -outer..=outer {
            for dy in -outer..=outer {
                let d2 = f64::from(dx * dx + dy * dy);
                let c = (centre.0 + dx, centre.1 + dy);
                if d2 >= inner2 && d2 <= outer2 && self.room_for_robot(c) {
                    open.push(c);
                }
            }
        }
        open
    }

    /// The nearest place from `from` (by way over floor with room for a robot, at most `reach`
    /// units of it) that is at least `away` from `home` and cuts no way.
    pub fn place_to_wait(
        &self,
        from: (f64, f64),
        home: (f64, f64),
        away: f64,
        reach: f64,
    ) -> Option<(f64, f64)> {
        let start = self.cell_of(from.0, from.1);
        let steps = (reach / self.cell_size()).ceil() as u32;
        let mut queue = VecDeque::from([(start, 0u32)]);
        let mut seen = HashSet::from([start]);
        while let Some((cell, depth)) = queue.pop_front() {
            let (x, y) = self.centre(cell);
            if (x - home.0).hypot(y - home.1) >= away
                && self.room_for_robot(cell)
                && !self.cuts_the_way(x, y)
            {
                return Some((x, y));
            }
            if depth >= steps {
                continue;
            }
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let next = (cell.0 + dx, cell.1 + dy);
                if self.room_for_robot(next) && seen.insert(next) {
                    queue.push_back((next, depth + 1));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::map::MapTuning;

    /// A map whose every cell in a 20 × 20 box is observed: walls where `wall` says, floor
    /// elsewhere.
    fn map_of(wall: impl Fn(f64, f64) -> bool) -> OccupancyMap {
        let mut map = OccupancyMap::new(MapTuning::default());
        for ix in -40..=40 {
            for iy in -40..=40 {
                let (x, y) = map.centre((ix, iy));
                map.add((ix, iy), if wall(x, y) { 12 } else { -12 });
            }
        }
        map
    }

    #[test]
    fn a_corridor_is_cut_a_room_and_a_dead_end_are_not() {
        let corridor = map_of(|_, y| y.abs() > 1.25);
        assert!(corridor.cuts_the_way(0.0, 0.0));
        let dead_end = map_of(|x, y| y.abs() > 1.25 || x > 3.0);
        assert!(!dead_end.cuts_the_way(2.4, 0.0));
        let room = map_of(|x, y| x.abs() > 6.0 || y.abs() > 6.0);
        assert!(!room.cuts_the_way(0.0, 0.0));
        // Wide enough to pass a robot standing in the middle.
        let wide = map_of(|_, y| y.abs() > 2.2);
        assert!(!wide.cuts_the_way(0.0, 0.0));
        // 2.5 wide, but standing 0.375 off the middle leaves a disc's width on the far side.
        assert!(!corridor.cuts_the_way(1.625, 0.375));
    }

    #[test]
    fn the_place_to_wait_leaves_the_corridor_for_the_room_beside_it() {
        // A corridor along x, 2 wide (nowhere in it leaves room to pass), opening at x = 3
        // into a room 6 × 8.
        let map = map_of(|x, y| {
            let corridor = x <= 3.0 && y.abs() <= 1.0;
            let room = x > 3.0 && x < 9.0 && y.abs() < 4.0;
            !(corridor || room)
        });
        assert!(map.cuts_the_way(0.0, 0.0));
        let (x, y) = map
            .place_to_wait((0.0, 0.0), (0.0, 0.0), 1.5, 8.0)
            .expect("the room");
        assert!(x > 3.0, "in the room: ({x}, {y})");
        assert!(!map.cuts_the_way(x, y));
        assert_eq!(map.place_to_wait((0.0, 0.0), (0.0, 0.0), 1.5, 1.0), None);
    }

    #[test]
    fn unseen_ground_is_no_way() {
        let map = OccupancyMap::new(MapTuning::default());
        assert!(!map.room_for_robot((0, 0)));
        assert!(!map.cuts_the_way(0.0, 0.0));
        assert_eq!(map.place_to_wait((0.0, 0.0), (0.0, 0.0), 1.5, 4.0), None);
    }
}
