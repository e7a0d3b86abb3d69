//! The competition's whole mission (spec §7.1) in closed loop on the embedded simulator: every
//! target visited with VisitingLed, one intent per step, ReturningLed only once every target is
//! visited, home, EndLed; and what the simulator scored for it.

use ciberrato::agent::{AgentConfig, Tuning};
use ciberrato::protocol::{Grid, Lab, Parameters};
use ciberrato::sim::SimConfig;
use ciberrato::tools::episode::{Episode, EpisodeResult, run_episode_observed};
use ciberrato::tools::labgen::{LabGenConfig, generate, lab_seed};

use crate::support::sim::home_area_lab;

/// A generated lab with three beacons, target k at beacon k.
fn three_beacon_lab() -> (Lab, Grid) {
    let config = LabGenConfig {
        beacon_targets: 2..=4,
        ..LabGenConfig::default()
    };
    generate(7_721_212_289_817_167_897, &config).expect("lab")
}

/// A generated lab of the default kind: one beacon, one target.
fn one_target_lab() -> (Lab, Grid) {
    generate(6_900_380_309_316_060_429, &LabGenConfig::default()).expect("lab")
}

/// Run `positions` together to SimTime 1800 (default noise, beacon sensor on), checking every
/// answer as it goes: never VisitingLed and ReturningLed switched on in one step, ReturningLed
/// switched on only while the simulator has every target visited.
fn run(lab: &(Lab, Grid), positions: Vec<u32>, seed: u64) -> EpisodeResult {
    run_tuned(lab, positions, seed, Tuning::default())
}

/// [`run`] with the agents' tuning.
fn run_tuned(lab: &(Lab, Grid), positions: Vec<u32>, seed: u64, tuning: Tuning) -> EpisodeResult {
    let episode = Episode {
        sim: SimConfig {
            lab: lab.0.clone(),
            grid: lab.1.clone(),
            params: Parameters {
                beacon_sensor: true,
                ..Parameters::default()
            },
            seed,
            scoring: 0,
        },
        positions,
        agent: AgentConfig {
            seed,
            tuning,
            ..AgentConfig::default()
        },
        record_trajectories: false,
        stop_when_all_reached: false,
    };
    let mut leds: std::collections::HashMap<u32, (bool, bool)> = Default::default();
    let result = run_episode_observed(&episode, &mut |answer| {
        let (visiting, returning) = leds.entry(answer.pos).or_default();
        let visiting_on = answer.actions.visiting_led == Some(true) && !*visiting;
        let returning_on = answer.actions.returning_led == Some(true) && !*returning;
        assert!(
            !(visiting_on && returning_on),
            "robot {} at {}: two intents in one step",
            answer.pos,
            answer.time
        );
        if returning_on {
            assert!(
                answer.visited_mask.bytes().all(|b| b == b'1'),
                "robot {} at {}: ReturningLed with VisitedMask {}",
                answer.pos,
                answer.time,
                answer.visited_mask
            );
        }
        if let Some(on) = answer.actions.visiting_led {
            *visiting = on;
        }
        if let Some(on) = answer.actions.returning_led {
            *returning = on;
        }
    })
    .expect("episode");
    for robot in &result.robots {
        assert!(!robot.refused, "robot {} refused", robot.pos);
    }
    result
}

/// The robot did the whole mission as the simulator scored it, and its score is what a perfect
/// run gets: 0 plus its collision penalties plus the few points of the return term.
fn assert_mission(result: &EpisodeResult, mask: &str) {
    for robot in &result.robots {
        let who = format!("robot {}: {robot:?}", robot.pos);
        assert_eq!(robot.visited_mask, mask, "{who}");
        assert!(robot.returned, "{who}");
        assert!(robot.home_distance <= 0.5, "{who}");
        assert!(robot.finished && robot.mission_complete, "{who}");
        let penalties = 2 * i64::from(robot.collisions);
        assert!(
            (penalties..=penalties + 3).contains(&robot.score),
            "{who}: score {} with {} collisions",
            robot.score,
            robot.collisions
        );
    }
}

#[test]
fn robot_one_starts_in_the_home_area_visits_it_then_the_beacon_and_comes_home() {
    let result = run(&home_area_lab(), vec![1], 11);
    assert_mission(&result, "11");
}

#[test]
fn a_lone_robot_outside_the_home_area_finds_it_round_its_start() {
    for pos in [2, 4] {
        let result = run(&home_area_lab(), vec![pos], 11);
        assert_mission(&result, "11");
    }
}

#[test]
fn a_team_hears_of_the_home_area_from_robot_one_and_every_robot_completes() {
    let result = run(&home_area_lab(), (1..=5).collect(), 3);
    assert_mission(&result, "11");
}

#[test]
fn a_lab_of_three_beacons_has_every_target_visited_before_the_return() {
    let result = run(&three_beacon_lab(), vec![1], 5);
    assert_mission(&result, "111");
}

#[test]
fn a_one_target_lab_still_ends_with_the_return_home() {
    for pos in [1, 3] {
        let result = run(&one_target_lab(), vec![pos], 9);
        assert_mission(&result, "1");
    }
}

/// `labgen --home-area --seed 1001`'s lab 75: the way from the beacon's target back to start 3
/// is long and known, and the short ways through what the robot has not seen are walled off.
fn long_way_home_lab() -> (Lab, Grid) {
    let config = LabGenConfig {
        home_area_probability: 1.0,
        ..LabGenConfig::default()
    };
    generate(13_247_537_272_819_813_622, &config).expect("lab")
}

