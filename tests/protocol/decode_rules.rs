//! The decoding rules one by one: what real peers send is tolerated, client input follows the
//! reference reader, simulator output is strict, and bad input gives the right typed error.

use ciberrato::protocol::*;

fn actions(text: &str) -> Result<Actions, DecodeError> {
    decode_actions(text.as_bytes())
}

const MEASURES: &str = "<Measures Time=\"5\"><Sensors Compass=\"-91\"/></Measures>";

#[test]
fn datagram_framing_is_tolerated() {
    let want = decode_measures(MEASURES.as_bytes()).unwrap();
    assert_eq!(want.time, 5);
    assert_eq!(want.compass, Some(-91.0));
    for framed in [
        format!("{MEASURES}\0"),
        format!("{MEASURES}\0\0\0"),
        format!("{MEASURES} \r\n\t\0"),
        format!("{MEASURES}\0<garbage after the NUL"),
        format!("\r\n{MEASURES}\r\n"),
    ] {
        assert_eq!(
            decode_measures(framed.as_bytes()).unwrap(),
            want,
            "{framed:?}"
        );
    }
    assert_eq!(decode_sim(b""), Err(DecodeError::Empty));
    assert_eq!(decode_sim(b"\0\0"), Err(DecodeError::Empty));
    assert_eq!(decode_client(b" \r\n"), Err(DecodeError::Empty));
    assert!(matches!(
        decode_sim(b"<Measures Time=\"1\"/>\xff"),
        Err(DecodeError::NotUtf8 { offset: 20 })
    ));
}

#[test]
fn simulator_output_tolerances() {
    let text = "<Measures Time=\" 7 \" Extra=\"x\">\r\n<Sensors Ground=\"2\" Compass=\"12,5\" Collision=\"Yes\">\r\n\
                <Future Thing=\"1\"><IRSensor Id=\"9\" Value=\"bad\"/></Future>\
                <IRSensor Value=\"0,8\" Id=\"3\"/>\
                <Score VisitedMask=\"01\" Collision=\"True\" Collisions=\"2\" ReturningTime=\"0\" ArrivalTime=\"9\" Score=\"4294967291\"/>\
                </Sensors><Unknown/></Measures>";
    let m = decode_measures(text.as_bytes()).unwrap();
    assert_eq!(m.time, 7);
    assert_eq!(
        (m.collision, m.compass, m.ground),
        (Some(true), Some(12.5), Some(2))
    );
    assert_eq!(m.ir, [None, None, None, Some(0.8)]);
    let score = m.score.unwrap();
    assert_eq!(score.score, -5);
    assert_eq!(
        (score.arrival_time, score.collisions, score.collision),
        (9, 2, true)
    );
    assert_eq!(score.visited_mask, "01");
    assert_eq!((m.leds, m.buttons), (None, None));

    let reply = decode_reply(b"<Reply Status=\"Ok\"><Parameters ShowActions=\"True\" SimTime=\"10\" CollisionLatency=\"3\"/></Reply>").unwrap();
    let Reply::Ok(p) = reply else { panic!() };
    assert_eq!(
        (p.sim_time, p.show_actions, p.collision_latency),
        (10, true, 3)
    );
    assert_eq!(
        decode_reply(b"<Reply Status=\"Busy\"/>").unwrap(),
        Reply::Refused
    );
    assert_eq!(decode_sim(b"<Restart/>\0").unwrap(), SimMessage::Restart);
}

