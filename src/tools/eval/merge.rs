//! The shards' reports of one evaluation put back together: exactly the report one machine
//! would have written for the whole sweep.

use std::path::PathBuf;

use serde::Deserialize;

use super::{ConfigEcho, EvalReport, RunRecord, report};
use crate::tools::shard::{MergeError, ShardInfo, ShardPart, interleave};

/// What a merge reads of a shard's report: its configuration, its shard, its groups' names and
/// its runs (the summaries are made again from the runs).
#[derive(Deserialize)]
struct ShardFile {
    config: ConfigEcho,
    shard: Option<ShardInfo>,
    groups: Vec<GroupName>,
    runs: Vec<RunRecord>,
}

#[derive(Deserialize)]
struct GroupName {
    lab: String,
}

/// The report of the whole sweep from the reports of all its shards (`path`, parsed JSON), in
/// any order.
pub fn merge(files: Vec<(PathBuf, serde_json::Value)>) -> Result<EvalReport, MergeError> {
    let mut parts = Vec::with_capacity(files.len());
    let mut first: Option<(ConfigEcho, Vec<String>)> = None;
    for (path, json) in files {
        let file: ShardFile = serde_json::from_value(json).map_err(|source| MergeError::Parse {
            path: path.clone(),
            source,
        })?;
        let Some(info) = file.shard else {
            return Err(MergeError::NotAShard { path });
        };
        let config = serde_json::to_value(&file.config).map_err(|source| MergeError::Parse {
            path: path.clone(),
            source,
        })?;
        if first.is_none() {
            let names = file.groups.into_iter().map(|g| g.lab).collect();
            first = Some((file.config, names));
        }
        parts.push(ShardPart {
            path,
            info,
            config,
            runs: file.runs,
        });
    }
    let group_labs = parts.first().map(|p| p.info.group_labs.clone());
    let runs = interleave(parts)?;
    let (config, group_names) = first.ok_or(MergeError::Nothing)?;
    let groups = group_names
        .into_iter()
        .zip(group_labs.unwrap_or_default())
        .collect();
    let labs = config.labs.clone();
    Ok(report(config, &labs, groups, runs))
}
