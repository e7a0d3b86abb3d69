//! The reactive agent (owner: agent work): Measures (through the sensor cache) in, Actions out.
//! It knows no socket, no tokio, no link and no simulator.
//!
//! Each new cycle [`Agent::decide`] dead-reckons the pose with the wheel inputs it sent last,
//! corrects it with compass and GPS, updates the shared [`memory::Memory`], lets the subsumption
//! [`arbiter::Arbiter`] pick a behaviour and turns its [`motion::Command`] into `Actions`.

pub mod arbiter;
pub mod behaviours;
pub mod course;
pub mod guard;
pub mod map;
pub mod memory;
pub mod mission;
pub mod motion;
pub mod percept;
pub mod pilot;
pub mod planner;
pub mod pose;
pub mod sweep;
pub mod triangulation;
pub mod tuning;
pub mod words;

use crate::protocol::{
    Actions, Buttons, IR_SENSOR_COUNT, IrPlacement, Leds, Parameters, Registration,
    RobotRegistration, SensorId,
};
use crate::sensors::{Freshness, SensorCache};

use arbiter::Arbiter;
use behaviours::make_way;
pub use behaviours::{BehaviourKind, default_behaviours, parse_behaviours};
pub use course::Challenge;
use memory::Memory;
use percept::{Percept, wrap_angle};
pub use pilot::{OutputFile, Pilot};
use planner::Covered;
use pose::PoseEstimator;
use triangulation::BearingRay;
pub use tuning::Tuning;
use words::{Heard, TeamTag, Word};

/// Robots say what lies under their start until this cycle (team-mates in the start area hear
/// it in the first cycles; later it would only crowd out other words).
const START_NEWS_CYCLES: u32 = 20;

/// Errors of agent configuration.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AgentError {
    #[error("unknown behaviour `{name}`; valid behaviours: {valid}")]
    UnknownBehaviour { name: String, valid: String },
    #[error("the behaviour list is empty; valid behaviours: {valid}")]
    EmptyBehaviourList { valid: String },
}

/// How to build an agent.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentConfig {
    /// Priority order, highest first.
    pub behaviours: Vec<BehaviourKind>,
    /// Seed of every random choice (Wander).
    pub seed: u64,
    pub tuning: Tuning,
    /// The robot's id (its grid position), when known: MakeWay ranks jammed team-mates by it
    /// (`make_way::outranks`). `None`: this robot never gives way.
    pub id: Option<u32>,
    /// A course challenge to play instead of the classic competition.
    pub challenge: Option<Challenge>,
    /// Whose words count as a team-mate's ([`words`]).
    pub team: TeamTag,
}

impl AgentConfig {
    /// The Robot registration for this agent: its name, grid position and IR placement.
    pub fn registration(&self, name: impl Into<String>, pos: u32) -> Registration {
        Registration::Robot(RobotRegistration {
            name: name.into(),
            id: pos,
            ir_sensors: self
                .tuning
                .ir
                .angles_deg
                .iter()
                .enumerate()
                .map(|(id, &angle_deg)| IrPlacement {
                    id: id as u8,
                    angle_deg,
                })
                .collect(),
        })
    }
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            behaviours: default_behaviours(),
            seed: 0,
            tuning: Tuning::default(),
            id: None,
            challenge: None,
            team: TeamTag::default(),
        }
    }
}

/// One robot's reactive controller.
pub struct Agent {
    params: Parameters,
    ir_angles: [f64; IR_SENSOR_COUNT],
    arbiter: Arbiter,
    guard: guard::Guard,
    memory: Memory,
    pose: PoseEstimator,
    /// Sensor ids to request, by priority (empty when nothing is requestable).
    request_priority: Vec<SensorId>,
    last_actions: Option<Actions>,
    last_inputs: (f64, f64),
    /// The buttons of the latest decision: a change is news even within one Time.
    last_buttons: Option<Buttons>,
    leds: Leds,
    run_started: bool,
    active: Option<&'static str>,
    /// The target the ground showed at the start (`Some(None)`: none), once read.
    start_target: Option<Option<usize>>,
    finished: bool,
    team: TeamTag,
    /// Texts heard that were no team-mate's word (other teams, other clients, garbage).
    words_ignored: u64,
}