#[test]
fn simulator_output_is_strict_about_values() {
    let bad = |text: &str, element: &str, attribute: &str, value: &str| {
        assert_eq!(
            decode_sim(text.as_bytes()),
            Err(DecodeError::BadValue {
                element: element.into(),
                attribute: attribute.into(),
                value: value.into()
            }),
            "{text}"
        );
    };
    bad("<Measures Time=\"x\"/>", "Measures", "Time", "x");
    bad(
        "<Measures Time=\"1\"><Sensors Compass=\"north\"/></Measures>",
        "Sensors",
        "Compass",
        "north",
    );
    bad(
        "<Measures Time=\"1\"><Sensors Collision=\"Maybe\"/></Measures>",
        "Sensors",
        "Collision",
        "Maybe",
    );
    bad(
        "<Measures Time=\"1\"><Sensors><IRSensor Id=\"4\" Value=\"1\"/></Sensors></Measures>",
        "IRSensor",
        "Id",
        "4",
    );
    bad(
        "<Measures Time=\"1\"><Sensors><LineSensor Value=\"00111\"/></Sensors></Measures>",
        "LineSensor",
        "Value",
        "00111",
    );
    bad(
        "<Measures Time=\"1\"><Leds EndLed=\"on\"/></Measures>",
        "Leds",
        "EndLed",
        "on",
    );
    bad(
        "<Measures Time=\"1\"><Sensors><BeaconSensor Id=\"0\" Value=\"inf\"/></Sensors></Measures>",
        "BeaconSensor",
        "Value",
        "inf",
    );
    bad(
        "<Robot Id=\"1\" State=\"Dancing\"><Position X=\"1\" Y=\"1\" Dir=\"0\"/></Robot>",
        "Robot",
        "State",
        "Dancing",
    );
    bad(
        "<Reply Status=\"Ok\"><Parameters GPS=\"Maybe\"/></Reply>",
        "Parameters",
        "GPS",
        "Maybe",
    );
    assert_eq!(
        decode_sim(b"<Measures/>"),
        Err(DecodeError::MissingAttribute {
            element: "Measures",
            attribute: "Time"
        })
    );
    assert!(matches!(
        decode_sim(b"<Measures Time=\"1\">"),
        Err(DecodeError::Xml { .. })
    ));
    assert!(matches!(
        decode_sim(b"<Measures Time=\"1\"/><Measures Time=\"2\"/>"),
        Err(DecodeError::Xml { .. })
    ));
    assert!(matches!(
        decode_sim(b"<Measures Time=\"1\"/>trailing"),
        Err(DecodeError::TrailingContent { .. })
    ));
    assert_eq!(
        decode_sim(b"<Hello/>"),
        Err(DecodeError::UnexpectedRoot("Hello".into()))
    );
}

#[test]
fn client_numbers_and_leds_follow_the_reference_reader() {
    let a = actions("<Actions LeftMotor=\"abc\" RightMotor=\" 0,15 \" EndLed=\"on\" ReturningLed=\"On\" VisitingLed=\"Yes\" Foo=\"1\"/>").unwrap();
    assert_eq!(a.left_motor, Some(0.0));
    assert_eq!(a.right_motor, Some(0.15));
    assert_eq!(
        (a.end_led, a.returning_led, a.visiting_led),
        (Some(false), Some(true), Some(false))
    );
    assert_eq!(a.say, None);
    assert!(a.sensor_requests.is_empty());

    let r = decode_registration(b"<Robot Id=\"1.0\" Name=\"x\"/>").unwrap();
    let Registration::Robot(r) = r else { panic!() };
    assert_eq!((r.id, r.name.as_str()), (0, "x"));
    let Registration::Robot(r) =
        decode_registration(b"<Robot Name=\"n\" Id=\"-3\"></Robot>").unwrap()
    else {
        panic!()
    };
    assert_eq!(r.id, 0);
    assert_eq!(
        decode_registration(b"<RobotBeacon Name=\"b\" Id=\"2\" Height=\"x\"/>").unwrap(),
        Registration::RobotBeacon {
            name: "b".into(),
            id: 2,
            height: 0.0
        }
    );
    assert_eq!(
        decode_registration(b"<Panel/>").unwrap(),
        Registration::Panel
    );
}

