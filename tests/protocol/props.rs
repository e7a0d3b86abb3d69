//! Property tests: every message type survives encode → decode unchanged (for values in the
//! representable domain: `%g` keeps 6 significant digits, so numbers are generated already
//! rounded), and no input, random or mutated from a real datagram, makes a decoder panic.

use std::path::PathBuf;

use ciberrato::protocol::*;
use proptest::collection::vec;
use proptest::option;
use proptest::prelude::*;

use crate::support::fixtures::fixtures_dir;

/// A decimal with at most 6 significant digits, as the f64 nearest to it (what `%g` writes and
/// what reading it back gives).
fn g6() -> impl Strategy<Value = f64> {
    (-999_999i64..=999_999, -8i32..=8)
        .prop_map(|(mantissa, exponent)| format!("{mantissa}e{exponent}").parse::<f64>().unwrap())
}

fn g6_range(low: i64, high: i64, decimals: u32) -> impl Strategy<Value = f64> {
    (low..=high).prop_map(move |k| format!("{k}e-{decimals}").parse::<f64>().unwrap())
}

/// Any client-side number of a realistic magnitude (written in full, so the datagram must still
/// fit the reference's 1023 bytes).
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![-1e6..1e6f64, -1.0..1.0f64, Just(0.0), Just(-0.0)]
}

/// Printable ASCII text without `\r` (XML normalises line ends), as names and messages are.
fn text(max: usize) -> impl Strategy<Value = String> {
    proptest::string::string_regex(&format!("[ -~\n]{{0,{max}}}")).unwrap()
}

fn attribute_text(max: usize) -> impl Strategy<Value = String> {
    proptest::string::string_regex(&format!("[ -~]{{0,{max}}}")).unwrap()
}

fn mask() -> impl Strategy<Value = String> {
    proptest::string::string_regex("[01]{0,8}").unwrap()
}

fn score_report() -> impl Strategy<Value = ScoreReport> {
    (
        i64::from(i32::MIN)..=i64::from(i32::MAX),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        any::<bool>(),
        mask(),
    )
        .prop_map(
            |(score, arrival_time, returning_time, collisions, collision, visited_mask)| {
                ScoreReport {
                    score,
                    arrival_time,
                    returning_time,
                    collisions,
                    collision,
                    visited_mask,
                }
            },
        )
}

fn parameters() -> impl Strategy<Value = Parameters> {
    let counts = (
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
    );
    let latencies = (
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
    );
    let noises = (g6(), g6(), g6(), g6(), g6(), g6());
    let switches = vec(any::<bool>(), 12);
    let rewards = (g6(), g6(), g6(), g6(), g6(), g6());
    let aperture = (0i64..=4_000_000).prop_map(|k| format!("{k}e-6").parse::<f64>().unwrap());
    let paths = (
        option::of(attribute_text(30)),
        option::of(attribute_text(30)),
    );
    (
        counts, latencies, noises, switches, rewards, aperture, paths,
    )
        .prop_map(|(c, l, n, s, r, beacon_aperture, (lab, grid))| Parameters {
            sim_time: c.0,
            cycle_time: c.1,
            key_time: c.2,
            n_beacons: c.3,
            n_requests_per_cycle: c.4,
            obstacle_latency: l.0,
            beacon_latency: l.1,
            ground_latency: l.2,
            compass_latency: l.3,
            collision_latency: l.4,
            compass_noise: n.0,
            beacon_noise: n.1,
            obstacle_noise: n.2,
            motors_noise: n.3,
            gps_lin_noise: n.4,
            gps_dir_noise: n.5,
            gps: s[0],
            beacon_sensor: s[1],
            compass_sensor: s[2],
            score_sensor: s[3],
            show_actions: s[4],
            obstacle_requestable: s[5],
            beacon_requestable: s[6],
            ground_requestable: s[7],
            compass_requestable: s[8],
            collision_requestable: s[9],
            return_time_penalty: r.0,
            arrival_time_penalty: r.1,
            collision_wall_penalty: r.2,
            collision_robot_penalty: r.3,
            target_reward: r.4,
            home_reward: r.5,
            beacon_aperture,
            // Not part of the Reply.
            line_sensor_true_prob: Parameters::default().line_sensor_true_prob,
            lab,
            grid,
        })
}

