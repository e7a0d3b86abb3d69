//! Decoding of datagrams, both directions.
//!
//! Simulator → client messages (Reply, Measures, viewer Robot, Lab, Grid, Restart) are decoded
//! strictly: a bad value is a [`DecodeError::BadValue`]; unknown children of Measures and Sensors
//! are skipped for forward compatibility. Client → simulator messages (registrations, Actions,
//! viewer commands) follow the reference reader (spec §0, §3.1, §10): unparsable numbers are 0,
//! LEDs are On only for exactly `On`, and any unknown element fails the whole datagram.
//!
//! Every decoder accepts what real peers send: trailing NULs and white space, bytes after the
//! first NUL (ignored, as the reference does), CRLF, attributes in any order.

use super::error::DecodeError;
use super::files::{self, apply_parameter};
use super::types::*;
use super::xml::{
    self, DATAGRAM_LIMITS, Node, datagram_text, lenient_f64, lenient_u32, parse_f64, parse_i64,
};

/// At most this many BeaconSensor and Message elements are kept from one Measures.
const MAX_REPEATED: usize = 256;
/// At most this many sensor requests are kept from one Actions.
const MAX_REQUESTS: usize = 256;

fn bad(element: &str, attribute: &str, value: &str) -> DecodeError {
    DecodeError::BadValue {
        element: element.to_string(),
        attribute: attribute.to_string(),
        value: value.to_string(),
    }
}

fn num(element: &str, attribute: &str, value: &str) -> Result<f64, DecodeError> {
    parse_f64(value).ok_or_else(|| bad(element, attribute, value))
}

fn uint(element: &str, attribute: &str, value: &str) -> Result<u32, DecodeError> {
    parse_i64(value)
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| bad(element, attribute, value))
}

fn int(element: &str, attribute: &str, value: &str) -> Result<i32, DecodeError> {
    parse_i64(value)
        .and_then(|v| i32::try_from(v).ok())
        .ok_or_else(|| bad(element, attribute, value))
}

/// A score as written by the reference: `%u` of a possibly negative value is undone.
fn score(element: &str, attribute: &str, value: &str) -> Result<i64, DecodeError> {
    const WRAP: i64 = 1 << 32;
    match parse_i64(value) {
        Some(v) if v > i64::from(i32::MAX) && v <= i64::from(u32::MAX) => Ok(v - WRAP),
        Some(v) if v >= i64::from(i32::MIN) && v <= i64::from(i32::MAX) => Ok(v),
        _ => Err(bad(element, attribute, value)),
    }
}

fn flag(
    element: &str,
    attribute: &str,
    value: &str,
    yes: &str,
    no: &str,
) -> Result<bool, DecodeError> {
    let trimmed = value.trim_matches(xml::is_xml_space);
    if trimmed == yes {
        Ok(true)
    } else if trimmed == no {
        Ok(false)
    } else {
        Err(bad(element, attribute, value))
    }
}

fn on_off(element: &str, attribute: &str, value: &str) -> Result<bool, DecodeError> {
    flag(element, attribute, value, "On", "Off")
}

fn true_false(element: &str, attribute: &str, value: &str) -> Result<bool, DecodeError> {
    flag(element, attribute, value, "True", "False")
}

fn required<T>(
    value: Option<T>,
    element: &'static str,
    attribute: &'static str,
) -> Result<T, DecodeError> {
    value.ok_or(DecodeError::MissingAttribute { element, attribute })
}

