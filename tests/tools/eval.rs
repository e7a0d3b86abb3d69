//! `ciberrato eval`: the lower bound on hand-made labs with known answers, the statistics, the
//! lab loading, the index notes and the groups they sum up into, and the reproducibility of the
//! whole report for the same seeds.

use std::path::{Path, PathBuf};
use std::process::Command;

use ciberrato::agent::default_behaviours;
use ciberrato::protocol::files::{encode_grid, encode_lab};
use ciberrato::protocol::{Grid, GridPosition, Lab, Target, Wall};
use ciberrato::sim::TrajectoryPoint;
use ciberrato::sim::geometry::Point;
use ciberrato::tools::eval::{
    EvalConfig, EvalError, Figures, LabCase, Notes, Outcome, RobotRun, barely_moved,
    eval_parameters, lab_groups, load_cases, median, parse_notes, percentile, run_eval, run_seed,
    summarise, versus_lone,
};
use ciberrato::tools::lower_bound::{LowerBound, TOP_SPEED};

use crate::support::fixtures::fixtures_dir;
use crate::support::scratch::temp_dir;

fn lab(walls: Vec<Wall>, target: Target) -> Lab {
    Lab {
        name: "hand".into(),
        width: 20.0,
        height: 10.0,
        beacons: vec![],
        targets: vec![target],
        walls,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn open_field_bound_is_the_straight_distance_to_the_goal_disc() {
    // Target radius 1.5: the disc is fully inside once its centre is within 1.0 of (15, 5).
    let search = LowerBound::new(&lab(
        vec![],
        Target {
            x: 15.0,
            y: 5.0,
            radius: 1.5,
        },
    ));
    let d = search.distance_from(Point::new(3.0, 5.0));
    assert!(d.is_some_and(|d| close(d, 11.0)), "{d:?}");
    // A diagonal: from (11, 2) the centre is 5 away (3-4-5), the goal disc 4.
    let d = search.distance_from(Point::new(11.0, 2.0));
    assert!(d.is_some_and(|d| close(d, 4.0)), "{d:?}");
    let c = search.cycles_from(Point::new(3.0, 5.0));
    assert!(c.is_some_and(|c| close(c, 11.0 / TOP_SPEED)), "{c:?}");
    assert!(close(11.0 / TOP_SPEED, 73.333_333_333));
}

#[test]
fn start_inside_the_goal_region_is_zero() {
    let search = LowerBound::new(&lab(
        vec![],
        Target {
            x: 15.0,
            y: 5.0,
            radius: 1.5,
        },
    ));
    assert_eq!(search.distance_from(Point::new(15.5, 5.5)), Some(0.0));
}

/// A thin wall x ∈ [9.9, 10.1], y ∈ [0, 6] between (8, 2) and a point target at (12, 2): the disc
/// goes over the top, along a tangent to the radius-0.5 circle round corner (9.9, 6), an arc up to
/// (9.9, 6.5), 0.2 straight to (10.1, 6.5), and the mirror image down.
#[test]
fn a_wall_in_the_way_gives_the_hand_computed_detour() {
    let search = LowerBound::new(&lab(
        vec![Wall {
            height: 2.0,
            corners: vec![(9.9, 0.0), (10.1, 0.0), (10.1, 6.0), (9.9, 6.0)],
        }],
        // Radius 0.5: the goal region is the single point (12, 2).
        Target {
            x: 12.0,
            y: 2.0,
            radius: 0.5,
        },
    ));
    // Corner A = (9.9, 6), start S = (8, 2): |SA| = √(1.9² + 4²).
    let sa = (1.9f64 * 1.9 + 16.0).sqrt();
    let tangent = (sa * sa - 0.25).sqrt();
    // Angle of S seen from A, in (π, 3π/2); the upper-left tangent point is acos(0.5/|SA|) short
    // of it, and the arc runs from there back to straight up (π/2).
    let phi = (-4.0f64).atan2(-1.9) + std::f64::consts::TAU;
    let touch = phi - (0.5 / sa).acos();
    let arc = 0.5 * (touch - std::f64::consts::FRAC_PI_2);
    let expected = 2.0 * (tangent + arc) + 0.2;
    assert!((expected - 10.2405).abs() < 1e-4, "hand value {expected}");
    let d = search.distance_from(Point::new(8.0, 2.0));
    assert!(d.is_some_and(|d| close(d, expected)), "{d:?} vs {expected}");
}

#[test]
fn a_wall_across_the_lab_makes_the_target_unreachable() {
    let search = LowerBound::new(&lab(
        vec![Wall {
            height: 1.0,
            corners: vec![(9.5, 0.0), (10.5, 0.0), (10.5, 10.0), (9.5, 10.0)],
        }],
        Target {
            x: 15.0,
            y: 5.0,
            radius: 1.0,
        },
    ));
    assert_eq!(search.distance_from(Point::new(3.0, 5.0)), None);
}

#[test]
fn a_gap_narrower_than_the_robot_is_closed_and_a_wide_one_is_open() {
    // A wall across x ∈ [9.5, 10.5] with a gap y ∈ [4, 4.9] (0.9 < 1.0 wide): closed.
    let with_gap = |top_of_lower: f64| {
        LowerBound::new(&lab(
            vec![
                Wall {
                    height: 1.0,
                    corners: vec![(9.5, 0.0), (10.5, 0.0), (10.5, 4.0), (9.5, 4.0)],
                },
                Wall {
                    height: 1.0,
                    corners: vec![
                        (9.5, top_of_lower),
                        (10.5, top_of_lower),
                        (10.5, 10.0),
                        (9.5, 10.0),
                    ],
                },
            ],
            Target {
                x: 15.0,
                y: 4.6,
                radius: 1.0,
            },
        ))
    };
    assert_eq!(with_gap(4.9).distance_from(Point::new(3.0, 4.6)), None);
    // Gap y ∈ [4, 5.2]: the centre line y = 4.6 has 0.6 clearance, so the path is straight.
    let d = with_gap(5.2).distance_from(Point::new(3.0, 4.6));
    assert!(d.is_some_and(|d| close(d, 11.5)), "{d:?}");
}

#[test]
fn median_and_p90_are_exact() {
    assert_eq!(median(&[]), None);
    assert_eq!(median(&[3.0]), Some(3.0));
    assert_eq!(median(&[1.0, 2.0, 10.0, 20.0]), Some(6.0));
    let ten: Vec<f64> = (1..=10).map(f64::from).collect();
    assert_eq!(percentile(&ten, 90.0), Some(9.0));
    assert_eq!(percentile(&[5.0, 7.0], 90.0), Some(7.0));
    assert_eq!(percentile(&[], 90.0), None);
}

fn robot_run(outcome: Outcome, reached: Option<u32>, collisions: u32, lb: f64) -> RobotRun {
    RobotRun {
        pos: 1,
        outcome,
        reached_cycle: reached,
        visited_mask: if reached.is_some() { "1" } else { "0" }.into(),
        returned: reached == Some(300),
        home_distance: 0.1,
        mission_complete: reached == Some(300),
        collisions,
        score: if reached.is_some() { 0 } else { 200 },
        lower_bound_cycles: Some(lb),
        ratio: reached.map(|c| f64::from(c) / lb),
    }
}

#[test]
fn summary_counts_failures_by_cause() {
    let runs = [
        robot_run(Outcome::Reached, Some(300), 2, 100.0),
        robot_run(Outcome::Reached, Some(500), 0, 100.0),
        robot_run(Outcome::Stuck, None, 5, 200.0),
        robot_run(Outcome::Timeout, None, 1, 100.0),
        robot_run(Outcome::Refused, None, 0, 100.0),
    ];
    let s = summarise("x", runs.iter());
    assert_eq!(s.runs, 4, "a refused robot is no robot-run");
    assert_eq!(s.failures.refused, 1);
    assert_eq!(s.reached, 2);
    assert_eq!(s.reached_pct, 50.0);
    assert_eq!((s.mission_complete, s.mission_complete_pct), (1, 25.0));
    assert_eq!(s.mean_score, 100.0);
    assert_eq!(s.median_cycles, Some(400.0));
    assert_eq!(s.p90_cycles, Some(500.0));
    assert_eq!(s.collisions_per_run, 2.0);
    assert_eq!((s.failures.timeout, s.failures.stuck), (1, 1));
    assert_eq!((s.failures.refused, s.failures.error), (1, 0));
    assert_eq!(s.lower_bound_cycles, Some(100.0));
    assert_eq!(s.ratio, Some(4.0));
}

fn track(f: impl Fn(u32) -> (f64, f64), cycles: u32) -> Vec<TrajectoryPoint> {
    (1..=cycles)
        .map(|time| {
            let (x, y) = f(time);
            TrajectoryPoint {
                time,
                x,
                y,
                collision: false,
            }
        })
        .collect()
}

#[test]
fn stuck_means_barely_moved_over_the_last_window() {
    // Moving 0.1 per cycle for 300 cycles, then wobbling within 0.2 for 400 cycles.
    let stuck = track(
        |t| {
            if t <= 300 {
                (f64::from(t) * 0.1, 0.0)
            } else {
                (30.0 + 0.2 * f64::from(t % 2), 0.0)
            }
        },
        700,
    );
    assert!(barely_moved(&stuck));
    let moving = track(|t| (f64::from(t) * 0.01, 0.0), 700);
    assert!(!barely_moved(&moving));
    // Too short to judge.
    assert!(!barely_moved(&track(|_| (1.0, 1.0), 100)));
}

#[test]
fn run_seeds_depend_on_every_coordinate() {
    let base = run_seed(1, 7, 0, 1, 0);
    assert_eq!(base, run_seed(1, 7, 0, 1, 0));
    for other in [
        run_seed(2, 7, 0, 1, 0),
        run_seed(1, 8, 0, 1, 0),
        run_seed(1, 7, 1, 1, 0),
        run_seed(1, 7, 0, 2, 0),
        run_seed(1, 7, 0, 1, 1),
    ] {
        assert_ne!(base, other);
    }
}

#[test]
fn the_index_and_a_directory_load_the_competition_labs() {
    let labs = fixtures_dir().join("labs");
    let all = load_cases(&labs.join("INDEX.tsv"), None).expect("index");
    assert_eq!(all.len(), 23);
    assert_eq!(all[0].name, "CiberRato2001/Ciber2001Final.xml");
    let final2005 = all
        .iter()
        .find(|c| c.name == "CiberRato2005/Ciber2005_FinalLab.xml")
        .expect("2005 final");
    assert_eq!(final2005.grid.positions.len(), 3);
    assert_eq!(final2005.grid.positions[0].x, 2.0);
    // A directory without an index: the labs, each with its sibling grid.
    let dir = load_cases(&labs.join("CiberRato2005"), None).expect("dir");
    let names: Vec<&str> = dir.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Ciber2005_FinalLab.xml",
            "Ciber2005_Manga1Lab.xml",
            "Ciber2005_Manga2Lab.xml",
            "Ciber2005_Manga3Lab.xml"
        ]
    );
    assert_eq!(dir[0].grid, final2005.grid);
    // One lab file, with its sibling grid.
    let single = load_cases(&labs.join("CiberRato2005/Ciber2005_FinalLab.xml"), None).expect("one");
    assert_eq!(single.len(), 1);
    assert_eq!(single[0].grid, final2005.grid);
    // A missing file or a grid given as a lab is an error, not a panic.
    assert!(matches!(
        load_cases(&labs.join("nope.xml"), None),
        Err(EvalError::File(_))
    ));
    assert!(matches!(
        load_cases(&labs.join("CiberRato2005/Ciber2005_FinalGrid.xml"), None),
        Err(EvalError::File(_))
    ));
}

