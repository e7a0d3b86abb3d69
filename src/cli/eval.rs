//! `ciberrato eval`: the agent over labs, start positions and seeds, summed up per lab, group
//! and in total.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use ciberrato::agent::{Challenge, parse_behaviours};
use ciberrato::tools::eval::{
    EvalConfig, Interrupted, LabCase, eval_parameters, load_cases, run_count, run_eval_until,
    versus_lone_until,
};
use ciberrato::tools::shard::{Shard, read_json};

use super::{shutdown, write_json};

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// An index (INDEX.tsv: lab<TAB>grid[<TAB>notes] lines), a directory of labs, or one lab file.
    #[arg(long, required_unless_present = "merge")]
    labs: Option<PathBuf>,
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
    /// Evaluate a course challenge (c1, c2, c3) instead of the competition: the judge's scores
    /// per lab (the parameters default to the challenge's shipped config, or a config.xml next
    /// to the index).
    #[arg(long, value_parser = super::run::parse_challenge)]
    challenge: Option<Challenge>,
    /// Make only the K-th of N disjoint parts of the runs (1 <= K <= N); `--merge` puts the
    /// parts' JSON reports back together.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// With --robots N > 1: also run lone robots from starts 1..N on the same labs and seeds,
    /// and report the team's figures beside theirs (twice the runs).
    #[arg(long, conflicts_with_all = ["shard", "challenge"])]
    versus_lone: bool,
    /// Merge the JSON reports of every shard of one sweep into the report of the whole sweep
    /// (written with --json, its table printed unless --quiet); nothing is run.
    #[arg(long, num_args = 1.., value_name = "SHARD.json", conflicts_with_all = ["labs", "shard"])]
    merge: Vec<PathBuf>,
}

/// Runs the evaluation, writes its JSON, prints its table and timing unless quiet. SIGINT and
/// SIGTERM start no further run: the report of the runs made is written, and the exit code is
/// [`shutdown::INTERRUPTED`].
pub async fn eval(args: EvalArgs) -> Result<ExitCode> {
    if !args.merge.is_empty() {
        return merge(&args);
    }
    let stop = Arc::new(AtomicBool::new(false));
    let shutdown = shutdown::signal_token()?;
    let on_signal = Arc::clone(&stop);
    let watcher = tokio::spawn(async move {
        shutdown.cancelled().await;
        on_signal.store(true, Ordering::Relaxed);
    });
    // The sweep runs on threads of its own; this thread serves the signals meanwhile.
    let result = tokio::task::spawn_blocking(move || sweep(&args, &stop)).await;
    watcher.abort();
    result.context("the evaluation's thread panicked")?
}

/// The sweep of `eval`, stopping early once `stop` is set.
fn sweep(args: &EvalArgs, stop: &AtomicBool) -> Result<ExitCode> {
    let Some(labs_path) = &args.labs else {
        bail!("--labs is required");
    };
    if let Some(challenge) = args.challenge {
        return eval_challenge(args, labs_path, challenge, stop);
    }
    let behaviours = match &args.behaviours {
        Some(list) => parse_behaviours(list)?,
        None => ciberrato::agent::default_behaviours(),
    };
    let labs = load_cases(labs_path, args.grid.as_deref())?;
    warn_missing_keys(labs_path, &args.group_by, &labs);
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
        shard: args.shard,
    };
    if args.versus_lone && config.robots < 2 {
        bail!("--versus-lone needs --robots 2 or more");
    }
    let runs = run_count(&config);
    tracing::info!("eval: {runs} runs on {} thread(s)", config.jobs);
    let bar = progress_bar(args.quiet, runs as u64);
    let started = std::time::Instant::now();
    let mut report = run_eval_until(&config, &|done, _| bar.set_position(done as u64), stop)?;
    bar.finish_and_clear();
    if args.versus_lone && report.interrupted.is_none() {
        let lone_runs = lone_run_count(&config);
        let bar = progress_bar(args.quiet, lone_runs as u64);
        let progress = |done, _| bar.set_position(done as u64);
        report.versus_lone = versus_lone_until(&config, &report, &progress, stop)?;
        bar.finish_and_clear();
        if report.versus_lone.is_none() {
            // The team's runs are whole; the lone ones are what the stop cut short.
            report.interrupted = Some(Interrupted {
                runs: report.runs.len(),
                of: report.runs.len() + lone_runs,
            });
        }
    }
    let elapsed = started.elapsed();
    if let Some(path) = &args.json {
        write_json(path, report.to_json())?;
    }
    if !args.quiet {
        print!("{}", report.table());
        if let Some(versus) = &report.versus_lone {
            print!("{}", versus.table());
        }
        let part = report.shard.as_ref().map_or(String::new(), |s| {
            format!(
                " (shard {}/{} of a sweep of {})",
                s.index, s.count, s.sweep_runs
            )
        });
        println!(
            "{} runs{part} in {:.1} s on {} thread(s)",
            report.runs.len(),
            elapsed.as_secs_f64(),
            config.jobs
        );
    }
    Ok(ended(report.interrupted))
}