/// The name of the root element, found by skipping declarations, comments and white space.
/// Malformed documents are left for the real parse to report.
fn root_name(text: &str) -> Result<&str, DecodeError> {
    let mut rest = text;
    loop {
        rest = rest.trim_start_matches(xml::is_xml_space);
        let skip_to = if rest.starts_with("<?") {
            rest.find("?>").map(|i| i + 2)
        } else if rest.starts_with("<!--") {
            rest.find("-->").map(|i| i + 3)
        } else if rest.starts_with("<!") {
            rest.find('>').map(|i| i + 1)
        } else {
            break;
        };
        rest = skip_to.and_then(|i| rest.get(i..)).unwrap_or("");
    }
    let offset = text.len() - rest.len();
    let name = rest
        .strip_prefix('<')
        .map(|after| {
            let end = after
                .find(|c: char| xml::is_xml_space(c) || c == '/' || c == '>')
                .unwrap_or(after.len());
            after.get(..end).unwrap_or("")
        })
        .unwrap_or("");
    if name.is_empty() {
        return Err(DecodeError::Xml {
            offset,
            message: "expected a root element".to_string(),
        });
    }
    Ok(name)
}

/// The text a client datagram carries, after the reference's truncation rule: only the bytes
/// before the first NUL count, and they must fit the reader's buffer.
fn client_text(bytes: &[u8], limit: usize) -> Result<&str, DecodeError> {
    let content = xml::first_nul(bytes).unwrap_or(bytes.len());
    if content > limit {
        return Err(DecodeError::TooLarge {
            len: bytes.len(),
            limit,
        });
    }
    datagram_text(bytes)
}

// ---------------------------------------------------------------------------------------------
// Simulator → client

/// Decode anything the simulator sends (Reply, Measures, viewer Robot, Lab, Grid, Restart).
pub fn decode_sim(bytes: &[u8]) -> Result<SimMessage, DecodeError> {
    let text = datagram_text(bytes)?;
    match root_name(text)? {
        "Reply" => reply_from_text(text).map(SimMessage::Reply),
        "Measures" => measures_from_text(text).map(|m| SimMessage::Measures(Box::new(m))),
        "Robot" => view_robot_from_text(text).map(|r| SimMessage::ViewRobot(Box::new(r))),
        "Lab" => files::decode_lab(text).map(|l| SimMessage::Lab(Box::new(l))),
        "Grid" => files::decode_grid(text).map(SimMessage::Grid),
        "Restart" => {
            expect_empty_root(text, "Restart")?;
            Ok(SimMessage::Restart)
        }
        other => Err(DecodeError::UnexpectedRoot(other.to_string())),
    }
}

/// Check that `text` is exactly one element named `root` without children.
fn expect_empty_root(text: &str, root: &'static str) -> Result<(), DecodeError> {
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, _| match node {
        Node::Open(start) => {
            let name = xml::name(start);
            if depth == 0 && name == root {
                Ok(())
            } else if depth == 0 {
                Err(DecodeError::UnexpectedRoot(name.to_string()))
            } else {
                Err(DecodeError::UnknownElement {
                    parent: root.to_string(),
                    element: name.to_string(),
                })
            }
        }
        _ => Ok(()),
    })
}

pub fn decode_reply(bytes: &[u8]) -> Result<Reply, DecodeError> {
    reply_from_text(datagram_text(bytes)?)
}

fn reply_parameter(params: &mut Parameters, key: &str, value: &str) -> Result<(), DecodeError> {
    const E: &str = "Parameters";
    match key {
        "ShowActions" => params.show_actions = true_false(E, key, value)?,
        "NBeacons" => params.n_beacons = uint(E, key, value)?,
        "CollisionLatency" => params.collision_latency = uint(E, key, value)?,
        // The Reply is strict about switches, unlike parameter files.
        "GPS"
        | "BeaconSensor"
        | "CompassSensor"
        | "ScoreSensor"
        | "ObstacleRequestable"
        | "BeaconRequestable"
        | "GroundRequestable"
        | "CompassRequestable"
        | "CollisionRequestable" => {
            on_off(E, key, value)?;
            apply_parameter(params, key, value)?;
        }
        _ => apply_parameter(params, key, value)?,
    }
    Ok(())
}

