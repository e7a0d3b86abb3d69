//! `ciberrato labgen`: a seeded set of random labs with an INDEX.tsv for `eval --labs`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use ciberrato::tools::labgen::{
    CourseKind, LabGenConfig, parse_beacon_targets, write_course_set, write_set,
};

#[derive(Args, Debug)]
pub struct LabgenArgs {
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
    /// Labs of a course challenge instead: Row-format 28 x 14 mazes of 2 x 2 cells, one start
    /// facing east on target 0, the challenge's config.xml beside them (the kind options do not
    /// apply).
    #[arg(
        long,
        value_name = "c1|c2|c3|c4",
        value_parser = course_kind,
        conflicts_with_all = ["high_walls", "width", "height", "targets", "home_area", "home_radius"]
    )]
    course: Option<CourseKind>,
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

/// `--course`'s value.
fn course_kind(text: &str) -> Result<CourseKind, String> {
    text.parse()
        .map_err(|e: ciberrato::tools::labgen::LabGenError| e.to_string())
}

/// Writes the set and prints the path of its index.
pub fn labgen(args: LabgenArgs) -> Result<ExitCode> {
    if let Some(kind) = args.course {
        let index = write_course_set(&args.out, args.count, args.seed, kind)?;
        println!("{}", index.display());
        return Ok(ExitCode::SUCCESS);
    }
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
