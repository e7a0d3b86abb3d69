//! `ciberrato labgen`: generated labs are deterministic, well formed (walls inside the lab, starts
//! and target clear of every wall polygon), solvable for the robot's disc (checked geometrically
//! on a fine grid, not from the maze's bookkeeping), round-trip through the lab files, and usable
//! by `eval` in-process and from the command line. The other lab kinds (several beacon targets, a
//! home area on start 1) keep those properties and the competition labs' layout, and the default
//! configuration still makes exactly the labs it always made.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::Command;

use ciberrato::agent::default_behaviours;
use ciberrato::protocol::files::{decode_grid, decode_lab, encode_grid, encode_lab};
use ciberrato::protocol::{Grid, Lab, Wall};
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::tools::eval::{
    EvalConfig, Outcome, eval_parameters, lab_groups, load_cases, parse_notes, run_eval,
};
use ciberrato::tools::labgen::{
    BEACON_HEIGHT, CourseKind, GeneratedLab, HIGH_WALL_HEIGHT, HOME_OUTSIDE_MARGIN,
    HOME_START_CLEARANCE, HOME_START_MAX, HOME_START_MIN, HOME_START_SPACING, LOW_WALL_HEIGHT,
    LabGenConfig, LabGenError, TARGET_GAP, file_names, generate, generate_with_info, lab_seed,
    parse_beacon_targets, write_course_set, write_set,
};
use ciberrato::tools::lower_bound::ROBOT_RADIUS;

use crate::support::scratch::{self, dir_files};

const SEEDS: std::ops::Range<u64> = 0..50;
const MARGIN: f64 = 0.05;

fn temp_dir(tag: &str) -> PathBuf {
    scratch::temp_dir(&format!("labgen-{tag}"))
}

fn lab_bytes(lab: &Lab, grid: &Grid) -> (Vec<u8>, Vec<u8>) {
    let (mut l, mut g) = (Vec::new(), Vec::new());
    encode_lab(lab, &mut l);
    encode_grid(grid, &mut g);
    (l, g)
}

fn generated(seed: u64) -> GeneratedLab {
    generate_with_info(seed, &LabGenConfig::default()).expect("default config generates")
}

// Clearances with the simulator's own geometry (the border is its wall 0).

fn geometry(lab: &Lab) -> WorldGeometry {
    let g = WorldGeometry::from_lab(lab);
    assert_eq!(g.walls.len(), lab.walls.len() + 1, "a wall was dropped");
    g
}

/// Distance from `p` to the nearest wall or the border (0 inside a wall).
fn clearance(p: (f64, f64), lab: &Lab) -> f64 {
    let (g, p) = (geometry(lab), Point::new(p.0, p.1));
    if g.inside_any_wall(p) {
        0.0
    } else {
        g.distance_to_solid(p)
    }
}

const STEP: f64 = 0.1;

/// Robot-centre positions on a 0.1 lattice whose disc touches no wall and stays in the lab.
struct FreeLattice {
    nx: usize,
    ny: usize,
    free: Vec<bool>,
}

impl FreeLattice {
    fn new(lab: &Lab) -> FreeLattice {
        let nx = (lab.width / STEP).round() as usize + 1;
        let ny = (lab.height / STEP).round() as usize + 1;
        let g = geometry(lab);
        // Inside the border (wall 0, the rectangle 0..W × 0..H) by the radius.
        let inside = |v: f64, side: f64| (ROBOT_RADIUS..=side - ROBOT_RADIUS).contains(&v);
        let mut free: Vec<bool> = (0..nx * ny)
            .map(|k| {
                let (x, y) = ((k % nx) as f64 * STEP, (k / nx) as f64 * STEP);
                inside(x, lab.width) && inside(y, lab.height)
            })
            .collect();
        for wall in g.walls.iter().skip(1) {
            let lo = |v: f64| (((v - ROBOT_RADIUS) / STEP).floor().max(0.0)) as usize;
            let hi = |v: f64, n: usize| ((((v + ROBOT_RADIUS) / STEP).ceil()) as usize).min(n - 1);
            for j in lo(wall.min.y)..=hi(wall.max.y, ny) {
                for i in lo(wall.min.x)..=hi(wall.max.x, nx) {
                    let p = Point::new(i as f64 * STEP, j as f64 * STEP);
                    if wall.contains(p) || wall.distance_to(p) < ROBOT_RADIUS {
                        free[j * nx + i] = false;
                    }
                }
            }
        }
        FreeLattice { nx, ny, free }
    }

    fn index_near(&self, (x, y): (f64, f64)) -> usize {
        let i = ((x / STEP).round() as usize).min(self.nx - 1);
        let j = ((y / STEP).round() as usize).min(self.ny - 1);
        j * self.nx + i
    }

    /// The goal region of target `t`: the free lattice points whose disc lies fully inside it.
    fn goal(&self, lab: &Lab, t: usize) -> Vec<usize> {
        let target = lab.targets[t];
        (0..self.free.len())
            .filter(|&k| {
                let p = ((k % self.nx) as f64 * STEP, (k / self.nx) as f64 * STEP);
                self.free[k]
                    && (p.0 - target.x).hypot(p.1 - target.y) <= target.radius - ROBOT_RADIUS
            })
            .collect()
    }

    /// 4-connected lattice steps from the goal region of target `t` (None: unreachable).
    fn steps_from_target(&self, lab: &Lab, t: usize) -> Vec<Option<u32>> {
        let goal = self.goal(lab, t);
        assert!(!goal.is_empty(), "{}: no free goal position", lab.name);
        self.steps_from(&goal)
    }

