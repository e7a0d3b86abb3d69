//! Variants of existing labs: the same walls, mirrored, with start poses drawn afresh, for
//! evaluating the agent away from the start poses and the orientation of the labs it was tuned
//! on (`ciberrato variants`).
//!
//! Each variant of a lab is mirrored left–right, top–bottom, both or neither (drawn per
//! variant), then gets as many starts as the original grid: points of a lattice of
//! [`VariantConfig::lattice`] at least [`VariantConfig::wall_clearance`] from every solid wall
//! and from the border, farther than the radius plus [`VariantConfig::target_clearance`] from
//! every target's centre, [`VariantConfig::start_spacing`] apart, and connected to the first
//! target through lattice points where the robot's body fits, at least
//! [`VariantConfig::far_fraction`] of the longest such way from it; headings are whole degrees.
//! The draw is seeded: the same index, count and seed give the same files.

use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::protocol::files::{encode_grid, encode_lab};
use crate::protocol::{Grid, GridPosition, Lab};
use crate::sim::geometry::{Point, WorldGeometry};
use crate::tools::eval::{EvalError, load_cases};
use crate::tools::labgen::lab_seed;

/// How starts are drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantConfig {
    /// Spacing of the candidate points (units).
    pub lattice: f64,
    /// A start's centre is at least this far from walls and the border (the robot's radius is
    /// 0.5).
    pub wall_clearance: f64,
    /// A start's centre is at least this much farther from a target's centre than its radius.
    pub target_clearance: f64,
    /// Starts are at least this far apart (centres).
    pub start_spacing: f64,
    /// Lattice points at least this far from walls are on the way between two neighbours.
    pub passage_clearance: f64,
    /// A start is at least this share of the longest way (through such points) from the first
    /// target: starts far from the target, as in competitions, not anywhere.
    pub far_fraction: f64,
}

impl Default for VariantConfig {
    fn default() -> Self {
        VariantConfig {
            lattice: 0.25,
            wall_clearance: 0.8,
            target_clearance: 1.0,
            start_spacing: 1.5,
            passage_clearance: 0.55,
            far_fraction: 0.5,
        }
    }
}

/// How a variant is mirrored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mirror {
    None,
    /// x → width − x.
    LeftRight,
    /// y → height − y.
    TopBottom,
    Both,
}

