//! The world as the step engine queries it: the solid wall edges, the walls a line sensor sees,
//! and a spatial grid over them, answering wall contact (spec §5.3), the IR cone (§6.1), beacon
//! occlusion (§6.2) and the line sensor's truth (§6.7) with the same arithmetic as a scan of
//! every wall.

use super::geometry::{Point, WorldGeometry};
use super::robot::ROBOT_RADIUS;
use super::spatial::SpatialGrid;
use crate::protocol::Lab;
use std::f64::consts::PI;

/// Half the aperture of an IR sensor's cone (spec §6.1).
pub(super) const IR_HALF_CONE: f64 = PI / 6.0;

/// Precomputed world data used every step.
#[derive(Debug, Clone)]
pub(super) struct World {
    pub(super) geometry: WorldGeometry,
    /// Edges of walls with height > 0 (border included), with their wall height; edge i of a
    /// wall starts at its corner i.
    solid_edges: Vec<(Point, Point, f64)>,
    /// Indices in `geometry.walls` of the walls other than the border (of any height).
    inner_walls: Vec<usize>,
    /// Edges (ids into `solid_edges`), their start corners and `inner_walls` (ids into it) by
    /// cell.
    grid: SpatialGrid,
    /// Whether queries go through the grid; a lab with few edges is quicker to scan whole.
    use_grid: bool,
}

/// Solid edges (border included) from which the grid beats a scan of every edge: the cells
/// cost more than they save in a lab with few walls.
const GRID_FROM_EDGES: usize = 64;

/// What a query of the IR cone needs about the sensor.
#[derive(Debug, Clone, Copy)]
pub(super) struct Cone {
    p: Point,
    axis: Point,
    left: Point,
    right: Point,
}

impl Cone {
    pub(super) fn new(p: Point, psi: f64) -> Cone {
        Cone {
            p,
            axis: Point::polar(psi),
            left: Point::polar(psi + IR_HALF_CONE),
            right: Point::polar(psi - IR_HALF_CONE),
        }
    }

    /// Whether both ends lie behind the sensor, or wholly beyond its +30° or −30° ray: then
    /// the segment cannot meet the 60° cone (each half-plane is convex).
    fn misses(&self, a: Point, b: Point) -> bool {
        const MARGIN: f64 = 1e-9;
        let (va, vb) = (a.minus(self.p), b.minus(self.p));
        (va.dot(self.axis) < -MARGIN && vb.dot(self.axis) < -MARGIN)
            || (self.left.cross(va) > MARGIN && self.left.cross(vb) > MARGIN)
            || (self.right.cross(va) < -MARGIN && self.right.cross(vb) < -MARGIN)
    }

    /// A box holding every point of the cone within `reach` of the sensor.
    fn bounds(&self, reach: f64) -> (Point, Point) {
        let mut lo = self.p;
        let mut hi = self.p;
        let cos_cone = IR_HALF_CONE.cos();
        let mut add = |v: Point| {
            let q = self.p.plus(v.scale(reach));
            lo = Point::new(lo.x.min(q.x), lo.y.min(q.y));
            hi = Point::new(hi.x.max(q.x), hi.y.max(q.y));
        };
        add(self.left);
        add(self.right);
        for v in [
            Point::new(1.0, 0.0),
            Point::new(0.0, 1.0),
            Point::new(-1.0, 0.0),
            Point::new(0.0, -1.0),
        ] {
            // An axis direction inside the cone is where the arc reaches furthest that way.
            if v.dot(self.axis) >= cos_cone - 1e-9 {
                add(v);
            }
        }
        (lo, hi)
    }
}

/// One ray's hit on one edge (spec §6.1), with what the running-bound test needs.
#[derive(Debug, Clone, Copy)]
struct RayHit {
    t: f64,
    /// `None` for a ray along the edge (its nearer end counts unconditionally).
    fraction: Option<(f64, f64)>,
}