    /// 4-connected lattice steps through free points from the `sources` (None: unreachable).
    fn steps_from(&self, sources: &[usize]) -> Vec<Option<u32>> {
        let mut seen: Vec<Option<u32>> = vec![None; self.free.len()];
        let mut queue = VecDeque::new();
        for &k in sources {
            if self.free[k] {
                seen[k] = Some(0);
                queue.push_back(k);
            }
        }
        while let Some(k) = queue.pop_front() {
            let (i, j) = (k % self.nx, k / self.nx);
            let d = seen[k].unwrap_or(0);
            let mut next = Vec::with_capacity(4);
            if i > 0 {
                next.push(k - 1);
            }
            if i + 1 < self.nx {
                next.push(k + 1);
            }
            if j > 0 {
                next.push(k - self.nx);
            }
            if j + 1 < self.ny {
                next.push(k + self.nx);
            }
            for n in next {
                if self.free[n] && seen[n].is_none() {
                    seen[n] = Some(d + 1);
                    queue.push_back(n);
                }
            }
        }
        seen
    }
}

#[test]
fn same_seed_gives_identical_files_and_other_seeds_differ() {
    let config = LabGenConfig::default();
    let mut all = Vec::new();
    for seed in SEEDS {
        let (lab, grid) = generate(seed, &config).expect("generate");
        let (again_lab, again_grid) = generate(seed, &config).expect("generate");
        assert_eq!(
            lab_bytes(&lab, &grid),
            lab_bytes(&again_lab, &again_grid),
            "seed {seed}"
        );
        assert_eq!(lab.name, format!("gen-{seed}"));
        all.push(lab_bytes(&lab, &grid));
    }
    for a in 0..all.len() {
        for b in a + 1..all.len() {
            assert_ne!(all[a].0, all[b].0, "seeds {a} and {b} give the same lab");
        }
    }
}

#[test]
fn walls_starts_and_target_are_well_formed() {
    for seed in SEEDS {
        let g = generated(seed);
        let lab = &g.lab;
        assert_eq!((lab.width, lab.height), (28.0, 14.0));
        assert!((2.0..=3.0).contains(&g.cell_size), "{}", g.cell_size);
        assert!(
            (0.2..=0.5).contains(&g.wall_thickness),
            "{}",
            g.wall_thickness
        );
        assert_eq!(g.cols, (28.0 / g.cell_size).floor() as usize);
        assert_eq!(g.rows, (14.0 / g.cell_size).floor() as usize);
        assert!(!lab.walls.is_empty(), "seed {seed}: no walls");
        let height = if g.high_walls {
            HIGH_WALL_HEIGHT
        } else {
            LOW_WALL_HEIGHT
        };
        for wall in &lab.walls {
            assert_eq!(wall.height, height);
            assert_eq!(wall.corners.len(), 4);
            for &(x, y) in &wall.corners {
                assert!(
                    (0.0..=28.0).contains(&x) && (0.0..=14.0).contains(&y),
                    "{x} {y}"
                );
            }
            // An axis-aligned rectangle exactly one wall thickness across.
            let xs: Vec<f64> = wall.corners.iter().map(|c| c.0).collect();
            let ys: Vec<f64> = wall.corners.iter().map(|c| c.1).collect();
            let span = |v: &[f64]| {
                v.iter().copied().fold(f64::MIN, f64::max)
                    - v.iter().copied().fold(f64::MAX, f64::min)
            };
            let thin = span(&xs).min(span(&ys));
            assert!(
                (thin - g.wall_thickness).abs() < 1e-9,
                "seed {seed}: wall {wall:?} is {thin} thick"
            );
        }
        // Collinear runs are merged: no two walls on one grid line overlap or touch.
        for (a, wa) in lab.walls.iter().enumerate() {
            for wb in lab.walls.iter().skip(a + 1) {
                let bbox = |w: &Wall| {
                    let x0 = w.corners.iter().map(|c| c.0).fold(f64::MAX, f64::min);
                    let x1 = w.corners.iter().map(|c| c.0).fold(f64::MIN, f64::max);
                    let y0 = w.corners.iter().map(|c| c.1).fold(f64::MAX, f64::min);
                    let y1 = w.corners.iter().map(|c| c.1).fold(f64::MIN, f64::max);
                    (x0, y0, x1, y1)
                };
                let (pa, pb) = (bbox(wa), bbox(wb));
                let vertical = |b: (f64, f64, f64, f64)| b.2 - b.0 < b.3 - b.1;
                if vertical(pa) && vertical(pb) && pa.0 == pb.0 {
                    assert!(pa.3 < pb.1 || pb.3 < pa.1, "seed {seed}: {pa:?} {pb:?}");
                }
                if !vertical(pa) && !vertical(pb) && pa.1 == pb.1 {
                    assert!(pa.2 < pb.0 || pb.2 < pa.0, "seed {seed}: {pa:?} {pb:?}");
                }
            }
        }

        let target = lab.targets[0];
        assert_eq!(lab.targets.len(), 1);
        assert!([1.0, 1.5, 2.0].contains(&target.radius));
        assert_eq!(lab.beacons.len(), 1);
        assert_eq!(
            (lab.beacons[0].x, lab.beacons[0].y, lab.beacons[0].height),
            (target.x, target.y, BEACON_HEIGHT)
        );
        let centre = (target.x, target.y);
        assert!(
            clearance(centre, lab) >= target.radius,
            "seed {seed}: target disc of radius {} touches a wall (clearance {})",
            target.radius,
            clearance(centre, lab)
        );

        let starts = &g.grid.positions;
        assert_eq!(starts.len(), 5, "seed {seed}");
        for (k, s) in starts.iter().enumerate() {
            let c = clearance((s.x, s.y), lab);
            assert!(
                c >= ROBOT_RADIUS + MARGIN,
                "seed {seed}: start {k} at ({}, {}) has clearance {c}",
                s.x,
                s.y
            );
            assert!(
                (s.x - target.x).hypot(s.y - target.y) > target.radius + ROBOT_RADIUS,
                "seed {seed}: start {k} inside the target"
            );
            assert_eq!(s.dir_deg.fract(), 0.0);
            assert!((-180.0..180.0).contains(&s.dir_deg));
            for other in starts.iter().skip(k + 1) {
                assert!((s.x - other.x).hypot(s.y - other.y) >= 2.0, "seed {seed}");
            }
        }
    }
}

