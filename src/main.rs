//! The `ciberrato` command line: the binary's edge, where errors become messages and exit codes.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "ciberrato",
    version,
    about = "A CiberRato team, its tools and an embedded simulator"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Field a team against the embedded simulator (default) or a real one (--host).
    Run,
    /// Run the embedded simulator as a drop-in for the reference simulator.
    Sim,
    /// Stress-test a simulator's timing with a full team.
    Stress,
    /// Evaluate the agent over labs, start positions and seeds.
    Eval,
}

fn not_yet(name: &str) -> ExitCode {
    eprintln!("ciberrato {name}: not yet implemented");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run => not_yet("run"),
        Command::Sim => not_yet("sim"),
        Command::Stress => not_yet("stress"),
        Command::Eval => not_yet("eval"),
    }
}