/// The exit code of a sweep, and the line that says a stop cut it short.
fn ended(interrupted: Option<Interrupted>) -> ExitCode {
    match interrupted {
        Some(Interrupted { runs, of }) => {
            eprintln!("ciberrato: interrupted after {runs} of {of} runs; the report holds those");
            shutdown::interrupted()
        }
        None => ExitCode::SUCCESS,
    }
}

/// Warns of each `--group-by` key no lab's notes have: every lab would group as `key=-`.
fn warn_missing_keys(index: &std::path::Path, group_by: &[String], labs: &[LabCase]) {
    for key in group_by.iter().map(|k| k.trim()).filter(|k| !k.is_empty()) {
        if !labs.iter().any(|c| c.notes.contains_key(key)) {
            eprintln!(
                "warning: no lab of {} has a note `{key}=...`; they all group as `{key}=-`",
                index.display()
            );
        }
    }
}

/// A bar of `runs` on stderr when it is a terminal and not `quiet`; a hidden one otherwise.
fn progress_bar(quiet: bool, runs: u64) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(runs);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {elapsed} (eta {eta})")
    {
        bar.set_style(style);
    }
    bar
}

/// `eval --challenge`: every lab × seed judged as the course judges it.
fn eval_challenge(
    args: &EvalArgs,
    labs_path: &std::path::Path,
    challenge: Challenge,
    stop: &AtomicBool,
) -> Result<ExitCode> {
    use ciberrato::tools::challenge::eval::{
        ChallengeEvalConfig, challenge_run_count, eval_challenge_until,
    };
    let labs = load_cases(labs_path, args.grid.as_deref())?;
    let param = args.param.clone().or_else(|| {
        let beside = labs_path.parent().map(|d| d.join("config.xml"));
        beside.filter(|p| labs_path.is_file() && p.is_file())
    });
    let mut world = super::world::WorldArgs::default().or_course_map(challenge);
    if param.is_some() {
        world.param = param;
    }
    let mut params = ciberrato::protocol::Parameters::default();
    if let Some(path) = &world.param {
        ciberrato::protocol::files::load_parameters(path, &mut params)?;
    }
    if let Some(t) = args.sim_time {
        params.sim_time = t;
    }
    let missing = challenge.missing_sensors(&params);
    if !missing.is_empty() {
        eprintln!(
            "ciberrato: warning: {}: the parameters switch off {}; dead reckoning stands in",
            challenge.name(),
            missing.join(", ")
        );
    }
    let config = ChallengeEvalConfig {
        challenge,
        labs,
        params,
        seeds: args.seeds,
        base_seed: args.seed,
        jobs: args.jobs.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        }),
        shard: args.shard,
    };
    let runs = challenge_run_count(&config);
    tracing::info!("eval: {runs} runs on {} thread(s)", config.jobs);
    let bar = progress_bar(args.quiet, runs as u64);
    let report = eval_challenge_until(&config, |n| bar.set_position(n as u64), stop);
    bar.finish_and_clear();
    if let Some(path) = &args.json {
        write_json(path, serde_json::to_string_pretty(&report)?)?;
    }
    if !args.quiet {
        print!("{}", report.table());
    }
    Ok(ended(report.interrupted))
}

/// `eval --merge`: the shards' reports of one sweep (of `eval` or of `eval --challenge`) as the
/// report of the whole sweep.
fn merge(args: &EvalArgs) -> Result<ExitCode> {
    let mut files = Vec::with_capacity(args.merge.len());
    for path in &args.merge {
        files.push((path.clone(), read_json(path)?));
    }
    let challenges = files
        .iter()
        .filter(|(_, json)| json.get("challenge").is_some())
        .count();
    let (json, table) = if challenges == 0 {
        let report = ciberrato::tools::eval::merge(files)?;
        (report.to_json(), report.table())
    } else if challenges == files.len() {
        let report = ciberrato::tools::challenge::merge::merge(files)?;
        (serde_json::to_string_pretty(&report)?, report.table())
    } else {
        bail!("--merge: reports of eval and of eval --challenge cannot be merged together");
    };
    if let Some(path) = &args.json {
        write_json(path, json)?;
    }
    if !args.quiet {
        print!("{table}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The runs `--versus-lone` adds: one robot per start of every lab, every seed.
fn lone_run_count(config: &EvalConfig) -> usize {
    run_count(&EvalConfig {
        robots: 1,
        shard: None,
        ..config.clone()
    })
}
