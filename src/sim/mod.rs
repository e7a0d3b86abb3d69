//! The embedded simulator: a faithful, deterministic re-implementation of the reference CiberRato
//! simulator's step engine (world, physics, sensors, scoring, state machines). It knows no
//! sockets and no agent: a server feeds it typed messages and sends what [`StepOutput`] holds.
//!
//! Only the competitive scoring (mode 0) is supported; other modes are refused with
//! [`SimError::UnsupportedScoring`].
//!
//! # Randomness and the seed
//! Everything random comes from ChaCha8 streams of [`SimConfig::seed`], so that the same seed and
//! the same inputs give bit-identical output, and a closed-loop run does not depend on when the
//! clients registered:
//! - the world's stream (stream 0 of the seed) draws the GPS offset (x then y, uniform in
//!   [0, 1000)) at construction and again at every Reset;
//! - every robot has a stream of its own for the running steps (stream slot + 1 of the seed +
//!   a fixed offset), restarted at the first running step; it draws, step by step, the motor
//!   gains, then IR, beacon, compass, GPS and line-sensor noise. A robot's noise therefore does
//!   not depend on the other robots, nor on how many steps ran before Start;
//! - the steps that are not running draw from a second stream of the robot's, restarted at every
//!   such step before the first running step (so each of them draws the same noise, however
//!   many there are) and running on freely after it (Stop, and the frozen steps after SimTime).
//!
//! A noise parameter of 0 draws nothing.
//!
//! # Observed behaviour reproduced beyond the spec
//! - An IR sensor lying inside another robot's disc reads 100 whatever its direction (reference
//!   trace `03-robots-say`, Time 60, robot 3, IR 2); the formula of spec §6.1 gives no candidate
//!   there (asin of a value above 1).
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
//! - An action datagram that fails to parse (malformed XML, an unknown element, or more than
//!   1023 bytes, which the reference truncates) is dropped and counted, and the rest of that
//!   robot's queue is still read in the same step (the reference stops reading the queue for the
//!   step at the first parse error, so the later, valid actions wait a step).
//! - Registrations stay open while STOPPED and FINISHED and are refused while RUNNING (the
//!   reference's GUI closes them on the first Start; in practice the same).
//! - Once the simulator is FINISHED robot states are frozen (only removal still applies).
//! - The IR cone test for wall corners uses a dot product instead of comparing atan2 bearings;
//!   both agree except for corners exactly on the ±30° boundary (last-bit rounding).
//! - The path distance D (spec §7.2) is computed on our own visibility graph (bitangents between
//!   the R = 0.5 circles of convex corners, arcs around corners, Dijkstra); it is exact for the
//!   disc but may differ in the last digits from the reference's graph, which only affects f.

pub mod engine;
pub mod geometry;
pub mod log;
pub mod path;
pub mod rng;
pub mod server;
pub mod setup;
pub mod spatial;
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
