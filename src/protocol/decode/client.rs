//! What clients send: registrations, Actions and viewer commands, read as the reference reads
//! them (unparsable numbers are 0, any unknown element fails the datagram).

use super::{bad, client_text, root_name, unknown};

use crate::protocol::error::DecodeError;
use crate::protocol::types::*;
use crate::protocol::xml::{
    self, DATAGRAM_LIMITS, Element, Node, Walker, lenient_f64, lenient_u32, parse_i64,
};

/// At most this many sensor requests are kept from one Actions.
const MAX_REQUESTS: usize = 256;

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

/// A registration from its text: the root says what registers; only a robot may have children,
/// its `<IRSensor Id Angle>` placements.
fn registration_from_text(text: &str) -> Result<Registration, DecodeError> {
    let mut registration: Option<Registration> = None;
    xml::walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        let name = xml::name(start);
        if depth == 0 {
            registration = Some(registration_root(start, offset)?);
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
            (Some(Registration::Robot(robot)), 1, "IRSensor") => ir_placement(robot, start, offset),
            _ => Err(unknown(parent, name)),
        }
    })?;
    // The walk fails on a document without a root, so a registration is always present here.
    registration.ok_or(DecodeError::Empty)
}

/// What the root element registers: a robot, a robot beacon, a viewer or a panel.
fn registration_root(start: &Element<'_>, offset: usize) -> Result<Registration, DecodeError> {
    let name = xml::name(start);
    Ok(match name {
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
    })
}

/// An `<IRSensor Id Angle>` of a robot's registration: kept when both are given (while fewer
/// than [`MAX_REQUESTS`] are); an Id that is no IR sensor is a bad value.
fn ir_placement(
    robot: &mut RobotRegistration,
    start: &Element<'_>,
    offset: usize,
) -> Result<(), DecodeError> {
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
    xml::read(|walker| actions_through(walker, text))
}

fn actions_through(walker: Walker, text: &str) -> Option<Result<Actions, DecodeError>> {
    let mut actions = Actions::default();
    // Depth of the innermost open `<Say>`, whose character data forms the text.
    let mut say_depth: Option<usize> = None;
    let mut root = String::new();
    let walked = walker.walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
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
    Some(walked.map(|()| actions))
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
