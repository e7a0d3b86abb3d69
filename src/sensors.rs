//! The sensor cache: the latest value of every sensor with the cycle it was measured in.
//!
//! Requestable sensors and latency make values arrive on some cycles only, so a consumer needs
//! both the value and its age. Messages heard are kept for the current cycle only.

use crate::protocol::{
    BeaconReading, Buttons, Gps, HeardMessage, IR_SENSOR_COUNT, Leds, Measures, ScoreReport,
};

/// A value and the `Time` of the Measures that carried it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    pub value: T,
    pub cycle: u32,
}

/// What a Measures did to the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freshness {
    /// The first Measures, or one with a later Time: a new cycle.
    NewCycle,
    /// The same Time again (before Start, after SimTime, or a duplicated datagram): values are
    /// refreshed but no new cycle began.
    SameCycle,
    /// An older Time (a reordered datagram): ignored.
    Stale,
}

/// Latest known sensor values of one robot.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorCache {
    /// Time of the latest accepted Measures; `None` before the first.
    pub time: Option<u32>,
    pub collision: Option<Stamped<bool>>,
    pub compass: Option<Stamped<f64>>,
    pub ground: Option<Stamped<i32>>,
    pub ir: [Option<Stamped<f64>>; IR_SENSOR_COUNT],
    /// Indexed by beacon id.
    pub beacons: Vec<Option<Stamped<BeaconReading>>>,
    pub gps: Option<Stamped<Gps>>,
    pub line_sensor: Option<Stamped<[bool; 7]>>,
    pub score: Option<Stamped<ScoreReport>>,
    pub leds: Option<Stamped<Leds>>,
    pub buttons: Option<Stamped<Buttons>>,
    /// Messages heard in the latest Measures only.
    pub heard: Vec<HeardMessage>,
    /// Number of Measures ignored because their Time was older than the cache's.
    pub stale_dropped: u64,
}

fn store<T>(slot: &mut Option<Stamped<T>>, value: Option<T>, cycle: u32) {
    if let Some(value) = value {
        *slot = Some(Stamped { value, cycle });
    }
}

impl SensorCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// Fold one Measures into the cache.
    pub fn update(&mut self, m: &Measures) -> Freshness {
        let freshness = match self.time {
            None => Freshness::NewCycle,
            Some(t) if m.time > t => Freshness::NewCycle,
            Some(t) if m.time == t => Freshness::SameCycle,
            Some(_) => {
                self.stale_dropped += 1;
                return Freshness::Stale;
            }
        };
        let t = m.time;
        self.time = Some(t);
        store(&mut self.collision, m.collision, t);
        store(&mut self.compass, m.compass, t);
        store(&mut self.ground, m.ground, t);
        for (slot, value) in self.ir.iter_mut().zip(m.ir) {
            store(slot, value, t);
        }
        for b in &m.beacons {
            let Ok(index) = usize::try_from(b.id) else {
                continue;
            };
            // Beacon ids come from the simulator's lab; bound them to keep memory bounded.
            if index >= 64 {
                continue;
            }
            if self.beacons.len() <= index {
                self.beacons.resize(index + 1, None);
            }
            self.beacons[index] = Some(Stamped {
                value: b.reading,
                cycle: t,
            });
        }
        store(&mut self.gps, m.gps, t);
        store(&mut self.line_sensor, m.line_sensor, t);
        store(&mut self.score, m.score.clone(), t);
        store(&mut self.leds, m.leds, t);
        store(&mut self.buttons, m.buttons, t);
        self.heard.clear();
        self.heard.extend(m.messages.iter().cloned());
        freshness
    }

    /// The value of `slot` if it was measured in the latest Measures.
    pub fn current<T: Copy>(&self, slot: &Option<Stamped<T>>) -> Option<T> {
        match (slot, self.time) {
            (Some(s), Some(t)) if s.cycle == t => Some(s.value),
            _ => None,
        }
    }

    /// Age in cycles of a cached value (0 = measured this cycle).
    pub fn age<T>(&self, slot: &Option<Stamped<T>>) -> Option<u32> {
        match (slot, self.time) {
            (Some(s), Some(t)) => Some(t.saturating_sub(s.cycle)),
            _ => None,
        }
    }

    /// Whether the simulator says the run is going (Start on).
    pub fn started(&self) -> bool {
        self.buttons.is_some_and(|b| b.value.start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measures(time: u32) -> Measures {
        Measures {
            time,
            ..Measures::default()
        }
    }

    #[test]
    fn values_keep_the_cycle_they_were_measured_in() {
        let mut cache = SensorCache::new();
        let mut m = measures(3);
        m.compass = Some(90.0);
        m.ir[0] = Some(1.5);
        assert_eq!(cache.update(&m), Freshness::NewCycle);
        let mut m = measures(4);
        m.ir[0] = Some(2.0);
        assert_eq!(cache.update(&m), Freshness::NewCycle);
        assert_eq!(
            cache.compass,
            Some(Stamped {
                value: 90.0,
                cycle: 3
            })
        );
        assert_eq!(cache.current(&cache.compass), None);
        assert_eq!(cache.age(&cache.compass), Some(1));
        assert_eq!(cache.current(&cache.ir[0]), Some(2.0));
    }

    #[test]
    fn older_times_are_dropped_and_counted() {
        let mut cache = SensorCache::new();
        let mut m = measures(10);
        m.ground = Some(0);
        cache.update(&m);
        let mut old = measures(9);
        old.ground = Some(-1);
        assert_eq!(cache.update(&old), Freshness::Stale);
        assert_eq!(cache.ground.map(|g| g.value), Some(0));
        assert_eq!(cache.stale_dropped, 1);
        assert_eq!(cache.update(&measures(10)), Freshness::SameCycle);
    }

    #[test]
    fn heard_messages_last_one_cycle() {
        let mut cache = SensorCache::new();
        let mut m = measures(1);
        m.messages.push(HeardMessage {
            from: 2,
            text: "hi".into(),
        });
        cache.update(&m);
        assert_eq!(cache.heard.len(), 1);
        cache.update(&measures(2));
        assert!(cache.heard.is_empty());
    }

    #[test]
    fn beacons_are_indexed_by_id() {
        let mut cache = SensorCache::new();
        let mut m = measures(1);
        m.beacons.push(crate::protocol::BeaconMeasure {
            id: 1,
            reading: BeaconReading::Visible(-24.0),
        });
        cache.update(&m);
        assert_eq!(cache.beacons.len(), 2);
        assert_eq!(cache.beacons[0], None);
        assert_eq!(
            cache.beacons[1].map(|b| b.value),
            Some(BeaconReading::Visible(-24.0))
        );
    }
}