impl RayHit {
    /// The hit of the unit ray `d` from `p` on the edge `a`–`b` (inclusive ends).
    fn of(p: Point, d: Point, a: Point, b: Point) -> Option<RayHit> {
        const EPS: f64 = 1e-9;
        let e = b.minus(a);
        let mut denom = d.cross(e);
        if denom.abs() < 1e-12 {
            return super::geometry::ray_segment_distance_dir(p, d, a, b)
                .map(|t| RayHit { t, fraction: None });
        }
        let ap = a.minus(p);
        let mut t_num = ap.cross(e);
        let mut s_num = ap.cross(d);
        if denom < 0.0 {
            denom = -denom;
            t_num = -t_num;
            s_num = -s_num;
        }
        // Exactly inclusive at the edge's ends, as the reference's angular test is: a ray that
        // passes a wall's end by a rounding error misses it (traces/08-c1-control, Time 86).
        (t_num >= -EPS * denom && s_num >= 0.0 && s_num <= denom).then(|| RayHit {
            t: (t_num / denom).max(0.0),
            fraction: Some((t_num, denom)),
        })
    }

    /// The nearest hit so far after this one (the test on the undivided fraction first).
    fn lower(&self, best: f64) -> f64 {
        match self.fraction {
            None => best.min(self.t),
            Some((t_num, denom)) if t_num < best * denom => best.min(self.t),
            Some(_) => best,
        }
    }
}

/// The hits a cone's rays found through the grid, to be replayed in scan order.
#[derive(Debug)]
struct HitList {
    hits: [(u32, u8, RayHit); HitList::CAPACITY],
    len: usize,
    /// More hits than fit, or a sensor off the grid: fall back to the scan.
    overflowed: bool,
}

impl Default for HitList {
    fn default() -> Self {
        HitList {
            hits: [(
                0,
                0,
                RayHit {
                    t: 0.0,
                    fraction: None,
                },
            ); HitList::CAPACITY],
            len: 0,
            overflowed: false,
        }
    }
}

impl HitList {
    const CAPACITY: usize = 48;

    fn push(&mut self, edge: u32, ray: usize, hit: RayHit) {
        match self.hits.get_mut(self.len) {
            Some(slot) => {
                *slot = (edge, ray as u8, hit);
                self.len += 1;
            }
            None => self.overflowed = true,
        }
    }

    fn replay(&mut self) -> Option<f64> {
        let hits = self.hits.get_mut(..self.len).unwrap_or(&mut []);
        hits.sort_unstable_by_key(|&(edge, ray, _)| (edge, ray));
        let mut best = f64::INFINITY;
        let mut previous = None;
        for &(edge, ray, hit) in hits.iter() {
            // An edge spanning several cells of one ray's walk is found more than once.
            if previous == Some((edge, ray)) {
                continue;
            }
            previous = Some((edge, ray));
            best = hit.lower(best);
        }
        best.is_finite().then_some(best)
    }
}

impl World {
    pub(super) fn new(lab: &Lab) -> World {
        let geometry = WorldGeometry::from_lab(lab);
        let mut solid_edges = Vec::new();
        for wall in geometry.solid_walls() {
            solid_edges.extend(wall.edges().map(|(a, b)| (a, b, wall.height)));
        }
        let inner_walls: Vec<usize> = (0..geometry.walls.len())
            .filter(|&w| geometry.walls.get(w).is_some_and(|w| !w.is_border))
            .collect();
        let edges: Vec<(Point, Point)> = solid_edges.iter().map(|&(a, b, _)| (a, b)).collect();
        let corners: Vec<Point> = solid_edges.iter().map(|&(a, _, _)| a).collect();
        let boxes: Vec<(Point, Point)> = inner_walls
            .iter()
            .filter_map(|&w| geometry.walls.get(w).map(|w| (w.min, w.max)))
            .collect();
        let grid = SpatialGrid::new(lab.width, lab.height, &edges, &corners, &boxes);
        let use_grid = solid_edges.len() >= GRID_FROM_EDGES && grid.is_sound();
        World {
            geometry,
            solid_edges,
            inner_walls,
            grid,
            use_grid,
        }
    }

    fn edge(&self, id: u32) -> Option<&(Point, Point, f64)> {
        self.solid_edges.get(id as usize)
    }

