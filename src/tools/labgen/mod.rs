//! Seeded random CiberRato labs, for evaluating the agent on labs it has never seen.
//!
//! # What a generated lab is
//! A maze on a grid of square cells of side `c` (drawn per lab): `cols = ⌊W / c⌋`,
//! `rows = ⌊H / c⌋`. The cell grid is centred in the lab, and the strip that `⌊·⌋` leaves over is
//! split between the outermost columns and rows, whose cells are widened up to the lab border: no
//! border walls are written (the simulator's border is a wall already, spec §8.1) and there is no
//! dead strip between the maze and the border.
//!
//! 1. A randomized depth-first spanning tree over the cells (every cell reachable);
//! 2. then a fraction of the internal walls left standing is removed (loops and rooms);
//! 3. the walls whose rectangle would overlap the target disc are removed too (the target is a
//!    clear room);
//! 4. every remaining internal cell edge becomes a rectangle of the lab's wall thickness `t`
//!    centred on the edge and extended by `t/2` at both ends (so corners close), clipped to the
//!    lab; consecutive collinear edges are merged into one rectangle.
//!
//! Corridors and doorways are therefore `c − t` wide (at least 1.5 with the default knobs). The
//! target radius is drawn uniformly from the choices; the first start is a random cell, and the
//! target (and its beacon, height 2) is at the centre of the cell farthest from it in maze steps
//! among the cells whose centre is at least the radius from the border (a smaller radius is used
//! only when no cell has room for the one drawn, and no room for any is an error). The other
//! starts are distinct cells at least half the largest maze distance from the target where there
//! are enough of them. Starts sit at cell centres with headings in whole degrees in −180..180.
//!
//! # Lab kinds
//! By default a lab has one beacon and one target on it. A lab may instead have:
//! - **several beacon targets** (as in 2006–2008): beacon k carries target k. Each one after the
//!   first is a clear room in a cell of its own, its disc at least [`TARGET_GAP`] from the others
//!   and clear of the first start, at the cell farthest in maze steps from the nearest of the
//!   first start and the targets already placed, preferably among the cells at least half the
//!   largest maze distance from the first start. When no cell is left for one, the lab has fewer
//!   ([`GeneratedLab::beacon_targets_drawn`] keeps the number drawn). The other starts are cells
//!   far from their nearest target.
//! - **a home area** (as in 2011–2014): one more target after the beacon targets, with no beacon,
//!   centred exactly on start position 1 (a random cell with room for the disc inside the lab),
//!   its disc cleared of walls. The beacon targets are placed as above from position 1, keep
//!   [`TARGET_GAP`] from the home's disc and preferably lie beyond the reach of the starts around
//!   it. Only position 1 starts inside the home: the others are points of a 0.1 lattice between
//!   [`HOME_START_MIN`] and [`HOME_START_MAX`] from its centre, beyond the disc of centres fully
//!   inside it, [`HOME_START_CLEARANCE`] clear of walls and border, [`HOME_START_SPACING`] apart,
//!   clear of the beacon targets, and joined to position 1 by a free path of the robot's disc
//!   (fewer starts when not enough points qualify).
//!
//! The kind of each lab (its number of beacon targets and whether it has a home area, and its
//! radius) is drawn from a random stream of its own, so the rest of a lab of the default kind is
//! the lab the default configuration makes from the same seed.
//!
//! # Course labs
//! [`write_course_set`] (`labgen --course c1|c2|c3|c4`) makes labs of the course challenges
//! instead (`tests/fixtures/challenges/README.md`): 28 × 14 with 14 × 7 cells of 2 × 2, written as
//! `<Row Pos Pattern>` lines in the style of the 2024/25 labs, one start at a random cell centre
//! facing east on target 0 (radius 1, a beacon of height 2–5), and the challenge's shipped config
//! beside them. The maze is a randomized depth-first spanning tree with
//! [`COURSE_REMOVED_FRACTION`] of its walls then removed. A C1 lab is instead walled round a
//! random loop of cells through the start and its east neighbour, checked with the simulator's
//! [`control_loop`](crate::sim::scoring::control_loop) (drawn again from a derived seed when the
//! check fails); C3 and C4 labs have 1 to 5 more targets, each on a beacon at the centre of a
//! distinct reachable cell.
//!
//! Every number written is rounded to 1e-4, so the lab files (6 significant digits, `%g`) decode
//! back to exactly the generated values for labs up to 100 units wide.

mod config;
mod course;
mod course_loop;
#[cfg(test)]
mod course_tests;
mod maze;
mod row;
mod starts;
mod targets;
mod write;

use std::path::PathBuf;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::protocol::{Beacon, DecodeError, Grid, Lab, Target, Wall};

