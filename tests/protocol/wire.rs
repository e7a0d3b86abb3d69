//! Real datagrams of the reference simulator (`tests/fixtures/wire/`): every `rx` file decodes to the
//! asserted values and re-encodes byte for byte; every `tx` file decodes to the asserted values
//! and our encoding of it decodes to the same value; the deliberately bad ones fail as they must.

use ciberrato::protocol::*;

use crate::support::fixtures::fixtures_dir;

/// Every `.bin` file of the wire directory whose name contains `kind`, sorted.
fn wire_files(kind: &str) -> Vec<(String, Vec<u8>)> {
    let dir = fixtures_dir().join("wire");
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .filter(|(name, _)| name.contains(kind))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    files
}

const OFF: Leds = Leds {
    end: false,
    returning: false,
    visiting: false,
};

fn buttons(start: bool, stop: bool) -> Option<Buttons> {
    Some(Buttons { start, stop })
}

/// The common shape of the captured Measures: Collision, Compass and Ground present, all four IR
/// values, line sensor all 0, LEDs off.
fn measures(time: u32, compass: Option<f64>, ground: i32, ir: [Option<f64>; 4]) -> Measures {
    Measures {
        time,
        collision: Some(false),
        compass,
        ground: Some(ground),
        ir,
        line_sensor: Some([false; 7]),
        leds: Some(OFF),
        buttons: buttons(true, false),
        ..Measures::default()
    }
}

fn beacon(id: u32, deg: f64) -> BeaconMeasure {
    BeaconMeasure {
        id,
        reading: BeaconReading::Visible(deg),
    }
}

fn not_visible(id: u32) -> BeaconMeasure {
    BeaconMeasure {
        id,
        reading: BeaconReading::NotVisible,
    }
}

fn ir(values: [f64; 4]) -> [Option<f64>; 4] {
    values.map(Some)
}

fn score(score: i64, arrival: u32, returning: u32, mask: &str) -> ScoreReport {
    ScoreReport {
        score,
        arrival_time: arrival,
        returning_time: returning,
        collisions: 0,
        collision: false,
        visited_mask: mask.into(),
    }
}

#[allow(clippy::approx_constant)] // the wire value is π rounded to 6 decimals, not π
fn wire_params() -> Parameters {
    Parameters {
        lab: Some("inputs/wire-lab.xml".into()),
        grid: Some("inputs/wire-grid.xml".into()),
        // Written with %f: 6 decimals of π.
        beacon_aperture: 3.141593,
        ..Parameters::default()
    }
}

/// p-base.xml as the Reply reports it.
fn base_params() -> Parameters {
    Parameters {
        sim_time: 40,
        key_time: 30,
        compass_noise: 0.0,
        beacon_noise: 0.0,
        obstacle_noise: 0.0,
        motors_noise: 0.0,
        gps_lin_noise: 0.0,
        gps_dir_noise: 0.0,
        ..wire_params()
    }
}

fn view_robot(
    name: &str,
    id: u32,
    time: u32,
    report: ScoreReport,
    state: RobotState,
    pos: (f64, f64, f64),
) -> SimMessage {
    SimMessage::ViewRobot(Box::new(ViewRobot {
        name: name.into(),
        id,
        time,
        score: report,
        state,
        x: pos.0,
        y: pos.1,
        dir_deg: pos.2,
    }))
}

fn m(measures: Measures) -> SimMessage {
    SimMessage::Measures(Box::new(measures))
}

