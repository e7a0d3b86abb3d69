//! A tiny kinematic world for closed-loop agent tests: segment walls (the border included), the
//! motor model and kinematics of spec §5, IR sensors of §6.1 (three rays and the corners in each
//! cone, and other robots), compass, beacon, ground, wall and robot collisions (§5.3) and
//! Say/hear within 8 units (§3.4), optionally with the reference's default noise. It is a test
//! double only, far simpler than the embedded simulator.

use std::f64::consts::PI;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::agent::percept::wrap_angle;
use crate::protocol::{
    Actions, BeaconMeasure, BeaconReading, Buttons, HeardMessage, Leds, Measures, Parameters,
};

type Segment = ((f64, f64), (f64, f64));

/// One robot's true state.
#[derive(Debug, Clone)]
pub struct Body {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    out: (f64, f64),
    input: (f64, f64),
    pub leds: Leds,
    pub visited_at: Option<u32>,
    pub finished_at: Option<u32>,
    pub collisions: u32,
    colliding: bool,
    say: Option<String>,
    /// Ground readings so far, for GroundLatency.
    ground_history: Vec<i32>,
}

pub struct World {
    pub walls: Vec<Segment>,
    pub beacon: (f64, f64),
    pub target_radius: f64,
    /// Walls hide the beacon (they are at least as high as it).
    pub walls_hide_beacon: bool,
    /// The beacon sensor switch (BeaconSensor).
    pub beacon_sensor: bool,
    pub bodies: Vec<Body>,
    pub time: u32,
    /// GroundLatency: the ground value reported is the one measured this many updates ago.
    pub ground_latency: usize,
    ir_angles: [f64; 4],
    /// Reference default noise (spec §1.5) when set: motors 1.5 %, compass and beacon 2°, IR 0.1.
    noise: Option<ChaCha8Rng>,
}

