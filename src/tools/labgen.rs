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
//! Every number written is rounded to 1e-4, so the lab files (6 significant digits, `%g`) decode
//! back to exactly the generated values for labs up to 100 units wide.

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::protocol::files::{encode_grid, encode_lab};
use crate::protocol::{Beacon, Grid, GridPosition, Lab, Target, Wall};
use crate::tools::seed::splitmix;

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

/// The knobs of the generator, in one place.
#[derive(Debug, Clone, PartialEq)]
pub struct LabGenConfig {
    /// Lab width (x extent).
    pub width: f64,
    /// Lab height (y extent).
    pub height: f64,
    /// Side of the square maze cells, drawn per lab (on multiples of [`SIZE_STEP`]).
    pub cell_size: RangeInclusive<f64>,
    /// Wall thickness, drawn per lab (on multiples of [`SIZE_STEP`]).
    pub wall_thickness: RangeInclusive<f64>,
    /// Fraction of the internal walls left by the spanning tree that is then removed.
    pub removed_wall_fraction: f64,
    /// Probability that a lab's walls are [`HIGH_WALL_HEIGHT`] (else [`LOW_WALL_HEIGHT`]).
    pub high_wall_probability: f64,
    /// Target radii to draw from, uniformly (the target disc stays inside the lab).
    pub target_radii: Vec<f64>,
    /// Number of start positions (fewer if the maze has too few cells).
    pub starts: usize,
    /// Beacon targets per lab, drawn uniformly per lab: target k is centred on beacon k.
    pub beacon_targets: RangeInclusive<usize>,
    /// Probability that a lab has a home area: one more target, after the beacon targets, with
    /// no beacon, centred on start position 1.
    pub home_area_probability: f64,
    /// Home-area radii to draw from, uniformly (the disc stays inside the lab).
    pub home_radii: Vec<f64>,
}

impl LabGenConfig {
    /// Whether every lab is of the default kind (one beacon target, no home area). The notes of
    /// such labs carry no kind keys, so a default set's INDEX.tsv is what it always was.
    pub fn default_kind(&self) -> bool {
        self.beacon_targets == (1..=1) && self.home_area_probability == 0.0
    }
}

impl Default for LabGenConfig {
    /// The competition size 28 × 14, cells 2.0..=3.0, walls 0.2..=0.5 thick, 30 % of the
    /// tree's remaining walls removed, high walls in half the labs, target radius 1.0, 1.5 or 2.0,
    /// 5 starts, one beacon target and no home area (radius 2.0 or 2.5 when enabled).
    fn default() -> Self {
        LabGenConfig {
            width: 28.0,
            height: 14.0,
            cell_size: 2.0..=3.0,
            wall_thickness: 0.2..=0.5,
            removed_wall_fraction: 0.3,
            high_wall_probability: 0.5,
            target_radii: vec![1.0, 1.5, 2.0],
            starts: 5,
            beacon_targets: 1..=1,
            home_area_probability: 0.0,
            home_radii: vec![2.0, 2.5],
        }
    }
}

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

