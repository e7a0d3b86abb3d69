//! The `ciberrato` command line: the binary's edge, where errors become messages and exit codes.
//! Each subcommand lives in its own module of [`cli`]; this file parses and dispatches.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::error_line::one_line;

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
    Run(cli::run::RunArgs),
    /// Run the embedded simulator as a drop-in for the reference simulator.
    Sim(cli::sim::SimArgs),
    /// Stress-test a simulator's timing with a full team.
    Stress(cli::stress::StressArgs),
    /// Evaluate the agent over labs, start positions and seeds.
    ///
    /// The runs are summed up per lab, per group of labs sharing the values of index notes
    /// (--group-by KEY[,KEY...]), and in total.
    Eval(cli::eval::EvalArgs),
    /// Generate a seeded set of random labs with an INDEX.tsv for `eval --labs`.
    Labgen(cli::labgen::LabgenArgs),
    /// Score a robot's map or path file against the simulator's mapping.out / planning.out, as
    /// the course's scripts do, and say why.
    Score(cli::score::ScoreArgs),
    /// Write variants of the labs of an index (mirrored, with fresh start poses) and their
    /// INDEX.tsv for `eval --labs`.
    Variants(cli::variants::VariantsArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    // One thread for the team, the embedded simulator and the signals: the robots' tasks hand
    // datagrams to each other without waking another thread (eval makes threads of its own).
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("ciberrato: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    let result = runtime.block_on(async {
        match cli.command {
            Command::Run(args) => cli::run::run(args).await,
            Command::Sim(args) => cli::sim::sim(args).await,
            Command::Stress(args) => cli::stress::stress(args).await,
            Command::Eval(args) => cli::eval::eval(args).await,
            Command::Labgen(args) => cli::labgen::labgen(args),
            Command::Score(args) => cli::score::score(args),
            Command::Variants(args) => cli::variants::variants(args),
        }
    });
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ciberrato: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}