    /// Whether a robot centred at `p` is closer than its radius to a solid wall edge (spec §5.3).
    pub(super) fn touches_wall(&self, p: Point) -> bool {
        if !self.use_grid {
            return self.solid_edges.iter().any(|&(a, b, _)| {
                super::geometry::point_segment_distance_squared(p, a, b).sqrt() < ROBOT_RADIUS
            });
        }
        let reach = Point::new(ROBOT_RADIUS, ROBOT_RADIUS);
        let Some(range) = self.grid.range(p.minus(reach), p.plus(reach)) else {
            return false;
        };
        self.grid.cells(range).any(|cell| {
            self.grid.edges_in(cell).iter().any(|&id| {
                self.edge(id).is_some_and(|&(a, b, _)| {
                    super::geometry::point_segment_distance_squared(p, a, b).sqrt() < ROBOT_RADIUS
                })
            })
        })
    }

    /// The nearest wall candidate of an IR cone (spec §6.1): its three rays' nearest hit, or a
    /// solid-wall corner within the cone if one is nearer.
    pub(super) fn nearest_wall_in_cone(&self, cone: &Cone) -> Option<f64> {
        let mut best = self.cast_three(cone);
        if let Some(d) = self.nearest_corner(cone, best.unwrap_or(f64::INFINITY))
            && best.is_none_or(|b| d < b)
        {
            best = Some(d);
        }
        best
    }

    /// The nearest solid-wall hit of the cone's three rays (candidates 1 of spec §6.1).
    ///
    /// Bit for bit what one pass over every edge gives (each edge tested with the axis, then
    /// the +30°, then the −30° ray, against the nearest hit so far): the grid only finds which
    /// (edge, ray) pairs can hit near the answer, and those are replayed in that order, so
    /// near-ties between edges meeting at a corner resolve as they always did.
    fn cast_three(&self, cone: &Cone) -> Option<f64> {
        if !self.use_grid {
            return self.scan_cast_three(cone);
        }
        let mut hits = HitList::default();
        for (ray, d) in [cone.axis, cone.left, cone.right].into_iter().enumerate() {
            let mut nearest = f64::INFINITY;
            let walked = self.grid.walk_ray(cone.p, d, |cell, t_exit| {
                for &id in self.grid.edges_in(cell) {
                    let Some(&(a, b, _)) = self.edge(id) else {
                        continue;
                    };
                    if cone.misses(a, b) {
                        continue;
                    }
                    if let Some(hit) = RayHit::of(cone.p, d, a, b) {
                        nearest = nearest.min(hit.t);
                        hits.push(id, ray, hit);
                    }
                }
                nearest < t_exit
            });
            if !walked {
                hits.overflowed = true;
            }
        }
        if hits.overflowed {
            return self.scan_cast_three(cone);
        }
        hits.replay()
    }

    /// [`World::cast_three`] by a pass over every edge.
    fn scan_cast_three(&self, cone: &Cone) -> Option<f64> {
        let mut best = f64::INFINITY;
        for &(a, b, _) in &self.solid_edges {
            if cone.misses(a, b) {
                continue;
            }
            for d in [cone.axis, cone.left, cone.right] {
                if let Some(hit) = RayHit::of(cone.p, d, a, b) {
                    best = hit.lower(best);
                }
            }
        }
        best.is_finite().then_some(best)
    }

