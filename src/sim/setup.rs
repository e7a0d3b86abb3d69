//! Building a simulator configuration from files and switches, in the reference's order of
//! effect (spec §8.7): the parameter file (with its Lab and Grid attributes), then the
//! `--gps`/`--beacon`/`--compass` switches, then `--lab` and `--grid`.

use std::path::{Path, PathBuf};

use super::SimConfig;
use crate::protocol::files::{FileError, load_grid, load_lab, load_parameters};
use crate::protocol::{Grid, GridPosition, Lab, Parameters};

/// Files and switches as a command line gives them.
#[derive(Debug, Clone, Default)]
pub struct WorldSpec {
    pub lab: Option<PathBuf>,
    pub grid: Option<PathBuf>,
    pub param: Option<PathBuf>,
    pub gps: bool,
    pub beacon: bool,
    pub compass: bool,
    /// Our own overrides, applied last.
    pub sim_time: Option<u32>,
    pub cycle_ms: Option<u32>,
    pub seed: u64,
    pub scoring: u32,
}

/// The reference's lab when none is loaded: 16 × 16, nothing in it.
pub fn default_lab() -> Lab {
    Lab {
        name: "NO NAMED LAB".into(),
        width: 16.0,
        height: 16.0,
        beacons: vec![],
        targets: vec![],
        walls: vec![],
    }
}

/// The reference's grid when none is loaded: one position (9, 3, 0°).
pub fn default_grid() -> Grid {
    Grid {
        positions: vec![GridPosition {
            x: 9.0,
            y: 3.0,
            dir_deg: 0.0,
        }],
    }
}

/// A path named inside a parameter file is relative to the working directory in the
/// reference; we also accept it relative to the parameter file itself.
fn resolve_beside(param_file: &Path, named: &str) -> PathBuf {
    let direct = PathBuf::from(named);
    if direct.exists() {
        return direct;
    }
    param_file
        .parent()
        .map(|dir| dir.join(named))
        .filter(|p| p.exists())
        .unwrap_or(direct)
}

impl WorldSpec {
    /// Load everything; the first bad file is the error.
    pub fn load(&self) -> Result<SimConfig, FileError> {
        let mut params = Parameters::default();
        let mut lab_path = None;
        let mut grid_path = None;
        if let Some(param) = &self.param {
            load_parameters(param, &mut params)?;
            lab_path = params.lab.as_deref().map(|l| resolve_beside(param, l));
            grid_path = params.grid.as_deref().map(|g| resolve_beside(param, g));
        }
        params.gps |= self.gps;
        params.beacon_sensor |= self.beacon;
        params.compass_sensor |= self.compass;
        if let Some(lab) = &self.lab {
            lab_path = Some(lab.clone());
        }
        if let Some(grid) = &self.grid {
            grid_path = Some(grid.clone());
        }
        let lab = match &lab_path {
            Some(path) => load_lab(path)?,
            None => default_lab(),
        };
        let grid = match &grid_path {
            Some(path) => load_grid(path)?,
            None => default_grid(),
        };
        params.lab = lab_path.map(|p| p.display().to_string());
        params.grid = grid_path.map(|p| p.display().to_string());
        params.n_beacons = lab.beacons.len() as u32;
        if let Some(t) = self.sim_time {
            params.sim_time = t;
        }
        if let Some(c) = self.cycle_ms {
            params.cycle_time = c;
        }
        Ok(SimConfig {
            lab,
            grid,
            params,
            seed: self.seed,
            scoring: self.scoring,
        })
    }
}
