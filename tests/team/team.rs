//! The team supervisor on the embedded simulator as the fake async server: real UDP on loopback,
//! port 0, the server spawned in-process.

use std::time::Duration;

use ciberrato::link::{Link, LinkConfig};
use ciberrato::protocol::{Registration, ViewCommand};
use ciberrato::sim::server::{self, ServerConfig, SimHandle, StepMode};
use ciberrato::sim::setup::WorldSpec;
use ciberrato::sim::{SimConfig, Simulator};
use ciberrato::team::{self, EndReason, RobotStatus, ScoreSource, TeamConfig, TeamReport};
use tokio_util::sync::CancellationToken;

use crate::support;
use crate::support::fixtures::map_spec;

fn map(name: &str, sim_time: u32) -> SimConfig {
    WorldSpec {
        sim_time: Some(sim_time),
        seed: 7,
        ..map_spec(name)
    }
    .load()
    .expect("our maps load")
}

fn team(positions: Vec<u32>, timeout_ms: u64) -> TeamConfig {
    TeamConfig {
        positions,
        seed: 3,
        timeout: Duration::from_millis(timeout_ms),
        ..TeamConfig::default()
    }
}

async fn embedded(sim: SimConfig, cycle_ms: u64, autostart: usize) -> SimHandle {
    server::spawn(
        Simulator::new(sim).expect("simulator"),
        ServerConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            mode: StepMode::Lockstep,
            cycle: Duration::from_millis(cycle_ms),
            autostart: Some(autostart),
            ..ServerConfig::default()
        },
    )
    .await
    .expect("server")
}

/// Wait until the simulator has stepped to `time`.
async fn until_time(handle: &SimHandle, time: u32) {
    let mut watch = handle.watch();
    while watch.borrow_and_update().time < time {
        watch.changed().await.expect("server alive");
    }
}

