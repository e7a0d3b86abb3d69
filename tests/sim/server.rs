//! The embedded simulator's UDP server over real datagrams on 127.0.0.1: registration rules, the
//! port switch, the viewer protocol, Say, requestable sensors, the end of time, strangers, bad
//! datagrams, both step modes and autostart.

use std::sync::atomic::Ordering;

use ciberrato::protocol::{Lab, Measures, Parameters, Reply, RobotState, SimMessage, Target};
use ciberrato::sim::server::SimHandle;
use ciberrato::sim::server::{ServerConfig, StepMode};

use crate::support::sim::{grid, open_lab, quiet_params};
use crate::support::udp::{Peer, drain, lockstep, serve};

fn one_robot_world() -> (Lab, ciberrato::protocol::Grid) {
    (
        open_lab(20.0, 10.0),
        grid(&[(2.0, 5.0, 0.0), (9.0, 5.0, 0.0)]),
    )
}

/// Bring the robots to the latest step, send Start from `view` and answer with `<Actions/>`
/// until every robot sees Time 1.
async fn start_running(handle: &SimHandle, view: &Peer, robots: &mut [&mut Peer]) -> Vec<Measures> {
    drain(handle, robots).await;
    view.send("<Start/>").await;
    for robot in robots.iter() {
        robot.idle().await;
    }
    loop {
        let mut latest = Vec::new();
        for robot in robots.iter_mut() {
            latest.push(robot.measures().await);
        }
        if latest.iter().all(|m| m.time >= 1) {
            return latest;
        }
        for robot in robots.iter() {
            robot.idle().await;
        }
    }
}

