//! `ciberrato variants`: mirrored labs of an index with fresh start poses, and their INDEX.tsv.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

use ciberrato::tools::variants::{VariantConfig, write_variants};

#[derive(Args, Debug)]
pub struct VariantsArgs {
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

/// Writes the variants and prints the path of their index.
pub fn variants(args: VariantsArgs) -> Result<ExitCode> {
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
