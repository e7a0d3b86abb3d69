//! Helpers shared by the integration test suites, one helper per concept. Each suite includes
//! this module with `#[path = "../support/mod.rs"] mod support;` and uses what it needs, so some
//! helpers are unused in any one suite.
#![allow(dead_code)]

pub mod fixtures;
pub mod process;
pub mod scratch;
pub mod sim;
pub mod udp;
