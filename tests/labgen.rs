//! `ciberrato labgen`: generated labs are deterministic, well formed (walls inside the lab, starts
//! and target clear of every wall polygon), solvable for the robot's disc (checked geometrically
//! on a fine grid, not from the maze's bookkeeping), round-trip through the lab files, and usable
//! by `eval` in-process and from the command line.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::Command;

use ciberrato::agent::default_behaviours;
use ciberrato::protocol::files::{decode_grid, decode_lab, encode_grid, encode_lab};
use ciberrato::protocol::{Grid, Lab, Wall};
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::tools::eval::{EvalConfig, Outcome, eval_parameters, load_cases, run_eval};
use ciberrato::tools::labgen::{
    BEACON_HEIGHT, GeneratedLab, HIGH_WALL_HEIGHT, LOW_WALL_HEIGHT, LabGenConfig, LabGenError,
    file_names, generate, generate_with_info, lab_seed, write_set,
};
use ciberrato::tools::lower_bound::ROBOT_RADIUS;

const SEEDS: std::ops::Range<u64> = 0..50;
const MARGIN: f64 = 0.05;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ciberrato-labgen-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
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
        let point = |k: usize| Point::new((k % nx) as f64 * STEP, (k / nx) as f64 * STEP);
        let mut free: Vec<bool> = (0..nx * ny)
            .map(|k| g.walls[0].distance_to(point(k)) >= ROBOT_RADIUS)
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

    /// 4-connected lattice steps from the goal region, the free lattice points whose disc lies
    /// fully inside the target (None: unreachable).
    fn steps_from_goal(&self, lab: &Lab) -> Vec<Option<u32>> {
        let target = lab.targets[0];
        let mut seen: Vec<Option<u32>> = vec![None; self.free.len()];
        let mut queue = VecDeque::new();
        for (k, (seen_k, &free_k)) in seen.iter_mut().zip(&self.free).enumerate() {
            let p = ((k % self.nx) as f64 * STEP, (k / self.nx) as f64 * STEP);
            if free_k && (p.0 - target.x).hypot(p.1 - target.y) <= target.radius - ROBOT_RADIUS {
                *seen_k = Some(0);
                queue.push_back(k);
            }
        }
        assert!(!queue.is_empty(), "{}: no free goal position", lab.name);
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
        let steps = lattice.steps_from_goal(&g.lab);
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
    let steps = lattice.steps_from_goal(&lab);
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

fn read_dir_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| {
            let path = e.expect("entry").path();
            let name = path
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned();
            (name, std::fs::read(&path).expect("read"))
        })
        .collect();
    files.sort();
    files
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
    let (fa, fb) = (read_dir_files(&a), read_dir_files(&b));
    assert_eq!(fa.len(), 7);
    assert_eq!(fa, fb);
    let c = temp_dir("same-c");
    write_set(&c, 3, 6, &config).expect("c");
    let fc = read_dir_files(&c);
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
    let files = read_dir_files(&dir);
    assert_eq!(files, read_dir_files(&expected));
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
    for (name, bytes) in read_dir_files(&dir) {
        set.extend(name.into_bytes());
        set.extend(bytes);
    }
    assert_eq!(fnv1a(&set), 0xeec0_4e46_2328_9edc, "the set's files");
    let _ = std::fs::remove_dir_all(&dir);
}