fn measures() -> impl Strategy<Value = Measures> {
    let head = (
        any::<u32>(),
        option::of(any::<bool>()),
        option::of(g6_range(-180, 180, 0)),
        option::of(any::<i32>()),
        [
            option::of(g6_range(-10, 1000, 1)),
            option::of(g6_range(-10, 1000, 1)),
            option::of(g6_range(-10, 1000, 1)),
            option::of(g6_range(-10, 1000, 1)),
        ],
    );
    let beacons = vec(
        (any::<u32>(), option::of(g6_range(-180, 180, 0))).prop_map(|(id, deg)| BeaconMeasure {
            id,
            reading: deg.map_or(BeaconReading::NotVisible, BeaconReading::Visible),
        }),
        0..4,
    );
    let gps = option::of((g6(), g6(), option::of(g6())).prop_map(|(x, y, dir)| Gps { x, y, dir }));
    let messages = vec(
        (any::<u32>(), text(100)).prop_map(|(from, text)| HeardMessage { from, text }),
        0..3,
    );
    let tail = (
        option::of(any::<[bool; 7]>()),
        option::of(score_report()),
        option::of((any::<bool>(), any::<bool>(), any::<bool>()).prop_map(
            |(end, returning, visiting)| Leds {
                end,
                returning,
                visiting,
            },
        )),
        option::of(
            (any::<bool>(), any::<bool>()).prop_map(|(start, stop)| Buttons { start, stop }),
        ),
    );
    (head, beacons, gps, messages, tail).prop_map(
        |(
            (time, collision, compass, ground, ir),
            beacons,
            gps,
            messages,
            (line_sensor, score, leds, buttons),
        )| Measures {
            time,
            collision,
            compass,
            ground,
            ir,
            beacons,
            gps,
            line_sensor,
            messages,
            score,
            leds,
            buttons,
        },
    )
}

fn robot_state() -> impl Strategy<Value = RobotState> {
    prop_oneof![
        Just(RobotState::Stopped),
        Just(RobotState::Running),
        Just(RobotState::Waiting),
        Just(RobotState::Returning),
        Just(RobotState::Finished),
        Just(RobotState::Removed),
    ]
}

fn view_robot() -> impl Strategy<Value = ViewRobot> {
    (
        attribute_text(20),
        any::<u32>(),
        any::<u32>(),
        score_report(),
        robot_state(),
        g6(),
        g6(),
        g6(),
    )
        .prop_map(|(name, id, time, score, state, x, y, dir_deg)| ViewRobot {
            name,
            id,
            time,
            score,
            state,
            x,
            y,
            dir_deg,
        })
}

/// A lab whose walls are counter-clockwise rectangles and triangles (so none is dropped).
fn lab() -> impl Strategy<Value = Lab> {
    let point = || (g6_range(0, 3000, 1), g6_range(0, 3000, 1));
    let tenths = |k: i64| format!("{k}e-1").parse::<f64>().unwrap();
    let wall = (
        g6_range(0, 100, 1),
        0i64..3000,
        0i64..3000,
        1i64..100,
        1i64..100,
        any::<bool>(),
    )
        .prop_map(move |(height, x, y, w, h, triangle)| {
            let (x0, y0, x1, y1) = (tenths(x), tenths(y), tenths(x + w), tenths(y + h));
            let corners = if triangle {
                vec![(x0, y0), (x1, y0), (x1, y1)]
            } else {
                vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
            };
            Wall { height, corners }
        });
    let beacon =
        (point(), g6_range(0, 100, 1)).prop_map(|((x, y), height)| Beacon { x, y, height });
    let target = (point(), g6_range(1, 50, 1)).prop_map(|((x, y), radius)| Target { x, y, radius });
    (
        attribute_text(20),
        g6_range(1, 5000, 1),
        g6_range(1, 5000, 1),
        vec(beacon, 0..3),
        vec(target, 0..3),
        vec(wall, 0..6),
    )
        .prop_map(|(name, width, height, beacons, targets, walls)| Lab {
            name,
            width,
            height,
            beacons,
            targets,
            walls,
        })
}

