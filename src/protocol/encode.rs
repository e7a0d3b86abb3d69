//! Encoding of datagrams, both directions. Every function APPENDS to `out`.
//!
//! Simulator → client messages are written in the exact layout of the reference simulator (tabs,
//! newlines, attribute order, C `%g` numbers) followed by exactly one NUL. Client → simulator
//! messages are compact one-line XML as libRobSock and pClient send them, with numbers in the
//! shortest round-trip decimal form (never exponent notation) and no NUL.

use super::files::{encode_grid, encode_lab, write_escaped};
use super::number::{write_f6, write_g, write_i64, write_shortest, write_u64};
use super::types::*;

/// Append `LEAD NAME="VALUE"`, `value` writing VALUE (`lead` is the separator before the name).
pub fn write_attribute(
    out: &mut Vec<u8>,
    lead: &[u8],
    name: &str,
    value: impl FnOnce(&mut Vec<u8>),
) {
    out.extend_from_slice(lead);
    out.extend_from_slice(name.as_bytes());
    out.extend_from_slice(b"=\"");
    value(out);
    out.push(b'"');
}

fn attr_g(out: &mut Vec<u8>, name: &str, value: f64) {
    write_attribute(out, b" ", name, |out| write_g(out, value));
}

fn attr_u(out: &mut Vec<u8>, name: &str, value: u32) {
    write_attribute(out, b" ", name, |out| write_u64(out, u64::from(value)));
}

fn attr_str(out: &mut Vec<u8>, name: &str, value: &str) {
    write_attribute(out, b" ", name, |out| write_escaped(out, value));
}

fn attr_shortest(out: &mut Vec<u8>, name: &str, value: f64) {
    write_attribute(out, b" ", name, |out| write_shortest(out, value));
}

fn on_off(value: bool) -> &'static str {
    if value { "On" } else { "Off" }
}

fn true_false(value: bool) -> &'static str {
    if value { "True" } else { "False" }
}

/// A score as the reference prints it with `%u`: negative values wrap to 2³² − x.
fn write_wrapped_score(out: &mut Vec<u8>, score: i64) {
    if score < 0 && score >= i64::from(i32::MIN) {
        write_u64(out, (score + (1i64 << 32)) as u64);
    } else {
        write_i64(out, score);
    }
}

/// Append `text` as CDATA; a `]]>` inside is split across two sections.
fn write_cdata(out: &mut Vec<u8>, text: &str) {
    out.extend_from_slice(b"<![CDATA[");
    let mut rest = text;
    while let Some(i) = rest.find("]]>") {
        out.extend_from_slice(rest.get(..i + 2).unwrap_or(rest).as_bytes());
        out.extend_from_slice(b"]]><![CDATA[");
        rest = rest.get(i + 2..).unwrap_or("");
    }
    out.extend_from_slice(rest.as_bytes());
    out.extend_from_slice(b"]]>");
}

// ---------------------------------------------------------------------------------------------
// Simulator → client

/// Encode a simulator → client message, in the reference layout, followed by one NUL.
pub fn encode_sim(msg: &SimMessage, out: &mut Vec<u8>) {
    match msg {
        SimMessage::Reply(reply) => encode_reply(reply, out),
        SimMessage::Measures(measures) => encode_measures(measures, out),
        SimMessage::ViewRobot(robot) => encode_view_robot(robot, out),
        SimMessage::Lab(lab) => {
            encode_lab(lab, out);
            out.push(0);
        }
        SimMessage::Grid(grid) => {
            encode_grid(grid, out);
            out.push(0);
        }
        SimMessage::Restart => out.extend_from_slice(b"<Restart/>\0"),
    }
}

/// The Reply (spec §1.5) with its exact line breaks (some lines end with a space), plus NUL.
pub fn encode_reply(reply: &Reply, out: &mut Vec<u8>) {
    let p = match reply {
        Reply::Refused => {
            out.extend_from_slice(b"<Reply Status=\"Refused\"></Reply>\n\0");
            return;
        }
        Reply::Ok(p) => p,
    };
    out.extend_from_slice(b"<Reply Status=\"Ok\">\n\t");
    encode_parameters_element(p, out);
    out.extend_from_slice(b"\n</Reply>\n\0");
}

