//! The step engine: queued input in, one step of spec §4.1 out (actions, check-in, viewer
//! commands, motors, collisions, commit, sensors, scores, Measures, views, state update).

use super::SimError;
use super::geometry::{Point, WorldGeometry, angle_diff_abs, normalize, wrap_once};
use super::path::{PathField, PathGraph};
use super::rng::SimRng;
use super::scoring::{self, ScoringMode};
use super::spatial::SpatialGrid;
use crate::protocol::{
    Actions, BeaconMeasure, BeaconReading, Buttons, Gps, Grid, HeardMessage, IR_SENSOR_COUNT, Lab,
    Leds, MAX_SAY_LEN, Measures, Parameters, Registration, Reply, RobotState, ScoreReport,
    SensorId, SimMessage, ViewCommand, ViewRobot,
};
use std::collections::VecDeque;
use std::f64::consts::{FRAC_PI_2, PI};

/// Identifies a registering client or viewer; chosen by the caller.
pub type ClientToken = u64;

const ROBOT_RADIUS: f64 = 0.5;
const MAX_POWER: f64 = 0.15;
const IR_HALF_CONE: f64 = PI / 6.0;
const HEARING_RANGE: f64 = 8.0;
const LINE_SENSOR_AHEAD: f64 = 0.438;
const LINE_SENSOR_OFFSETS: [f64; 7] = [0.24, 0.16, 0.08, 0.0, -0.08, -0.16, -0.24];

/// Everything a simulator is built from.
#[derive(Debug, Clone)]
pub struct SimConfig {
    pub lab: Lab,
    pub grid: Grid,
    pub params: Parameters,
    /// Seeds the only random source (noise and the GPS offset).
    pub seed: u64,
    /// `--scoring N`, 0 to 7 (spec §7.3; see [`ScoringMode`]).
    pub scoring: u32,
}

/// The simulator's state (spec §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimState {
    Init,
    Stopped,
    Running,
    Finished,
}

/// The answer to one registration.
#[derive(Debug, Clone, PartialEq)]
pub enum RegistrationOutcome {
    Accepted {
        robot_id: u32,
        reply: Reply,
    },
    AcceptedView {
        reply: Reply,
    },
    /// The server sends the refusal text; `name` is the refused robot's name.
    Refused {
        name: String,
    },
}

/// What one step produced. The Vecs are reused from step to step.
#[derive(Debug, Clone, Default)]
pub struct StepOutput {
    pub replies: Vec<(ClientToken, RegistrationOutcome)>,
    /// Per non-removed robot, slot order.
    pub measures: Vec<(u32, Measures)>,
    /// Per registered robot including removed ones, slot order; for every viewer.
    pub view_robots: Vec<ViewRobot>,
    /// Lab / Grid answers to LabReq / GridReq.
    pub view_answers: Vec<(ClientToken, SimMessage)>,
    /// Viewers that got `<Restart/>` on Reset; they are forgotten.
    pub restarted_viewers: Vec<ClientToken>,
    /// Sensor requests beyond NRequestsPerCycle, dropped this step.
    pub late_requests_dropped: u32,
    /// Action datagrams that failed to parse, consumed this step.
    pub bad_actions: u32,
    /// The ground-truth map file (name, content) of a MAPPING or PLANNING mode, in the first
    /// running step only; the server writes it.
    pub map_file: Option<(&'static str, String)>,
}

/// A robot as seen from outside, for servers, tests and tools.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSnapshot {
    pub id: u32,
    pub name: String,
    pub x: f64,
    pub y: f64,
    /// Radians in [−π, π].
    pub dir: f64,
    pub state: RobotState,
    pub score: ScoreReport,
    pub collision_wall: bool,
    pub collision_robot: bool,
    /// Wheel outputs of the latest running step.
    pub left_out: f64,
    pub right_out: f64,
    /// Where the robot was placed at registration (its grid position).
    pub start_x: f64,
    pub start_y: f64,
    /// The simulator accepted its return at least once (RUNNING → RETURNING, spec §7.1).
    pub returned: bool,
}

/// A robot that ends this close to its start (centre to centre) is home: its disc covers the
/// start point.
pub const HOME_TOLERANCE: f64 = ROBOT_RADIUS;

impl RobotSnapshot {
    /// Distance from where it stands to its start.
    pub fn home_distance(&self) -> f64 {
        (self.x - self.start_x).hypot(self.y - self.start_y)
    }

    /// Within [`HOME_TOLERANCE`] of its start.
    pub fn home(&self) -> bool {
        self.home_distance() <= HOME_TOLERANCE
    }

    /// Target 0 (the beacon's) is visited: the simulator's VisitedMask\[0\].
    pub fn reached_beacon(&self) -> bool {
        self.score.visited_mask.starts_with('1')
    }

    /// The whole competitive mission of spec §7.1: every target visited, the return accepted,
    /// and home.
    pub fn mission_complete(&self) -> bool {
        !self.score.visited_mask.is_empty()
            && self.score.visited_mask.bytes().all(|b| b == b'1')
            && self.returned
            && self.home()
    }
}

/// A latency line of L+1 slots (spec §2.3): the oldest measurement is reported, the default
/// until L+1 measurements were made.
#[derive(Debug, Clone)]
struct Fifo<T> {
    slots: VecDeque<T>,
    capacity: usize,
    default: T,
}

impl<T: Clone> Fifo<T> {
    fn new(latency: u32, default: T) -> Fifo<T> {
        let capacity = (latency as usize).saturating_add(1).min(1 << 16);
        Fifo {
            slots: VecDeque::with_capacity(capacity),
            capacity,
            default,
        }
    }
    fn push(&mut self, value: T) {
        if self.slots.len() == self.capacity {
            self.slots.pop_front();
        }
        self.slots.push_back(value);
    }
    fn read(&self) -> T {
        if self.slots.len() == self.capacity {
            self.slots
                .front()
                .cloned()
                .unwrap_or_else(|| self.default.clone())
        } else {
            self.default.clone()
        }
    }
}

#[derive(Debug, Clone)]
enum QueuedAction {
    Good(Actions),
    Bad,
}

#[derive(Debug, Clone, Default)]
struct Requested {
    collision: bool,
    ground: bool,
    compass: bool,
    ir: [bool; IR_SENSOR_COUNT],
    beacons: Vec<bool>,
}

