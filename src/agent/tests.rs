//! Tests of the whole agent on synthetic Measures.
use super::*;
use crate::protocol::{BeaconMeasure, BeaconReading, Buttons, Measures};

/// A running cycle in free space with the beacon straight ahead.
fn running(time: u32) -> Measures {
    Measures {
        time,
        beacons: vec![BeaconMeasure {
            id: 0,
            reading: BeaconReading::Visible(0.0),
        }],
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
    }
}

#[test]
fn parse_behaviours_accepts_names_and_lists_valid_ones_on_error() {
    assert_eq!(
        parse_behaviours("avoid, finish,beacon,approx-beacon,follow-wall,wander"),
        Ok(vec![
            BehaviourKind::Avoid,
            BehaviourKind::Finish,
            BehaviourKind::Beacon,
            BehaviourKind::ApproxBeacon,
            BehaviourKind::FollowWall,
            BehaviourKind::Wander,
        ])
    );
    assert_eq!(
        parse_behaviours("wall-bug,escape-loop,give-way"),
        Ok(vec![
            BehaviourKind::WallBug,
            BehaviourKind::EscapeLoop,
            BehaviourKind::GiveWay
        ])
    );
    let err = parse_behaviours("avoid,fly").unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown behaviour `fly`; valid behaviours: avoid, finish, beacon, approx-beacon, \
         follow-wall, wander, wall-bug, escape-loop, give-way, unstick, plan, make-way"
    );
    assert!(matches!(
        parse_behaviours(" , "),
        Err(AgentError::EmptyBehaviourList { .. })
    ));
    let names: Vec<_> = default_behaviours().iter().map(|k| k.name()).collect();
    assert_eq!(names.first(), Some(&"finish"));
    assert_eq!(names.last(), Some(&"wander"));
}

#[test]
fn a_close_call_is_said_and_only_jams_that_outrank_it_make_it_give_way() {
    let team = words::TeamTag::default();
    let jam = words::encode(team, Word::Jam { homing: false });
    let homing_jam = words::encode(team, Word::Jam { homing: true });
    let (jam, homing_jam) = (jam.as_str(), homing_jam.as_str());
    let params = Parameters::default();
    let config = AgentConfig {
        id: Some(3),
        ..AgentConfig::default()
    };
    let mut agent = Agent::new(config, &params);
    let mut cache = SensorCache::new();
    let mut step = |agent: &mut Agent, time: u32, front: f64, heard: &[(u32, &str)]| {
        let mut m = running(time);
        m.ir[0] = Some(1.0 / front);
        m.messages = heard
            .iter()
            .map(|&(from, text)| crate::protocol::HeardMessage {
                from,
                text: text.into(),
            })
            .collect();
        cache.update(&m);
        agent.decide(&cache, Freshness::NewCycle)
    };
    // Free ahead: nothing to say.
    assert_eq!(step(&mut agent, 1, 3.0, &[]).say, None);
    // A team-mate with a higher id is jammed too: this robot says so and keeps going.
    let a = step(&mut agent, 2, 0.1, &[(4, jam), (3, jam)]);
    assert_eq!(a.say.as_deref(), Some(jam));
    assert_ne!(agent.active_behaviour(), Some("make-way"));
    // Its own echo (id 3) does not count either.
    step(&mut agent, 3, 0.1, &[(3, jam)]);
    assert_ne!(agent.active_behaviour(), Some("make-way"));
    // A lower id is jammed within hearing: this one gives way, backing off.
    let a = step(&mut agent, 4, 0.1, &[(1, jam), (3, jam)]);
    assert_eq!(agent.active_behaviour(), Some("make-way"));
    assert!(a.left_motor.is_some_and(|l| l < 0.0) && a.right_motor.is_some_and(|r| r < 0.0));
    // The close call is remembered for `make_way.jam_memory` cycles, then the robot says nothing.
    let quiet_from = 4 + agent.memory().tuning.make_way.jam_memory + 1;
    assert_eq!(step(&mut agent, quiet_from, 3.0, &[]).say, None);
    // Long after: a higher id that explores does not make it give way, one driving home does.
    step(&mut agent, 100, 0.1, &[(4, jam)]);
    assert_ne!(agent.active_behaviour(), Some("make-way"));
    step(&mut agent, 101, 0.1, &[(4, homing_jam)]);
    assert_eq!(agent.active_behaviour(), Some("make-way"));
}

