//! The CiberRato wire protocol (spec §1–§3, §8, §9): typed messages for both directions and their
//! XML encoding. A leaf module: it knows no socket, no simulator and no agent.
//!
//! * [`types`]: the messages;
//! * [`decode`]: bytes → messages, tolerant of what real peers send, typed errors otherwise;
//! * [`encode`]: messages → bytes, in the exact layout the reference simulator produces;
//! * [`files`]: Lab, Grid and Parameters XML (also the LabReq/GridReq answers);
//! * [`number`]: C `%g`/`%f` and shortest round-trip number formatting.

pub mod decode;
pub mod encode;
pub mod error;
pub mod files;
pub mod number;
pub mod types;
mod xml;

pub use decode::{
    decode_actions, decode_client, decode_measures, decode_registration, decode_reply, decode_sim,
    decode_view_command, decode_view_robot,
};
pub use encode::{
    encode_actions, encode_client, encode_measures, encode_registration, encode_reply, encode_sim,
    encode_view_command, encode_view_robot,
};
pub use error::DecodeError;
pub use files::{
    FileError, apply_parameters, decode_grid, decode_lab, encode_grid, encode_lab,
    encode_parameters, load_grid, load_lab, load_parameters,
};
pub use types::*;