#[tokio::test]
async fn registration_replies_from_a_new_port_with_the_parameters() {
    let (lab, grid) = one_robot_world();
    let params = quiet_params();
    let handle = serve(lab, grid, params.clone(), lockstep(60_000)).await;
    let (_peer, reply, from) = Peer::register(handle.addr(), "<Robot Name=\"R1\" Id=\"1\"/>").await;
    assert_ne!(from.port(), handle.addr().port());
    assert_eq!(from.ip(), handle.addr().ip());
    // Not reported in the Reply: LineSensorTrueProb; BeaconAperture travels as %f.
    let expected = Parameters {
        n_beacons: 0,
        line_sensor_true_prob: Parameters::default().line_sensor_true_prob,
        beacon_aperture: "3.141593".parse().unwrap(),
        ..params
    };
    assert_eq!(reply, Reply::Ok(Box::new(expected)));
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn refusals_beyond_the_grid_and_duplicates_and_id_zero_takes_the_first_free_slot() {
    let lab = open_lab(20.0, 10.0);
    let grid = grid(&[(2.0, 5.0, 0.0), (4.0, 5.0, 0.0), (6.0, 5.0, 0.0)]);
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let (_r9, reply, from9) = Peer::register(addr, "<Robot Name=\"R9\" Id=\"9\"/>").await;
    assert_eq!(reply, Reply::Refused);
    assert_ne!(from9.port(), addr.port());
    let _r2 = Peer::robot(&handle, "R2", 2).await;
    let (_dup, reply, _) = Peer::register(addr, "<Robot Name=\"R2dup\" Id=\"2\"/>").await;
    assert_eq!(reply, Reply::Refused);
    let _r0 = Peer::robot(&handle, "R0", 0).await;
    let _r0b = Peer::robot(&handle, "R0b", 0).await;
    let mut watch = handle.watch();
    let snapshot = watch
        .wait_for(|s| s.robots.len() == 3)
        .await
        .unwrap()
        .clone();
    let slots: Vec<(u32, &str, f64)> = snapshot
        .robots
        .iter()
        .map(|r| (r.id, r.name.as_str(), r.x))
        .collect();
    assert_eq!(slots, vec![(1, "R0", 2.0), (2, "R2", 4.0), (3, "R0b", 6.0)]);
    let (_full, reply, _) = Peer::register(addr, "<Robot Name=\"R4\" Id=\"0\"/>").await;
    assert_eq!(reply, Reply::Refused);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn actions_sent_to_the_reception_port_are_not_actions() {
    let (lab, grid) = one_robot_world();
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let mut view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut robot]).await;
    let bad_before = handle.counters().bad_datagrams.load(Ordering::Relaxed);
    // Full speed, but to the reception port: a failed registration, not an action.
    robot
        .send_bytes(b"<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\"/>", addr)
        .await;
    // Keep stepping with empty answers; the robot must stay where it started.
    for _ in 0..5 {
        robot.idle().await;
        robot.measures().await;
    }
    assert_eq!(
        handle.counters().bad_datagrams.load(Ordering::Relaxed),
        bad_before + 1
    );
    let pose = loop {
        let r = view.view_robot().await;
        if r.time >= 5 {
            break r;
        }
    };
    assert_eq!((pose.x, pose.y), (2.0, 5.0));
    // The same datagram to the Reply port moves it: 0.075 in the first step (motor lag).
    robot
        .send("<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\"/>")
        .await;
    let moved_at = robot.measures().await.time;
    let moved = loop {
        let r = view.view_robot().await;
        if r.time == moved_at {
            break r;
        }
    };
    assert!((moved.x - 2.075).abs() < 1e-4, "x = {}", moved.x);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn start_via_a_view_shows_start_on_at_time_0_then_time_1() {
    let (lab, grid) = one_robot_world();
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let first = robot.measures().await;
    assert_eq!(first.time, 0);
    let buttons = first.buttons.unwrap();
    assert!(!buttons.start && buttons.stop);
    let view = Peer::view(addr).await;
    drain(&handle, &mut [&mut robot]).await;
    view.send("<Start/>").await;
    let mut seen = Vec::new();
    loop {
        robot.idle().await;
        let m = robot.measures().await;
        let start = m.buttons.unwrap().start;
        seen.push((m.time, start));
        if m.time >= 2 {
            break;
        }
    }
    let first_on = seen.iter().position(|&(_, on)| on).unwrap();
    assert!(seen[..first_on].iter().all(|&(t, on)| t == 0 && !on));
    assert_eq!(&seen[first_on..], &[(0, true), (1, true), (2, true)]);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn lab_and_grid_requests_are_answered_to_the_view() {
    let mut lab = open_lab(20.0, 10.0);
    lab.targets.push(Target {
        x: 15.0,
        y: 5.0,
        radius: 1.5,
    });
    let grid = grid(&[(2.0, 5.0, 0.0), (9.0, 5.0, 90.0)]);
    let handle = serve(lab.clone(), grid.clone(), quiet_params(), lockstep(20)).await;
    let mut view = Peer::view(handle.addr()).await;
    view.send("<LabReq/>").await;
    view.send("<GridReq/>").await;
    let mut got_lab = None;
    let mut got_grid = None;
    while got_lab.is_none() || got_grid.is_none() {
        match view.recv().await {
            SimMessage::Lab(l) => got_lab = Some(*l),
            SimMessage::Grid(g) => got_grid = Some(g),
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(got_lab.unwrap(), lab);
    assert_eq!(got_grid.unwrap(), grid);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn a_removed_robot_gets_no_more_measures_and_shows_removed() {
    let (lab, grid) = one_robot_world();
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let mut r1 = Peer::robot(&handle, "R1", 1).await;
    let mut r2 = Peer::robot(&handle, "R2", 2).await;
    let mut view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut r1, &mut r2]).await;
    view.send("<Robot Id=\"1\" Removed=\"Yes\"/>").await;
    let removed_at = loop {
        r1.idle().await;
        r2.idle().await;
        let m2 = r2.measures().await;
        let robot1 = loop {
            let r = view.view_robot().await;
            if r.id == 1 && r.time == m2.time {
                break r;
            }
        };
        if robot1.state == RobotState::Removed {
            break m2.time;
        }
        r1.measures().await;
    };
    for _ in 0..5 {
        r2.idle().await;
        let m = r2.measures().await;
        assert!(m.time > removed_at);
    }
    let mut r1_times = Vec::new();
    while let Some(message) = r1.try_recv() {
        if let SimMessage::Measures(m) = message {
            r1_times.push(m.time);
        }
    }
    assert!(
        r1_times.iter().all(|&t| t < removed_at),
        "{r1_times:?} vs {removed_at}"
    );
    let snapshot = handle.snapshot();
    assert_eq!(snapshot.robots[0].state, RobotState::Removed);
    assert_ne!(snapshot.robots[1].state, RobotState::Removed);
    handle.shutdown().await.unwrap();
}

fn say(text: &str) -> String {
    format!("<Actions><Say><![CDATA[{text}]]></Say></Actions>")
}

#[tokio::test]
async fn say_is_heard_within_8_units_and_a_long_say_is_dropped() {
    // 1 at x=2, 2 at x=9 (7 away), 3 at x=10.5 (8.5 from 1, 1.5 from 2).
    let lab = open_lab(20.0, 10.0);
    let grid = grid(&[(2.0, 5.0, 0.0), (9.0, 5.0, 0.0), (10.5, 5.0, 0.0)]);
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let mut r1 = Peer::robot(&handle, "R1", 1).await;
    let mut r2 = Peer::robot(&handle, "R2", 2).await;
    let mut r3 = Peer::robot(&handle, "R3", 3).await;
    let view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut r1, &mut r2, &mut r3]).await;

    let heard = |m: &Measures| -> Vec<(u32, String)> {
        m.messages
            .iter()
            .map(|h| (h.from, h.text.clone()))
            .collect()
    };
    r1.send(&say("hello")).await;
    r2.idle().await;
    r3.idle().await;
    let (m1, m2, m3) = (
        r1.measures().await,
        r2.measures().await,
        r3.measures().await,
    );
    let hello = vec![(1, "hello".to_string())];
    assert_eq!(heard(&m1), hello);
    assert_eq!(heard(&m2), hello);
    assert_eq!(heard(&m3), vec![]);

    // Robot 2 is heard by 1 (7 away) and 3; a message lives one step only.
    r1.idle().await;
    r2.send(&say("from two")).await;
    r3.idle().await;
    let (m1, m2, m3) = (
        r1.measures().await,
        r2.measures().await,
        r3.measures().await,
    );
    let two = vec![(2, "from two".to_string())];
    assert_eq!(
        (heard(&m1), heard(&m2), heard(&m3)),
        (two.clone(), two.clone(), two)
    );

    // 101 characters: dropped entirely; 100: delivered.
    r1.send(&say(&"x".repeat(101))).await;
    r2.idle().await;
    r3.idle().await;
    let (m1, m2) = (r1.measures().await, r2.measures().await);
    r3.measures().await;
    assert!(m1.messages.is_empty() && m2.messages.is_empty());
    r1.send(&say(&"y".repeat(100))).await;
    r2.idle().await;
    r3.idle().await;
    let m2 = r2.measures().await;
    assert_eq!(heard(&m2), vec![(1, "y".repeat(100))]);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn requestable_sensors_appear_only_when_requested_and_within_the_limit() {
    let (lab, grid) = one_robot_world();
    let params = Parameters {
        obstacle_requestable: true,
        compass_requestable: true,
        n_requests_per_cycle: 2,
        ..quiet_params()
    };
    let handle = serve(lab, grid, params, lockstep(60_000)).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let view = Peer::view(addr).await;
    let m = start_running(&handle, &view, &mut [&mut robot])
        .await
        .remove(0);
    assert_eq!(m.ir, [None; 4]);
    assert_eq!(m.compass, None);
    assert_eq!(m.collision, Some(false));

    robot
        .send("<Actions><SensorRequests IRSensor0=\"Yes\" Compass=\"Yes\"/></Actions>")
        .await;
    let m = robot.measures().await;
    assert!(m.ir[0].is_some());
    assert_eq!(&m.ir[1..], &[None, None, None]);
    assert_eq!(m.compass, Some(0.0));

    // Requests last one step.
    robot.idle().await;
    let m = robot.measures().await;
    assert_eq!((m.ir, m.compass), ([None; 4], None));

    // Three requests, two granted in order.
    robot
        .send("<Actions><SensorRequests IRSensor0=\"Yes\" IRSensor1=\"Yes\" Compass=\"Yes\"/></Actions>")
        .await;
    let m = robot.measures().await;
    assert!(m.ir[0].is_some() && m.ir[1].is_some());
    assert_eq!((m.ir[2], m.ir[3], m.compass), (None, None, None));
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn measures_keep_coming_after_sim_time_with_time_frozen_and_buttons_off() {
    let (lab, grid) = one_robot_world();
    let params = Parameters {
        sim_time: 5,
        ..quiet_params()
    };
    let handle = serve(lab, grid, params, lockstep(60_000)).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut robot]).await;
    let mut seen = Vec::new();
    while seen.len() < 8 {
        robot.idle().await;
        let m = robot.measures().await;
        let b = m.buttons.unwrap();
        seen.push((m.time, b.start, b.stop));
    }
    assert_eq!(
        seen,
        vec![
            (2, true, false),
            (3, true, false),
            (4, true, false),
            (5, true, false),
            (5, false, false),
            (5, false, false),
            (5, false, false),
            (5, false, false),
        ]
    );
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn datagrams_from_a_stranger_to_a_robot_socket_are_ignored() {
    let (lab, grid) = one_robot_world();
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let mut view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut robot]).await;
    let stranger = Peer::new(addr).await;
    stranger
        .send_bytes(
            b"<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\"/>",
            robot.server,
        )
        .await;
    let mut watch = handle.watch();
    // The stranger's datagram is counted as soon as it is read; wait for that, then step on.
    while handle.counters().strangers_dropped.load(Ordering::Relaxed) == 0 {
        robot.idle().await;
        robot.measures().await;
        watch.changed().await.unwrap();
    }
    for _ in 0..3 {
        robot.idle().await;
        robot.measures().await;
    }
    let time = handle.snapshot().time;
    let pose = loop {
        let r = view.view_robot().await;
        if r.time == time {
            break r;
        }
    };
    assert_eq!((pose.x, pose.y), (2.0, 5.0));
    assert_eq!(
        handle.counters().strangers_dropped.load(Ordering::Relaxed),
        1
    );
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn a_malformed_action_is_dropped_and_counted_and_later_actions_still_apply() {
    let (lab, grid) = one_robot_world();
    let handle = serve(lab, grid, quiet_params(), lockstep(60_000)).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let mut view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut robot]).await;
    robot.send("<Actions LeftMotor=\"0.1\"").await;
    robot
        .send("<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\"/>")
        .await;
    // Whether both land in one step or not, the valid one applies in this step or the next.
    let mut xs = Vec::new();
    while xs.len() < 4 {
        let m = robot.measures().await;
        robot.idle().await;
        let r = loop {
            let r = view.view_robot().await;
            if r.time == m.time {
                break r;
            }
        };
        if r.x > 2.0 {
            xs.push(r.x - 2.0);
        }
    }
    let expected = [0.075, 0.1875, 0.31875, 0.459375];
    for (got, want) in xs.iter().zip(expected) {
        assert!((got - want).abs() < 1e-4, "{xs:?}");
    }
    assert_eq!(handle.counters().bad_datagrams.load(Ordering::Relaxed), 1);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn real_time_mode_keeps_stepping_without_answers() {
    let (lab, grid) = one_robot_world();
    let config = ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        mode: StepMode::RealTime,
        cycle: std::time::Duration::from_millis(5),
        autostart: Some(1),
        ..ServerConfig::default()
    };
    let handle = serve(lab, grid, quiet_params(), config).await;
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let mut times = Vec::new();
    while times.last().is_none_or(|&t| t < 10) {
        times.push(robot.measures().await.time);
    }
    // Never answered, yet the clock ran: every Time from 1 to 10 was sent, in order.
    let running: Vec<u32> = times.iter().copied().filter(|&t| t > 0).collect();
    assert_eq!(running, (1..=10).collect::<Vec<u32>>());
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn a_zero_cycle_runs_at_the_shortest_cycle_instead_of_failing() {
    let (lab, grid) = one_robot_world();
    let config = ServerConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        mode: StepMode::RealTime,
        cycle: std::time::Duration::ZERO,
        autostart: Some(1),
        ..ServerConfig::default()
    };
    let handle = serve(lab, grid, quiet_params(), config).await;
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let mut last = 0;
    while last < 5 {
        last = robot.measures().await.time;
    }
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn lockstep_steps_as_soon_as_every_robot_answered() {
    let lab = open_lab(20.0, 10.0);
    let grid = grid(&[(2.0, 5.0, 0.0), (2.0, 7.0, 0.0)]);
    let config = ServerConfig {
        autostart: Some(2),
        // Far longer than the test: every step must come from the answers.
        ..lockstep(60_000)
    };
    let params = Parameters {
        sim_time: 1000,
        ..quiet_params()
    };
    let handle = serve(lab, grid, params, config).await;
    let mut r1 = Peer::robot(&handle, "R1", 1).await;
    let mut r2 = Peer::robot(&handle, "R2", 2).await;
    drain(&handle, &mut [&mut r1, &mut r2]).await;
    r1.idle().await;
    r2.idle().await;
    let mut last = 0;
    while last < 500 {
        let (a, b) = (r1.measures().await, r2.measures().await);
        assert_eq!(a.time, b.time);
        if a.time > 0 {
            assert_eq!(a.time, last + 1);
            last = a.time;
        }
        r1.idle().await;
        r2.idle().await;
    }
    assert_eq!(
        handle.counters().lockstep_timeouts.load(Ordering::Relaxed),
        0
    );
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn autostart_waits_for_n_robots() {
    let lab = open_lab(20.0, 10.0);
    let grid = grid(&[(2.0, 5.0, 0.0), (2.0, 7.0, 0.0)]);
    let config = ServerConfig {
        autostart: Some(2),
        ..lockstep(60_000)
    };
    let handle = serve(lab, grid, quiet_params(), config).await;
    let mut r1 = Peer::robot(&handle, "R1", 1).await;
    let m = r1.measures().await;
    assert_eq!((m.time, m.buttons.unwrap().start), (0, false));
    r1.idle().await;
    let m = r1.measures().await;
    assert_eq!((m.time, m.buttons.unwrap().start), (0, false));
    let mut r2 = Peer::robot(&handle, "R2", 2).await;
    // The registering step starts the run (Start shows from the next step); then Time 1.
    let latest = drain(&handle, &mut [&mut r1, &mut r2]).await;
    assert_eq!(latest[0].time, 0);
    let mut seen = Vec::new();
    while seen.len() < 3 {
        r1.idle().await;
        r2.idle().await;
        let (a, b) = (r1.measures().await, r2.measures().await);
        assert_eq!(a.time, b.time);
        seen.push((a.time, a.buttons.unwrap().start));
    }
    assert_eq!(seen, vec![(0, true), (1, true), (2, true)]);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn the_log_file_has_the_header_one_loginfo_per_running_step_and_the_end() {
    let path = std::env::temp_dir().join(format!("ciberrato-log-{}.xml", std::process::id()));
    let (lab, grid) = one_robot_world();
    let params = Parameters {
        sim_time: 3,
        ..quiet_params()
    };
    let config = ServerConfig {
        log: Some(path.clone()),
        ..lockstep(60_000)
    };
    let handle = serve(lab, grid, params, config).await;
    let addr = handle.addr();
    let mut robot = Peer::robot(&handle, "R1", 1).await;
    let view = Peer::view(addr).await;
    start_running(&handle, &view, &mut [&mut robot]).await;
    robot
        .send("<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\"/>")
        .await;
    while robot.measures().await.buttons.unwrap().start {
        robot.idle().await;
    }
    handle.shutdown().await.unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert!(text.starts_with("<Log Date=\""), "{text}");
    let parameters = text.find("<Parameters SimTime=\"3\"").unwrap();
    let lab_at = text
        .find("<Lab Name=\"test\" Height=\"10\" Width=\"20\">")
        .unwrap();
    let grid_at = text
        .find("<Grid>\n\t<Position X=\"2\" Y=\"5\" Dir=\"0\"/>")
        .unwrap();
    assert!(parameters < lab_at && lab_at < grid_at);
    let infos: Vec<&str> = text.split("<LogInfo ").skip(1).collect();
    assert_eq!(infos.len(), 3);
    let xs = ["2", "2", "2.075"];
    for (t, (info, x)) in infos.iter().zip(xs).enumerate() {
        assert!(info.starts_with(&format!("Time=\"{t}\">\n")), "{info}");
        assert!(
            info.contains(&format!(
                "<Robot Name=\"R1\" Id=\"1\" State=\"Running\">\n\t<Pos X=\"{x}\" Y=\"5\" Dir=\"0\"/>"
            )),
            "{info}"
        );
        assert!(info.contains("<Scores Score="), "{info}");
        assert!(info.contains(&format!("<Measures Time=\"{t}\">")), "{info}");
    }
    assert!(text.ends_with("</LogInfo>\n</Log>\n"));
}

#[tokio::test]
async fn a_log_file_that_cannot_be_created_is_an_error_at_start() {
    let (lab, grid) = one_robot_world();
    let sim = ciberrato::sim::Simulator::new(ciberrato::sim::SimConfig {
        lab,
        grid,
        params: quiet_params(),
        seed: 1,
        scoring: 0,
    })
    .unwrap();
    let config = ServerConfig {
        log: Some("/nonexistent-dir/run.log".into()),
        ..lockstep(50)
    };
    let err = ciberrato::sim::server::spawn(sim, config)
        .await
        .err()
        .unwrap();
    let message = err.to_string();
    assert!(
        message.starts_with("cannot create log file /nonexistent-dir/run.log:"),
        "{message}"
    );
}

/// In lockstep a registration waits for the registered robots' answers, so no robot is stepped
/// over and left one step behind (its answer would be applied a step late from then on).
#[tokio::test]
async fn a_lockstep_registration_waits_for_the_answers_of_the_registered_robots() {
    let lab = open_lab(20.0, 10.0);
    let grid = grid(&[(2.0, 5.0, 0.0), (2.0, 7.0, 0.0)]);
    let config = ServerConfig {
        registrations_wait_for_answers: true,
        ..lockstep(60_000)
    };
    let handle = serve(lab, grid, quiet_params(), config).await;
    let mut r1 = Peer::robot(&handle, "R1", 1).await;
    let first = r1.measures().await;
    assert_eq!(first.time, 0);
    let steps_before = handle.counters().steps.load(Ordering::SeqCst);
    let datagrams_before = handle.counters().datagrams_in.load(Ordering::SeqCst);
    let mut r2 = Peer::new(handle.addr()).await;
    r2.socket
        .send_to(b"<Robot Name=\"R2\" Id=\"2\"/>", handle.addr())
        .await
        .unwrap();
    // The server runs on this thread: once it has taken the registration, it has also decided
    // whether to step for it.
    while handle.counters().datagrams_in.load(Ordering::SeqCst) == datagrams_before {
        tokio::task::yield_now().await;
    }
    assert_eq!(
        handle.counters().steps.load(Ordering::SeqCst),
        steps_before,
        "the registration stepped over R1"
    );
    r1.idle().await;
    let SimMessage::Reply(Reply::Ok(_)) = r2.recv().await else {
        panic!("R2 was not registered");
    };
    assert_eq!(
        handle.counters().steps.load(Ordering::SeqCst),
        steps_before + 1
    );
    assert_eq!(handle.counters().late_actions_of(1), 0);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn viewers_beyond_the_limit_are_dropped_and_counted() {
    let lab = open_lab(20.0, 10.0);
    let grid = grid(&[(2.0, 5.0, 0.0)]);
    let config = ServerConfig {
        max_viewers: 2,
        ..lockstep(20)
    };
    let handle = serve(lab, grid, quiet_params(), config).await;
    let _first = Peer::view(handle.addr()).await;
    let _second = Peer::view(handle.addr()).await;
    let mut third = Peer::new(handle.addr()).await;
    third
        .socket
        .send_to(b"<View/>", handle.addr())
        .await
        .unwrap();
    // Registrations are read in order: once the robot's Reply is here, the third View was seen.
    let _robot = Peer::robot(&handle, "R1", 1).await;
    assert_eq!(handle.counters().viewers_dropped.load(Ordering::SeqCst), 1);
    assert!(third.try_recv().is_none());
    handle.shutdown().await.unwrap();
}
