//! The embedded simulator: step engine, scoring, robustness, reproducibility, golden traces (in
//! process and over UDP), the UDP server, the `sim` command line and the course's ground-truth files.

#[path = "../support/mod.rs"]
mod support;

mod cli;
mod course_files;
mod engine;
mod reproducible;
mod robust;
mod scoring;
mod server;
mod traces;
mod traces_udp;
