//! `ciberrato stress`: a simulator's timing measured with a full team.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use clap::Args;
use tokio_util::sync::CancellationToken;

use ciberrato::link::resolve;
use ciberrato::sim::server::StepMode;
use ciberrato::tools::stress::{self as st, AgentKind, StressConfig, StressReport};

use super::slice::SliceArgs;
use super::world::WorldArgs;
use super::{shutdown, write_json};

#[derive(Args, Debug)]
pub struct StressArgs {
    /// Simulator host (`H` or `H:P`); without it the embedded simulator runs in-process.
    #[arg(long)]
    host: Option<String>,
    /// Simulator reception port.
    #[arg(long, default_value_t = 6000)]
    port: u16,
    /// Field N robots at positions 1..N.
    #[arg(long, default_value_t = 5)]
    robots: u32,
    /// Cycles to record per robot.
    #[arg(long, default_value_t = 500)]
    cycles: u32,
    /// CycleTime of the embedded simulator (ms); a remote simulator's comes in its Reply.
    #[arg(long)]
    cycle_ms: Option<u32>,
    /// What answers: `trivial` (fixed zero motors) or `full` (the real agent).
    #[arg(long, default_value = "trivial")]
    agent: AgentKind,
    /// Send every answer this many microseconds after its Measures arrived.
    #[arg(long, default_value_t = 0)]
    reply_delay_us: u64,
    /// Register as a View too and send Start (to drive a simulator nobody starts).
    #[arg(long)]
    start: bool,
    /// Embedded simulator in lockstep: report its throughput instead of a period.
    #[arg(long, conflicts_with = "host")]
    lockstep: bool,
    #[command(flatten)]
    world: WorldArgs,
    #[command(flatten)]
    slice: SliceArgs,
    /// Seed of the full agents and of the embedded simulator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A robot silent this long (ms) stops with an error.
    #[arg(long, default_value_t = 2000)]
    timeout_ms: u64,
    /// Write the report as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Runs the stress test and prints its table; exit code 3 when SIGINT or SIGTERM cut it short,
/// else 1 when a robot stopped with an error.
pub async fn stress(args: StressArgs) -> Result<ExitCode> {
    args.slice.apply();
    let config = StressConfig {
        positions: (1..=args.robots).collect(),
        cycles: args.cycles,
        agent: args.agent,
        reply_delay: Duration::from_micros(args.reply_delay_us),
        send_start: args.start,
        seed: args.seed,
        silence: Duration::from_millis(args.timeout_ms),
        ..StressConfig::default()
    };
    let stop = shutdown::signal_token()?;
    let report = match &args.host {
        Some(host) => {
            if args.cycle_ms.is_some() {
                tracing::warn!("--cycle-ms is ignored: a remote simulator's CycleTime is its own");
            }
            let addr = resolve(host, args.port).await?;
            st::run_remote(addr, &config, stop.clone()).await?
        }
        None => run_embedded(&args, &config, stop.clone()).await?,
    };
    if let Some(path) = &args.json {
        write_json(path, report.to_json())?;
    }
    print!("{}", report.table());
    Ok(if stop.is_cancelled() {
        shutdown::interrupted()
    } else if report.robots.iter().any(|r| r.error.is_some()) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The stress test against the embedded simulator, in real time or lockstep.
async fn run_embedded(
    args: &StressArgs,
    config: &StressConfig,
    stop: CancellationToken,
) -> Result<StressReport> {
    let mut spec = args.world.or_default_map().spec(args.seed);
    spec.cycle_ms = args.cycle_ms;
    let mode = if args.lockstep {
        StepMode::Lockstep
    } else {
        StepMode::RealTime
    };
    Ok(st::run_embedded(spec.load()?, mode, config, stop).await?)
}
