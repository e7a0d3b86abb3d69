//! The percept: the sensor cache turned into normalised, robot-centred readings, each with the
//! cycle it describes and whether it arrived this cycle.
//!
//! With latency L a reading that arrives at Time t describes the world at t − L; `measured_at`
//! says which cycle that is so the pose history can be consulted instead of acting on it as new.

use std::f64::consts::PI;

use crate::protocol::{BeaconReading, HeardMessage, IR_SENSOR_COUNT, Leds, Parameters};
use crate::sensors::{SensorCache, Stamped};

use super::tuning::Tuning;

/// Which IR sensor is which in the agent's placement (see `IrTuning::angles_deg`).
pub const IR_FRONT: usize = 0;
pub const IR_LEFT: usize = 1;
pub const IR_RIGHT: usize = 2;
pub const IR_BACK: usize = 3;

/// A reading with its timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading<T> {
    pub value: T,
    /// Arrived in the latest Measures.
    pub fresh: bool,
    /// The cycle the value describes (arrival Time minus the sensor's latency).
    pub measured_at: u32,
    /// Cycles since it arrived (0 = this cycle).
    pub age: u32,
}

/// Wrap an angle once into [−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    // `%` is a libm call; it returns any |a| < 2π unchanged, the usual case.
    let mut a = if a.abs() < 2.0 * PI {
        a
    } else {
        a % (2.0 * PI)
    };
    if a > PI {
        a -= 2.0 * PI;
    } else if a < -PI {
        a += 2.0 * PI;
    }
    a
}

/// What the robot perceives this cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Percept<'a> {
    /// Time of the latest Measures.
    pub cycle: u32,
    /// Obstacle distance from each IR sensor (units), clamped to the tuning's range.
    pub obstacle: [Option<Reading<f64>>; IR_SENSOR_COUNT],
    /// IR sensor angles relative to the heading (radians).
    pub ir_angles: [f64; IR_SENSOR_COUNT],
    /// Bearing of the target beacon (radians, positive left), `None` inside = not visible.
    pub beacon: Option<Reading<Option<f64>>>,
    /// Heading from the compass (radians).
    pub compass: Option<Reading<f64>>,
    /// Target index under the robot, −1 for none.
    pub ground: Option<Reading<i32>>,
    pub collision: Option<Reading<bool>>,
    /// GPS position (offset frame).
    pub gps: Option<Reading<(f64, f64)>>,
    pub leds: Option<Leds>,
    pub started: bool,
    pub stopped: bool,
    pub heard: &'a [HeardMessage],
    /// Every beacon's latest reading (see [`Percept::beacon_of`]).
    beacon_slots: &'a [Option<Stamped<BeaconReading>>],
    beacon_latency: u32,
    /// The Score sensor's VisitedMask, when it arrived this cycle.
    pub visited_mask: Option<&'a str>,
    /// Largest obstacle distance reported (what "far" means).
    pub max_range: f64,
}

fn reading<T: Copy, U>(
    slot: &Option<Stamped<T>>,
    now: u32,
    latency: u32,
    map: impl Fn(T) -> U,
) -> Option<Reading<U>> {
    slot.as_ref().map(|s| Reading {
        value: map(s.value),
        fresh: s.cycle == now,
        measured_at: s.cycle.saturating_sub(latency),
        age: now.saturating_sub(s.cycle),
    })
}

/// The bearing reading of beacon `k` (radians, positive left; `None` inside = not visible).
fn beacon_reading(
    slots: &[Option<Stamped<BeaconReading>>],
    k: usize,
    now: u32,
    latency: u32,
) -> Option<Reading<Option<f64>>> {
    slots.get(k).and_then(|slot| {
        reading(slot, now, latency, |b| match b {
            BeaconReading::Visible(deg) if deg.is_finite() => Some(wrap_angle(deg.to_radians())),
            _ => None,
        })
    })
}

impl<'a> Percept<'a> {
    /// The reading of beacon `k` (`beacon` is the one sought).
    pub fn beacon_of(&self, k: usize) -> Option<Reading<Option<f64>>> {
        beacon_reading(self.beacon_slots, k, self.cycle, self.beacon_latency)
    }

    /// How many beacons the simulator reports on.
    pub fn beacon_count(&self) -> usize {
        self.beacon_slots.len()
    }

