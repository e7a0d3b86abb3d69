//! The embedded simulator: a faithful, deterministic re-implementation of the reference CiberRato
//! simulator's step engine (world, physics, sensors, scoring, state machines). It knows no
//! sockets and no agent: a server feeds it typed messages and sends what [`StepOutput`] holds.
//!
//! # Files
//! - `engine.rs`: the [`Simulator`], its public types and the order of one step;
//! - `robot.rs`: one robot's state, its noise streams and latency FIFOs;
//! - `actions.rs`: reading the queued actions (motors, LEDs, sensor requests, Say);
//! - `registration.rs`: check-in of robots, viewers and panels;
//! - `viewers.rs`: viewer commands (Reset included) and the views sent to viewers;
//! - `physics.rs`: motors, collisions with walls and robots, the commit of a running step;
//! - `sensing.rs`: every sensor's reading into its FIFO, and the Measures built from them;
//! - [`scoring`]: the modes, their maps and loops, the path distance D and the score updates;
//! - [`course_map`]: `mapping.out` / `planning.out` of the course challenges;
//! - `world.rs`: the wall queries the steps make, through the uniform grid of [`spatial`];
//! - [`geometry`], [`path`], [`rng`]: plane geometry, the path distance graph, seeded noise;
//! - [`TrajectoryPoint`], [`TrajectoryRecorder`]: true poses of every running step;
//! - [`server`]: the UDP server around the engine (`server/inbound.rs`: the datagrams in),
//!   writing the [`log`] file;
//! - [`setup`]: a configuration from files and switches; [`trace`]: golden traces.
//!
//! Every scoring mode of spec §7.3 is implemented (see below); numbers above 7 are refused with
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
//! # Scoring modes other than 0 (spec §7.3, which is brief: our reading)
//! Common: P starts at 0 in every mode but 0; EndLed → FINISHED as in mode 0; collisions are
//! counted on rising edges as in mode 0.
//! - **2 MAPPING, 3 PLANNING**: the competitive score function of mode 0, P from 0. At the first
//!   running step [`StepOutput::map_file`] carries the ground-truth file, which the server writes
//!   to `mapping.out` / `planning.out` in [`server::ServerConfig::map_dir`], byte for byte as
//!   the reference writes it (the course's rules: [`course_map`]; centred on the start cell of
//!   grid position 1). Where the course labs do not say (a target that cannot be reached), no
//!   tour lines are written.
//! - **1 CONTROL** (higher is better): the loop is traced for every grid position when the
//!   simulator is built (the reference traces it when the robot first runs, and exits without
//!   one; we refuse to build with [`SimError::NoControlLoop`]). From the start cell (⌊x/2⌋,
//!   ⌊y/2⌋) it goes east, then at each cell straight, right or left (the NEW order), the first
//!   whose centre-to-centre segment meets no solid wall and stays in the lab, until it is back
//!   at the start cell; a dead end or a first step east that is blocked means no loop. Each
//!   running step: P −= the collision penalties of a rising edge; if the robot's cell is the
//!   next loop cell in order, P += 10 (laps go on round the loop); score = P. EndLed leaves the
//!   penalties alone: the loop points are dropped (as the reference does, traces/08-c1-control).
//! - **4 LINE CONTROL 2022 / 7 LINE CONTROL 2023**: the path is the cells of side 1 (mode 4) or
//!   0.5 (mode 7) whose centre lies on a line (a wall of height ≤ 0). Each running step: off the
//!   path, P −= 10; on a path cell not entered before, P += 10 ("per next cell": re-entering a
//!   cell earns nothing, so dithering across a cell border does not pay); score = P. Mode 7's
//!   45° lines are simply the diagonal cells of the 0.5 grid that the lines cover; collisions
//!   cost nothing (the spec names no penalty).
//! - **5 LINE MAPPING / 6 LINE PLANNING 2022**: P −= the collision penalties of a rising edge,
//!   P += 10 in every running step in which the robot's centre is more than 0.5 from every wall,
//!   line and border; score = P. The map file (`mapping.out` / `planning.out`) is the grid above
//!   on cells of side 1 over the lines: `X` for a cell whose centre is on a line, `X` between
//!   two cells when the midpoint of their centres is on a line, a space otherwise; mode 6 adds
//!   the target digits and the tour over the line links.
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
//! - At most [`server::ServerConfig::max_viewers`] (64) viewers and panels are kept; further
//!   View/Panel registrations get no answer and are counted (the reference keeps every one).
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

mod actions;
pub mod course_map;
pub mod engine;
pub mod geometry;
pub mod log;
pub mod path;
mod physics;
mod registration;
pub mod rng;
mod robot;
pub mod scoring;
mod sensing;
pub mod server;
pub mod setup;
pub mod spatial;
pub mod trace;
mod trajectory;
mod viewers;
mod world;

pub use engine::{
    ClientToken, RegistrationOutcome, RobotSnapshot, SimConfig, SimState, Simulator, StepOutput,
};
pub use trajectory::{TrajectoryPoint, TrajectoryRecorder};

/// Why a simulator cannot be built.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SimError {
    #[error("scoring mode {0} does not exist (0 to 7)")]
    UnsupportedScoring(u32),
    #[error("scoring mode 1 (CONTROL): no closed loop of cells from grid position {position}")]
    NoControlLoop { position: usize },
    #[error("the grid has no start position")]
    EmptyGrid,
    #[error("invalid lab: {0}")]
    InvalidLab(String),
}