#[test]
fn sensor_requests_in_attribute_order() {
    let a = actions("<Actions><SensorRequests Compass=\"Yes\" IRSensor3=\"Yes\" IRSensor4=\"Yes\" Beacon12=\"Yes\" \
                     Ground=\"yes\" GPS=\"Yes\" LineSensor=\"Yes\" Collision=\"Yes\" Wheel=\"Yes\" Beacon=\"Yes\"/></Actions>").unwrap();
    assert_eq!(
        a.sensor_requests,
        vec![
            SensorId::Compass,
            SensorId::Ir(3),
            SensorId::Unknown("IRSensor4".into()),
            SensorId::Beacon(12),
            SensorId::Gps,
            SensorId::LineSensor,
            SensorId::Collision,
            SensorId::Unknown("Wheel".into()),
            SensorId::Unknown("Beacon".into()),
        ]
    );
    // Alone as the root element.
    assert_eq!(
        actions("<SensorRequests Ground=\"Yes\"/>")
            .unwrap()
            .sensor_requests,
        vec![SensorId::Ground]
    );
    assert_eq!(actions("<Say>hi</Say>").unwrap().say.as_deref(), Some("hi"));
}

#[test]
fn say_text_is_all_character_data_inside_say() {
    let a = actions("<Actions><Say>a &amp; <![CDATA[<b>]]> c</Say>  \r\n</Actions>").unwrap();
    assert_eq!(a.say.as_deref(), Some("a & <b> c"));
    let a = actions("<Actions><Say><![CDATA[x]]]]><![CDATA[>y]]></Say></Actions>").unwrap();
    assert_eq!(a.say.as_deref(), Some("x]]>y"));
    let a = actions("<Actions><Say>first</Say><Say>second</Say></Actions>").unwrap();
    assert_eq!(a.say.as_deref(), Some("second"));
}

#[test]
fn client_structure_errors() {
    assert_eq!(
        actions("<Actions><Foo/></Actions>"),
        Err(DecodeError::UnknownElement {
            parent: "Actions".into(),
            element: "Foo".into()
        })
    );
    assert_eq!(
        actions("<Actions><SensorRequests><Bar/></SensorRequests></Actions>"),
        Err(DecodeError::UnknownElement {
            parent: "Actions".into(),
            element: "Bar".into()
        })
    );
    assert_eq!(
        actions("<Foo/>"),
        Err(DecodeError::UnexpectedRoot("Foo".into()))
    );
    assert!(matches!(
        actions("<Actions/><Actions/>"),
        Err(DecodeError::Xml { .. })
    ));
    assert!(matches!(
        actions("<Actions LeftMotor=\"0\"></Say>"),
        Err(DecodeError::Xml { .. })
    ));
    assert_eq!(
        decode_registration(b"<Robot Name=\"a\"><Wheel/></Robot>"),
        Err(DecodeError::UnknownElement {
            parent: "Robot".into(),
            element: "Wheel".into()
        })
    );
    assert_eq!(
        decode_registration(
            b"<RobotBeacon Name=\"a\"><IRSensor Id=\"0\" Angle=\"1\"/></RobotBeacon>"
        ),
        Err(DecodeError::UnknownElement {
            parent: "RobotBeacon".into(),
            element: "IRSensor".into()
        })
    );
    assert_eq!(
        decode_registration(b"<IRSensor Id=\"0\" Angle=\"1\"/>"),
        Err(DecodeError::UnexpectedRoot("IRSensor".into()))
    );
}

#[test]
fn ir_sensor_placements() {
    let Registration::Robot(r) = decode_registration(
        b"<Robot Name=\"r\" Id=\"2\"><IRSensor Id=\"1\"/><IRSensor Angle=\"5\"/><IRSensor Id=\"3\" Angle=\"-45.5\"/><IRSensor Id=\"x\" Angle=\"7\"/></Robot>",
    )
    .unwrap() else {
        panic!()
    };
    assert_eq!(
        r.ir_sensors,
        vec![
            IrPlacement {
                id: 3,
                angle_deg: -45.5
            },
            IrPlacement {
                id: 0,
                angle_deg: 7.0
            }
        ]
    );
    assert_eq!(
        decode_registration(b"<Robot Name=\"r\"><IRSensor Id=\"4\" Angle=\"0\"/></Robot>"),
        Err(DecodeError::BadValue {
            element: "IRSensor".into(),
            attribute: "Id".into(),
            value: "4".into()
        })
    );
}

