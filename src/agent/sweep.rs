//! The ground the robot's centre has covered round its start, and where a home area could still
//! hide: the search for a target without a beacon (spec §7.1: in the 2011–2014 labs a home area
//! of radius 2–2.5 centred on grid position 1, which the other starts lie up to 5.5 from).
//!
//! A home area is a disc of floor: the ground sensor shows it only once the robot's whole disc is
//! inside, so a centre within `radius − 0.5` of it must pass. The search therefore keeps a coarse
//! grid round the start of the candidate centres: within [`Sweep::radius`] of the start, not yet
//! passed within the detection radius, and with no obstacle of the map within the clearance a
//! home area has (it is open floor). The planner drives to the nearest candidate
//! (`PlanGoal::Sweep`); none left means no home area within reach.

use super::map::OccupancyMap;

/// Side of a sweep cell (units).
const CELL: f64 = 0.5;

/// The candidate grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    radius: f64,
    /// Cells per half side.
    half: i32,
    covered: Vec<bool>,
    /// Seen (or next to seen floor) with no obstacle within the clearance, as of the last
    /// `refresh`.
    clear: Vec<bool>,
    /// Within the radius, neither seen nor next to seen floor, as of the last `refresh`.
    hidden: Vec<bool>,
}

impl Sweep {
    /// A grid round the agent frame's origin (the start) of the given radius.
    pub fn new(radius: f64) -> Sweep {
        let radius = if radius.is_finite() {
            radius.clamp(0.0, 32.0)
        } else {
            0.0
        };
        let half = (radius / CELL).ceil() as i32 + 1;
        let side = (2 * half) as usize;
        Sweep {
            radius,
            half,
            covered: vec![false; side * side],
            clear: vec![true; side * side],
            hidden: vec![false; side * side],
        }
    }

    fn side(&self) -> i32 {
        2 * self.half
    }

