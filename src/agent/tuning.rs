//! Every tunable number of the agent, grouped by the part that reads it: the shared ones (IR
//! sensors, speeds, pose corrections, steering, triangulation), one group per behaviour, the
//! occupancy map's and the planner's.
//!
//! Units: lengths in robot diameters (the simulator's unit), speeds and wheel powers in units per
//! cycle, turn rates in radians per cycle, angles in radians unless a field name says `_deg`,
//! durations in cycles. What was measured to choose a default is in
//! `docs/experiments-agent-knobs.md`.

use super::map::MapTuning;
use super::planner::PlanTuning;

/// All parameters of the agent and its behaviours. `Tuning::default()` is the baseline.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tuning {
    /// The IR sensors: placement and the range the percept reports.
    pub ir: IrTuning,
    /// Wheel powers the behaviours drive at.
    pub speed: SpeedTuning,
    /// How compass and GPS correct the dead-reckoned pose.
    pub pose: PoseTuning,
    /// `behaviours::steer_towards`, shared by the beacon seekers, EscapeLoop and Plan.
    pub steer: SteerTuning,
    /// The beacon sensor's readings and the clear way to the beacon.
    pub beacon: BeaconTuning,
    /// The beacon position estimate from bearings.
    pub triangulation: TriangulationTuning,
    pub avoid: AvoidTuning,
    pub approx_beacon: ApproxBeaconTuning,
    pub follow_wall: FollowWallTuning,
    pub wander: WanderTuning,
    pub wall_bug: WallBugTuning,
    pub unstick: UnstickTuning,
    pub escape_loop: EscapeLoopTuning,
    pub finish: FinishTuning,
    /// The search for a home area round the start (driven by Plan, see `agent::sweep`).
    pub home_search: HomeSearchTuning,
    pub give_way: GiveWayTuning,
    pub make_way: MakeWayTuning,
    /// The occupancy map: cell size, extent, how readings become evidence.
    pub map: MapTuning,
    /// The planner's clearance costs, goals and search window.
    pub planner: PlanTuning,
    /// The Plan behaviour: when to replan, how to follow a path, where a beacon goal lies.
    pub plan: PlanBehaviourTuning,
    /// The contact guard on the wheels (`agent::guard`).
    pub guard: GuardTuning,
}

/// The contact guard (`agent::guard`).
#[derive(Debug, Clone, PartialEq)]
pub struct GuardTuning {
    pub enabled: bool,
    /// The smallest gap (units from the sensor) next cycle's output may leave in the direction
    /// of travel.
    pub margin: f64,
    /// Output speed at which a robot backs off a gap below the margin.
    pub back_off: f64,
    /// Sensors whose axis makes a cosine with the heading smaller than this are not asked.
    pub min_cosine: f64,
    /// The most a gap's closing by itself (per cycle) adds to the margin.
    pub max_coming: f64,
}

impl Default for GuardTuning {
    fn default() -> Self {
        GuardTuning {
            enabled: true,
            margin: 0.03,
            back_off: 0.01,
            min_cosine: 0.2,
            max_coming: 0.15,
        }
    }
}

/// The IR sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct IrTuning {
    /// Placement sent at registration, degrees, in the order front, left, right, back: the
    /// sides at ±60° so the four 60° cones leave gaps only to the rear sides.
    pub angles_deg: [f64; 4],
    /// Values at or below this (≈ 1/distance) are taken as "nothing seen": the distance is
    /// reported as `max_range`. Absorbs ObstacleNoise (0.1) around 0.
    pub far_value: f64,
    /// Largest obstacle distance the percept reports (units from the sensor).
    pub max_range: f64,
    /// Smallest obstacle distance the percept reports (units from the sensor).
    pub min_range: f64,
}

impl Default for IrTuning {
    fn default() -> Self {
        IrTuning {
            angles_deg: [0.0, 60.0, -60.0, 180.0],
            far_value: 0.25,
            max_range: 4.0,
            min_range: 0.01,
        }
    }
}

/// Wheel powers.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTuning {
    /// Cruise speed on a free way (the simulator's largest power is 0.15).
    pub cruise: f64,
    /// Speed near obstacles and when following walls.
    pub careful: f64,
}

impl Default for SpeedTuning {
    fn default() -> Self {
        SpeedTuning {
            cruise: 0.15,
            careful: 0.08,
        }
    }
}

/// Pose corrections.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseTuning {
    /// Weight of a compass reading against the dead-reckoned heading (0 = ignore, 1 = replace).
    pub compass_gain: f64,
    /// Weight of a GPS position against the dead-reckoned position when GPS is noisy (a
    /// noiseless GPS replaces it).
    pub gps_gain: f64,
}