fn validate(config: &LabGenConfig) -> Result<(), LabGenError> {
    let bad = |what: String| Err(LabGenError::InvalidConfig(what));
    let side_ok = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_SIDE;
    if !side_ok(config.width) || !side_ok(config.height) {
        return bad(format!(
            "lab size {} x {} (each side in (0, {MAX_SIDE}])",
            config.width, config.height
        ));
    }
    for (name, range) in [
        ("cell size", &config.cell_size),
        ("wall thickness", &config.wall_thickness),
    ] {
        let (lo, hi) = (*range.start(), *range.end());
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return bad(format!("{name} range {lo}..={hi}"));
        }
    }
    let corridor = config.cell_size.start() - config.wall_thickness.end();
    if corridor < MIN_CORRIDOR {
        return bad(format!(
            "narrowest corridor {corridor} (smallest cell minus thickest wall) below {MIN_CORRIDOR}"
        ));
    }
    for (name, p) in [
        ("removed wall fraction", config.removed_wall_fraction),
        ("high wall probability", config.high_wall_probability),
    ] {
        if !(0.0..=1.0).contains(&p) {
            return bad(format!("{name} {p} (must be in 0..=1)"));
        }
    }
    if config.target_radii.is_empty()
        || config
            .target_radii
            .iter()
            .any(|r| !r.is_finite() || *r <= 0.5)
    {
        return bad(format!(
            "target radii {:?} (at least one, each above the robot's radius 0.5)",
            config.target_radii
        ));
    }
    if config.starts == 0 {
        return bad("0 start positions".into());
    }
    let beacons = &config.beacon_targets;
    if *beacons.start() == 0 || beacons.start() > beacons.end() {
        return bad(format!(
            "beacon targets {}..={} (at least 1 per lab, the range not empty)",
            beacons.start(),
            beacons.end()
        ));
    }
    if !(0.0..=1.0).contains(&config.home_area_probability) {
        return bad(format!(
            "home area probability {} (must be in 0..=1)",
            config.home_area_probability
        ));
    }
    let home_room = HOME_START_MAX - 1.0;
    if config.home_radii.is_empty()
        || config
            .home_radii
            .iter()
            .any(|r| !r.is_finite() || *r <= ROBOT_RADIUS || *r > home_room)
    {
        return bad(format!(
            "home radii {:?} (at least one, each above the robot's radius 0.5 and at most \
             {home_room}, leaving room for the other starts)",
            config.home_radii
        ));
    }
    Ok(())
}

/// A beacon-target count from the command line: `N`, or `A..B` (also `A..=B`), both ends
/// included.
pub fn parse_beacon_targets(text: &str) -> Result<RangeInclusive<usize>, LabGenError> {
    let bad = || {
        LabGenError::InvalidConfig(format!(
            "beacon targets {text:?} (expected N or A..B, e.g. 2 or 1..3)"
        ))
    };
    let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
    let range = match text.split_once("..") {
        Some((lo, hi)) => number(lo)?..=number(hi.strip_prefix('=').unwrap_or(hi))?,
        None => {
            let n = number(text)?;
            n..=n
        }
    };
    if *range.start() == 0 || range.start() > range.end() {
        return Err(LabGenError::InvalidConfig(format!(
            "beacon targets {text:?} (at least 1 per lab, the range not empty)"
        )));
    }
    Ok(range)
}

/// A value of `range` on a multiple of [`SIZE_STEP`] (clamped into the range).
fn draw_size(rng: &mut ChaCha8Rng, range: &RangeInclusive<f64>) -> f64 {
    let (lo, hi) = (*range.start(), *range.end());
    let value = if lo < hi {
        rng.random_range(lo..=hi)
    } else {
        lo
    };
    quantize(((value / SIZE_STEP).round() * SIZE_STEP).clamp(lo, hi))
}

/// Grid lines along one axis: `cells + 1` coordinates, the first 0 and the last `side`, the
/// interior ones `c` apart and centred.
fn lines(side: f64, cells: usize, c: f64) -> Vec<f64> {
    let origin = (side - cells as f64 * c) / 2.0;
    (0..=cells)
        .map(|i| match i {
            0 => 0.0,
            i if i == cells => side,
            i => quantize(origin + i as f64 * c),
        })
        .collect()
}

/// The maze's walls as cell edges: `vertical[i][j]` is the edge on x-line i (1..cols) beside
/// row j, `horizontal[j][i]` the edge on y-line j (1..rows) beside column i. Index 0 unused.
#[derive(Clone)]
struct Edges {
    cols: usize,
    rows: usize,
    vertical: Vec<Vec<bool>>,
    horizontal: Vec<Vec<bool>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Edge {
    /// x-line i, row j.
    Vertical(usize, usize),
    /// y-line j, column i.
    Horizontal(usize, usize),
}

impl Edges {
    fn full(cols: usize, rows: usize) -> Edges {
        Edges {
            cols,
            rows,
            vertical: vec![vec![true; rows]; cols],
            horizontal: vec![vec![true; cols]; rows],
        }
    }

    fn present(&self, edge: Edge) -> bool {
        match edge {
            Edge::Vertical(i, j) => self.vertical[i][j],
            Edge::Horizontal(j, i) => self.horizontal[j][i],
        }
    }