#[test]
fn the_target_is_reachable_by_the_robot_disc_from_every_start_and_far_from_the_first() {
    let mut shortest = f64::MAX;
    for seed in SEEDS {
        let g = generated(seed);
        let lattice = FreeLattice::new(&g.lab);
        let steps = lattice.steps_from_target(&g.lab, 0);
        for (k, s) in g.grid.positions.iter().enumerate() {
            let at = lattice.index_near((s.x, s.y));
            assert!(lattice.free[at], "seed {seed}: start {k} is not free");
            assert!(
                steps[at].is_some(),
                "seed {seed}: target unreachable from start {k}"
            );
        }
        let first = g.grid.positions[0];
        let far = steps[lattice.index_near((first.x, first.y))].unwrap_or(0);
        // 4-connected steps of 0.1 are at most √2 times the shortest path: divided by √2 they
        // are a lower bound of it.
        let units = f64::from(far) * STEP / std::f64::consts::SQRT_2;
        shortest = shortest.min(units);
        // Far along the free space (the shortest of these 50 is about 10.7 units).
        assert!(
            units >= 10.0,
            "seed {seed}: first start only {units} from the target"
        );
    }
    println!("shortest first-start distance {shortest}");
}

#[test]
fn the_lattice_check_does_find_a_closed_off_target() {
    // The checker itself: a wall ring round the target makes it unreachable.
    let mut lab = generated(3).lab;
    let t = lab.targets[0];
    let r = t.radius + 0.2;
    let ring = |x0: f64, y0: f64, x1: f64, y1: f64| Wall {
        height: 1.0,
        corners: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
    };
    lab.walls.extend([
        ring(t.x - r - 0.2, t.y - r - 0.2, t.x + r + 0.2, t.y - r),
        ring(t.x - r - 0.2, t.y + r, t.x + r + 0.2, t.y + r + 0.2),
        ring(t.x - r - 0.2, t.y - r - 0.2, t.x - r, t.y + r + 0.2),
        ring(t.x + r, t.y - r - 0.2, t.x + r + 0.2, t.y + r + 0.2),
    ]);
    let lattice = FreeLattice::new(&lab);
    let steps = lattice.steps_from_target(&lab, 0);
    let grid = generated(3).grid;
    for s in &grid.positions {
        assert!(steps[lattice.index_near((s.x, s.y))].is_none());
    }
}

#[test]
fn lab_and_grid_files_decode_to_the_generated_values() {
    for seed in SEEDS {
        let (lab, grid) = generate(seed, &LabGenConfig::default()).expect("generate");
        let (lab_text, grid_text) = lab_bytes(&lab, &grid);
        let lab_text = String::from_utf8(lab_text).expect("utf-8");
        let grid_text = String::from_utf8(grid_text).expect("utf-8");
        assert_eq!(
            decode_lab(&lab_text).expect("decode lab"),
            lab,
            "seed {seed}"
        );
        assert_eq!(
            decode_grid(&grid_text).expect("decode grid"),
            grid,
            "seed {seed}"
        );
    }
}

#[test]
fn the_high_wall_probability_is_obeyed() {
    let with = |p: f64| LabGenConfig {
        high_wall_probability: p,
        ..LabGenConfig::default()
    };
    for seed in SEEDS {
        let (low, _) = generate(seed, &with(0.0)).expect("generate");
        assert!(low.walls.iter().all(|w| w.height == LOW_WALL_HEIGHT));
        let (high, _) = generate(seed, &with(1.0)).expect("generate");
        assert!(high.walls.iter().all(|w| w.height == HIGH_WALL_HEIGHT));
    }
    let high = SEEDS.filter(|&s| generated(s).high_walls).count();
    assert!(
        (15..=35).contains(&high),
        "{high} of 50 high-walled at p = 0.5"
    );
}

#[test]
fn every_target_radius_is_drawn() {
    let mut counts = [0usize; 3];
    for seed in SEEDS {
        let radius = generated(seed).lab.targets[0].radius;
        let slot = [1.0, 1.5, 2.0].iter().position(|r| *r == radius);
        counts[slot.expect("a configured radius")] += 1;
    }
    // Uniform: 50 / 3 each on average.
    assert!(counts.iter().all(|&n| (8..=27).contains(&n)), "{counts:?}");
}

#[test]
fn the_removed_wall_fraction_opens_the_maze() {
    let with = |f: f64| LabGenConfig {
        removed_wall_fraction: f,
        ..LabGenConfig::default()
    };
    let area = |lab: &Lab| -> f64 {
        geometry(lab)
            .walls
            .iter()
            .skip(1)
            .map(|w| (w.max.x - w.min.x) * (w.max.y - w.min.y))
            .sum()
    };
    for seed in SEEDS.take(10) {
        let (all, _) = generate(seed, &with(1.0)).expect("generate");
        assert!(all.walls.is_empty(), "seed {seed}: {:?}", all.walls);
        let (tree, _) = generate(seed, &with(0.0)).expect("generate");
        let (some, _) = generate(seed, &with(0.3)).expect("generate");
        assert!(area(&some) < area(&tree), "seed {seed}");
    }
}

