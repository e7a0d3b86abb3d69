//! Tools on top of the team and the simulator: stress, eval, SVG.

pub mod episode;
pub mod lossy;