/// The `<Parameters .../>` element exactly as the reference's Reply lays it out (also the
/// log file's copy).
pub fn encode_parameters_element(p: &Parameters, out: &mut Vec<u8>) {
    out.extend_from_slice(b"<Parameters");
    attr_u(out, "SimTime", p.sim_time);
    attr_u(out, "CycleTime", p.cycle_time);
    out.extend_from_slice(b"\n\t\t");
    out.extend_from_slice(b"CompassNoise=\"");
    write_g(out, p.compass_noise);
    out.push(b'"');
    attr_g(out, "BeaconNoise", p.beacon_noise);
    attr_g(out, "ObstacleNoise", p.obstacle_noise);
    out.extend_from_slice(b"\n\t\tMotorsNoise=\"");
    write_g(out, p.motors_noise);
    out.push(b'"');
    attr_u(out, "KeyTime", p.key_time);
    out.extend_from_slice(b"\n\t\tGPS=\"");
    out.extend_from_slice(on_off(p.gps).as_bytes());
    out.push(b'"');
    attr_g(out, "GPSLinNoise", p.gps_lin_noise);
    attr_g(out, "GPSDirNoise", p.gps_dir_noise);
    out.extend_from_slice(b" \n\t\tBeaconSensor=\"");
    out.extend_from_slice(on_off(p.beacon_sensor).as_bytes());
    out.extend_from_slice(b"\" \n\t\tCompassSensor=\"");
    out.extend_from_slice(on_off(p.compass_sensor).as_bytes());
    out.extend_from_slice(b"\" \n\t\tScoreSensor=\"");
    out.extend_from_slice(on_off(p.score_sensor).as_bytes());
    out.extend_from_slice(b"\" ShowActions=\"");
    out.extend_from_slice(true_false(p.show_actions).as_bytes());
    out.push(b'"');
    attr_u(out, "NBeacons", p.n_beacons);
    out.extend_from_slice(b" \n\t\tNRequestsPerCycle=\"");
    write_u64(out, u64::from(p.n_requests_per_cycle));
    out.extend_from_slice(b"\" \n\t\tObstacleRequestable=\"");
    out.extend_from_slice(on_off(p.obstacle_requestable).as_bytes());
    out.extend_from_slice(b"\" BeaconRequestable=\"");
    out.extend_from_slice(on_off(p.beacon_requestable).as_bytes());
    out.extend_from_slice(b"\" \n\t\tGroundRequestable=\"");
    out.extend_from_slice(on_off(p.ground_requestable).as_bytes());
    out.extend_from_slice(b"\" CompassRequestable=\"");
    out.extend_from_slice(on_off(p.compass_requestable).as_bytes());
    out.extend_from_slice(b"\"\n\t\tCollisionRequestable=\"");
    out.extend_from_slice(on_off(p.collision_requestable).as_bytes());
    out.extend_from_slice(b"\"\n\t\tObstacleLatency=\"");
    write_u64(out, u64::from(p.obstacle_latency));
    out.push(b'"');
    attr_u(out, "BeaconLatency", p.beacon_latency);
    out.extend_from_slice(b" \n\t\tGroundLatency=\"");
    write_u64(out, u64::from(p.ground_latency));
    out.push(b'"');
    attr_u(out, "CompassLatency", p.compass_latency);
    out.extend_from_slice(b"\n\t\tCollisionLatency=\"");
    write_u64(out, u64::from(p.collision_latency));
    out.extend_from_slice(b"\"\n\t\tBeaconAperture=\"");
    write_f6(out, p.beacon_aperture);
    out.extend_from_slice(b"\"\n\t\tReturnTimePenalty=\"");
    write_g(out, p.return_time_penalty);
    out.push(b'"');
    attr_g(out, "ArrivalTimePenalty", p.arrival_time_penalty);
    out.extend_from_slice(b" \n\t\tCollisionWallPenalty=\"");
    write_g(out, p.collision_wall_penalty);
    out.push(b'"');
    attr_g(out, "CollisionRobotPenalty", p.collision_robot_penalty);
    out.extend_from_slice(b" \n\t\tTargetReward=\"");
    write_g(out, p.target_reward);
    out.push(b'"');
    attr_g(out, "HomeReward", p.home_reward);
    for (name, path) in [("Lab", &p.lab), ("Grid", &p.grid)] {
        if let Some(path) = path {
            write_attribute(out, b"\n\t\t", name, |out| write_escaped(out, path));
        }
    }
    out.extend_from_slice(b"\n/>");
}

