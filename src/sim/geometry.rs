//! Plane geometry of the world: points, wall polygons (the border is wall 0), point–segment
//! distance, inclusive ray casting (spec §6.1), even-odd point-in-polygon and angle helpers.

use crate::protocol::Lab;
use std::f64::consts::PI;

/// A point or vector in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

impl Point {
    pub const fn new(x: f64, y: f64) -> Point {
        Point { x, y }
    }
    pub fn minus(self, o: Point) -> Point {
        Point::new(self.x - o.x, self.y - o.y)
    }
    pub fn plus(self, o: Point) -> Point {
        Point::new(self.x + o.x, self.y + o.y)
    }
    pub fn scale(self, k: f64) -> Point {
        Point::new(self.x * k, self.y * k)
    }
    pub fn dot(self, o: Point) -> f64 {
        self.x * o.x + self.y * o.y
    }
    pub fn cross(self, o: Point) -> f64 {
        self.x * o.y - self.y * o.x
    }
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }
    pub fn dist(self, o: Point) -> f64 {
        self.minus(o).norm()
    }
    /// Bearing of `o` seen from `self`.
    pub fn bearing_to(self, o: Point) -> f64 {
        (o.y - self.y).atan2(o.x - self.x)
    }
    pub fn polar(angle: f64) -> Point {
        Point::new(angle.cos(), angle.sin())
    }
    /// This vector rotated by `angle` (counter-clockwise).
    pub fn rotate(self, angle: f64) -> Point {
        let (s, c) = angle.sin_cos();
        Point::new(self.x * c - self.y * s, self.x * s + self.y * c)
    }
}

/// Wrap an angle once into [−π, π] (a single ±2π correction, as the reference does).
pub fn wrap_once(angle: f64) -> f64 {
    if angle > PI {
        angle - 2.0 * PI
    } else if angle < -PI {
        angle + 2.0 * PI
    } else {
        angle
    }
}

/// Normalise any angle into [−π, π].
pub fn normalize(angle: f64) -> f64 {
    let mut a = angle % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a < -PI {
        a += 2.0 * PI;
    }
    a
}

/// Absolute angular difference folded into [0, π].
pub fn angle_diff_abs(a: f64, b: f64) -> f64 {
    normalize(a - b).abs()
}

/// Distance from `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: Point, a: Point, b: Point) -> f64 {
    point_segment_distance_squared(p, a, b).sqrt()
}

/// Squared distance from `p` to the segment `a`–`b`.
pub fn point_segment_distance_squared(p: Point, a: Point, b: Point) -> f64 {
    let ab = b.minus(a);
    let len2 = ab.dot(ab);
    let ap = p.minus(a);
    if len2 <= 0.0 {
        return ap.dot(ap);
    }
    let t = (ap.dot(ab) / len2).clamp(0.0, 1.0);
    let q = ap.minus(ab.scale(t));
    q.dot(q)
}

/// Distance along the ray from `p` in the unit direction `d` to the segment `a`–`b` (inclusive
/// at the endpoints); `None` when the ray misses. When the ray runs along the segment, the
/// nearer endpoint in front of `p` is used.
pub fn ray_segment_distance_dir(p: Point, d: Point, a: Point, b: Point) -> Option<f64> {
    let e = b.minus(a);
    let denom = d.cross(e);
    let ap = a.minus(p);
    if denom.abs() < 1e-12 {
        // Along the segment only when exactly on its line (the reference's angle test).
        if ap.cross(d) != 0.0 || b.minus(p).cross(d) != 0.0 {
            return None;
        }
        let ta = ap.dot(d);
        let tb = b.minus(p).dot(d);
        return match (ta >= 0.0, tb >= 0.0) {
            (true, true) => Some(ta.min(tb)),
            (true, false) | (false, true) => Some(0.0),
            (false, false) => None,
        };
    }
    let t = ap.cross(e) / denom;
    let s = ap.cross(d) / denom;
    const EPS: f64 = 1e-9;
    if t >= -EPS && (-EPS..=1.0 + EPS).contains(&s) {
        Some(t.max(0.0))
    } else {
        None
    }
}

/// Whether the closed segments `a`–`b` and `c`–`d` intersect.
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let r = b.minus(a);
    let s = d.minus(c);
    let denom = r.cross(s);
    let ca = c.minus(a);
    if denom.abs() < 1e-12 {
        if ca.cross(r).abs() > 1e-9 {
            return false;
        }
        let rr = r.dot(r);
        if rr <= 0.0 {
            return point_segment_distance(a, c, d) < 1e-9;
        }
        let t0 = ca.dot(r) / rr;
        let t1 = d.minus(a).dot(r) / rr;
        let (lo, hi) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
        return hi >= 0.0 && lo <= 1.0;
    }
    let t = ca.cross(s) / denom;
    let u = ca.cross(r) / denom;
    (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)
}

/// One wall polygon, corners counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct WallShape {
    pub height: f64,
    pub corners: Vec<Point>,
    pub is_border: bool,
    /// Bounding box, for quick rejection.
    pub min: Point,
    pub max: Point,
}

