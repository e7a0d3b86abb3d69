//! The agent in closed loop on the embedded simulator: small arenas, the mission rules, and a
//! sample of the real competition labs.

#[path = "../support/mod.rs"]
mod support;

mod closed_loop;
mod labs;
mod mission;
