//! The embedded simulator: a faithful, deterministic re-implementation of the reference CiberRato
//! simulator's step engine (world, physics, sensors, scoring, state machines). It knows no
//! sockets and no agent: a server feeds it typed messages and sends what [`StepOutput`] holds.
//!
//! Only the competitive scoring (mode 0) is supported; other modes are refused with
//! [`SimError::UnsupportedScoring`].
//!
//! # Randomness and the seed
//! One ChaCha8 generator seeded with [`SimConfig::seed`] produces everything random: first the
//! GPS offset (x then y, uniform in [0, 1000)), then, step by step, the motor gains, IR, beacon,
//! compass, GPS and line-sensor noise in slot order. A noise parameter of 0 draws nothing. Reset
//! draws a new GPS offset from the same stream. Same seed and same inputs ⇒ bit-identical output.
//!
//! # Deliberate differences from the reference (robustness)
//! - Long robot names never abort (the reference aborts above ~1 KiB of view XML).
//! - `IRSensor Id` ≥ 4 in a registration is ignored (the reference writes out of bounds);
//!   non-finite angles are ignored too.
//! - A Say longer than 100 characters is ignored, as in the reference; it never crashes.
//! - Motor values that are NaN become 0; infinities clamp to ±0.15.
//! - A `RobotBeacon` registration is always refused (the reference's support is broken).
//! - A `Panel` registration gets the Ok reply and nothing else (it is not a viewer).
//! - Lab walls with fewer than 3 corners or zero area are dropped; an empty grid or a lab of
//!   non-positive size is refused with a [`SimError`] (the reference always has a default grid).
//! - Unknown robot ids in actions and view commands, and commands from unknown viewers, are
//!   ignored.
//! - Latency FIFOs are capped at 65 536 slots.
//! - Registrations stay open while STOPPED and FINISHED and are refused while RUNNING (the
//!   reference's GUI closes them on the first Start; in practice the same).
//! - Once the simulator is FINISHED robot states are frozen (only removal still applies).

pub mod engine;
pub mod geometry;
pub mod path;
pub mod rng;
pub mod server;
pub mod setup;
pub mod trace;

pub use engine::{
    ClientToken, RegistrationOutcome, RobotSnapshot, SimConfig, SimState, Simulator, StepOutput,
};

/// Why a simulator cannot be built.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SimError {
    #[error("scoring mode {0} is not supported (only 0, competitive)")]
    UnsupportedScoring(u32),
    #[error("the grid has no start position")]
    EmptyGrid,
    #[error("invalid lab: {0}")]
    InvalidLab(String),
}