fn ray_segment(p: (f64, f64), angle: f64, s: Segment) -> Option<f64> {
    let (dx, dy) = (angle.cos(), angle.sin());
    let ((ax, ay), (bx, by)) = s;
    let (ex, ey) = (bx - ax, by - ay);
    let denom = dx * ey - dy * ex;
    if denom.abs() < 1e-12 {
        return None;
    }
    let t = ((ax - p.0) * ey - (ay - p.1) * ex) / denom;
    let u = ((ax - p.0) * dy - (ay - p.1) * dx) / denom;
    (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
}

fn point_segment(p: (f64, f64), s: Segment) -> f64 {
    let ((ax, ay), (bx, by)) = s;
    let (ex, ey) = (bx - ax, by - ay);
    let len2 = ex * ex + ey * ey;
    let u = if len2 > 0.0 {
        (((p.0 - ax) * ex + (p.1 - ay) * ey) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - ax - u * ex).hypot(p.1 - ay - u * ey)
}

/// Spec §5.3 "moving towards p".
fn moving_towards(b: &Body, v: f64, p: (f64, f64)) -> bool {
    if (b.x, b.y) == p {
        return false;
    }
    let alpha = ((p.1 - b.y).atan2(p.0 - b.x) - b.heading).abs();
    if v > 0.0 {
        !(PI / 2.0..=3.0 * PI / 2.0).contains(&alpha)
    } else if v < 0.0 {
        alpha > PI / 2.0 && alpha < 3.0 * PI / 2.0
    } else {
        false
    }
}

impl World {
    pub fn new(width: f64, height: f64, start: (f64, f64, f64), beacon: (f64, f64)) -> World {
        let corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)];
        let walls = (0..4).map(|i| (corners[i], corners[(i + 1) % 4])).collect();
        let mut world = World {
            walls,
            beacon,
            target_radius: 1.0,
            walls_hide_beacon: false,
            beacon_sensor: true,
            bodies: Vec::new(),
            time: 0,
            ground_latency: 0,
            ir_angles: [0.0, 60.0, -60.0, 180.0].map(f64::to_radians),
            noise: None,
        };
        world.add_robot(start);
        world
    }

    pub fn add_robot(&mut self, start: (f64, f64, f64)) {
        self.bodies.push(Body {
            x: start.0,
            y: start.1,
            heading: start.2,
            out: (0.0, 0.0),
            input: (0.0, 0.0),
            leds: Leds::default(),
            visited_at: None,
            finished_at: None,
            collisions: 0,
            colliding: false,
            say: None,
            ground_history: Vec::new(),
        });
    }

    /// The first robot.
    pub fn robot(&self) -> &Body {
        &self.bodies[0]
    }

    /// Switch on the reference's default noise, drawn from `seed`.
    pub fn with_noise(mut self, seed: u64) -> World {
        self.noise = Some(ChaCha8Rng::seed_from_u64(seed));
        self
    }

    pub fn params() -> Parameters {
        Parameters {
            beacon_sensor: true,
            compass_noise: 0.0,
            beacon_noise: 0.0,
            obstacle_noise: 0.0,
            motors_noise: 0.0,
            ..Parameters::default()
        }
    }

    /// The parameters the world's noise corresponds to.
    pub fn noisy_params() -> Parameters {
        Parameters {
            beacon_sensor: true,
            ..Parameters::default()
        }
    }

    fn gauss(&mut self, std: f64) -> f64 {
        match (&mut self.noise, Normal::new(0.0, std)) {
            (Some(rng), Ok(normal)) => normal.sample(rng),
            _ => 0.0,
        }
    }

    pub fn on_target(&self, i: usize) -> bool {
        let b = &self.bodies[i];
        (b.x - self.beacon.0).hypot(b.y - self.beacon.1) <= self.target_radius - 0.5
    }

    fn ir(&mut self, i: usize, s: usize) -> f64 {
        let b = &self.bodies[i];
        let psi = b.heading + self.ir_angles[s];
        let p = (b.x + 0.5 * psi.cos(), b.y + 0.5 * psi.sin());
        let mut d = f64::INFINITY;
        for a in [psi, psi + PI / 6.0, psi - PI / 6.0] {
            for w in &self.walls {
                if let Some(t) = ray_segment(p, a, *w) {
                    d = d.min(t);
                }
            }
        }
        for w in &self.walls {
            for c in [w.0, w.1] {
                let bearing = (c.1 - p.1).atan2(c.0 - p.0);
                if wrap_angle(bearing - psi).abs() <= PI / 6.0 {
                    d = d.min((c.0 - p.0).hypot(c.1 - p.1));
                }
            }
        }
        for (j, other) in self.bodies.iter().enumerate() {
            if j == i {
                continue;
            }
            let dist = (other.x - p.0).hypot(other.y - p.1);
            let delta = wrap_angle((other.y - p.1).atan2(other.x - p.0) - psi).abs();
            let m = (0.5 / dist).min(1.0).asin();
            if delta <= PI / 6.0 {
                d = d.min(dist - 0.5);
            } else if delta <= PI / 6.0 + m {
                let off = delta - PI / 6.0;
                let l = dist * off.sin();
                d = d.min(dist * off.cos() - (0.25 - l * l).max(0.0).sqrt());
            }
        }
        let ideal = if d > 0.01 && d.is_finite() {
            1.0 / d
        } else {
            100.0
        };
        let noisy = ideal + self.gauss(0.1);
        (10.0 * noisy + 0.5).floor() / 10.0
    }

    fn beacon_reading(&mut self, i: usize) -> BeaconReading {
        let b = &self.bodies[i];
        let (bx, by) = self.beacon;
        let distance = (bx - b.x).hypot(by - b.y);
        let angle = (by - b.y).atan2(bx - b.x);
        let hidden = self.walls_hide_beacon
            && self
                .walls
                .iter()
                .any(|w| ray_segment((b.x, b.y), angle, *w).is_some_and(|t| t < distance));
        let heading = b.heading;
        if hidden {
            BeaconReading::NotVisible
        } else {
            let noise = self.gauss(2f64.to_radians());
            let bearing = wrap_angle(angle - heading + noise);
            BeaconReading::Visible((bearing.to_degrees() + 0.5).floor())
        }
    }

    /// The Measures robot `i` gets this cycle.
    pub fn measures_of(&mut self, i: usize) -> Measures {
        let now = if self.on_target(i) { 0 } else { -1 };
        let latency = self.ground_latency;
        let history = &mut self.bodies[i].ground_history;
        history.push(now);
        let ground = history
            .len()
            .checked_sub(1 + latency)
            .and_then(|k| history.get(k).copied())
            .unwrap_or(-1);
        let compass = wrap_angle(self.bodies[i].heading + self.gauss(2f64.to_radians()));
        let ir = [0, 1, 2, 3].map(|s| Some(self.ir(i, s)));
        let beacon = self.beacon_reading(i);
        let me = &self.bodies[i];
        let messages = self
            .bodies
            .iter()
            .enumerate()
            .filter_map(|(k, b)| {
                let text = b.say.clone()?;
                ((b.x - me.x).hypot(b.y - me.y) < 8.0).then(|| HeardMessage {
                    from: k as u32 + 1,
                    text,
                })
            })
            .collect();
        Measures {
            time: self.time,
            collision: Some(me.colliding),
            compass: Some((compass.to_degrees() + 0.5).floor()),
            ground: Some(ground),
            ir,
            beacons: if self.beacon_sensor {
                vec![BeaconMeasure {
                    id: 0,
                    reading: beacon,
                }]
            } else {
                Vec::new()
            },
            messages,
            leds: Some(me.leds),
            buttons: Some(Buttons {
                start: true,
                stop: false,
            }),
            ..Measures::default()
        }
    }

    pub fn measures(&mut self) -> Measures {
        self.measures_of(0)
    }

    /// Robot `i`'s actions for the next step.
    pub fn apply_to(&mut self, i: usize, a: &Actions) {
        let b = &mut self.bodies[i];
        let clamp = |v: f64| v.clamp(-0.15, 0.15);
        if let Some(l) = a.left_motor {
            b.input.0 = clamp(l);
        }
        if let Some(r) = a.right_motor {
            b.input.1 = clamp(r);
        }
        if let Some(v) = a.visiting_led {
            b.leds.visiting = v;
        }
        if let Some(e) = a.end_led {
            b.leds.end = e;
        }
        b.say = a.say.clone().filter(|s| s.len() <= 100);
    }

    pub fn apply(&mut self, a: &Actions) {
        self.apply_to(0, a);
    }

    /// One running step (spec §4.1): move, collide, commit, score.
    pub fn step(&mut self) {
        self.time += 1;
        let n = self.bodies.len();
        let mut next = Vec::with_capacity(n);
        for i in 0..n {
            let (gl, gr) = (1.0 + self.gauss(0.015), 1.0 + self.gauss(0.015));
            let b = &mut self.bodies[i];
            b.out.0 = (b.input.0 + b.out.0) / 2.0 * gl;
            b.out.1 = (b.input.1 + b.out.1) / 2.0 * gr;
            let v = (b.out.0 + b.out.1) / 2.0;
            next.push((
                b.x + v * b.heading.cos(),
                b.y + v * b.heading.sin(),
                wrap_angle(b.heading + b.out.1 - b.out.0),
                v,
            ));
        }
        let mut hit: Vec<bool> = next
            .iter()
            .map(|&(x, y, _, _)| self.walls.iter().any(|w| point_segment((x, y), *w) < 0.5))
            .collect();
        for i in 0..n {
            for j in (i + 1)..n {
                let (a, b) = (next[i], next[j]);
                if (a.0 - b.0).hypot(a.1 - b.1) < 1.0 {
                    let (bi, bj) = (&self.bodies[i], &self.bodies[j]);
                    if moving_towards(bi, a.3, (bj.x, bj.y)) {
                        hit[i] = true;
                    }
                    if moving_towards(bj, b.3, (bi.x, bi.y)) {
                        hit[j] = true;
                    }
                }
            }
        }
        let time = self.time;
        let target = (self.beacon, self.target_radius);
        for (i, b) in self.bodies.iter_mut().enumerate() {
            if b.finished_at.is_some() {
                continue;
            }
            if hit[i] && !b.colliding {
                b.collisions += 1;
            }
            b.colliding = hit[i];
            b.heading = next[i].2;
            if !hit[i] {
                b.x = next[i].0;
                b.y = next[i].1;
            }
            let on = (b.x - target.0.0).hypot(b.y - target.0.1) <= target.1 - 0.5;
            if b.leds.visiting && on && b.visited_at.is_none() {
                b.visited_at = Some(time);
            }
            if b.leds.end {
                b.finished_at = Some(time);
            }
        }
    }
}