fn grid() -> impl Strategy<Value = Grid> {
    vec(
        (g6(), g6(), g6()).prop_map(|(x, y, dir_deg)| GridPosition { x, y, dir_deg }),
        0..6,
    )
    .prop_map(|positions| Grid { positions })
}

fn sim_message() -> impl Strategy<Value = SimMessage> {
    prop_oneof![
        parameters().prop_map(|p| SimMessage::Reply(Reply::Ok(Box::new(p)))),
        Just(SimMessage::Reply(Reply::Refused)),
        measures().prop_map(|m| SimMessage::Measures(Box::new(m))),
        view_robot().prop_map(|r| SimMessage::ViewRobot(Box::new(r))),
        lab().prop_map(|l| SimMessage::Lab(Box::new(l))),
        grid().prop_map(SimMessage::Grid),
        Just(SimMessage::Restart),
    ]
}

fn sensor_id() -> impl Strategy<Value = SensorId> {
    prop_oneof![
        Just(SensorId::Collision),
        Just(SensorId::Ground),
        Just(SensorId::Compass),
        Just(SensorId::Gps),
        Just(SensorId::LineSensor),
        (0u8..4).prop_map(SensorId::Ir),
        any::<u32>().prop_map(SensorId::Beacon),
        proptest::string::string_regex("X[A-Za-z0-9_]{0,8}")
            .unwrap()
            .prop_map(SensorId::Unknown),
    ]
}

fn actions() -> impl Strategy<Value = Actions> {
    (
        option::of(finite()),
        option::of(finite()),
        option::of(any::<bool>()),
        option::of(any::<bool>()),
        option::of(any::<bool>()),
        vec(sensor_id(), 0..6),
        option::of(text(100)),
    )
        .prop_map(
            |(
                left_motor,
                right_motor,
                end_led,
                returning_led,
                visiting_led,
                sensor_requests,
                say,
            )| Actions {
                left_motor,
                right_motor,
                end_led,
                returning_led,
                visiting_led,
                sensor_requests,
                say,
            },
        )
}

fn registration() -> impl Strategy<Value = Registration> {
    prop_oneof![
        (
            attribute_text(30),
            any::<u32>(),
            vec((0u8..4, finite()), 0..5)
        )
            .prop_map(|(name, id, sensors)| {
                Registration::Robot(RobotRegistration {
                    name,
                    id: id % (i32::MAX as u32),
                    ir_sensors: sensors
                        .into_iter()
                        .map(|(id, angle_deg)| IrPlacement { id, angle_deg })
                        .collect(),
                })
            }),
        (attribute_text(30), 0u32..1000, finite())
            .prop_map(|(name, id, height)| Registration::RobotBeacon { name, id, height }),
        Just(Registration::View),
        Just(Registration::Panel),
    ]
}

fn view_command() -> impl Strategy<Value = ViewCommand> {
    prop_oneof![
        Just(ViewCommand::Start),
        Just(ViewCommand::Stop),
        Just(ViewCommand::LabReq),
        Just(ViewCommand::GridReq),
        Just(ViewCommand::Reset),
        (0u32..100_000).prop_map(|id| ViewCommand::RemoveRobot { id }),
    ]
}

fn client_message() -> impl Strategy<Value = ClientMessage> {
    prop_oneof![
        registration().prop_map(ClientMessage::Registration),
        actions().prop_map(|a| ClientMessage::Actions(Box::new(a))),
        view_command().prop_map(ClientMessage::View),
    ]
}

