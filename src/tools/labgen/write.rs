//! A set of generated labs on disk: lab and grid files and their INDEX.tsv.

use std::path::{Path, PathBuf};

use super::config::validate;
use super::{LabGenConfig, LabGenError, generate_with_info};
use crate::protocol::files::{encode_grid, encode_lab};
use crate::tools::seed::splitmix;

/// The seed of lab `k` of a set generated with `seed`.
pub fn lab_seed(seed: u64, k: usize) -> u64 {
    splitmix(splitmix(seed) ^ k as u64)
}

/// The file names of lab `k` of a set of `count`: (`gen_<k>_lab.xml`, `gen_<k>_grid.xml`), `k`
/// zero-padded to the width of `count − 1` (at least 3 digits).
pub fn file_names(k: usize, count: usize) -> (String, String) {
    numbered_names("gen", k, count)
}

/// (`<prefix>_<k>_lab.xml`, `<prefix>_<k>_grid.xml`), `k` padded as in [`file_names`].
pub(super) fn numbered_names(prefix: &str, k: usize, count: usize) -> (String, String) {
    let digits = count.saturating_sub(1).to_string().len().max(3);
    (
        format!("{prefix}_{k:0digits$}_lab.xml"),
        format!("{prefix}_{k:0digits$}_grid.xml"),
    )
}

/// Writes `bytes` to `path`, naming the file if that fails.
pub(super) fn write_file(path: PathBuf, bytes: &[u8]) -> Result<(), LabGenError> {
    std::fs::write(&path, bytes).map_err(|source| LabGenError::Io { path, source })
}

/// Write `count` labs and grids into `dir` (created if missing) with an `INDEX.tsv` in the format
/// of the competition labs' index (`lab<TAB>grid<TAB>notes`, a `#` header); returns its path.
pub fn write_set(
    dir: &Path,
    count: usize,
    seed: u64,
    config: &LabGenConfig,
) -> Result<PathBuf, LabGenError> {
    validate(config)?;
    if count == 0 {
        return Err(LabGenError::InvalidConfig("a set of 0 labs".into()));
    }
    std::fs::create_dir_all(dir).map_err(|source| LabGenError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut index = String::from("# lab\tgrid\tnotes\n");
    for k in 0..count {
        let generated = generate_with_info(lab_seed(seed, k), config)?;
        let (lab_name, grid_name) = file_names(k, count);
        let mut bytes = Vec::new();
        encode_lab(&generated.lab, &mut bytes);
        write_file(dir.join(&lab_name), &bytes)?;
        bytes.clear();
        encode_grid(&generated.grid, &mut bytes);
        write_file(dir.join(&grid_name), &bytes)?;
        index.push_str(&format!("{lab_name}\t{grid_name}\t{}\n", generated.notes()));
    }
    let index_path = dir.join("INDEX.tsv");
    write_file(index_path.clone(), index.as_bytes())?;
    Ok(index_path)
}
