//! The ground-truth files of the course challenges, byte for byte as the reference simulator
//! wrote them (`tests/fixtures/challenges/rmi-2425/golden/` and `variants/`).

use std::path::Path;

use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::sim::course_map::course_map;
use ciberrato::sim::geometry::{Point, WorldGeometry};

use crate::support::fixtures::challenges_dir;

/// The file `course_map` writes for a lab and grid (start = grid position 1).
fn written(lab: &Path, grid: &Path, planning: bool) -> String {
    let lab = load_lab(lab).expect("lab");
    let grid = load_grid(grid).expect("grid");
    let start = grid.positions.first().expect("a start");
    let targets: Vec<Point> = lab.targets.iter().map(|t| Point::new(t.x, t.y)).collect();
    course_map(
        &WorldGeometry::from_lab(&lab),
        Point::new(start.x, start.y),
        &targets,
        planning,
    )
}

fn golden(name: &str) -> String {
    std::fs::read_to_string(challenges_dir().join(name)).expect("golden")
}

#[test]
fn the_course_labs_give_the_reference_files() {
    let dir = challenges_dir().join("rmi-2425");
    let cases = [
        ("C2", false, "golden/C2.mapping.out"),
        ("C2", true, "golden/C2-as-planning.planning.out"),
        ("C3", true, "golden/C3.planning.out"),
        ("C4", true, "golden/C4.planning.out"),
    ];
    for (lab, planning, file) in cases {
        let got = written(
            &dir.join(format!("{lab}-lab.xml")),
            &dir.join(format!("{lab}-grid.xml")),
            planning,
        );
        assert_eq!(got, golden(&format!("rmi-2425/{file}")), "{file}");
    }
}

#[test]
fn the_map_is_centred_on_the_start_wherever_it_is() {
    let dir = challenges_dir().join("variants");
    for (name, planning, out) in [
        ("C2-start-1-13", false, "mapping"),
        ("C2-start-13-7", false, "mapping"),
        ("C2-start-25-1", false, "mapping"),
        ("C4-start-13-1", true, "planning"),
        ("C4-start-27-13", true, "planning"),
    ] {
        let got = written(
            &dir.join(format!("{name}-lab.xml")),
            &dir.join(format!("{name}-grid.xml")),
            planning,
        );
        assert_eq!(got, golden(&format!("variants/{name}.{out}.out")), "{name}");
    }
}