#[derive(Debug, Clone)]
struct Robot {
    id: u32,
    name: String,
    pos: Point,
    dir: f64,
    next_pos: Point,
    next_dir: f64,
    ir_angles: [f64; IR_SENSOR_COUNT],
    in_left: f64,
    in_right: f64,
    out_left: f64,
    out_right: f64,
    leds: Leds,
    returning_led_received: bool,
    /// The grid position it was placed at.
    start: Point,
    /// The state has been RETURNING at least once.
    returned: bool,
    say: Option<String>,
    requested: Requested,
    requests_granted: u32,
    queue: VecDeque<QueuedAction>,
    collision_wall: bool,
    collision_robot: bool,
    previous_collision: bool,
    state: RobotState,
    resume_state: RobotState,
    remove_requested: bool,
    penalty: i64,
    score: i64,
    arrival_time: u32,
    returning_time: u32,
    return_start: u32,
    collisions: u32,
    visited: Vec<bool>,
    visited_mask: String,
    d_arrival: f64,
    ir_fifo: [Fifo<f64>; IR_SENSOR_COUNT],
    beacon_fifo: Vec<Fifo<BeaconReading>>,
    compass_fifo: Fifo<f64>,
    ground_fifo: Fifo<i32>,
    collision_fifo: Fifo<bool>,
    gps: Gps,
    line: [bool; 7],
    /// The noise of running steps: this robot's stream, restarted at the first running step.
    noise: SimRng,
    /// The noise of steps that are not running (see the module docs).
    idle_noise: SimRng,
    /// CONTROL: loop cells entered in order so far (laps included).
    loop_entered: usize,
    /// LINE CONTROL: the path cells entered so far.
    line_entered: std::collections::HashSet<(i64, i64)>,
}

impl Robot {
    fn collided(&self) -> bool {
        self.collision_wall || self.collision_robot
    }

    /// The collision rule common to every mode (spec §7.1 step 1): on a rising edge of the
    /// collision flags, count it and return its penalty; otherwise 0.
    fn collision_edge(&mut self, wall_penalty: i64, robot_penalty: i64) -> i64 {
        let collided = self.collided();
        let rising = collided && !self.previous_collision;
        self.previous_collision = collided;
        if !rising {
            return 0;
        }
        self.collisions += 1;
        wall_penalty * i64::from(self.collision_wall)
            + robot_penalty * i64::from(self.collision_robot)
    }

    fn score_report(&self) -> ScoreReport {
        ScoreReport {
            score: self.score,
            arrival_time: self.arrival_time,
            returning_time: self.returning_time,
            collisions: self.collisions,
            collision: self.collided(),
            visited_mask: self.visited_mask.clone(),
        }
    }

    fn write_score(&self, out: &mut ScoreReport) {
        out.score = self.score;
        out.arrival_time = self.arrival_time;
        out.returning_time = self.returning_time;
        out.collisions = self.collisions;
        out.collision = self.collided();
        out.visited_mask.clone_from(&self.visited_mask);
    }

    fn refresh_mask(&mut self) {
        self.visited_mask.clear();
        self.visited_mask
            .extend(self.visited.iter().map(|&v| if v { '1' } else { '0' }));
    }

    fn moving_towards(&self, p: Point) -> bool {
        if self.pos == p {
            return false;
        }
        let alpha = (self.pos.bearing_to(p) - self.dir).abs();
        let v = (self.out_left + self.out_right) / 2.0;
        if v > 0.0 {
            !(FRAC_PI_2..=3.0 * FRAC_PI_2).contains(&alpha)
        } else if v < 0.0 {
            alpha > FRAC_PI_2 && alpha < 3.0 * FRAC_PI_2
        } else {
            false
        }
    }
}