#[test]
fn a_close_call_with_a_wall_the_map_holds_is_no_jam() {
    let scene = behaviours::testkit::Scene::new(7)
        .distances([0.2, 2.0, 2.0, 2.0])
        .build();
    let p = scene.percept();
    let mut m = scene.memory();
    assert!(
        !known_wall_ahead(&m, &p),
        "nothing mapped there: maybe a team-mate"
    );
    let cell = m.map.cell_of(0.5 + 0.2 + 0.5 * m.map.cell_size(), 0.0);
    m.map.add(cell, 12);
    assert!(known_wall_ahead(&m, &p));
}

#[test]
fn what_the_ir_sees_before_start_stays_out_of_the_map() {
    let obstacle_cells = |agent: &Agent| {
        let slots = agent.memory().map.evidence_slots();
        slots.iter().filter(|&&e| e > 0).count()
    };
    let mut agent = Agent::new(AgentConfig::default(), &Parameters::default());
    let mut cache = SensorCache::new();
    // A wall half a unit ahead of the front sensor.
    let mut before = running(0);
    before.ir = [Some(2.0), Some(0.0), Some(0.0), Some(0.0)];
    before.buttons = Some(Buttons::default());
    agent.decide(cache_with(&mut cache, &before), Freshness::NewCycle);
    assert_eq!(obstacle_cells(&agent), 0);
    let mut start = before.clone();
    start.buttons = Some(Buttons {
        start: true,
        stop: false,
    });
    agent.decide(cache_with(&mut cache, &start), Freshness::SameCycle);
    assert!(obstacle_cells(&agent) > 0);
}

#[test]
fn stands_still_before_start_then_drives_and_dead_reckons() {
    let params = Parameters::default();
    // Robot 1, on no target at its start: no home area to look for first.
    let config = AgentConfig {
        id: Some(1),
        ..AgentConfig::default()
    };
    let mut agent = Agent::new(config, &params);
    assert_eq!(agent.ir_angles, [0.0, 60.0, -60.0, 180.0]);
    let mut cache = SensorCache::new();
    let mut before = running(0);
    before.buttons = Some(Buttons::default());
    let a = agent.decide(cache_with(&mut cache, &before), Freshness::NewCycle);
    assert_eq!((a.left_motor, a.right_motor), (Some(0.0), Some(0.0)));
    assert_eq!(agent.active_behaviour(), None);
    // Free space, the beacon ahead: the planner drives straight for it.
    let a = agent.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    assert_eq!(agent.active_behaviour(), Some("plan"));
    let inputs = (a.left_motor.unwrap_or(0.0), a.right_motor.unwrap_or(0.0));
    assert!(inputs.0 > 0.0 && inputs.1 > 0.0);
    agent.decide(cache_with(&mut cache, &running(2)), Freshness::NewCycle);
    let v = (inputs.0 + inputs.1) / 4.0;
    assert!(
        (agent.memory().pose.x - v * 1.0).abs() < 0.02,
        "moved about v"
    );
    assert!(agent.memory().pose.x > 0.0);
    let plan = agent
        .behaviour_cycles()
        .into_iter()
        .find(|(n, _)| *n == "plan");
    assert_eq!(plan, Some(("plan", 2)));
}

#[test]
fn the_ground_covered_spans_the_start_and_every_pose_since() {
    let mut agent = Agent::new(AgentConfig::default(), &Parameters::default());
    let mut cache = SensorCache::new();
    for t in 0..=20 {
        agent.decide(cache_with(&mut cache, &running(t)), Freshness::NewCycle);
    }
    let m = agent.memory();
    let covered = m.covered.expect("the start counts");
    assert_eq!(covered.min_x, 0.0);
    assert!(covered.min_y <= 0.0 && covered.max_y >= 0.0);
    assert!(m.pose.x > 1.0, "drove ahead");
    assert_eq!(covered.max_x, m.pose.x);
    assert!((covered.min_y..=covered.max_y).contains(&m.pose.y));
    // Without a compass the frame's axes are unknown: no box.
    let mut blind = Agent::new(AgentConfig::default(), &Parameters::default());
    let mut cache = SensorCache::new();
    for t in 0..=5 {
        let mut m = running(t);
        m.compass = None;
        blind.decide(cache_with(&mut cache, &m), Freshness::NewCycle);
    }
    assert_eq!(blind.memory().covered, None);
}