fn real_datagrams() -> Vec<Vec<u8>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(fixtures_dir().join("wire"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    files.sort();
    files.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

#[derive(Debug, Clone)]
enum Mutation {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let byte = prop_oneof![
        any::<u8>(),
        Just(b'<'),
        Just(b'>'),
        Just(b'"'),
        Just(b'/'),
        Just(b'&'),
        Just(0u8)
    ];
    prop_oneof![
        (any::<usize>(), byte.clone()).prop_map(|(i, b)| Mutation::Replace(i, b)),
        (any::<usize>(), byte).prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<usize>().prop_map(Mutation::Delete),
    ]
}

fn mutate(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        let len = bytes.len().max(1);
        match *m {
            Mutation::Replace(i, b) => {
                if !bytes.is_empty() {
                    bytes[i % len] = b;
                }
            }
            Mutation::Insert(i, b) => bytes.insert(i % (bytes.len() + 1), b),
            Mutation::Delete(i) => {
                if !bytes.is_empty() {
                    bytes.remove(i % len);
                }
            }
        }
    }
    bytes
}

fn decode_everything(bytes: &[u8]) {
    let _ = decode_sim(bytes);
    let _ = decode_client(bytes);
    let _ = decode_reply(bytes);
    let _ = decode_measures(bytes);
    let _ = decode_view_robot(bytes);
    let _ = decode_registration(bytes);
    let _ = decode_actions(bytes);
    let _ = decode_view_command(bytes);
    let text = String::from_utf8_lossy(bytes);
    let _ = decode_lab(&text);
    let _ = decode_grid(&text);
    let mut params = Parameters::default();
    let before = params.clone();
    if apply_parameters(&text, &mut params).is_err() {
        assert_eq!(
            params, before,
            "a failed parameter file changed the parameters"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn sim_messages_round_trip(msg in sim_message()) {
        let mut out = Vec::new();
        encode_sim(&msg, &mut out);
        prop_assert_eq!(out.iter().filter(|&&b| b == 0).count(), 1);
        prop_assert_eq!(out.last(), Some(&0));
        let back = decode_sim(&out);
        prop_assert_eq!(back, Ok(msg), "{}", String::from_utf8_lossy(&out));
    }

    #[test]
    fn client_messages_round_trip(msg in client_message()) {
        let mut out = Vec::new();
        encode_client(&msg, &mut out);
        prop_assert!(!out.contains(&0));
        let back = decode_client(&out);
        prop_assert_eq!(back, Ok(msg), "{}", String::from_utf8_lossy(&out));
    }

    #[test]
    fn parameter_files_round_trip(mut params in parameters(), prob in g6_range(0, 1_000_000, 6)) {
        // A parameter file does not carry what the Reply only reports.
        params.show_actions = Parameters::default().show_actions;
        params.n_beacons = Parameters::default().n_beacons;
        params.line_sensor_true_prob = prob;
        let mut out = Vec::new();
        encode_parameters(&params, &mut out);
        let mut read = Parameters::default();
        apply_parameters(std::str::from_utf8(&out).unwrap(), &mut read).unwrap();
        prop_assert_eq!(read, params);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in vec(any::<u8>(), 0..1500)) {
        decode_everything(&bytes);
    }

    #[test]
    fn xmlish_bytes_never_panic(text in proptest::string::string_regex("[<>/=\" a-zA-Z0-9&;!\\[\\]?-]{0,300}").unwrap()) {
        decode_everything(text.as_bytes());
    }

    #[test]
    fn mutated_real_datagrams_never_panic(index in any::<usize>(), mutations in vec(mutation(), 1..8)) {
        let datagrams = real_datagrams();
        let original = datagrams[index % datagrams.len()].clone();
        decode_everything(&mutate(original, &mutations));
    }

    #[test]
    fn mutated_lab_files_never_panic(mutations in vec(mutation(), 1..8)) {
        let lab = std::fs::read(fixtures_dir().join("labs/CiberRato2005/Ciber2005_FinalLab.xml")).unwrap();
        decode_everything(&mutate(lab, &mutations));
    }
}