fn expected_rx(name: &str) -> SimMessage {
    let ok = |p: Parameters| SimMessage::Reply(Reply::Ok(Box::new(p)));
    let r1_t0 = measures(0, Some(0.0), -1, ir([2.0, 0.9, 0.4, 0.7]));
    let on_target = |time, report, leds| {
        m(Measures {
            score: Some(report),
            leds: Some(leds),
            ..measures(time, Some(180.0), 0, ir([0.5, 0.4, 0.4, 0.7]))
        })
    };
    let r2_t3 = measures(3, Some(90.0), -1, ir([1.0, 1.6, 0.7, 0.3]));
    let latency = |compass, reading| {
        m(Measures {
            beacons: vec![reading],
            buttons: buttons(false, true),
            ..measures(0, Some(compass), -1, ir([1.0, 0.7, 0.7, 0.3]))
        })
    };
    let said = HeardMessage {
        from: 1,
        text: "beacon at 12.5 3.0".into(),
    };
    match name {
        "01-register-rx-reply.bin" | "01-register-rx-view-reply.bin" => ok(wire_params()),
        "01-register-rx-refused-dup.bin" | "01-register-rx-refused-id9.bin" => {
            SimMessage::Reply(Reply::Refused)
        }
        "01-register-rx-measures-irsensors.bin" => m(Measures {
            buttons: buttons(false, true),
            ..measures(0, Some(87.0), -1, ir([1.1, 2.1, 0.4, 0.2]))
        }),
        "01-register-rx-view-robot-id0.bin" => view_robot(
            "R0",
            3,
            0,
            score(0, 0, 0, "0"),
            RobotState::Stopped,
            (2.0, 1.0, 0.0),
        ),
        "02-run-rx-measures-t0-stopped.bin" => m(Measures {
            beacons: vec![beacon(0, -13.0)],
            buttons: buttons(false, true),
            ..r1_t0.clone()
        }),
        "02-run-rx-measures-starton.bin" => m(Measures {
            beacons: vec![beacon(0, -13.0)],
            ..r1_t0.clone()
        }),
        "02-run-rx-measures-t1.bin" => m(Measures {
            time: 1,
            beacons: vec![beacon(0, -13.0)],
            ..r1_t0.clone()
        }),
        "02-run-rx-measures-r3-notvisible.bin" => m(Measures {
            beacons: vec![not_visible(0)],
            ..measures(1, Some(0.0), -1, ir([0.5, 0.4, 1.8, 0.7]))
        }),
        "02-run-rx-measures-r2-collision.bin" => m(Measures {
            collision: Some(true),
            beacons: vec![beacon(0, -116.0)],
            ..measures(8, Some(90.0), -1, ir([10.1, 2.5, 2.5, 0.3]))
        }),
        "02-run-rx-measures-simtime-last.bin" => m(Measures {
            beacons: vec![beacon(0, -13.0)],
            ..measures(40, Some(0.0), -1, ir([1.1, 1.2, 0.4, 0.7]))
        }),
        "02-run-rx-measures-simtime-frozen.bin" => m(Measures {
            beacons: vec![beacon(0, -13.0)],
            buttons: buttons(false, false),
            ..measures(40, Some(0.0), -1, ir([1.1, 1.2, 0.4, 0.7]))
        }),
        "03-gps-rx-reply.bin" => ok(Parameters {
            gps: true,
            ..base_params()
        }),
        "03-gps-rx-measures.bin" => m(Measures {
            gps: Some(Gps {
                x: 842.2,
                y: 398.9,
                dir: None,
            }),
            ..measures(1, Some(0.0), -1, ir([0.3, 0.9, 0.3, 0.7]))
        }),
        "04-score-rx-reply.bin" => ok(Parameters {
            score_sensor: true,
            ..base_params()
        }),
        "04-score-rx-measures-t1.bin" => on_target(1, score(200, 1, 0, "0"), OFF),
        "04-score-rx-measures-visitingled.bin" => on_target(
            3,
            score(200, 2, 0, "1"),
            Leds {
                visiting: true,
                ..OFF
            },
        ),
        "04-score-rx-measures-returningled.bin" => on_target(
            4,
            score(0, 2, 0, "1"),
            Leds {
                returning: true,
                ..OFF
            },
        ),
        "04-score-rx-measures-endled.bin" => on_target(
            7,
            score(0, 2, 3, "1"),
            Leds {
                end: true,
                returning: true,
                visiting: false,
            },
        ),
        "04-score-rx-view-robot-finished.bin" => view_robot(
            "R4",
            4,
            8,
            score(0, 2, 3, "1"),
            RobotState::Finished,
            (8.0, 3.0, 180.0),
        ),
        "05-say-rx-measures-r1-message.bin" => m(Measures {
            messages: vec![said],
            ..measures(3, Some(0.0), -1, ir([2.0, 0.9, 0.3, 0.7]))
        }),
        "05-say-rx-measures-r2-message.bin" => m(Measures {
            messages: vec![said],
            ..r2_t3.clone()
        }),
        "05-say-rx-measures-r2-say101.bin" => m(Measures { time: 6, ..r2_t3 }),
        "06-requests-rx-reply.bin" => ok(Parameters {
            n_requests_per_cycle: 2,
            obstacle_requestable: true,
            compass_requestable: true,
            ..base_params()
        }),
        "06-requests-rx-measures-norequest.bin" => m(measures(1, None, -1, [None; 4])),
        "06-requests-rx-measures-requested.bin" => {
            m(measures(3, Some(0.0), -1, [Some(0.3), None, None, None]))
        }
        "06-requests-rx-measures-3requests.bin" => {
            m(measures(6, None, -1, [Some(0.3), Some(0.9), None, None]))
        }
        "07-latency-rx-measures-1st.bin" => latency(0.0, not_visible(0)),
        "07-latency-rx-measures-3rd.bin" => latency(90.0, not_visible(0)),
        "07-latency-rx-measures-4th.bin" => latency(90.0, beacon(0, -107.0)),
        "08-beacons-rx-reply.bin" => ok(Parameters {
            beacon_sensor: true,
            n_beacons: 2,
            lab: Some("inputs/Ciber2006_Manga3Lab.xml".into()),
            grid: Some("inputs/Ciber2006_Manga3Grid.xml".into()),
            ..base_params()
        }),
        "08-beacons-rx-measures.bin" => m(Measures {
            beacons: vec![not_visible(0), beacon(1, -24.0)],
            buttons: buttons(false, true),
            ..measures(0, Some(0.0), -1, ir([1.0, 1.1, 0.7, 0.9]))
        }),
        "09-view-rx-lab.bin" => SimMessage::Lab(Box::new(Lab {
            name: "wire-tiny".into(),
            width: 10.0,
            height: 6.0,
            beacons: vec![Beacon {
                x: 8.5,
                y: 3.0,
                height: 2.0,
            }],
            targets: vec![Target {
                x: 8.5,
                y: 3.0,
                radius: 1.5,
            }],
            walls: vec![Wall {
                height: 3.0,
                corners: vec![(5.4, 0.0), (5.4, 2.5), (5.0, 2.5), (5.0, 0.0)],
            }],
        })),
        "09-view-rx-grid.bin" => SimMessage::Grid(Grid {
            positions: [
                (2.0, 4.5, 0.0),
                (3.5, 4.5, 90.0),
                (2.0, 1.0, 0.0),
                (8.0, 3.0, 180.0),
            ]
            .map(|(x, y, dir_deg)| GridPosition { x, y, dir_deg })
            .to_vec(),
        }),
        "09-view-rx-robot-running.bin" => view_robot(
            "R1",
            1,
            1,
            score(200, 1, 0, "0"),
            RobotState::Running,
            (2.0, 4.5, 0.0),
        ),
        "09-view-rx-robot-removed.bin" => view_robot(
            "R1",
            1,
            5,
            score(200, 4, 0, "0"),
            RobotState::Removed,
            (2.0, 4.5, 0.0),
        ),
        other => panic!("no expectation for {other}: add one"),
    }
}