impl Default for PoseTuning {
    fn default() -> Self {
        PoseTuning {
            compass_gain: 0.3,
            gps_gain: 0.05,
        }
    }
}

/// Heading for a direction (`behaviours::steer_towards`).
#[derive(Debug, Clone, PartialEq)]
pub struct SteerTuning {
    /// Steering gain: turn (rad/cycle) per radian of bearing (the best of the gains tried).
    pub turn_gain: f64,
    /// Above this |bearing| the robot rotates in place instead of arcing.
    pub rotate_bearing: f64,
}

impl Default for SteerTuning {
    fn default() -> Self {
        SteerTuning {
            turn_gain: 0.25,
            rotate_bearing: 1.2,
        }
    }
}

/// The beacon sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct BeaconTuning {
    /// The sensor looking towards the beacon must read farther than this for the way to count
    /// as clear (also the room MakeWay needs behind to back away).
    pub clear_distance: f64,
    /// A bearing reading older than this many cycles is no longer used.
    pub max_age: u32,
}

impl Default for BeaconTuning {
    fn default() -> Self {
        BeaconTuning {
            clear_distance: 0.7,
            max_age: 3,
        }
    }
}

/// The beacon position estimate (see `agent::triangulation`).
#[derive(Debug, Clone, PartialEq)]
pub struct TriangulationTuning {
    /// Minimum distance between two poses whose bearings are combined.
    pub baseline: f64,
    /// Minimum angle between two rays for an estimate (radians).
    pub min_angle: f64,
    /// Number of most recent bearings kept.
    pub window: usize,
}

impl Default for TriangulationTuning {
    fn default() -> Self {
        TriangulationTuning {
            baseline: 0.5,
            min_angle: 0.2,
            window: 24,
        }
    }
}

/// Avoid, and the close calls and contacts others read.
#[derive(Debug, Clone, PartialEq)]
pub struct AvoidTuning {
    /// A front obstacle closer than this (units from the sensor) takes control; also what
    /// counts as a close call (MakeWay) and a blocked front or back elsewhere.
    pub front_distance: f64,
    /// A side obstacle closer than this takes control.
    pub side_distance: f64,
    /// Rotation rate in place (rad/cycle); the other behaviours rotate in place at it too.
    pub turn_rate: f64,
    /// Only a robot moving forward faster than this (units per cycle, from the wheel outputs)
    /// is stopped: one turning in place runs into nothing and is left to turn.
    pub min_speed: f64,
    /// Cycles it keeps control after a collision, backing away from the contact (or rotating,
    /// when the contact's side is unknown: the IR cones can miss a wall corner).
    pub collision_cycles: u32,
    /// A collision is where the nearest IR reading is, when it is nearer than this (units from
    /// the sensor); farther, the contact lies between the cones.
    pub contact_distance: f64,
}

impl Default for AvoidTuning {
    fn default() -> Self {
        AvoidTuning {
            front_distance: 0.25,
            side_distance: 0.12,
            turn_rate: 0.25,
            min_speed: 0.01,
            collision_cycles: 6,
            contact_distance: 0.3,
        }
    }
}

/// ApproxBeacon.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproxBeaconTuning {
    /// Within this distance of the estimate it stops trusting it (the agent drops an estimate
    /// reached without finding the beacon).
    pub arrive_distance: f64,
}

impl Default for ApproxBeaconTuning {
    fn default() -> Self {
        ApproxBeaconTuning {
            arrive_distance: 0.5,
        }
    }
}

/// FollowWall, and the wall-following step WallBug and GiveWay share.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowWallTuning {
    /// A wall closer than this to a side or front sensor engages wall following.
    pub engage_distance: f64,
    /// The distance (from the side sensor) to keep.
    pub set_distance: f64,
    /// Proportional gain (rad/cycle per unit of distance error).
    pub kp: f64,
    /// Derivative gain (rad/cycle per unit of error change per cycle).
    pub kd: f64,
    /// Largest steering turn (rad/cycle).
    pub max_turn: f64,
    /// A front obstacle closer than this is a corner: rotate away from the wall.
    pub corner_distance: f64,
    /// Turn rate towards the wall side after the wall was lost (an opening).
    pub opening_turn: f64,
    /// Cycles it keeps looking for a lost wall before letting go.
    pub lost_cycles: u32,
    /// Longest stretch of following one wall; then it lets go (to explore the open).
    pub max_cycles: u32,
    /// After letting go it does not engage again for this many cycles.
    pub cooldown_cycles: u32,
}