#[test]
fn the_way_home_keeps_to_ground_the_robot_has_seen() {
    for seed in [1, 4, 5] {
        let result = run(&long_way_home_lab(), vec![3], seed);
        assert_mission(&result, "11");
    }
    // Planning through the unknown as if it were free, the robot tries one short way after
    // another until its time runs out.
    let mut optimistic = Tuning::default();
    optimistic.plan.home_unknown_weight = 1.0;
    let away = [1, 4, 5]
        .into_iter()
        .filter(|&seed| {
            let result = run_tuned(&long_way_home_lab(), vec![3], seed, optimistic.clone());
            result.robots[0].returned && result.robots[0].home_distance > 0.5
        })
        .count();
    assert!(away >= 2, "{away} of 3 ended away from home");
}

/// `labgen --home-area --seed 1002`'s lab 10: start 2 lies in a pocket whose wall hides the
/// home area, 5.3 away, from everything the robot sees round its start.
fn home_behind_a_wall_lab() -> (Lab, Grid) {
    let config = LabGenConfig {
        home_area_probability: 1.0,
        ..LabGenConfig::default()
    };
    generate(223_760_112_886_319_752, &config).expect("lab")
}

#[test]
fn a_lone_robot_whose_search_saw_little_searches_again_after_the_beacon() {
    // Its first search runs out of candidates with most of the disc round its start unseen: that
    // settles nothing, and the search after the beacon goes round the wall. Without the rule
    // (`home_search.hidden_area` infinite) the robot took it there was no home area and lit
    // ReturningLed at the beacon in 8 of the 10 seeds 1..=10; with it, 9 of 10 complete.
    for seed in [2, 3, 5] {
        let result = run(&home_behind_a_wall_lab(), vec![2], seed);
        assert_mission(&result, "11");
    }
}

/// Lab 30 of `labgen --count 100 --seed 4242`: robot 5's start lies in a corridor 2.3 wide on
/// robot 2's way home.
fn corridor_starts_lab() -> (Lab, Grid) {
    generate(18_229_720_309_576_965_052, &LabGenConfig::default()).expect("generated")
}

/// Team of five on it with `eval`'s seeds of the run traced in docs/team.md (traced without
/// the contact guard, which changes every trajectory).
fn corridor_team(hold_at_home: bool) -> EpisodeResult {
    let mut tuning = Tuning::default();
    tuning.finish.hold_at_home = hold_at_home;
    tuning.guard.enabled = false;
    team_run(
        corridor_starts_lab(),
        tuning,
        12_291_831_760_647_516_787,
        15_310_623_665_186_252_369,
    )
}

/// A team of five to SimTime 1800 (default noise, beacon sensor on, competitive scoring).
fn team_run(lab: (Lab, Grid), tuning: Tuning, sim_seed: u64, agent_seed: u64) -> EpisodeResult {
    let (lab, grid) = lab;
    let episode = Episode {
        sim: SimConfig {
            lab,
            grid,
            params: Parameters {
                beacon_sensor: true,
                ..Parameters::default()
            },
            seed: sim_seed,
            scoring: 0,
        },
        positions: (1..=5).collect(),
        agent: AgentConfig {
            seed: agent_seed,
            tuning,
            ..AgentConfig::default()
        },
        record_trajectories: false,
        stop_when_all_reached: false,
    };
    run_episode_observed(&episode, &mut |_| {}).expect("runs")
}

#[test]
fn robots_that_hold_at_home_instead_of_finishing_let_the_team_home() {
    let missions = |r: &EpisodeResult| r.robots.iter().filter(|r| r.mission_complete).count();
    let ended = corridor_team(false);
    let held = corridor_team(true);
    assert_eq!(
        missions(&ended),
        3,
        "finished robots wall in two team-mates"
    );
    assert_eq!(missions(&held), 5, "every robot home: {:?}", held.robots);
    for robot in &held.robots {
        assert!(robot.finished, "EndLed before SimTime: robot {}", robot.pos);
        assert!(
            robot.finished_cycle.is_some_and(|c| c >= 1790),
            "held until the end"
        );
    }
}

/// Lab 98 of `labgen --count 100 --seed 4242` with `eval`'s seeds of its first run, where an
/// unguarded team collides 75 times.
fn jostling_team(guard: bool) -> EpisodeResult {
    let mut tuning = Tuning::default();
    tuning.guard.enabled = guard;
    team_run(
        generate(lab_seed(4242, 98), &LabGenConfig::default()).expect("generated"),
        tuning,
        3_179_981_592_459_518_132,
        7_668_298_056_007_452_314,
    )
}

#[test]
fn the_contact_guard_keeps_team_mates_from_running_into_each_other() {
    let collisions = |r: &EpisodeResult| r.robots.iter().map(|r| r.collisions).sum::<u32>();
    let missions = |r: &EpisodeResult| r.robots.iter().filter(|r| r.mission_complete).count();
    let unguarded = jostling_team(false);
    let guarded = jostling_team(true);
    assert!(
        collisions(&guarded) * 4 <= collisions(&unguarded),
        "collisions {} with the guard, {} without",
        collisions(&guarded),
        collisions(&unguarded)
    );
    assert!(missions(&guarded) > missions(&unguarded));
    // What the simulator scored: 2 per collision, and more for every mission left undone.
    let score = |r: &EpisodeResult| r.robots.iter().map(|r| r.score).sum::<i64>();
    assert!(score(&guarded) < score(&unguarded));
}
