//! One of N disjoint parts of a sweep (`eval --shard K/N`), and putting the parts' runs back in
//! the order one machine would have made them (`eval --merge`).
//!
//! Run `i` of a sweep (in the sweep's own order) belongs to shard `i mod N + 1`: the parts take
//! turns, so each gets a share of every lab. A shard's report says which part it is, how many
//! runs the whole sweep has and a fingerprint of everything the runs depend on, so a merge can
//! refuse parts of different sweeps and name a missing or repeated one.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::seed::splitmix;

/// Part `index` (1-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// Whether run `i` of the sweep (0-based, in the sweep's order) is this part's.
    pub fn holds(self, i: usize) -> bool {
        i % self.count as usize == (self.index - 1) as usize
    }

    /// How many of a sweep's `total` runs are this part's.
    pub fn runs_of(self, total: usize) -> usize {
        (total + self.count as usize - self.index as usize) / self.count as usize
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Shard, String> {
        let wrong = || format!("`{text}`: expected K/N with 1 <= K <= N, e.g. 2/8");
        let (k, n) = text.split_once('/').ok_or_else(wrong)?;
        let index: u32 = k.trim().parse().map_err(|_| wrong())?;
        let count: u32 = n.trim().parse().map_err(|_| wrong())?;
        if index == 0 || index > count {
            return Err(wrong());
        }
        Ok(Shard { index, count })
    }
}

/// What a shard's report says of itself.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    pub index: u32,
    pub count: u32,
    /// Runs of the whole sweep.
    pub sweep_runs: usize,
    /// A hash of everything the runs depend on (labs, grids, parameters, seeds, agent).
    pub sweep: String,
    /// The labs of each group of the report's `groups`, by index (eval without `--challenge`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub group_labs: Vec<Vec<usize>>,
}

/// The fingerprint of a sweep from a full description of it (e.g. its configuration's `Debug`).
pub fn fingerprint(description: &str) -> String {
    // FNV-1a over the bytes, then SplitMix64 for the mixing.
    let hash = description.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    format!("{:016x}", splitmix(hash))
}

/// Why shard reports cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a report of ciberrato eval: {source}", path.display())]
    Parse {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("{}: not a shard's report (made without --shard)", path.display())]
    NotAShard { path: PathBuf },
    #[error("{}: {what} differs from {}'s: not the same sweep", path.display(), first.display())]
    OtherSweep {
        path: PathBuf,
        first: PathBuf,
        what: &'static str,
    },
    #[error("{} and {} are both shard {index}", first.display(), path.display())]
    Repeated {
        path: PathBuf,
        first: PathBuf,
        index: u32,
    },
    #[error("shard {index}/{count} is missing")]
    Missing { index: u32, count: u32 },
    #[error("{}: shard {index} of {sweep_runs} runs should hold {expected} runs, it holds {found}", path.display())]
    RunCount {
        path: PathBuf,
        index: u32,
        sweep_runs: usize,
        expected: usize,
        found: usize,
    },
    #[error("nothing to merge")]
    Nothing,
}

/// One shard's report as read from its file: where it came from, what it says of itself, the
/// configuration every part of the sweep must share, and its runs in order.
pub struct ShardPart<R> {
    pub path: PathBuf,
    pub info: ShardInfo,
    pub config: serde_json::Value,
    pub runs: Vec<R>,
}

/// The text of `path` as JSON.
pub fn read_json(path: &Path) -> Result<serde_json::Value, MergeError> {
    let text = std::fs::read_to_string(path).map_err(|source| MergeError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| MergeError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

/// The runs of every part in the order of the whole sweep, once every part of it is there
/// exactly once, from the same sweep, with as many runs as it should hold.
pub fn interleave<R>(parts: Vec<ShardPart<R>>) -> Result<Vec<R>, MergeError> {
    let first = parts.first().ok_or(MergeError::Nothing)?;
    let (count, sweep_runs) = (first.info.count, first.info.sweep_runs);
    let mut slots: Vec<Option<usize>> = vec![None; count as usize];
    for (i, part) in parts.iter().enumerate() {
        check_part(part, first)?;
        let slot = &mut slots[(part.info.index - 1) as usize];
        if let Some(j) = slot {
            return Err(MergeError::Repeated {
                path: part.path.clone(),
                first: parts[*j].path.clone(),
                index: part.info.index,
            });
        }
        *slot = Some(i);
    }
    if let Some(k) = slots.iter().position(Option::is_none) {
        return Err(MergeError::Missing {
            index: k as u32 + 1,
            count,
        });
    }
    // Shard k's runs, in its order, are runs k - 1, k - 1 + N, ... of the sweep.
    let mut runs_of: Vec<Option<Vec<R>>> = parts.into_iter().map(|p| Some(p.runs)).collect();
    let mut by_index: Vec<std::vec::IntoIter<R>> = slots
        .iter()
        .map(|slot| {
            slot.and_then(|j| runs_of[j].take())
                .unwrap_or_default()
                .into_iter()
        })
        .collect();
    Ok((0..sweep_runs)
        .filter_map(|i| by_index[i % count as usize].next())
        .collect())
}

/// Whether `part` is a part of `first`'s sweep holding as many runs as its index should.
fn check_part<R>(part: &ShardPart<R>, first: &ShardPart<R>) -> Result<(), MergeError> {
    let (info, reference) = (&part.info, &first.info);
    let differs = if info.count != reference.count {
        Some("the number of shards")
    } else if info.sweep != reference.sweep || info.sweep_runs != reference.sweep_runs {
        Some("the sweep")
    } else if info.group_labs != reference.group_labs || part.config != first.config {
        Some("the configuration")
    } else {
        None
    };
    if let Some(what) = differs {
        return Err(MergeError::OtherSweep {
            path: part.path.clone(),
            first: first.path.clone(),
            what,
        });
    }
    if info.index == 0 || info.index > info.count {
        return Err(MergeError::NotAShard {
            path: part.path.clone(),
        });
    }
    let expected = Shard {
        index: info.index,
        count: info.count,
    }
    .runs_of(info.sweep_runs);
    if part.runs.len() != expected {
        return Err(MergeError::RunCount {
            path: part.path.clone(),
            index: info.index,
            sweep_runs: info.sweep_runs,
            expected,
            found: part.runs.len(),
        });
    }
    Ok(())
}