    /// Read the cache. `ir_angles_deg` is the placement sent at registration; `beacon` the
    /// index of the beacon whose bearing is wanted.
    pub fn from_cache(
        cache: &'a SensorCache,
        params: &Parameters,
        tuning: &Tuning,
        ir_angles_deg: [f64; IR_SENSOR_COUNT],
        beacon: usize,
    ) -> Percept<'a> {
        let now = cache.time.unwrap_or(0);
        let max_range = tuning.ir.max_range;
        let min_range = tuning.ir.min_range;
        let far = tuning.ir.far_value.max(1.0 / max_range);
        let obstacle_distance = |value: f64| {
            if !value.is_finite() || value <= far {
                max_range
            } else {
                (1.0 / value).clamp(min_range, max_range)
            }
        };
        let mut obstacle = [None; IR_SENSOR_COUNT];
        for (out, slot) in obstacle.iter_mut().zip(&cache.ir) {
            *out = reading(slot, now, params.obstacle_latency, obstacle_distance);
        }
        let beacon = beacon_reading(&cache.beacons, beacon, now, params.beacon_latency);
        let buttons = cache.buttons.map(|b| b.value).unwrap_or_default();
        Percept {
            cycle: now,
            obstacle,
            ir_angles: ir_angles_deg.map(f64::to_radians),
            beacon,
            compass: reading(&cache.compass, now, params.compass_latency, |deg: f64| {
                wrap_angle(deg.to_radians())
            })
            .filter(|r| r.value.is_finite()),
            ground: reading(&cache.ground, now, params.ground_latency, |g| g),
            collision: reading(&cache.collision, now, params.collision_latency, |c| c),
            gps: reading(&cache.gps, now, 0, |g| (g.x, g.y))
                .filter(|r| r.value.0.is_finite() && r.value.1.is_finite()),
            leds: cache.leds.map(|l| l.value),
            started: buttons.start,
            stopped: buttons.stop,
            heard: &cache.heard,
            beacon_slots: &cache.beacons,
            beacon_latency: params.beacon_latency,
            visited_mask: cache
                .score
                .as_ref()
                .filter(|s| s.cycle == now)
                .map(|s| s.value.visited_mask.as_str()),
            max_range,
        }
    }

    /// Obstacle distance of sensor `i`, "far" when unknown.
    pub fn distance(&self, i: usize) -> f64 {
        self.obstacle
            .get(i)
            .copied()
            .flatten()
            .map_or(self.max_range, |r| r.value)
    }

    pub fn front(&self) -> f64 {
        self.distance(IR_FRONT)
    }
    pub fn left(&self) -> f64 {
        self.distance(IR_LEFT)
    }
    pub fn right(&self) -> f64 {
        self.distance(IR_RIGHT)
    }
    pub fn back(&self) -> f64 {
        self.distance(IR_BACK)
    }

    /// Distance to the nearest obstacle seen in direction `bearing` (radians, robot frame): the
    /// reading of the sensor whose 60° cone is nearest that direction; of two equally near (a
    /// beacon bearing of exactly 30°, which the simulator's whole degrees allow, lies midway
    /// between sensors at 0° and 60°), the shorter reading, not whichever rounding favours.
    pub fn distance_towards(&self, bearing: f64) -> f64 {
        const TIE: f64 = 1e-9;
        let mut best = (f64::INFINITY, self.max_range);
        for (i, angle) in self.ir_angles.iter().enumerate() {
            let off = wrap_angle(bearing - angle).abs();
            if off < best.0 - TIE {
                best = (off, self.distance(i));
            } else if off <= best.0 + TIE {
                best.1 = best.1.min(self.distance(i));
            }
        }
        best.1
    }

    /// The way in direction `bearing` is clear for at least `distance` (by the covering sensor).
    pub fn clear_towards(&self, bearing: f64, distance: f64) -> bool {
        self.distance_towards(bearing) > distance
    }

    /// The ground sensor shows a target, on a reading that arrived this cycle.
    pub fn on_target(&self) -> Option<i32> {
        self.ground
            .filter(|g| g.fresh && g.value >= 0)
            .map(|g| g.value)
    }

    /// A collision reported this cycle.
    pub fn colliding(&self) -> bool {
        self.collision.is_some_and(|c| c.fresh && c.value)
    }

    /// Where this cycle's collision touched (radians, robot frame): at the nearest fresh IR
    /// reading when it is within `contact_distance`, else ahead or behind by the way the robot
    /// was translating (`translation`, units per cycle, beyond `min_translation`). `None` with
    /// no collision, or when neither tells: a disc rotating in place next to a wall collides on
    /// motor noise, in no particular direction.
    pub fn contact_bearing(
        &self,
        translation: f64,
        min_translation: f64,
        contact_distance: f64,
    ) -> Option<f64> {
        if !self.colliding() {
            return None;
        }
        let nearest = self
            .obstacle
            .iter()
            .zip(&self.ir_angles)
            .filter_map(|(r, &angle)| r.filter(|r| r.fresh).map(|r| (r.value, angle)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match nearest {
            Some((distance, angle)) if distance < contact_distance => Some(angle),
            _ if translation > min_translation => Some(0.0),
            _ if translation < -min_translation => Some(std::f64::consts::PI),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{BeaconMeasure, Buttons, Measures};

    fn percept_of<'a>(cache: &'a SensorCache, params: &Parameters) -> Percept<'a> {
        Percept::from_cache(
            cache,
            params,
            &Tuning::default(),
            [0.0, 60.0, -60.0, 180.0],
            0,
        )
    }

    #[test]
    fn ir_values_become_distances_with_noise_near_zero_far() {
        let mut cache = SensorCache::new();
        let mut m = Measures {
            time: 5,
            ..Measures::default()
        };
        m.ir = [Some(2.0), Some(0.1), Some(-0.1), Some(100.0)];
        cache.update(&m);
        let p = percept_of(&cache, &Parameters::default());
        assert_eq!(p.front(), 0.5);
        assert_eq!(p.left(), 4.0);
        assert_eq!(p.right(), 4.0);
        assert_eq!(p.back(), 0.01);
        assert!(p.obstacle[0].is_some_and(|r| r.fresh && r.measured_at == 5));
    }

    #[test]
    fn latency_and_age_are_reported() {
        let mut cache = SensorCache::new();
        let mut m = Measures {
            time: 10,
            compass: Some(90.0),
            ground: Some(0),
            ..Measures::default()
        };
        m.beacons.push(BeaconMeasure {
            id: 0,
            reading: BeaconReading::Visible(-30.0),
        });
        m.buttons = Some(Buttons {
            start: true,
            stop: false,
        });
        cache.update(&m);
        cache.update(&Measures {
            time: 11,
            ..Measures::default()
        });
        let params = Parameters {
            compass_latency: 2,
            ..Parameters::default()
        };
        let p = percept_of(&cache, &params);
        let compass = p.compass.expect("compass cached");
        assert!(!compass.fresh);
        assert_eq!(compass.age, 1);
        assert_eq!(compass.measured_at, 8);
        assert!((compass.value - PI / 2.0).abs() < 1e-12);
        let beacon = p.beacon.expect("beacon cached");
        assert!((beacon.value.expect("visible") + 30f64.to_radians()).abs() < 1e-12);
        assert_eq!(p.on_target(), None, "stale ground is not acted on");
        assert!(p.started);
    }

    #[test]
    fn distance_towards_picks_the_covering_sensor() {
        let mut cache = SensorCache::new();
        let mut m = Measures {
            time: 1,
            ..Measures::default()
        };
        m.ir = [Some(1.0), Some(2.0), Some(4.0), Some(0.5)];
        cache.update(&m);
        let p = percept_of(&cache, &Parameters::default());
        assert_eq!(p.distance_towards(0.2), 1.0);
        assert_eq!(p.distance_towards(1.0), 0.5);
        assert_eq!(p.distance_towards(-1.2), 0.25);
        assert_eq!(p.distance_towards(3.0), 2.0);
        // Sensors at 60° and 120°: straight left lies on the edge of both cones, and the nearer
        // of their two readings counts, whichever sensor has it.
        let placement = [0.0, 60.0, -60.0, 120.0];
        let (params, tuning) = (Parameters::default(), Tuning::default());
        let left = std::f64::consts::FRAC_PI_2;
        let p = Percept::from_cache(&cache, &params, &tuning, placement, 0);
        assert_eq!(p.distance_towards(left), 0.5);
        m.ir = [Some(1.0), Some(0.5), Some(4.0), Some(2.0)];
        cache.update(&m);
        let p = Percept::from_cache(&cache, &params, &tuning, placement, 0);
        assert_eq!(p.distance_towards(left), 0.5);
    }

    #[test]
    fn a_contact_is_at_the_nearest_close_reading_else_where_the_robot_was_going() {
        let mut cache = SensorCache::new();
        let mut m = Measures {
            time: 1,
            collision: Some(true),
            ..Measures::default()
        };
        // IR values are 1/distance: the right sensor (−60°) reads 0.05 units.
        m.ir = [Some(1.0), Some(0.5), Some(20.0), Some(0.5)];
        cache.update(&m);
        let p = percept_of(&cache, &Parameters::default());
        let right = p.contact_bearing(0.0, 0.01, 0.3).expect("a contact");
        assert!((right + 60f64.to_radians()).abs() < 1e-9, "{right}");

        // Nothing within reach of the sensors: ahead when driving on, behind when backing,
        // unknown when rotating in place.
        m.time = 2;
        m.ir = [Some(2.0), Some(0.5), Some(2.0), Some(0.5)];
        cache.update(&m);
        let p = percept_of(&cache, &Parameters::default());
        assert_eq!(p.contact_bearing(0.1, 0.01, 0.3), Some(0.0));
        assert_eq!(
            p.contact_bearing(-0.1, 0.01, 0.3),
            Some(std::f64::consts::PI)
        );
        assert_eq!(p.contact_bearing(0.005, 0.01, 0.3), None);

        // No collision, no contact.
        m.time = 3;
        m.collision = Some(false);
        m.ir = [Some(100.0); 4];
        cache.update(&m);
        let p = percept_of(&cache, &Parameters::default());
        assert_eq!(p.contact_bearing(0.1, 0.01, 0.3), None);
    }
}