impl Default for FollowWallTuning {
    fn default() -> Self {
        FollowWallTuning {
            engage_distance: 0.8,
            set_distance: 0.45,
            kp: 0.25,
            kd: 0.6,
            max_turn: 0.2,
            corner_distance: 0.5,
            opening_turn: 0.12,
            lost_cycles: 25,
            max_cycles: 120,
            cooldown_cycles: 60,
        }
    }
}

/// Wander.
#[derive(Debug, Clone, PartialEq)]
pub struct WanderTuning {
    /// Fraction of cycles driving straight.
    pub straight_fraction: f64,
    /// Probability per cycle that the turn side flips.
    pub flip_probability: f64,
    /// Turn rate while turning (rad/cycle).
    pub turn_rate: f64,
}

impl Default for WanderTuning {
    fn default() -> Self {
        WanderTuning {
            straight_fraction: 0.25,
            flip_probability: 0.05,
            turn_rate: 0.06,
        }
    }
}

/// WallBug.
#[derive(Debug, Clone, PartialEq)]
pub struct WallBugTuning {
    /// A beacon-side obstacle closer than this means a wall blocks the way.
    pub blocked_distance: f64,
    /// It leaves the wall only this much closer to the beacon than where it met it.
    pub leave_margin: f64,
    /// No distance estimate: minimum cycles along the wall before it may leave.
    pub min_cycles: u32,
    /// No distance estimate: leave only when the accumulated turning since the hit is below
    /// this (radians; Pledge-style).
    pub leave_turn: f64,
    /// It gives up after this many cycles (and flips its side for the next wall).
    pub max_cycles: u32,
}

impl Default for WallBugTuning {
    fn default() -> Self {
        WallBugTuning {
            blocked_distance: 0.6,
            leave_margin: 0.5,
            min_cycles: 30,
            leave_turn: 0.8,
            max_cycles: 600,
        }
    }
}

/// Unstick.
#[derive(Debug, Clone, PartialEq)]
pub struct UnstickTuning {
    /// The robot counts as stuck when its pose stayed within this radius (units)...
    pub stuck_radius: f64,
    /// ...for this many cycles.
    pub stuck_cycles: u32,
    /// It rotates at least this many cycles before looking for a free front.
    pub min_turn_cycles: u32,
    /// It stops rotating once the front reads farther than this.
    pub clear_distance: f64,
    /// Longest rotation before driving out anyway.
    pub max_turn_cycles: u32,
    /// Cycles of driving out at the careful speed.
    pub drive_cycles: u32,
    /// Cycles the beacon seekers stand down after an escape.
    pub explore_cycles: u32,
}

impl Default for UnstickTuning {
    fn default() -> Self {
        UnstickTuning {
            stuck_radius: 0.4,
            stuck_cycles: 40,
            min_turn_cycles: 4,
            clear_distance: 1.0,
            max_turn_cycles: 25,
            drive_cycles: 25,
            explore_cycles: 120,
        }
    }
}

/// EscapeLoop and the visited grid it reads.
#[derive(Debug, Clone, PartialEq)]
pub struct EscapeLoopTuning {
    /// Visited grid: cell size (units).
    pub visited_cell: f64,
    /// A cell entered this many times (and every multiple) reveals a loop.
    pub entries: u16,
    /// Cycles the beacon seekers stand down after a loop was detected.
    pub explore_cycles: u32,
}

impl Default for EscapeLoopTuning {
    fn default() -> Self {
        EscapeLoopTuning {
            visited_cell: 2.0,
            entries: 4,
            explore_cycles: 150,
        }
    }
}

