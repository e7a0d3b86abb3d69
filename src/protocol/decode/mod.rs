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
//!
//! * [`sim`]: Reply, viewer Robot and the dispatch of everything the simulator sends;
//! * [`measures`]: the Measures datagram;
//! * [`client`]: registrations, Actions and viewer commands.

mod client;
mod measures;
mod sim;

use super::error::DecodeError;
use super::xml::{self, datagram_text, parse_f64, parse_i64};

pub use client::{decode_actions, decode_client, decode_registration, decode_view_command};
pub use measures::decode_measures;
pub use sim::{decode_reply, decode_sim, decode_view_robot};

/// A value that does not parse for `element`'s `attribute`.
fn bad(element: &str, attribute: &str, value: &str) -> DecodeError {
    DecodeError::BadValue {
        element: element.to_string(),
        attribute: attribute.to_string(),
        value: value.to_string(),
    }
}

/// A number attribute (strict).
fn num(element: &str, attribute: &str, value: &str) -> Result<f64, DecodeError> {
    parse_f64(value).ok_or_else(|| bad(element, attribute, value))
}

/// An unsigned 32-bit attribute (strict).
fn uint(element: &str, attribute: &str, value: &str) -> Result<u32, DecodeError> {
    parse_i64(value)
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| bad(element, attribute, value))
}

/// A signed 32-bit attribute (strict).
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

/// A two-valued attribute: `yes` or `no` (white space around it ignored), nothing else.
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

/// `On` or `Off`.
fn on_off(element: &str, attribute: &str, value: &str) -> Result<bool, DecodeError> {
    flag(element, attribute, value, "On", "Off")
}

/// `True` or `False`.
fn true_false(element: &str, attribute: &str, value: &str) -> Result<bool, DecodeError> {
    flag(element, attribute, value, "True", "False")
}

/// An attribute that must be present.
fn required<T>(
    value: Option<T>,
    element: &'static str,
    attribute: &'static str,
) -> Result<T, DecodeError> {
    value.ok_or(DecodeError::MissingAttribute { element, attribute })
}

/// An element not allowed under `parent`.
fn unknown(parent: &str, element: &str) -> DecodeError {
    DecodeError::UnknownElement {
        parent: parent.to_string(),
        element: element.to_string(),
    }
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
