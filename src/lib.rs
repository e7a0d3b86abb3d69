//! # ciberrato
//!
//! A whole CiberRato team in one process: reactive, behaviour-based robots, the wire protocol of
//! the reference simulator, and an embedded simulator to run, test and evaluate without it.
//!
//! ## Module map (dependencies point down the list, never up)
//!
//! | module | concept |
//! |---|---|
//! | [`protocol`] | typed messages of both directions, their XML codec, lab/grid/parameter files; a leaf |
//! | [`sensors`] | the sensor cache: latest value of each sensor and the cycle it was measured in |
//! | [`agent`] | percept, motion, pose estimate, the subsumption arbiter and its behaviours; Measures in, Actions out, no I/O |
//! | [`link`] | one robot's async UDP link to a simulator: registration, the port switch, timeouts |
//! | [`sim`] | the embedded simulator: world, physics, sensors, scoring, step engine, true trajectories, UDP server; knows no agent, team or tools |
//! | [`team`] | the supervisor: one task per robot wiring link + cache + agent, timeouts, the final report |
//! | [`tools`] | what sits on top: timing stress test, batch evaluation, seeded random labs, variants of existing labs, SVG pictures |

pub mod agent;
pub mod link;
pub mod protocol;
pub mod sensors;
pub mod sim;
pub mod team;
pub mod tools;
