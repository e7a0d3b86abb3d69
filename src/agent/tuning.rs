//! Every tunable number of the agent in one struct: speeds, distances, thresholds and gains.
//!
//! Units: lengths in robot diameters (the simulator's unit), speeds and wheel powers in units per
//! cycle, turn rates in radians per cycle, angles in radians unless a field name says `_deg`,
//! durations in cycles.

use super::map::MapTuning;
use super::planner::PlanTuning;

/// All parameters of the agent and its behaviours. `Tuning::default()` is the hand-set baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuning {
    /// IR sensor placement sent at registration, degrees, in the order front, left, right, back.
    pub ir_angles_deg: [f64; 4],
    /// IR values at or below this (≈ 1/distance) are taken as "nothing seen": the distance is
    /// reported as `ir_max_range`. Absorbs ObstacleNoise (0.1) around 0.
    pub ir_far_value: f64,
    /// Largest obstacle distance the percept reports (units from the sensor).
    pub ir_max_range: f64,
    /// Smallest obstacle distance the percept reports (units from the sensor).
    pub ir_min_range: f64,

    /// Weight of a compass reading against the dead-reckoned heading (0 = ignore, 1 = replace).
    pub compass_gain: f64,
    /// Weight of a GPS position against the dead-reckoned position when GPS is noisy.
    pub gps_gain: f64,

    /// Cruise speed (wheel power) on a free way.
    pub cruise_speed: f64,
    /// Speed near obstacles and when following walls.
    pub careful_speed: f64,

    /// Avoid: front obstacle closer than this (units from the sensor) takes control.
    pub avoid_front_distance: f64,
    /// Avoid: side obstacle closer than this takes control.
    pub avoid_side_distance: f64,
    /// Avoid: rotation rate in place (rad/cycle).
    pub avoid_turn_rate: f64,
    /// Avoid: only a robot moving forward faster than this (units per cycle, from the wheel
    /// outputs) is stopped; one turning in place is left to turn (measured: labs 98.8 → 99.3 %,
    /// median 595 → 572 cycles, 1380 runs; beacon off 68.6 → 71.3 %).
    pub avoid_min_speed: f64,
    /// Avoid: cycles it keeps control after a collision, backing away from the contact (or
    /// rotating, when the contact's side is unknown: the IR cones can miss a wall corner).
    pub avoid_collision_cycles: u32,
    /// A collision is where the nearest IR reading is, when it is nearer than this (units from
    /// the sensor); farther, the contact lies between the cones.
    pub contact_distance: f64,

    /// Beacon: the sensor looking towards the beacon must read farther than this for the way to
    /// count as clear.
    pub clear_distance: f64,
    /// Beacon and FollowPlan: steering gain, turn (rad/cycle) per radian of bearing. 0.35 →
    /// 0.25 measured (with `PlanTuning::gap_reach`): generated sets gen1–gen5, mean over the
    /// five, 98.42 → 98.70 % (`measure_agent SEEDS=8`, 20000 runs) and 98.46 → 98.68 %
    /// (`eval --seeds 4`, other seeds), medians 2 % faster; 0.18 / 0.22 / 0.3 were no better
    /// than 0.35. Competition labs 100 % of 1380 either way (median 515 → 503).
    pub beacon_turn_gain: f64,
    /// Beacon: above this |bearing| the robot rotates in place instead of arcing.
    pub beacon_rotate_bearing: f64,
    /// Beacon: a bearing reading older than this many cycles is no longer used.
    pub beacon_max_age: u32,

    /// Triangulation: minimum distance between two poses whose bearings are combined.
    pub triangulation_baseline: f64,
    /// Triangulation: minimum angle between two rays for an estimate (radians).
    pub triangulation_min_angle: f64,
    /// Triangulation: number of most recent bearings kept.
    pub triangulation_window: usize,
    /// ApproxBeacon: within this distance of the estimate it stops trusting it.
    pub approx_arrive_distance: f64,

    /// FollowWall: a wall closer than this to a side or front sensor engages wall following.
    pub follow_engage_distance: f64,
    /// FollowWall: the distance (from the side sensor) to keep.
    pub follow_set_distance: f64,
    /// FollowWall: proportional gain (rad/cycle per unit of distance error).
    pub follow_kp: f64,
    /// FollowWall: derivative gain (rad/cycle per unit of error change per cycle).
    pub follow_kd: f64,
    /// FollowWall: largest steering turn (rad/cycle).
    pub follow_max_turn: f64,
    /// FollowWall: front obstacle closer than this is a corner: rotate away from the wall.
    pub follow_corner_distance: f64,
    /// FollowWall: turn rate towards the wall side after the wall was lost (an opening).
    pub follow_opening_turn: f64,
    /// FollowWall: cycles it keeps looking for a lost wall before letting go.
    pub follow_lost_cycles: u32,
    /// FollowWall: longest stretch of following one wall; then it lets go (to explore the open).
    pub follow_max_cycles: u32,
    /// FollowWall: after letting go it does not engage again for this many cycles.
    pub follow_cooldown_cycles: u32,

    /// Wander: fraction of cycles driving straight.
    pub wander_straight_fraction: f64,
    /// Wander: probability per cycle that the turn side flips.
    pub wander_flip_probability: f64,
    /// Wander: turn rate while turning (rad/cycle).
    pub wander_turn_rate: f64,

    /// WallBug: a beacon-side obstacle closer than this means a wall blocks the way.
    pub bug_blocked_distance: f64,
    /// WallBug: it leaves the wall only this much closer to the beacon than where it met it.
    pub bug_leave_margin: f64,
    /// WallBug, no distance estimate: minimum cycles along the wall before it may leave.
    pub bug_min_cycles: u32,
    /// WallBug, no distance estimate: leave only when the accumulated turning since the hit is
    /// below this (radians; Pledge-style).
    pub bug_leave_turn: f64,
    /// WallBug: gives up after this many cycles (and flips its side for the next wall).
    pub bug_max_cycles: u32,

    /// Unstick: the robot counts as stuck when its pose stayed within this radius (units)...
    pub stuck_radius: f64,
    /// Unstick: ...for this many cycles.
    pub stuck_cycles: u32,
    /// Unstick: it rotates at least this many cycles before looking for a free front.
    pub unstick_min_turn_cycles: u32,
    /// Unstick: it stops rotating once the front reads farther than this.
    pub unstick_clear_distance: f64,
    /// Unstick: longest rotation before driving out anyway.
    pub unstick_max_turn_cycles: u32,
    /// Unstick: cycles of driving out at `careful_speed`.
    pub unstick_drive_cycles: u32,
    /// Unstick: cycles the beacon seekers stand down after an escape.
    pub unstick_explore_cycles: u32,

    /// Visited grid: cell size (units).
    pub visited_cell: f64,
    /// EscapeLoop: a cell entered this many times (and every multiple) reveals a loop.
    pub loop_entries: u16,
    /// EscapeLoop: cycles the beacon seekers stand down after a loop was detected.
    pub loop_explore_cycles: u32,

    /// Finish: cycles to wait for the VisitingLed echo before sending EndLed anyway.
    pub visit_wait_cycles: u32,
    /// Finish: after the visit, switch ReturningLed on (a later step, still on the target), back
    /// out of the target (`vacate_cycles`, `vacate_clear_cycles`) and only then send EndLed,
    /// leaving the target free for the team: a FINISHED robot never moves again, and a target
    /// of radius 1 holds one robot. In competitive scoring the return start also takes 100 off
    /// the robot's penalty (spec §7.1). Measured with full teams on the 23 real labs
    /// (`ciberrato eval --labs ../shared/labs/INDEX.tsv --seeds 12 --robots 5`; the labs have
    /// 3 starts, so 828 robots register): off, 633 reach the beacon (76.4 %; in the 8 labs
    /// with a radius-1 target only the first robot of each run gets in) and 5.22 collisions
    /// per run; on, 814 (98.3 %) and 1.90. When an early session measured it, the agent
    /// reached the beacon in 65 of 138 robot-runs and the robots that failed were stuck
    /// elsewhere, so it stayed off until then.
    pub vacate_target: bool,
    /// Finish, with `vacate_target`: once ReturningLed is echoed, drive back to the start pose
    /// (FollowPlan plans the way; without FollowPlan in the behaviour list this is off) and send
    /// EndLed there, instead of backing out and ending by the target. The target and the ways
    /// to it stay free, and in competitive scoring the return term falls from 100 to 0 at the
    /// start (spec §7.1). Measured with full teams (`eval --robots 5`; backing out → home):
    /// the 23 real labs (`--seeds 12`) 814 → 822 of 828 registered robots reach the beacon,
    /// collisions per run 1.90 → 2.48; generated mazes (`--seeds 2`, 1000 robot-runs each)
    /// gen3 71.8 → 92.9 %, gen7 66.8 → 92.5 %; the competition variants (`--count 8 --seed 2`,
    /// `--seeds 2`) 1088 → 1095 of 1104; teams on maps/default (`SET=team SEEDS=40
    /// measure_agent`) 100 % either way, median 344 → 379 cycles (robots on their way home meet
    /// the ones still coming). Single robots reach the beacon as before. At home it brakes
    /// and sends EndLed once the wheels are still, so the run's last step moves nothing (a
    /// robot ending on the move made two runs with one seed record different last positions).
    pub return_home: bool,
    /// Home-area search: candidate centres lie within this distance of the start (the other
    /// starts of the 2011–2014 labs lie up to 5.5 from the home area's centre, spec §7.1).
    pub home_search_radius: f64,
    /// Home-area search: a candidate is ruled out once the robot's centre passed this close
    /// (a home area of radius 2 shows on the ground within 1.5 of its centre; the rest is
    /// margin for the pose estimate).
    pub home_detect_radius: f64,
    /// Home-area search: a candidate has no obstacle of the map this close (the home areas are
    /// open floor of radius 2 or more).
    pub home_clearance: f64,
    /// Home-area search: cycles it may take before the robot concludes there is none (only when
    /// no team-mate said).
    pub home_search_cycles: u32,
    /// Home-area search: a candidate headed for this many cycles without reaching it is ruled
    /// out (it lies beyond a wall the map has not shown, or outside the lab).
    pub sweep_give_up_cycles: u32,
    /// Finish, driving home: closer than this to the start pose it brakes and ends.
    pub home_arrive_distance: f64,
    /// Finish, driving home: the creep onto the start pose ends after this many cycles.
    pub home_arrive_cycles: u32,
    /// Finish: within this distance of the start pose Finish takes over from FollowPlan and
    /// creeps onto it.
    pub home_tolerance: f64,
    /// Finish: cycles of backing out at `careful_speed` before EndLed, at most.
    pub vacate_cycles: u32,
    /// Finish: backing out stops this many cycles after the ground sensor first reads no target
    /// (the disc is then just out of the valid area, still over the target's edge). Measured as
    /// above, robots of 828 that reach the beacon (±1, from the table's rounded percentage):
    /// 0 / 3 / 6 / 8 / 10 cycles → 684 / 735 / 813 / 814 / 814; without this rule, backing a
    /// fixed 15 / 20 / 30 cycles → 817 / 810 / 804 (30 cycles blocked the way in for team-mates
    /// in three labs with larger targets, where parking had not been in the way).
    pub vacate_clear_cycles: u32,

    /// GiveWay: a "finished" message heard within this many cycles makes robots near the beacon
    /// obstacles to go around.
    pub give_way_memory: u32,
    /// GiveWay: an obstacle towards the beacon closer than this is a parked robot to go around.
    pub give_way_distance: f64,
    /// GiveWay: after this many cycles of going round it waits in place.
    pub give_way_max_cycles: u32,

    /// MakeWay: a close call (an obstacle nearer than `avoid_front_distance` ahead, or a
    /// collision) within this many cycles makes the robot jammed: it says so (`make_way::
    /// jam_message`), and a jam heard within this many cycles from a team-mate that outranks it
    /// (`make_way::outranks`) makes it give way.
    pub jam_memory: u32,
    /// MakeWay: cycles of backing away (at `careful_speed`, while the back is clear).
    pub make_way_back_cycles: u32,
    /// MakeWay: cycles it holds still in all, backing included.
    pub make_way_cycles: u32,

    /// The occupancy map: cell size, extent, how readings become evidence.
    pub map: MapTuning,
    /// The planner's clearance costs and search window.
    pub plan: PlanTuning,
    /// FollowPlan: replan at least every this many cycles. 10 → 6 measured: generated sets
    /// 98.1 / 97.0 → 98.4 / 97.3 % (gen1 / gen3, 4000 runs each), medians 7 % faster,
    /// competition labs 99.9 → 100 % (1380 runs), beacon off 73.9 → 75.8 %; 4 was better on
    /// generated sets (98.6 / 97.3) but lost competition labs (99.7 %, 2760 runs).
    pub plan_period: u32,
    /// FollowPlan: a leg heads for the farthest of this many path cells ahead that the robot can
    /// reach in a straight line...
    pub plan_scan_cells: usize,
    /// FollowPlan: ...and ends at most this far (units).
    pub plan_max_leg: f64,
    /// FollowPlan: a waypoint this close counts as reached.
    pub plan_reach: f64,
    /// FollowPlan, bearing only: the goal is this far along the beacon bearing (once the beacon
    /// has been seen over a wall; before, see the next four and `FollowPlan::bearing_point`).
    pub plan_bearing_distance: f64,
    /// FollowPlan, bearing only: the goal is this much short of the first solid cell along the
    /// bearing. Measured with the three below (`LABS=/tmp/genN SEEDS=8 measure_agent`, five
    /// generated sets, 20000 runs): mean 99.04 → 99.22 % (`eval --seeds 4`: 99.04 → 99.30);
    /// on the prototype, 0.4 / 0.6 / 0.9: 99.18 / 99.24 / 99.24.
    pub plan_short_backoff: f64,
    /// FollowPlan: the beacon seen over a wall that lies across the bearing nearer than this
    /// (units) shows that walls are lower than the beacon (prototype, 1.2 / 2.0: 99.24 / 99.20 %).
    pub plan_short_proof: f64,
    /// FollowPlan: a bearing goal this close counts as reached: a short one with the beacon
    /// still in sight shows that it lies beyond, a remembered one without it that it was not
    /// there (the frontiers take over).
    pub plan_short_arrival: f64,
    /// FollowPlan: the short goal stands while the bearing is within this of it (radians;
    /// prototype, 0.1 / 0.35: 99.18 / 99.24 %).
    pub plan_short_agreement: f64,
    /// FollowPlan: a beacon out of sight for fewer cycles than this still gives the bearing goal
    /// it last gave (near a wall's corner the beacon blinks in and out of sight, and a robot
    /// switching between that goal and the nearest frontier went nowhere; measured 0 → 100:
    /// labs 99.3 → 99.9 %, 1380 runs, Ciber2003_Manga2 87 → 100 %).
    pub plan_bearing_memory: u32,
    /// FollowPlan: the beacon estimate is the goal only while its bearing is within this of the
    /// beacon sensor's (radians).
    pub plan_estimate_agreement: f64,
    /// FollowPlan, no beacon: frontiers nearer than this are not goals (the robot sees them as
    /// it goes). It must stay below the reach of the free evidence, 0.5 + `map.free_range`
    /// (2.1), or the frontiers at the edge of what the sensors show are never goals: measured
    /// on generated sets, 1.5 → 2.0 gave +0.4 %, 2.5 lost 4–15 %.
    pub plan_frontier_distance: f64,
    /// FollowPlan: a new obstacle on one of this many legs ahead forces a replan at once.
    pub plan_checked_legs: usize,
    /// FollowPlan: it slows to `careful_speed` only when the front reads nearer than this.
    pub plan_slow_distance: f64,
    /// FollowPlan: farther than this from the path, it replans.
    pub plan_off_path: f64,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            ir_angles_deg: [0.0, 60.0, -60.0, 180.0],
            ir_far_value: 0.25,
            ir_max_range: 4.0,
            ir_min_range: 0.01,
            compass_gain: 0.3,
            gps_gain: 0.05,
            cruise_speed: 0.15,
            careful_speed: 0.08,
            avoid_front_distance: 0.25,
            avoid_side_distance: 0.12,
            avoid_turn_rate: 0.25,
            avoid_min_speed: 0.01,
            avoid_collision_cycles: 6,
            contact_distance: 0.3,
            clear_distance: 0.7,
            beacon_turn_gain: 0.25,
            beacon_rotate_bearing: 1.2,
            beacon_max_age: 3,
            triangulation_baseline: 0.5,
            triangulation_min_angle: 0.2,
            triangulation_window: 24,
            approx_arrive_distance: 0.5,
            follow_engage_distance: 0.8,
            follow_set_distance: 0.45,
            follow_kp: 0.25,
            follow_kd: 0.6,
            follow_max_turn: 0.2,
            follow_corner_distance: 0.5,
            follow_opening_turn: 0.12,
            follow_lost_cycles: 25,
            follow_max_cycles: 120,
            follow_cooldown_cycles: 60,
            wander_straight_fraction: 0.25,
            wander_flip_probability: 0.05,
            wander_turn_rate: 0.06,
            bug_blocked_distance: 0.6,
            bug_leave_margin: 0.5,
            bug_min_cycles: 30,
            bug_leave_turn: 0.8,
            bug_max_cycles: 600,
            stuck_radius: 0.4,
            stuck_cycles: 40,
            unstick_min_turn_cycles: 4,
            unstick_clear_distance: 1.0,
            unstick_max_turn_cycles: 25,
            unstick_drive_cycles: 25,
            unstick_explore_cycles: 120,
            visited_cell: 2.0,
            loop_entries: 4,
            loop_explore_cycles: 150,
            visit_wait_cycles: 3,
            vacate_target: true,
            vacate_cycles: 30,
            return_home: true,
            home_tolerance: 0.5,
            home_arrive_distance: 0.05,
            home_arrive_cycles: 60,
            home_search_radius: 5.8,
            home_detect_radius: 1.2,
            home_clearance: 1.7,
            home_search_cycles: 300,
            sweep_give_up_cycles: 25,
            vacate_clear_cycles: 8,
            give_way_memory: 40,
            give_way_distance: 0.8,
            jam_memory: 10,
            make_way_back_cycles: 12,
            make_way_cycles: 16,
            give_way_max_cycles: 300,
            map: MapTuning::default(),
            plan: PlanTuning::default(),
            plan_period: 6,
            plan_scan_cells: 8,
            plan_max_leg: 3.0,
            plan_reach: 0.4,
            plan_bearing_distance: 20.0,
            plan_short_backoff: 0.6,
            plan_short_proof: 1.5,
            plan_short_arrival: 1.0,
            plan_short_agreement: 0.2,
            plan_bearing_memory: 100,
            plan_estimate_agreement: 0.35,
            plan_frontier_distance: 2.0,
            plan_off_path: 1.0,
            plan_slow_distance: 0.6,
            plan_checked_legs: 3,
        }
    }
}
