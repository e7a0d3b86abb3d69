//! Reliability: the binary under failure and under signals, fuzzing of every decoder, lossy networks, and the
//! server under bad input.

#[path = "../support/mod.rs"]
mod support;

mod cli;
mod fuzz;
mod lossy;
mod server;
mod signals;
