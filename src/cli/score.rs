//! `ciberrato score`: the course judge on files. Prints the number as the course's scripts print
//! it (`mapping score:3110`, `Planning score: 1`), then the judge's account of it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::{Args, Subcommand};

use ciberrato::tools::judge::{JudgeError, judge_map, judge_path, parse_path};

#[derive(Args, Debug)]
pub struct ScoreArgs {
    #[command(subcommand)]
    what: ScoreCommand,
}

#[derive(Subcommand, Debug)]
enum ScoreCommand {
    /// A map file (C2, C4) against the simulator's mapping.out (C2) or planning.out (C4).
    Map {
        /// mapping.out or planning.out.
        reference: PathBuf,
        /// The robot's map file.
        candidate: PathBuf,
    },
    /// A path file (C3, C4) against the simulator's planning.out.
    Path {
        /// planning.out.
        reference: PathBuf,
        /// The robot's path file.
        candidate: PathBuf,
    },
}

/// Judges the files and prints the score line and the account; a file that cannot be read or
/// judged is an error naming it and the line of the problem.
pub fn score(args: ScoreArgs) -> Result<ExitCode> {
    let report = match args.what {
        ScoreCommand::Map {
            reference,
            candidate,
        } => judge_map(&read_text(&reference)?, &read_text(&candidate)?).report(),
        ScoreCommand::Path {
            reference,
            candidate,
        } => {
            let reference_text = read_text(&reference)?;
            let path = parse_path(&read_text(&candidate)?).map_err(|e| at(&candidate, e))?;
            judge_path(&reference_text, &path)
                .map_err(|e| at(&reference, e))?
                .report()
        }
    };
    print!("{report}");
    Ok(ExitCode::SUCCESS)
}

/// `FILE:LINE: what is wrong`.
fn at(path: &Path, error: JudgeError) -> anyhow::Error {
    anyhow!("{}:{}: {}", path.display(), error.line, error.problem)
}

/// The file's text; not UTF-8 is an error at the line where it stops being so.
fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| path.display().to_string())?;
    String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..valid]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        anyhow!("{}:{line}: not UTF-8 text", path.display())
    })
}