/// One Measures (spec §2.1, element order of §2.2), plus NUL.
pub fn encode_measures(m: &Measures, out: &mut Vec<u8>) {
    out.extend_from_slice(b"<Measures Time=\"");
    write_u64(out, u64::from(m.time));
    out.extend_from_slice(b"\">\n");
    write_sensors(m, out);
    if let Some(leds) = &m.leds {
        out.extend_from_slice(b"\t<Leds EndLed=\"");
        out.extend_from_slice(on_off(leds.end).as_bytes());
        out.extend_from_slice(b"\" ReturningLed=\"");
        out.extend_from_slice(on_off(leds.returning).as_bytes());
        out.extend_from_slice(b"\" VisitingLed=\"");
        out.extend_from_slice(on_off(leds.visiting).as_bytes());
        out.extend_from_slice(b"\"/>\n");
    }
    if let Some(buttons) = &m.buttons {
        out.extend_from_slice(b"\t<Buttons Start=\"");
        out.extend_from_slice(on_off(buttons.start).as_bytes());
        out.extend_from_slice(b"\" Stop=\"");
        out.extend_from_slice(on_off(buttons.stop).as_bytes());
        out.extend_from_slice(b"\"/>\n");
    }
    out.extend_from_slice(b"</Measures>\n\0");
}

/// The `<Sensors>` element of a Measures: its attributes, then IR, beacon, GPS, line sensor,
/// messages and score children.
fn write_sensors(m: &Measures, out: &mut Vec<u8>) {
    out.extend_from_slice(b"\t<Sensors");
    if let Some(collision) = m.collision {
        out.extend_from_slice(if collision {
            b" Collision=\"Yes\""
        } else {
            b" Collision=\"No\""
        });
    }
    if let Some(compass) = m.compass {
        attr_g(out, "Compass", compass);
    }
    if let Some(ground) = m.ground {
        out.extend_from_slice(b" Ground=\"");
        write_i64(out, i64::from(ground));
        out.push(b'"');
    }
    out.extend_from_slice(b">\n");
    for (id, value) in m.ir.iter().enumerate() {
        if let Some(value) = value {
            out.extend_from_slice(b"\t\t<IRSensor Id=\"");
            write_u64(out, id as u64);
            out.push(b'"');
            attr_g(out, "Value", *value);
            out.extend_from_slice(b"/>\n");
        }
    }
    for beacon in &m.beacons {
        out.extend_from_slice(b"\t\t<BeaconSensor Id=\"");
        write_u64(out, u64::from(beacon.id));
        out.push(b'"');
        match beacon.reading {
            BeaconReading::Visible(deg) => attr_g(out, "Value", deg),
            BeaconReading::NotVisible => out.extend_from_slice(b" Value=\"NotVisible\""),
        }
        out.extend_from_slice(b"/>\n");
    }
    write_position_sensors(m, out);
    for message in &m.messages {
        out.extend_from_slice(b"\t\t<Message From=\"");
        write_u64(out, u64::from(message.from));
        out.extend_from_slice(b"\">");
        write_cdata(out, &message.text);
        out.extend_from_slice(b"</Message>\n");
    }
    if let Some(score) = &m.score {
        out.extend_from_slice(b"\t\t<Score");
        write_score_attrs(out, score);
        out.extend_from_slice(b" />\n");
    }
    out.extend_from_slice(b"\t</Sensors>\n");
}