fn cache_with<'a>(cache: &'a mut SensorCache, m: &Measures) -> &'a SensorCache {
    cache.update(m);
    cache
}

#[test]
fn robot_one_says_what_lies_under_its_start_and_the_others_settle_the_home_area_by_it() {
    use crate::agent::memory::Errand;
    use crate::agent::mission::Home;
    use crate::protocol::HeardMessage;
    let params = Parameters::default();
    let with_id = |id| AgentConfig {
        id: Some(id),
        ..AgentConfig::default()
    };
    // Robot 1 on no target: it says so, and needs no search itself.
    let mut one = Agent::new(with_id(1), &params);
    let mut cache = SensorCache::new();
    let a = one.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    assert_eq!(
        a.say.as_deref(),
        Some(words::encode(words::TeamTag::default(), Word::Start(None)).as_str())
    );
    assert_eq!(one.memory().mission.home(), Home::Absent);
    assert_eq!(one.memory().errand, Errand::Beacon(0));
    // Robot 3, not told: it searches round its start; told by robot 1, it goes for the beacon.
    let mut three = Agent::new(with_id(3), &params);
    let mut cache = SensorCache::new();
    let a = three.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    assert_eq!(
        a.say, None,
        "only robot 1, or a robot on a home area, tells"
    );
    assert_eq!(three.memory().errand, Errand::SearchHome);
    let mut told = running(2);
    told.messages = vec![HeardMessage {
        from: 1,
        text: words::encode(words::TeamTag::default(), Word::Start(None)),
    }];
    three.decide(cache_with(&mut cache, &told), Freshness::NewCycle);
    assert_eq!(three.memory().mission.home(), Home::Absent);
    assert_eq!(three.memory().errand, Errand::Beacon(0));
    // Told of a home area by robot 1: it searches for it before setting out, without a budget
    // ending in "none".
    let mut four = Agent::new(with_id(4), &params);
    let mut cache = SensorCache::new();
    let mut told = running(1);
    told.messages = vec![HeardMessage {
        from: 1,
        text: words::encode(words::TeamTag::default(), Word::Start(Some(1))),
    }];
    four.decide(cache_with(&mut cache, &told), Freshness::NewCycle);
    assert_eq!(four.memory().mission.home(), Home::Present(1));
    assert_eq!(four.memory().errand, Errand::SearchHome);
    // Words from another team (or garbage) change nothing.
    let mut five = Agent::new(with_id(5), &params);
    let mut cache = SensorCache::new();
    let mut noise = running(1);
    let stranger = words::encode(words::TeamTag::of("rivals"), Word::Start(Some(1)));
    noise.messages = [
        "ciberrato:start:",
        "start:-",
        "cr1:1a2b:start:9999",
        "]]>",
        &stranger,
    ]
    .iter()
    .map(|text| HeardMessage {
        from: 1,
        text: (*text).into(),
    })
    .collect();
    five.decide(cache_with(&mut cache, &noise), Freshness::NewCycle);
    assert_eq!(five.memory().mission.home(), Home::Unknown);
    assert_eq!(five.words_ignored(), 5, "counted, not acted on");
}

#[test]
fn same_cycle_and_stale_change_nothing_and_repeat_the_actions() {
    let params = Parameters::default();
    let mut agent = Agent::new(AgentConfig::default(), &params);
    let mut cache = SensorCache::new();
    for t in 1..=5 {
        agent.decide(cache_with(&mut cache, &running(t)), Freshness::NewCycle);
    }
    let last = agent.decide(cache_with(&mut cache, &running(6)), Freshness::NewCycle);
    let memory = agent.memory().clone();
    let counts = agent.behaviour_cycles();
    for _ in 0..3 {
        let f = cache.update(&running(6));
        assert_eq!(f, Freshness::SameCycle);
        assert_eq!(agent.decide(&cache, f), last);
        let f = cache.update(&running(4));
        assert_eq!(f, Freshness::Stale);
        assert_eq!(agent.decide(&cache, f), last);
    }
    assert_eq!(agent.memory(), &memory);
    assert_eq!(agent.behaviour_cycles(), counts);
    // The next real cycle carries on as if the duplicates never came.
    let mut twin = Agent::new(AgentConfig::default(), &params);
    let mut twin_cache = SensorCache::new();
    for t in 1..=7 {
        twin.decide(
            cache_with(&mut twin_cache, &running(t)),
            Freshness::NewCycle,
        );
    }
    agent.decide(cache_with(&mut cache, &running(7)), Freshness::NewCycle);
    assert_eq!(agent.memory(), twin.memory());
}