#[test]
fn every_rx_datagram_decodes_to_its_values_and_reencodes_byte_for_byte() {
    for (name, bytes) in wire_files("-rx-") {
        let decoded = decode_sim(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(decoded, expected_rx(&name), "{name}");
        let mut out = Vec::new();
        encode_sim(&decoded, &mut out);
        assert_eq!(
            String::from_utf8_lossy(&out),
            String::from_utf8_lossy(&bytes),
            "{name}"
        );
        assert_eq!(out, bytes, "{name}");
        // The per-type decoders agree with decode_sim.
        match &decoded {
            SimMessage::Reply(reply) => assert_eq!(&decode_reply(&bytes).unwrap(), reply),
            SimMessage::Measures(m) => assert_eq!(&decode_measures(&bytes).unwrap(), &**m),
            SimMessage::ViewRobot(r) => assert_eq!(&decode_view_robot(&bytes).unwrap(), &**r),
            _ => {}
        }
    }
}

#[test]
fn the_reply_without_files_is_the_spec_text() {
    let mut out = Vec::new();
    encode_reply(&Reply::Ok(Box::default()), &mut out);
    let wire = std::fs::read(fixtures_dir().join("wire/01-register-rx-reply.bin")).unwrap();
    let text = String::from_utf8(wire).unwrap();
    let without_paths = text.replace(
        "\n\t\tLab=\"inputs/wire-lab.xml\"\n\t\tGrid=\"inputs/wire-grid.xml\"",
        "",
    );
    assert_eq!(String::from_utf8(out).unwrap(), without_paths);
}

fn actions(left: f64, right: f64) -> Actions {
    Actions {
        left_motor: Some(left),
        right_motor: Some(right),
        ..Actions::default()
    }
}

fn robot(name: &str, id: u32) -> ClientMessage {
    ClientMessage::Registration(Registration::Robot(RobotRegistration {
        name: name.into(),
        id,
        ir_sensors: Vec::new(),
    }))
}

fn a(actions: Actions) -> ClientMessage {
    ClientMessage::Actions(Box::new(actions))
}

fn expected_tx(name: &str) -> Result<ClientMessage, DecodeError> {
    Ok(match name {
        "01-register-tx-robot.bin" => robot("R1", 1),
        "01-register-tx-robot-dup.bin" => robot("R1dup", 1),
        "01-register-tx-robot-id0.bin" => robot("R0", 0),
        "01-register-tx-robot-id9.bin" => robot("R9", 9),
        "01-register-tx-robot-irsensors.bin" => {
            ClientMessage::Registration(Registration::Robot(RobotRegistration {
                name: "R2".into(),
                id: 2,
                ir_sensors: [0.0, 90.0, -90.0, 180.0]
                    .iter()
                    .enumerate()
                    .map(|(i, &angle_deg)| IrPlacement {
                        id: i as u8,
                        angle_deg,
                    })
                    .collect(),
            }))
        }
        "01-register-tx-view.bin" => ClientMessage::Registration(Registration::View),
        "02-run-tx-view-start.bin" => ClientMessage::View(ViewCommand::Start),
        "02-run-tx-actions-fullspeed.bin" => a(actions(0.15, 0.15)),
        "10-bad-tx-actions-good.bin" => a(actions(0.1, 0.1)),
        "04-score-tx-actions-endled.bin" => a(Actions {
            end_led: Some(true),
            ..actions(0.0, 0.0)
        }),
        "04-score-tx-actions-visitingled.bin" => a(Actions {
            visiting_led: Some(true),
            ..actions(0.0, 0.0)
        }),
        "04-score-tx-actions-returningled.bin" => a(Actions {
            visiting_led: Some(false),
            returning_led: Some(true),
            ..actions(0.0, 0.0)
        }),
        "05-say-tx-actions-say.bin" => a(Actions {
            say: Some("beacon at 12.5 3.0".into()),
            ..actions(0.0, 0.0)
        }),
        "05-say-tx-actions-say101.bin" => a(Actions {
            say: Some(format!("{}X", "0123456789".repeat(10))),
            ..actions(0.0, 0.0)
        }),
        "06-requests-tx-actions-3requests.bin" => a(Actions {
            sensor_requests: vec![SensorId::Ir(0), SensorId::Ir(1), SensorId::Compass],
            ..Actions::default()
        }),
        "06-requests-tx-actions-requests.bin" => a(Actions {
            sensor_requests: vec![SensorId::Ir(0), SensorId::Compass],
            ..actions(0.0, 0.0)
        }),
        "09-view-tx-labreq.bin" => ClientMessage::View(ViewCommand::LabReq),
        "09-view-tx-gridreq.bin" => ClientMessage::View(ViewCommand::GridReq),
        "09-view-tx-remove.bin" => ClientMessage::View(ViewCommand::RemoveRobot { id: 1 }),
        "10-bad-tx-actions-2000bytes.bin" | "10-bad-tx-actions-2000bytes-padded.bin" => {
            return Err(DecodeError::TooLarge {
                len: 2000,
                limit: 1023,
            });
        }
        "10-bad-tx-view-start-70bytes.bin" => {
            return Err(DecodeError::TooLarge { len: 70, limit: 63 });
        }
        "10-bad-tx-actions-unknown-element.bin" => {
            return Err(DecodeError::UnknownElement {
                parent: "Actions".into(),
                element: "Foo".into(),
            });
        }
        "10-bad-tx-actions-malformed.bin" | "10-bad-tx-register-malformed.bin" => {
            // Checked separately: the message of a malformed-XML error is quick-xml's.
            return Err(DecodeError::Empty);
        }
        other => panic!("no expectation for {other}: add one"),
    })
}

#[test]
fn every_tx_datagram_decodes_to_its_values_and_our_encoding_agrees() {
    for (name, bytes) in wire_files("-tx-") {
        let decoded = decode_client(&bytes);
        match expected_tx(&name) {
            Ok(want) => {
                let decoded = decoded.unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!(decoded, want, "{name}");
                let mut out = Vec::new();
                encode_client(&decoded, &mut out);
                assert!(!out.contains(&0), "{name}: no NUL");
                assert_eq!(decode_client(&out).unwrap(), want, "{name}");
            }
            Err(DecodeError::Empty) => {
                let err = decoded.unwrap_err();
                assert!(
                    matches!(err, DecodeError::Xml { offset, .. } if offset <= bytes.len()),
                    "{name}: {err:?}"
                );
            }
            Err(want) => assert_eq!(decoded.unwrap_err(), want, "{name}"),
        }
    }
}

#[test]
fn oversized_datagrams_behave_as_truncated_by_the_reference() {
    let dir = fixtures_dir().join("wire");
    let padded = std::fs::read(dir.join("10-bad-tx-actions-2000bytes-padded.bin")).unwrap();
    assert_eq!(
        decode_actions(&padded[..MAX_CLIENT_DATAGRAM]).unwrap(),
        actions(0.05, 0.05)
    );
    let cut = std::fs::read(dir.join("10-bad-tx-actions-2000bytes.bin")).unwrap();
    assert!(matches!(
        decode_actions(&cut[..MAX_CLIENT_DATAGRAM]),
        Err(DecodeError::Xml { .. })
    ));
    let start = std::fs::read(dir.join("10-bad-tx-view-start-70bytes.bin")).unwrap();
    assert!(matches!(
        decode_view_command(&start[..MAX_VIEW_COMMAND]),
        Err(DecodeError::Xml { .. })
    ));
    let exact = std::fs::read(dir.join("02-run-tx-actions-fullspeed.bin")).unwrap();
    assert_eq!(decode_actions(&exact).unwrap(), actions(0.15, 0.15));
}

#[test]
fn exact_client_encodings() {
    let mut out = Vec::new();
    encode_actions(&actions(0.15, 0.15), &mut out);
    assert_eq!(out, b"<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\"/>");
    out.clear();
    encode_client(&robot("R1", 1), &mut out);
    let wire = std::fs::read(fixtures_dir().join("wire/01-register-tx-robot.bin")).unwrap();
    assert_eq!(out, wire[..wire.len() - 1]);
    out.clear();
    encode_view_command(&ViewCommand::RemoveRobot { id: 1 }, &mut out);
    let wire = std::fs::read(fixtures_dir().join("wire/09-view-tx-remove.bin")).unwrap();
    assert_eq!(out, wire[..wire.len() - 1]);
}
