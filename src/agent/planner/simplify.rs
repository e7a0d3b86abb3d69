//! Straightening a path of cell centres into a few waypoints the robot can drive in straight
//! legs, on the cost factors of the latest search.

use super::Planner;
use crate::agent::map::{Cell, OccupancyMap};

impl Planner {
    /// Straighten a path of the latest search into waypoints: from each anchor, the farthest path
    /// point among the next `max_scan` reachable in a straight line that passes no costlier cell
    /// than the stretch of path it replaces gives the direction; the waypoint is that point, or
    /// the point `max_leg` along the line to it when it is farther (short legs follow the path
    /// closely, the far point keeps them off the 8-connected staircase).
    pub fn simplify(
        &self,
        map: &OccupancyMap,
        start: (f64, f64),
        path: &[(f64, f64)],
        max_scan: usize,
        max_leg: f64,
    ) -> Vec<(f64, f64)> {
        if self.window.is_none() {
            return path.to_vec();
        }
        let factor_of = |c: Cell| self.factor_at(c).unwrap_or(f32::INFINITY);
        let factor_at = |(x, y): (f64, f64)| factor_of(map.cell_of(x, y));
        let straight_is_fine = |a: (f64, f64), b: (f64, f64), worst: f32| {
            map.cells_along(a, b).all(|c| factor_of(c) <= worst)
        };
        let max_leg = max_leg.max(map.cell_size());
        let mut waypoints = Vec::new();
        let mut anchor = start;
        let mut i = 0;
        while i < path.len() && waypoints.len() < 4 * path.len() {
            let mut worst = factor_at(anchor).max(1.0);
            let mut best = i;
            for (j, &p) in path.iter().enumerate().skip(i).take(max_scan.max(1)) {
                worst = worst.max(factor_at(p));
                if straight_is_fine(anchor, p, worst) {
                    best = j;
                } else if j > best + 4 {
                    break;
                }
            }
            let Some(&p) = path.get(best) else { break };
            let length = (p.0 - anchor.0).hypot(p.1 - anchor.1);
            if length > max_leg {
                let f = max_leg / length;
                anchor = (
                    anchor.0 + f * (p.0 - anchor.0),
                    anchor.1 + f * (p.1 - anchor.1),
                );
                waypoints.push(anchor);
            } else {
                waypoints.push(p);
                anchor = p;
                i = best + 1;
            }
        }
        waypoints
    }
}
