//! Measures: the sensors, LEDs, buttons, messages and score of one cycle.

use super::sim::score_attr;
use super::{bad, flag, int, num, on_off, required, uint};

use crate::protocol::error::DecodeError;
use crate::protocol::types::*;
use crate::protocol::xml::{self, DATAGRAM_LIMITS, Element, Node, Walker, datagram_text};

/// At most this many BeaconSensor and Message elements are kept from one Measures.
const MAX_REPEATED: usize = 256;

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

/// A Measures from its text: `Time` is required, unknown elements are skipped with their content.
pub(super) fn measures_from_text(text: &str) -> Result<Measures, DecodeError> {
    xml::read(|walker| measures_through(walker, text))
}

fn measures_through(walker: Walker, text: &str) -> Option<Result<Measures, DecodeError>> {
    let mut m = Measures::default();
    let mut time: Option<u32> = None;
    // What each open element is, by depth, so a child knows its parent.
    let mut stack: [MeasuresElement; 8] = [MeasuresElement::Other; 8];
    let walked = walker.walk(text, DATAGRAM_LIMITS, |node, depth, offset| {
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
        let parent = match depth.checked_sub(1) {
            None => None,
            Some(d) => stack.get(d).copied(),
        };
        let kind = element(&mut m, &mut time, parent, start, offset)?;
        if let Some(slot) = stack.get_mut(depth) {
            *slot = kind;
        }
        Ok(())
    })?;
    Some(walked.and_then(|()| {
        m.time = required(time, "Measures", "Time")?;
        Ok(m)
    }))
}

/// Reads one element under `parent` (`None` for the root) into `m`, or `time` for the root;
/// what the element is, for its children.
fn element(
    m: &mut Measures,
    time: &mut Option<u32>,
    parent: Option<MeasuresElement>,
    start: &Element<'_>,
    offset: usize,
) -> Result<MeasuresElement, DecodeError> {
    let name = xml::name(start);
    match (parent, name) {
        (None, "Measures") => {
            xml::for_each_attr(start, offset, |key, value| {
                if key == "Time" {
                    *time = Some(uint(name, key, value)?);
                }
                Ok(())
            })?;
            Ok(MeasuresElement::Measures)
        }
        (None, _) => Err(DecodeError::UnexpectedRoot(name.to_string())),
        (Some(MeasuresElement::Measures), "Sensors") => {
            xml::for_each_attr(start, offset, |key, value| {
                match key {
                    "Collision" => m.collision = Some(flag(name, key, value, "Yes", "No")?),
                    "Compass" => m.compass = Some(num(name, key, value)?),
                    "Ground" => m.ground = Some(int(name, key, value)?),
                    _ => {}
                }
                Ok(())
            })?;
            Ok(MeasuresElement::Sensors)
        }
        (Some(MeasuresElement::Measures), "Leds") => {
            m.leds = Some(leds(start, offset)?);
            Ok(MeasuresElement::Other)
        }
        (Some(MeasuresElement::Measures), "Buttons") => {
            m.buttons = Some(buttons(start, offset)?);
            Ok(MeasuresElement::Other)
        }
        (Some(MeasuresElement::Sensors), _) => sensor(m, start, offset),
        _ => Ok(MeasuresElement::Other),
    }
}

fn leds(start: &Element<'_>, offset: usize) -> Result<Leds, DecodeError> {
    let name = xml::name(start);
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
    Ok(leds)
}

fn buttons(start: &Element<'_>, offset: usize) -> Result<Buttons, DecodeError> {
    let name = xml::name(start);
    let mut buttons = Buttons::default();
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "Start" => buttons.start = on_off(name, key, value)?,
            "Stop" => buttons.stop = on_off(name, key, value)?,
            _ => {}
        }
        Ok(())
    })?;
    Ok(buttons)
}

/// Reads one child of `<Sensors>` into `m`; a kept `<Message>` collects the text inside it.
fn sensor(
    m: &mut Measures,
    start: &Element<'_>,
    offset: usize,
) -> Result<MeasuresElement, DecodeError> {
    match xml::name(start) {
        "IRSensor" => ir_sensor(m, start, offset)?,
        "BeaconSensor" => {
            let beacon = beacon_sensor(start, offset)?;
            if m.beacons.len() < MAX_REPEATED {
                m.beacons.push(beacon);
            }
        }
        "GPS" => m.gps = Some(gps(start, offset)?),
        "LineSensor" => {
            let mut bits = None;
            xml::for_each_attr(start, offset, |key, value| {
                if key == "Value" {
                    bits = Some(line_bits(value).ok_or_else(|| bad("LineSensor", key, value))?);
                }
                Ok(())
            })?;
            m.line_sensor = Some(required(bits, "LineSensor", "Value")?);
        }
        "Message" => return message(m, start, offset),
        "Score" => {
            let mut report = ScoreReport::default();
            read_score_attrs(start, offset, &mut report)?;
            m.score = Some(report);
        }
        _ => {}
    }
    Ok(MeasuresElement::Other)
}

/// An `<IRSensor Id Value>` into its slot of `m.ir`; an Id beyond the slots is a bad value.
fn ir_sensor(m: &mut Measures, start: &Element<'_>, offset: usize) -> Result<(), DecodeError> {
    let name = xml::name(start);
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
    Ok(())
}

/// A `<BeaconSensor Id Value>`: a direction, or `NotVisible`.
fn beacon_sensor(start: &Element<'_>, offset: usize) -> Result<BeaconMeasure, DecodeError> {
    let name = xml::name(start);
    let (mut id, mut reading) = (None, None);
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "Id" => id = Some(uint(name, key, value)?),
            "Value" => {
                reading = Some(if value.trim_matches(xml::is_xml_space) == "NotVisible" {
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
    Ok(BeaconMeasure { id, reading })
}

/// A `<GPS X Y [Dir]>`.
fn gps(start: &Element<'_>, offset: usize) -> Result<Gps, DecodeError> {
    let name = xml::name(start);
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
    Ok(Gps {
        x: required(x, "GPS", "X")?,
        y: required(y, "GPS", "Y")?,
        dir,
    })
}

/// A `<Message From>`: kept (and its text collected) while fewer than [`MAX_REPEATED`] are.
fn message(
    m: &mut Measures,
    start: &Element<'_>,
    offset: usize,
) -> Result<MeasuresElement, DecodeError> {
    let name = xml::name(start);
    let mut from = None;
    xml::for_each_attr(start, offset, |key, value| {
        if key == "From" {
            from = Some(uint(name, key, value)?);
        }
        Ok(())
    })?;
    let from = required(from, "Message", "From")?;
    if m.messages.len() >= MAX_REPEATED {
        return Ok(MeasuresElement::Other);
    }
    m.messages.push(HeardMessage {
        from,
        text: String::new(),
    });
    Ok(MeasuresElement::Message)
}

/// The attributes of a `<Score>`.
fn read_score_attrs(
    start: &Element<'_>,
    offset: usize,
    report: &mut ScoreReport,
) -> Result<(), DecodeError> {
    xml::for_each_attr(start, offset, |key, value| {
        score_attr(report, "Score", key, value)
    })
}