#[test]
fn bad_configurations_are_errors() {
    let tiny = LabGenConfig {
        width: 3.0,
        height: 3.0,
        ..LabGenConfig::default()
    };
    assert!(matches!(
        generate(1, &tiny),
        Err(LabGenError::TooSmall {
            cols: 1,
            rows: 1,
            ..
        })
    ));
    for bad in [
        LabGenConfig {
            wall_thickness: 0.2..=1.0,
            ..LabGenConfig::default()
        },
        LabGenConfig {
            high_wall_probability: 1.5,
            ..LabGenConfig::default()
        },
        LabGenConfig {
            target_radii: vec![],
            ..LabGenConfig::default()
        },
        LabGenConfig {
            width: f64::NAN,
            ..LabGenConfig::default()
        },
    ] {
        assert!(
            matches!(generate(1, &bad), Err(LabGenError::InvalidConfig(_))),
            "{bad:?}"
        );
    }
    // Two cells: one start, in the cell beside the target.
    let two_cells = LabGenConfig {
        width: 5.0,
        height: 2.5,
        cell_size: 2.5..=2.5,
        target_radii: vec![1.0],
        ..LabGenConfig::default()
    };
    let (lab, grid) = generate(2, &two_cells).expect("two cells");
    assert_eq!(lab.walls.len(), 0);
    assert_eq!(grid.positions.len(), 1);
    let (s, t) = (grid.positions[0], lab.targets[0]);
    assert_eq!((s.y, t.y), (1.25, 1.25));
    assert_eq!((s.x - t.x).abs(), 2.5);
    // No cell has room for the target, or none is left for a start: errors, not empty labs.
    let no_room = LabGenConfig {
        target_radii: vec![2.0],
        ..two_cells.clone()
    };
    assert!(matches!(
        generate(2, &no_room),
        Err(LabGenError::NoRoomForTarget { radius: 2.0, .. })
    ));
    // Cells of 1.5 and a target of 0.6: the other cell is too close to it for a start.
    let no_start = LabGenConfig {
        width: 3.0,
        height: 1.5,
        cell_size: 1.5..=1.5,
        wall_thickness: 0.2..=0.2,
        target_radii: vec![0.6],
        ..LabGenConfig::default()
    };
    assert!(matches!(
        generate(2, &no_start),
        Err(LabGenError::NoRoomForStarts { cells: 2 })
    ));
    // The competition's square labs work too.
    let square = LabGenConfig {
        width: 17.5,
        height: 17.5,
        ..LabGenConfig::default()
    };
    let (lab, grid) = generate(4, &square).expect("17.5 x 17.5");
    assert_eq!((lab.width, lab.height), (17.5, 17.5));
    assert_eq!(grid.positions.len(), 5);
}