    /// The nearest solid-wall corner within the cone (candidates 2 of spec §6.1), among those
    /// nearer than `reach` at least.
    fn nearest_corner(&self, cone: &Cone, reach: f64) -> Option<f64> {
        // Within the cone ⇔ the angle to the axis is ≤ 30°, tested with a dot product.
        let cos_cone_squared = IR_HALF_CONE.cos().powi(2);
        let mut best: Option<f64> = None;
        let mut consider = |corner: Point| {
            let v = corner.minus(cone.p);
            let along = v.dot(cone.axis);
            let squared = v.dot(v);
            if along >= 0.0 && along * along >= squared * cos_cone_squared {
                let d = squared.sqrt();
                if best.is_none_or(|b| d < b) {
                    best = Some(d);
                }
            }
        };
        if !self.use_grid {
            for &(corner, _, _) in &self.solid_edges {
                consider(corner);
            }
            return best;
        }
        let range = if reach.is_finite() {
            let (lo, hi) = cone.bounds(reach);
            self.grid.range(lo, hi)
        } else {
            Some(self.grid.all())
        };
        if let Some(range) = range {
            for cell in self.grid.cells(range) {
                for &id in self.grid.corners_in(cell) {
                    if let Some(&(corner, _, _)) = self.edge(id) {
                        consider(corner);
                    }
                }
            }
        }
        best
    }

    /// Whether a solid wall at least `min_height` high meets the ray from `p` along `angle`
    /// strictly closer than `distance` (the beacon's occlusion, spec §6.2).
    pub(super) fn blocks(&self, p: Point, angle: f64, min_height: f64, distance: f64) -> bool {
        let d = Point::polar(angle);
        let hit = |&(a, b, height): &(Point, Point, f64)| {
            height >= min_height
                && super::geometry::ray_segment_distance_dir(p, d, a, b)
                    .is_some_and(|t| t < distance)
        };
        if !self.use_grid {
            return self.solid_edges.iter().any(hit);
        }
        let mut blocked = false;
        let walked = self.grid.walk_ray(p, d, |cell, t_exit| {
            blocked = self
                .grid
                .edges_in(cell)
                .iter()
                .any(|&id| self.edge(id).is_some_and(hit));
            blocked || t_exit >= distance
        });
        if walked {
            blocked
        } else {
            self.solid_edges.iter().any(hit)
        }
    }

    /// Whether `p` lies inside a wall polygon other than the border, of any height (the line
    /// sensor's truth, spec §6.7).
    pub(super) fn inside_inner_wall(&self, p: Point) -> bool {
        if !self.use_grid {
            return self.geometry.inside_any_wall(p);
        }
        self.grid.walls_at(p).iter().any(|&k| {
            self.inner_walls
                .get(k as usize)
                .and_then(|&w| self.geometry.walls.get(w))
                .is_some_and(|w| w.contains(p))
        })
    }
}

#[cfg(test)]
mod spatial_equivalence {
    //! The grid queries against a scan of every wall: the same answers, bit for bit, at random
    //! poses in every shared and bundled lab.
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::{Path, PathBuf};

