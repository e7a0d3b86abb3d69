//! `ciberrato score map|path`: the built binary prints the course scripts' line first, then the
//! judge's account, and exits 2 naming the file and line of a problem.

use std::path::PathBuf;
use std::process::{Command, Output};

use crate::support::fixtures::challenges_dir;

fn golden(name: &str) -> PathBuf {
    challenges_dir().join("rmi-2425/golden").join(name)
}

fn candidate(name: &str) -> PathBuf {
    challenges_dir().join("scoring").join(name)
}

fn score(kind: &str, reference: &PathBuf, candidate: &PathBuf) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .args(["score", kind])
        .arg(reference)
        .arg(candidate)
        .output()
        .expect("the binary runs")
}

fn lines(output: &Output) -> Vec<String> {
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn a_perfect_map_scores_what_the_course_script_prints() {
    let out = score(
        "map",
        &golden("C2.mapping.out"),
        &candidate("C2.perfect.map"),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let lines = lines(&out);
    assert_eq!(lines[0], "mapping score:3110");
    assert!(
        lines[1].starts_with("100.0 % of the perfect map's 3110"),
        "{lines:?}"
    );
    assert!(lines.contains(&"wrong: 0".to_string()), "{lines:?}");
    assert!(lines.contains(&"missing: 0".to_string()), "{lines:?}");
}

#[test]
fn a_shifted_map_scores_less_and_names_the_shift() {
    let out = score(
        "map",
        &golden("C4.planning.out"),
        &candidate("C4.shift-l1c1.map"),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let lines = lines(&out);
    assert_eq!(lines[0], "mapping score:2246.97");
    assert!(
        lines[1].contains("best shift: -1 lines, 1 columns"),
        "{lines:?}"
    );
    let wrong = score(
        "map",
        &golden("C2.mapping.out"),
        &candidate("C2.wrong25.map"),
    );
    let lines = self::lines(&wrong);
    assert_eq!(lines[0], "mapping score:2775");
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("wrong: ") && l != "wrong: 0"),
        "{lines:?}"
    );
    assert!(lines.iter().any(|l| l.contains(": expected ")), "{lines:?}");
}

#[test]
fn the_optimal_path_scores_one_beside_the_best_tour() {
    let out = score(
        "path",
        &golden("C3.planning.out"),
        &candidate("C3.optimal.path"),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(
        lines(&out),
        [
            "Planning score: 1",
            "best tour: 0 1 2 0, length 80",
            "this path: 0 1 2 0, length 80 (targets in the order first reached: 3 of 3)",
        ]
    );
    let worse = score(
        "path",
        &golden("C4.planning.out"),
        &candidate("C4.worse-order.path"),
    );
    let lines = self::lines(&worse);
    assert_eq!(lines[0], "Planning score: 0.75");
    assert_eq!(lines[1], "best tour: 0 1 3 2 0, length 96");
    assert!(
        lines[2].starts_with("this path: 0 1 2 3 0, length 128"),
        "{lines:?}"
    );
}

#[test]
fn a_path_through_a_wall_scores_zero_and_names_the_step() {
    let out = score(
        "path",
        &golden("C3.planning.out"),
        &candidate("C3.through-wall.path"),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let lines = lines(&out);
    assert_eq!(lines[0], "Planning score: 0");
    assert_eq!(
        lines[1],
        "the step after point 1 (0 0) crosses a wall or is not a step of 2"
    );
}

#[test]
fn a_missing_file_is_exit_two_naming_it() {
    let missing = challenges_dir().join("scoring/no-such.map");
    let out = score("map", &golden("C2.mapping.out"), &missing);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = stderr(&out);
    assert!(err.contains("no-such.map: "), "{err}");
    let out = score("path", &missing, &candidate("C3.optimal.path"));
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("no-such.map: "), "{}", stderr(&out));
}

#[test]
fn a_malformed_file_is_exit_two_at_its_line() {
    let dir = std::env::temp_dir().join(format!("ciberrato-score-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let optimal = std::fs::read_to_string(candidate("C3.optimal.path")).expect("fixture");
    let mut broken: Vec<&str> = optimal.lines().collect();
    broken[3] = "6 two";
    let bad = dir.join("C3.bad.path");
    std::fs::write(&bad, broken.join("\n")).expect("write");
    let out = score("path", &golden("C3.planning.out"), &bad);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty());
    assert!(err.contains("C3.bad.path:4: expected two numbers"), "{err}");
    // A reference without a tour (a mapping.out) is malformed for a path, at its last line.
    let out = score(
        "path",
        &golden("C2.mapping.out"),
        &candidate("C3.optimal.path"),
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("C2.mapping.out:27: expected the best tour's length"),
        "{err}"
    );
    // Bytes that are not text: the line where they start.
    let binary = dir.join("C2.binary.map");
    std::fs::write(&binary, b"    \n  X\n \xff\xfe\n").expect("write");
    let out = score("map", &golden("C2.mapping.out"), &binary);
    let err = stderr(&out);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("C2.binary.map:3: not UTF-8 text"), "{err}");
}