fn tiny_lab() -> Lab {
    Lab {
        name: "tiny".into(),
        width: 10.0,
        height: 6.0,
        beacons: vec![ciberrato::protocol::Beacon {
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
            height: 1.0,
            corners: vec![(4.5, 2.0), (5.0, 2.0), (5.0, 4.0), (4.5, 4.0)],
        }],
    }
}

/// The tiny lab's first `starts` (1..=3) start positions, left of its wall.
fn tiny_grid(starts: usize) -> Grid {
    let all = [(3.0, 0.0), (1.0, 30.0), (5.0, -30.0)];
    Grid {
        positions: all
            .iter()
            .take(starts)
            .map(|&(y, dir_deg)| GridPosition { x: 1.5, y, dir_deg })
            .collect(),
    }
}

fn tiny_config(jobs: usize, base_seed: u64) -> EvalConfig {
    EvalConfig {
        labs: vec![LabCase {
            name: "tiny.xml".into(),
            lab: tiny_lab(),
            grid: tiny_grid(2),
            notes: Notes::new(),
        }],
        params: eval_parameters(None, Some(900)).expect("params"),
        seeds: 2,
        robots: 1,
        behaviours: default_behaviours(),
        base_seed,
        jobs,
        svg_dir: None,
        group_by: Vec::new(),
        shard: None,
    }
}