    fn remove(&mut self, edge: Edge) {
        match edge {
            Edge::Vertical(i, j) => self.vertical[i][j] = false,
            Edge::Horizontal(j, i) => self.horizontal[j][i] = false,
        }
    }

    /// Every internal edge still standing, in a fixed order.
    fn standing(&self) -> Vec<Edge> {
        let vertical = (1..self.cols)
            .flat_map(|i| (0..self.rows).map(move |j| Edge::Vertical(i, j)))
            .filter(|e| self.present(*e));
        let horizontal = (1..self.rows)
            .flat_map(|j| (0..self.cols).map(move |i| Edge::Horizontal(j, i)))
            .filter(|e| self.present(*e));
        vertical.chain(horizontal).collect()
    }

    /// The neighbours of cell (i, j) with the edge between.
    fn neighbours(&self, i: usize, j: usize) -> Vec<((usize, usize), Edge)> {
        let mut out = Vec::with_capacity(4);
        if i > 0 {
            out.push(((i - 1, j), Edge::Vertical(i, j)));
        }
        if i + 1 < self.cols {
            out.push(((i + 1, j), Edge::Vertical(i + 1, j)));
        }
        if j > 0 {
            out.push(((i, j - 1), Edge::Horizontal(j, i)));
        }
        if j + 1 < self.rows {
            out.push(((i, j + 1), Edge::Horizontal(j + 1, i)));
        }
        out
    }

    /// These edges less those whose wall rectangle comes within `radius` of `centre` (a small
    /// margin against rounding).
    fn cleared(&self, layout: &Layout, centre: (f64, f64), radius: f64) -> Edges {
        let mut opened = self.clone();
        for edge in self.standing() {
            if rectangle_distance(layout.rectangle(edge, edge), centre) < radius + 1e-3 {
                opened.remove(edge);
            }
        }
        opened
    }

    /// Maze steps from `from` to every cell (`usize::MAX` if unreachable), indexed `j·cols + i`.
    fn distances(&self, from: (usize, usize)) -> Vec<usize> {
        let mut dist = vec![usize::MAX; self.cols * self.rows];
        let mut queue = std::collections::VecDeque::new();
        dist[from.1 * self.cols + from.0] = 0;
        queue.push_back(from);
        while let Some((i, j)) = queue.pop_front() {
            let d = dist[j * self.cols + i];
            for ((ni, nj), edge) in self.neighbours(i, j) {
                let slot = &mut dist[nj * self.cols + ni];
                if !self.present(edge) && *slot == usize::MAX {
                    *slot = d + 1;
                    queue.push_back((ni, nj));
                }
            }
        }
        dist
    }
}

/// Geometry of the cell grid in lab coordinates.
struct Layout {
    xs: Vec<f64>,
    ys: Vec<f64>,
    thickness: f64,
    width: f64,
    height: f64,
}

impl Layout {
    fn centre(&self, (i, j): (usize, usize)) -> (f64, f64) {
        (
            quantize((self.xs[i] + self.xs[i + 1]) / 2.0),
            quantize((self.ys[j] + self.ys[j + 1]) / 2.0),
        )
    }

