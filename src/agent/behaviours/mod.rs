//! The behaviour library: one file per behaviour, plus the steering helpers they share.

pub mod approx_beacon;
pub mod avoid;
pub mod beacon;
pub mod escape_loop;
pub mod finish;
pub mod follow_wall;
pub mod give_way;
pub mod make_way;
pub mod plan;
pub mod unstick;
pub mod wall_bug;
pub mod wander;

use super::motion::Command;
use super::tuning::Tuning;

/// Head for a direction (radians, robot frame): rotate in place when it is far off the heading,
/// otherwise arc towards it, slower when the front is close or the turn is sharp.
pub fn steer_towards(bearing: f64, front: f64, t: &Tuning) -> Command {
    if bearing.abs() > t.steer.rotate_bearing {
        return Command::rotate((0.5 * bearing).clamp(-t.avoid.turn_rate, t.avoid.turn_rate));
    }
    let sharpness = (1.0 - bearing.abs() / t.steer.rotate_bearing).max(0.2);
    let mut speed = t.speed.cruise * sharpness;
    if front < 2.0 * t.beacon.clear_distance {
        speed = speed.min(t.speed.careful);
    }
    Command::arc(speed, t.steer.turn_gain * bearing)
}

#[cfg(test)]
pub(crate) mod testkit {
    //! Synthetic percepts for behaviour tests.
    use crate::agent::memory::Memory;
    use crate::agent::percept::Percept;
    use crate::agent::tuning::Tuning;
    use crate::protocol::{
        BeaconMeasure, BeaconReading, Buttons, HeardMessage, Leds, Measures, Parameters,
    };
    use crate::sensors::SensorCache;

    pub struct Scene {
        pub cache: SensorCache,
        pub params: Parameters,
        pub tuning: Tuning,
        measures: Measures,
    }

    impl Scene {
        /// A running cycle with nothing in sight.
        pub fn new(time: u32) -> Scene {
            Scene {
                cache: SensorCache::new(),
                params: Parameters::default(),
                tuning: Tuning::default(),
                measures: Measures {
                    time,
                    collision: Some(false),
                    compass: Some(0.0),
                    ground: Some(-1),
                    ir: [Some(0.0); 4],
                    buttons: Some(Buttons {
                        start: true,
                        stop: false,
                    }),
                    leds: Some(Leds::default()),
                    ..Measures::default()
                },
            }
        }

        /// Obstacle distances from the sensors (front, left, right, back), in units.
        pub fn distances(mut self, d: [f64; 4]) -> Scene {
            self.measures.ir = d.map(|d| Some(1.0 / d));
            self
        }

        pub fn beacon_deg(mut self, deg: f64) -> Scene {
            self.measures.beacons = vec![BeaconMeasure {
                id: 0,
                reading: BeaconReading::Visible(deg),
            }];
            self
        }

        pub fn ground(mut self, g: i32) -> Scene {
            self.measures.ground = Some(g);
            self
        }

        pub fn collision(mut self) -> Scene {
            self.measures.collision = Some(true);
            self
        }

        pub fn leds(mut self, leds: Leds) -> Scene {
            self.measures.leds = Some(leds);
            self
        }

        pub fn heard(mut self, from: u32, text: &str) -> Scene {
            self.measures.messages.push(HeardMessage {
                from,
                text: text.into(),
            });
            self
        }

        /// Fold the measures into the cache; call before `percept`.
        pub fn build(mut self) -> Scene {
            self.cache.update(&self.measures);
            self
        }

        pub fn percept(&self) -> Percept<'_> {
            Percept::from_cache(
                &self.cache,
                &self.params,
                &self.tuning,
                self.tuning.ir.angles_deg,
                0,
            )
        }

        /// A memory at this cycle; the beacon bearing copied from the beacon reading. The lab
        /// is known to have no home area, so visiting target 0 visits every target.
        pub fn memory(&self) -> Memory {
            let mut m = Memory::new(self.tuning.clone(), self.params.clone());
            m.mission.searched_home_in_vain();
            m.cycle = self.measures.time;
            m.beacon_bearing = self.percept().beacon.and_then(|b| b.value);
            m
        }
    }

    /// Wheel inputs of a command from rest.
    pub fn wheels(c: &crate::agent::motion::Command) -> (f64, f64) {
        c.wheel_inputs(0.0, 0.0)
    }
}