/// Finish: the visit, the return and the end.
#[derive(Debug, Clone, PartialEq)]
pub struct FinishTuning {
    /// Cycles to wait for an LED echo before going on anyway (an old simulator, a lost
    /// datagram); also the longest braking before EndLed at home.
    pub visit_wait_cycles: u32,
    /// After the last visit: ReturningLed on (a later step, still on the target), then leave
    /// the target before EndLed, so it stays free for the team (a FINISHED robot never moves
    /// again, and a target of radius 1 holds one robot). Off: end where it visited.
    pub vacate_target: bool,
    /// With `vacate_target`: once ReturningLed is echoed, drive back to the start pose (Plan
    /// plans the way; off without Plan in the behaviour list) and end there, instead of backing
    /// out and ending by the target: the ways to the target stay free, and in competitive
    /// scoring the return term falls to 0 at the start (spec §7.1). At home it brakes and ends
    /// once the wheels are still, so the run's last step moves nothing and repeat runs end alike.
    pub return_home: bool,
    /// Cycles of backing out at the careful speed before EndLed, at most.
    pub vacate_cycles: u32,
    /// Backing out stops this many cycles after the ground sensor first reads no target (the
    /// disc is then just out of the valid area, still over the target's edge): far enough to
    /// free the target, not so far as to block the way in.
    pub vacate_clear_cycles: u32,
    /// Driving home: closer than this to the start pose it brakes and ends.
    pub home_arrive_distance: f64,
    /// Driving home: the creep onto the start pose ends after this many cycles.
    pub home_arrive_cycles: u32,
    /// Within this distance of the start pose Finish takes over from Plan and creeps onto it.
    pub home_tolerance: f64,
    /// A robot that has heard a team-mate holds at home without EndLed until just before
    /// SimTime: a FINISHED robot never moves again, a holding one can still step aside.
    pub hold_at_home: bool,
    /// Holding: a team-mate's jam, heard while something is this close (any IR sensor) and
    /// while the robot would cut the way where it stands (`OccupancyMap::cuts_the_way`), sends it
    /// to the nearest place that does not...
    pub hold_yield_near: f64,
    /// ...for this many cycles, before it drives home again...
    pub hold_yield_cycles: u32,
    /// ...unless fewer than this many cycles are left before SimTime.
    pub hold_yield_margin: u32,
}

impl Default for FinishTuning {
    fn default() -> Self {
        FinishTuning {
            visit_wait_cycles: 3,
            vacate_target: true,
            return_home: true,
            vacate_cycles: 30,
            vacate_clear_cycles: 8,
            home_arrive_distance: 0.05,
            home_arrive_cycles: 60,
            home_tolerance: 0.5,
            hold_at_home: true,
            hold_yield_near: 0.7,
            hold_yield_cycles: 80,
            hold_yield_margin: 300,
        }
    }
}

/// The home-area search round the start.
#[derive(Debug, Clone, PartialEq)]
pub struct HomeSearchTuning {
    /// Candidate centres lie within this distance of the start (the other starts of the
    /// 2011–2014 labs lie up to 5.5 from the home area's centre, spec §7.1).
    pub radius: f64,
    /// A candidate is ruled out once the robot's centre passed this close (a home area of
    /// radius 2 shows on the ground within 1.5 of its centre; the rest is margin for the pose
    /// estimate).
    pub detect_radius: f64,
    /// A candidate has no obstacle of the map this close (the home areas are open floor of
    /// radius 2 or more).
    pub clearance: f64,
    /// Cycles it may take before the robot concludes there is none (only when no team-mate
    /// said).
    pub cycles: u32,
    /// A candidate headed for this many cycles without reaching it is ruled out (it lies
    /// beyond a wall the map has not shown, or outside the lab).
    pub give_up_cycles: u32,
    /// A lone robot's (one that has heard no team-mate) first search that ran out of `cycles`
    /// with candidates left settles
    /// nothing: after the beacons it searches again for at most `again_cycles`, if the cycles
    /// left exceed that plus `again_time_factor` times the cycles from the first search to the
    /// beacons (the way back to the start, then to a target to light ReturningLed if none).
    pub again_cycles: u32,
    pub again_time_factor: f64,
    /// An unseen cell is a candidate only this close to floor the map has shown (what lies
    /// farther is behind a wall or outside the lab as often as not)...
    pub unseen_reach: f64,
    /// ...but anywhere in the second search (infinite), when the way round a wall is worth its
    /// time.
    pub again_unseen_reach: f64,
    /// A lone robot's first search that ran out of candidates while more than this much of the
    /// disc round the start (units², inside any lab of the classic sizes) was never seen, nor
    /// floor next to it, settles nothing either: the home area may lie behind a wall.
    pub hidden_area: f64,
}

impl Default for HomeSearchTuning {
    fn default() -> Self {
        HomeSearchTuning {
            radius: 5.8,
            detect_radius: 1.2,
            clearance: 1.7,
            cycles: 300,
            give_up_cycles: 25,
            again_cycles: 300,
            again_time_factor: 2.0,
            unseen_reach: 1.0,
            again_unseen_reach: f64::INFINITY,
            hidden_area: 5.0,
        }
    }
}

