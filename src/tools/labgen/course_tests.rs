//! The course labs: deterministic, C1 always with the simulator's control loop, C3 targets on
//! distinct reachable cells, Row text that decodes to walls on even coordinates, and ground-truth
//! maps the simulator can draw for each.

use std::collections::BTreeSet;

use super::*;
use crate::protocol::files::decode_lab;
use crate::sim::course_map::course_map;
use crate::sim::geometry::{Point, WorldGeometry};
use crate::sim::scoring::control_loop;

const SEEDS: std::ops::Range<usize> = 0..40;
const KINDS: [CourseKind; 4] = [
    CourseKind::C1,
    CourseKind::C2,
    CourseKind::C3,
    CourseKind::C4,
];

fn labs(kind: CourseKind) -> Vec<CourseLab> {
    SEEDS
        .map(|k| generate_course(lab_seed(11, k), kind).expect("a course lab"))
        .collect()
}

fn start_point(lab: &CourseLab) -> Point {
    let p = lab.grid.positions.first().expect("one position");
    Point::new(p.x, p.y)
}

#[test]
fn a_seed_gives_the_same_bytes_and_seeds_differ() {
    for kind in KINDS {
        let a = generate_course(5, kind).expect("lab");
        let b = generate_course(5, kind).expect("lab");
        assert_eq!((&a.lab_text, &a.grid_text), (&b.lab_text, &b.grid_text));
        let c = generate_course(6, kind).expect("lab");
        assert_ne!(a.lab_text, c.lab_text, "{kind:?}");
    }
    let base = std::env::temp_dir().join(format!("ciberrato-course-{}", std::process::id()));
    let read = |dir: &std::path::Path| {
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .expect("dir")
            .map(|e| {
                let path = e.expect("entry").path();
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
                (
                    name.unwrap_or_default(),
                    std::fs::read(&path).expect("file"),
                )
            })
            .collect();
        files.sort();
        files
    };
    write_course_set(&base.join("a"), 3, 42, CourseKind::C3).expect("set a");
    write_course_set(&base.join("b"), 3, 42, CourseKind::C3).expect("set b");
    let (a, b) = (read(&base.join("a")), read(&base.join("b")));
    let _ = std::fs::remove_dir_all(&base);
    assert_eq!(a, b);
    let names: Vec<&str> = a.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "INDEX.tsv",
            "c3_000_grid.xml",
            "c3_000_lab.xml",
            "c3_001_grid.xml",
            "c3_001_lab.xml",
            "c3_002_grid.xml",
            "c3_002_lab.xml",
            "config.xml"
        ]
    );
    assert_eq!(a[7].1, CourseKind::C3.config().as_bytes());
    let index = String::from_utf8_lossy(&a[0].1).into_owned();
    let first = index.lines().nth(1).expect("a lab line");
    let lab = generate_course(lab_seed(42, 0), CourseKind::C3).expect("lab 0");
    assert_eq!(
        first,
        format!("c3_000_lab.xml\tc3_000_grid.xml\t{}", lab.notes())
    );
    assert!(lab.notes().starts_with("challenge=c3 targets="), "{first}");
}

#[test]
fn every_c1_lab_has_the_simulators_control_loop() {
    let labs = labs(CourseKind::C1);
    let mut lengths = BTreeSet::new();
    for lab in &labs {
        let decoded = decode_lab(&lab.lab_text).expect("decodes");
        let geometry = WorldGeometry::from_lab(&decoded);
        let cells = control_loop(&geometry, start_point(lab)).expect("a control loop");
        let start = (lab.start.0 as i64, lab.start.1 as i64);
        assert_eq!(cells.first(), Some(&(start.0 + 1, start.1)));
        assert_eq!(cells.last(), Some(&start));
        assert_eq!(lab.loop_cells, Some(cells.len()));
        assert!(lab.notes().contains(&format!(" loop={} ", cells.len())));
        assert!(cells.len() <= lab.reachable);
        lengths.insert(cells.len());
    }
    assert!(lengths.len() >= 10, "loop lengths {lengths:?}");
    assert!(lengths.iter().any(|&l| l >= 50), "loop lengths {lengths:?}");
    assert!(lengths.iter().any(|&l| l <= 36), "loop lengths {lengths:?}");
}

#[test]
fn c3_targets_are_one_to_five_on_distinct_reachable_cells() {
    let mut counts = BTreeSet::new();
    for lab in labs(CourseKind::C3) {
        let extra = lab.targets.len() - 1;
        assert!(COURSE_EXTRA_TARGETS.contains(&extra), "{extra} targets");
        counts.insert(extra);
        assert_eq!(lab.targets[0].cell, lab.start);
        let cells: BTreeSet<_> = lab.targets.iter().map(|t| t.cell).collect();
        assert_eq!(cells.len(), lab.targets.len(), "two targets on one cell");
        assert_eq!(lab.lab.targets.len(), lab.targets.len());
        assert_eq!(lab.lab.beacons.len(), lab.targets.len());
        for (k, target) in lab.targets.iter().enumerate() {
            let (x, y) = target.centre();
            let (decoded, beacon) = (&lab.lab.targets[k], &lab.lab.beacons[k]);
            assert_eq!((decoded.x, decoded.y, decoded.radius), (x, y, 1.0));
            assert_eq!((beacon.x, beacon.y), (x, y));
            assert!((2.0..=5.0).contains(&beacon.height));
        }
        // Reachable as the simulator sees it: planning.out holds digit k at target k's cell.
        let map = planning_map(&lab);
        let lines: Vec<&str> = map.lines().collect();
        for (k, target) in lab.targets.iter().enumerate() {
            let dx = target.cell.0 as i64 - lab.start.0 as i64;
            let dy = target.cell.1 as i64 - lab.start.1 as i64;
            let line = lines[(13 - 2 * dy) as usize];
            let mark = line.chars().nth((27 + 2 * dx) as usize);
            assert_eq!(mark, char::from_digit(k as u32, 10), "target {k}");
        }
    }
    assert_eq!(counts, (1..=5).collect(), "every count is drawn");
}

