//! The shards' reports of one `eval --challenge` put back together: exactly the report one
//! machine would have written for the whole sweep.

use std::path::PathBuf;

use serde::Deserialize;

use super::eval::{ChallengeEval, ChallengeRow, assemble};
use crate::agent::Challenge;
use crate::tools::shard::{MergeError, ShardInfo, ShardPart, interleave};

/// What a merge reads of a shard's report: the challenge, the shard, the labs' names (from
/// their summaries) and the runs (the summaries are made again from the runs).
#[derive(Deserialize)]
struct ShardFile {
    challenge: String,
    shard: Option<ShardInfo>,
    labs: Vec<LabName>,
    runs: Vec<ChallengeRow>,
}

#[derive(Deserialize)]
struct LabName {
    name: String,
}

/// The report of the whole sweep from the reports of all its shards (`path`, parsed JSON), in
/// any order.
pub fn merge(files: Vec<(PathBuf, serde_json::Value)>) -> Result<ChallengeEval, MergeError> {
    let mut parts = Vec::with_capacity(files.len());
    let mut first: Option<(Challenge, Vec<String>)> = None;
    for (path, json) in files {
        let file: ShardFile = serde_json::from_value(json).map_err(|source| MergeError::Parse {
            path: path.clone(),
            source,
        })?;
        let (Some(info), Some(challenge)) = (file.shard, Challenge::parse(&file.challenge)) else {
            return Err(MergeError::NotAShard { path });
        };
        let labs: Vec<String> = file.labs.into_iter().map(|l| l.name).collect();
        let config = serde_json::json!({ "challenge": file.challenge, "labs": labs });
        first.get_or_insert((challenge, labs));
        parts.push(ShardPart {
            path,
            info,
            config,
            runs: file.runs,
        });
    }
    let runs = interleave(parts)?;
    let (challenge, labs) = first.ok_or(MergeError::Nothing)?;
    Ok(assemble(challenge, &labs, runs))
}