/// The `<GPS>` and `<LineSensor>` children of `<Sensors>`, when measured.
fn write_position_sensors(m: &Measures, out: &mut Vec<u8>) {
    if let Some(gps) = &m.gps {
        out.extend_from_slice(b"\t\t<GPS");
        attr_g(out, "X", gps.x);
        attr_g(out, "Y", gps.y);
        if let Some(dir) = gps.dir {
            attr_g(out, "Dir", dir);
        }
        out.extend_from_slice(b" />\n");
    }
    if let Some(bits) = &m.line_sensor {
        out.extend_from_slice(b"\t\t<LineSensor Value=\"");
        out.extend(bits.iter().map(|&b| if b { b'1' } else { b'0' }));
        out.extend_from_slice(b"\" />\n");
    }
}

/// The score attributes shared by `<Score>` (Measures) and the viewer `<Robot>`.
fn write_score_attrs(out: &mut Vec<u8>, score: &ScoreReport) {
    out.extend_from_slice(b" Score=\"");
    write_wrapped_score(out, score.score);
    out.push(b'"');
    attr_u(out, "ArrivalTime", score.arrival_time);
    attr_u(out, "ReturningTime", score.returning_time);
    attr_u(out, "Collisions", score.collisions);
    out.extend_from_slice(b" Collision=\"");
    out.extend_from_slice(true_false(score.collision).as_bytes());
    out.push(b'"');
    attr_str(out, "VisitedMask", &score.visited_mask);
}

fn state_name(state: RobotState) -> &'static str {
    match state {
        RobotState::Stopped => "Stopped",
        RobotState::Running => "Running",
        RobotState::Waiting => "Waiting",
        RobotState::Returning => "Returning",
        RobotState::Finished => "Finished",
        RobotState::Removed => "Removed",
    }
}

/// The per-cycle viewer `<Robot>` message (spec §9), plus NUL.
pub fn encode_view_robot(robot: &ViewRobot, out: &mut Vec<u8>) {
    out.extend_from_slice(b"<Robot");
    attr_str(out, "Name", &robot.name);
    attr_u(out, "Id", robot.id);
    attr_u(out, "Time", robot.time);
    write_score_attrs(out, &robot.score);
    attr_str(out, "State", state_name(robot.state));
    out.extend_from_slice(b">\n\t<Position");
    attr_g(out, "X", robot.x);
    attr_g(out, "Y", robot.y);
    attr_g(out, "Dir", robot.dir_deg);
    out.extend_from_slice(b"/>\n</Robot>\n\0");
}

// ---------------------------------------------------------------------------------------------
// Client → simulator

/// Encode a client → simulator message (no NUL).
pub fn encode_client(msg: &ClientMessage, out: &mut Vec<u8>) {
    match msg {
        ClientMessage::Registration(registration) => encode_registration(registration, out),
        ClientMessage::Actions(actions) => encode_actions(actions, out),
        ClientMessage::View(command) => encode_view_command(command, out),
    }
}

/// A registration, libRobSock style: `<Robot Name="r1" Id="1"></Robot>`.
pub fn encode_registration(registration: &Registration, out: &mut Vec<u8>) {
    match registration {
        Registration::Robot(robot) => {
            out.extend_from_slice(b"<Robot");
            attr_str(out, "Name", &robot.name);
            attr_u(out, "Id", robot.id);
            out.push(b'>');
            for sensor in &robot.ir_sensors {
                out.extend_from_slice(b"<IRSensor");
                attr_u(out, "Id", u32::from(sensor.id));
                attr_shortest(out, "Angle", sensor.angle_deg);
                out.extend_from_slice(b"/>");
            }
            out.extend_from_slice(b"</Robot>");
        }
        Registration::RobotBeacon { name, id, height } => {
            out.extend_from_slice(b"<RobotBeacon");
            attr_str(out, "Name", name);
            attr_u(out, "Id", *id);
            attr_shortest(out, "Height", *height);
            out.extend_from_slice(b"/>");
        }
        Registration::View => out.extend_from_slice(b"<View/>"),
        Registration::Panel => out.extend_from_slice(b"<Panel/>"),
    }
}

/// Whether `name` can be written as an XML attribute name (ASCII subset).
fn is_attribute_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

