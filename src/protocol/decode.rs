//! Decoding of datagrams (owner: protocol codec work).
use super::error::DecodeError;
use super::types::*;

/// Decode anything the simulator sends (Reply, Measures, viewer Robot, Lab, Grid, Restart).
pub fn decode_sim(_bytes: &[u8]) -> Result<SimMessage, DecodeError> {
    Err(DecodeError::Empty)
}
/// Decode anything a client sends (registration, Actions, viewer command).
pub fn decode_client(_bytes: &[u8]) -> Result<ClientMessage, DecodeError> {
    Err(DecodeError::Empty)
}
pub fn decode_reply(_bytes: &[u8]) -> Result<Reply, DecodeError> {
    Err(DecodeError::Empty)
}
pub fn decode_measures(_bytes: &[u8]) -> Result<Measures, DecodeError> {
    Err(DecodeError::Empty)
}
pub fn decode_view_robot(_bytes: &[u8]) -> Result<ViewRobot, DecodeError> {
    Err(DecodeError::Empty)
}
pub fn decode_registration(_bytes: &[u8]) -> Result<Registration, DecodeError> {
    Err(DecodeError::Empty)
}
pub fn decode_actions(_bytes: &[u8]) -> Result<Actions, DecodeError> {
    Err(DecodeError::Empty)
}
pub fn decode_view_command(_bytes: &[u8]) -> Result<ViewCommand, DecodeError> {
    Err(DecodeError::Empty)
}
