//! The reactive agent (owner: agent work): Measures (through the sensor cache) in, Actions out.
//! It knows no socket, no tokio, no link and no simulator.
pub mod behaviours;