    fn index(&self, x: f64, y: f64) -> Option<usize> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let i = (x / CELL).floor() as i64 + i64::from(self.half);
        let j = (y / CELL).floor() as i64 + i64::from(self.half);
        let side = i64::from(self.side());
        ((0..side).contains(&i) && (0..side).contains(&j)).then(|| (j * side + i) as usize)
    }

    fn centre(&self, index: usize) -> (f64, f64) {
        let side = self.side() as usize;
        let (i, j) = ((index % side) as i32, (index / side) as i32);
        (
            (f64::from(i - self.half) + 0.5) * CELL,
            (f64::from(j - self.half) + 0.5) * CELL,
        )
    }

    /// The robot's centre is at (x, y): every candidate within `detect` of it is ruled out.
    pub fn cover(&mut self, x: f64, y: f64, detect: f64) {
        if !(x.is_finite() && y.is_finite()) || x.hypot(y) > self.radius + detect + CELL {
            return;
        }
        let reach = (detect / CELL).ceil() as i64 + 1;
        let side = i64::from(self.side());
        let (ci, cj) = (
            (x / CELL).floor() as i64 + i64::from(self.half),
            (y / CELL).floor() as i64 + i64::from(self.half),
        );
        for j in (cj - reach).max(0)..=(cj + reach).min(side - 1) {
            for i in (ci - reach).max(0)..=(ci + reach).min(side - 1) {
                let index = (j * side + i) as usize;
                let (px, py) = self.centre(index);
                if (px - x).hypot(py - y) <= detect
                    && let Some(c) = self.covered.get_mut(index)
                {
                    *c = true;
                }
            }
        }
    }

    /// Recompute which cells the map has shown, or lie within `unseen_reach` of floor it has
    /// shown (infinite: every cell), and are far enough from its obstacles (a few hundred
    /// thousand cell reads: the caller spaces the calls out).
    pub fn refresh(&mut self, map: &OccupancyMap, clearance: f64, unseen_reach: f64) {
        let size = map.cell_size();
        let reach = (clearance / size).ceil() as i32;
        let anywhere = !unseen_reach.is_finite();
        let near = if anywhere {
            0
        } else {
            (unseen_reach.max(0.0) / size).ceil() as i32
        };
        for index in 0..self.clear.len() {
            let (x, y) = self.centre(index);
            let (cx, cy) = map.cell_of(x, y);
            let seen = || {
                anywhere
                    || map.observed((cx, cy))
                    || (-near..=near).any(|dy| {
                        (-near..=near).any(|dx| {
                            let c = (cx + dx, cy + dy);
                            map.observed(c) && !map.occupied(c)
                        })
                    })
            };
            let clear = || {
                !(-reach..=reach).any(|dy| {
                    (-reach..=reach).any(|dx| {
                        let d = size * f64::from(dx).hypot(f64::from(dy));
                        d <= clearance && map.occupied((cx + dx, cy + dy))
                    })
                })
            };
            let within = x.hypot(y) <= self.radius;
            let seen = within && seen();
            let open = seen && clear();
            if let Some(c) = self.clear.get_mut(index) {
                *c = open;
            }
            if let Some(h) = self.hidden.get_mut(index) {
                *h = within && !seen;
            }
        }
    }

    /// The area (units²) of the cells within the radius, not passed, that the last `refresh`
    /// found neither shown nor near floor shown, among those where `inside` holds.
    pub fn hidden_area(&self, inside: impl Fn(f64, f64) -> bool) -> f64 {
        let cells = (0..self.hidden.len())
            .filter(|&i| self.hidden[i] && !self.covered.get(i).copied().unwrap_or(true))
            .filter(|&i| {
                let (x, y) = self.centre(i);
                inside(x, y)
            })
            .count();
        cells as f64 * CELL * CELL
    }

    /// A home area could be centred at (x, y): within the radius, not covered, clear (as of the
    /// last `refresh`).
    pub fn is_candidate(&self, x: f64, y: f64) -> bool {
        x.hypot(y) <= self.radius
            && self
                .index(x, y)
                .is_some_and(|i| !self.covered[i] && self.clear[i])
    }

    /// Forget the coverage (a search to run again).
    pub fn uncover(&mut self) {
        self.covered.iter_mut().for_each(|c| *c = false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::map::MapTuning;

    /// Candidate cells left.
    fn remaining(s: &Sweep) -> usize {
        (0..s.covered.len())
            .filter(|&i| {
                let (x, y) = s.centre(i);
                x.hypot(y) <= s.radius && !s.covered[i] && s.clear[i]
            })
            .count()
    }

    #[test]
    fn covering_rules_out_the_cells_within_the_detection_radius() {
        let mut s = Sweep::new(3.0);
        let before = remaining(&s);
        assert!(s.is_candidate(1.25, 1.25));
        s.cover(1.25, 1.25, 1.0);
        assert!(!s.is_candidate(1.25, 1.25));
        assert!(!s.is_candidate(1.75, 1.75), "0.7 away");
        assert!(s.is_candidate(2.25, 0.25), "1.4 away");
        assert!(remaining(&s) < before);
        assert!(!s.is_candidate(3.5, 0.0), "beyond the radius");
        s.cover(f64::NAN, 0.0, 1.0);
        s.uncover();
        assert_eq!(remaining(&s), before);
    }

    #[test]
    fn cells_near_obstacles_or_far_from_seen_floor_are_no_candidates() {
        let mut map = OccupancyMap::new(MapTuning::default());
        let mut s = Sweep::new(5.0);
        s.refresh(&map, 1.5, 1.0);
        assert!(!s.is_candidate(2.0, 0.0), "nothing seen yet");
        // Floor seen free from x = −1 to x = 5 along y = 0.
        for i in -4..20 {
            let c = map.cell_of(f64::from(i) * 0.25, 0.0);
            map.add(c, -3);
        }
        s.refresh(&map, 1.5, 1.0);
        assert!(s.is_candidate(2.0, 0.0));
        assert!(s.is_candidate(2.0, 0.9), "next to seen floor");
        assert!(!s.is_candidate(2.0, 2.0), "far from seen floor");
        // A wall along x = 3.
        for j in -20..20 {
            map.add(map.cell_of(3.0, f64::from(j) * 0.25), 12);
        }
        s.refresh(&map, 1.5, 1.0);
        assert!(!s.is_candidate(2.0, 0.0), "1 from the wall");
        assert!(!s.is_candidate(4.0, 0.0), "1 from the wall, the other side");
        assert!(s.is_candidate(1.0, 0.0), "2 from the wall");
    }

    #[test]
    fn floor_never_seen_is_hidden_and_a_candidate_only_when_the_reach_is_unbounded() {
        let mut map = OccupancyMap::new(MapTuning::default());
        for i in -4..20 {
            let c = map.cell_of(f64::from(i) * 0.25, 0.0);
            map.add(c, -3);
        }
        let mut s = Sweep::new(5.0);
        s.refresh(&map, 1.5, 1.0);
        assert!(!s.is_candidate(2.0, 3.0), "far from seen floor");
        // The disc (78.5) less the band within 1 of the seen floor.
        let all = s.hidden_area(|_, _| true);
        assert!((50.0..72.0).contains(&all), "{all}");
        let west = s.hidden_area(|x, _| x < 0.0);
        assert!(
            west > 0.0 && west < all,
            "only where `inside` holds: {west} of {all}"
        );
        s.cover(0.0, 3.0, 1.2);
        assert!(
            s.hidden_area(|_, _| true) < all,
            "passed cells are not hidden"
        );
        s.refresh(&map, 1.5, f64::INFINITY);
        assert!(s.is_candidate(2.0, 3.0), "anywhere within the radius");
        assert_eq!(s.hidden_area(|_, _| true), 0.0);
    }
}
