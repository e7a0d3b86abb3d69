//! The `ciberrato` command line: the binary's edge, where errors become messages and exit codes.

use std::io::IsTerminal;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use tokio_util::sync::CancellationToken;

use ciberrato::agent::parse_behaviours;
use ciberrato::link::resolve;
use ciberrato::sim::Simulator;
use ciberrato::sim::server::{self, ServerConfig, StepMode};
use ciberrato::sim::setup::WorldSpec;
use ciberrato::team::{self, ScoreSource, TeamConfig};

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
    Run(RunArgs),
    /// Run the embedded simulator as a drop-in for the reference simulator.
    Sim(SimArgs),
    /// Stress-test a simulator's timing with a full team.
    Stress(StressArgs),
    /// Evaluate the agent over labs, start positions and seeds.
    ///
    /// The runs are summed up per lab, per group of labs sharing the values of index notes
    /// (--group-by KEY[,KEY...]), and in total.
    Eval(EvalArgs),
    /// Generate a seeded set of random labs with an INDEX.tsv for `eval --labs`.
    Labgen(LabgenArgs),
    /// Write variants of the labs of an index (mirrored, with fresh start poses) and their
    /// INDEX.tsv for `eval --labs`.
    Variants(VariantsArgs),
}

/// Lab, grid and parameter files, as the reference simulator takes them.
#[derive(Args, Debug, Clone, Default)]
struct WorldArgs {
    /// Lab file (reference format).
    #[arg(long)]
    lab: Option<PathBuf>,
    /// Start grid file.
    #[arg(long)]
    grid: Option<PathBuf>,
    /// Parameter file.
    #[arg(long)]
    param: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct RunArgs {
    /// Field N robots at positions 1..N.
    #[arg(long, default_value_t = 5, conflicts_with = "pos")]
    robots: u32,
    /// Run a single robot at grid position K.
    #[arg(long)]
    pos: Option<u32>,
    /// Simulator host (`H` or `H:P`); without it the embedded simulator runs in-process.
    #[arg(long)]
    host: Option<String>,
    /// Simulator reception port.
    #[arg(long, default_value_t = 6000)]
    port: u16,
    /// Robot names are PREFIX<pos>.
    #[arg(long = "name", default_value = "ciberrato")]
    name_prefix: String,
    #[command(flatten)]
    world: WorldArgs,
    /// Seed of the agents (and of the embedded simulator's noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Embedded simulator in real time (one step per CycleTime) instead of lockstep.
    #[arg(long)]
    realtime: bool,
    /// Register as a View too and send Start (to drive a headless simulator).
    #[arg(long)]
    start: bool,
    /// A robot silent this long (ms) is lost.
    #[arg(long, default_value_t = 2000)]
    timeout_ms: u64,
    /// Behaviour priority list, highest first.
    #[arg(long)]
    behaviours: Option<String>,
    /// Write the report as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// No live progress line and no table.
    #[arg(long)]
    quiet: bool,
    /// Write an SVG of the lab and every robot's true trajectory (embedded simulator only).
    #[arg(long, conflicts_with = "host")]
    svg: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct EvalArgs {
    /// An index (INDEX.tsv: lab<TAB>grid[<TAB>notes] lines), a directory of labs, or one lab file.
    #[arg(long)]
    labs: PathBuf,
    /// Start grid for every lab (overrides the index).
    #[arg(long)]
    grid: Option<PathBuf>,
    /// Parameter file (over the reference defaults with the beacon sensor on).
    #[arg(long)]
    param: Option<PathBuf>,
    /// Runs per lab and start position.
    #[arg(long, default_value_t = 3)]
    seeds: u32,
    /// Base seed every run's seeds derive from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// 1: one robot per run from each start position; N > 1: positions 1..N together.
    #[arg(long, default_value_t = 1)]
    robots: u32,
    /// Override SimTime (cycles); 1800 unless the parameter file says otherwise.
    #[arg(long)]
    sim_time: Option<u32>,
    /// Behaviour priority list, highest first.
    #[arg(long)]
    behaviours: Option<String>,
    /// Worker threads (default: the available parallelism).
    #[arg(long)]
    jobs: Option<usize>,
    /// Write the report as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write one SVG per run into this directory.
    #[arg(long)]
    svg_dir: Option<PathBuf>,
    /// Also sum up the labs by these keys of the index's notes (`key=value` tokens, as labgen
    /// writes them), one line per combination of values, e.g. `--group-by high,radius`; a lab
    /// without a key counts as `key=-`.
    #[arg(long, value_name = "KEY[,KEY...]", value_delimiter = ',')]
    group_by: Vec<String>,
    /// No progress bar and no table.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args, Debug)]
struct VariantsArgs {
    /// The index of the labs to vary (`lab<TAB>grid` per line, paths relative to it).
    #[arg(long)]
    labs: PathBuf,
    /// Variants per lab.
    #[arg(long, default_value_t = 4)]
    count: usize,
    /// Seed of the set (variant k of lab n derives its seed from it, n and k).
    #[arg(long)]
    seed: u64,
    /// Directory to write the labs, grids and INDEX.tsv into (created if missing).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct LabgenArgs {
    /// Number of labs.
    #[arg(long)]
    count: usize,
    /// Seed of the set (lab k's seed derives from it and k).
    #[arg(long)]
    seed: u64,
    /// Directory to write the labs, grids and INDEX.tsv into (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Probability that a lab has high walls (above the beacon).
    #[arg(long)]
    high_walls: Option<f64>,
    /// Lab width.
    #[arg(long)]
    width: Option<f64>,
    /// Lab height.
    #[arg(long)]
    height: Option<f64>,
    /// Beacon targets per lab (target k at beacon k): N, or A..B drawn uniformly per lab (both
    /// ends included). Default 1.
    #[arg(long, value_name = "N|A..B")]
    targets: Option<String>,
    /// Give labs a home area (one more target, no beacon, centred on start position 1, the
    /// other starts around it): every lab, or each with probability P.
    #[arg(long, value_name = "P", num_args = 0..=1, default_missing_value = "1")]
    home_area: Option<f64>,
    /// Home-area radii to draw from (default 2.0,2.5).
    #[arg(long, value_name = "R[,R...]", value_delimiter = ',')]
    home_radius: Vec<f64>,
}

#[derive(Args, Debug)]
struct SimArgs {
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
    bind: std::net::IpAddr,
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

#[derive(Args, Debug)]
struct StressArgs {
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
    agent: ciberrato::tools::stress::AgentKind,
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

/// The default map of the main job, relative to the crate (or the working directory).
fn default_map() -> WorldArgs {
    let root = [
        PathBuf::from("maps/default"),
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps/default"),
    ]
    .into_iter()
    .find(|p| p.is_dir())
    .unwrap_or_else(|| PathBuf::from("maps/default"));
    WorldArgs {
        lab: Some(root.join("lab.xml")),
        grid: Some(root.join("grid.xml")),
        param: Some(root.join("params.xml")),
    }
}

fn world_spec(world: &WorldArgs, seed: u64) -> WorldSpec {
    WorldSpec {
        lab: world.lab.clone(),
        grid: world.grid.clone(),
        param: world.param.clone(),
        seed,
        ..WorldSpec::default()
    }
}

fn ctrl_c_token() -> CancellationToken {
    let token = CancellationToken::new();
    let on_signal = token.clone();
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_ok() {
            on_signal.cancel();
        }
    });
    token
}

async fn run(args: RunArgs) -> Result<ExitCode> {
    let behaviours = match &args.behaviours {
        Some(list) => parse_behaviours(list)?,
        None => ciberrato::agent::default_behaviours(),
    };
    let positions: Vec<u32> = match args.pos {
        Some(k) => vec![k],
        None => (1..=args.robots).collect(),
    };
    let config = TeamConfig {
        positions,
        name_prefix: args.name_prefix.clone(),
        seed: args.seed,
        behaviours,
        timeout: Duration::from_millis(args.timeout_ms),
        send_start: args.start,
        ..TeamConfig::default()
    };
    let shutdown = ctrl_c_token();
    let (progress_tx, progress) = if !args.quiet && std::io::stdout().is_terminal() {
        let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
        (Some(tx), Some(rx))
    } else {
        (None, None)
    };
    let display = progress.map(|rx| tokio::spawn(show_progress(rx)));

    let report = match &args.host {
        Some(host) => {
            let addr = resolve(host, args.port).await?;
            team::run_team(addr, config, ScoreSource::Robots, shutdown, progress_tx).await
        }
        None => {
            let world = if args.world.lab.is_some()
                || args.world.grid.is_some()
                || args.world.param.is_some()
            {
                args.world.clone()
            } else {
                default_map()
            };
            let sim_config = world_spec(&world, args.seed).load()?;
            let pictured = (sim_config.lab.clone(), sim_config.grid.clone());
            let mode = if args.realtime {
                StepMode::RealTime
            } else {
                StepMode::Lockstep
            };
            let (report, trajectories) = team::run_embedded_recorded(
                sim_config,
                mode,
                config,
                shutdown,
                progress_tx,
                args.svg.is_some(),
            )
            .await?;
            if let Some(path) = &args.svg {
                write_run_svg(path, &pictured.0, &pictured.1, &trajectories)?;
            }
            report
        }
    };
    if let Some(display) = display {
        let _ = display.await;
    }
    if let Some(path) = &args.json {
        std::fs::write(path, report.to_json())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if !args.quiet {
        print!("{}", report.table());
    }
    Ok(if report.completed() {
        ExitCode::SUCCESS
    } else {
        eprintln!("ciberrato: {}", failure_line(&report));
        ExitCode::from(1)
    })
}

/// Why a run did not complete, in one line for stderr (the table, when shown, has the details).
fn failure_line(report: &team::TeamReport) -> String {
    let first_error = report
        .robots
        .iter()
        .find_map(|r| r.error.as_deref())
        .unwrap_or("no error recorded");
    let failed = report
        .robots
        .iter()
        .filter(|r| {
            matches!(
                r.status,
                team::RobotStatus::Lost | team::RobotStatus::Refused
            )
        })
        .count();
    match report.end_reason {
        team::EndReason::SimulatorVanished if report.cycles == 0 => {
            format!("the simulator never answered: {first_error}")
        }
        team::EndReason::SimulatorVanished => format!(
            "the simulator vanished: every robot lost after cycle {} ({first_error})",
            report.cycles
        ),
        team::EndReason::NoRobot => format!("no robot was accepted ({first_error})"),
        _ => format!(
            "{failed} of {} robots lost or refused ({first_error})",
            report.robots.len()
        ),
    }
}

fn write_run_svg(
    path: &std::path::Path,
    lab: &ciberrato::protocol::Lab,
    grid: &ciberrato::protocol::Grid,
    trajectories: &[(u32, Vec<ciberrato::sim::TrajectoryPoint>)],
) -> Result<()> {
    use ciberrato::tools::{episode::first_arrival, svg};
    let tracks: Vec<svg::RobotTrack> = trajectories
        .iter()
        .map(|(id, points)| svg::RobotTrack {
            label: format!("pos {id}"),
            arrival_cycle: first_arrival(lab, points),
            points: points.clone(),
        })
        .collect();
    std::fs::write(path, svg::render(lab, grid, &tracks, &lab.name))
        .with_context(|| format!("cannot write {}", path.display()))
}

fn eval(args: EvalArgs) -> Result<ExitCode> {
    use ciberrato::tools::eval::{EvalConfig, eval_parameters, load_cases, run_count, run_eval};
    let behaviours = match &args.behaviours {
        Some(list) => parse_behaviours(list)?,
        None => ciberrato::agent::default_behaviours(),
    };
    let labs = load_cases(&args.labs, args.grid.as_deref())?;
    for key in args
        .group_by
        .iter()
        .map(|k| k.trim())
        .filter(|k| !k.is_empty())
    {
        if !labs.iter().any(|c| c.notes.contains_key(key)) {
            eprintln!(
                "warning: no lab of {} has a note `{key}=...`; they all group as `{key}=-`",
                args.labs.display()
            );
        }
    }
    let config = EvalConfig {
        labs,
        params: eval_parameters(args.param.as_deref(), args.sim_time)?,
        seeds: args.seeds,
        robots: args.robots,
        behaviours,
        base_seed: args.seed,
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        svg_dir: args.svg_dir.clone(),
        group_by: args.group_by.clone(),
    };
    let bar = if !args.quiet && std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(run_count(&config) as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})",
        ) {
            bar.set_style(style);
        }
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let started = std::time::Instant::now();
    let report = run_eval(&config, &|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed();
    if let Some(path) = &args.json {
        std::fs::write(path, report.to_json())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if !args.quiet {
        print!("{}", report.table());
        println!(
            "{} runs in {:.1} s on {} thread(s)",
            report.runs.len(),
            elapsed.as_secs_f64(),
            config.jobs
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn labgen(args: LabgenArgs) -> Result<ExitCode> {
    use ciberrato::tools::labgen::{LabGenConfig, parse_beacon_targets, write_set};
    let defaults = LabGenConfig::default();
    let beacon_targets = match &args.targets {
        Some(text) => parse_beacon_targets(text)?,
        None => defaults.beacon_targets.clone(),
    };
    let home_radii = if args.home_radius.is_empty() {
        defaults.home_radii.clone()
    } else {
        args.home_radius
    };
    let config = LabGenConfig {
        width: args.width.unwrap_or(defaults.width),
        height: args.height.unwrap_or(defaults.height),
        high_wall_probability: args.high_walls.unwrap_or(defaults.high_wall_probability),
        beacon_targets,
        home_area_probability: args.home_area.unwrap_or(defaults.home_area_probability),
        home_radii,
        ..defaults
    };
    let index = write_set(&args.out, args.count, args.seed, &config)?;
    println!("{}", index.display());
    Ok(ExitCode::SUCCESS)
}

fn variants(args: VariantsArgs) -> Result<ExitCode> {
    use ciberrato::tools::variants::{VariantConfig, write_variants};
    let index = write_variants(
        &args.labs,
        &args.out,
        args.count,
        args.seed,
        &VariantConfig::default(),
    )?;
    println!("{}", index.display());
    Ok(ExitCode::SUCCESS)
}

async fn show_progress(mut rx: tokio::sync::mpsc::UnboundedReceiver<team::RobotProgress>) {
    use std::collections::BTreeMap;
    use std::io::Write;
    let mut robots: BTreeMap<u32, team::RobotProgress> = BTreeMap::new();
    let mut last = std::time::Instant::now();
    while let Some(p) = rx.recv().await {
        robots.insert(p.pos, p);
        if last.elapsed() < Duration::from_millis(100) {
            continue;
        }
        last = std::time::Instant::now();
        let cycle = robots.values().map(|r| r.time).max().unwrap_or(0);
        let line: Vec<String> = robots
            .values()
            .map(|r| {
                format!(
                    "{}:{}",
                    r.pos,
                    r.behaviour.unwrap_or_else(|| r.status.label())
                )
            })
            .collect();
        print!("\rcycle {cycle:>5}  {}\x1b[K", line.join("  "));
        let _ = std::io::stdout().flush();
    }
    println!();
}

async fn sim(args: SimArgs) -> Result<ExitCode> {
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
    // Printed once the reception socket is bound, so a script may wait for it.
    println!(
        " CiberRato embedded simulator (ciberrato {})",
        env!("CARGO_PKG_VERSION")
    );
    let stop = ctrl_c_token();
    stop.cancelled().await;
    handle.shutdown().await?;
    Ok(ExitCode::SUCCESS)
}

async fn stress(args: StressArgs) -> Result<ExitCode> {
    use ciberrato::tools::stress::{self as st, StressConfig};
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
    let stop = ctrl_c_token();
    let report = match &args.host {
        Some(host) => {
            if args.cycle_ms.is_some() {
                tracing::warn!("--cycle-ms is ignored: a remote simulator's CycleTime is its own");
            }
            let addr = resolve(host, args.port).await?;
            st::run_remote(addr, &config, stop).await?
        }
        None => {
            let world = if args.world.lab.is_some()
                || args.world.grid.is_some()
                || args.world.param.is_some()
            {
                args.world.clone()
            } else {
                default_map()
            };
            let mut spec = world_spec(&world, args.seed);
            spec.cycle_ms = args.cycle_ms;
            let mode = if args.lockstep {
                StepMode::Lockstep
            } else {
                StepMode::RealTime
            };
            st::run_embedded(spec.load()?, mode, &config, stop).await?
        }
    };
    if let Some(path) = &args.json {
        std::fs::write(path, report.to_json())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    print!("{}", report.table());
    Ok(if report.robots.iter().any(|r| r.error.is_some()) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The error and its causes on one line, each cause once: a message that already quotes its
/// cause (as `FileError` does) is not followed by it again.
fn one_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line.replace(['\n', '\r'], " ")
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
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("ciberrato: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    let result = runtime.block_on(async {
        match cli.command {
            Command::Run(args) => run(args).await,
            Command::Sim(args) => sim(args).await,
            Command::Stress(args) => stress(args).await,
            // CPU-bound on its own threads; blocking the main future is harmless here.
            Command::Eval(args) => eval(args),
            Command::Labgen(args) => labgen(args),
            Command::Variants(args) => variants(args),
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
