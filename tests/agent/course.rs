//! The course challenges closed-loop on the embedded simulator, judged as the course judges
//! them: C2's map file against `mapping.out`, C3's path file against `planning.out`, C1's
//! control score against the top-speed bound; on the shipped 2024/25 labs and on generated ones.

use ciberrato::agent::Challenge;
use ciberrato::protocol::files::{apply_parameters, load_grid, load_lab, load_parameters};
use ciberrato::protocol::{Grid, Lab, Parameters};
use ciberrato::tools::challenge::{ChallengeRun, run_challenge};
use ciberrato::tools::labgen::{CourseKind, generate_course};

use crate::support::fixtures::challenges_dir;

fn shipped(k: u32) -> (Lab, Grid, Parameters) {
    let dir = challenges_dir().join("rmi-2425");
    let lab = load_lab(&dir.join(format!("C{k}-lab.xml"))).expect("lab");
    let grid = load_grid(&dir.join(format!("C{k}-grid.xml"))).expect("grid");
    let mut params = Parameters::default();
    load_parameters(&dir.join(format!("C{k}-config.xml")), &mut params).expect("config");
    (lab, grid, params)
}

fn generated(kind: CourseKind, seed: u64) -> (Lab, Grid, Parameters) {
    let course = generate_course(seed, kind).expect("a course lab");
    let mut params = Parameters::default();
    apply_parameters(kind.config(), &mut params).expect("config");
    (course.lab, course.grid, params)
}

fn play(world: &(Lab, Grid, Parameters), challenge: Challenge, seed: u64) -> ChallengeRun {
    run_challenge(&world.0, &world.1, &world.2, challenge, seed).expect("a judged run")
}

#[test]
fn c2_maps_the_shipped_lab_perfectly_and_ends() {
    let run = play(&shipped(2), Challenge::C2, 1);
    let map = run.map.as_ref().expect("a judged map");
    assert_eq!(
        map.score, map.perfect,
        "wrong {:?} missing {:?}",
        map.wrong, map.missing
    );
    assert_eq!(map.perfect, 3110.0);
    assert!(run.finished && run.cycles_used < 3000, "{run:?}");
}

#[test]
fn c2_maps_a_generated_lab_perfectly() {
    let run = play(&generated(CourseKind::C2, 7), Challenge::C2, 3);
    let map = run.map.as_ref().expect("a judged map");
    assert_eq!(
        map.score, map.perfect,
        "wrong {:?} missing {:?}",
        map.wrong, map.missing
    );
    assert!(run.finished);
}

#[test]
fn c3_writes_the_optimal_tour_of_the_shipped_lab() {
    let run = play(&shipped(3), Challenge::C3, 1);
    let path = run.path.as_ref().expect("a judged path");
    assert_eq!(path.score, 1.0, "{path:?}");
    assert_eq!(path.length, 80.0);
    assert!(run.finished);
    let text = &run
        .files
        .iter()
        .find(|f| f.extension == "path")
        .expect("path")
        .text;
    assert!(text.starts_with("0 0\n") && text.ends_with("0 0\n"));
}

#[test]
fn c3_writes_the_optimal_tour_of_a_generated_lab() {
    let run = play(&generated(CourseKind::C3, 11), Challenge::C3, 2);
    let path = run.path.as_ref().expect("a judged path");
    assert_eq!(path.score, 1.0, "{path:?}");
}

#[test]
fn c1_laps_the_shipped_loop_without_collisions() {
    let run = play(&shipped(1), Challenge::C1, 1);
    assert_eq!(run.collisions, 0);
    assert!(!run.finished, "a C1 robot never ends");
    // 52 loop cells at 10 points: more than five laps in 5000 cycles, 80 % of the bound.
    assert!(run.score >= 5 * 520, "score {}", run.score);
    assert!(run.share() >= 0.8, "share {}", run.share());
    assert_eq!(run.loop_cells, Some(52));
    assert!(run.laps.is_some_and(|laps| laps > 5.0), "{:?}", run.laps);
}

#[test]
fn c1_laps_a_generated_loop() {
    let run = play(&generated(CourseKind::C1, 5), Challenge::C1, 4);
    assert_eq!(run.collisions, 0);
    assert!(run.share() > 0.65, "share {}", run.share());
}

#[test]
fn c2_without_gps_maps_the_shipped_lab_with_the_walls_holding_the_pose() {
    // The C4 config: GPS off, compass noise 2, IR noise 0.1.
    let (lab, grid, _) = shipped(2);
    let (_, _, params) = shipped(4);
    assert!(!params.gps);
    let run = play(&(lab, grid, params), Challenge::C2, 1);
    let map = run.map.as_ref().expect("a judged map");
    assert_eq!(
        map.score, map.perfect,
        "wrong {:?} missing {:?}",
        map.wrong, map.missing
    );
    assert_eq!(run.collisions, 0);
}

#[test]
fn c4_maps_plans_and_comes_home_without_gps_on_a_generated_lab() {
    let run = play(&generated(CourseKind::C4, 3), Challenge::C4, 1);
    let map = run.map.as_ref().expect("a judged map");
    let path = run.path.as_ref().expect("a judged path");
    assert_eq!(
        map.score, map.perfect,
        "wrong {:?} missing {:?}",
        map.wrong, map.missing
    );
    assert_eq!(path.score, 1.0, "{path:?}");
    assert!(run.finished && run.home_distance <= 0.5, "{run:?}");
    // The simulator knows the true pose: the estimate stayed within 0.3 in 99 % of the cycles.
    let error = run
        .estimate_error
        .expect("course agents give their estimate");
    assert!(error.p99 <= 0.3 && error.p50 <= error.p99, "{error:?}");
    let map_file = &run
        .files
        .iter()
        .find(|f| f.extension == "map")
        .expect("map")
        .text;
    assert_eq!(
        map_file.lines().nth(13).and_then(|l| l.chars().nth(27)),
        Some('0')
    );
}

#[test]
fn c4_on_the_shipped_lab_with_the_beacon_sensor_off_finds_every_target() {
    // Some years switch the beacon sensor off: the targets show only on the ground.
    let (lab, grid, mut params) = shipped(4);
    params.beacon_sensor = false;
    let run = play(&(lab, grid, params), Challenge::C4, 3);
    let map = run.map.as_ref().expect("a judged map");
    let path = run.path.as_ref().expect("a judged path");
    assert_eq!(
        map.score, map.perfect,
        "wrong {:?} missing {:?}",
        map.wrong, map.missing
    );
    assert_eq!(path.score, 1.0, "{path:?}");
    assert!(run.finished && run.home_distance <= 0.5, "{run:?}");
    assert_eq!(run.collisions, 0);
}