impl Agent {
    /// `params` are the Parameters of the simulator's Reply.
    pub fn new(mut config: AgentConfig, params: &Parameters) -> Agent {
        // Only Plan drives home: without it, a robot would roam after its visit and never
        // end, so it backs out of the target instead.
        if !config.behaviours.contains(&BehaviourKind::Plan) {
            config.tuning.finish.return_home = false;
        }
        let behaviours = config
            .behaviours
            .iter()
            .map(|k| k.build(config.seed))
            .collect();
        let ir_angles = config.tuning.ir.angles_deg;
        let mut memory = Memory::new(config.tuning, params.clone());
        memory.id = config.id;
        Agent {
            params: params.clone(),
            ir_angles,
            arbiter: Arbiter::new(behaviours),
            guard: guard::Guard::new(),
            request_priority: request_priority(params),
            memory,
            pose: PoseEstimator::new(),
            last_actions: None,
            last_inputs: (0.0, 0.0),
            last_buttons: None,
            leds: Leds::default(),
            run_started: false,
            active: None,
            start_target: None,
            finished: false,
            team: config.team,
            words_ignored: 0,
        }
    }

    /// One cycle: the cache was just updated with `freshness`; returns the Actions to send.
    /// A repeated or older Time changes nothing and repeats the previous Actions, unless the
    /// buttons changed (Start arrives in a Measures that repeats Time 0).
    pub fn decide(&mut self, cache: &SensorCache, freshness: Freshness) -> Actions {
        let buttons = cache.buttons.map(|b| b.value);
        let buttons_changed = buttons != self.last_buttons;
        self.last_buttons = buttons;
        if freshness != Freshness::NewCycle
            && !buttons_changed
            && let Some(previous) = &self.last_actions
        {
            return previous.clone();
        }
        let percept = Percept::from_cache(
            cache,
            &self.params,
            &self.memory.tuning,
            self.ir_angles,
            self.memory.goal_beacon(),
        );
        let cycle = percept.cycle;
        let heard = Heard::from_texts(
            self.team,
            percept.heard.iter().map(|h| (h.from, h.text.as_str())),
        );
        if heard.ignored > 0 {
            self.words_ignored += u64::from(heard.ignored);
            tracing::debug!(
                cycle,
                ignored = heard.ignored,
                "texts that are no team-mate's word"
            );
        }
        self.update_pose(&percept);
        self.update_memory(&percept, &heard);
        self.update_mission(&percept, &heard);

        let timed_out = self.params.sim_time > 0 && cycle >= self.params.sim_time;
        let command = if percept.started && !timed_out {
            self.run_started = true;
            let command = self.arbiter.step(&percept, &mut self.memory);
            self.active = self.arbiter.active();
            command
        } else {
            // Before Start, while stopped, and after the end (both buttons off): stand still.
            self.active = None;
            motion::Command::idle()
        };

        let (out_left, out_right) = self.pose.outputs();
        let (left, right) = if percept.started && !timed_out {
            let outputs = (out_left, out_right);
            self.guard.apply(&command, outputs, &percept, &self.memory)
        } else {
            command.wheel_inputs(out_left, out_right)
        };
        self.last_inputs = (left, right);
        if let Some(on) = command.visiting_led {
            self.leds.visiting = on;
        }
        if let Some(on) = command.returning_led {
            self.leds.returning = on;
        }
        if let Some(on) = command.end_led {
            self.leds.end = on;
        }
        self.finished |= self.leds.end;
        let actions = Actions {
            left_motor: Some(left),
            right_motor: Some(right),
            end_led: Some(self.leds.end),
            // Once echoed, ReturningLed is left out: the simulator restarts the return whenever
            // it receives the attribute on a target (spec §7.1), so a robot ending inside one
            // would make the whole way home count as still to go.
            returning_led: (!(self.leds.returning && percept.leds.is_some_and(|l| l.returning)))
                .then_some(self.leds.returning),
            visiting_led: Some(self.leds.visiting),
            sensor_requests: self.sensor_requests(cycle),
            say: command
                .say
                .or_else(|| {
                    // A robot holding at home stands still: what comes close is no jam of its.
                    (percept.started
                        && self.memory.jammed()
                        && self.memory.finish != memory::FinishPhase::Holding)
                        .then_some(Word::Jam {
                            homing: self.memory.homing(),
                        })
                })
                .or_else(|| self.start_news(cycle))
                .map(|word| words::encode(self.team, word)),
        };
        self.last_actions = Some(actions.clone());
        actions
    }