    /// The rectangle (x0, y0, x1, y1) of the edges from `first` to `last` along one grid line.
    fn rectangle(&self, first: Edge, last: Edge) -> (f64, f64, f64, f64) {
        let half = self.thickness / 2.0;
        let (x0, y0, x1, y1) = match (first, last) {
            (Edge::Vertical(i, j0), Edge::Vertical(_, j1)) => (
                self.xs[i] - half,
                self.ys[j0] - half,
                self.xs[i] + half,
                self.ys[j1 + 1] + half,
            ),
            (Edge::Horizontal(j, i0), Edge::Horizontal(_, i1)) => (
                self.xs[i0] - half,
                self.ys[j] - half,
                self.xs[i1 + 1] + half,
                self.ys[j] + half,
            ),
            // Callers always pass two edges of one line.
            _ => (0.0, 0.0, 0.0, 0.0),
        };
        (
            quantize(x0.max(0.0)),
            quantize(y0.max(0.0)),
            quantize(x1.min(self.width)),
            quantize(y1.min(self.height)),
        )
    }
}

fn rectangle_distance((x0, y0, x1, y1): (f64, f64, f64, f64), (px, py): (f64, f64)) -> f64 {
    let dx = (x0 - px).max(px - x1).max(0.0);
    let dy = (y0 - py).max(py - y1).max(0.0);
    dx.hypot(dy)
}

/// Merge runs of standing edges along every grid line into wall rectangles.
fn walls_of(edges: &Edges, layout: &Layout, height: f64) -> Vec<Wall> {
    let mut runs: Vec<(Edge, Edge)> = Vec::new();
    let mut along = |line: Vec<Edge>| {
        let mut open: Option<(Edge, Edge)> = None;
        for edge in line {
            if edges.present(edge) {
                open = Some(match open {
                    Some((first, _)) => (first, edge),
                    None => (edge, edge),
                });
            } else if let Some(run) = open.take() {
                runs.push(run);
            }
        }
        if let Some(run) = open {
            runs.push(run);
        }
    };
    for i in 1..edges.cols {
        along((0..edges.rows).map(|j| Edge::Vertical(i, j)).collect());
    }
    for j in 1..edges.rows {
        along((0..edges.cols).map(|i| Edge::Horizontal(j, i)).collect());
    }
    runs.into_iter()
        .map(|(first, last)| {
            let (x0, y0, x1, y1) = layout.rectangle(first, last);
            Wall {
                height,
                corners: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
            }
        })
        .collect()
}

/// Generate one lab and its grid from `seed` (same seed and config, same lab).
pub fn generate(seed: u64, config: &LabGenConfig) -> Result<(Lab, Grid), LabGenError> {
    generate_with_info(seed, config).map(|g| (g.lab, g.grid))
}

/// [`generate`], with the values drawn for the lab.
pub fn generate_with_info(seed: u64, config: &LabGenConfig) -> Result<GeneratedLab, LabGenError> {
    validate(config)?;
    let (beacons_drawn, home_drawn) = draw_kind(seed, config);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (width, height) = (quantize(config.width), quantize(config.height));
    let cell_size = draw_size(&mut rng, &config.cell_size);
    let thickness = draw_size(&mut rng, &config.wall_thickness);
    let high_walls = rng.random_bool(config.high_wall_probability);
    let cols = (width / cell_size).floor() as usize;
    let rows = (height / cell_size).floor() as usize;
    if cols == 0 || rows == 0 || cols * rows < 2 {
        return Err(LabGenError::TooSmall {
            width,
            height,
            cell_size,
            cols,
            rows,
        });
    }
    let layout = Layout {
        xs: lines(width, cols, cell_size),
        ys: lines(height, rows, cell_size),
        thickness,
        width,
        height,
    };
    let cells = cols * rows;
    let cell_of = |k: usize| (k % cols, k / cols);

    // Randomized depth-first spanning tree.
    let mut edges = Edges::full(cols, rows);
    let mut visited = vec![false; cells];
    let root = rng.random_range(0..cells);
    visited[root] = true;
    let mut stack = vec![cell_of(root)];
    while let Some(&(i, j)) = stack.last() {
        let fresh: Vec<((usize, usize), Edge)> = edges
            .neighbours(i, j)
            .into_iter()
            .filter(|((ni, nj), _)| !visited[nj * cols + ni])
            .collect();
        if fresh.is_empty() {
            stack.pop();
            continue;
        }
        let ((ni, nj), edge) = fresh[rng.random_range(0..fresh.len())];
        edges.remove(edge);
        visited[nj * cols + ni] = true;
        stack.push((ni, nj));
    }

    // Loops and rooms.
    let mut standing = edges.standing();
    standing.shuffle(&mut rng);
    let removed = (config.removed_wall_fraction * standing.len() as f64).round() as usize;
    for &edge in standing.iter().take(removed) {
        edges.remove(edge);
    }

    let room = |k: usize| {
        let (x, y) = layout.centre(cell_of(k));
        x.min(width - x).min(y).min(height - y)
    };

    // The first start: a random cell; with a home area, a random cell with room for the home's
    // disc inside the lab (the next smaller radius of the list when none has room for the one
    // drawn), and the disc is cleared of walls.
    let mut home: Option<((f64, f64), f64)> = None;
    let first_start = match home_drawn {
        None => cell_of(rng.random_range(0..cells)),
        Some(drawn) => {
            let mut radii: Vec<f64> = config
                .home_radii
                .iter()
                .copied()
                .filter(|r| *r <= drawn)
                .collect();
            radii.sort_by(f64::total_cmp);
            let mut found = None;
            for &radius in radii.iter().rev() {
                let candidates: Vec<usize> = (0..cells).filter(|&k| room(k) >= radius).collect();
                if !candidates.is_empty() {
                    found = Some((candidates[rng.random_range(0..candidates.len())], radius));
                    break;
                }
            }
            let Some((k, radius)) = found else {
                return Err(LabGenError::NoRoomForHome {
                    radius: radii.first().copied().unwrap_or(drawn),
                    width,
                    height,
                    cell_size,
                });
            };
            let centre = layout.centre(cell_of(k));
            edges = edges.cleared(&layout, centre, radius);
            home = Some((centre, radius));
            cell_of(k)
        }
    };

    // Beacon targets, each with its radius drawn first. Target 0 is the cell farthest (in maze
    // steps, after clearing its disc, which may open shortcuts) from the first start among the
    // cells with room for the disc inside the lab (ties drawn); each later one is the cell
    // farthest from the nearest of the first start and the targets placed, among the cells whose
    // disc also keeps TARGET_GAP from theirs and from the home's, and whose disc leaves the first
    // start clear (START_TARGET_CLEARANCE) for a start. Later targets, and every target
    // of a lab with a home area, are first sought among the far cells only (see `far` below).
    // When no cell qualifies for the radius drawn, the next smaller radius is tried; when none
    // qualifies for any, target 0 is an error and a later target is left out, with those after.
    let mut radii: Vec<f64> = config.target_radii.clone();
    radii.sort_by(f64::total_cmp);
    let mut placed: Vec<Placed> = Vec::new();
    for b in 0..beacons_drawn {
        let drawn = rng.random_range(0..radii.len());
        let reach = edges
            .distances(first_start)
            .iter()
            .filter(|d| **d != usize::MAX)
            .max()
            .copied()
            .unwrap_or(0);
        // Far: at least half the largest maze distance from the first start (`steps`, after
        // clearing the candidate's disc) and, with a home area, far enough from its centre that
        // no start around it comes near the disc.
        let far = |k: usize, radius: f64, steps: usize| {
            let (x, y) = layout.centre(cell_of(k));
            2 * steps >= reach
                && home.is_none_or(|((hx, hy), _)| {
                    (x - hx).hypot(y - hy) >= HOME_START_MAX + radius + START_TARGET_CLEARANCE
                })
        };
        let passes: &[bool] = if b == 0 && home.is_none() {
            &[false]
        } else {
            &[true, false]
        };
        let mut choice: Option<(usize, f64, Edges)> = None;
        'passes: for &far_only in passes {
            for &radius in radii[..=drawn].iter().rev() {
                let apart = |k: usize| {
                    let (x, y) = layout.centre(cell_of(k));
                    let clear = |(ox, oy): (f64, f64), r: f64| {
                        (x - ox).hypot(y - oy) >= radius + r + TARGET_GAP
                    };
                    // A later target also leaves the first start a start.
                    let (fx, fy) = layout.centre(first_start);
                    let spares_first =
                        b == 0 || (x - fx).hypot(y - fy) >= radius + START_TARGET_CLEARANCE;
                    spares_first
                        && home.is_none_or(|(centre, r)| clear(centre, r))
                        && placed.iter().all(|&(_, centre, r)| clear(centre, r))
                };
                let candidates: Vec<usize> = (0..cells)
                    .filter(|&k| room(k) >= radius && apart(k))
                    .collect();
                let mut best: Vec<(usize, Edges)> = Vec::new();
                let mut best_distance = 0;
                for k in candidates {
                    let opened = edges.cleared(&layout, layout.centre(cell_of(k)), radius);
                    // Maze steps are symmetric: from k to the first start and the targets placed.
                    let from_k = opened.distances(cell_of(k));
                    let d = std::iter::once(first_start)
                        .chain(placed.iter().map(|p| p.0))
                        .map(|(i, j)| from_k[j * cols + i])
                        .min()
                        .unwrap_or(usize::MAX);
                    if d == usize::MAX || d < best_distance {
                        continue;
                    }
                    let steps = from_k[first_start.1 * cols + first_start.0];
                    if far_only && !far(k, radius, steps) {
                        continue;
                    }
                    if d > best_distance {
                        best.clear();
                        best_distance = d;
                    }
                    best.push((k, opened));
                }
                if !best.is_empty() {
                    let (k, opened) = best.swap_remove(rng.random_range(0..best.len()));
                    choice = Some((k, radius, opened));
                    break 'passes;
                }
            }
        }
        match choice {
            Some((k, radius, opened)) => {
                edges = opened;
                placed.push((cell_of(k), layout.centre(cell_of(k)), radius));
            }
            // Every cell is reachable, so no cell qualified for target 0 only when none has room
            // (beside the home area, if any).
            None if b == 0 => {
                return Err(match home {
                    Some((_, home_radius)) if (0..cells).any(|k| room(k) >= radii[0]) => {
                        LabGenError::NoRoomBesideHome {
                            radius: radii[0],
                            home_radius,
                        }
                    }
                    _ => LabGenError::NoRoomForTarget {
                        radius: radii[0],
                        width,
                        height,
                        cell_size,
                    },
                });
            }
            None => break,
        }
    }
    let edges = edges;
    let wall_height = if high_walls {
        HIGH_WALL_HEIGHT
    } else {
        LOW_WALL_HEIGHT
    };
    let walls = walls_of(&edges, &layout, wall_height);
    let beacon_targets: Vec<Target> = placed
        .iter()
        .map(|&(_, (x, y), radius)| Target { x, y, radius })
        .collect();

