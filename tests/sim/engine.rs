//! Unit behaviour of the step engine with exact numbers from the spec and the wire captures.

use ciberrato::protocol::{
    Actions, Beacon, BeaconReading, Grid, IrPlacement, Lab, Measures, Parameters, Registration,
    RobotRegistration, RobotState, SensorId, Target, ViewCommand, Wall,
};
use ciberrato::sim::{RegistrationOutcome, SimConfig, SimState, Simulator};

use crate::support::fixtures::fixtures_dir;
use crate::support::sim::{grid, motors, open_lab, quiet_params, robot};

fn quiet() -> Parameters {
    Parameters {
        beacon_sensor: true,
        score_sensor: true,
        ..quiet_params()
    }
}

fn sim(lab: Lab, grid: Grid, params: Parameters) -> Simulator {
    Simulator::new(SimConfig {
        lab,
        grid,
        params,
        seed: 7,
        scoring: 0,
    })
    .unwrap()
}

fn measures_of(sim: &mut Simulator, id: u32) -> Measures {
    sim.step()
        .measures
        .iter()
        .find(|(i, _)| *i == id)
        .map(|(_, m)| m.clone())
        .unwrap()
}

/// Register the given robots and a viewer, start, and leave the simulator about to run Time 1.
fn started(sim: &mut Simulator, robots: &[(&str, u32)]) {
    for (k, (name, id)) in robots.iter().enumerate() {
        sim.queue_registration(k as u64, robot(name, *id));
    }
    sim.queue_registration(99, Registration::View);
    sim.step();
    assert_eq!(sim.state(), SimState::Stopped);
    sim.queue_view_command(99, ViewCommand::Start);
    let out = sim.step();
    assert!(out.measures[0].1.buttons.unwrap().start);
    assert_eq!(sim.state(), SimState::Running);
}

fn pose(sim: &Simulator, id: u32) -> (f64, f64, f64) {
    let r = sim.robots().find(|r| r.id == id).unwrap();
    (r.x, r.y, r.dir)
}