#[test]
fn the_same_seeds_give_the_same_json_whatever_the_threads() {
    let one = run_eval(&tiny_config(1, 5), &|_, _| {}).expect("eval");
    let two = run_eval(&tiny_config(2, 5), &|_, _| {}).expect("eval");
    assert_eq!(one.to_json(), two.to_json());
    assert_eq!(one.runs.len(), 4);
    assert_eq!(one.total.runs, 4);
    let positions: Vec<(u32, u32)> = one
        .runs
        .iter()
        .map(|r| (r.robots[0].pos, r.seed_index))
        .collect();
    assert_eq!(positions, [(1, 0), (1, 1), (2, 0), (2, 1)]);
    // The wall hides the goal disc from start 1: longer than the straight 6 units (40 cycles),
    // shorter than going round with a unit to spare on each side.
    let lb = one.runs[0].robots[0].lower_bound_cycles.expect("bound");
    assert!(lb > 40.0 && lb < 60.0, "{lb}");
    // Another base seed changes the seeds of every run.
    let other = run_eval(&tiny_config(1, 6), &|_, _| {}).expect("eval");
    assert_ne!(one.runs[0].agent_seed, other.runs[0].agent_seed);
    assert_ne!(one.runs[0].sim_seed, other.runs[0].sim_seed);
    let json: serde_json::Value = serde_json::from_str(&one.to_json()).expect("json");
    assert_eq!(json["total"]["runs"], 4);
    assert_eq!(json["config"]["sim_time"], 900);
    assert_eq!(json["config"]["beacon_sensor"], true);
    assert!(
        one.table()
            .lines()
            .last()
            .is_some_and(|l| l.starts_with("total"))
    );
}

