//! The lower bound of a run: the shortest collision-free path of a disc of radius 0.5 from a start
//! point to the goal region (the set of centres whose disc lies fully inside target 0, the
//! beacon's, i.e. within `radius - 0.5` of its centre), divided by the top speed of 0.15 per
//! cycle.
//!
//! The path search is the simulator's visibility graph ([`crate::sim::path::PathGraph`]: tangent
//! points around the convex wall corners, arcs of radius 0.5 around them, Dijkstra). The goal
//! region is a disc, so the shortest path ends on its boundary: we take the exact straight-line
//! distance when the start sees the region, and otherwise the best of [`BOUNDARY_SAMPLES`] points
//! on its boundary (overestimating the arc-end by at most `r (1 - cos(π / 96))`, under 0.1 mm for
//! the usual 0.5).

use crate::protocol::Lab;
use crate::sim::geometry::{Point, WorldGeometry};
use crate::sim::path::PathGraph;

/// The robot's radius.
pub const ROBOT_RADIUS: f64 = 0.5;
/// The top speed: each wheel's power is clamped to ±0.15, so the centre moves 0.15 per cycle.
pub const TOP_SPEED: f64 = 0.15;
/// Points sampled on the boundary of a goal disc.
pub const BOUNDARY_SAMPLES: usize = 96;

/// One goal region: the centres within `radius` of `centre`.
#[derive(Debug, Clone, Copy)]
struct Goal {
    centre: Point,
    radius: f64,
}

/// The path search of one lab, shared by every start point.
#[derive(Debug, Clone)]
pub struct LowerBound {
    graph: PathGraph,
    goals: Vec<Goal>,
}

impl LowerBound {
    /// Build the visibility graph of a lab. A target 0 smaller than the robot has no goal region.
    pub fn new(lab: &Lab) -> LowerBound {
        let geometry = WorldGeometry::from_lab(lab);
        let goals = lab
            .targets
            .iter()
            .take(1)
            .filter(|t| t.radius >= ROBOT_RADIUS && t.x.is_finite() && t.y.is_finite())
            .map(|t| Goal {
                centre: Point::new(t.x, t.y),
                radius: t.radius - ROBOT_RADIUS,
            })
            .collect();
        LowerBound {
            graph: PathGraph::build(&geometry),
            goals,
        }
    }

    /// The shortest path length from `start` to the goal region; `None` when none is reachable.
    pub fn distance_from(&self, start: Point) -> Option<f64> {
        let field = self.graph.field_from(start);
        let mut best = f64::INFINITY;
        for goal in &self.goals {
            let to_centre = start.dist(goal.centre);
            if to_centre <= goal.radius {
                return Some(0.0);
            }
            let nearest = goal
                .centre
                .plus(start.minus(goal.centre).scale(goal.radius / to_centre));
            if self.graph.reachable(start, nearest) {
                best = best.min(to_centre - goal.radius);
                continue;
            }
            let samples = if goal.radius > 0.0 {
                BOUNDARY_SAMPLES
            } else {
                1
            };
            for k in 0..samples {
                let angle = std::f64::consts::TAU * k as f64 / samples as f64;
                let at = goal.centre.plus(Point::polar(angle).scale(goal.radius));
                let d = self.graph.distance(&field, at);
                if d < best {
                    best = d;
                }
            }
        }
        (best.is_finite() && best < f64::MAX).then_some(best)
    }

    /// The lower bound in cycles: the distance at top speed.
    pub fn cycles_from(&self, start: Point) -> Option<f64> {
        self.distance_from(start).map(|d| d / TOP_SPEED)
    }
}
