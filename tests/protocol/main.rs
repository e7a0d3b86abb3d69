//! The wire protocol and its files: real datagrams, decoding rules, codec properties, lab, grid
//! and parameter files.

#[path = "../support/mod.rs"]
mod support;

mod decode_rules;
mod files;
mod props;
mod wire;