fn write_sensor_name(out: &mut Vec<u8>, id: &SensorId) {
    match id {
        SensorId::Collision => out.extend_from_slice(b"Collision"),
        SensorId::Ground => out.extend_from_slice(b"Ground"),
        SensorId::Compass => out.extend_from_slice(b"Compass"),
        SensorId::Gps => out.extend_from_slice(b"GPS"),
        SensorId::LineSensor => out.extend_from_slice(b"LineSensor"),
        SensorId::Ir(i) => {
            out.extend_from_slice(b"IRSensor");
            write_u64(out, u64::from(*i));
        }
        SensorId::Beacon(b) => {
            out.extend_from_slice(b"Beacon");
            write_u64(out, u64::from(*b));
        }
        SensorId::Unknown(name) => out.extend_from_slice(name.as_bytes()),
    }
}

/// Sensor requests as `SensorRequests` elements; a repeated id starts a new element, because
/// one element cannot carry the same attribute twice. Unknown ids that are not valid attribute
/// names cannot be written and are left out.
fn write_sensor_requests(out: &mut Vec<u8>, requests: &[SensorId]) {
    let mut open_from: Option<usize> = None;
    let mut in_element: Vec<&SensorId> = Vec::new();
    for id in requests {
        if let SensorId::Unknown(name) = id
            && !is_attribute_name(name)
        {
            continue;
        }
        if in_element.contains(&id) {
            out.extend_from_slice(b"/>");
            open_from = None;
            in_element.clear();
        }
        if open_from.is_none() {
            open_from = Some(out.len());
            out.extend_from_slice(b"<SensorRequests");
        }
        out.push(b' ');
        write_sensor_name(out, id);
        out.extend_from_slice(b"=\"Yes\"");
        in_element.push(id);
    }
    if open_from.is_some() {
        out.extend_from_slice(b"/>");
    }
}

/// An Actions datagram: `<Actions LeftMotor="0.15" RightMotor="0.15"/>`, with SensorRequests
/// and Say (CDATA) children when present.
pub fn encode_actions(actions: &Actions, out: &mut Vec<u8>) {
    out.extend_from_slice(b"<Actions");
    if let Some(left) = actions.left_motor {
        attr_shortest(out, "LeftMotor", left);
    }
    if let Some(right) = actions.right_motor {
        attr_shortest(out, "RightMotor", right);
    }
    for (name, led) in [
        ("EndLed", actions.end_led),
        ("ReturningLed", actions.returning_led),
        ("VisitingLed", actions.visiting_led),
    ] {
        if let Some(on) = led {
            attr_str(out, name, on_off(on));
        }
    }
    let has_requests = actions
        .sensor_requests
        .iter()
        .any(|id| !matches!(id, SensorId::Unknown(name) if !is_attribute_name(name)));
    if !has_requests && actions.say.is_none() {
        out.extend_from_slice(b"/>");
        return;
    }
    out.push(b'>');
    write_sensor_requests(out, &actions.sensor_requests);
    if let Some(say) = &actions.say {
        out.extend_from_slice(b"<Say>");
        write_cdata(out, say);
        out.extend_from_slice(b"</Say>");
    }
    out.extend_from_slice(b"</Actions>");
}

/// A viewer command: `<Start/>`, `<Robot Id="k" Removed="Yes"/>`, ...
pub fn encode_view_command(command: &ViewCommand, out: &mut Vec<u8>) {
    match command {
        ViewCommand::Start => out.extend_from_slice(b"<Start/>"),
        ViewCommand::Stop => out.extend_from_slice(b"<Stop/>"),
        ViewCommand::LabReq => out.extend_from_slice(b"<LabReq/>"),
        ViewCommand::GridReq => out.extend_from_slice(b"<GridReq/>"),
        ViewCommand::Reset => out.extend_from_slice(b"<Reset/>"),
        ViewCommand::RemoveRobot { id } => {
            out.extend_from_slice(b"<Robot");
            attr_u(out, "Id", *id);
            out.extend_from_slice(b" Removed=\"Yes\"/>");
        }
    }
}
