//! Tests of the whole agent on synthetic Measures.
use super::*;
use crate::protocol::{BeaconMeasure, BeaconReading, Buttons, Measures};

fn running(time: u32) -> Measures {
    Measures {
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
         follow-wall, wander, wall-bug, escape-loop, give-way"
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
fn stands_still_before_start_then_drives_and_dead_reckons() {
    let params = Parameters::default();
    let mut agent = Agent::new(AgentConfig::default(), &params);
    assert_eq!(agent.ir_angles_deg(), [0.0, 60.0, -60.0, 180.0]);
    let mut cache = SensorCache::new();
    let mut before = running(0);
    before.buttons = Some(Buttons::default());
    let a = agent.decide(cache_with(&mut cache, &before), Freshness::NewCycle);
    assert_eq!((a.left_motor, a.right_motor), (Some(0.0), Some(0.0)));
    assert_eq!(agent.active_behaviour(), None);
    // Free space, nothing known: Wander drives.
    let a = agent.decide(cache_with(&mut cache, &running(1)), Freshness::NewCycle);
    assert_eq!(agent.active_behaviour(), Some("wander"));
    let inputs = (a.left_motor.unwrap_or(0.0), a.right_motor.unwrap_or(0.0));
    assert!(inputs.0 > 0.0 && inputs.1 > 0.0);
    agent.decide(cache_with(&mut cache, &running(2)), Freshness::NewCycle);
    let v = (inputs.0 + inputs.1) / 4.0;
    assert!(
        (agent.memory().pose.x - v * 1.0).abs() < 0.02,
        "moved about v"
    );
    assert!(agent.memory().pose.x > 0.0);
    let wander = agent
        .behaviour_cycles()
        .into_iter()
        .find(|(n, _)| *n == "wander");
    assert_eq!(wander, Some(("wander", 2)));
}

fn cache_with<'a>(cache: &'a mut SensorCache, m: &Measures) -> &'a SensorCache {
    cache.update(m);
    cache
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
    let mut config = AgentConfig::default();
    config.tuning.park_deep = false;
    let mut agent = Agent::new(config, &params);
    let mut cache = SensorCache::new();
    let mut m = running(1);
    m.beacons.push(BeaconMeasure {
        id: 0,
        reading: BeaconReading::Visible(10.0),
    });
    let a = agent.decide(cache_with(&mut cache, &m), Freshness::NewCycle);
    assert_eq!(agent.active_behaviour(), Some("beacon"));
    assert!(a.right_motor > a.left_motor, "turns left towards it");
    let mut on = m.clone();
    on.time = 2;
    on.ground = Some(0);
    let a = agent.decide(cache_with(&mut cache, &on), Freshness::NewCycle);
    assert_eq!(agent.active_behaviour(), Some("finish"));
    assert_eq!(agent.reached_target(), Some(2));
    assert_eq!((a.visiting_led, a.end_led), (Some(true), Some(false)));
    // Brake: inputs cancel the lagged outputs of the inputs sent at cycle 1.
    let (out_l, out_r) = agent.memory().wheel_outputs;
    assert_eq!((a.left_motor, a.right_motor), (Some(-out_l), Some(-out_r)));
    assert!(out_l > 0.0);
    let mut echo = on.clone();
    echo.time = 3;
    echo.leds = Some(Leds {
        visiting: true,
        ..Leds::default()
    });
    let a = agent.decide(cache_with(&mut cache, &echo), Freshness::NewCycle);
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
    let run = |seed| {
        let config = AgentConfig {
            seed,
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

mod world;

/// Run an agent in `world` for up to `cycles`; returns the world afterwards.
fn run_closed_loop(mut world: world::World, config: AgentConfig, cycles: u32) -> world::World {
    let params = world::World::params();
    let mut agent = Agent::new(config, &params);
    let mut cache = SensorCache::new();
    for _ in 0..cycles {
        let m = world.measures();
        let freshness = cache.update(&m);
        let actions = agent.decide(&cache, freshness);
        world.apply(&actions);
        if world.robot().finished_at.is_some() {
            break;
        }
        world.step();
    }
    world
}

#[test]
fn closed_loop_open_field_reaches_visits_and_finishes() {
    for seed in 0..4 {
        let world = world::World::new(20.0, 20.0, (3.0, 3.0, 1.5), (15.0, 12.0));
        let config = AgentConfig {
            seed,
            ..AgentConfig::default()
        };
        let w = run_closed_loop(world, config, 600);
        let visited = w.robot().visited_at.expect("visited");
        let finished = w.robot().finished_at.expect("finished");
        assert!(visited < finished, "visit before end");
        assert!(finished < 250, "seed {seed}: finished at {finished}");
        assert!(
            (w.robot().x - 15.0).hypot(w.robot().y - 12.0) <= 0.5,
            "parked on the target"
        );
        assert_eq!(w.robot().collisions, 0);
    }
}

#[test]
fn closed_loop_long_wall_between_robot_and_visible_beacon() {
    let mut results = Vec::new();
    for seed in 0..4 {
        let mut world = world::World::new(20.0, 20.0, (3.0, 10.0, 0.0), (15.0, 10.0));
        world.walls.push(((9.0, 2.5), (9.0, 17.5)));
        let config = AgentConfig {
            seed,
            ..AgentConfig::default()
        };
        let w = run_closed_loop(world, config, 3000);
        results.push((w.robot().finished_at, w.robot().collisions));
        eprintln!(
            "seed {seed}: finished {:?} collisions {}",
            w.robot().finished_at,
            w.robot().collisions
        );
    }
    assert!(
        results.iter().all(|(f, _)| f.is_some()),
        "all finish: {results:?}"
    );
}

#[test]
fn closed_loop_hidden_beacon_behind_a_wall_is_found() {
    let mut results = Vec::new();
    for seed in 0..4 {
        let mut world = world::World::new(20.0, 20.0, (3.0, 10.0, 0.0), (15.0, 10.0));
        world.walls.push(((9.0, 2.5), (9.0, 17.5)));
        world.walls_hide_beacon = true;
        let config = AgentConfig {
            seed,
            ..AgentConfig::default()
        };
        let w = run_closed_loop(world, config, 3000);
        results.push((w.robot().finished_at, w.robot().collisions));
        eprintln!(
            "seed {seed}: finished {:?} collisions {}",
            w.robot().finished_at,
            w.robot().collisions
        );
    }
    assert!(
        results.iter().all(|(f, _)| f.is_some()),
        "all finish: {results:?}"
    );
}

fn finish_times(
    make: impl Fn(u64) -> world::World,
    params: Parameters,
    cycles: u32,
) -> Vec<Option<u32>> {
    finish_times_over(0..4, make, params, cycles)
}

fn finish_times_over(
    seeds: std::ops::Range<u64>,
    make: impl Fn(u64) -> world::World,
    params: Parameters,
    cycles: u32,
) -> Vec<Option<u32>> {
    seeds
        .map(|seed| {
            let world = make(seed);
            let config = AgentConfig {
                seed,
                ..AgentConfig::default()
            };
            let mut agent = Agent::new(config, &params);
            let mut cache = SensorCache::new();
            let mut w = world;
            for _ in 0..cycles {
                let m = w.measures();
                let freshness = cache.update(&m);
                let actions = agent.decide(&cache, freshness);
                w.apply(&actions);
                if w.robot().finished_at.is_some() {
                    break;
                }
                w.step();
            }
            w.robot().finished_at
        })
        .collect()
}

fn square(w: &mut world::World, x0: f64, y0: f64, x1: f64, y1: f64) {
    w.walls.extend([
        ((x0, y0), (x1, y0)),
        ((x1, y0), (x1, y1)),
        ((x1, y1), (x0, y1)),
        ((x0, y1), (x0, y0)),
    ]);
}

#[test]
fn closed_loop_start_box_opening_away_from_the_beacon() {
    let times = finish_times(
        |_| {
            let mut w = world::World::new(20.0, 20.0, (5.0, 10.0, 0.0), (16.0, 10.0));
            w.walls.extend([
                ((3.0, 8.0), (7.0, 8.0)),
                ((7.0, 8.0), (7.0, 12.0)),
                ((7.0, 12.0), (3.0, 12.0)),
            ]);
            w
        },
        world::World::params(),
        1800,
    );
    assert!(times.iter().all(Option::is_some), "{times:?}");
}

#[test]
fn closed_loop_pillar_between_robot_and_beacon() {
    let times = finish_times(
        |_| {
            let mut w = world::World::new(20.0, 20.0, (3.0, 10.0, 0.0), (16.0, 10.0));
            square(&mut w, 9.0, 9.0, 11.0, 11.0);
            w
        },
        world::World::params(),
        1800,
    );
    assert!(times.iter().all(Option::is_some), "{times:?}");
}

/// Blind search (beacon sensor off, the reference default) is a random walk along walls and
/// through the open: measured as a success rate over 16 seeds, noiseless and with noise.
#[test]
fn closed_loop_without_beacon_sensor_explores_until_the_ground_shows_the_target() {
    let room = |seed: u64, noisy: bool| {
        let mut w = world::World::new(12.0, 12.0, (2.0, 2.0, 0.3), (8.0, 8.0));
        if noisy {
            w = w.with_noise(seed);
        }
        w.target_radius = 1.5;
        w.beacon_sensor = false;
        w
    };
    let blind = |params: Parameters| Parameters {
        beacon_sensor: false,
        ..params
    };
    let clean = finish_times_over(
        0..16,
        |s| room(s, false),
        blind(world::World::params()),
        1800,
    );
    let noisy = finish_times_over(
        0..16,
        |s| room(s, true),
        blind(world::World::noisy_params()),
        1800,
    );
    let found = |t: &[Option<u32>]| t.iter().filter(|t| t.is_some()).count();
    eprintln!(
        "blind: clean {}/16 {clean:?}, noisy {}/16 {noisy:?}",
        found(&clean),
        found(&noisy)
    );
    assert!(found(&clean) >= 10, "{clean:?}");
    assert!(found(&noisy) >= 9, "{noisy:?}");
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
        text: FINISHED_MESSAGE.into(),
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

#[test]
fn closed_loop_with_reference_noise_still_gets_round_walls() {
    let long_wall = finish_times(
        |seed| {
            let mut w =
                world::World::new(20.0, 20.0, (3.0, 10.0, 0.0), (15.0, 10.0)).with_noise(seed);
            w.walls.push(((9.0, 2.5), (9.0, 17.5)));
            w
        },
        world::World::noisy_params(),
        1800,
    );
    let box_start = finish_times(
        |seed| {
            let mut w =
                world::World::new(20.0, 20.0, (5.0, 10.0, 0.0), (16.0, 10.0)).with_noise(seed);
            w.walls.extend([
                ((3.0, 8.0), (7.0, 8.0)),
                ((7.0, 8.0), (7.0, 12.0)),
                ((7.0, 12.0), (3.0, 12.0)),
            ]);
            w
        },
        world::World::noisy_params(),
        1800,
    );
    let hidden = finish_times(
        |seed| {
            let mut w =
                world::World::new(20.0, 20.0, (3.0, 10.0, 0.0), (15.0, 10.0)).with_noise(seed);
            w.walls.push(((9.0, 2.5), (9.0, 17.5)));
            w.walls_hide_beacon = true;
            w
        },
        world::World::noisy_params(),
        1800,
    );
    eprintln!("long wall {long_wall:?} box {box_start:?} hidden {hidden:?}");
    let within =
        |times: &[Option<u32>], limit: u32| times.iter().all(|t| t.is_some_and(|t| t < limit));
    assert!(within(&long_wall, 400));
    assert!(within(&box_start, 400));
    assert!(within(&hidden, 900));
}

#[test]
fn closed_loop_with_reference_noise_pillar() {
    let pillar = finish_times(
        |seed| {
            let mut w =
                world::World::new(20.0, 20.0, (3.0, 10.0, 0.0), (16.0, 10.0)).with_noise(seed);
            square(&mut w, 9.0, 9.0, 11.0, 11.0);
            w
        },
        world::World::noisy_params(),
        1800,
    );
    assert!(
        pillar.iter().all(|t| t.is_some_and(|t| t < 400)),
        "{pillar:?}"
    );
}

/// Run several agents in one world; returns it afterwards.
fn run_team(
    mut world: world::World,
    params: &Parameters,
    tuning: Tuning,
    cycles: u32,
) -> world::World {
    let n = world.bodies.len();
    let mut agents: Vec<Agent> = (0..n as u64)
        .map(|seed| {
            let config = AgentConfig {
                seed,
                tuning: tuning.clone(),
                ..AgentConfig::default()
            };
            Agent::new(config, params)
        })
        .collect();
    let mut caches = vec![SensorCache::new(); n];
    for _ in 0..cycles {
        for (i, (agent, cache)) in agents.iter_mut().zip(&mut caches).enumerate() {
            let m = world.measures_of(i);
            let freshness = cache.update(&m);
            let actions = agent.decide(cache, freshness);
            world.apply_to(i, &actions);
        }
        if world.bodies.iter().all(|b| b.finished_at.is_some()) {
            break;
        }
        world.step();
    }
    world
}

#[test]
fn closed_loop_two_robots_share_a_small_target() {
    let make = || {
        let mut w = world::World::new(20.0, 20.0, (3.0, 9.0, 0.0), (15.0, 10.0));
        w.add_robot((3.0, 11.0, 0.0));
        w.target_radius = 1.5;
        w
    };
    let params = world::World::params();
    let deep = run_team(make(), &params, Tuning::default(), 1800);
    let shallow = run_team(
        make(),
        &params,
        Tuning {
            park_deep: false,
            ..Tuning::default()
        },
        1800,
    );
    let summary = |w: &world::World| {
        w.bodies
            .iter()
            .map(|b| (b.finished_at, b.visited_at, b.collisions))
            .collect::<Vec<_>>()
    };
    eprintln!("deep {:?} shallow {:?}", summary(&deep), summary(&shallow));
    assert!(
        deep.bodies
            .iter()
            .all(|b| b.finished_at.is_some() && b.visited_at.is_some())
    );
}

#[test]
fn closed_loop_second_robot_in_line_gets_onto_the_target_too() {
    let params = world::World::params();
    for radius in [1.5, 2.0] {
        let mut w = world::World::new(20.0, 20.0, (6.0, 10.0, 0.0), (15.0, 10.0));
        w.add_robot((3.0, 10.0, 0.0));
        w.target_radius = radius;
        let w = run_team(w, &params, Tuning::default(), 1800);
        for b in &w.bodies {
            assert!(
                b.visited_at.is_some() && b.finished_at.is_some(),
                "radius {radius}"
            );
            assert_eq!(b.collisions, 0);
        }
    }
}

/// Five robots, one target: how many fit depends on its radius (the disc must be fully inside).
/// Measured with both parking strategies; parking at the far edge (`park_deep`) did not help
/// (r 1.5: 2/5 against 3/5), so it is off by default.
#[test]
fn closed_loop_team_of_five_on_a_target() {
    let params = world::World::params();
    let finished_on_target = |radius: f64, park_deep: bool| {
        let mut w = world::World::new(20.0, 20.0, (3.0, 6.0, 0.0), (15.0, 10.0));
        for k in 1..5 {
            w.add_robot((3.0, 6.0 + 2.0 * f64::from(k), 0.0));
        }
        w.target_radius = radius;
        let tuning = Tuning {
            park_deep,
            ..Tuning::default()
        };
        let w = run_team(w, &params, tuning, 1800);
        w.bodies
            .iter()
            .filter(|b| b.finished_at.is_some() && b.visited_at.is_some())
            .count()
    };
    assert_eq!(finished_on_target(2.0, false), 5);
    assert_eq!(finished_on_target(2.25, false), 5);
    assert_eq!(finished_on_target(1.5, false), 3);
    assert_eq!(finished_on_target(1.5, true), 2);
}

/// Driving straight across the target (Finish over a straight-only Wander) with the ground sensor
/// 0–14 cycles late: it goes back to where the late reading was taken and visits there.
#[test]
fn closed_loop_ground_latency_backs_onto_the_target() {
    for latency in [0usize, 6, 14] {
        let mut w = world::World::new(20.0, 20.0, (12.0, 10.0, 0.0), (15.0, 10.0));
        w.beacon_sensor = false;
        w.ground_latency = latency;
        let params = Parameters {
            ground_latency: latency as u32,
            beacon_sensor: false,
            ..world::World::params()
        };
        let config = AgentConfig {
            behaviours: vec![BehaviourKind::Finish, BehaviourKind::Wander],
            seed: 0,
            tuning: Tuning {
                wander_straight_fraction: 1.0,
                ..Tuning::default()
            },
        };
        let mut agent = Agent::new(config, &params);
        let mut cache = SensorCache::new();
        for _ in 0..200 {
            let m = w.measures();
            let freshness = cache.update(&m);
            let actions = agent.decide(&cache, freshness);
            w.apply(&actions);
            if w.robot().finished_at.is_some() {
                break;
            }
            w.step();
        }
        let b = w.robot();
        assert!(
            b.visited_at.is_some() && b.finished_at.is_some(),
            "latency {latency}"
        );
        assert!(w.on_target(0), "latency {latency}: parked on the target");
    }
}
