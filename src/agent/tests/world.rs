//! A tiny noiseless kinematic world for closed-loop agent tests: segment walls (the border
//! included), the motor model and kinematics of spec §5, IR sensors of §6.1 (three rays and the
//! corners in each cone, no robots), compass, beacon, ground and wall collisions. It is a test
//! double only, far simpler than the embedded simulator.

use std::f64::consts::PI;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::agent::percept::wrap_angle;
use crate::protocol::{Actions, BeaconMeasure, BeaconReading, Buttons, Leds, Measures, Parameters};

type Segment = ((f64, f64), (f64, f64));

pub struct World {
    pub walls: Vec<Segment>,
    pub beacon: (f64, f64),
    pub target_radius: f64,
    /// Walls hide the beacon (they are at least as high as it).
    pub walls_hide_beacon: bool,
    /// The beacon sensor switch (BeaconSensor).
    pub beacon_sensor: bool,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    out: (f64, f64),
    input: (f64, f64),
    pub leds: Leds,
    pub time: u32,
    pub visited_at: Option<u32>,
    pub finished_at: Option<u32>,
    pub collisions: u32,
    colliding: bool,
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

impl World {
    pub fn new(width: f64, height: f64, start: (f64, f64, f64), beacon: (f64, f64)) -> World {
        let corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)];
        let walls = (0..4).map(|i| (corners[i], corners[(i + 1) % 4])).collect();
        World {
            walls,
            beacon,
            target_radius: 1.0,
            walls_hide_beacon: false,
            beacon_sensor: true,
            x: start.0,
            y: start.1,
            heading: start.2,
            out: (0.0, 0.0),
            input: (0.0, 0.0),
            leds: Leds::default(),
            time: 0,
            visited_at: None,
            finished_at: None,
            collisions: 0,
            colliding: false,
            ir_angles: [0.0, 60.0, -60.0, 180.0].map(f64::to_radians),
            noise: None,
        }
    }

    /// Switch on the reference's default noise, drawn from `seed`.
    pub fn with_noise(mut self, seed: u64) -> World {
        self.noise = Some(ChaCha8Rng::seed_from_u64(seed));
        self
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

    fn on_target(&self) -> bool {
        (self.x - self.beacon.0).hypot(self.y - self.beacon.1) <= self.target_radius - 0.5
    }

    fn ir(&mut self, i: usize) -> f64 {
        let phi = self.ir_angles[i];
        let p = (
            self.x + 0.5 * (self.heading + phi).cos(),
            self.y + 0.5 * (self.heading + phi).sin(),
        );
        let psi = self.heading + phi;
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
        let ideal = if d > 0.01 && d.is_finite() {
            1.0 / d
        } else {
            100.0
        };
        (10.0 * ideal + 0.5).floor() / 10.0
    }

    fn beacon_reading(&mut self) -> BeaconReading {
        let (bx, by) = self.beacon;
        let distance = (bx - self.x).hypot(by - self.y);
        let angle = (by - self.y).atan2(bx - self.x);
        let hidden = self.walls_hide_beacon
            && self
                .walls
                .iter()
                .any(|w| ray_segment((self.x, self.y), angle, *w).is_some_and(|t| t < distance));
        if hidden {
            BeaconReading::NotVisible
        } else {
            let noise = self.gauss(2f64.to_radians());
            let bearing = wrap_angle(angle - self.heading + noise);
            BeaconReading::Visible((bearing.to_degrees() + 0.5).floor())
        }
    }

    pub fn measures(&mut self) -> Measures {
        let ground = if self.on_target() { 0 } else { -1 };
        let compass = wrap_angle(self.heading + self.gauss(2f64.to_radians()));
        let ir = [0, 1, 2, 3].map(|i| Some(self.ir(i)));
        let beacon = self.beacon_reading();
        Measures {
            time: self.time,
            collision: Some(self.colliding),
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
            leds: Some(self.leds),
            buttons: Some(Buttons {
                start: true,
                stop: false,
            }),
            ..Measures::default()
        }
    }

    pub fn apply(&mut self, a: &Actions) {
        let clamp = |v: f64| v.clamp(-0.15, 0.15);
        if let Some(l) = a.left_motor {
            self.input.0 = clamp(l);
        }
        if let Some(r) = a.right_motor {
            self.input.1 = clamp(r);
        }
        if let Some(v) = a.visiting_led {
            self.leds.visiting = v;
        }
        if let Some(e) = a.end_led {
            self.leds.end = e;
        }
    }

    /// One running step (spec §4.1): move, collide, score.
    pub fn step(&mut self) {
        self.time += 1;
        let (gl, gr) = (1.0 + self.gauss(0.015), 1.0 + self.gauss(0.015));
        self.out.0 = (self.input.0 + self.out.0) / 2.0 * gl;
        self.out.1 = (self.input.1 + self.out.1) / 2.0 * gr;
        if self.finished_at.is_some() {
            return;
        }
        let v = (self.out.0 + self.out.1) / 2.0;
        let nx = self.x + v * self.heading.cos();
        let ny = self.y + v * self.heading.sin();
        self.heading = wrap_angle(self.heading + self.out.1 - self.out.0);
        let hit = self.walls.iter().any(|w| point_segment((nx, ny), *w) < 0.5);
        if hit && !self.colliding {
            self.collisions += 1;
        }
        self.colliding = hit;
        if !hit {
            self.x = nx;
            self.y = ny;
        }
        if self.leds.visiting && self.on_target() && self.visited_at.is_none() {
            self.visited_at = Some(self.time);
        }
        if self.leds.end {
            self.finished_at = Some(self.time);
        }
    }
}
