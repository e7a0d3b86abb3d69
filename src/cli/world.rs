//! The lab, grid and parameter files a subcommand loads its world from.

use std::path::PathBuf;

use clap::Args;

use ciberrato::agent::Challenge;
use ciberrato::sim::setup::WorldSpec;

/// Lab, grid and parameter files, as the reference simulator takes them.
#[derive(Args, Debug, Clone, Default)]
pub struct WorldArgs {
    /// Lab file (reference format).
    #[arg(long)]
    pub lab: Option<PathBuf>,
    /// Start grid file.
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Parameter file.
    #[arg(long)]
    pub param: Option<PathBuf>,
}

impl WorldArgs {
    /// These files, or the default map when none is given.
    pub fn or_default_map(&self) -> WorldArgs {
        if self.lab.is_some() || self.grid.is_some() || self.param.is_some() {
            self.clone()
        } else {
            default_map()
        }
    }

    /// These files, or the shipped course lab, grid and config of `challenge` when none is
    /// given.
    pub fn or_course_map(&self, challenge: Challenge) -> WorldArgs {
        if self.lab.is_some() || self.grid.is_some() || self.param.is_some() {
            return self.clone();
        }
        let root = maps_dir().join("course");
        let k = &challenge.name()[1..];
        WorldArgs {
            lab: Some(root.join(format!("C{k}-lab.xml"))),
            grid: Some(root.join(format!("C{k}-grid.xml"))),
            param: Some(root.join(format!("C{k}-config.xml"))),
        }
    }

    /// The simulator's world from these files, with `seed` for its random draws.
    pub fn spec(&self, seed: u64) -> WorldSpec {
        WorldSpec {
            lab: self.lab.clone(),
            grid: self.grid.clone(),
            param: self.param.clone(),
            seed,
            ..WorldSpec::default()
        }
    }
}

/// The shipped maps, relative to the working directory or else to the crate.
fn maps_dir() -> PathBuf {
    [
        PathBuf::from("maps"),
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps"),
    ]
    .into_iter()
    .find(|p| p.join("default").is_dir())
    .unwrap_or_else(|| PathBuf::from("maps"))
}

/// The default map of the main job.
fn default_map() -> WorldArgs {
    let root = maps_dir().join("default");
    WorldArgs {
        lab: Some(root.join("lab.xml")),
        grid: Some(root.join("grid.xml")),
        param: Some(root.join("params.xml")),
    }
}