pub use config::{LabGenConfig, parse_beacon_targets};
pub use course::{
    COURSE_BEACON_HEIGHTS, COURSE_COLS, COURSE_EXTRA_TARGETS, COURSE_LOOP_CELLS,
    COURSE_REMOVED_FRACTION, COURSE_ROWS, COURSE_TARGET_RADIUS, CourseKind, CourseLab,
    generate_course, write_course_set,
};
pub use row::CourseTarget;
pub use write::{file_names, lab_seed, write_set};

use config::{draw_kind, validate};
use maze::{Maze, walls_of};

/// Height of the beacon over the target.
pub const BEACON_HEIGHT: f64 = 2.0;
/// Height of the walls of a high-walled lab: above the beacon, so walls hide it.
pub const HIGH_WALL_HEIGHT: f64 = 3.0;
/// Height of the walls otherwise: below the beacon, which is then seen from everywhere.
pub const LOW_WALL_HEIGHT: f64 = 1.0;
/// Cell size and wall thickness are drawn on multiples of this.
pub const SIZE_STEP: f64 = 0.05;
/// Narrowest corridor (`c − t`) a configuration may produce: the robot's diameter 1 plus margin.
pub const MIN_CORRIDOR: f64 = 1.2;
/// A start's centre is at least this much farther from the target's centre than the radius.
const START_TARGET_CLEARANCE: f64 = 1.0;
/// Largest lab side: beyond it 4 decimals no longer fit in 6 significant digits.
const MAX_SIDE: f64 = 100.0;
/// Least gap between the discs of two targets (a robot's diameter).
pub const TARGET_GAP: f64 = 1.0;
/// Least distance of a home-area start (other than position 1) from the home's centre.
pub const HOME_START_MIN: f64 = 1.6;
/// Largest distance of a home-area start from the home's centre.
pub const HOME_START_MAX: f64 = 5.5;
/// A home-area start lies this much beyond the disc of centres fully inside the home
/// (`radius − 0.5`), so that only position 1 starts on the home target.
pub const HOME_OUTSIDE_MARGIN: f64 = 0.1;
/// Least distance of a home-area start's centre from every wall and from the border.
pub const HOME_START_CLEARANCE: f64 = 0.6;
/// Least distance between two home-area starts (the robot's diameter is 1).
pub const HOME_START_SPACING: f64 = 1.2;
/// Step of the lattice the home-area starts and the reachability check lie on.
const LATTICE_STEP: f64 = 0.1;
/// The robot's radius.
const ROBOT_RADIUS: f64 = 0.5;
/// The disc radius of the reachability check: the robot's plus a margin, so a path found on the
/// 0.1 lattice keeps the real disc clear between lattice points too.
const REACH_RADIUS: f64 = 0.52;
/// The ChaCha stream the lab kinds are drawn from (the lab itself uses stream 0).
const KIND_STREAM: u64 = 1;

/// A beacon target placed: its cell, centre and radius.
type Placed = ((usize, usize), (f64, f64), f64);

/// A home area: its centre (start position 1) and radius.
type Home = ((f64, f64), f64);

/// Why a lab or a set cannot be generated.
#[derive(Debug, thiserror::Error)]
pub enum LabGenError {
    #[error("invalid lab generator configuration: {0}")]
    InvalidConfig(String),
    #[error(
        "a {width} x {height} lab holds {cols} x {rows} cells of {cell_size}; at least 2 needed"
    )]
    TooSmall {
        width: f64,
        height: f64,
        cell_size: f64,
        cols: usize,
        rows: usize,
    },
    #[error(
        "no cell of {cell_size} in a {width} x {height} lab holds a target of radius {radius} \
         inside the lab"
    )]
    NoRoomForTarget {
        radius: f64,
        width: f64,
        height: f64,
        cell_size: f64,
    },
    #[error(
        "no cell of {cell_size} in a {width} x {height} lab holds a home area of radius {radius} \
         inside the lab"
    )]
    NoRoomForHome {
        radius: f64,
        width: f64,
        height: f64,
        cell_size: f64,
    },
    #[error(
        "no cell holds a target of radius {radius} inside the lab at least {TARGET_GAP} from the \
         home area of radius {home_radius}"
    )]
    NoRoomBesideHome { radius: f64, home_radius: f64 },
    #[error("none of the {cells} cells is clear of the target for a start")]
    NoRoomForStarts { cells: usize },
    #[error("no control loop in {attempts} draws of course lab C1 from seed {seed}")]
    NoControlLoop { seed: u64, attempts: u64 },
    #[error("a generated course lab does not decode: {0}")]
    CourseText(DecodeError),
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// A generated lab with the values drawn for it.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratedLab {
    pub lab: Lab,
    pub grid: Grid,
    pub seed: u64,
    pub cell_size: f64,
    pub wall_thickness: f64,
    pub high_walls: bool,
    pub cols: usize,
    pub rows: usize,
    /// Beacon targets drawn for the lab; the lab has fewer (`lab.beacons.len()`) only when the
    /// maze had no room for them all.
    pub beacon_targets_drawn: usize,
    /// The home area's radius, when the lab has one (its last target, centred on start 1).
    pub home_radius: Option<f64>,
    /// Whether the notes name the lab's kind: set when the configuration is not of the default
    /// kind ([`LabGenConfig::default_kind`]).
    pub kind_notes: bool,
}

