//! The path distance D of spec §7.2: the shortest collision-free path length of a disc of radius
//! 0.5 from a start point, on a visibility graph of tangent points around the convex corners of
//! the solid walls (bitangent links, arcs around each corner), searched with Dijkstra.

use super::geometry::{Point, WorldGeometry, normalize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

const RADIUS: f64 = 0.5;
/// Clearance used by the reference's reachability test (slightly under the radius).
const CLEARANCE: f64 = 0.4995;

/// One node: a point at distance R from a convex corner, at `angle` around it.
#[derive(Debug, Clone, Copy)]
struct Node {
    angle: f64,
    at: Point,
}

/// The corner graph of a world, shared by every start point.
#[derive(Debug, Clone)]
pub struct PathGraph {
    geometry: WorldGeometry,
    corners: Vec<Point>,
    nodes: Vec<Node>,
    /// Adjacency: (neighbour, weight).
    links: Vec<Vec<(usize, f64)>>,
    /// Node indices per corner.
    nodes_of_corner: Vec<Vec<usize>>,
}

/// Shortest distances from one start point to every node.
#[derive(Debug, Clone)]
pub struct PathField {
    start: Point,
    node_distance: Vec<f64>,
}

fn convex_corners(geometry: &WorldGeometry) -> Vec<Point> {
    let mut out = Vec::new();
    for wall in geometry.solid_walls().filter(|w| !w.is_border) {
        let n = wall.corners.len();
        for i in 0..n {
            let prev = wall.corners[(i + n - 1) % n];
            let here = wall.corners[i];
            let next = wall.corners[(i + 1) % n];
            let turn = normalize(here.bearing_to(next) - here.bearing_to(prev));
            if turn < 0.0 {
                out.push(here);
            }
        }
    }
    out
}

fn tangent_points(from: Point, corner: Point) -> Option<[Point; 2]> {
    let d = from.dist(corner);
    if d <= RADIUS {
        return None;
    }
    let u = from.minus(corner).scale(1.0 / d);
    let a = (RADIUS / d).acos();
    Some([
        corner.plus(u.rotate(a).scale(RADIUS)),
        corner.plus(u.rotate(-a).scale(RADIUS)),
    ])
}

impl PathGraph {
    pub fn build(geometry: &WorldGeometry) -> PathGraph {
        let corners = convex_corners(geometry);
        let mut graph = PathGraph {
            geometry: geometry.clone(),
            corners,
            nodes: Vec::new(),
            links: Vec::new(),
            nodes_of_corner: Vec::new(),
        };
        graph.nodes_of_corner = vec![Vec::new(); graph.corners.len()];
        let n = graph.corners.len();
        for i in 0..n {
            for j in 0..n {
                if i == j {
                    continue;
                }
                let ci = graph.corners[i];
                let cf = graph.corners[j];
                let len = ci.dist(cf);
                if len <= 0.0 {
                    continue;
                }
                let u = cf.minus(ci).scale(1.0 / len);
                let mut candidates: Vec<(Point, Point)> = Vec::with_capacity(4);
                for sign in [1.0, -1.0] {
                    let off = u.rotate(sign * std::f64::consts::FRAC_PI_2).scale(RADIUS);
                    candidates.push((ci.plus(off), cf.plus(off)));
                }
                if RADIUS < len / 2.0 {
                    let a = (2.0 * RADIUS / len).acos();
                    for sign in [1.0, -1.0] {
                        let from = ci.plus(u.rotate(sign * a).scale(RADIUS));
                        let to = cf.minus(u.rotate(sign * a).scale(RADIUS));
                        candidates.push((from, to));
                    }
                }
                for (from, to) in candidates {
                    if graph.reachable(from, to) {
                        let a = graph.add_node(i, from);
                        let b = graph.add_node(j, to);
                        graph.links[a].push((b, from.dist(to)));
                    }
                }
            }
        }
        for nodes in graph.nodes_of_corner.clone() {
            for (k, &a) in nodes.iter().enumerate() {
                for &b in &nodes[k + 1..] {
                    let arc = RADIUS * normalize(graph.nodes[a].angle - graph.nodes[b].angle).abs();
                    graph.links[a].push((b, arc));
                    graph.links[b].push((a, arc));
                }
            }
        }
        graph
    }

    fn add_node(&mut self, corner: usize, at: Point) -> usize {
        let angle = self.corners[corner].bearing_to(at);
        for &k in &self.nodes_of_corner[corner] {
            if self.nodes[k].at.dist(at) < 1e-9 {
                return k;
            }
        }
        self.nodes.push(Node { angle, at });
        self.links.push(Vec::new());
        let index = self.nodes.len() - 1;
        self.nodes_of_corner[corner].push(index);
        index
    }

    /// The reference's reachableRobot: both ends clear of every wall, and the segment and its two
    /// sideways copies at ±0.4995 cross no wall edge.
    pub fn reachable(&self, a: Point, b: Point) -> bool {
        let g = &self.geometry;
        if g.distance_to_solid(a) < CLEARANCE || g.distance_to_solid(b) < CLEARANCE {
            return false;
        }
        let len = a.dist(b);
        if len <= 0.0 {
            return true;
        }
        let side = b
            .minus(a)
            .scale(1.0 / len)
            .rotate(std::f64::consts::FRAC_PI_2);
        for k in [0.0, CLEARANCE, -CLEARANCE] {
            let off = side.scale(k);
            let (p, q) = (a.plus(off), b.plus(off));
            if g.solid_walls().any(|w| w.crosses_segment(p, q)) {
                return false;
            }
        }
        true
    }

    /// Dijkstra from `start` over the corner graph.
    pub fn field_from(&self, start: Point) -> PathField {
        let mut dist = vec![f64::INFINITY; self.nodes.len()];
        let mut heap = BinaryHeap::new();
        for (c, &corner) in self.corners.iter().enumerate() {
            let Some(tangents) = tangent_points(start, corner) else {
                continue;
            };
            for t in tangents {
                if !self.reachable(start, t) {
                    continue;
                }
                let angle = corner.bearing_to(t);
                for &k in &self.nodes_of_corner[c] {
                    let d = start.dist(t) + RADIUS * normalize(self.nodes[k].angle - angle).abs();
                    if d < dist[k] {
                        dist[k] = d;
                        heap.push(Entry(d, k));
                    }
                }
            }
        }
        while let Some(Entry(d, k)) = heap.pop() {
            if d > dist[k] {
                continue;
            }
            for &(m, w) in &self.links[k] {
                let nd = d + w;
                if nd < dist[m] {
                    dist[m] = nd;
                    heap.push(Entry(nd, m));
                }
            }
        }
        PathField {
            start,
            node_distance: dist,
        }
    }

    /// D(query) from a field's start; `f64::MAX` when unreachable, 0 at the start itself.
    /// Candidates (via each tangent point of each convex corner) are tried shortest first, so
    /// the costly reachability test runs only until the first one that is clear.
    pub fn distance(&self, field: &PathField, query: Point) -> f64 {
        if query == field.start {
            return 0.0;
        }
        let mut best = f64::MAX;
        if self.reachable(field.start, query) {
            best = field.start.dist(query);
        }
        let mut candidates: Vec<(f64, Point)> = Vec::new();
        for (c, &corner) in self.corners.iter().enumerate() {
            let Some(tangents) = tangent_points(query, corner) else {
                continue;
            };
            for t in tangents {
                let angle = corner.bearing_to(t);
                let via = self.nodes_of_corner[c]
                    .iter()
                    .map(|&k| {
                        field.node_distance[k]
                            + RADIUS * normalize(self.nodes[k].angle - angle).abs()
                    })
                    .fold(f64::INFINITY, f64::min);
                let total = via + t.dist(query);
                if total < best {
                    candidates.push((total, t));
                }
            }
        }
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (total, t) in candidates {
            if total >= best {
                break;
            }
            if self.reachable(t, query) {
                best = total;
                break;
            }
        }
        best
    }
}

#[derive(Debug, PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{Lab, Wall};

    fn lab_with(walls: Vec<Wall>) -> WorldGeometry {
        WorldGeometry::from_lab(&Lab {
            name: "p".into(),
            width: 20.0,
            height: 10.0,
            beacons: vec![],
            targets: vec![],
            walls,
        })
    }

    #[test]
    fn open_lab_distance_is_straight_line() {
        let g = lab_with(vec![]);
        let graph = PathGraph::build(&g);
        let field = graph.field_from(Point::new(2.0, 2.0));
        let d = graph.distance(&field, Point::new(5.0, 6.0));
        assert!((d - 5.0).abs() < 1e-12);
        assert_eq!(graph.distance(&field, Point::new(2.0, 2.0)), 0.0);
    }

    #[test]
    fn path_goes_round_a_wall() {
        // A thin wall from y=0 to y=6 at x=10; from (8,2) to (12,2) the disc must go over its top
        // corners at (9.9,6) and (10.1,6).
        let g = lab_with(vec![Wall {
            height: 2.0,
            corners: vec![(9.9, 0.0), (10.1, 0.0), (10.1, 6.0), (9.9, 6.0)],
        }]);
        let graph = PathGraph::build(&g);
        let field = graph.field_from(Point::new(8.0, 2.0));
        let d = graph.distance(&field, Point::new(12.0, 2.0));
        // Lower bound: straight lines to the corner tops; the exact value adds the radius wrap.
        let lower = 2.0 * (1.9f64.powi(2) + 4.0f64.powi(2)).sqrt();
        assert!(d > lower && d < lower + 1.5, "d = {d}");
    }
}