#[test]
fn viewer_commands() {
    assert_eq!(
        decode_view_command(b"<Reset/>").unwrap(),
        ViewCommand::Reset
    );
    assert_eq!(
        decode_view_command(b"<Stop/>\n\0").unwrap(),
        ViewCommand::Stop
    );
    assert_eq!(
        decode_client(b"<Robot Id=\"3\" Removed=\"Yes\"/>").unwrap(),
        ClientMessage::View(ViewCommand::RemoveRobot { id: 3 })
    );
    assert_eq!(
        decode_client(b"<Robot Id=\"3\" Removed=\"yes\"/>"),
        Err(DecodeError::BadValue {
            element: "Robot".into(),
            attribute: "Removed".into(),
            value: "yes".into()
        })
    );
    assert_eq!(
        decode_view_command(b"<Robot Id=\"3\"/>"),
        Err(DecodeError::MissingAttribute {
            element: "Robot",
            attribute: "Removed"
        })
    );
    assert_eq!(
        decode_view_command(b"<Start><Stop/></Start>"),
        Err(DecodeError::UnknownElement {
            parent: "Start".into(),
            element: "Stop".into()
        })
    );
    assert_eq!(
        decode_view_command(b"<Go/>"),
        Err(DecodeError::UnexpectedRoot("Go".into()))
    );
    let long = format!("<Start{}/>", " ".repeat(60));
    assert_eq!(
        decode_view_command(long.as_bytes()),
        Err(DecodeError::TooLarge { len: 68, limit: 63 })
    );
}

#[test]
fn client_encoding_escapes_and_splits() {
    let a = Actions {
        left_motor: Some(-0.0),
        right_motor: Some(1e-7),
        sensor_requests: vec![
            SensorId::Compass,
            SensorId::Compass,
            SensorId::Unknown("bad name".into()),
            SensorId::Beacon(2),
        ],
        say: Some("a]]>b".into()),
        ..Actions::default()
    };
    let mut out = Vec::new();
    encode_actions(&a, &mut out);
    assert_eq!(
        String::from_utf8(out.clone()).unwrap(),
        "<Actions LeftMotor=\"0\" RightMotor=\"0.0000001\"><SensorRequests Compass=\"Yes\"/>\
         <SensorRequests Compass=\"Yes\" Beacon2=\"Yes\"/><Say><![CDATA[a]]]]><![CDATA[>b]]></Say></Actions>"
    );
    let back = decode_actions(&out).unwrap();
    assert_eq!(
        back.sensor_requests,
        vec![SensorId::Compass, SensorId::Compass, SensorId::Beacon(2)]
    );
    assert_eq!(back.say.as_deref(), Some("a]]>b"));

    let mut out = Vec::new();
    encode_registration(
        &Registration::Robot(RobotRegistration {
            name: "<\"&'>".into(),
            id: 2,
            ir_sensors: vec![IrPlacement {
                id: 1,
                angle_deg: 60.0,
            }],
        }),
        &mut out,
    );
    assert_eq!(
        String::from_utf8(out.clone()).unwrap(),
        "<Robot Name=\"&lt;&quot;&amp;&apos;&gt;\" Id=\"2\"><IRSensor Id=\"1\" Angle=\"60\"/></Robot>"
    );
    let Registration::Robot(r) = decode_registration(&out).unwrap() else {
        panic!()
    };
    assert_eq!(r.name, "<\"&'>");
}

#[test]
fn negative_scores_are_written_unsigned() {
    let robot = ViewRobot {
        name: "r".into(),
        id: 1,
        time: 3,
        score: ScoreReport {
            score: -5,
            ..ScoreReport::default()
        },
        state: RobotState::Waiting,
        x: 1.0,
        y: 2.0,
        dir_deg: -45.1,
    };
    let mut out = Vec::new();
    encode_view_robot(&robot, &mut out);
    let text = String::from_utf8(out.clone()).unwrap();
    assert!(text.contains("Score=\"4294967291\""), "{text}");
    assert!(text.contains("State=\"Waiting\""), "{text}");
    assert_eq!(decode_view_robot(&out).unwrap(), robot);
}