/// Precomputed world data used every step.
#[derive(Debug, Clone)]
struct World {
    geometry: WorldGeometry,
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

/// Solid edges (border included) from which the grid beats a scan of every edge (measured:
/// maps/default, 40 edges, scans faster; Ciber2005_FinalLab, 132 edges, twice as fast with it).
const GRID_FROM_EDGES: usize = 64;

/// What a query of the IR cone needs about the sensor.
#[derive(Debug, Clone, Copy)]
struct Cone {
    p: Point,
    axis: Point,
    left: Point,
    right: Point,
}

impl Cone {
    fn new(p: Point, psi: f64) -> Cone {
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
        (t_num >= -EPS * denom && s_num >= -EPS * denom && s_num <= (1.0 + EPS) * denom).then(
            || RayHit {
                t: (t_num / denom).max(0.0),
                fraction: Some((t_num, denom)),
            },
        )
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
    fn new(lab: &Lab) -> World {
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
    fn touches_wall(&self, p: Point) -> bool {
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
    fn blocks(&self, p: Point, angle: f64, min_height: f64, distance: f64) -> bool {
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
    fn inside_inner_wall(&self, p: Point) -> bool {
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

/// The whole simulated world: lab, robots, viewers and the state machine.
#[derive(Debug)]
pub struct Simulator {
    lab: Lab,
    grid: Grid,
    params: Parameters,
    world: World,
    rng: SimRng,
    seed: u64,
    gps_offset: Point,
    time: u32,
    state: SimState,
    next_state: SimState,
    slots: Vec<Option<Robot>>,
    viewers: Vec<ClientToken>,
    registrations: VecDeque<(ClientToken, Registration)>,
    view_commands: Vec<(ClientToken, ViewCommand)>,
    path_graph: Option<PathGraph>,
    path_fields: Vec<Option<PathField>>,
    positions_scratch: Vec<Option<(Point, bool)>>,
    output: StepOutput,
    scoring: ScoringMode,
    /// CONTROL: the loop of every grid position.
    control_loops: Vec<Vec<(i64, i64)>>,
    /// LINE CONTROL: the cells of the path.
    line_path: std::collections::HashSet<(i64, i64)>,
    map_written: bool,
}

/// Added to the seed for the noise streams of the running steps.
const RUN_SEED_OFFSET: u64 = 0x9E37_79B9_7F4A_7C15;
/// Added to the seed for the noise streams of the steps that are not running.
const IDLE_SEED_OFFSET: u64 = 0xD1B5_4A32_D192_ED03;

/// Slot `slot`'s noise stream of the running steps (stream 0 is the world's own).
fn run_noise(seed: u64, slot: usize) -> SimRng {
    SimRng::stream(seed.wrapping_add(RUN_SEED_OFFSET), slot as u64 + 1)
}

fn idle_noise(seed: u64, slot: usize) -> SimRng {
    SimRng::stream(seed.wrapping_add(IDLE_SEED_OFFSET), slot as u64 + 1)
}

fn draw_gps_offset(rng: &mut SimRng) -> Point {
    let x = rng.uniform(0.0, 1000.0);
    let y = rng.uniform(0.0, 1000.0);
    Point::new(x, y)
}

fn round_tenth(v: f64) -> f64 {
    (10.0 * v + 0.5).floor() / 10.0
}

fn round_unit(v: f64) -> f64 {
    (v + 0.5).floor()
}

impl Simulator {
    pub fn new(config: SimConfig) -> Result<Simulator, SimError> {
        let scoring = ScoringMode::from_number(config.scoring)?;
        let lab = config.lab;
        if !(lab.width.is_finite() && lab.height.is_finite() && lab.width > 0.0 && lab.height > 0.0)
        {
            return Err(SimError::InvalidLab(format!(
                "size {} x {} is not positive",
                lab.width, lab.height
            )));
        }
        if config.grid.positions.is_empty() {
            return Err(SimError::EmptyGrid);
        }
        let mut params = config.params;
        params.n_beacons = u32::try_from(lab.beacons.len()).unwrap_or(u32::MAX);
        let mut rng = SimRng::new(config.seed);
        let gps_offset = draw_gps_offset(&mut rng);
        let n = config.grid.positions.len();
        let world = World::new(&lab);
        let mut control_loops = Vec::new();
        if scoring == ScoringMode::Control {
            for (k, start) in config.grid.positions.iter().enumerate() {
                let start = Point::new(start.x, start.y);
                match scoring::control_loop(&world.geometry, start) {
                    Some(cells) => control_loops.push(cells),
                    None => return Err(SimError::NoControlLoop { position: k + 1 }),
                }
            }
        }
        let line_path = match scoring {
            ScoringMode::LineControl { diagonal } => {
                scoring::line_cells(&world.geometry, ScoringMode::line_cell_size(diagonal))
            }
            _ => Default::default(),
        };
        Ok(Simulator {
            world,
            lab,
            grid: config.grid,
            params,
            rng,
            seed: config.seed,
            gps_offset,
            time: 0,
            state: SimState::Init,
            next_state: SimState::Init,
            slots: vec![None; n],
            viewers: Vec::new(),
            registrations: VecDeque::new(),
            view_commands: Vec::new(),
            path_graph: None,
            path_fields: vec![None; n],
            positions_scratch: Vec::with_capacity(n),
            output: StepOutput::default(),
            scoring,
            control_loops,
            line_path,
            map_written: false,
        })
    }

    pub fn queue_registration(&mut self, client: ClientToken, registration: Registration) {
        self.registrations.push_back((client, registration));
    }

    pub fn queue_actions(&mut self, robot_id: u32, actions: Actions) {
        if let Some(robot) = self.robot_mut(robot_id) {
            robot.queue.push_back(QueuedAction::Good(actions));
        }
    }

    /// Note an action datagram of this robot that did not decode: it is counted in
    /// [`StepOutput::bad_actions`] of the step that reads it, and the rest of the queue is
    /// still read in that step.
    pub fn queue_bad_actions(&mut self, robot_id: u32) {
        if let Some(robot) = self.robot_mut(robot_id) {
            robot.queue.push_back(QueuedAction::Bad);
        }
    }

    pub fn queue_view_command(&mut self, viewer: ClientToken, command: ViewCommand) {
        self.view_commands.push((viewer, command));
    }

    pub fn pending_actions(&self, robot_id: u32) -> bool {
        self.robot(robot_id).is_some_and(|r| !r.queue.is_empty())
    }

    pub fn time(&self) -> u32 {
        self.time
    }
    pub fn state(&self) -> SimState {
        self.state
    }
    pub fn params(&self) -> &Parameters {
        &self.params
    }
    pub fn lab(&self) -> &Lab {
        &self.lab
    }
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// The GPS offset added to every GPS reading (drawn from the seed; redrawn on Reset).
    pub fn gps_offset(&self) -> (f64, f64) {
        (self.gps_offset.x, self.gps_offset.y)
    }

    pub fn robots(&self) -> impl Iterator<Item = RobotSnapshot> + '_ {
        self.slots.iter().flatten().map(|r| RobotSnapshot {
            id: r.id,
            name: r.name.clone(),
            x: r.pos.x,
            y: r.pos.y,
            dir: r.dir,
            state: r.state,
            score: r.score_report(),
            collision_wall: r.collision_wall,
            collision_robot: r.collision_robot,
            left_out: r.out_left,
            right_out: r.out_right,
            start_x: r.start.x,
            start_y: r.start.y,
            returned: r.returned,
        })
    }

    /// How many robots the simulator holds (removed ones included).
    pub fn robot_count(&self) -> usize {
        self.slots.iter().flatten().count()
    }

    /// [`Simulator::robots`] into `out`, reusing its entries (and their strings).
    pub fn write_robots(&self, out: &mut Vec<RobotSnapshot>) {
        let mut count = 0;
        for r in self.slots.iter().flatten() {
            match out.get_mut(count) {
                Some(s) => {
                    s.id = r.id;
                    s.name.clone_from(&r.name);
                    s.x = r.pos.x;
                    s.y = r.pos.y;
                    s.dir = r.dir;
                    s.state = r.state;
                    r.write_score(&mut s.score);
                    s.collision_wall = r.collision_wall;
                    s.collision_robot = r.collision_robot;
                    s.left_out = r.out_left;
                    s.right_out = r.out_right;
                    s.start_x = r.start.x;
                    s.start_y = r.start.y;
                    s.returned = r.returned;
                }
                None => out.extend(self.robots().skip(count).take(1)),
            }
            count += 1;
        }
        out.truncate(count);
    }

    /// Like a viewer `<Start/>`: acts only when STOPPED.
    pub fn start(&mut self) {
        if self.state == SimState::Stopped {
            self.next_state = SimState::Running;
        }
    }

    /// Like a viewer `<Stop/>`: acts only when RUNNING.
    pub fn stop(&mut self) {
        if self.state == SimState::Running {
            self.next_state = SimState::Stopped;
        }
    }

    fn robot(&self, id: u32) -> Option<&Robot> {
        let index = usize::try_from(id).ok()?.checked_sub(1)?;
        self.slots.get(index)?.as_ref()
    }

    fn robot_mut(&mut self, id: u32) -> Option<&mut Robot> {
        let index = usize::try_from(id).ok()?.checked_sub(1)?;
        self.slots.get_mut(index)?.as_mut()
    }

    fn reply(&self) -> Reply {
        Reply::Ok(Box::new(self.params.clone()))
    }

    /// Exactly one step of spec §4.1.
    /// What the latest [`Simulator::step`] produced.
    pub fn last_output(&self) -> &StepOutput {
        &self.output
    }

    pub fn step(&mut self) -> &StepOutput {
        let out = &mut self.output;
        out.replies.clear();
        out.view_answers.clear();
        out.restarted_viewers.clear();
        out.late_requests_dropped = 0;
        out.bad_actions = 0;
        out.map_file = None;

        self.read_actions();
        self.check_in();
        self.run_view_commands();
        if self.state == SimState::Running {
            if self.time == 0 {
                // The steps before Start depend on when clients registered (wall-clock timing);
                // restarting every robot's stream here makes a run depend only on the seed.
                for (slot, robot) in self.slots.iter_mut().enumerate() {
                    if let Some(robot) = robot {
                        robot.noise = run_noise(self.seed, slot);
                    }
                }
            }
            self.time = self.time.saturating_add(1);
            if !self.map_written {
                self.map_written = true;
                self.output.map_file = self.scoring.map_file_name().and_then(|name| {
                    let targets: Vec<Point> = self
                        .lab
                        .targets
                        .iter()
                        .map(|t| Point::new(t.x, t.y))
                        .collect();
                    scoring::ground_truth_map(&self.world.geometry, &targets, self.scoring)
                        .map(|text| (name, text))
                });
            }
            self.move_robots();
            self.update_sensors(true);
            match self.scoring {
                ScoringMode::Competitive | ScoringMode::Mapping | ScoringMode::Planning => {
                    self.update_scores()
                }
                _ => self.update_other_scores(),
            }
        } else {
            if self.time == 0 {
                // Before the first running step every step draws the same noise, however many
                // of them there are.
                for (slot, robot) in self.slots.iter_mut().enumerate() {
                    if let Some(robot) = robot {
                        robot.idle_noise = idle_noise(self.seed, slot);
                    }
                }
            }
            self.update_sensors(false);
        }
        self.send_sensors();
        self.update_views();
        self.update_state();
        &self.output
    }

    fn read_actions(&mut self) {
        let limit = self.params.n_requests_per_cycle;
        let n_beacons = self.lab.beacons.len();
        let mut bad = 0;
        let mut dropped = 0;
        for robot in self.slots.iter_mut().flatten() {
            robot.say = None;
            robot.returning_led_received = false;
            robot.requests_granted = 0;
            let r = &mut robot.requested;
            r.collision = false;
            r.ground = false;
            r.compass = false;
            r.ir = [false; IR_SENSOR_COUNT];
            r.beacons.clear();
            r.beacons.resize(n_beacons, false);
            while let Some(action) = robot.queue.pop_front() {
                let actions = match action {
                    // The reference stops reading the queue for the step here; we only count.
                    QueuedAction::Bad => {
                        bad += 1;
                        continue;
                    }
                    QueuedAction::Good(actions) => actions,
                };
                if robot.state == RobotState::Removed {
                    continue;
                }
                if let Some(l) = actions.left_motor {
                    robot.in_left = if l.is_nan() {
                        0.0
                    } else {
                        l.clamp(-MAX_POWER, MAX_POWER)
                    };
                }
                if let Some(r) = actions.right_motor {
                    robot.in_right = if r.is_nan() {
                        0.0
                    } else {
                        r.clamp(-MAX_POWER, MAX_POWER)
                    };
                }
                if let Some(on) = actions.end_led {
                    robot.leds.end = on;
                }
                if let Some(on) = actions.returning_led {
                    robot.leds.returning = on;
                    robot.returning_led_received = true;
                }
                if let Some(on) = actions.visiting_led {
                    robot.leds.visiting = on;
                }
                for request in &actions.sensor_requests {
                    let slot: Option<&mut bool> = match request {
                        SensorId::Collision => Some(&mut robot.requested.collision),
                        SensorId::Ground => Some(&mut robot.requested.ground),
                        SensorId::Compass => Some(&mut robot.requested.compass),
                        SensorId::Ir(i) => robot.requested.ir.get_mut(usize::from(*i)),
                        SensorId::Beacon(b) => usize::try_from(*b)
                            .ok()
                            .and_then(|b| robot.requested.beacons.get_mut(b)),
                        // Known ids that are never requestable: they still count.
                        SensorId::Gps | SensorId::LineSensor => None,
                        SensorId::Unknown(_) => continue,
                    };
                    let known =
                        slot.is_some() || matches!(request, SensorId::Gps | SensorId::LineSensor);
                    if !known {
                        continue;
                    }
                    if robot.requests_granted < limit {
                        robot.requests_granted += 1;
                        if let Some(flag) = slot {
                            *flag = true;
                        }
                    } else {
                        dropped += 1;
                    }
                }
                if let Some(text) = &actions.say
                    && text.chars().count() <= MAX_SAY_LEN
                {
                    robot.say = Some(text.clone());
                }
            }
        }
        self.output.bad_actions = bad;
        self.output.late_requests_dropped = dropped;
    }

    fn check_in(&mut self) {
        while let Some((token, registration)) = self.registrations.pop_front() {
            match registration {
                Registration::View => {
                    if self.state == SimState::Init {
                        self.next_state = SimState::Stopped;
                    }
                    if !self.viewers.contains(&token) {
                        self.viewers.push(token);
                    }
                    let reply = self.reply();
                    self.output
                        .replies
                        .push((token, RegistrationOutcome::AcceptedView { reply }));
                }
                Registration::Panel => {
                    let reply = self.reply();
                    self.output
                        .replies
                        .push((token, RegistrationOutcome::AcceptedView { reply }));
                }
                Registration::RobotBeacon { name, .. } => {
                    self.output
                        .replies
                        .push((token, RegistrationOutcome::Refused { name }));
                }
                Registration::Robot(robot) => {
                    let outcome = self.register_robot(robot);
                    self.output.replies.push((token, outcome));
                }
            }
        }
    }

    fn register_robot(&mut self, reg: crate::protocol::RobotRegistration) -> RegistrationOutcome {
        if self.state == SimState::Running {
            return RegistrationOutcome::Refused { name: reg.name };
        }
        if self.state == SimState::Init {
            self.next_state = SimState::Stopped;
        }
        let index = if reg.id == 0 {
            self.slots.iter().position(|s| s.is_none())
        } else {
            usize::try_from(reg.id - 1)
                .ok()
                .filter(|&i| i < self.slots.len())
                .filter(|&i| self.slots[i].is_none())
        };
        let (Some(index), Some(start)) = (index, index.and_then(|i| self.grid.positions.get(i)))
        else {
            return RegistrationOutcome::Refused { name: reg.name };
        };
        let mut ir_angles = crate::protocol::DEFAULT_IR_ANGLES_DEG.map(f64::to_radians);
        for placement in &reg.ir_sensors {
            if let Some(angle) = ir_angles.get_mut(usize::from(placement.id))
                && placement.angle_deg.is_finite()
            {
                *angle = placement.angle_deg.to_radians();
            }
        }
        let p = &self.params;
        let n_targets = self.lab.targets.len();
        let pos = Point::new(start.x, start.y);
        let dir = wrap_once(start.dir_deg.to_radians());
        let id = u32::try_from(index + 1).unwrap_or(u32::MAX);
        let mut robot = Robot {
            id,
            name: reg.name,
            pos,
            dir,
            next_pos: pos,
            next_dir: dir,
            ir_angles,
            in_left: 0.0,
            in_right: 0.0,
            out_left: 0.0,
            out_right: 0.0,
            leds: Leds::default(),
            returning_led_received: false,
            start: pos,
            returned: false,
            say: None,
            requested: Requested {
                beacons: vec![false; self.lab.beacons.len()],
                ..Requested::default()
            },
            requests_granted: 0,
            queue: VecDeque::new(),
            collision_wall: false,
            collision_robot: false,
            previous_collision: false,
            state: RobotState::Stopped,
            resume_state: RobotState::Running,
            remove_requested: false,
            penalty: if self.scoring.competitive_start() {
                100 + 100 * i64::try_from(n_targets).unwrap_or(0)
            } else {
                0
            },
            score: 0,
            arrival_time: 0,
            returning_time: 0,
            return_start: 0,
            collisions: 0,
            visited: vec![false; n_targets],
            visited_mask: String::new(),
            d_arrival: 0.0,
            ir_fifo: std::array::from_fn(|_| Fifo::new(p.obstacle_latency, 0.0)),
            beacon_fifo: (0..self.lab.beacons.len())
                .map(|_| Fifo::new(p.beacon_latency, BeaconReading::NotVisible))
                .collect(),
            compass_fifo: Fifo::new(p.compass_latency, 0.0),
            ground_fifo: Fifo::new(p.ground_latency, -1),
            collision_fifo: Fifo::new(p.collision_latency, false),
            gps: Gps {
                x: 0.0,
                y: 0.0,
                dir: None,
            },
            line: [false; 7],
            noise: run_noise(self.seed, index),
            idle_noise: idle_noise(self.seed, index),
            loop_entered: 0,
            line_entered: Default::default(),
        };
        robot.refresh_mask();
        self.slots[index] = Some(robot);
        RegistrationOutcome::Accepted {
            robot_id: id,
            reply: self.reply(),
        }
    }

    fn run_view_commands(&mut self) {
        if self.view_commands.is_empty() {
            return;
        }
        let mut commands = std::mem::take(&mut self.view_commands);
        let viewers = self.viewers.clone();
        'viewers: for viewer in viewers {
            for (token, command) in commands.iter() {
                if *token != viewer {
                    continue;
                }
                match command {
                    ViewCommand::Start => self.start(),
                    ViewCommand::Stop => self.stop(),
                    ViewCommand::LabReq => self
                        .output
                        .view_answers
                        .push((viewer, SimMessage::Lab(Box::new(self.lab.clone())))),
                    ViewCommand::GridReq => self
                        .output
                        .view_answers
                        .push((viewer, SimMessage::Grid(self.grid.clone()))),
                    ViewCommand::RemoveRobot { id } => {
                        if let Some(robot) = self.robot_mut(*id) {
                            robot.remove_requested = true;
                        }
                    }
                    ViewCommand::Reset => {
                        self.reset();
                        break 'viewers;
                    }
                }
            }
        }
        commands.clear();
        self.view_commands = commands;
    }

    fn reset(&mut self) {
        self.output.restarted_viewers.append(&mut self.viewers);
        for slot in &mut self.slots {
            *slot = None;
        }
        self.time = 0;
        self.state = SimState::Init;
        self.next_state = SimState::Init;
        self.gps_offset = draw_gps_offset(&mut self.rng);
    }

    fn move_robots(&mut self) {
        let motor_std = self.params.motors_noise / 100.0;
        for robot in self.slots.iter_mut().flatten() {
            if robot.state == RobotState::Removed {
                continue;
            }
            let gain_left = 1.0 + robot.noise.gaussian(motor_std);
            let gain_right = 1.0 + robot.noise.gaussian(motor_std);
            robot.out_left = (robot.in_left + robot.out_left) / 2.0 * gain_left;
            robot.out_right = (robot.in_right + robot.out_right) / 2.0 * gain_right;
            let v = (robot.out_left + robot.out_right) / 2.0;
            let omega = (robot.out_right - robot.out_left) / (2.0 * ROBOT_RADIUS);
            robot.next_pos = Point::new(
                robot.pos.x + v * robot.dir.cos(),
                robot.pos.y + v * robot.dir.sin(),
            );
            robot.next_dir = wrap_once(robot.dir + omega);
            robot.collision_wall = false;
            robot.collision_robot = false;
        }
        for robot in self.slots.iter_mut().flatten() {
            if robot.state == RobotState::Removed {
                continue;
            }
            robot.collision_wall = self.world.touches_wall(robot.next_pos);
        }
        let n = self.slots.len();
        for i in 0..n {
            for j in i + 1..n {
                let (left, right) = self.slots.split_at_mut(j);
                let (Some(a), Some(b)) = (left[i].as_mut(), right[0].as_mut()) else {
                    continue;
                };
                if a.state == RobotState::Removed || b.state == RobotState::Removed {
                    continue;
                }
                if a.next_pos.dist(b.next_pos) < 2.0 * ROBOT_RADIUS {
                    if a.moving_towards(b.pos) {
                        a.collision_robot = true;
                    }
                    if b.moving_towards(a.pos) {
                        b.collision_robot = true;
                    }
                }
            }
        }
        for robot in self.slots.iter_mut().flatten() {
            match robot.state {
                RobotState::Removed | RobotState::Stopped | RobotState::Finished => continue,
                _ => {}
            }
            if !robot.collided() {
                robot.pos = robot.next_pos;
            }
            robot.dir = robot.next_dir;
        }
    }

    fn update_sensors(&mut self, running: bool) {
        let params = &self.params;
        let world = &self.world;
        self.positions_scratch.clear();
        self.positions_scratch.extend(
            self.slots
                .iter()
                .map(|s| s.as_ref().map(|r| (r.pos, r.state == RobotState::Removed))),
        );
        let others = &self.positions_scratch;
        let obstacle_std = params.obstacle_noise;
        let beacon_std = params.beacon_noise.to_radians();
        let compass_std = params.compass_noise.to_radians();
        for (index, slot) in self.slots.iter_mut().enumerate() {
            let Some(robot) = slot.as_mut() else { continue };
            if robot.state == RobotState::Removed {
                continue;
            }
            let c = robot.pos;
            let theta = robot.dir;
            let rng = if running {
                &mut robot.noise
            } else {
                &mut robot.idle_noise
            };
            for k in 0..IR_SENSOR_COUNT {
                let psi = theta + robot.ir_angles[k];
                let p = c.plus(Point::polar(psi).scale(ROBOT_RADIUS));
                let d = ir_distance(world, others, index, p, psi);
                let ideal = match d {
                    Some(d) if d > 0.01 => 1.0 / d,
                    _ => 100.0,
                };
                let value = round_tenth(ideal + rng.gaussian(obstacle_std));
                robot.ir_fifo[k].push(value);
            }
            for (b, beacon) in self.lab.beacons.iter().enumerate() {
                let target = Point::new(beacon.x, beacon.y);
                let distance = c.dist(target);
                let bearing = c.bearing_to(target);
                let blocked = world.blocks(c, bearing, beacon.height, distance);
                let noisy = normalize(bearing - theta) + rng.gaussian(beacon_std);
                let reading = if !blocked && noisy.abs() <= params.beacon_aperture {
                    BeaconReading::Visible(round_unit(wrap_once(noisy).to_degrees()))
                } else {
                    BeaconReading::NotVisible
                };
                if let Some(fifo) = robot.beacon_fifo.get_mut(b) {
                    fifo.push(reading);
                }
            }
            let compass = round_unit(wrap_once(theta + rng.gaussian(compass_std)).to_degrees());
            robot.compass_fifo.push(compass);
            let ground = self
                .lab
                .targets
                .iter()
                .rposition(|t| c.dist(Point::new(t.x, t.y)) <= t.radius - ROBOT_RADIUS)
                .and_then(|i| i32::try_from(i).ok())
                .unwrap_or(-1);
            robot.ground_fifo.push(ground);
            let collided = robot.collision_wall || robot.collision_robot;
            robot.collision_fifo.push(collided);
            if params.gps {
                let x = round_tenth(c.x + rng.gaussian(params.gps_lin_noise) + self.gps_offset.x);
                let y = round_tenth(c.y + rng.gaussian(params.gps_lin_noise) + self.gps_offset.y);
                // The heading is drawn like the reference does but never sent.
                let _ = rng.gaussian(params.gps_dir_noise);
                robot.gps = Gps { x, y, dir: None };
            }
            for (bit, lateral) in robot.line.iter_mut().zip(LINE_SENSOR_OFFSETS) {
                let point = c.plus(Point::new(LINE_SENSOR_AHEAD, lateral).rotate(theta));
                let truth = world.inside_inner_wall(point);
                *bit = if rng.keep(params.line_sensor_true_prob) {
                    truth
                } else {
                    !truth
                };
            }
        }
    }

    /// Build the path graph and the distance field of every start position now, instead of
    /// lazily at the first step that needs D (a real-time server should call this before
    /// running, so that the first return does not stall a cycle).
    pub fn prepare_path_distances(&mut self) {
        for slot in 0..self.path_fields.len() {
            let _ = self.path_field(slot);
        }
    }

    fn path_field(&mut self, slot: usize) -> Option<(&PathGraph, &PathField)> {
        let graph = self
            .path_graph
            .get_or_insert_with(|| PathGraph::build(&self.world.geometry));
        let start = self.grid.positions.get(slot)?;
        let start = Point::new(start.x, start.y);
        let field = self
            .path_fields
            .get_mut(slot)?
            .get_or_insert_with(|| graph.field_from(start));
        Some((graph, field))
    }

    fn path_distance(&mut self, slot: usize, query: Point) -> f64 {
        match self.path_field(slot) {
            Some((graph, field)) => graph.distance(field, query),
            None => f64::MAX,
        }
    }

    fn path_ratio(&mut self, slot: usize) -> i64 {
        let Some((pos, d_arrival)) = self.slots[slot].as_ref().map(|r| (r.pos, r.d_arrival)) else {
            return 0;
        };
        let current = self.path_distance(slot, pos) as f32 as f64;
        let ratio = (100.0 * current / d_arrival).floor();
        if ratio.is_finite() && ratio >= 0.0 && ratio <= u32::MAX as f64 {
            ratio as i64
        } else {
            0
        }
    }

    fn on_target_lowest(&self, p: Point) -> Option<usize> {
        self.lab
            .targets
            .iter()
            .position(|t| p.dist(Point::new(t.x, t.y)) <= t.radius - ROBOT_RADIUS)
    }

    fn update_scores(&mut self) {
        let t = self.time;
        let sim_time = self.params.sim_time;
        let wall_penalty = self.params.collision_wall_penalty as i64;
        let robot_penalty = self.params.collision_robot_penalty as i64;
        for slot in 0..self.slots.len() {
            let Some(robot) = self.slots[slot].as_mut() else {
                continue;
            };
            if matches!(robot.state, RobotState::Finished | RobotState::Removed) {
                continue;
            }
            robot.penalty += robot.collision_edge(wall_penalty, robot_penalty);
            let state = robot.state;
            let pos = robot.pos;
            let on_target = self.on_target_lowest(pos);
            match state {
                RobotState::Running => self.score_running(slot, t, on_target),
                RobotState::Returning => self.score_returning(slot, t, sim_time, on_target),
                _ => {}
            }
        }
    }

    /// The score of modes 1 and 4–7 (spec §7.3; our reading in the module docs).
    fn update_other_scores(&mut self) {
        let wall_penalty = self.params.collision_wall_penalty as i64;
        let robot_penalty = self.params.collision_robot_penalty as i64;
        let mode = self.scoring;
        for slot in 0..self.slots.len() {
            let Some(robot) = self.slots[slot].as_mut() else {
                continue;
            };
            if matches!(robot.state, RobotState::Finished | RobotState::Removed) {
                continue;
            }
            let collision_cost = robot.collision_edge(wall_penalty, robot_penalty);
            match mode {
                ScoringMode::Control => {
                    robot.penalty -= collision_cost;
                    if let Some(cells) = self.control_loops.get(slot)
                        && !cells.is_empty()
                    {
                        let next = cells.get(robot.loop_entered % cells.len()).copied();
                        if next == Some(scoring::cell_of(robot.pos, 2.0)) {
                            robot.loop_entered += 1;
                            robot.penalty += 10;
                        }
                    }
                }
                ScoringMode::LineControl { diagonal } => {
                    let size = ScoringMode::line_cell_size(diagonal);
                    let cell = scoring::cell_of(robot.pos, size);
                    if !self.line_path.contains(&cell) {
                        robot.penalty -= 10;
                    } else if robot.line_entered.insert(cell) {
                        robot.penalty += 10;
                    }
                }
                ScoringMode::LineMapping { .. } => {
                    robot.penalty -= collision_cost;
                    let clear = !self
                        .world
                        .geometry
                        .walls
                        .iter()
                        .any(|w| w.distance_to(robot.pos) <= ROBOT_RADIUS);
                    if clear {
                        robot.penalty += 10;
                    }
                }
                _ => {}
            }
            robot.score = robot.penalty;
        }
    }

    fn all_visited(robot: &Robot) -> bool {
        robot.visited.iter().all(|&v| v)
    }

    fn visit(robot: &mut Robot, on_target: Option<usize>) {
        match on_target {
            Some(k) => {
                if let Some(v) = robot.visited.get_mut(k)
                    && !*v
                {
                    *v = true;
                    robot.penalty -= 100;
                    robot.refresh_mask();
                }
            }
            None => robot.penalty += 5,
        }
    }

    fn score_running(&mut self, slot: usize, t: u32, on_target: Option<usize>) {
        let Some(robot) = self.slots[slot].as_mut() else {
            return;
        };
        robot.score = robot.penalty;
        let all = Self::all_visited(robot);
        if robot.leds.end && on_target.is_some() && all {
            let pos = robot.pos;
            let d = self.path_distance(slot, pos);
            let f = {
                let Some(robot) = self.slots[slot].as_mut() else {
                    return;
                };
                robot.d_arrival = d;
                robot.arrival_time = t;
                robot.returning_time = 0;
                self.path_ratio(slot)
            };
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        } else if robot.leds.returning && on_target.is_some() && all {
            let pos = robot.pos;
            let d = self.path_distance(slot, pos);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.d_arrival = d;
                robot.return_start = t;
                robot.returning_time = 0;
                robot.penalty -= 100;
            }
            let f = self.path_ratio(slot);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        } else if robot.leds.visiting {
            Self::visit(robot, on_target);
            robot.score = 100 + robot.penalty;
        }
        if let Some(robot) = self.slots[slot].as_mut()
            && !robot.visited.iter().any(|&v| v)
        {
            robot.arrival_time = t;
        }
    }

    fn score_returning(&mut self, slot: usize, t: u32, sim_time: u32, on_target: Option<usize>) {
        let Some(robot) = self.slots[slot].as_mut() else {
            return;
        };
        if t == sim_time && !robot.leds.end {
            robot.penalty += 15;
        }
        robot.returning_time = t.saturating_sub(robot.return_start);
        let f = self.path_ratio(slot);
        let Some(robot) = self.slots[slot].as_mut() else {
            return;
        };
        robot.score = robot.penalty + f;
        let all = Self::all_visited(robot);
        if robot.leds.returning && robot.returning_led_received && on_target.is_some() && all {
            let pos = robot.pos;
            let d = self.path_distance(slot, pos);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.d_arrival = d;
                robot.return_start = t;
                robot.returning_time = 0;
            }
            let f = self.path_ratio(slot);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        } else if robot.leds.visiting {
            Self::visit(robot, on_target);
            let f = self.path_ratio(slot);
            if let Some(robot) = self.slots[slot].as_mut() {
                robot.score = robot.penalty + f;
            }
        }
    }

    fn send_sensors(&mut self) {
        let params = &self.params;
        let buttons = Buttons {
            start: self.next_state == SimState::Running,
            stop: self.next_state == SimState::Stopped,
        };
        let out = &mut self.output.measures;
        let mut count = 0;
        for robot in self.slots.iter().flatten() {
            if robot.state == RobotState::Removed {
                continue;
            }
            if out.len() <= count {
                out.push((0, Measures::default()));
            }
            let (id, m) = &mut out[count];
            count += 1;
            *id = robot.id;
            m.time = self.time;
            let req = &robot.requested;
            m.collision = (!params.collision_requestable || req.collision)
                .then(|| robot.collision_fifo.read());
            m.compass = (params.compass_sensor && (!params.compass_requestable || req.compass))
                .then(|| robot.compass_fifo.read());
            m.ground = (!params.ground_requestable || req.ground).then(|| robot.ground_fifo.read());
            for k in 0..IR_SENSOR_COUNT {
                m.ir[k] =
                    (!params.obstacle_requestable || req.ir[k]).then(|| robot.ir_fifo[k].read());
            }
            m.beacons.clear();
            if params.beacon_sensor {
                for (b, fifo) in robot.beacon_fifo.iter().enumerate() {
                    let requested = req.beacons.get(b).copied().unwrap_or(false);
                    if !params.beacon_requestable || requested {
                        m.beacons.push(BeaconMeasure {
                            id: u32::try_from(b).unwrap_or(u32::MAX),
                            reading: fifo.read(),
                        });
                    }
                }
            }
            m.gps = params.gps.then_some(robot.gps);
            m.line_sensor = Some(robot.line);
            m.messages.clear();
            for speaker in self.slots.iter().flatten() {
                if speaker.state == RobotState::Removed {
                    continue;
                }
                if let Some(text) = &speaker.say
                    && !text.is_empty()
                    && speaker.pos.dist(robot.pos) < HEARING_RANGE
                {
                    m.messages.push(HeardMessage {
                        from: speaker.id,
                        text: text.clone(),
                    });
                }
            }
            if params.score_sensor {
                let score = m.score.get_or_insert_with(ScoreReport::default);
                robot.write_score(score);
            } else {
                m.score = None;
            }
            m.leds = Some(robot.leds);
            m.buttons = Some(buttons);
        }
        out.truncate(count);
    }

    fn update_views(&mut self) {
        let out = &mut self.output.view_robots;
        let mut count = 0;
        for robot in self.slots.iter().flatten() {
            if out.len() <= count {
                out.push(ViewRobot {
                    name: String::new(),
                    id: 0,
                    time: 0,
                    score: ScoreReport::default(),
                    state: RobotState::Stopped,
                    x: 0.0,
                    y: 0.0,
                    dir_deg: 0.0,
                });
            }
            let v = &mut out[count];
            count += 1;
            v.name.clone_from(&robot.name);
            v.id = robot.id;
            v.time = self.time;
            robot.write_score(&mut v.score);
            v.state = robot.state;
            v.x = robot.pos.x;
            v.y = robot.pos.y;
            v.dir_deg = robot.dir.to_degrees();
        }
        out.truncate(count);
    }

    fn update_state(&mut self) {
        let timed = self.params.sim_time > 0;
        if timed && self.time >= self.params.sim_time && self.state != SimState::Init {
            self.next_state = SimState::Finished;
        }
        self.state = self.next_state;
        let sim_state = self.state;
        for slot in 0..self.slots.len() {
            let Some(robot) = self.slots[slot].as_ref() else {
                continue;
            };
            if robot.remove_requested {
                if let Some(robot) = self.slots[slot].as_mut() {
                    robot.state = RobotState::Removed;
                }
                continue;
            }
            if sim_state == SimState::Finished {
                continue;
            }
            let new_state = match robot.state {
                RobotState::Running | RobotState::Returning if sim_state == SimState::Stopped => {
                    Some(RobotState::Stopped)
                }
                RobotState::Running if robot.leds.end => Some(RobotState::Finished),
                RobotState::Running if robot.leds.returning => {
                    let on_target = self.on_target_lowest(robot.pos).is_some();
                    if on_target && Self::all_visited(robot) {
                        Some(RobotState::Returning)
                    } else {
                        Some(RobotState::Finished)
                    }
                }
                RobotState::Returning if robot.leds.end => Some(RobotState::Finished),
                RobotState::Stopped if sim_state != SimState::Stopped => Some(robot.resume_state),
                _ => None,
            };
            if let (Some(new_state), Some(robot)) = (new_state, self.slots[slot].as_mut()) {
                if new_state == RobotState::Stopped {
                    robot.resume_state = robot.state;
                }
                robot.returned |= new_state == RobotState::Returning;
                robot.state = new_state;
            }
        }
    }
}

/// The IR distance candidates of spec §6.1 for a sensor at `p` pointing along `psi`.
fn ir_distance(
    world: &World,
    robots: &[Option<(Point, bool)>],
    own: usize,
    p: Point,
    psi: f64,
) -> Option<f64> {
    let cone = Cone::new(p, psi);
    let mut best = world.cast_three(&cone);
    if let Some(d) = world.nearest_corner(&cone, best.unwrap_or(f64::INFINITY))
        && best.is_none_or(|b| d < b)
    {
        best = Some(d);
    }
    let consider = |best: &mut Option<f64>, d: f64| {
        if best.is_none_or(|b| d < b) {
            *best = Some(d);
        }
    };
    for (k, other) in robots.iter().enumerate() {
        let Some((q, removed)) = other else { continue };
        if k == own || *removed {
            continue;
        }
        let distance = q.dist(p);
        // Every candidate of another robot is at least D − 0.5 (its nearest point): one that
        // far cannot win, so skip its trigonometry.
        if best.is_some_and(|b| distance - ROBOT_RADIUS > b + 1e-6) {
            continue;
        }
        let delta = angle_diff_abs(p.bearing_to(*q), psi);
        let margin = (ROBOT_RADIUS / distance).asin();
        // A sensor inside the other disc reads 100 whatever its direction (03-robots-say).
        if delta <= IR_HALF_CONE || distance < ROBOT_RADIUS {
            consider(&mut best, distance - ROBOT_RADIUS);
        } else if delta <= IR_HALF_CONE + margin {
            let off = delta - IR_HALF_CONE;
            let l = distance * off.sin();
            consider(&mut best, distance * off.cos() - (0.25 - l * l).sqrt());
        }
    }
    best
}

#[cfg(test)]
mod spatial_equivalence {
    //! The grid queries against a scan of every wall (the engine before the grid): the same
    //! answers, bit for bit, at random poses in every shared and bundled lab.
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::{Path, PathBuf};

    fn shared_dir() -> PathBuf {
        if let Ok(dir) = std::env::var("CIBERRATO_SHARED") {
            return PathBuf::from(dir);
        }
        let beside = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared");
        if beside.exists() {
            return beside;
        }
        PathBuf::from("/work/shared")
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

    /// The engine's cast before the grid: one pass over every edge with a running bound.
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
                    if let Some(t) = super::super::geometry::ray_segment_distance_dir(p, d, a, b) {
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
                if t_num >= -EPS * denom
                    && s_num >= -EPS * denom
                    && s_num <= (1.0 + EPS) * denom
                    && t_num < best * denom
                {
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

    fn grid_walls_in_cone(world: &World, cone: &Cone) -> Option<f64> {
        let mut best = world.cast_three(cone);
        if let Some(d) = world.nearest_corner(cone, best.unwrap_or(f64::INFINITY))
            && best.is_none_or(|b| d < b)
        {
            best = Some(d);
        }
        best
    }

    #[test]
    fn grid_queries_equal_full_scans_in_every_lab() {
        let mut files = Vec::new();
        lab_files(&shared_dir().join("labs"), &mut files);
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
                let p = Point::new(
                    rng.random_range(-1.0..lab.width + 1.0),
                    rng.random_range(-1.0..lab.height + 1.0),
                );
                // Half the queries on a 0.1 lattice and a 15° heading, as robots often are.
                let (p, psi) = if rng.random_bool(0.5) {
                    let snap = |v: f64| (v * 10.0).round() / 10.0;
                    let k = f64::from(rng.random_range(-12..12i32));
                    (Point::new(snap(p.x), snap(p.y)), k * PI / 12.0)
                } else {
                    (p, rng.random_range(-PI..PI))
                };
                let cone = Cone::new(p, psi);
                assert_eq!(
                    grid_walls_in_cone(&world, &cone).map(f64::to_bits),
                    scan_walls_in_cone(&world, &cone).map(f64::to_bits),
                    "{}: IR at {p:?} towards {psi}",
                    path.display()
                );
                let touching = world
                    .solid_edges
                    .iter()
                    .map(|&(a, b, _)| {
                        super::super::geometry::point_segment_distance_squared(p, a, b)
                    })
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
                    < ROBOT_RADIUS;
                assert_eq!(world.touches_wall(p), touching, "{}: {p:?}", path.display());
                assert_eq!(
                    world.inside_inner_wall(p),
                    world.geometry.inside_any_wall(p),
                    "{}: {p:?}",
                    path.display()
                );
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
                        super::super::geometry::ray_segment_distance_dir(
                            p,
                            Point::polar(bearing),
                            a,
                            b,
                        )
                    })
                    .reduce(f64::min)
                    .is_some_and(|d| d < distance);
                assert_eq!(
                    world.blocks(p, bearing, height, distance),
                    scan,
                    "{}: beacon from {p:?} to {target:?}",
                    path.display()
                );
                compared += 1;
            }
        }
        assert!(compared >= 80_000);
    }
}