impl Mirror {
    pub const ALL: [Mirror; 4] = [
        Mirror::None,
        Mirror::LeftRight,
        Mirror::TopBottom,
        Mirror::Both,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Mirror::None => "none",
            Mirror::LeftRight => "x",
            Mirror::TopBottom => "y",
            Mirror::Both => "xy",
        }
    }

    fn flips(self) -> (bool, bool) {
        match self {
            Mirror::None => (false, false),
            Mirror::LeftRight => (true, false),
            Mirror::TopBottom => (false, true),
            Mirror::Both => (true, true),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum VariantError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The index or one of its labs or grids could not be read.
    #[error(transparent)]
    Labs(#[from] EvalError),
    #[error("lab {lab}: room for only {found} of {wanted} starts")]
    NoRoom {
        lab: String,
        wanted: usize,
        found: usize,
    },
    #[error("a variant count of 0")]
    NoVariants,
}

/// The lab mirrored (beacons, targets and walls; the name is kept).
pub fn mirror_lab(lab: &Lab, mirror: Mirror) -> Lab {
    let (fx, fy) = mirror.flips();
    let (w, h) = (lab.width, lab.height);
    let x = |v: f64| if fx { w - v } else { v };
    let y = |v: f64| if fy { h - v } else { v };
    let mut out = lab.clone();
    for b in &mut out.beacons {
        (b.x, b.y) = (x(b.x), y(b.y));
    }
    for t in &mut out.targets {
        (t.x, t.y) = (x(t.x), y(t.y));
    }
    for wall in &mut out.walls {
        for c in &mut wall.corners {
            *c = (x(c.0), y(c.1));
        }
        // One flip reverses the winding; keep it as it was.
        if fx != fy {
            wall.corners.reverse();
        }
    }
    out
}

/// `count` start poses in `lab` (see the module doc), or an error when fewer fit.
pub fn random_starts(
    lab: &Lab,
    count: usize,
    rng: &mut ChaCha8Rng,
    config: &VariantConfig,
) -> Result<Grid, VariantError> {
    let lattice = StartLattice::new(lab, config.lattice.max(0.05));
    let steps = lattice.steps_from_target(lab, config.passage_clearance);
    let farthest = steps.iter().flatten().copied().max().unwrap_or(0);
    let far_enough = (config.far_fraction.clamp(0.0, 1.0) * f64::from(farthest)) as u32;
    let mut candidates: Vec<usize> = (0..lattice.clearance.len())
        .filter(|&k| {
            steps[k].is_some_and(|d| d >= far_enough)
                && lattice.clearance[k] >= config.wall_clearance
        })
        .filter(|&k| {
            let p = lattice.point(k);
            lab.targets
                .iter()
                .all(|t| p.dist(Point::new(t.x, t.y)) > t.radius + config.target_clearance)
        })
        .collect();
    candidates.shuffle(rng);
    let mut chosen: Vec<Point> = Vec::new();
    for k in candidates {
        if chosen.len() == count {
            break;
        }
        let p = lattice.point(k);
        if chosen.iter().all(|c| c.dist(p) >= config.start_spacing) {
            chosen.push(p);
        }
    }
    if chosen.len() < count {
        return Err(VariantError::NoRoom {
            lab: lab.name.clone(),
            wanted: count,
            found: chosen.len(),
        });
    }
    Ok(Grid {
        positions: chosen
            .into_iter()
            .map(|p| GridPosition {
                x: p.x,
                y: p.y,
                dir_deg: f64::from(rng.random_range(-180i32..180)),
            })
            .collect(),
    })
}

/// The cell centres of a square lattice over the lab, indexed `j·cols + i`, each with its
/// clearance: the distance to the nearest solid wall, 0 inside a wall.
struct StartLattice {
    step: f64,
    cols: usize,
    rows: usize,
    clearance: Vec<f64>,
}

impl StartLattice {
    fn new(lab: &Lab, step: f64) -> StartLattice {
        let geometry = WorldGeometry::from_lab(lab);
        let (cols, rows) = (
            (lab.width / step).floor().max(0.0) as usize,
            (lab.height / step).floor().max(0.0) as usize,
        );
        let mut lattice = StartLattice {
            step,
            cols,
            rows,
            clearance: Vec::new(),
        };
        let inside_wall = |p: Point| {
            geometry
                .solid_walls()
                .any(|w| !w.is_border && w.contains(p))
        };
        lattice.clearance = (0..cols * rows)
            .map(|k| {
                let p = lattice.point(k);
                if inside_wall(p) {
                    0.0
                } else {
                    geometry.distance_to_solid(p)
                }
            })
            .collect();
        lattice
    }

    /// The centre of point `k`.
    fn point(&self, k: usize) -> Point {
        let (i, j) = (k % self.cols, k / self.cols);
        Point::new((i as f64 + 0.5) * self.step, (j as f64 + 0.5) * self.step)
    }

    /// Lattice steps from the passable point nearest the first target to every point reached
    /// through points where the body fits (clearance at least `passage`); `None` elsewhere.
    fn steps_from_target(&self, lab: &Lab, passage: f64) -> Vec<Option<u32>> {
        let (cols, rows) = (self.cols, self.rows);
        let passable = |k: usize| self.clearance[k] >= passage;
        let mut steps: Vec<Option<u32>> = vec![None; self.clearance.len()];
        let seed = lab.targets.first().and_then(|t| {
            (0..self.clearance.len())
                .filter(|&k| passable(k))
                .min_by(|&a, &b| {
                    let d = |k: usize| self.point(k).dist(Point::new(t.x, t.y));
                    d(a).total_cmp(&d(b))
                })
        });
        let mut queue: std::collections::VecDeque<usize> = seed.into_iter().collect();
        if let Some(k) = seed {
            steps[k] = Some(0);
        }
        while let Some(k) = queue.pop_front() {
            let here = steps[k].unwrap_or(0);
            let (i, j) = (k % cols, k / cols);
            let neighbours = [
                (i.wrapping_sub(1), j),
                (i + 1, j),
                (i, j.wrapping_sub(1)),
                (i, j + 1),
            ];
            for (ni, nj) in neighbours {
                if ni < cols && nj < rows {
                    let n = nj * cols + ni;
                    if steps[n].is_none() && passable(n) {
                        steps[n] = Some(here + 1);
                        queue.push_back(n);
                    }
                }
            }
        }
        steps
    }
}

/// One variant: the lab mirrored at random and fresh starts, as many as `starts`.
pub fn variant(
    lab: &Lab,
    starts: usize,
    seed: u64,
    config: &VariantConfig,
) -> Result<(Lab, Grid, Mirror), VariantError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mirror = Mirror::ALL[rng.random_range(0..Mirror::ALL.len())];
    let lab = mirror_lab(lab, mirror);
    let grid = random_starts(&lab, starts, &mut rng, config)?;
    Ok((lab, grid, mirror))
}

fn write_file(path: PathBuf, bytes: &[u8]) -> Result<(), VariantError> {
    std::fs::write(&path, bytes).map_err(|source| VariantError::Io { path, source })
}

/// Write `count` variants of every lab of `index` (read as `eval --labs` reads it) into `dir`
/// (created if missing), named `<lab file stem>_v<k>_lab.xml` / `_grid.xml`, with an
/// `INDEX.tsv` whose notes say which lab each came from (its name in `index`) and how it was
/// mirrored; returns the index's path.
pub fn write_variants(
    index: &Path,
    dir: &Path,
    count: usize,
    seed: u64,
    config: &VariantConfig,
) -> Result<PathBuf, VariantError> {
    if count == 0 {
        return Err(VariantError::NoVariants);
    }
    let cases = load_cases(index, None)?;
    std::fs::create_dir_all(dir).map_err(|source| VariantError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = String::from("# lab\tgrid\tnotes\n");
    for (n, case) in cases.iter().enumerate() {
        let starts = case.grid.positions.len().max(1);
        let stem = Path::new(&case.name)
            .file_stem()
            .map_or_else(|| format!("lab{n}"), |s| s.to_string_lossy().into_owned());
        for k in 0..count {
            let (lab, grid, mirror) =
                variant(&case.lab, starts, lab_seed(seed, n * count + k), config)?;
            let (lab_name, grid_name) = (
                format!("{stem}_v{k}_lab.xml"),
                format!("{stem}_v{k}_grid.xml"),
            );
            let mut bytes = Vec::new();
            encode_lab(&lab, &mut bytes);
            write_file(dir.join(&lab_name), &bytes)?;
            bytes.clear();
            encode_grid(&grid, &mut bytes);
            write_file(dir.join(&grid_name), &bytes)?;
            out.push_str(&format!(
                "{lab_name}\t{grid_name}\tof={} mirror={}\n",
                case.name,
                mirror.name()
            ));
        }
    }
    let index_path = dir.join("INDEX.tsv");
    write_file(index_path.clone(), out.as_bytes())?;
    Ok(index_path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{Beacon, Target, Wall};

    /// A 10 × 6 lab: a wall across x 4–4.5 from y 0 to 4 (a gap of 2 above it), the target at
    /// (8, 3).
    fn lab() -> Lab {
        Lab {
            name: "test".into(),
            width: 10.0,
            height: 6.0,
            beacons: vec![Beacon {
                x: 8.0,
                y: 3.0,
                height: 2.0,
            }],
            targets: vec![Target {
                x: 8.0,
                y: 3.0,
                radius: 1.0,
            }],
            walls: vec![Wall {
                height: 3.0,
                corners: vec![(4.0, 0.0), (4.5, 0.0), (4.5, 4.0), (4.0, 4.0)],
            }],
        }
    }

    #[test]
    fn mirroring_moves_everything_and_twice_is_the_original() {
        let m = mirror_lab(&lab(), Mirror::LeftRight);
        assert_eq!((m.targets[0].x, m.targets[0].y), (2.0, 3.0));
        assert_eq!((m.beacons[0].x, m.beacons[0].y), (2.0, 3.0));
        // Corners mirrored and reversed (counter-clockwise stays counter-clockwise).
        assert_eq!(
            m.walls[0].corners,
            vec![(6.0, 4.0), (5.5, 4.0), (5.5, 0.0), (6.0, 0.0)]
        );
        let both = mirror_lab(&lab(), Mirror::Both);
        assert_eq!((both.targets[0].x, both.targets[0].y), (2.0, 3.0));
        assert_eq!(both.walls[0].corners[0], (6.0, 6.0));
        for mirror in Mirror::ALL {
            assert_eq!(mirror_lab(&mirror_lab(&lab(), mirror), mirror), lab());
        }
    }

    #[test]
    fn starts_keep_clear_of_walls_targets_and_each_other() {
        let config = VariantConfig::default();
        let lab = lab();
        let geometry = WorldGeometry::from_lab(&lab);
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let grid = random_starts(&lab, 5, &mut rng, &config).expect("room for 5");
            assert_eq!(grid.positions.len(), 5);
            for (i, p) in grid.positions.iter().enumerate() {
                let at = Point::new(p.x, p.y);
                assert!(
                    geometry.distance_to_solid(at) >= config.wall_clearance,
                    "{p:?}"
                );
                assert!(!geometry.walls[1].contains(at), "{p:?}");
                assert!(at.dist(Point::new(8.0, 3.0)) > 2.0, "{p:?}");
                assert!((-180.0..180.0).contains(&p.dir_deg) && p.dir_deg.fract() == 0.0);
                for q in &grid.positions[i + 1..] {
                    assert!(at.dist(Point::new(q.x, q.y)) >= config.start_spacing);
                }
            }
        }
    }

    #[test]
    fn starts_are_only_where_the_target_can_be_reached() {
        // Close the gap: the left part (x < 4) is walled off from the target.
        let mut closed = lab();
        closed.walls[0].corners = vec![(4.0, 0.0), (4.5, 0.0), (4.5, 6.0), (4.0, 6.0)];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let grid = random_starts(&closed, 3, &mut rng, &VariantConfig::default()).expect("3 fit");
        assert!(grid.positions.iter().all(|p| p.x > 4.5), "{grid:?}");
        // The right part holds no 30 starts 1.5 apart.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        assert!(matches!(
            random_starts(&closed, 30, &mut rng, &VariantConfig::default()),
            Err(VariantError::NoRoom { wanted: 30, .. })
        ));
    }

    #[test]
    fn the_same_seed_gives_the_same_variant() {
        let config = VariantConfig::default();
        let a = variant(&lab(), 4, 11, &config).expect("a variant");
        assert_eq!(a, variant(&lab(), 4, 11, &config).expect("a variant"));
        let others: Vec<_> = (12..20)
            .map(|s| variant(&lab(), 4, s, &config).expect("a variant"))
            .collect();
        assert!(
            others.iter().any(|v| v.1 != a.1),
            "the starts change with the seed"
        );
        assert!(
            others.iter().any(|v| v.2 != a.2),
            "the mirror changes with the seed"
        );
    }
}