fn reply_from_text(text: &str) -> Result<Reply, DecodeError> {
    let mut status_ok: Option<bool> = None;
    let mut params = Parameters::default();
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        let name = xml::name(start);
        match (depth, name) {
            (0, "Reply") => xml::for_each_attr(start, offset, |key, value| {
                if key == "Status" {
                    status_ok = Some(value == "Ok");
                }
                Ok(())
            }),
            (0, _) => Err(DecodeError::UnexpectedRoot(name.to_string())),
            (1, "Parameters") => xml::for_each_attr(start, offset, |key, value| {
                reply_parameter(&mut params, key, value)
            }),
            _ => Ok(()),
        }
    })?;
    if required(status_ok, "Reply", "Status")? {
        Ok(Reply::Ok(Box::new(params)))
    } else {
        Ok(Reply::Refused)
    }
}

pub fn decode_measures(bytes: &[u8]) -> Result<Measures, DecodeError> {
    measures_from_text(datagram_text(bytes)?)
}

#[derive(Clone, Copy, PartialEq)]
enum MeasuresElement {
    Measures,
    Sensors,
    Message,
    /// Known elements without children, and unknown elements (skipped with their content).
    Other,
}

fn line_bits(value: &str) -> Option<[bool; 7]> {
    let bytes = value.trim_matches(xml::is_xml_space).as_bytes();
    if bytes.len() != 7 {
        return None;
    }
    let mut bits = [false; 7];
    for (bit, &b) in bits.iter_mut().zip(bytes) {
        *bit = match b {
            b'1' => true,
            b'0' => false,
            _ => return None,
        };
    }
    Some(bits)
}