    let points = match home {
        None => {
            let start_cells = cell_starts(&edges, &layout, first_start, &placed, config, &mut rng)?;
            start_cells.into_iter().map(|c| layout.centre(c)).collect()
        }
        Some((centre, radius)) => {
            let mut points = vec![centre];
            points.extend(home_starts(
                &mut rng,
                (width, height),
                &walls,
                (centre, radius),
                &beacon_targets,
                config.starts - 1,
            ));
            points
        }
    };
    let positions = points
        .into_iter()
        .map(|(x, y)| GridPosition {
            x,
            y,
            dir_deg: f64::from(rng.random_range(-180..180i32)),
        })
        .collect();

    let mut targets = beacon_targets;
    targets.extend(home.map(|((x, y), radius)| Target { x, y, radius }));
    let lab = Lab {
        name: format!("gen-{seed}"),
        width,
        height,
        beacons: placed
            .iter()
            .map(|&(_, (x, y), _)| Beacon {
                x,
                y,
                height: BEACON_HEIGHT,
            })
            .collect(),
        targets,
        walls,
    };
    Ok(GeneratedLab {
        lab,
        grid: Grid { positions },
        seed,
        cell_size,
        wall_thickness: thickness,
        high_walls,
        cols,
        rows,
        beacon_targets_drawn: beacons_drawn,
        home_radius: home.map(|(_, radius)| radius),
        kind_notes: !config.default_kind(),
    })
}

