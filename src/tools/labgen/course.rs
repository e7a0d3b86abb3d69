//! Labs of the course challenges C1–C4 (`tests/fixtures/challenges/README.md`): Row-format
//! 28 × 14 mazes of 14 × 7 cells of 2 × 2, one start at a cell centre facing east inside
//! target 0, written as the course's 2024/25 labs are, with the challenge's shipped config.

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::LabGenError;
use super::course_loop::{carve_loop, grow_cycle};
use super::maze::Edges;
use super::row::{CourseTarget, cell_centre, grid_text, lab_text};
use super::write::{lab_seed, numbered_names, write_file};
use crate::protocol::files::{decode_grid, decode_lab};
use crate::protocol::{Grid, Lab};
use crate::sim::geometry::{Point, WorldGeometry};
use crate::sim::scoring::control_loop;
use crate::tools::seed::splitmix;

/// Cells of a course lab across and up (28 × 14 units).
pub const COURSE_COLS: usize = 14;
pub const COURSE_ROWS: usize = 7;
/// Radius of every course target.
pub const COURSE_TARGET_RADIUS: f64 = 1.0;
/// Beacon heights drawn (whole units), as the course's labs have them.
pub const COURSE_BEACON_HEIGHTS: RangeInclusive<u32> = 2..=5;
/// Targets besides target 0 in a C3 or C4 lab, drawn uniformly.
pub const COURSE_EXTRA_TARGETS: RangeInclusive<usize> = 1..=5;
/// Cells the C1 loop is grown to, drawn uniformly (the 2024/25 loop has 52).
pub const COURSE_LOOP_CELLS: RangeInclusive<usize> = 20..=80;
/// Fraction of the walls left by the spanning tree then removed: the 2024/25 C2 lab has 14
/// loops, about 18 % of a tree's 78 internal walls.
pub const COURSE_REMOVED_FRACTION: f64 = 0.18;
/// Seeds tried for a C1 lab before giving up (each draw is checked with the simulator's loop).
const LOOP_ATTEMPTS: u64 = 64;

/// Which course challenge a lab is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CourseKind {
    C1,
    C2,
    C3,
    C4,
}

impl CourseKind {
    /// `c1` … `c4`.
    pub fn name(self) -> &'static str {
        match self {
            CourseKind::C1 => "c1",
            CourseKind::C2 => "c2",
            CourseKind::C3 => "c3",
            CourseKind::C4 => "c4",
        }
    }

    /// The challenge's parameter file as the course ships it (`maps/course/`).
    pub fn config(self) -> &'static str {
        match self {
            CourseKind::C1 => include_str!("../../../maps/course/C1-config.xml"),
            CourseKind::C2 => include_str!("../../../maps/course/C2-config.xml"),
            CourseKind::C3 => include_str!("../../../maps/course/C3-config.xml"),
            CourseKind::C4 => include_str!("../../../maps/course/C4-config.xml"),
        }
    }
}

impl FromStr for CourseKind {
    type Err = LabGenError;

    fn from_str(text: &str) -> Result<CourseKind, LabGenError> {
        match text.to_ascii_lowercase().as_str() {
            "c1" => Ok(CourseKind::C1),
            "c2" => Ok(CourseKind::C2),
            "c3" => Ok(CourseKind::C3),
            "c4" => Ok(CourseKind::C4),
            _ => Err(LabGenError::InvalidConfig(format!(
                "course challenge {text:?} (expected c1, c2, c3 or c4)"
            ))),
        }
    }
}

/// A generated course lab: its files' text, what they decode to, and the values drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct CourseLab {
    pub kind: CourseKind,
    /// The seed this lab was drawn from (for C1, the derived seed that gave a loop).
    pub seed: u64,
    /// The start cell (column from the west, row from the south).
    pub start: (usize, usize),
    /// Target k on beacon k; target 0 on the start.
    pub targets: Vec<CourseTarget>,
    /// C1: the cells of the simulator's control loop.
    pub loop_cells: Option<usize>,
    /// Cells reachable from the start.
    pub reachable: usize,
    pub lab_text: String,
    pub grid_text: String,
    pub lab: Lab,
    pub grid: Grid,
}

impl CourseLab {
    /// The INDEX.tsv notes: `challenge= targets= [loop=] start=X,Y seed=`, and `cells=` when
    /// not every cell can be reached.
    pub fn notes(&self) -> String {
        let (x, y) = cell_centre(self.start);
        let mut notes = format!(
            "challenge={} targets={}",
            self.kind.name(),
            self.targets.len()
        );
        if let Some(cells) = self.loop_cells {
            notes.push_str(&format!(" loop={cells}"));
        }
        notes.push_str(&format!(" start={x},{y} seed={}", self.seed));
        if self.reachable < COURSE_COLS * COURSE_ROWS {
            notes.push_str(&format!(" cells={}", self.reachable));
        }
        notes
    }
}