/// GiveWay.
#[derive(Debug, Clone, PartialEq)]
pub struct GiveWayTuning {
    /// A "finished" message heard within this many cycles makes robots near the beacon
    /// obstacles to go around.
    pub memory: u32,
    /// An obstacle towards the beacon closer than this is a parked robot to go around.
    pub distance: f64,
    /// After this many cycles of going round it waits in place.
    pub max_cycles: u32,
}

impl Default for GiveWayTuning {
    fn default() -> Self {
        GiveWayTuning {
            memory: 40,
            distance: 0.8,
            max_cycles: 300,
        }
    }
}

/// MakeWay.
#[derive(Debug, Clone, PartialEq)]
pub struct MakeWayTuning {
    /// A close call (an obstacle nearer than `avoid.front_distance` ahead that the map does not
    /// hold as a wall, or a collision)
    /// within this many cycles makes the robot jammed: it says so (`make_way::jam_message`),
    /// and a jam heard within this many cycles from a team-mate that outranks it
    /// (`make_way::outranks`) makes it give way.
    pub jam_memory: u32,
    /// Cycles of backing away (at the careful speed, while the back is clear).
    pub back_cycles: u32,
    /// Cycles it holds still in all, backing included.
    pub cycles: u32,
}

impl Default for MakeWayTuning {
    fn default() -> Self {
        MakeWayTuning {
            jam_memory: 10,
            back_cycles: 12,
            cycles: 16,
        }
    }
}

/// The Plan behaviour (`behaviours::plan`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanBehaviourTuning {
    /// Replan at least every this many cycles (the map changes every cycle; the best trade
    /// measured between generated and competition labs).
    pub period: u32,
    /// A leg heads for the farthest of this many path cells ahead that the robot can reach in
    /// a straight line...
    pub scan_cells: usize,
    /// ...and ends at most this far (units).
    pub max_leg: f64,
    /// A waypoint this close counts as reached.
    pub reach: f64,
    /// Bearing only: the goal is this far along the beacon bearing (once the beacon has been
    /// seen over a wall; before, see the next four and `Plan::bearing_point`).
    pub bearing_distance: f64,
    /// Bearing only: the goal is this much short of the first solid cell along the bearing
    /// (the beacon lies short of a wall that hides it).
    pub short_backoff: f64,
    /// The beacon seen over a wall that lies across the bearing nearer than this (units) shows
    /// that walls are lower than the beacon.
    pub short_proof: f64,
    /// A bearing goal this close counts as reached: a short one with the beacon still in sight
    /// shows that it lies beyond, a remembered one without it that it was not there (the
    /// frontiers take over).
    pub short_arrival: f64,
    /// The short goal stands while the bearing is within this of it (radians).
    pub short_agreement: f64,
    /// A beacon out of sight for fewer cycles than this still gives the bearing goal it last
    /// gave: near a wall's corner the beacon blinks in and out of sight, and a robot switching
    /// between that goal and the nearest frontier goes nowhere.
    pub bearing_memory: u32,
    /// The beacon estimate is the goal only while its bearing is within this of the beacon
    /// sensor's (radians).
    pub estimate_agreement: f64,
    /// No beacon: frontiers nearer than this are not goals (the robot sees them as it goes).
    /// It must stay below the reach of the free evidence, 0.5 + `map.free_range` (2.1), or
    /// the frontiers at the edge of what the sensors show are never goals.
    pub frontier_distance: f64,
    /// A new obstacle on one of this many legs ahead forces a replan at once.
    pub checked_legs: usize,
    /// It slows to the careful speed only when the front reads nearer than this.
    pub slow_distance: f64,
    /// Farther than this from the path, it replans.
    pub off_path: f64,
    /// On the way home an unobserved cell costs this much more than a seen one
    /// (`PlanTuning::unknown_weight`): the robot keeps to the way it knows rather than probe
    /// shortcuts through the unknown one after another while its time runs out (1 = off)...
    pub home_unknown_weight: f64,
    /// ...except within this many cycles of a close call (`Memory::close_call_at`).
    pub home_unknown_memory: u32,
}

impl Default for PlanBehaviourTuning {
    fn default() -> Self {
        PlanBehaviourTuning {
            period: 6,
            scan_cells: 8,
            max_leg: 3.0,
            reach: 0.4,
            bearing_distance: 20.0,
            short_backoff: 0.6,
            short_proof: 1.5,
            short_arrival: 1.0,
            short_agreement: 0.2,
            bearing_memory: 100,
            estimate_agreement: 0.35,
            frontier_distance: 2.0,
            checked_legs: 3,
            slow_distance: 0.6,
            off_path: 1.0,
            home_unknown_weight: 3.0,
            home_unknown_memory: 100,
        }
    }
}