fn planning_map(lab: &CourseLab) -> String {
    let targets: Vec<Point> = lab
        .lab
        .targets
        .iter()
        .map(|t| Point::new(t.x, t.y))
        .collect();
    let geometry = WorldGeometry::from_lab(&lab.lab);
    course_map(&geometry, start_point(lab), &targets, true)
}

/// The bounding box of a wall (x0, y0, x1, y1).
fn bounds(wall: &crate::protocol::Wall) -> (f64, f64, f64, f64) {
    wall.corners.iter().fold(
        (f64::MAX, f64::MAX, f64::MIN, f64::MIN),
        |(x0, y0, x1, y1), &(x, y)| (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
    )
}

fn even(v: f64) -> bool {
    (v / 2.0 - (v / 2.0).round()).abs() < 1e-9
}

#[test]
fn the_row_text_decodes_to_walls_on_even_coordinates() {
    for kind in KINDS {
        for lab in labs(kind) {
            let decoded = decode_lab(&lab.lab_text).expect("decodes");
            assert_eq!((decoded.width, decoded.height), (28.0, 14.0));
            let rows: Vec<&str> = lab
                .lab_text
                .lines()
                .filter(|l| l.contains("<Row"))
                .collect();
            assert_eq!(rows.len(), 13);
            let (mut bars, mut run_cells) = (0, 0.0);
            for wall in &decoded.walls {
                assert_eq!(wall.height, 4.0);
                let (x0, y0, x1, y1) = bounds(wall);
                let thin = |a: f64, b: f64| (b - a - 0.2).abs() < 1e-9 && even((a + b) / 2.0);
                if thin(x0, x1) && even(y0) && even(y1) && y1 - y0 == 2.0 {
                    bars += 1;
                } else if thin(y0, y1) && even(x0) && even(x1) && x1 > x0 {
                    run_cells += (x1 - x0) / 2.0;
                } else {
                    panic!("wall off the grid: {:?}", wall.corners);
                }
                assert!(x0 >= 0.0 && x1 <= 28.0 && y0 >= 0.0 && y1 <= 14.0);
            }
            let count = |c: char| rows.iter().map(|r| r.matches(c).count()).sum::<usize>();
            assert_eq!(bars, count('|'));
            assert_eq!(run_cells, count('-') as f64 / 2.0);
            assert_eq!(count('+'), 6 * 13);
            for row in &rows {
                let pattern = row.split('"').nth(3).expect("a pattern");
                assert_eq!(pattern.chars().count(), 41, "{row}");
            }
        }
    }
}

#[test]
fn the_simulator_draws_the_ground_truth_of_every_lab() {
    for kind in KINDS {
        for lab in labs(kind) {
            let planning = matches!(kind, CourseKind::C3 | CourseKind::C4);
            let targets: Vec<Point> = lab
                .lab
                .targets
                .iter()
                .map(|t| Point::new(t.x, t.y))
                .collect();
            let geometry = WorldGeometry::from_lab(&lab.lab);
            let text = course_map(&geometry, start_point(&lab), &targets, planning);
            let lines: Vec<&str> = text.lines().collect();
            let map = &lines[..27];
            assert!(map.iter().all(|l| l.chars().count() == 55), "{text}");
            let start = map[13].chars().nth(27);
            assert_eq!(start, Some(if planning { '0' } else { 'I' }));
            let marked = map
                .iter()
                .enumerate()
                .filter(|(l, _)| l % 2 == 1)
                .flat_map(|(_, l)| l.chars().skip(1).step_by(2))
                .filter(|c| *c != ' ')
                .count();
            assert_eq!(marked, lab.reachable, "{kind:?} {}", lab.notes());
            if kind == CourseKind::C2 {
                assert_eq!(lab.reachable, 98);
                assert!(!lab.notes().contains("cells="));
            }
            if planning {
                let tour: Vec<usize> = lines[27]
                    .split_whitespace()
                    .map(|t| t.parse().expect("a target"))
                    .collect();
                assert_eq!(tour.len(), lab.targets.len() + 1);
                assert_eq!((tour[0], tour[tour.len() - 1]), (0, 0));
                let length: f64 = lines[28].parse().expect("the tour's length");
                assert!(length >= 4.0);
            } else {
                assert_eq!(lines.len(), 27);
            }
        }
    }
}
