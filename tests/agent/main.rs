//! The agent in closed loop on the embedded simulator: small arenas, the mission rules, a
//! sample of the real competition labs, and the course challenges judged.

#[path = "../support/mod.rs"]
mod support;

mod closed_loop;
mod course;
mod labs;
mod localisation;
mod mission;