#[test]
fn without_group_keys_there_are_no_groups() {
    let report = run_eval(&tiny_config(1, 5), &|_, _| {}).expect("eval");
    assert!(report.groups.is_empty());
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).expect("json");
    assert_eq!(json["groups"], serde_json::json!([]));
    assert_eq!(json["config"]["group_by"], serde_json::json!([]));
    // Header, the lab, one separator, the total.
    let table = report.table();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 4, "{table}");
    assert!(lines[1].starts_with("tiny.xml"));
    assert!(lines[2].chars().all(|c| c == '-'));
    // Keys that are only blanks are no keys.
    let blank = vec![String::new(), "  ".into()];
    assert!(lab_groups(&tiny_config(1, 5).labs, &blank).is_empty());
}

#[test]
fn notes_keep_the_key_value_tokens_and_ignore_the_rest() {
    let notes =
        parse_notes("28x14 seed=679 cells=9x4 cell=2.9 wall=0.25 high=no radius=1.5 starts=5");
    let pairs: Vec<(&str, &str)> = notes
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    assert_eq!(
        pairs,
        [
            ("cell", "2.9"),
            ("cells", "9x4"),
            ("high", "no"),
            ("radius", "1.5"),
            ("seed", "679"),
            ("starts", "5"),
            ("wall", "0.25"),
        ]
    );
    // Junk: bare words, a lone `=`, an empty key, runs of blanks; the value runs to the end of
    // the token (a second `=` included), may be empty, and the last of a repeated key wins.
    let junk = parse_notes("  junk = =x \t a=b=c  empty=  k=1 k=2 über=ü ");
    let pairs: Vec<(&str, &str)> = junk.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    assert_eq!(
        pairs,
        [("a", "b=c"), ("empty", ""), ("k", "2"), ("über", "ü")]
    );
    assert!(parse_notes("").is_empty());
    assert!(parse_notes("17.5x17.5").is_empty());
}