    /// The test fixtures (`tests/fixtures/`: the real labs among them).
    fn fixtures_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
    }

    fn lab_files(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                lab_files(&path, out);
            } else if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
                && let Ok(text) = std::fs::read_to_string(&path)
                && text.contains("<Lab")
            {
                out.push(path);
            }
        }
    }

    /// The cast without the grid: one pass over every edge with a running bound.
    fn scan_cast_three(world: &World, cone: &Cone) -> Option<f64> {
        const EPS: f64 = 1e-9;
        let p = cone.p;
        let mut best = f64::INFINITY;
        for &(a, b, _) in &world.solid_edges {
            if cone.misses(a, b) {
                continue;
            }
            let ap = a.minus(p);
            let e = b.minus(a);
            let t_cross = ap.cross(e);
            for d in [cone.axis, cone.left, cone.right] {
                let mut denom = d.cross(e);
                if denom.abs() < 1e-12 {
                    if let Some(t) = crate::sim::geometry::ray_segment_distance_dir(p, d, a, b) {
                        best = best.min(t);
                    }
                    continue;
                }
                let mut t_num = t_cross;
                let mut s_num = ap.cross(d);
                if denom < 0.0 {
                    denom = -denom;
                    t_num = -t_num;
                    s_num = -s_num;
                }
                if t_num >= -EPS * denom && s_num >= 0.0 && s_num <= denom && t_num < best * denom {
                    best = best.min((t_num / denom).max(0.0));
                }
            }
        }
        best.is_finite().then_some(best)
    }

    fn scan_walls_in_cone(world: &World, cone: &Cone) -> Option<f64> {
        let mut best = scan_cast_three(world, cone);
        let cos_cone_squared = IR_HALF_CONE.cos().powi(2);
        for &(corner, _, _) in &world.solid_edges {
            let v = corner.minus(cone.p);
            let along = v.dot(cone.axis);
            let squared = v.dot(v);
            if along >= 0.0 && along * along >= squared * cos_cone_squared {
                let d = squared.sqrt();
                if best.is_none_or(|b| d < b) {
                    best = Some(d);
                }
            }
        }
        best
    }

    /// A random pose around the lab; half of them on a 0.1 lattice and a 15° heading, as robots
    /// often are.
    fn random_pose(rng: &mut ChaCha8Rng, lab: &Lab) -> (Point, f64) {
        let p = Point::new(
            rng.random_range(-1.0..lab.width + 1.0),
            rng.random_range(-1.0..lab.height + 1.0),
        );
        if rng.random_bool(0.5) {
            let snap = |v: f64| (v * 10.0).round() / 10.0;
            let k = f64::from(rng.random_range(-12..12i32));
            (Point::new(snap(p.x), snap(p.y)), k * PI / 12.0)
        } else {
            (p, rng.random_range(-PI..PI))
        }
    }

    fn check_ir_cone(world: &World, p: Point, psi: f64, lab: &Path) {
        let cone = Cone::new(p, psi);
        assert_eq!(
            world.nearest_wall_in_cone(&cone).map(f64::to_bits),
            scan_walls_in_cone(world, &cone).map(f64::to_bits),
            "{}: IR at {p:?} towards {psi}",
            lab.display()
        );
    }

    fn check_contact_and_inside(world: &World, p: Point, lab: &Path) {
        let touching = world
            .solid_edges
            .iter()
            .map(|&(a, b, _)| crate::sim::geometry::point_segment_distance_squared(p, a, b))
            .fold(f64::INFINITY, f64::min)
            .sqrt()
            < ROBOT_RADIUS;
        assert_eq!(world.touches_wall(p), touching, "{}: {p:?}", lab.display());
        assert_eq!(
            world.inside_inner_wall(p),
            world.geometry.inside_any_wall(p),
            "{}: {p:?}",
            lab.display()
        );
    }

    /// Occlusion from `p` of a beacon at a random place and height.
    fn check_beacon(world: &World, rng: &mut ChaCha8Rng, lab: &Lab, p: Point, path: &Path) {
        let target = Point::new(
            rng.random_range(0.0..lab.width),
            rng.random_range(0.0..lab.height),
        );
        let height = f64::from(rng.random_range(0..9u32)) * 0.5;
        let distance = p.dist(target);
        let bearing = p.bearing_to(target);
        let scan = world
            .solid_edges
            .iter()
            .filter(|e| e.2 >= height)
            .filter_map(|&(a, b, _)| {
                crate::sim::geometry::ray_segment_distance_dir(p, Point::polar(bearing), a, b)
            })
            .reduce(f64::min)
            .is_some_and(|d| d < distance);
        assert_eq!(
            world.blocks(p, bearing, height, distance),
            scan,
            "{}: beacon from {p:?} to {target:?}",
            path.display()
        );
    }

    #[test]
    fn grid_queries_equal_full_scans_in_every_lab() {
        let mut files = Vec::new();
        lab_files(&fixtures_dir().join("labs"), &mut files);
        lab_files(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("maps"),
            &mut files,
        );
        assert!(files.len() >= 20, "labs found: {}", files.len());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut compared = 0;
        for path in &files {
            let lab = crate::protocol::files::load_lab(path).expect("lab");
            // The grid even where a scan is the default, so that every lab tests it.
            let world = World {
                use_grid: true,
                ..World::new(&lab)
            };
            for _ in 0..4000 {
                let (p, psi) = random_pose(&mut rng, &lab);
                check_ir_cone(&world, p, psi, path);
                check_contact_and_inside(&world, p, path);
                check_beacon(&world, &mut rng, &lab, p, path);
                compared += 1;
            }
        }
        assert!(compared >= 80_000);
    }
}
