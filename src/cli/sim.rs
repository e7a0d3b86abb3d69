//! `ciberrato sim`: the embedded simulator as a drop-in for the reference one, until SIGINT
//! (Ctrl-C) or SIGTERM.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use clap::Args;

use ciberrato::sim::Simulator;
use ciberrato::sim::server::{self, ServerConfig, StepMode};
use ciberrato::sim::setup::WorldSpec;

use super::shutdown;
use super::world::WorldArgs;

#[derive(Args, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// Reception port.
    #[arg(long, default_value_t = 6000)]
    port: u16,
    /// Force the GPS on.
    #[arg(long)]
    gps: bool,
    /// Force the beacon sensor on.
    #[arg(long)]
    beacon: bool,
    /// Force the compass on.
    #[arg(long)]
    compass: bool,
    /// Scoring mode 0–7 (0 = competitive; see the `sim` module docs for the others).
    #[arg(long, default_value_t = 0)]
    scoring: u32,
    /// Log file.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Accepted for compatibility with the reference (no GUI here).
    #[arg(long)]
    showactions: bool,
    /// Accepted for compatibility with the reference (no GUI here).
    #[arg(long)]
    showgraph: Option<u32>,
    /// Address to bind (default 127.0.0.1; 0.0.0.0 to serve other machines).
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Step as soon as every robot has answered (or after CycleTime at the latest).
    #[arg(long)]
    lockstep: bool,
    /// Start by itself when N robots are registered.
    #[arg(long)]
    autostart: Option<usize>,
    /// Override SimTime (cycles).
    #[arg(long)]
    sim_time: Option<u32>,
    /// Override CycleTime (ms).
    #[arg(long)]
    cycle_ms: Option<u32>,
}

/// Serves the world until SIGINT or SIGTERM, then shuts the server down (exit code 0).
pub async fn sim(args: SimArgs) -> Result<ExitCode> {
    let spec = WorldSpec {
        lab: args.world.lab.clone(),
        grid: args.world.grid.clone(),
        param: args.world.param.clone(),
        gps: args.gps,
        beacon: args.beacon,
        compass: args.compass,
        sim_time: args.sim_time,
        cycle_ms: args.cycle_ms,
        seed: args.seed,
        scoring: args.scoring,
    };
    let config = spec.load()?;
    let cycle = Duration::from_millis(u64::from(config.params.cycle_time.max(1)));
    let mut sim = Simulator::new(config)?;
    sim.prepare_path_distances();
    let handle = server::spawn(
        sim,
        ServerConfig {
            bind: SocketAddr::new(args.bind, args.port),
            mode: if args.lockstep {
                StepMode::Lockstep
            } else {
                StepMode::RealTime
            },
            cycle,
            autostart: args.autostart,
            announce: true,
            log: args.log.clone(),
            ..ServerConfig::default()
        },
    )
    .await?;
    // Printed once the reception socket is bound and the signals handled, so a script may wait
    // for it.
    let stop = shutdown::signal_token()?;
    println!(
        " CiberRato embedded simulator (ciberrato {})",
        env!("CARGO_PKG_VERSION")
    );
    stop.cancelled().await;
    handle.shutdown().await?;
    Ok(ExitCode::SUCCESS)
}