fn measures_from_text(text: &str) -> Result<Measures, DecodeError> {
    let mut m = Measures::default();
    let mut time: Option<u32> = None;
    let mut stack: [MeasuresElement; 8] = [MeasuresElement::Other; 8];
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let start = match node {
            Node::Open(start) => start,
            Node::Text(text) => {
                if depth >= 1
                    && stack.get(depth - 1) == Some(&MeasuresElement::Message)
                    && let Some(message) = m.messages.last_mut()
                {
                    message.text.push_str(text);
                }
                return Ok(());
            }
            Node::Close => return Ok(()),
        };
        let name = xml::name(start);
        let parent = match depth.checked_sub(1) {
            None => None,
            Some(d) => stack.get(d).copied(),
        };
        let mut kind = MeasuresElement::Other;
        match (parent, name) {
            (None, "Measures") => {
                kind = MeasuresElement::Measures;
                xml::for_each_attr(start, offset, |key, value| {
                    if key == "Time" {
                        time = Some(uint(name, key, value)?);
                    }
                    Ok(())
                })?;
            }
            (None, _) => return Err(DecodeError::UnexpectedRoot(name.to_string())),
            (Some(MeasuresElement::Measures), "Sensors") => {
                kind = MeasuresElement::Sensors;
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "Collision" => m.collision = Some(flag(name, key, value, "Yes", "No")?),
                        "Compass" => m.compass = Some(num(name, key, value)?),
                        "Ground" => m.ground = Some(int(name, key, value)?),
                        _ => {}
                    }
                    Ok(())
                })?;
            }
            (Some(MeasuresElement::Measures), "Leds") => {
                let mut leds = Leds::default();
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "EndLed" => leds.end = on_off(name, key, value)?,
                        "ReturningLed" => leds.returning = on_off(name, key, value)?,
                        "VisitingLed" => leds.visiting = on_off(name, key, value)?,
                        _ => {}
                    }
                    Ok(())
                })?;
                m.leds = Some(leds);
            }
            (Some(MeasuresElement::Measures), "Buttons") => {
                let mut buttons = Buttons::default();
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "Start" => buttons.start = on_off(name, key, value)?,
                        "Stop" => buttons.stop = on_off(name, key, value)?,
                        _ => {}
                    }
                    Ok(())
                })?;
                m.buttons = Some(buttons);
            }
            (Some(MeasuresElement::Sensors), "IRSensor") => {
                let (mut id, mut reading) = (None, None);
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "Id" => id = Some(uint(name, key, value)?),
                        "Value" => reading = Some(num(name, key, value)?),
                        _ => {}
                    }
                    Ok(())
                })?;
                let id = required(id, "IRSensor", "Id")?;
                let reading = required(reading, "IRSensor", "Value")?;
                let slot = usize::try_from(id)
                    .ok()
                    .and_then(|i| m.ir.get_mut(i))
                    .ok_or_else(|| bad(name, "Id", &id.to_string()))?;
                *slot = Some(reading);
            }
            (Some(MeasuresElement::Sensors), "BeaconSensor") => {
                let (mut id, mut reading) = (None, None);
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "Id" => id = Some(uint(name, key, value)?),
                        "Value" => {
                            reading =
                                Some(if value.trim_matches(xml::is_xml_space) == "NotVisible" {
                                    BeaconReading::NotVisible
                                } else {
                                    BeaconReading::Visible(num(name, key, value)?)
                                })
                        }
                        _ => {}
                    }
                    Ok(())
                })?;
                let id = required(id, "BeaconSensor", "Id")?;
                let reading = required(reading, "BeaconSensor", "Value")?;
                if m.beacons.len() < MAX_REPEATED {
                    m.beacons.push(BeaconMeasure { id, reading });
                }
            }
            (Some(MeasuresElement::Sensors), "GPS") => {
                let (mut x, mut y, mut dir) = (None, None, None);
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "X" => x = Some(num(name, key, value)?),
                        "Y" => y = Some(num(name, key, value)?),
                        "Dir" => dir = Some(num(name, key, value)?),
                        _ => {}
                    }
                    Ok(())
                })?;
                m.gps = Some(Gps {
                    x: required(x, "GPS", "X")?,
                    y: required(y, "GPS", "Y")?,
                    dir,
                });
            }
            (Some(MeasuresElement::Sensors), "LineSensor") => {
                let mut bits = None;
                xml::for_each_attr(start, offset, |key, value| {
                    if key == "Value" {
                        bits = Some(line_bits(value).ok_or_else(|| bad(name, key, value))?);
                    }
                    Ok(())
                })?;
                m.line_sensor = Some(required(bits, "LineSensor", "Value")?);
            }
            (Some(MeasuresElement::Sensors), "Message") => {
                let mut from = None;
                xml::for_each_attr(start, offset, |key, value| {
                    if key == "From" {
                        from = Some(uint(name, key, value)?);
                    }
                    Ok(())
                })?;
                let from = required(from, "Message", "From")?;
                if m.messages.len() < MAX_REPEATED {
                    m.messages.push(HeardMessage {
                        from,
                        text: String::new(),
                    });
                    kind = MeasuresElement::Message;
                }
            }
            (Some(MeasuresElement::Sensors), "Score") => {
                let mut report = ScoreReport::default();
                read_score_attrs(start, offset, &mut report)?;
                m.score = Some(report);
            }
            _ => {}
        }
        if let Some(slot) = stack.get_mut(depth) {
            *slot = kind;
        }
        Ok(())
    })?;
    m.time = required(time, "Measures", "Time")?;
    Ok(m)
}

/// The score attributes shared by `<Score>` (Measures) and the viewer `<Robot>`.
fn score_attr(
    report: &mut ScoreReport,
    element: &str,
    key: &str,
    value: &str,
) -> Result<(), DecodeError> {
    match key {
        "Score" => report.score = score(element, key, value)?,
        "ArrivalTime" => report.arrival_time = uint(element, key, value)?,
        "ReturningTime" => report.returning_time = uint(element, key, value)?,
        "Collisions" => report.collisions = uint(element, key, value)?,
        "Collision" => report.collision = true_false(element, key, value)?,
        "VisitedMask" => {
            if !value.bytes().all(|b| b == b'0' || b == b'1') {
                return Err(bad(element, key, value));
            }
            report.visited_mask = value.to_string();
        }
        _ => {}
    }
    Ok(())
}

