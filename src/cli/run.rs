//! `ciberrato run`: field a team against the embedded simulator or a real one, report how it did.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;
use tokio::sync::mpsc::UnboundedSender;
use tokio_util::sync::CancellationToken;

use ciberrato::agent::{Challenge, parse_behaviours};
use ciberrato::link::resolve;
use ciberrato::protocol::{Grid, Lab};
use ciberrato::sim::TrajectoryPoint;
use ciberrato::sim::server::StepMode;
use ciberrato::team::{self, RobotProgress, ScoreSource, TeamConfig, TeamReport};
use ciberrato::tools::episode::first_arrival;
use ciberrato::tools::svg;

use super::challenge;
use super::slice::SliceArgs;
use super::world::WorldArgs;
use super::{progress, shutdown, write_json};

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Field N robots at positions 1..N (default 5; 1 with --challenge).
    #[arg(long, conflicts_with = "pos")]
    robots: Option<u32>,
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
    #[command(flatten)]
    slice: SliceArgs,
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
    /// Play a course challenge (c1 control, c2 mapping, c3 planning, c4 both without GPS and
    /// back home) instead of the
    /// competition: its agent, and on the embedded simulator its lab and scoring mode unless
    /// --lab / --scoring say otherwise.
    #[arg(long, value_parser = parse_challenge)]
    challenge: Option<Challenge>,
    /// Base of the challenge files (BASE.map, BASE.path); default: the robot's name.
    #[arg(long, value_name = "BASE")]
    out: Option<PathBuf>,
    /// Scoring mode of the embedded simulator (0 competition; 1–3 the course's).
    #[arg(long, conflicts_with = "host")]
    scoring: Option<u32>,
}

pub fn parse_challenge(text: &str) -> Result<Challenge, String> {
    Challenge::parse(text).ok_or_else(|| format!("`{text}`: expected c1, c2, c3 or c4"))
}

/// Runs the team; exit code 1 when it did not complete and 3 when SIGINT or SIGTERM cut it
/// short, with the reason on stderr.
pub async fn run(args: RunArgs) -> Result<ExitCode> {
    args.slice.apply();
    let config = team_config(&args)?;
    let shutdown = shutdown::signal_token()?;
    let (progress_tx, display) = progress::start(args.quiet);
    let report = match &args.host {
        Some(host) => {
            let addr = resolve(host, args.port).await?;
            team::run_team(addr, config, ScoreSource::Robots, shutdown, progress_tx).await
        }
        None => run_embedded(&args, config, shutdown, progress_tx).await?,
    };
    if let Some(display) = display {
        let _ = display.await;
    }
    if let Some(path) = &args.json {
        write_json(path, report.to_json())?;
    }
    if !args.quiet {
        match args.challenge {
            Some(challenge) => {
                print!("{}", report.challenge_table());
                let world = args.world.or_course_map(challenge);
                print!("{}", challenge::summary(challenge, &report, &world));
            }
            None => print!("{}", report.table()),
        }
    }
    Ok(if report.end_reason == team::EndReason::Interrupted {
        eprintln!(
            "ciberrato: interrupted at cycle {}; the report covers the run until then",
            report.cycles
        );
        shutdown::interrupted()
    } else if report.completed() {
        ExitCode::SUCCESS
    } else {
        eprintln!("ciberrato: {}", failure_line(&report));
        ExitCode::from(1)
    })
}

/// The team the arguments describe: its positions, names, seed, behaviours and timeout.
fn team_config(args: &RunArgs) -> Result<TeamConfig> {
    let behaviours = match &args.behaviours {
        Some(list) => parse_behaviours(list)?,
        None => ciberrato::agent::default_behaviours(),
    };
    let robots = args
        .robots
        .unwrap_or(if args.challenge.is_some() { 1 } else { 5 });
    let positions: Vec<u32> = match args.pos {
        Some(k) => vec![k],
        None => (1..=robots).collect(),
    };
    Ok(TeamConfig {
        positions,
        name_prefix: args.name_prefix.clone(),
        seed: args.seed,
        behaviours,
        timeout: Duration::from_millis(args.timeout_ms),
        send_start: args.start,
        challenge: args.challenge,
        files_base: args.out.clone(),
        record_estimates: args.svg.is_some(),
        ..TeamConfig::default()
    })
}

/// The team against the embedded simulator, with the SVG of its trajectories if asked for.
async fn run_embedded(
    args: &RunArgs,
    config: TeamConfig,
    shutdown: CancellationToken,
    progress_tx: Option<UnboundedSender<RobotProgress>>,
) -> Result<TeamReport> {
    let world = match args.challenge {
        Some(challenge) => args.world.or_course_map(challenge),
        None => args.world.or_default_map(),
    };
    let mut spec = world.spec(args.seed);
    spec.scoring = args
        .scoring
        .or(args.challenge.map(Challenge::scoring_mode))
        .unwrap_or(0);
    let sim_config = spec.load()?;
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
        write_run_svg(path, &pictured.0, &pictured.1, &trajectories, &report)?;
    }
    Ok(report)
}

/// Why a run did not complete, in one line for stderr (the table, when shown, has the details).
fn failure_line(report: &TeamReport) -> String {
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

/// The lab with every robot's true trajectory and its own estimate of it, as an SVG file.
fn write_run_svg(
    path: &Path,
    lab: &Lab,
    grid: &Grid,
    trajectories: &[(u32, Vec<TrajectoryPoint>)],
    report: &TeamReport,
) -> Result<()> {
    let tracks: Vec<svg::RobotTrack> = trajectories
        .iter()
        .map(|(id, points)| svg::RobotTrack {
            label: format!("pos {id}"),
            arrival_cycle: first_arrival(lab, points),
            points: points.clone(),
            estimate: estimate_in_lab(grid, report, *id),
        })
        .collect();
    std::fs::write(path, svg::render(lab, grid, &tracks, &lab.name))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Robot `pos`'s estimated path, moved from its start-relative frame to the lab's.
fn estimate_in_lab(grid: &Grid, report: &TeamReport, pos: u32) -> Vec<(f64, f64)> {
    let start = pos
        .checked_sub(1)
        .and_then(|i| grid.positions.get(i as usize));
    let robot = report.robots.iter().find(|r| r.pos == pos);
    match (start, robot) {
        (Some(start), Some(robot)) => robot
            .estimated_path
            .iter()
            .map(|&(x, y)| (x + start.x, y + start.y))
            .collect(),
        _ => Vec::new(),
    }
}