#[test]
fn motor_lag_sequence_from_rest() {
    let mut s = sim(open_lab(24.0, 12.0), grid(&[(4.0, 6.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(0.15, 0.15));
    let expected = [0.075, 0.1125, 0.13125, 0.140625];
    let mut x = pose(&s, 1).0;
    for want in expected {
        s.step();
        let nx = pose(&s, 1).0;
        assert!((nx - x - want).abs() < 1e-12, "step {} != {want}", nx - x);
        x = nx;
    }
}

#[test]
fn motor_input_is_clamped_on_receipt() {
    let mut s = sim(open_lab(24.0, 12.0), grid(&[(4.0, 6.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(0.4, 0.4));
    s.step();
    assert!((pose(&s, 1).0 - 4.075).abs() < 1e-12);
}

#[test]
fn full_speed_spin_turns_point_three_rad_per_cycle() {
    let mut s = sim(open_lab(24.0, 12.0), grid(&[(4.0, 6.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(-0.15, 0.15));
    for _ in 0..60 {
        s.step();
    }
    let before = pose(&s, 1);
    s.step();
    let after = pose(&s, 1);
    let turned = (after.2 - before.2).rem_euclid(2.0 * std::f64::consts::PI);
    assert!((turned - 0.3).abs() < 1e-12, "turned {turned}");
    assert_eq!((after.0, after.1), (4.0, 6.0));
}

#[test]
fn robot_driving_into_a_wall_stops_but_still_turns() {
    let mut s = sim(open_lab(10.0, 6.0), grid(&[(8.0, 3.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(0.15, 0.15));
    let mut collided_at = None;
    for t in 1..40 {
        let m = measures_of(&mut s, 1);
        if m.collision == Some(true) && collided_at.is_none() {
            collided_at = Some(t);
        }
    }
    assert!(collided_at.is_some());
    let (x, _, _) = pose(&s, 1);
    assert!(x < 9.5 && x > 9.5 - 0.15, "held short of the wall: {x}");
    let m = measures_of(&mut s, 1);
    assert_eq!(m.score.as_ref().unwrap().collisions, 1);
    assert_eq!(m.score.as_ref().unwrap().score, 100 + 2);
}

#[test]
fn rotation_is_kept_while_translation_is_refused() {
    let mut s = sim(open_lab(10.0, 6.0), grid(&[(9.1, 3.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(0.15, 0.15));
    for _ in 0..3 {
        s.step();
    }
    let x = 9.1 + 0.075 + 0.1125 + 0.13125;
    assert!((pose(&s, 1).0 - x).abs() < 1e-12);
    // The next step of 0.14 would end 0.44 from the wall: refused, but the turn is kept.
    s.queue_actions(1, motors(0.13, 0.15));
    let m = measures_of(&mut s, 1);
    assert_eq!(m.collision, Some(true));
    let (nx, ny, dir) = pose(&s, 1);
    assert!((nx - x).abs() < 1e-12 && ny == 3.0);
    let omega = (0.15 + 0.140625) / 2.0 - (0.13 + 0.140625) / 2.0;
    assert!((dir - omega).abs() < 1e-12, "turned {dir}");
}

#[test]
fn ir_reads_inverse_distance_and_100_when_touching() {
    let mut s = sim(
        open_lab(6.0, 6.0),
        grid(&[(3.5, 3.0, 0.0), (5.495, 1.0, 0.0)]),
        quiet(),
    );
    s.queue_registration(1, robot("a", 1));
    s.queue_registration(2, robot("b", 2));
    let out = s.step();
    let m1 = &out.measures[0].1;
    let m2 = &out.measures[1].1;
    assert_eq!(m1.ir[0], Some(0.5), "wall 2.0 ahead of the sensor");
    assert_eq!(m1.ir[1], Some(0.4));
    assert_eq!(m2.ir[0], Some(100.0), "sensor 0.005 from the wall");
}

#[test]
fn ir_sees_another_robot_in_its_cone() {
    let mut s = sim(
        open_lab(20.0, 10.0),
        grid(&[(3.0, 5.0, 0.0), (5.0, 5.0, 180.0)]),
        quiet(),
    );
    s.queue_registration(1, robot("a", 1));
    s.queue_registration(2, robot("b", 2));
    let out = s.step();
    // Sensor at 3.5, other disc surface at 4.5: d = 1.0.
    assert_eq!(out.measures[0].1.ir[0], Some(1.0));
    assert_eq!(out.measures[1].1.ir[0], Some(1.0));
}

#[test]
fn beacon_hidden_by_a_wall_at_least_as_high() {
    let make = |wall_height: f64| {
        let mut l = open_lab(20.0, 10.0);
        l.beacons.push(Beacon {
            x: 15.0,
            y: 5.0,
            height: 2.0,
        });
        l.walls.push(Wall {
            height: wall_height,
            corners: vec![(10.0, 3.0), (10.5, 3.0), (10.5, 7.0), (10.0, 7.0)],
        });
        let mut s = sim(l, grid(&[(5.0, 5.0, 90.0)]), quiet());
        s.queue_registration(1, robot("a", 1));
        s.step().measures[0].1.beacons[0].reading
    };
    assert_eq!(make(2.0), BeaconReading::NotVisible);
    assert_eq!(make(3.0), BeaconReading::NotVisible);
    assert_eq!(make(1.9), BeaconReading::Visible(-90.0));
}

#[test]
fn beacon_aperture_limits_visibility() {
    let mut l = open_lab(20.0, 10.0);
    l.beacons.push(Beacon {
        x: 15.0,
        y: 5.0,
        height: 2.0,
    });
    let params = Parameters {
        beacon_aperture: std::f64::consts::FRAC_PI_2,
        ..quiet()
    };
    let mut s = sim(l, grid(&[(5.0, 5.0, 180.0), (5.0, 3.0, 45.0)]), params);
    s.queue_registration(1, robot("a", 1));
    s.queue_registration(2, robot("b", 2));
    let out = s.step();
    assert_eq!(
        out.measures[0].1.beacons[0].reading,
        BeaconReading::NotVisible
    );
    assert_eq!(
        out.measures[1].1.beacons[0].reading,
        BeaconReading::Visible(-34.0)
    );
}

#[test]
fn ground_reports_highest_containing_target() {
    let mut l = open_lab(16.0, 8.0);
    l.targets.push(Target {
        x: 5.0,
        y: 4.0,
        radius: 1.5,
    });
    l.targets.push(Target {
        x: 6.0,
        y: 4.0,
        radius: 1.5,
    });
    let mut s = sim(
        l,
        grid(&[(5.5, 4.0, 0.0), (4.1, 4.0, 0.0), (3.9, 4.0, 0.0)]),
        quiet(),
    );
    for k in 1..=3 {
        s.queue_registration(k, robot("r", k as u32));
    }
    let out = s.step();
    let g: Vec<_> = out.measures.iter().map(|(_, m)| m.ground).collect();
    assert_eq!(g, vec![Some(1), Some(0), Some(-1)]);
}

#[test]
fn score_after_visit_return_and_end_at_home() {
    let mut l = open_lab(16.0, 8.0);
    l.targets.push(Target {
        x: 3.0,
        y: 4.0,
        radius: 1.0,
    });
    let mut s = sim(l, grid(&[(3.0, 4.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    let score = |m: &Measures| m.score.as_ref().unwrap().clone();
    let m = measures_of(&mut s, 1);
    assert_eq!(
        (m.time, score(&m).score, score(&m).arrival_time),
        (1, 200, 1)
    );
    s.queue_actions(
        1,
        Actions {
            visiting_led: Some(true),
            ..Actions::default()
        },
    );
    let m = measures_of(&mut s, 1);
    assert_eq!(score(&m).score, 200, "100 + P with P = 100");
    assert_eq!(score(&m).visited_mask, "1");
    assert_eq!(score(&m).arrival_time, 1);
    s.queue_actions(
        1,
        Actions {
            visiting_led: Some(false),
            ..Actions::default()
        },
    );
    let m = measures_of(&mut s, 1);
    assert_eq!(score(&m).score, 100);
    s.queue_actions(
        1,
        Actions {
            returning_led: Some(true),
            ..Actions::default()
        },
    );
    let m = measures_of(&mut s, 1);
    assert_eq!(score(&m).score, 0, "P - 100 + f with the 0/0 ratio = 0");
    assert_eq!(
        s.robots().next().unwrap().state,
        RobotState::Returning,
        "state updated after sending"
    );
    s.queue_actions(
        1,
        Actions {
            end_led: Some(true),
            ..Actions::default()
        },
    );
    let m = measures_of(&mut s, 1);
    assert_eq!(score(&m).score, 0);
    assert_eq!(s.robots().next().unwrap().state, RobotState::Finished);
}

#[test]
fn visiting_off_target_costs_five_per_step_and_returning_early_finishes() {
    let mut l = open_lab(16.0, 8.0);
    l.targets.push(Target {
        x: 12.0,
        y: 4.0,
        radius: 1.0,
    });
    let mut s = sim(l, grid(&[(3.0, 4.0, 0.0), (3.0, 2.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1), ("b", 2)]);
    s.queue_actions(
        1,
        Actions {
            visiting_led: Some(true),
            ..Actions::default()
        },
    );
    s.queue_actions(
        2,
        Actions {
            returning_led: Some(true),
            ..Actions::default()
        },
    );
    let out = s.step();
    assert_eq!(out.measures[0].1.score.as_ref().unwrap().score, 100 + 205);
    let out = s.step();
    assert_eq!(out.measures[0].1.score.as_ref().unwrap().score, 100 + 210);
    let states: Vec<_> = s.robots().map(|r| r.state).collect();
    assert_eq!(states, vec![RobotState::Running, RobotState::Finished]);
    s.queue_actions(2, motors(0.15, 0.15));
    for _ in 0..5 {
        s.step();
    }
    assert_eq!(pose(&s, 2), (3.0, 2.0, 0.0), "finished robots do not move");
}

#[test]
fn registration_rules() {
    let mut s = sim(
        open_lab(16.0, 8.0),
        grid(&[(2.0, 2.0, 0.0), (2.0, 4.0, 0.0), (2.0, 6.0, 0.0)]),
        quiet(),
    );
    assert_eq!(s.state(), SimState::Init);
    s.queue_registration(1, robot("two", 2));
    s.queue_registration(2, robot("first-free", 0));
    s.queue_registration(3, robot("dup", 2));
    s.queue_registration(4, robot("beyond", 4));
    s.queue_registration(
        5,
        Registration::RobotBeacon {
            name: "rb".into(),
            id: 3,
            height: 1.0,
        },
    );
    let out = s.step();
    let outcomes: Vec<_> = out.replies.iter().map(|(t, o)| (*t, o.clone())).collect();
    assert!(matches!(
        outcomes[0],
        (1, RegistrationOutcome::Accepted { robot_id: 2, .. })
    ));
    assert!(matches!(
        outcomes[1],
        (2, RegistrationOutcome::Accepted { robot_id: 1, .. })
    ));
    for (_, outcome) in &outcomes[2..5] {
        assert!(matches!(outcome, RegistrationOutcome::Refused { .. }));
    }
    assert_eq!(out.measures.len(), 2);
    assert!(out.measures[0].1.buttons.unwrap().stop);
    assert_eq!(s.state(), SimState::Stopped);
    s.start();
    s.step();
    assert_eq!(s.state(), SimState::Running);
    s.queue_registration(6, robot("late", 3));
    let out = s.step();
    assert!(matches!(
        out.replies[0].1,
        RegistrationOutcome::Refused { .. }
    ));
}

#[test]
fn start_in_init_is_ignored_and_timeout_freezes_time() {
    let params = Parameters {
        sim_time: 5,
        ..quiet()
    };
    let mut s = sim(open_lab(16.0, 8.0), grid(&[(2.0, 2.0, 0.0)]), params);
    s.start();
    s.step();
    assert_eq!(s.state(), SimState::Init);
    started(&mut s, &[("a", 1)]);
    for _ in 0..5 {
        s.step();
    }
    assert_eq!(s.state(), SimState::Finished);
    let m = measures_of(&mut s, 1);
    assert_eq!(m.time, 5);
    let b = m.buttons.unwrap();
    assert!(!b.start && !b.stop);
}

#[test]
fn requests_are_granted_in_order_up_to_the_limit() {
    let params = Parameters {
        n_requests_per_cycle: 2,
        obstacle_requestable: true,
        compass_requestable: true,
        ..quiet()
    };
    let mut s = sim(open_lab(16.0, 8.0), grid(&[(2.0, 2.0, 0.0)]), params);
    s.queue_registration(1, robot("a", 1));
    let m = measures_of(&mut s, 1);
    assert_eq!(m.ir, [None; 4]);
    assert_eq!(m.compass, None);
    s.queue_actions(
        1,
        Actions {
            sensor_requests: vec![
                SensorId::Unknown("Foo".into()),
                SensorId::Ir(0),
                SensorId::Ir(1),
                SensorId::Compass,
            ],
            ..Actions::default()
        },
    );
    let out = s.step();
    let m = &out.measures[0].1;
    assert!(m.ir[0].is_some() && m.ir[1].is_some());
    assert_eq!(m.ir[2], None);
    assert_eq!(m.compass, None);
    assert_eq!(out.late_requests_dropped, 1);
    // Known ids always count, even a non-requestable one.
    s.queue_actions(
        1,
        Actions {
            sensor_requests: vec![SensorId::Ground, SensorId::Ground, SensorId::Compass],
            ..Actions::default()
        },
    );
    let m = measures_of(&mut s, 1);
    assert_eq!(m.compass, None);
    assert_eq!(
        m.ground,
        Some(-1),
        "ground is not requestable: always present"
    );
}

#[test]
fn latency_fifo_matches_wire_scenario_07() {
    let mut l = open_lab(10.0, 6.0);
    l.beacons.push(Beacon {
        x: 8.5,
        y: 3.0,
        height: 2.0,
    });
    l.targets.push(Target {
        x: 8.5,
        y: 3.0,
        radius: 1.5,
    });
    l.walls.push(Wall {
        height: 3.0,
        corners: vec![(5.0, 0.0), (5.0, 2.5), (5.4, 2.5), (5.4, 0.0)],
    });
    let params = Parameters {
        beacon_latency: 3,
        compass_latency: 2,
        sim_time: 40,
        ..quiet()
    };
    let mut s = sim(
        l,
        grid(&[
            (2.0, 4.5, 0.0),
            (3.5, 4.5, 90.0),
            (2.0, 1.0, 0.0),
            (8.0, 3.0, 180.0),
        ]),
        params,
    );
    s.queue_registration(1, robot("R2", 2));
    let mut compass = Vec::new();
    let mut beacon = Vec::new();
    for k in 0..6 {
        if k == 1 {
            s.queue_registration(9, Registration::View);
        }
        let m = measures_of(&mut s, 2);
        compass.push(m.compass.unwrap());
        beacon.push(m.beacons[0].reading);
    }
    assert_eq!(compass, vec![0.0, 0.0, 90.0, 90.0, 90.0, 90.0]);
    use BeaconReading::{NotVisible as NV, Visible as V};
    assert_eq!(beacon, vec![NV, NV, NV, V(-107.0), V(-107.0), V(-107.0)]);
    s.queue_view_command(9, ViewCommand::Start);
    s.step();
    let mut seen = Vec::new();
    for _ in 0..9 {
        let out = s.step();
        let (_, m) = &out.measures[0];
        let view = &out.view_robots[0];
        let bearing = match m.beacons[0].reading {
            V(b) => b,
            NV => f64::NAN,
        };
        seen.push((m.time, view.dir_deg, m.compass.unwrap(), bearing));
        if m.time == 2 {
            s.queue_actions(2, motors(-0.1, 0.1));
        }
    }
    let expect = [
        (2, 90.0, 90.0, -107.0),
        (3, 95.7296, 90.0, -107.0),
        (4, 104.324, 90.0, -107.0),
        (5, 114.351, 96.0, -107.0),
        (6, 125.094, 104.0, -112.0),
        (7, 136.195, 114.0, -121.0),
        (8, 147.475, 125.0, -131.0),
        (9, 158.844, 136.0, -142.0),
    ];
    for (want, got) in expect.iter().zip(&seen[1..]) {
        assert_eq!(want.0, got.0);
        assert!((want.1 - got.1).abs() < 0.001, "{want:?} vs {got:?}");
        assert_eq!((want.2, want.3), (got.2, got.3), "{want:?} vs {got:?}");
    }
}

#[test]
fn say_is_heard_strictly_within_eight_units_including_the_speaker() {
    let mut s = sim(
        open_lab(30.0, 8.0),
        grid(&[(2.0, 4.0, 0.0), (9.99, 4.0, 0.0), (10.0, 4.0, 0.0)]),
        quiet(),
    );
    for k in 1..=3 {
        s.queue_registration(k, robot("r", k as u32));
    }
    s.step();
    s.queue_actions(
        1,
        Actions {
            say: Some("hello".into()),
            ..Actions::default()
        },
    );
    let out = s.step();
    let heard: Vec<usize> = out.measures.iter().map(|(_, m)| m.messages.len()).collect();
    assert_eq!(heard, vec![1, 1, 0]);
    assert_eq!(out.measures[0].1.messages[0].from, 1);
    assert_eq!(out.measures[0].1.messages[0].text, "hello");
    let out = s.step();
    assert!(
        out.measures.iter().all(|(_, m)| m.messages.is_empty()),
        "cleared each step"
    );
    s.queue_actions(
        1,
        Actions {
            say: Some("x".repeat(101)),
            ..Actions::default()
        },
    );
    let out = s.step();
    assert!(
        out.measures.iter().all(|(_, m)| m.messages.is_empty()),
        "101 chars ignored"
    );
}

#[test]
fn bad_actions_are_counted_and_the_rest_of_the_queue_is_read() {
    let mut s = sim(open_lab(24.0, 12.0), grid(&[(4.0, 6.0, 0.0)]), quiet());
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(0.0, 0.0));
    s.queue_bad_actions(1);
    s.queue_actions(1, motors(0.1, 0.1));
    let out = s.step();
    assert_eq!(out.bad_actions, 1);
    assert!(!s.pending_actions(1), "the whole queue was read");
    // The action after the bad one applied in this step: 0.1 input gives 0.05 output.
    assert!((pose(&s, 1).0 - 4.05).abs() < 1e-12);
    let out = s.step();
    assert_eq!(out.bad_actions, 0);
    assert!(
        (pose(&s, 1).0 - 4.125).abs() < 1e-12,
        "the input stays 0.1: output 0.075"
    );
    // A queue of nothing but bad datagrams changes nothing and is counted whole.
    s.queue_bad_actions(1);
    s.queue_bad_actions(1);
    let out = s.step();
    assert_eq!(out.bad_actions, 2);
    assert!((pose(&s, 1).0 - (4.125 + 0.0875)).abs() < 1e-12);
}

#[test]
fn removal_and_reset() {
    let mut s = sim(
        open_lab(24.0, 12.0),
        grid(&[(4.0, 6.0, 0.0), (8.0, 6.0, 0.0)]),
        quiet(),
    );
    started(&mut s, &[("a", 1), ("b", 2)]);
    s.queue_view_command(99, ViewCommand::RemoveRobot { id: 1 });
    let out = s.step();
    assert_eq!(out.measures.len(), 2);
    assert_eq!(out.view_robots[0].state, RobotState::Running);
    let out = s.step();
    assert_eq!(out.measures.len(), 1);
    assert_eq!(out.measures[0].0, 2);
    assert_eq!(out.view_robots[0].state, RobotState::Removed);
    s.queue_registration(5, robot("again", 1));
    let out = s.step();
    assert!(matches!(
        out.replies[0].1,
        RegistrationOutcome::Refused { .. }
    ));
    s.queue_view_command(99, ViewCommand::LabReq);
    s.queue_view_command(99, ViewCommand::Reset);
    let out = s.step();
    assert_eq!(out.view_answers.len(), 1);
    assert_eq!(out.restarted_viewers, vec![99]);
    assert!(out.measures.is_empty() && out.view_robots.is_empty());
    assert_eq!((s.time(), s.state()), (0, SimState::Init));
}

#[test]
fn custom_ir_angles_are_used_and_bad_ids_ignored() {
    let mut s = sim(open_lab(6.0, 6.0), grid(&[(3.5, 3.0, 180.0)]), quiet());
    s.queue_registration(
        1,
        Registration::Robot(RobotRegistration {
            name: "a".into(),
            id: 1,
            ir_sensors: vec![
                IrPlacement {
                    id: 3,
                    angle_deg: 0.0,
                },
                IrPlacement {
                    id: 9,
                    angle_deg: 10.0,
                },
            ],
        }),
    );
    let m = measures_of(&mut s, 1);
    // Facing -x: sensor 0 sees the border 3.0 away (0.3); sensor 3 now also faces forward.
    assert_eq!(m.ir[0], Some(0.3));
    assert_eq!(m.ir[3], Some(0.3));
}

#[test]
fn unknown_scoring_is_refused() {
    let config = |scoring| SimConfig {
        lab: open_lab(6.0, 6.0),
        grid: grid(&[(1.0, 1.0, 0.0)]),
        params: quiet(),
        seed: 0,
        scoring,
    };
    let err = Simulator::new(config(8)).unwrap_err();
    assert_eq!(err, ciberrato::sim::SimError::UnsupportedScoring(8));
    for mode in 0..=7 {
        assert!(Simulator::new(config(mode)).is_ok(), "mode {mode}");
    }
}

fn noisy_run(seed: u64) -> Vec<(f64, f64, f64, Measures)> {
    let mut s = Simulator::new(SimConfig {
        lab: open_lab(24.0, 12.0),
        grid: grid(&[(4.0, 6.0, 0.0), (8.0, 3.0, 90.0)]),
        params: Parameters {
            gps: true,
            ..Parameters::default()
        },
        seed,
        scoring: 0,
    })
    .unwrap();
    started(&mut s, &[("a", 1), ("b", 2)]);
    let mut out = Vec::new();
    for t in 0..100 {
        s.queue_actions(1, motors(0.1, 0.12));
        s.queue_actions(2, motors(if t < 50 { 0.15 } else { -0.1 }, 0.1));
        let m = s.step().measures[0].1.clone();
        let (x, y, d) = pose(&s, 1);
        out.push((x, y, d, m));
    }
    out
}

#[test]
fn same_seed_same_run_different_seed_different_run() {
    let a = noisy_run(42);
    let b = noisy_run(42);
    assert_eq!(a, b);
    let c = noisy_run(43);
    assert_ne!(a, c);
    assert_ne!(a.last().unwrap().0, c.last().unwrap().0);
}

#[test]
fn return_starts_at_full_path_ratio_and_timeout_while_returning_costs_fifteen() {
    let mut l = open_lab(16.0, 8.0);
    l.targets.push(Target {
        x: 10.0,
        y: 4.0,
        radius: 1.0,
    });
    let params = Parameters {
        sim_time: 80,
        ..quiet()
    };
    let mut s = sim(l, grid(&[(3.0, 4.0, 0.0)]), params);
    started(&mut s, &[("a", 1)]);
    s.queue_actions(1, motors(0.15, 0.15));
    while pose(&s, 1).0 < 9.6 {
        s.step();
    }
    s.queue_actions(1, motors(0.0, 0.0));
    for _ in 0..10 {
        s.step();
    }
    let led = |visiting: Option<bool>, returning: Option<bool>| Actions {
        visiting_led: visiting,
        returning_led: returning,
        ..Actions::default()
    };
    s.queue_actions(1, led(Some(true), None));
    s.step();
    s.queue_actions(1, led(Some(false), None));
    s.step();
    s.queue_actions(1, led(None, Some(true)));
    let m = measures_of(&mut s, 1);
    let at_return = m.score.unwrap().score;
    assert!(
        at_return == 100 || at_return == 99,
        "P = 0, f = {at_return}"
    );
    assert_eq!(s.robots().next().unwrap().state, RobotState::Returning);
    let mut last = None;
    while s.state() != SimState::Finished {
        let m = measures_of(&mut s, 1);
        last = Some((m.time, m.score.unwrap()));
    }
    let (time, score) = last.unwrap();
    assert_eq!(time, 80);
    assert_eq!(score.score, at_return + 15);
    assert!(score.returning_time > 0);
}

/// Wire scenario 04: R4 starts inside target 0; VisitingLed, then ReturningLed, then EndLed.
#[test]
fn score_sequence_matches_wire_scenario_04() {
    use ciberrato::protocol::files::{load_grid, load_lab, load_parameters};
    let dir = fixtures_dir().join("wire/inputs");
    let mut params = Parameters::default();
    load_parameters(&dir.join("p-score.xml"), &mut params).unwrap();
    let mut s = Simulator::new(SimConfig {
        lab: load_lab(&dir.join("wire-lab.xml")).unwrap(),
        grid: load_grid(&dir.join("wire-grid.xml")).unwrap(),
        params,
        seed: 0,
        scoring: 0,
    })
    .unwrap();
    started(&mut s, &[("R4", 4)]);
    let mut seen = Vec::new();
    for _ in 1..=10 {
        let out = s.step();
        let (_, m) = &out.measures[0];
        let sc = m.score.clone().unwrap();
        let l = m.leds.unwrap();
        let v = &out.view_robots[0];
        seen.push((
            m.time,
            sc.score,
            sc.visited_mask.clone(),
            sc.returning_time,
            sc.arrival_time,
            (l.end, l.returning, l.visiting),
            v.state,
        ));
        let t = m.time;
        let leds = match t {
            2 => Some((None, None, Some(true))),
            3 => Some((None, Some(true), Some(false))),
            6 => Some((Some(true), None, None)),
            _ => None,
        };
        if let Some((end_led, returning_led, visiting_led)) = leds {
            s.queue_actions(
                4,
                Actions {
                    end_led,
                    returning_led,
                    visiting_led,
                    ..Actions::default()
                },
            );
        }
    }
    use RobotState::{Finished as F, Returning as Ret, Running as Run};
    let off = (false, false, false);
    let expected = [
        (1, 200, "0", 0, 1, off, Run),
        (2, 200, "0", 0, 2, off, Run),
        (3, 200, "1", 0, 2, (false, false, true), Run),
        (4, 0, "1", 0, 2, (false, true, false), Run),
        (5, 0, "1", 1, 2, (false, true, false), Ret),
        (6, 0, "1", 2, 2, (false, true, false), Ret),
        (7, 0, "1", 3, 2, (true, true, false), Ret),
        (8, 0, "1", 3, 2, (true, true, false), F),
        (9, 0, "1", 3, 2, (true, true, false), F),
        (10, 0, "1", 3, 2, (true, true, false), F),
    ];
    for (want, got) in expected.iter().zip(&seen) {
        let want = (
            want.0,
            want.1,
            want.2.to_string(),
            want.3,
            want.4,
            want.5,
            want.6,
        );
        assert_eq!(&want, got);
    }
}