/// Five copies of the tiny lab with 3, 1, 2, 1 and 2 starts, and an index whose notes are
/// labgen-like, junk-laden, missing, blank and CRLF-terminated.
fn write_noted_labs(tag: &str) -> PathBuf {
    let dir = temp_dir(&format!("eval-{tag}"));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut lab_bytes = Vec::new();
    encode_lab(&tiny_lab(), &mut lab_bytes);
    for name in ["a", "b", "c", "d", "e"] {
        std::fs::write(dir.join(format!("{name}_lab.xml")), &lab_bytes).expect("lab");
    }
    for starts in 1..=3 {
        let mut grid_bytes = Vec::new();
        encode_grid(&tiny_grid(starts), &mut grid_bytes);
        std::fs::write(dir.join(format!("grid{starts}.xml")), grid_bytes).expect("grid");
    }
    let index = "# lab\tgrid\tnotes\n\
                 a_lab.xml\tgrid3.xml\t10x6 seed=1 high=yes radius=10 junk = =x\n\
                 b_lab.xml\tgrid1.xml\t high=no  radius=1.5 \textra column\n\
                 \n\
                 c_lab.xml\tgrid2.xml\n\
                 d_lab.xml\tgrid1.xml\thigh=yes radius=2\n\
                 e_lab.xml\tgrid2.xml\thigh=yes\r\n";
    std::fs::write(dir.join("INDEX.tsv"), index).expect("index");
    dir
}

fn notes_of(case: &LabCase) -> Vec<(&str, &str)> {
    case.notes
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect()
}

