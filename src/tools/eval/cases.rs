//! The labs to evaluate: an index with notes, a directory of labs, or one lab file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::EvalError;
use crate::protocol::files::{load_grid, load_lab};
use crate::protocol::{Grid, Lab};

/// The `key=value` pairs of an index line's notes.
pub type Notes = BTreeMap<String, String>;

/// One lab to evaluate.
#[derive(Debug, Clone)]
pub struct LabCase {
    /// Display name: the lab's path relative to the index or directory.
    pub name: String,
    pub lab: Lab,
    pub grid: Grid,
    /// The `key=value` notes of its index line (none for a lab loaded without an index).
    pub notes: Notes,
}

/// The `key=value` tokens of a notes column (whitespace-separated). Tokens without `=` or with an
/// empty key are ignored; the value is everything after the first `=` (possibly empty); a key
/// given twice keeps its last value.
pub fn parse_notes(notes: &str) -> Notes {
    notes
        .split_whitespace()
        .filter_map(|token| token.split_once('='))
        .filter(|(key, _)| !key.is_empty())
        .map(|(key, value)| (key.to_string(), value.to_string()))
        .collect()
}

/// The text of `path`, naming the file if it cannot be read.
fn read(path: &Path) -> Result<String, EvalError> {
    std::fs::read_to_string(path).map_err(|source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The labs of an index file: `lab<TAB>grid[<TAB>notes]` lines relative to it, `#` comments and
/// blank lines skipped; `grid_override` replaces every line's grid.
fn load_index(index: &Path, grid_override: Option<&Path>) -> Result<Vec<LabCase>, EvalError> {
    let dir = index.parent().unwrap_or(Path::new("."));
    let mut cases = Vec::new();
    for (n, line) in read(index)?.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let mut fields = line.split('\t').map(str::trim);
        let (Some(lab), Some(grid)) = (fields.next(), fields.next()) else {
            return Err(EvalError::Index {
                path: index.to_path_buf(),
                line: n + 1,
            });
        };
        if lab.is_empty() || grid.is_empty() {
            return Err(EvalError::Index {
                path: index.to_path_buf(),
                line: n + 1,
            });
        }
        let notes = fields.next().map(parse_notes).unwrap_or_default();
        let grid_path = grid_override.map_or_else(|| dir.join(grid), Path::to_path_buf);
        cases.push(LabCase {
            name: lab.to_string(),
            lab: load_lab(&dir.join(lab))?,
            grid: load_grid(&grid_path)?,
            notes,
        });
    }
    Ok(cases)
}

/// The grid beside a lab: the lab's file name with "Lab"/"lab"/"LAB" replaced by the same-cased
/// "Grid".
fn sibling_grid(lab: &Path) -> Option<PathBuf> {
    let name = lab.file_name()?.to_str()?;
    [("Lab", "Grid"), ("lab", "grid"), ("LAB", "GRID")]
        .iter()
        .filter(|(from, _)| name.contains(from))
        .map(|(from, to)| lab.with_file_name(name.replace(from, to)))
        .find(|p| p.is_file())
}

/// One lab file with `grid`, or its sibling grid, and no notes.
fn load_single(lab: &Path, name: String, grid: Option<&Path>) -> Result<LabCase, EvalError> {
    let lab_file = load_lab(lab)?;
    let grid_path = match grid {
        Some(g) => g.to_path_buf(),
        None => sibling_grid(lab).ok_or_else(|| EvalError::NoGrid {
            lab: lab.to_path_buf(),
        })?,
    };
    Ok(LabCase {
        name,
        lab: lab_file,
        grid: load_grid(&grid_path)?,
        notes: Notes::new(),
    })
}

/// The labs of `--labs`: an index (`.tsv`, lines `lab<TAB>grid[<TAB>notes]` relative to it, `#`
/// comments; see [`parse_notes`]), a directory (its `INDEX.tsv` if it has one, else every `.xml`
/// file that decodes as a lab, in name order) or one lab file. Without an index the grid is
/// `grid` or the lab's sibling grid, and there are no notes.
pub fn load_cases(spec: &Path, grid: Option<&Path>) -> Result<Vec<LabCase>, EvalError> {
    let cases = if spec.is_dir() {
        let index = spec.join("INDEX.tsv");
        if index.is_file() {
            load_index(&index, grid)?
        } else {
            load_dir(spec, grid)?
        }
    } else if spec
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("tsv"))
    {
        load_index(spec, grid)?
    } else {
        vec![load_single(spec, spec.display().to_string(), grid)?]
    };
    if cases.is_empty() {
        return Err(EvalError::NoLabs {
            path: spec.to_path_buf(),
        });
    }
    Ok(cases)
}

/// Every `.xml` file of `dir` that decodes as a lab, in name order, named by its file name.
fn load_dir(dir: &Path, grid: Option<&Path>) -> Result<Vec<LabCase>, EvalError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| EvalError::Io {
            path: dir.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("xml")))
        .collect();
    files.sort();
    let mut cases = Vec::new();
    for file in files {
        // Grid and parameter files in the directory are not labs.
        if load_lab(&file).is_err() {
            continue;
        }
        let name = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        cases.push(load_single(&file, name, grid)?);
    }
    Ok(cases)
}