fn read_score_attrs(
    start: &quick_xml::events::BytesStart<'_>,
    offset: usize,
    report: &mut ScoreReport,
) -> Result<(), DecodeError> {
    xml::for_each_attr(start, offset, |key, value| {
        score_attr(report, "Score", key, value)
    })
}

pub fn decode_view_robot(bytes: &[u8]) -> Result<ViewRobot, DecodeError> {
    view_robot_from_text(datagram_text(bytes)?)
}

fn robot_state(value: &str) -> Option<RobotState> {
    Some(match value {
        "Stopped" => RobotState::Stopped,
        "Running" => RobotState::Running,
        "Waiting" => RobotState::Waiting,
        "Returning" => RobotState::Returning,
        "Finished" => RobotState::Finished,
        "Removed" => RobotState::Removed,
        _ => return None,
    })
}

fn view_robot_from_text(text: &str) -> Result<ViewRobot, DecodeError> {
    let mut robot = ViewRobot {
        name: String::new(),
        id: 0,
        time: 0,
        score: ScoreReport::default(),
        state: RobotState::Stopped,
        x: 0.0,
        y: 0.0,
        dir_deg: 0.0,
    };
    let (mut id, mut state, mut position) = (None, None, None);
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        let name = xml::name(start);
        match (depth, name) {
            (0, "Robot") => xml::for_each_attr(start, offset, |key, value| {
                match key {
                    "Name" => robot.name = value.to_string(),
                    "Id" => id = Some(uint(name, key, value)?),
                    "Time" => robot.time = uint(name, key, value)?,
                    "State" => {
                        state = Some(robot_state(value).ok_or_else(|| bad(name, key, value))?)
                    }
                    _ => score_attr(&mut robot.score, name, key, value)?,
                }
                Ok(())
            }),
            (0, _) => Err(DecodeError::UnexpectedRoot(name.to_string())),
            (1, "Position") => {
                let (mut x, mut y, mut dir) = (None, None, None);
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "X" => x = Some(num(name, key, value)?),
                        "Y" => y = Some(num(name, key, value)?),
                        "Dir" => dir = Some(num(name, key, value)?),
                        _ => {}
                    }
                    Ok(())
                })?;
                position = Some((
                    required(x, "Position", "X")?,
                    required(y, "Position", "Y")?,
                    required(dir, "Position", "Dir")?,
                ));
                Ok(())
            }
            _ => Ok(()),
        }
    })?;
    robot.id = required(id, "Robot", "Id")?;
    robot.state = required(state, "Robot", "State")?;
    (robot.x, robot.y, robot.dir_deg) = required(position, "Position", "X")?;
    Ok(robot)
}

// ---------------------------------------------------------------------------------------------
// Client → simulator

/// Decode anything a client sends (registration, Actions, viewer command). A `<Robot>` with a
/// `Removed` attribute is the viewer's removal command; any other `<Robot>` is a registration.
pub fn decode_client(bytes: &[u8]) -> Result<ClientMessage, DecodeError> {
    let content = xml::first_nul(bytes).unwrap_or(bytes.len());
    let prefix = bytes
        .get(..content.min(MAX_CLIENT_DATAGRAM))
        .unwrap_or(bytes);
    let root = std::str::from_utf8(prefix)
        .ok()
        .and_then(|text| root_name(text).ok())
        .unwrap_or("");
    match root {
        "Start" | "Stop" | "LabReq" | "GridReq" | "Reset" => {
            decode_view_command(bytes).map(ClientMessage::View)
        }
        "Actions" | "SensorRequests" | "Say" => {
            decode_actions(bytes).map(|a| ClientMessage::Actions(Box::new(a)))
        }
        "Robot" => {
            let text = client_text(bytes, MAX_CLIENT_DATAGRAM)?;
            if robot_has_removed_attr(text)? {
                decode_view_command(bytes).map(ClientMessage::View)
            } else {
                registration_from_text(text).map(ClientMessage::Registration)
            }
        }
        _ => decode_registration(bytes).map(ClientMessage::Registration),
    }
}

