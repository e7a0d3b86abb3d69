//! The behaviour library: one file per behaviour, the registry of their names and the default
//! priority list ([`BehaviourKind`]), and the steering helper they share. A new behaviour is a
//! file here implementing [`Behaviour`], declared below and added to [`BehaviourKind`].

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

use super::AgentError;
use super::arbiter::Behaviour;
use super::motion::Command;
use super::tuning::Tuning;

/// The behaviours of the library, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BehaviourKind {
    Avoid,
    Finish,
    Beacon,
    ApproxBeacon,
    FollowWall,
    Wander,
    /// Bug2-style wall following between robot and beacon.
    WallBug,
    /// Breaks loops with the coarse visited-places memory.
    EscapeLoop,
    /// Goes round robots parked on the target.
    GiveWay,
    /// Escapes when the robot has not moved for a while.
    Unstick,
    /// Follows a path planned on the occupancy map.
    Plan,
    /// Backs away and waits when jammed against a team-mate that outranks it.
    MakeWay,
}

impl BehaviourKind {
    pub const ALL: [BehaviourKind; 12] = [
        BehaviourKind::Avoid,
        BehaviourKind::Finish,
        BehaviourKind::Beacon,
        BehaviourKind::ApproxBeacon,
        BehaviourKind::FollowWall,
        BehaviourKind::Wander,
        BehaviourKind::WallBug,
        BehaviourKind::EscapeLoop,
        BehaviourKind::GiveWay,
        BehaviourKind::Unstick,
        BehaviourKind::Plan,
        BehaviourKind::MakeWay,
    ];

    /// The name used in lists (`parse_behaviours`) and reports.
    pub fn name(self) -> &'static str {
        match self {
            BehaviourKind::Avoid => "avoid",
            BehaviourKind::Finish => "finish",
            BehaviourKind::Beacon => "beacon",
            BehaviourKind::ApproxBeacon => "approx-beacon",
            BehaviourKind::FollowWall => "follow-wall",
            BehaviourKind::Wander => "wander",
            BehaviourKind::WallBug => "wall-bug",
            BehaviourKind::EscapeLoop => "escape-loop",
            BehaviourKind::GiveWay => "give-way",
            BehaviourKind::Unstick => "unstick",
            BehaviourKind::Plan => "plan",
            BehaviourKind::MakeWay => "make-way",
        }
    }

    pub(super) fn build(self, seed: u64) -> Box<dyn Behaviour> {
        match self {
            BehaviourKind::Avoid => Box::new(avoid::Avoid::new()),
            BehaviourKind::Finish => Box::new(finish::Finish::new()),
            BehaviourKind::Beacon => Box::new(beacon::Beacon::new()),
            BehaviourKind::ApproxBeacon => Box::new(approx_beacon::ApproxBeacon::new()),
            BehaviourKind::FollowWall => Box::new(follow_wall::FollowWall::new()),
            BehaviourKind::Wander => Box::new(wander::Wander::new(seed)),
            BehaviourKind::WallBug => Box::new(wall_bug::WallBug::new()),
            BehaviourKind::EscapeLoop => Box::new(escape_loop::EscapeLoop::new()),
            BehaviourKind::GiveWay => Box::new(give_way::GiveWay::new()),
            BehaviourKind::Unstick => Box::new(unstick::Unstick::new()),
            BehaviourKind::Plan => Box::new(plan::Plan::new()),
            BehaviourKind::MakeWay => Box::new(make_way::MakeWay::new()),
        }
    }
}

fn valid_names() -> String {
    BehaviourKind::ALL
        .iter()
        .map(|k| k.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parse a comma-separated, priority-ordered list such as
/// `"finish,avoid,beacon,approx-beacon,follow-wall,wander"`. Blanks around names are ignored.
pub fn parse_behaviours(list: &str) -> Result<Vec<BehaviourKind>, AgentError> {
    let mut kinds = Vec::new();
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let kind = BehaviourKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| AgentError::UnknownBehaviour {
                name: name.to_string(),
                valid: valid_names(),
            })?;
        kinds.push(kind);
    }
    if kinds.is_empty() {
        return Err(AgentError::EmptyBehaviourList {
            valid: valid_names(),
        });
    }
    Ok(kinds)
}

/// The default priority list, highest first. GiveWay is not in it: Plan already routes round
/// robots parked on the target (they are obstacles in its map), and GiveWay above it cost teams
/// robots. MakeWay sits high, under Finish: a robot giving way must not be pulled back into the
/// jam by Unstick or the planner (it acts only in teams).
pub fn default_behaviours() -> Vec<BehaviourKind> {
    vec![
        BehaviourKind::Finish,
        BehaviourKind::MakeWay,
        BehaviourKind::Unstick,
        BehaviourKind::Avoid,
        BehaviourKind::Plan,
        BehaviourKind::EscapeLoop,
        BehaviourKind::WallBug,
        BehaviourKind::Beacon,
        BehaviourKind::ApproxBeacon,
        BehaviourKind::FollowWall,
        BehaviourKind::Wander,
    ]
}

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