#[test]
fn an_index_with_odd_notes_loads_and_labs_without_an_index_have_none() {
    let dir = write_noted_labs("notes");
    let cases = load_cases(&dir.join("INDEX.tsv"), None).expect("index");
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "a_lab.xml",
            "b_lab.xml",
            "c_lab.xml",
            "d_lab.xml",
            "e_lab.xml"
        ]
    );
    let starts: Vec<usize> = cases.iter().map(|c| c.grid.positions.len()).collect();
    assert_eq!(starts, [3, 1, 2, 1, 2]);
    assert_eq!(
        notes_of(&cases[0]),
        [("high", "yes"), ("radius", "10"), ("seed", "1")]
    );
    // Only the third column is notes.
    assert_eq!(notes_of(&cases[1]), [("high", "no"), ("radius", "1.5")]);
    assert!(cases[2].notes.is_empty());
    assert_eq!(notes_of(&cases[3]), [("high", "yes"), ("radius", "2")]);
    assert_eq!(notes_of(&cases[4]), [("high", "yes")]);
    // The directory finds the same index; a lab file alone has no notes.
    let again = load_cases(&dir, None).expect("dir");
    assert_eq!(again.len(), 5);
    assert_eq!(notes_of(&again[0]), notes_of(&cases[0]));
    let single = load_cases(&dir.join("a_lab.xml"), Some(&dir.join("grid3.xml"))).expect("one");
    assert!(single[0].notes.is_empty());
    // A line with a lab but no grid is still a typed error, with its line number.
    std::fs::write(
        dir.join("bad.tsv"),
        "a_lab.xml\tgrid1.xml\thigh=yes\nb_lab.xml\n",
    )
    .expect("bad index");
    assert!(matches!(
        load_cases(&dir.join("bad.tsv"), None),
        Err(EvalError::Index { line: 2, .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The robot-runs of the labs whose notes have these values (`None`: the key is missing).
fn runs_where<'a>(
    report: &'a ciberrato::tools::eval::EvalReport,
    cases: &[LabCase],
    want: &[(&str, Option<&str>)],
) -> Vec<&'a RobotRun> {
    report
        .runs
        .iter()
        .filter(|r| {
            want.iter()
                .all(|(k, v)| cases[r.lab_index].notes.get(*k).map(String::as_str) == *v)
        })
        .flat_map(|r| r.robots.iter())
        .collect()
}

#[test]
fn groups_sum_up_the_labs_sharing_note_values() {
    let dir = write_noted_labs("groups");
    let cases = load_cases(&dir.join("INDEX.tsv"), None).expect("index");
    let config = EvalConfig {
        labs: cases.clone(),
        seeds: 1,
        group_by: vec!["high".into(), "radius".into()],
        ..tiny_config(2, 3)
    };
    let report = run_eval(&config, &|_, _| {}).expect("eval");
    assert_eq!(report.total.runs, 9);
    // Ordered by value, key by key: text, then missing; numbers numerically (2 before 10).
    let names: Vec<&str> = report.groups.iter().map(|g| g.lab.as_str()).collect();
    assert_eq!(
        names,
        [
            "high=no radius=1.5",
            "high=yes radius=2",
            "high=yes radius=10",
            "high=yes radius=-",
            "high=- radius=-",
        ]
    );
    let runs: Vec<usize> = report.groups.iter().map(|g| g.runs).collect();
    assert_eq!(runs, [1, 1, 3, 2, 2]);
    assert_eq!(runs.iter().sum::<usize>(), report.total.runs);
    let reached: usize = report.groups.iter().map(|g| g.reached).sum();
    assert_eq!(reached, report.total.reached);
    // Each group is exactly the summary of the runs of the labs its notes select.
    let selections: [&[(&str, Option<&str>)]; 5] = [
        &[("high", Some("no")), ("radius", Some("1.5"))],
        &[("high", Some("yes")), ("radius", Some("2"))],
        &[("high", Some("yes")), ("radius", Some("10"))],
        &[("high", Some("yes")), ("radius", None)],
        &[("high", None), ("radius", None)],
    ];
    for (group, want) in report.groups.iter().zip(selections) {
        let expected = summarise(&group.lab, runs_where(&report, &cases, want).into_iter());
        assert_eq!(
            serde_json::to_value(group).expect("group"),
            serde_json::to_value(&expected).expect("expected"),
            "{}",
            group.lab
        );
    }
    // The tiny lab is easy: every run reaches the target within 900 cycles, the search round the start included.
    assert_eq!(report.total.reached, 9);
    assert!(report.groups.iter().all(|g| g.reached_pct == 100.0));

    // In the JSON, and in the table between the labs and the total.
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).expect("json");
    assert_eq!(
        json["config"]["group_by"],
        serde_json::json!(["high", "radius"])
    );
    assert_eq!(json["groups"].as_array().map(Vec::len), Some(5));
    assert_eq!(json["groups"][2]["lab"], "high=yes radius=10");
    assert_eq!(json["groups"][2]["runs"], 3);
    let table = report.table();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 1 + 5 + 1 + 5 + 1 + 1, "{table}");
    assert!(lines[1].starts_with("a_lab.xml"));
    assert!(lines[6].chars().all(|c| c == '-'));
    assert!(lines[7].starts_with("high=no radius=1.5 "));
    assert!(lines[11].starts_with("high=- radius=- "));
    assert!(lines[12].chars().all(|c| c == '-'));
    assert!(lines[13].starts_with("total"));
    // Every line but the separators is as wide as the header.
    assert!(
        lines
            .iter()
            .filter(|l| !l.chars().all(|c| c == '-'))
            .all(|l| l.len() == lines[0].len()),
        "{table}"
    );

    // Other keys, without running again: one key; a key repeated and blank keys count once.
    let by_radius: Vec<(String, Vec<usize>)> = lab_groups(&cases, &["radius".into()]);
    assert_eq!(
        by_radius,
        [
            ("radius=1.5".to_string(), vec![1]),
            ("radius=2".to_string(), vec![3]),
            ("radius=10".to_string(), vec![0]),
            ("radius=-".to_string(), vec![2, 4]),
        ]
    );
    let keys = vec!["high".into(), " high ".into(), String::new()];
    let by_high = lab_groups(&cases, &keys);
    assert_eq!(
        by_high,
        [
            ("high=no".to_string(), vec![1]),
            ("high=yes".to_string(), vec![0, 3, 4]),
            ("high=-".to_string(), vec![2]),
        ]
    );
    // A key no lab has puts them all in one group.
    assert_eq!(
        lab_groups(&cases, &["nope".into()]),
        [("nope=-".to_string(), vec![0, 1, 2, 3, 4])]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn eval_cli(index: &Path, json: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .arg("eval")
        .arg("--labs")
        .arg(index)
        .args([
            "--seeds",
            "1",
            "--sim-time",
            "150",
            "--jobs",
            "2",
            "--quiet",
        ])
        .arg("--json")
        .arg(json)
        .args(extra)
        .output()
        .expect("run ciberrato")
}

#[test]
fn cli_group_by_takes_a_comma_separated_list_and_changes_nothing_else() {
    let dir = write_noted_labs("cli");
    let index = dir.join("INDEX.tsv");
    let (grouped, plain) = (dir.join("grouped.json"), dir.join("plain.json"));
    let out = eval_cli(&index, &grouped, &["--group-by", "radius,high"]);
    assert!(out.status.success(), "{out:?}");
    assert!(out.stderr.is_empty(), "{out:?}");
    let out = eval_cli(&index, &plain, &[]);
    assert!(out.status.success(), "{out:?}");
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).expect("json")).expect("parse")
    };
    let (grouped, plain) = (read(&grouped), read(&plain));
    let names: Vec<&str> = grouped["groups"]
        .as_array()
        .expect("groups")
        .iter()
        .filter_map(|g| g["lab"].as_str())
        .collect();
    assert_eq!(
        names,
        [
            "radius=1.5 high=no",
            "radius=2 high=yes",
            "radius=10 high=yes",
            "radius=- high=yes",
            "radius=- high=-",
        ]
    );
    assert_eq!(
        grouped["config"]["group_by"],
        serde_json::json!(["radius", "high"])
    );
    assert_eq!(plain["groups"], serde_json::json!([]));
    for part in ["labs", "total", "runs"] {
        assert_eq!(grouped[part], plain[part], "{part}");
    }
    // A key no lab has is a warning, not an error.
    let out = eval_cli(&index, &dir.join("typo.json"), &["--group-by", "hihg"]);
    assert!(out.status.success(), "{out:?}");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("hihg"),
        "{out:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn versus_lone_compares_the_team_with_lone_robots_from_the_same_starts_and_seeds() {
    let team_config = EvalConfig {
        robots: 2,
        ..tiny_config(2, 5)
    };
    let team = run_eval(&team_config, &|_, _| {}).expect("team eval");
    let versus = versus_lone(&team_config, &team, &|_, _| {}).expect("lone eval");
    // Two seeds of a team of two; two starts × two seeds of lone robots.
    assert_eq!(versus.team.robot_runs, 4);
    assert_eq!(versus.lone.robot_runs, 4);
    // The lone figures are those of the plain one-robot eval of the same labs and seeds.
    let lone = run_eval(&tiny_config(1, 5), &|_, _| {}).expect("lone");
    assert_eq!(
        versus.lone,
        Figures::of(lone.runs.iter().flat_map(|r| r.robots.iter()))
    );
    let team_reached = team
        .runs
        .iter()
        .flat_map(|r| r.robots.iter())
        .filter(|r| r.reached_cycle.is_some())
        .count();
    assert_eq!(versus.team.reached_pct, 25.0 * team_reached as f64);
    let table = versus.table();
    assert!(
        table.lines().nth(2).is_some_and(|l| l.starts_with("team")),
        "{table}"
    );
    assert!(
        table.lines().nth(3).is_some_and(|l| l.starts_with("lone")),
        "{table}"
    );
    let mut report = team;
    report.versus_lone = Some(versus);
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).expect("json");
    assert_eq!(json["versus_lone"]["lone"]["robot_runs"], 4);
}
