//! What the simulator sends: the dispatch by root element, the Reply and the viewer's Robot.

use super::measures::measures_from_text;
use super::{bad, num, on_off, required, root_name, score, true_false, uint};
use crate::protocol::error::DecodeError;
use crate::protocol::files::{self, apply_parameter};
use crate::protocol::types::*;
use crate::protocol::xml::{self, DATAGRAM_LIMITS, Node, datagram_text};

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

/// The score attributes shared by `<Score>` (Measures) and the viewer `<Robot>`.
pub(super) fn score_attr(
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