impl WallShape {
    pub fn new(height: f64, corners: Vec<Point>, is_border: bool) -> WallShape {
        let mut min = Point::new(f64::INFINITY, f64::INFINITY);
        let mut max = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for c in &corners {
            min = Point::new(min.x.min(c.x), min.y.min(c.y));
            max = Point::new(max.x.max(c.x), max.y.max(c.y));
        }
        WallShape {
            height,
            corners,
            is_border,
            min,
            max,
        }
    }
}

impl WallShape {
    /// Walls of height ≤ 0 are lines: seen only by the line sensor.
    pub fn is_solid(&self) -> bool {
        self.height > 0.0
    }

    pub fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.corners.len();
        (0..n).map(move |i| (self.corners[i], self.corners[(i + 1) % n]))
    }

    pub fn distance_to(&self, p: Point) -> f64 {
        self.edges()
            .map(|(a, b)| point_segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// Even-odd point-in-polygon test.
    pub fn contains(&self, p: Point) -> bool {
        if p.x < self.min.x || p.x > self.max.x || p.y < self.min.y || p.y > self.max.y {
            return false;
        }
        let mut inside = false;
        for (a, b) in self.edges() {
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    pub fn crosses_segment(&self, a: Point, b: Point) -> bool {
        self.edges().any(|(c, d)| segments_intersect(a, b, c, d))
    }
}

fn signed_area(corners: &[Point]) -> f64 {
    let n = corners.len();
    (0..n)
        .map(|i| corners[i].cross(corners[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// The geometry of a lab: the border as wall 0 followed by the lab's polygons (counter-clockwise).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldGeometry {
    pub width: f64,
    pub height: f64,
    pub walls: Vec<WallShape>,
}

impl WorldGeometry {
    /// Polygons with fewer than 3 corners or zero area are dropped (the reference drops invalid
    /// polygons too).
    pub fn from_lab(lab: &Lab) -> WorldGeometry {
        let (w, h) = (lab.width, lab.height);
        let mut walls = vec![WallShape::new(
            4.0,
            vec![
                Point::new(0.0, 0.0),
                Point::new(w, 0.0),
                Point::new(w, h),
                Point::new(0.0, h),
            ],
            true,
        )];
        for wall in &lab.walls {
            let mut corners: Vec<Point> = wall
                .corners
                .iter()
                .map(|&(x, y)| Point::new(x, y))
                .collect();
            if corners.len() < 3 || !corners.iter().all(|c| c.x.is_finite() && c.y.is_finite()) {
                continue;
            }
            let area = signed_area(&corners);
            if area == 0.0 || !area.is_finite() {
                continue;
            }
            if area < 0.0 {
                corners.reverse();
            }
            walls.push(WallShape::new(wall.height, corners, false));
        }
        WorldGeometry {
            width: w,
            height: h,
            walls,
        }
    }

    pub fn solid_walls(&self) -> impl Iterator<Item = &WallShape> {
        self.walls.iter().filter(|w| w.is_solid())
    }

    /// Minimum distance from `p` to any edge of a wall with height > 0 (border included).
    pub fn distance_to_solid(&self, p: Point) -> f64 {
        self.solid_walls()
            .map(|w| w.distance_to(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `p` lies inside any wall polygon other than the border, of any height.
    pub fn inside_any_wall(&self, p: Point) -> bool {
        self.walls.iter().any(|w| !w.is_border && w.contains(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_segment_distance_cases() {
        let a = Point::new(0.0, 0.0);
        let b = Point::new(2.0, 0.0);
        assert_eq!(point_segment_distance(Point::new(1.0, 1.5), a, b), 1.5);
        assert_eq!(point_segment_distance(Point::new(5.0, 4.0), a, b), 5.0);
    }

    #[test]
    fn ray_hits_inclusive_endpoint() {
        let a = Point::new(1.0, -1.0);
        let b = Point::new(1.0, 1.0);
        let p = Point::new(0.0, 0.0);
        let ray = |angle: f64| ray_segment_distance_dir(p, Point::polar(angle), a, b);
        assert!((ray(0.0).unwrap() - 1.0).abs() < 1e-12);
        let d = ray(PI / 4.0).unwrap();
        assert!((d - 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(ray(PI), None);
    }

    #[test]
    fn even_odd_containment_and_ccw() {
        let lab = Lab {
            name: "t".into(),
            width: 10.0,
            height: 10.0,
            beacons: vec![],
            targets: vec![],
            walls: vec![crate::protocol::Wall {
                height: 1.0,
                corners: vec![(2.0, 2.0), (2.0, 4.0), (4.0, 4.0), (4.0, 2.0)],
            }],
        };
        let g = WorldGeometry::from_lab(&lab);
        assert!(signed_area(&g.walls[1].corners) > 0.0);
        assert!(g.inside_any_wall(Point::new(3.0, 3.0)));
        assert!(!g.inside_any_wall(Point::new(5.0, 3.0)));
        assert!((g.distance_to_solid(Point::new(5.0, 3.0)) - 1.0).abs() < 1e-12);
    }
}