fn robot_has_removed_attr(text: &str) -> Result<bool, DecodeError> {
    let mut removed = false;
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| match node {
        Node::Open(start) if depth == 0 => xml::for_each_attr(start, offset, |key, _| {
            removed |= key == "Removed";
            Ok(())
        }),
        _ => Ok(()),
    })?;
    Ok(removed)
}

pub fn decode_registration(bytes: &[u8]) -> Result<Registration, DecodeError> {
    registration_from_text(client_text(bytes, MAX_CLIENT_DATAGRAM)?)
}

fn unknown(parent: &str, element: &str) -> DecodeError {
    DecodeError::UnknownElement {
        parent: parent.to_string(),
        element: element.to_string(),
    }
}

fn registration_from_text(text: &str) -> Result<Registration, DecodeError> {
    let mut registration: Option<Registration> = None;
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        let name = xml::name(start);
        if depth == 0 {
            let decoded = match name {
                "Robot" => {
                    let mut robot = RobotRegistration {
                        name: String::new(),
                        id: 0,
                        ir_sensors: Vec::new(),
                    };
                    xml::for_each_attr(start, offset, |key, value| {
                        match key {
                            "Name" => robot.name = value.to_string(),
                            "Id" => robot.id = lenient_u32(value),
                            _ => {}
                        }
                        Ok(())
                    })?;
                    Registration::Robot(robot)
                }
                "RobotBeacon" => {
                    let (mut beacon_name, mut id, mut height) = (String::new(), 0, 0.0);
                    xml::for_each_attr(start, offset, |key, value| {
                        match key {
                            "Name" => beacon_name = value.to_string(),
                            "Id" => id = lenient_u32(value),
                            "Height" => height = lenient_f64(value),
                            _ => {}
                        }
                        Ok(())
                    })?;
                    Registration::RobotBeacon {
                        name: beacon_name,
                        id,
                        height,
                    }
                }
                "View" => Registration::View,
                "Panel" => Registration::Panel,
                _ => return Err(DecodeError::UnexpectedRoot(name.to_string())),
            };
            registration = Some(decoded);
            return Ok(());
        }
        let parent = match &registration {
            Some(Registration::Robot(_)) => "Robot",
            Some(Registration::RobotBeacon { .. }) => "RobotBeacon",
            Some(Registration::View) => "View",
            Some(Registration::Panel) => "Panel",
            None => "",
        };
        match (&mut registration, depth, name) {
            (Some(Registration::Robot(robot)), 1, "IRSensor") => {
                let (mut id, mut angle) = (None, None);
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "Id" => id = Some((parse_i64(value).unwrap_or(0), value.to_string())),
                        "Angle" => angle = Some(lenient_f64(value)),
                        _ => {}
                    }
                    Ok(())
                })?;
                if let (Some((id, raw_id)), Some(angle_deg)) = (id, angle) {
                    let id = u8::try_from(id)
                        .ok()
                        .filter(|&i| usize::from(i) < IR_SENSOR_COUNT)
                        .ok_or_else(|| bad("IRSensor", "Id", &raw_id))?;
                    if robot.ir_sensors.len() < MAX_REQUESTS {
                        robot.ir_sensors.push(IrPlacement { id, angle_deg });
                    }
                }
                Ok(())
            }
            _ => Err(unknown(parent, name)),
        }
    })?;
    // The walk fails on a document without a root, so a registration is always present here.
    registration.ok_or(DecodeError::Empty)
}

pub fn decode_actions(bytes: &[u8]) -> Result<Actions, DecodeError> {
    actions_from_text(client_text(bytes, MAX_CLIENT_DATAGRAM)?)
}