#[test]
fn after_the_end_it_sends_motors_zero() {
    let params = Parameters::default();
    let mut agent = Agent::new(AgentConfig::default(), &params);
    let mut cache = SensorCache::new();
    agent.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    let mut end = running(1800);
    end.buttons = Some(Buttons::default());
    let a = agent.decide(cache_with(&mut cache, &end), Freshness::NewCycle);
    assert_eq!((a.left_motor, a.right_motor), (Some(0.0), Some(0.0)));
    assert_eq!(agent.active_behaviour(), None);
}

#[test]
fn sees_the_beacon_goes_for_it_and_finishes_on_the_target() {
    let params = Parameters {
        beacon_sensor: true,
        ..Parameters::default()
    };
    // Robot 1: the ground at its start shows whether there is a home area.
    let mut config = AgentConfig {
        id: Some(1),
        ..AgentConfig::default()
    };
    // Backing out, not driving home (driving home: `closed_loop_team_of_three_shares_a_small_target`
    // in `tests/agent/closed_loop.rs`).
    config.tuning.finish.return_home = false;
    let mut agent = Agent::new(config, &params);
    let mut cache = SensorCache::new();
    let mut m = running(1);
    m.beacons = vec![BeaconMeasure {
        id: 0,
        reading: BeaconReading::Visible(10.0),
    }];
    let a = agent.decide(cache_with(&mut cache, &m), Freshness::NewCycle);
    assert_eq!(agent.active_behaviour(), Some("plan"));
    assert!(a.right_motor > a.left_motor, "turns left towards it: {a:?}");
    let mut on = m.clone();
    on.time = 2;
    on.ground = Some(0);
    let a = agent.decide(cache_with(&mut cache, &on), Freshness::NewCycle);
    assert_eq!(agent.active_behaviour(), Some("finish"));
    assert_eq!(agent.reached_beacon(), None, "not before the visit shows");
    assert_eq!((a.visiting_led, a.end_led), (Some(true), Some(false)));
    // Brake: inputs cancel the lagged outputs of the inputs sent at cycle 1.
    let (out_l, out_r) = agent.memory().wheel_outputs;
    assert_eq!((a.left_motor, a.right_motor), (Some(-out_l), Some(-out_r)));
    assert!(out_l > 0.0, "{out_l} {out_r}");
    let mut echo = on.clone();
    echo.time = 3;
    echo.leds = Some(Leds {
        visiting: true,
        ..Leds::default()
    });
    // The visit echoed: ReturningLed (still on the target), then backing out once it echoes.
    let a = agent.decide(cache_with(&mut cache, &echo), Freshness::NewCycle);
    assert_eq!(agent.reached_beacon(), Some(3));
    assert_eq!(agent.visited_mask(), "1");
    assert_eq!((a.returning_led, a.end_led), (Some(true), Some(false)));
    let mut returning = echo.clone();
    returning.time = 4;
    returning.leds = Some(Leds {
        returning: true,
        ..Leds::default()
    });
    let a = agent.decide(cache_with(&mut cache, &returning), Freshness::NewCycle);
    assert!(
        a.left_motor < Some(0.0) && a.right_motor < Some(0.0),
        "{a:?}"
    );
    // Echoed: the attribute is left out (the LED stays on); received again on a target it
    // would restart the return.
    assert_eq!(a.returning_led, None);
    let mut bytes = Vec::new();
    crate::protocol::encode::encode_actions(&a, &mut bytes);
    assert!(!String::from_utf8_lossy(&bytes).contains("ReturningLed"));
    // Off the target from cycle 5: EndLed `finish.vacate_clear_cycles` later, not before.
    let clear = AgentConfig::default().tuning.finish.vacate_clear_cycles;
    let mut off = returning.clone();
    off.ground = Some(-1);
    for time in 5..5 + clear {
        off.time = time;
        let a = agent.decide(cache_with(&mut cache, &off), Freshness::NewCycle);
        assert_eq!(a.end_led, Some(false), "{time}");
    }
    off.time = 5 + clear;
    let a = agent.decide(cache_with(&mut cache, &off), Freshness::NewCycle);
    assert_eq!(a.end_led, Some(true));
    assert!(agent.finished());
}

