//! Encoding of datagrams (owner: protocol codec work).
use super::types::*;

/// Encode a simulator → client message, in the reference layout, followed by one NUL.
pub fn encode_sim(_msg: &SimMessage, _out: &mut Vec<u8>) {}
/// Encode a client → simulator message (no NUL).
pub fn encode_client(_msg: &ClientMessage, _out: &mut Vec<u8>) {}