    fn update_pose(&mut self, p: &Percept) {
        let tuning = &self.memory.tuning;
        self.pose
            .advance(p.cycle, self.last_inputs.0, self.last_inputs.1);
        if let Some(c) = p.collision
            && c.fresh
            && c.value
        {
            self.pose.refuse_translation(c.measured_at);
        }
        if let Some(c) = p.compass
            && c.fresh
            && (self.params.compass_latency == 0 || p.cycle > self.params.compass_latency)
        {
            self.pose
                .correct_heading(c.value, c.measured_at, tuning.pose.compass_gain);
        }
        if let Some(g) = p.gps
            && g.fresh
        {
            let gain = if self.params.gps_lin_noise <= 0.0 {
                1.0
            } else {
                tuning.pose.gps_gain
            };
            self.pose.correct_gps(g.value, gain);
        }
    }

    /// What this cycle's percept tells the shared memory: pose, beacons, ground, what was heard,
    /// the visited grid, the map and where a collision touched.
    fn update_memory(&mut self, p: &Percept, heard: &Heard) {
        let (m, pose) = (&mut self.memory, &self.pose);
        m.cycle = p.cycle;
        m.pose = pose.pose();
        m.wheel_outputs = pose.outputs();
        m.odometer = pose.odometer();
        // Without a compass the frame's axes are not the lab's, and a box in it says nothing.
        if pose.heading_known() {
            m.covered
                .get_or_insert_with(|| Covered::at(0.0, 0.0))
                .include(m.pose.x, m.pose.y);
        }
        note_beacons(m, pose, p);
        note_ground_and_words(m, pose, p, heard);
        if self.run_started {
            behaviours::escape_loop::note_visit(m);
        }
        // Before Start the other robots may still be arriving: what the IR sees then depends on
        // registration timing, so it does not go into the map.
        let mapping = p.started || self.run_started;
        update_map(m, pose, p, mapping);
    }

    /// What the ground, the LED echo, the Score sensor and team-mates tell of the mission; then
    /// the mission's next step.
    fn update_mission(&mut self, p: &Percept, heard: &Heard) {
        let m = &mut self.memory;
        let visiting = p.leds.is_some_and(|l| l.visiting);
        m.visiting_echo_since = if visiting {
            Some(m.visiting_echo_since.unwrap_or(p.cycle))
        } else {
            None
        };
        if let Some(g) = p.ground
            && g.fresh
        {
            let target = usize::try_from(g.value).ok();
            if self.start_target.is_none() && !self.run_started {
                self.start_target = Some(target);
                if m.id == Some(mission::HOME_POSITION) {
                    m.mission.heard_start(mission::HOME_POSITION, target);
                }
            }
            if let Some(k) = target {
                m.mission.saw(k, self.pose.pose_at(g.measured_at));
                m.last_target = Some(k);
                // The LED was on in the step this reading describes: the visit scored.
                if p.started && m.visiting_echo_since.is_some_and(|s| g.measured_at >= s) {
                    m.mission.visited(k, p.cycle);
                }
            }
        }
        if let Some(mask) = p.visited_mask {
            m.mission.score_mask(mask, p.cycle);
        }
        for &(from, word) in &heard.words {
            if let Word::Start(target) = word {
                m.mission.heard_start(from, target);
            }
        }
        m.sweep
            .cover(m.pose.x, m.pose.y, m.tuning.home_search.detect_radius);
        let errand = if m.finish == memory::FinishPhase::Idle || m.homing() {
            m.decide_errand()
        } else {
            m.errand
        };
        match errand {
            memory::Errand::Home if m.finish == memory::FinishPhase::Idle && p.started => {
                // Nothing left to try: drive home and end there, without a return.
                m.finish = memory::FinishPhase::Homing { since: p.cycle };
            }
            memory::Errand::SearchHome
                if p.cycle.is_multiple_of(m.tuning.plan.period.max(1))
                    || m.home_search.started == Some(p.cycle)
                    || m.home_search.again_at == Some(p.cycle) =>
            {
                let t = &m.tuning.home_search;
                let reach = if m.home_search.again {
                    t.again_unseen_reach
                } else {
                    t.unseen_reach
                };
                m.sweep.refresh(&m.map, t.clearance, reach);
            }
            _ => {}
        }
    }