fn sensor_id(name: &str) -> SensorId {
    match name {
        "Collision" => SensorId::Collision,
        "Ground" => SensorId::Ground,
        "Compass" => SensorId::Compass,
        "GPS" => SensorId::Gps,
        "LineSensor" => SensorId::LineSensor,
        "IRSensor0" => SensorId::Ir(0),
        "IRSensor1" => SensorId::Ir(1),
        "IRSensor2" => SensorId::Ir(2),
        "IRSensor3" => SensorId::Ir(3),
        _ => match name.strip_prefix("Beacon") {
            Some(digits)
                if !digits.is_empty()
                    && digits.bytes().all(|b| b.is_ascii_digit())
                    && (digits == "0" || !digits.starts_with('0')) =>
            {
                match digits.parse::<u32>() {
                    Ok(n) => SensorId::Beacon(n),
                    Err(_) => SensorId::Unknown(name.to_string()),
                }
            }
            _ => SensorId::Unknown(name.to_string()),
        },
    }
}

fn actions_from_text(text: &str) -> Result<Actions, DecodeError> {
    let mut actions = Actions::default();
    // Depth of the innermost open `<Say>`, whose character data forms the text.
    let mut say_depth: Option<usize> = None;
    let mut root = String::new();
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let start = match node {
            Node::Open(start) => start,
            Node::Text(text) => {
                if say_depth.is_some_and(|d| d + 1 == depth)
                    && let Some(say) = actions.say.as_mut()
                {
                    say.push_str(text);
                }
                return Ok(());
            }
            Node::Close => {
                if say_depth == Some(depth) {
                    say_depth = None;
                }
                return Ok(());
            }
        };
        let name = xml::name(start);
        if depth == 0 {
            root = name.to_string();
        }
        match name {
            "Actions" => xml::for_each_attr(start, offset, |key, value| {
                match key {
                    "LeftMotor" => actions.left_motor = Some(lenient_f64(value)),
                    "RightMotor" => actions.right_motor = Some(lenient_f64(value)),
                    "EndLed" => actions.end_led = Some(value == "On"),
                    "ReturningLed" => actions.returning_led = Some(value == "On"),
                    "VisitingLed" => actions.visiting_led = Some(value == "On"),
                    _ => {}
                }
                Ok(())
            }),
            "SensorRequests" => xml::for_each_attr(start, offset, |key, value| {
                if value == "Yes" && actions.sensor_requests.len() < MAX_REQUESTS {
                    actions.sensor_requests.push(sensor_id(key));
                }
                Ok(())
            }),
            "Say" => {
                // The last Say of the datagram wins.
                actions.say = Some(String::new());
                say_depth = Some(depth);
                Ok(())
            }
            _ if depth == 0 => Err(DecodeError::UnexpectedRoot(name.to_string())),
            _ => Err(unknown(&root, name)),
        }
    })?;
    Ok(actions)
}

pub fn decode_view_command(bytes: &[u8]) -> Result<ViewCommand, DecodeError> {
    let text = client_text(bytes, MAX_VIEW_COMMAND)?;
    let mut command: Option<ViewCommand> = None;
    let mut root = String::new();
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        let name = xml::name(start);
        if depth > 0 {
            return Err(unknown(&root, name));
        }
        root = name.to_string();
        command = Some(match name {
            "Start" => ViewCommand::Start,
            "Stop" => ViewCommand::Stop,
            "LabReq" => ViewCommand::LabReq,
            "GridReq" => ViewCommand::GridReq,
            "Reset" => ViewCommand::Reset,
            "Robot" => {
                let (mut id, mut removed) = (0, None);
                xml::for_each_attr(start, offset, |key, value| {
                    match key {
                        "Id" => id = lenient_u32(value),
                        "Removed" => removed = Some(value.to_string()),
                        _ => {}
                    }
                    Ok(())
                })?;
                match removed {
                    Some(value) if value == "Yes" => ViewCommand::RemoveRobot { id },
                    Some(value) => return Err(bad("Robot", "Removed", &value)),
                    None => {
                        return Err(DecodeError::MissingAttribute {
                            element: "Robot",
                            attribute: "Removed",
                        });
                    }
                }
            }
            _ => return Err(DecodeError::UnexpectedRoot(name.to_string())),
        });
        Ok(())
    })?;
    command.ok_or(DecodeError::Empty)
}