#[tokio::test]
async fn a_team_of_five_completes_and_reports_json() {
    let sim_time = 400;
    let report: TeamReport = team::run_embedded(
        map("open", sim_time),
        StepMode::Lockstep,
        team((1..=5).collect(), 2000),
        CancellationToken::new(),
        None,
    )
    .await
    .expect("run");
    assert!(report.completed(), "{}", report.table());
    assert_eq!(report.sim_time, sim_time);
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert!(matches!(
        json["end_reason"].as_str(),
        Some("sim_time" | "all_finished")
    ));
    assert_eq!(json["sim_time"], sim_time);
    let robots = json["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 5);
    for (i, robot) in robots.iter().enumerate() {
        let pos = i as u64 + 1;
        assert_eq!(robot["pos"], pos);
        assert_eq!(robot["name"], format!("ciberrato{pos}"));
        assert!(matches!(
            robot["status"].as_str(),
            Some("finished" | "timed_out")
        ));
        assert!(
            robot["score"].is_i64(),
            "the embedded simulator gives scores"
        );
        assert!(robot["collisions"].is_u64());
        let shares: f64 = robot["behaviours"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_f64().unwrap())
            .sum();
        assert!((shares - 1.0).abs() < 0.01, "shares sum to 1: {shares}");
        assert_eq!(
            robot["reached_target"].as_bool().unwrap(),
            robot["arrival_cycle"].is_u64()
        );
    }
    // In the open field the target is at least 18.5 units (≥ 124 cycles at top speed) away.
    // The run is reproducible from its seeds; with these, 4 of the 5 get in within 400 cycles
    // (the fifth is still queueing round the parked ones).
    let reached: Vec<u64> = robots
        .iter()
        .filter_map(|r| r["arrival_cycle"].as_u64())
        .collect();
    assert!(reached.len() >= 4, "{}", report.table());
    assert!(
        reached.iter().all(|c| (120..400).contains(c)),
        "{reached:?}"
    );
}

#[tokio::test]
async fn a_refused_position_is_reported_and_does_not_block_the_others() {
    let report = team::run_embedded(
        map("open", 60),
        StepMode::Lockstep,
        team(vec![1, 9], 1000),
        CancellationToken::new(),
        None,
    )
    .await
    .expect("run");
    assert_eq!(report.robots[0].status, RobotStatus::TimedOut);
    assert_eq!(report.robots[0].cycles, 60);
    assert_eq!(report.robots[1].status, RobotStatus::Refused);
    assert_eq!(
        report.robots[1].error.as_deref(),
        Some("position 9 refused: taken, or beyond the grid")
    );
    assert!(!report.completed());
}

#[tokio::test]
async fn a_robot_whose_simulator_goes_silent_is_lost_and_the_others_carry_on() {
    let sim_time = 150;
    let handle = embedded(map("open", sim_time), 500, 3).await;
    let addr = handle.addr();
    let scores = ScoreSource::Embedded(handle.watch());
    let run = tokio::spawn(team::run_team(
        addr,
        team(vec![1, 2, 3], 300),
        scores,
        CancellationToken::new(),
        None,
    ));
    until_time(&handle, 20).await;
    // A viewer removes robot 2: the simulator stops sending it Measures.
    let mut view = Link::register(addr, &Registration::View, &LinkConfig::default())
        .await
        .unwrap();
    view.send_view_command(ViewCommand::RemoveRobot { id: 2 })
        .await
        .unwrap();
    let report = run.await.unwrap();
    handle.shutdown().await.unwrap();
    let lost = &report.robots[1];
    assert_eq!(lost.status, RobotStatus::Lost, "{}", report.table());
    assert!(lost.error.as_deref().unwrap().contains("silent"));
    assert!(lost.cycles >= 20 && lost.cycles < sim_time);
    for other in [&report.robots[0], &report.robots[2]] {
        assert_ne!(other.status, RobotStatus::Lost);
        assert!(other.cycles == sim_time || other.status == RobotStatus::Finished);
    }
    assert!(!report.completed());
}

#[tokio::test]
async fn a_killed_simulator_ends_the_run_with_partial_scores() {
    let handle = embedded(map("default", 1800), 500, 2).await;
    let scores = ScoreSource::Embedded(handle.watch());
    let run = tokio::spawn(team::run_team(
        handle.addr(),
        team(vec![1, 2], 300),
        scores,
        CancellationToken::new(),
        None,
    ));
    until_time(&handle, 50).await;
    handle.shutdown().await.unwrap();
    let report = run.await.unwrap();
    assert_eq!(report.end_reason, EndReason::SimulatorVanished);
    assert!(!report.completed());
    for robot in &report.robots {
        assert_eq!(robot.status, RobotStatus::Lost);
        assert!(
            robot.cycles >= 49 && robot.cycles < 1800,
            "{}",
            robot.cycles
        );
        assert!(robot.score.is_some(), "partial scores are kept");
    }
}

#[tokio::test]
async fn cancellation_stops_every_task_and_the_motors() {
    // maps/default, not open: lockstep runs as fast as the robots answer, so between the
    // simulator reaching time 40 and this task cancelling it can step on; on open two robots
    // finish in about 140 cycles, which a loaded machine could reach first (seen once in CI),
    // on default they need several hundred.
    let handle = embedded(map("default", 1800), 20, 2).await;
    let scores = ScoreSource::Embedded(handle.watch());
    let stop = CancellationToken::new();
    let run = tokio::spawn(team::run_team(
        handle.addr(),
        team(vec![1, 2], 1000),
        scores,
        stop.clone(),
        None,
    ));
    until_time(&handle, 40).await;
    stop.cancel();
    let report = run.await.unwrap();
    assert_eq!(report.end_reason, EndReason::Interrupted);
    // The last Actions zeroed the motors: the wheel outputs halve towards 0 on every step.
    until_time(&handle, report.cycles + 12).await;
    for robot in handle.snapshot().robots {
        assert!(robot.left_out.abs() < 1e-3 && robot.right_out.abs() < 1e-3);
    }
    handle.shutdown().await.unwrap();
    // Nothing of the team or the server is left running.
    let metrics = tokio::runtime::Handle::current().metrics();
    for _ in 0..100 {
        if metrics.num_alive_tasks() == 0 {
            break;
        }
        tokio::task::yield_now().await;
    }
    assert_eq!(metrics.num_alive_tasks(), 0);
}

/// The home-area lab of the mission tests: target 1 centred on start 1.
fn home_area_world(params: ciberrato::protocol::Parameters, seed: u64) -> SimConfig {
    let (lab, grid) = support::sim::home_area_lab();
    SimConfig {
        lab,
        grid,
        params,
        seed,
        scoring: 0,
    }
}

fn beacon_on() -> ciberrato::protocol::Parameters {
    ciberrato::protocol::Parameters {
        beacon_sensor: true,
        ..ciberrato::protocol::Parameters::default()
    }
}

#[tokio::test]
async fn the_report_says_what_the_embedded_simulator_scored_of_the_whole_mission() {
    let report = team::run_embedded(
        home_area_world(beacon_on(), 3),
        StepMode::Lockstep,
        team((1..=5).collect(), 2000),
        CancellationToken::new(),
        None,
    )
    .await
    .expect("run");
    let table = report.table();
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    for robot in json["robots"].as_array().unwrap() {
        let who = format!("{robot}\n{table}");
        assert_eq!(robot["visited_mask"], "11", "{who}");
        assert_eq!(robot["reached_beacon"], true, "{who}");
        assert_eq!(robot["reached_target"], true, "the old name stays: {who}");
        assert_eq!(robot["returned"], true, "{who}");
        assert_eq!(robot["home"], true, "{who}");
        assert!(robot["home_distance"].as_f64().unwrap() <= 0.5, "{who}");
        assert_eq!(robot["mission_complete"], true, "{who}");
        assert!(robot["arrival_cycle"].is_u64(), "{who}");
        for figure in ["visits", "returned", "home", "score"] {
            assert_eq!(robot["sources"][figure], "embedded", "{figure}: {who}");
        }
        let collisions = robot["collisions"].as_i64().unwrap();
        let score = robot["score"].as_i64().unwrap();
        assert!(
            (2 * collisions..=2 * collisions + 3).contains(&score),
            "{who}"
        );
    }
    assert!(
        table.contains("5 of 5 robots reached the beacon, 5 completed the mission"),
        "{table}"
    );
}

#[tokio::test]
async fn against_a_remote_simulator_only_what_the_robots_observed_is_claimed() {
    // The Score sensor off: the robots see their visits (ground and LED echo), nothing else.
    let report = one_robot_remotely(beacon_on()).await;
    let robot = &report.robots[0];
    assert_eq!(
        robot.visited_mask.as_deref(),
        Some("11"),
        "{}",
        report.table()
    );
    assert!(robot.reached_beacon && robot.reached_target);
    assert_eq!(robot.sources.visits, team::Source::Robot);
    assert_eq!(
        (robot.returned, robot.home, robot.mission_complete),
        (None, None, None)
    );
    assert_eq!(robot.sources.returned, team::Source::None);
    assert!(
        report
            .table()
            .contains("1 of 1 robots reached the beacon, 0 completed the mission (1 not observed)"),
        "{}",
        report.table()
    );

    // With the Score sensor on, the visits, the return and the score come from it.
    let report = one_robot_remotely(ciberrato::protocol::Parameters {
        score_sensor: true,
        ..beacon_on()
    })
    .await;
    let robot = &report.robots[0];
    assert_eq!(
        robot.visited_mask.as_deref(),
        Some("11"),
        "{}",
        report.table()
    );
    assert_eq!(robot.returned, Some(true));
    assert_eq!(robot.sources.visits, team::Source::ScoreSensor);
    assert_eq!(robot.sources.returned, team::Source::ScoreSensor);
    assert_eq!(robot.sources.score, team::Source::ScoreSensor);
    assert_eq!(robot.home, None, "no GPS, no View: home is not observed");
}

/// Robot 1 on the home-area lab, served like a remote simulator: no scores from the simulator.
async fn one_robot_remotely(params: ciberrato::protocol::Parameters) -> TeamReport {
    let handle = embedded(home_area_world(params, 3), 500, 1).await;
    let report = team::run_team(
        handle.addr(),
        team(vec![1], 1000),
        ScoreSource::Robots,
        CancellationToken::new(),
        None,
    )
    .await;
    handle.shutdown().await.unwrap();
    report
}

#[tokio::test]
async fn two_teams_in_one_simulator_do_not_act_on_each_others_words() {
    // Team "alpha" holds position 1, inside the home area: it tells its team-mates so. Team
    // "beta" at positions 2 and 3 hears it (all starts lie within 8 units) and must not take it:
    // its robots settle the home area by their own search.
    // Once alpha is done its robot stops answering: each later step waits out the 50 ms cap.
    let handle = embedded(home_area_world(beacon_on(), 3), 50, 3).await;
    let addr = handle.addr();
    let side = |prefix: &str, positions: Vec<u32>| {
        let config = TeamConfig {
            name_prefix: prefix.into(),
            ..team(positions, 2000)
        };
        tokio::spawn(team::run_team(
            addr,
            config,
            ScoreSource::Embedded(handle.watch()),
            CancellationToken::new(),
            None,
        ))
    };
    let (alpha, beta) = (side("alpha", vec![1]), side("beta", vec![2, 3]));
    let (alpha, beta) = (alpha.await.unwrap(), beta.await.unwrap());
    handle.shutdown().await.unwrap();
    let table = format!("{}\n{}", alpha.table(), beta.table());
    for robot in beta.robots.iter().chain(&alpha.robots) {
        assert_eq!(robot.visited_mask.as_deref(), Some("11"), "{table}");
        assert_eq!(robot.mission_complete, Some(true), "{table}");
    }
    // Beta heard alpha's start news and ignored every word of it.
    for robot in &beta.robots {
        assert!(
            robot.words_ignored >= 10,
            "{}: {table}",
            robot.words_ignored
        );
    }
}