    /// What this robot says of its start while the team sets out: robot 1 always (the home
    /// area would be centred on its start), any other robot only when it starts on a target
    /// without a beacon.
    fn start_news(&self, cycle: u32) -> Option<Word> {
        let target = self.start_target?;
        let beacons = self.memory.mission.beacons();
        let worth =
            self.memory.id == Some(mission::HOME_POSITION) || target.is_some_and(|k| k >= beacons);
        (worth && cycle <= START_NEWS_CYCLES).then_some(Word::Start(target))
    }

    fn sensor_requests(&self, cycle: u32) -> Vec<SensorId> {
        let limit = self.params.n_requests_per_cycle as usize;
        let all = &self.request_priority;
        if limit == 0 || all.is_empty() {
            return Vec::new();
        }
        let mut requests: Vec<SensorId> = if all.len() <= limit {
            all.clone()
        } else {
            // The first limit−1 every cycle; the last slot takes turns among the rest.
            let fixed = limit - 1;
            let rest = &all[fixed..];
            let mut requests = all[..fixed].to_vec();
            if let Some(rotating) = rest.get(cycle as usize % rest.len()) {
                requests.push(rotating.clone());
            }
            requests
        };
        // The beacon asked for is the one sought now.
        let beacon = u32::try_from(self.memory.goal_beacon()).unwrap_or(0);
        for id in &mut requests {
            if let SensorId::Beacon(b) = id {
                *b = beacon;
            }
        }
        requests
    }

    /// The behaviour that acted in the latest cycle (`None` before Start and after the end).
    pub fn active_behaviour(&self) -> Option<&'static str> {
        self.active
    }

    /// Cycles each behaviour acted, in priority order.
    pub fn behaviour_cycles(&self) -> Vec<(&'static str, u64)> {
        self.arbiter.counts()
    }

    /// The Time at which the robot saw its visit of target 0 (the beacon's) scored.
    pub fn reached_beacon(&self) -> Option<u32> {
        self.memory.mission.visit_cycle(0)
    }

    /// The targets the robot saw its visits of scored, as the simulator's VisitedMask (target 0
    /// first; as many as it knows of).
    pub fn visited_mask(&self) -> String {
        self.memory.mission.mask()
    }

    /// EndLed has been sent.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The shared memory (pose estimate, beacon estimate, ...), for reports and tests.
    /// Texts heard so far that were no team-mate's word (counted, never acted on).
    pub fn words_ignored(&self) -> u64 {
        self.words_ignored
    }

    pub fn memory(&self) -> &Memory {
        &self.memory
    }
}

/// The sought beacon's bearing and rays, the other beacons' rays, and an estimate reached
/// without finding the target dropped.
fn note_beacons(m: &mut Memory, pose: &PoseEstimator, p: &Percept) {
    m.beacon_bearing = None;
    m.beacon_reporting = p.beacon.is_some_and(|b| b.age <= m.tuning.beacon.max_age);
    if m.beacon_reporting
        && let Some(b) = p.beacon
        && let Some(bearing) = b.value
    {
        let then = pose.pose_at(b.measured_at);
        let direction = then.heading + bearing;
        m.beacon_bearing = Some(wrap_angle(direction - m.pose.heading));
        if b.fresh {
            m.beacon.add(BearingRay {
                x: then.x,
                y: then.y,
                direction,
            });
        }
    }
    // The beacons not sought now are triangulated too, to choose the nearest next.
    let sought = m.goal_beacon();
    for k in (0..p.beacon_count()).filter(|&k| k != sought) {
        if let Some(b) = p.beacon_of(k)
            && b.fresh
            && let Some(bearing) = b.value
        {
            let then = pose.pose_at(b.measured_at);
            m.add_beacon_ray(
                k,
                BearingRay {
                    x: then.x,
                    y: then.y,
                    direction: then.heading + bearing,
                },
            );
        }
    }
    // An estimate reached without finding the target (or the beacon) was wrong.
    if let Some((x, y)) = m.beacon_estimate()
        && m.beacon_bearing.is_none()
        && m.pose.distance_to(x, y) < m.tuning.approx_beacon.arrive_distance
        && p.on_target() != i32::try_from(m.goal_beacon()).ok()
    {
        m.beacon.clear();
    }
}