#[test]
fn requests_stay_within_the_limit_and_rotate_the_rest() {
    let params = Parameters {
        obstacle_requestable: true,
        ground_requestable: true,
        compass_requestable: true,
        n_requests_per_cycle: 4,
        ..Parameters::default()
    };
    let mut agent = Agent::new(AgentConfig::default(), &params);
    let mut cache = SensorCache::new();
    let a = agent.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    assert_eq!(
        a.sensor_requests,
        vec![
            SensorId::Ir(0),
            SensorId::Ground,
            SensorId::Ir(1),
            SensorId::Compass
        ]
    );
    let a = agent.decide(cache_with(&mut cache, &running(2)), Freshness::NewCycle);
    assert_eq!(a.sensor_requests.last(), Some(&SensorId::Ir(3)));
    assert_eq!(a.sensor_requests.len(), 4);
    let plain = Agent::new(AgentConfig::default(), &Parameters::default()).sensor_requests(1);
    assert!(plain.is_empty(), "nothing requestable: no requests");
}

#[test]
fn deterministic_from_the_seed() {
    // Only Wander draws random numbers.
    let run = |seed| {
        let config = AgentConfig {
            seed,
            behaviours: vec![BehaviourKind::Avoid, BehaviourKind::Wander],
            ..AgentConfig::default()
        };
        let mut agent = Agent::new(config, &Parameters::default());
        let mut cache = SensorCache::new();
        (1..=50)
            .map(|t| agent.decide(cache_with(&mut cache, &running(t)), Freshness::NewCycle))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(11), run(11));
    assert_ne!(run(11), run(12));
}

#[test]
fn hearing_a_finished_robot_is_remembered_and_collisions_refuse_translation() {
    let params = Parameters::default();
    let mut agent = Agent::new(AgentConfig::default(), &params);
    let mut cache = SensorCache::new();
    agent.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    let mut m = running(2);
    m.messages.push(crate::protocol::HeardMessage {
        from: 3,
        text: words::encode(words::TeamTag::default(), Word::Finished),
    });
    agent.decide(cache_with(&mut cache, &m), Freshness::NewCycle);
    assert_eq!(agent.memory().finished_heard_at, Some(2));
    assert!(agent.memory().finished_robot_nearby());
    // A collision at 3: the translation of step 3 is refused, the heading change kept.
    let before = agent.memory().pose;
    let mut hit = running(3);
    hit.collision = Some(true);
    agent.decide(cache_with(&mut cache, &hit), Freshness::NewCycle);
    let after = agent.memory().pose;
    assert!((after.x - before.x).abs() < 1e-12 && (after.y - before.y).abs() < 1e-12);
    assert!(before.x > 0.0, "it had moved before");
}

/// The reference sends Start="On" in a Measures that repeats Time 0: the cache calls it the
/// same cycle, but the buttons changed, so the agent moves at once instead of a cycle late.
#[test]
fn start_in_a_repeated_time_zero_is_acted_on() {
    let params = Parameters::default();
    let mut agent = Agent::new(AgentConfig::default(), &params);
    let mut cache = SensorCache::new();
    let mut before = running(0);
    before.buttons = Some(Buttons::default());
    let f = cache.update(&before);
    assert_eq!(f, Freshness::NewCycle);
    let idle = agent.decide(&cache, f);
    assert_eq!((idle.left_motor, idle.right_motor), (Some(0.0), Some(0.0)));
    let f = cache.update(&running(0));
    assert_eq!(f, Freshness::SameCycle);
    let go = agent.decide(&cache, f);
    assert!(go.left_motor.unwrap_or(0.0) > 0.0 && go.right_motor.unwrap_or(0.0) > 0.0);
    // The same Measures again is a true repeat.
    let f = cache.update(&running(0));
    assert_eq!(agent.decide(&cache, f), go);
}

#[test]
fn without_plan_nobody_drives_home_so_it_backs_out_instead() {
    let params = Parameters::default();
    let with_plan = Agent::new(AgentConfig::default(), &params);
    assert!(with_plan.memory().tuning.finish.return_home);
    let config = AgentConfig {
        behaviours: vec![BehaviourKind::Finish, BehaviourKind::Wander],
        ..AgentConfig::default()
    };
    let without = Agent::new(config, &params);
    assert!(!without.memory().tuning.finish.return_home);
    assert!(without.memory().tuning.finish.vacate_target);
}