/// A beacon target placed: its cell, centre and radius.
type Placed = ((usize, usize), (f64, f64), f64);

/// The kind drawn for lab `seed`: its number of beacon targets and, with a home area, the radius
/// drawn for it. A stream of its own, so the lab's other draws do not depend on the kind options.
fn draw_kind(seed: u64, config: &LabGenConfig) -> (usize, Option<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(KIND_STREAM);
    let beacons = rng.random_range(config.beacon_targets.clone());
    let home = rng.random_bool(config.home_area_probability);
    let radius = config
        .home_radii
        .get(rng.random_range(0..config.home_radii.len().max(1)))
        .copied();
    (beacons, radius.filter(|_| home))
}

/// Start cells without a home area: the first start, then cells far from their nearest target
/// (at least half the largest such maze distance) in random order, then the remaining cells in
/// random order; none in a target's cell or within its radius plus [`START_TARGET_CLEARANCE`].
fn cell_starts(
    edges: &Edges,
    layout: &Layout,
    first_start: (usize, usize),
    placed: &[Placed],
    config: &LabGenConfig,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<(usize, usize)>, LabGenError> {
    let (cols, cells) = (edges.cols, edges.cols * edges.rows);
    let cell_of = |k: usize| (k % cols, k / cols);
    let mut from_target = vec![usize::MAX; cells];
    for &(cell, _, _) in placed {
        for (slot, d) in from_target.iter_mut().zip(edges.distances(cell)) {
            *slot = (*slot).min(d);
        }
    }
    let reach = from_target
        .iter()
        .filter(|d| **d != usize::MAX)
        .max()
        .copied()
        .unwrap_or(0);
    let clear_of_target = |k: usize| {
        let (x, y) = layout.centre(cell_of(k));
        placed
            .iter()
            .all(|&(_, (tx, ty), radius)| (x - tx).hypot(y - ty) >= radius + START_TARGET_CLEARANCE)
    };
    let in_target_cell = |k: usize| placed.iter().any(|p| p.0 == cell_of(k));
    let first_index = first_start.1 * cols + first_start.0;
    let eligible = |k: usize| k != first_index && !in_target_cell(k) && clear_of_target(k);
    let mut far: Vec<usize> = (0..cells)
        .filter(|&k| eligible(k) && 2 * from_target[k] >= reach)
        .collect();
    let mut near: Vec<usize> = (0..cells)
        .filter(|&k| eligible(k) && 2 * from_target[k] < reach)
        .collect();
    far.shuffle(rng);
    near.shuffle(rng);
    let mut start_cells = Vec::with_capacity(config.starts.min(cells));
    if clear_of_target(first_index) && !in_target_cell(first_index) {
        start_cells.push(first_start);
    }
    start_cells.extend(far.into_iter().chain(near).map(cell_of));
    start_cells.truncate(config.starts);
    if start_cells.is_empty() {
        return Err(LabGenError::NoRoomForStarts { cells });
    }
    Ok(start_cells)
}

/// Up to `count` starts around a home area (`centre`, `radius`) besides position 1 at its centre:
/// lattice points as the module docs say, taken in random order while they keep
/// [`HOME_START_SPACING`] from the starts already taken.
fn home_starts(
    rng: &mut ChaCha8Rng,
    (width, height): (f64, f64),
    walls: &[Wall],
    (centre, radius): ((f64, f64), f64),
    targets: &[Target],
    count: usize,
) -> Vec<(f64, f64)> {
    let rects: Vec<(f64, f64, f64, f64)> = walls.iter().map(bounds).collect();
    let lattice = Lattice::new(width, height, &rects);
    let reached = lattice.reached_from(centre);
    let distance = |(ax, ay): (f64, f64), (bx, by): (f64, f64)| (ax - bx).hypot(ay - by);
    let inside = radius - ROBOT_RADIUS + HOME_OUTSIDE_MARGIN;
    let within_lab =
        |v: f64, side: f64| (HOME_START_CLEARANCE..=side - HOME_START_CLEARANCE).contains(&v);
    let mut points: Vec<(f64, f64)> = (0..lattice.free.len())
        .filter(|&k| reached[k])
        .map(|k| lattice.point(k))
        .filter(|&p| {
            let d = distance(p, centre);
            (HOME_START_MIN..=HOME_START_MAX).contains(&d)
                && d > inside
                && within_lab(p.0, width)
                && within_lab(p.1, height)
                && rects
                    .iter()
                    .all(|r| rectangle_distance(*r, p) >= HOME_START_CLEARANCE)
                && targets
                    .iter()
                    .all(|t| distance(p, (t.x, t.y)) >= t.radius + START_TARGET_CLEARANCE)
        })
        .collect();
    points.shuffle(rng);
    let mut taken: Vec<(f64, f64)> = Vec::with_capacity(count);
    for p in points {
        if taken.len() == count {
            break;
        }
        if std::iter::once(centre)
            .chain(taken.iter().copied())
            .all(|q| distance(p, q) >= HOME_START_SPACING)
        {
            taken.push(p);
        }
    }
    taken
}

/// A wall's bounding rectangle (x0, y0, x1, y1); the generated walls are rectangles.
fn bounds(wall: &Wall) -> (f64, f64, f64, f64) {
    wall.corners.iter().fold(
        (f64::MAX, f64::MAX, f64::MIN, f64::MIN),
        |(x0, y0, x1, y1), &(x, y)| (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
    )
}

/// Robot-centre points of a [`LATTICE_STEP`] lattice whose disc of [`REACH_RADIUS`] touches no
/// wall and stays inside the lab, indexed `j·nx + i` for the point (i, j)·step.
struct Lattice {
    nx: usize,
    ny: usize,
    free: Vec<bool>,
}

impl Lattice {
    fn new(width: f64, height: f64, rects: &[(f64, f64, f64, f64)]) -> Lattice {
        let nx = (width / LATTICE_STEP).round() as usize + 1;
        let ny = (height / LATTICE_STEP).round() as usize + 1;
        let mut lattice = Lattice {
            nx,
            ny,
            free: Vec::new(),
        };
        lattice.free = (0..nx * ny)
            .map(|k| {
                let (x, y) = lattice.point(k);
                x >= REACH_RADIUS
                    && x <= width - REACH_RADIUS
                    && y >= REACH_RADIUS
                    && y <= height - REACH_RADIUS
            })
            .collect();
        let index = |v: f64, n: usize| ((v / LATTICE_STEP).max(0.0) as usize).min(n - 1);
        for &rect in rects {
            let (x0, y0, x1, y1) = rect;
            let (i0, i1) = (
                index(x0 - REACH_RADIUS, nx),
                index(x1 + REACH_RADIUS + LATTICE_STEP, nx),
            );
            let (j0, j1) = (
                index(y0 - REACH_RADIUS, ny),
                index(y1 + REACH_RADIUS + LATTICE_STEP, ny),
            );
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let k = j * nx + i;
                    if rectangle_distance(rect, lattice.point(k)) < REACH_RADIUS {
                        lattice.free[k] = false;
                    }
                }
            }
        }
        lattice
    }

    fn point(&self, k: usize) -> (f64, f64) {
        (
            quantize((k % self.nx) as f64 * LATTICE_STEP),
            quantize((k / self.nx) as f64 * LATTICE_STEP),
        )
    }

    /// The free points joined to the one nearest `from` by 4-connected steps of free points
    /// (none if that one is not free).
    fn reached_from(&self, (x, y): (f64, f64)) -> Vec<bool> {
        let mut reached = vec![false; self.free.len()];
        let i = ((x / LATTICE_STEP).round().max(0.0) as usize).min(self.nx - 1);
        let j = ((y / LATTICE_STEP).round().max(0.0) as usize).min(self.ny - 1);
        let from = j * self.nx + i;
        if !self.free[from] {
            return reached;
        }
        reached[from] = true;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(k) = queue.pop_front() {
            let (i, j) = (k % self.nx, k / self.nx);
            let next = [
                (i > 0).then(|| k - 1),
                (i + 1 < self.nx).then(|| k + 1),
                (j > 0).then(|| k - self.nx),
                (j + 1 < self.ny).then(|| k + self.nx),
            ];
            for n in next.into_iter().flatten() {
                if self.free[n] && !reached[n] {
                    reached[n] = true;
                    queue.push_back(n);
                }
            }
        }
        reached
    }
}

/// The seed of lab `k` of a set generated with `seed`.
pub fn lab_seed(seed: u64, k: usize) -> u64 {
    splitmix(splitmix(seed) ^ k as u64)
}

/// The file names of lab `k` of a set of `count`: (`gen_<k>_lab.xml`, `gen_<k>_grid.xml`), `k`
/// zero-padded to the width of `count − 1` (at least 3 digits).
pub fn file_names(k: usize, count: usize) -> (String, String) {
    let digits = count.saturating_sub(1).to_string().len().max(3);
    (
        format!("gen_{k:0digits$}_lab.xml"),
        format!("gen_{k:0digits$}_grid.xml"),
    )
}

fn write_file(path: PathBuf, bytes: &[u8]) -> Result<(), LabGenError> {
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