/// A course lab from `seed` (same seed, same bytes). A C1 draw without a control loop is drawn
/// again from seeds derived from `seed`.
pub fn generate_course(seed: u64, kind: CourseKind) -> Result<CourseLab, LabGenError> {
    for attempt in 0..LOOP_ATTEMPTS {
        let drawn = if attempt == 0 {
            seed
        } else {
            splitmix(seed ^ splitmix(attempt))
        };
        if let Some(lab) = draw_course(drawn, kind)? {
            return Ok(lab);
        }
    }
    Err(LabGenError::NoControlLoop {
        seed,
        attempts: LOOP_ATTEMPTS,
    })
}

/// One draw: the start, the maze (C1: the loop and the cells around it), the beacons and the
/// targets, in that order from one stream; `None` when a C1 draw has no control loop.
fn draw_course(seed: u64, kind: CourseKind) -> Result<Option<CourseLab>, LabGenError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let size = (COURSE_COLS, COURSE_ROWS);
    let mut edges = Edges::full(COURSE_COLS, COURSE_ROWS);
    let start = if kind == CourseKind::C1 {
        // The trace's first step is east.
        let start = (
            rng.random_range(0..COURSE_COLS - 1),
            rng.random_range(0..COURSE_ROWS),
        );
        let length = rng.random_range(COURSE_LOOP_CELLS);
        let cycle = grow_cycle(&mut rng, size, start, length);
        carve_loop(&mut rng, &mut edges, &cycle, COURSE_REMOVED_FRACTION);
        start
    } else {
        let start = (
            rng.random_range(0..COURSE_COLS),
            rng.random_range(0..COURSE_ROWS),
        );
        edges.carve_tree(&mut rng, &[start], &|_| true);
        edges.open_fraction(&mut rng, COURSE_REMOVED_FRACTION, &|_| true);
        start
    };
    let distances = edges.distances(start);
    let targets = draw_targets(&mut rng, kind, start, &distances);
    let name = format!("labgen {} {seed}", kind.name().to_ascii_uppercase());
    let lab_text = lab_text(&name, &edges, start, &targets);
    let grid_text = grid_text(start);
    let lab = decode_lab(&lab_text).map_err(LabGenError::CourseText)?;
    let grid = decode_grid(&grid_text).map_err(LabGenError::CourseText)?;
    let loop_cells = match kind {
        CourseKind::C1 => {
            let (x, y) = cell_centre(start);
            match control_loop(&WorldGeometry::from_lab(&lab), Point::new(x, y)) {
                Some(cells) => Some(cells.len()),
                None => return Ok(None),
            }
        }
        _ => None,
    };
    Ok(Some(CourseLab {
        kind,
        seed,
        start,
        targets,
        loop_cells,
        reachable: distances.iter().filter(|d| **d != usize::MAX).count(),
        lab_text,
        grid_text,
        lab,
        grid,
    }))
}

/// Target 0 on the start; for C3 and C4, 1 to 5 more on distinct reachable cells other than
/// the start, drawn uniformly. Each beacon's height is drawn from [`COURSE_BEACON_HEIGHTS`].
fn draw_targets(
    rng: &mut ChaCha8Rng,
    kind: CourseKind,
    start: (usize, usize),
    distances: &[usize],
) -> Vec<CourseTarget> {
    let extra = match kind {
        CourseKind::C3 | CourseKind::C4 => rng.random_range(COURSE_EXTRA_TARGETS),
        CourseKind::C1 | CourseKind::C2 => 0,
    };
    let mut cells: Vec<(usize, usize)> = (0..COURSE_COLS * COURSE_ROWS)
        .filter(|&k| distances[k] != usize::MAX && distances[k] > 0)
        .map(|k| (k % COURSE_COLS, k / COURSE_COLS))
        .collect();
    cells.shuffle(rng);
    std::iter::once(start)
        .chain(cells.into_iter().take(extra))
        .map(|cell| CourseTarget {
            cell,
            beacon_height: f64::from(rng.random_range(COURSE_BEACON_HEIGHTS)),
            radius: COURSE_TARGET_RADIUS,
        })
        .collect()
}

/// Writes `count` labs of challenge `kind` into `dir` (created if missing): `<kind>_<k>_lab.xml`
/// and `_grid.xml`, the challenge's `config.xml` and an `INDEX.tsv` with [`CourseLab::notes`];
/// returns the index's path.
pub fn write_course_set(
    dir: &Path,
    count: usize,
    seed: u64,
    kind: CourseKind,
) -> Result<PathBuf, LabGenError> {
    if count == 0 {
        return Err(LabGenError::InvalidConfig("a set of 0 labs".into()));
    }
    std::fs::create_dir_all(dir).map_err(|source| LabGenError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut index = String::from("# lab\tgrid\tnotes\n");
    for k in 0..count {
        let lab = generate_course(lab_seed(seed, k), kind)?;
        let (lab_name, grid_name) = numbered_names(kind.name(), k, count);
        write_file(dir.join(&lab_name), lab.lab_text.as_bytes())?;
        write_file(dir.join(&grid_name), lab.grid_text.as_bytes())?;
        index.push_str(&format!("{lab_name}\t{grid_name}\t{}\n", lab.notes()));
    }
    write_file(dir.join("config.xml"), kind.config().as_bytes())?;
    let index_path = dir.join("INDEX.tsv");
    write_file(index_path.clone(), index.as_bytes())?;
    Ok(index_path)
}
