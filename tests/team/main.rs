//! The team supervisor and one robot's UDP link, against the embedded simulator and small
//! in-test peers on loopback.

#[path = "../support/mod.rs"]
mod support;

mod link;
mod team;