impl GeneratedLab {
    /// The notes column of the set's INDEX.tsv: `key=value` tokens; for a configuration not of
    /// the default kind, followed by `targets=` (home included), `beacons=`, `home=yes|no` and,
    /// with a home area, `home_radius=`.
    pub fn notes(&self) -> String {
        let radius = self.lab.targets.first().map_or(0.0, |t| t.radius);
        let mut notes = format!(
            "{}x{} seed={} cells={}x{} cell={} wall={} high={} radius={} starts={}",
            self.lab.width,
            self.lab.height,
            self.seed,
            self.cols,
            self.rows,
            self.cell_size,
            self.wall_thickness,
            if self.high_walls { "yes" } else { "no" },
            radius,
            self.grid.positions.len()
        );
        if self.kind_notes {
            notes.push_str(&format!(
                " targets={} beacons={} home={}",
                self.lab.targets.len(),
                self.lab.beacons.len(),
                if self.home_radius.is_some() {
                    "yes"
                } else {
                    "no"
                }
            ));
            if let Some(r) = self.home_radius {
                notes.push_str(&format!(" home_radius={r}"));
            }
        }
        notes
    }
}

/// Round to 1e-4 (exactly representable in a 6-significant-digit `%g` below 100).
fn quantize(x: f64) -> f64 {
    (x * 10_000.0).round() / 10_000.0
}

/// Generate one lab and its grid from `seed` (same seed and config, same lab).
pub fn generate(seed: u64, config: &LabGenConfig) -> Result<(Lab, Grid), LabGenError> {
    generate_with_info(seed, config).map(|g| (g.lab, g.grid))
}

/// [`generate`], with the values drawn for the lab: the maze, then the first start (and home
/// area), the beacon targets, the walls and the start positions, all from one random stream in
/// that order (the kind from a stream of its own).
pub fn generate_with_info(seed: u64, config: &LabGenConfig) -> Result<GeneratedLab, LabGenError> {
    validate(config)?;
    let (beacons_drawn, home_drawn) = draw_kind(seed, config);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut maze = Maze::draw(&mut rng, config)?;
    let (first_start, home) = targets::first_start(&mut rng, &mut maze, home_drawn, config)?;
    let placed = targets::beacon_targets(
        &mut rng,
        &mut maze,
        first_start,
        home,
        beacons_drawn,
        config,
    )?;
    let sites = Sites {
        first_start,
        home,
        placed,
    };
    let wall_height = if maze.high_walls {
        HIGH_WALL_HEIGHT
    } else {
        LOW_WALL_HEIGHT
    };
    let walls = walls_of(&maze.edges, &maze.layout, wall_height);
    let points = starts::start_points(&mut rng, &maze, &walls, &sites, config)?;
    let positions = starts::headed(points, &mut rng);
    Ok(GeneratedLab {
        lab: sites.lab(seed, &maze, walls),
        grid: Grid { positions },
        seed,
        cell_size: maze.cell_size,
        wall_thickness: maze.thickness,
        high_walls: maze.high_walls,
        cols: maze.cols,
        rows: maze.rows,
        beacon_targets_drawn: beacons_drawn,
        home_radius: home.map(|(_, radius)| radius),
        kind_notes: !config.default_kind(),
    })
}

/// Where a lab's first start, home area and beacon targets are.
struct Sites {
    first_start: (usize, usize),
    home: Option<Home>,
    placed: Vec<Placed>,
}

impl Sites {
    /// The beacon targets, target k on beacon k.
    fn beacon_targets(&self) -> Vec<Target> {
        self.placed
            .iter()
            .map(|&(_, (x, y), radius)| Target { x, y, radius })
            .collect()
    }

    /// The lab: a beacon on every beacon target, the home area (if any) as the last target.
    fn lab(&self, seed: u64, maze: &Maze, walls: Vec<Wall>) -> Lab {
        let mut targets = self.beacon_targets();
        targets.extend(self.home.map(|((x, y), radius)| Target { x, y, radius }));
        Lab {
            name: format!("gen-{seed}"),
            width: maze.layout.width,
            height: maze.layout.height,
            beacons: self
                .placed
                .iter()
                .map(|&(_, (x, y), _)| Beacon {
                    x,
                    y,
                    height: BEACON_HEIGHT,
                })
                .collect(),
            targets,
            walls,
        }
    }
}