#[test]
fn write_set_files_and_index_feed_eval() {
    let dir = temp_dir("eval");
    let config = LabGenConfig::default();
    let index = write_set(&dir, 2, 11, &config).expect("write set");
    assert_eq!(index, dir.join("INDEX.tsv"));
    let text = std::fs::read_to_string(&index).expect("index");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0], "# lab\tgrid\tnotes");
    assert!(lines[1].starts_with("gen_000_lab.xml\tgen_000_grid.xml\t28x14 seed="));
    assert!(lines[2].starts_with("gen_001_lab.xml\tgen_001_grid.xml\t28x14 seed="));
    for k in 0..2 {
        let (lab, grid) = generate(lab_seed(11, k), &config).expect("generate");
        let (lab_bytes_k, grid_bytes_k) = lab_bytes(&lab, &grid);
        let (lab_name, grid_name) = file_names(k, 2);
        assert_eq!(std::fs::read(dir.join(lab_name)).expect("lab"), lab_bytes_k);
        assert_eq!(
            std::fs::read(dir.join(grid_name)).expect("grid"),
            grid_bytes_k
        );
    }

    let cases = load_cases(&index, None).expect("load cases");
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0].name, "gen_000_lab.xml");
    let starts: usize = cases.iter().map(|c| c.grid.positions.len()).sum();
    assert_eq!(starts, 10);
    let eval = EvalConfig {
        labs: cases,
        params: eval_parameters(None, Some(150)).expect("params"),
        seeds: 1,
        robots: 1,
        behaviours: default_behaviours(),
        base_seed: 1,
        jobs: 2,
        svg_dir: None,
        group_by: Vec::new(),
        shard: None,
    };
    let report = run_eval(&eval, &|_, _| {}).expect("eval");
    assert_eq!(report.runs.len(), starts);
    assert_eq!(report.total.runs, starts);
    assert_eq!(report.labs.len(), 2);
    assert_eq!(report.labs[0].runs + report.labs[1].runs, starts);
    for run in &report.runs {
        assert_eq!(run.error, None);
        assert!(run.cycles > 0 && run.cycles <= 150, "{}", run.cycles);
        assert_eq!(run.robots.len(), 1);
        let robot = &run.robots[0];
        assert!(matches!(
            robot.outcome,
            Outcome::Reached | Outcome::Timeout | Outcome::Stuck
        ));
        // The path lower bound finds a way from every start; far starts need more than 10 cycles.
        let bound = robot.lower_bound_cycles.expect("a path exists");
        assert!(bound.is_finite() && bound > 10.0, "{bound}");
        if let Some(cycle) = robot.reached_cycle {
            assert!(f64::from(cycle) >= bound && cycle <= 150);
        }
    }
    let failures = &report.total.failures;
    assert_eq!(
        report.total.reached + failures.timeout + failures.stuck,
        starts
    );
    assert!((0.0..=100.0).contains(&report.total.reached_pct));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn write_set_of_two_runs_is_byte_identical() {
    let (a, b) = (temp_dir("same-a"), temp_dir("same-b"));
    let config = LabGenConfig::default();
    write_set(&a, 3, 5, &config).expect("a");
    write_set(&b, 3, 5, &config).expect("b");
    let (fa, fb) = (dir_files(&a), dir_files(&b));
    assert_eq!(fa.len(), 7);
    assert_eq!(fa, fb);
    let c = temp_dir("same-c");
    write_set(&c, 3, 6, &config).expect("c");
    let fc = dir_files(&c);
    assert_ne!(fa[0].1, fc[0].1);
    for dir in [a, b, c] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn cli_writes_the_set_and_prints_the_index() {
    let dir = temp_dir("cli");
    let output = Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .args(["labgen", "--count", "3", "--seed", "9", "--high-walls", "1"])
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("run ciberrato");
    assert!(output.status.success(), "{output:?}");
    let index = dir.join("INDEX.tsv");
    assert_eq!(
        String::from_utf8_lossy(&output.stdout).trim(),
        index.display().to_string()
    );
    let config = LabGenConfig {
        high_wall_probability: 1.0,
        ..LabGenConfig::default()
    };
    let expected = temp_dir("cli-expected");
    write_set(&expected, 3, 9, &config).expect("write set");
    let files = dir_files(&dir);
    assert_eq!(files, dir_files(&expected));
    assert_eq!(files.len(), 7);
    let cases = load_cases(&index, None).expect("load");
    assert!(
        cases
            .iter()
            .all(|c| c.lab.walls.iter().all(|w| w.height == HIGH_WALL_HEIGHT))
    );

    let bad = Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .args(["labgen", "--count", "1", "--seed", "1", "--high-walls", "2"])
        .arg("--out")
        .arg(dir.join("bad"))
        .output()
        .expect("run ciberrato");
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("high wall probability 2"),
        "{bad:?}"
    );
    for d in [dir, expected] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `labgen --course cK` writes the library's course set, with the shipped config and notes
/// that `eval` reads; the kind options do not mix with it.
#[test]
fn cli_course_sets_are_the_library_sets_and_feed_eval() {
    let dir = temp_dir("course-cli");
    let run = |args: &[&str], out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_ciberrato"))
            .arg("labgen")
            .args(args)
            .arg("--out")
            .arg(out)
            .output()
            .expect("run ciberrato")
    };
    for (name, kind) in [("c1", CourseKind::C1), ("c4", CourseKind::C4)] {
        let out = dir.join(name);
        let output = run(&["--course", name, "--count", "4", "--seed", "3"], &out);
        assert!(output.status.success(), "{output:?}");
        let expected = dir.join(format!("{name}-expected"));
        write_course_set(&expected, 4, 3, kind).expect("course set");
        assert_eq!(dir_files(&out), dir_files(&expected));
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!(
            "tests/fixtures/challenges/rmi-2425/C{}-config.xml",
            &name[1..]
        ));
        assert_eq!(
            std::fs::read(out.join("config.xml")).expect("config"),
            std::fs::read(shipped).expect("shipped config")
        );
        let cases = load_cases(&out.join("INDEX.tsv"), None).expect("load");
        assert_eq!(cases.len(), 4);
        for case in &cases {
            let notes = &case.notes;
            assert_eq!(notes.get("challenge").map(String::as_str), Some(name));
            let targets = case.lab.targets.len();
            assert_eq!(notes.get("targets"), Some(&targets.to_string()));
            let start = &case.grid.positions[0];
            assert_eq!(
                notes.get("start"),
                Some(&format!("{},{}", start.x, start.y))
            );
            assert_eq!(start.dir_deg, 0.0);
            assert_eq!(notes.contains_key("loop"), kind == CourseKind::C1);
            assert!(notes.contains_key("seed"));
            if kind == CourseKind::C4 {
                assert!((2..=6).contains(&targets), "{targets} targets");
            }
        }
    }
    let bad = run(
        &["--course", "c5", "--count", "1", "--seed", "1"],
        &dir.join("bad"),
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("expected c1, c2, c3 or c4"));
    let mixed = run(
        &[
            "--course",
            "c2",
            "--targets",
            "2",
            "--count",
            "1",
            "--seed",
            "1",
        ],
        &dir.join("mixed"),
    );
    assert_eq!(mixed.status.code(), Some(2));
    assert!(!dir.join("mixed").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

// Lab kinds: several beacon targets, a home area.

const KIND_SEEDS: std::ops::Range<u64> = 0..200;
/// A start's centre is at least this much farther than the radius from a beacon target's centre.
const START_TARGET_CLEARANCE: f64 = 1.0;
const EPS: f64 = 1e-9;

fn kinds(beacons: std::ops::RangeInclusive<usize>, home: f64) -> LabGenConfig {
    LabGenConfig {
        beacon_targets: beacons,
        home_area_probability: home,
        ..LabGenConfig::default()
    }
}

fn distance(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// A lower bound of the robot's path for `steps` 4-connected lattice steps of 0.1 (at most √2
/// times the shortest path).
fn path_lower_bound(steps: u32) -> f64 {
    f64::from(steps) * STEP / std::f64::consts::SQRT_2
}

/// Beacon k carries target k, every target's disc is clear of walls and at least TARGET_GAP from
/// the others, and every start reaches every target with the robot's disc (the free lattice is
/// one graph: every start in start 1's component, and every goal region touching it); returns a
/// lower bound of the path from start 1 into each target.
fn check_targets(g: &GeneratedLab) -> Vec<f64> {
    let (lab, seed) = (&g.lab, g.seed);
    let beacons = lab.beacons.len();
    let homes = usize::from(g.home_radius.is_some());
    assert_eq!(lab.targets.len(), beacons + homes, "seed {seed}");
    for (k, (b, t)) in lab.beacons.iter().zip(&lab.targets).enumerate() {
        assert_eq!(
            (b.x, b.y, b.height),
            (t.x, t.y, BEACON_HEIGHT),
            "seed {seed} beacon {k}"
        );
        assert!([1.0, 1.5, 2.0].contains(&t.radius), "seed {seed}: {t:?}");
    }
    for (k, t) in lab.targets.iter().enumerate() {
        assert!(
            clearance((t.x, t.y), lab) >= t.radius,
            "seed {seed}: target {k} of radius {} touches a wall",
            t.radius
        );
        for u in lab.targets.iter().skip(k + 1) {
            assert!(
                distance((t.x, t.y), (u.x, u.y)) >= t.radius + u.radius + TARGET_GAP - EPS,
                "seed {seed}: targets {t:?} and {u:?} too close"
            );
        }
    }
    let lattice = FreeLattice::new(lab);
    let starts = &g.grid.positions;
    let from_first = lattice.steps_from(&[lattice.index_near((starts[0].x, starts[0].y))]);
    for (k, s) in starts.iter().enumerate() {
        let at = lattice.index_near((s.x, s.y));
        assert!(lattice.free[at], "seed {seed}: start {k} is not free");
        assert!(
            from_first[at].is_some(),
            "seed {seed}: start {k} cannot reach start 1"
        );
        assert_eq!(s.dir_deg.fract(), 0.0);
        assert!((-180.0..180.0).contains(&s.dir_deg));
        // Clear of every beacon target (as a default lab's starts are).
        for t in &lab.targets[..beacons] {
            assert!(
                distance((s.x, s.y), (t.x, t.y)) >= t.radius + START_TARGET_CLEARANCE - EPS,
                "seed {seed}: start {k} near {t:?}"
            );
        }
    }
    (0..lab.targets.len())
        .map(|t| {
            let goal = lattice.goal(lab, t);
            let steps = goal.iter().filter_map(|&k| from_first[k]).min();
            path_lower_bound(steps.unwrap_or_else(|| panic!("seed {seed}: target {t} unreachable")))
        })
        .collect()
}

#[test]
fn home_area_labs_put_the_home_on_start_one_and_the_other_starts_around_it() {
    let config = kinds(1..=2, 1.0);
    let (mut others, mut outside, mut behind_wall, mut two_beacons) = (0, 0, 0, 0);
    let mut radii = [0usize; 2];
    let mut nearest_beacon_target = f64::MAX;
    for seed in KIND_SEEDS {
        let g = generate_with_info(seed, &config).expect("generate");
        let (lab, starts) = (&g.lab, &g.grid.positions);
        let radius = g.home_radius.expect("every lab has a home area");
        radii[usize::from(radius == 2.5)] += 1;
        assert!([2.0, 2.5].contains(&radius));
        let beacons = lab.beacons.len();
        two_beacons += usize::from(beacons == 2);
        assert_eq!(beacons, g.beacon_targets_drawn, "seed {seed}");
        let to_targets = check_targets(&g);
        // The home is the last target, on start 1, a clear disc inside the lab.
        let home = lab.targets[beacons];
        assert_eq!(home.radius, radius);
        let centre = (starts[0].x, starts[0].y);
        assert_eq!((home.x, home.y), centre, "seed {seed}");
        assert!(
            clearance(centre, lab) >= radius,
            "seed {seed}: walls in the home"
        );
        assert!(centre.0 >= radius && centre.0 <= lab.width - radius);
        assert!(centre.1 >= radius && centre.1 <= lab.height - radius);
        assert_eq!(starts.len(), 5, "seed {seed}");
        for (k, s) in starts.iter().enumerate() {
            let p = (s.x, s.y);
            // Only start 1 is fully inside a target (its disc within the radius).
            for (t, target) in lab.targets.iter().enumerate() {
                let inside = distance(p, (target.x, target.y)) <= target.radius - ROBOT_RADIUS;
                assert_eq!(
                    inside,
                    k == 0 && t == beacons,
                    "seed {seed} start {k} target {t}"
                );
            }
            for q in starts.iter().skip(k + 1) {
                assert!(
                    distance(p, (q.x, q.y)) >= HOME_START_SPACING - EPS,
                    "seed {seed}"
                );
            }
            if k == 0 {
                continue;
            }
            others += 1;
            let d = distance(p, centre);
            assert!(
                (HOME_START_MIN - EPS..=HOME_START_MAX + EPS).contains(&d)
                    && d > radius - ROBOT_RADIUS + HOME_OUTSIDE_MARGIN - EPS,
                "seed {seed}: start {k} is {d} from the home's centre"
            );
            assert!(
                clearance(p, lab) >= HOME_START_CLEARANCE - EPS,
                "seed {seed}: start {k} at {p:?} has clearance {}",
                clearance(p, lab)
            );
            outside += usize::from(d > radius);
            let geometry = geometry(lab);
            behind_wall += usize::from((1..100).any(|i| {
                let f = f64::from(i) / 100.0;
                let q = (
                    centre.0 + f * (p.0 - centre.0),
                    centre.1 + f * (p.1 - centre.1),
                );
                geometry.inside_any_wall(Point::new(q.0, q.1))
            }));
        }
        // The beacon targets are far along the free space from start 1.
        for &units in &to_targets[..beacons] {
            nearest_beacon_target = nearest_beacon_target.min(units);
        }
    }
    println!(
        "{others} other starts: {outside} outside the home, {behind_wall} behind a wall; \
         home radii {radii:?}; {two_beacons} labs with 2 beacons; nearest beacon target \
         {nearest_beacon_target} from start 1"
    );
    // As in the competition labs: most other starts outside the home, some behind a wall.
    assert!(outside * 2 > others, "{outside} of {others} outside");
    assert!(behind_wall > 0);
    assert!(radii.iter().all(|&n| n >= 60), "{radii:?}");
    assert!((60..=140).contains(&two_beacons), "{two_beacons}");
    // The shortest of these is about 7.4 units.
    assert!(nearest_beacon_target >= 5.0, "{nearest_beacon_target}");
}

#[test]
fn labs_with_several_beacon_targets_keep_them_apart_reachable_and_far_from_the_starts() {
    for n in 2..=4usize {
        let config = kinds(n..=n, 0.0);
        let mut nearest = f64::MAX;
        // 100 labs of each count, 300 in all.
        for seed in KIND_SEEDS.take(100) {
            let g = generate_with_info(seed, &config).expect("generate");
            assert_eq!((g.beacon_targets_drawn, g.home_radius), (n, None));
            // 28 x 14 always has room for 4.
            assert_eq!(g.lab.beacons.len(), n, "seed {seed}");
            let to_targets = check_targets(&g);
            let starts = &g.grid.positions;
            assert_eq!(starts.len(), 5, "seed {seed}");
            for (k, s) in starts.iter().enumerate() {
                assert!(clearance((s.x, s.y), &g.lab) >= ROBOT_RADIUS + MARGIN);
                for q in starts.iter().skip(k + 1) {
                    assert!(distance((s.x, s.y), (q.x, q.y)) >= 2.0, "seed {seed}");
                }
            }
            nearest = to_targets.iter().copied().fold(nearest, f64::min);
        }
        println!("{n} beacon targets: nearest {nearest} from the first start");
        // Every target far along the free space from the first start (the shortest of these is
        // about 6.9 units; over 1000 seeds, 5.7).
        assert!(
            nearest >= 5.0,
            "{n} targets: one only {nearest} from the first start"
        );
    }
}

#[test]
fn a_lab_that_draws_the_default_kind_is_the_default_lab() {
    let mixed = kinds(1..=3, 0.5);
    let mut same = 0;
    for seed in KIND_SEEDS.take(60) {
        let g = generate_with_info(seed, &mixed).expect("generate");
        if g.beacon_targets_drawn == 1 && g.home_radius.is_none() {
            let d = generated(seed);
            assert_eq!((&g.lab, &g.grid), (&d.lab, &d.grid), "seed {seed}");
            assert_ne!(g.notes(), d.notes());
            assert!(g.notes().starts_with(&d.notes()));
            same += 1;
        }
    }
    assert!(same >= 3, "{same}");
}

#[test]
fn a_mixed_set_notes_separate_the_kinds() {
    let dir = temp_dir("mixed");
    let config = LabGenConfig {
        home_radii: vec![2.5],
        ..kinds(1..=3, 0.5)
    };
    let index = write_set(&dir, 40, 17, &config).expect("write set");
    let cases = load_cases(&index, None).expect("load");
    assert_eq!(cases.len(), 40);
    for case in &cases {
        let notes = &case.notes;
        let value = |key: &str| notes.get(key).map(String::as_str);
        let beacons = case.lab.beacons.len();
        let home = case.lab.targets.len() > beacons;
        assert_eq!(
            value("targets"),
            Some(case.lab.targets.len().to_string().as_str())
        );
        assert_eq!(value("beacons"), Some(beacons.to_string().as_str()));
        assert_eq!(value("home"), Some(if home { "yes" } else { "no" }));
        assert_eq!(value("home_radius"), home.then_some("2.5"));
        // The keys a default set has come first, in their order.
        let keys: Vec<&str> = case.notes.keys().map(String::as_str).collect();
        assert!(keys.contains(&"radius") && keys.contains(&"starts"));
    }
    let text = std::fs::read_to_string(&index).expect("index");
    for line in text.lines().skip(1) {
        let notes = line.split('\t').nth(2).expect("notes");
        let tail = notes.split_once(" targets=").expect("kind keys").1;
        assert!(
            notes
                .split_once(" targets=")
                .expect("kind")
                .0
                .ends_with(&format!("starts={}", parse_notes(notes)["starts"]))
        );
        assert!(
            tail.contains(" beacons=") && tail.contains(" home="),
            "{line}"
        );
    }
    let groups = lab_groups(&cases, &["home".to_string(), "targets".to_string()]);
    let names: Vec<&str> = groups.iter().map(|(name, _)| name.as_str()).collect();
    println!("{names:?}");
    // 1–3 beacons, half the labs with a home: five or six kinds among 40 labs.
    assert!(names.len() >= 5, "{names:?}");
    assert!(names.contains(&"home=no targets=1") && names.contains(&"home=yes targets=4"));
    for (name, members) in &groups {
        let notes = parse_notes(name);
        for &m in members {
            let lab = &cases[m].lab;
            assert_eq!(notes["targets"], lab.targets.len().to_string());
            assert_eq!(
                notes["home"] == "yes",
                lab.targets.len() > lab.beacons.len()
            );
        }
    }
    assert_eq!(groups.iter().map(|(_, m)| m.len()).sum::<usize>(), 40);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn kind_options_out_of_range_are_errors_and_small_labs_fall_back() {
    for bad in [
        kinds(0..=0, 0.0),
        kinds(0..=2, 0.0),
        #[allow(clippy::reversed_empty_ranges)]
        kinds(3..=1, 0.0),
        kinds(1..=1, 1.5),
        kinds(1..=1, -0.1),
        LabGenConfig {
            home_radii: vec![],
            ..kinds(1..=1, 1.0)
        },
        LabGenConfig {
            home_radii: vec![2.0, 0.5],
            ..kinds(1..=1, 1.0)
        },
        LabGenConfig {
            home_radii: vec![f64::NAN],
            ..kinds(1..=1, 1.0)
        },
        LabGenConfig {
            home_radii: vec![5.0],
            ..kinds(1..=1, 1.0)
        },
    ] {
        assert!(
            matches!(generate(1, &bad), Err(LabGenError::InvalidConfig(_))),
            "{bad:?}"
        );
    }
    assert_eq!(parse_beacon_targets("2").expect("2"), 2..=2);
    assert_eq!(parse_beacon_targets("1..3").expect("1..3"), 1..=3);
    assert_eq!(parse_beacon_targets("2..=4").expect("2..=4"), 2..=4);
    for bad in ["0", "3..1", "0..2", "x", "", "1..", "-1", "2.5"] {
        assert!(
            matches!(
                parse_beacon_targets(bad),
                Err(LabGenError::InvalidConfig(_))
            ),
            "{bad:?}"
        );
    }
    // An 8 x 6 lab has no room for 4 beacon targets: fewer, never an error.
    let small = LabGenConfig {
        width: 8.0,
        height: 6.0,
        ..kinds(4..=4, 0.0)
    };
    let mut fewer = 0;
    for seed in SEEDS {
        let g = generate_with_info(seed, &small).expect("fewer targets");
        assert_eq!(g.beacon_targets_drawn, 4);
        assert!((1..=4).contains(&g.lab.beacons.len()));
        fewer += usize::from(g.lab.beacons.len() < 4);
        check_targets(&g);
    }
    assert!(fewer > 0);
    // A lab one row of cells high has no room for a home of radius 2: a typed error.
    let flat = LabGenConfig {
        width: 8.0,
        height: 3.5,
        ..kinds(1..=1, 1.0)
    };
    assert!(matches!(
        generate(1, &flat),
        Err(LabGenError::NoRoomForHome { radius: 2.0, .. })
    ));
    // One row of cells 4.5 high has room for a home of 2 but not 2.5: it gets 2; in a lab 8 wide
    // the beacon target then has no room beside it.
    let narrow = LabGenConfig {
        width: 8.0,
        height: 4.5,
        cell_size: 2.3..=3.0,
        ..kinds(1..=1, 1.0)
    };
    assert!(matches!(
        generate(1, &narrow),
        Err(LabGenError::NoRoomBesideHome {
            home_radius: 2.0,
            ..
        })
    ));
    let narrow = LabGenConfig {
        width: 16.0,
        ..narrow
    };
    for seed in SEEDS.take(20) {
        let g = generate_with_info(seed, &narrow).expect("home of 2");
        assert_eq!(g.home_radius, Some(2.0), "seed {seed}");
        check_targets(&g);
    }
}

#[test]
fn cli_kind_flags_give_the_library_sets() {
    let dir = temp_dir("cli-kinds");
    let run = |args: &[&str], out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_ciberrato"))
            .args(["labgen", "--count", "6", "--seed", "4"])
            .args(args)
            .arg("--out")
            .arg(out)
            .output()
            .expect("run ciberrato")
    };
    let cases: [(&[&str], LabGenConfig); 3] = [
        (
            &[
                "--targets",
                "2..3",
                "--home-area",
                "0.5",
                "--home-radius",
                "2.5",
            ],
            LabGenConfig {
                home_radii: vec![2.5],
                ..kinds(2..=3, 0.5)
            },
        ),
        (&["--home-area"], kinds(1..=1, 1.0)),
        (
            &["--targets", "3", "--home-radius", "2,2.5"],
            kinds(3..=3, 0.0),
        ),
    ];
    for (k, (args, config)) in cases.iter().enumerate() {
        let (got, expected) = (dir.join(format!("got-{k}")), dir.join(format!("want-{k}")));
        let output = run(args, &got);
        assert!(output.status.success(), "{args:?}: {output:?}");
        write_set(&expected, 6, 4, config).expect("write set");
        assert_eq!(dir_files(&got), dir_files(&expected), "{args:?}");
    }
    let every_home = load_cases(&dir.join("got-1").join("INDEX.tsv"), None).expect("load");
    assert!(
        every_home
            .iter()
            .all(|c| c.notes["home"] == "yes" && c.lab.targets.len() == 2)
    );
    for (args, message) in [
        (&["--targets", "0"][..], "beacon targets \"0\""),
        (&["--targets", "4..2"][..], "beacon targets \"4..2\""),
        (&["--targets", "many"][..], "expected N or A..B"),
        (&["--home-area", "1.5"][..], "home area probability 1.5"),
        (
            &["--home-area", "--home-radius", "0.2"][..],
            "home radii [0.2]",
        ),
    ] {
        let output = run(args, &dir.join("bad"));
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&output.stderr).contains(message),
            "{args:?}: {output:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// FNV-1a 64 of the bytes (a stable checksum with no extra dependency).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Checksums of the default configuration's output, taken from the generator before the lab
/// kinds existed: sets generated then must regenerate byte for byte.
#[test]
fn the_default_configuration_is_pinned_byte_for_byte() {
    let config = LabGenConfig::default();
    let pinned: [(u64, u64, u64); 5] = [
        (1, 0x8d4a_3b1f_571e_de5e, 0x6819_9f12_8a63_e118),
        (2, 0x47ac_1f38_654e_9d60, 0x615e_64ac_c8a5_19fc),
        (3, 0x6a7c_b937_74ce_61e4, 0x8b3b_d530_3c55_c0ac),
        (4, 0x1143_e622_6314_981e, 0x2367_8e87_3029_8ca4),
        (5, 0x34fb_d9d9_4717_09fc, 0xb142_e576_7284_8d12),
    ];
    for (seed, lab_sum, grid_sum) in pinned {
        let (lab, grid) = generate(seed, &config).expect("generate");
        let (l, g) = lab_bytes(&lab, &grid);
        assert_eq!((fnv1a(&l), fnv1a(&g)), (lab_sum, grid_sum), "seed {seed}");
    }
    let mut all = Vec::new();
    for seed in 0..1000u64 {
        let (lab, grid) = generate(seed, &config).expect("generate");
        let (l, g) = lab_bytes(&lab, &grid);
        all.extend(l);
        all.extend(g);
    }
    assert_eq!(fnv1a(&all), 0xcdaa_ec3b_aa14_ad44, "seeds 0..1000");
    let dir = temp_dir("pinned");
    write_set(&dir, 20, 42, &config).expect("write set");
    let index = std::fs::read(dir.join("INDEX.tsv")).expect("index");
    assert_eq!(fnv1a(&index), 0xfca6_a908_9f58_eda1, "INDEX.tsv");
    let mut set = Vec::new();
    for (name, bytes) in dir_files(&dir) {
        set.extend(name.into_bytes());
        set.extend(bytes);
    }
    assert_eq!(fnv1a(&set), 0xeec0_4e46_2328_9edc, "the set's files");
    let _ = std::fs::remove_dir_all(&dir);
}