/// Where the ground showed a target, a finished robot heard, a close call, a jam heard from a
/// team-mate that outranks this robot.
fn note_ground_and_words(m: &mut Memory, pose: &PoseEstimator, p: &Percept, heard: &Heard) {
    if let Some(g) = p.ground
        && g.fresh
        && g.value >= 0
    {
        let then = pose.pose_at(g.measured_at);
        if m.finish == memory::FinishPhase::Idle {
            m.target_entry = Some(then);
        }
        m.target_pose = Some(then);
    }
    if heard.any(Word::Finished) {
        m.finished_heard_at = Some(p.cycle);
    }
    if heard
        .words
        .iter()
        .any(|&(from, word)| Some(from) != m.id && matches!(word, Word::Jam { .. }))
    {
        m.any_jam_heard_at = Some(p.cycle);
    }
    m.stepping_aside = m.stepping_aside.filter(|aside| p.cycle < aside.until);
    if p.colliding() || (p.front() < m.tuning.avoid.front_distance && !known_wall_ahead(m, p)) {
        m.close_call_at = Some(p.cycle);
    }
    m.team_mate_heard |= heard.words.iter().any(|&(from, _)| Some(from) != m.id);
    let homing = m.homing();
    if let Some(id) = m.id
        && heard
            .words
            .iter()
            .any(|&(from, word)| make_way::outranks(word, from, id, homing))
    {
        m.jam_heard_at = Some(p.cycle);
    }
}

/// Whether what the front sensor sees is a wall the map already holds solid (before this
/// cycle's readings go in): a close call with it is no jam with a team-mate.
fn known_wall_ahead(m: &Memory, p: &Percept) -> bool {
    let reach = 0.5 + p.front() + 0.5 * m.map.cell_size();
    let heading = m.pose.heading + p.ir_angles[percept::IR_FRONT];
    let cell = m.map.cell_of(
        m.pose.x + reach * heading.cos(),
        m.pose.y + reach * heading.sin(),
    );
    m.map.evidence(cell) >= m.map.tuning().solid_at
}

/// The fresh IR readings (when `mapping`), the robot's footprint and a collision's contact into
/// the occupancy map.
fn update_map(m: &mut Memory, pose: &PoseEstimator, p: &Percept, mapping: bool) {
    for (reading, &angle) in p.obstacle.iter().zip(&p.ir_angles) {
        if mapping
            && let Some(r) = reading
            && r.fresh
        {
            let then = pose.pose_at(r.measured_at);
            m.map.integrate_ir(then, angle, r.value, p.max_range);
        }
    }
    m.map.integrate_footprint(m.pose);
    let (left, right) = m.wheel_outputs;
    m.contact_bearing = p.contact_bearing(
        0.5 * (left + right),
        m.tuning.avoid.min_speed,
        m.tuning.avoid.contact_distance,
    );
    if let Some(bearing) = m.contact_bearing {
        m.map.integrate_collision(m.pose, m.pose.heading + bearing);
    }
}

/// Requestable sensors in the order the behaviours need them: the front IR and the ground first
/// (avoiding and finishing), then the side IRs, the beacon (the one sought replaces index 0 each
/// cycle), the compass, collision, the back IR.
fn request_priority(params: &Parameters) -> Vec<SensorId> {
    let mut ids = Vec::new();
    if params.obstacle_requestable {
        ids.push(SensorId::Ir(0));
    }
    if params.ground_requestable {
        ids.push(SensorId::Ground);
    }
    if params.obstacle_requestable {
        ids.extend([SensorId::Ir(1), SensorId::Ir(2)]);
    }
    if params.beacon_requestable && params.beacon_sensor {
        ids.push(SensorId::Beacon(0));
    }
    if params.compass_requestable && params.compass_sensor {
        ids.push(SensorId::Compass);
    }
    if params.collision_requestable {
        ids.push(SensorId::Collision);
    }
    if params.obstacle_requestable {
        ids.push(SensorId::Ir(3));
    }
    ids
}

#[cfg(test)]
mod tests;
