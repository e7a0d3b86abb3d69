//! The course judge against the course's own scripts: every row of
//! `tests/fixtures/challenges/scoring/scores.tsv` (the awk scripts' output for each candidate).

use ciberrato::tools::judge::{PathFault, awk_number, judge_map, judge_path, parse_path};

use crate::support::fixtures::challenges_dir;

fn read(name: &str) -> String {
    let path = challenges_dir().join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The reference of a row: the golden file the reference simulator wrote.
fn reference(name: &str) -> String {
    read(&format!("rmi-2425/golden/{name}"))
}

#[test]
fn every_row_of_the_course_scores_is_reproduced() {
    let table = read("scoring/scores.tsv");
    let mut rows = 0;
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let fields: Vec<&str> = line.split('\t').collect();
        let [kind, reference_name, candidate, expected] = fields[..] else {
            panic!("bad row {line:?}");
        };
        let candidate_text = read(&format!("scoring/{candidate}"));
        let got = match kind {
            "map" => {
                let judged = judge_map(&reference(reference_name), &candidate_text);
                format!("mapping score:{}", awk_number(judged.score))
            }
            "path" => {
                let path = parse_path(&candidate_text).expect("path");
                let judged = judge_path(&reference(reference_name), &path).expect("judged");
                format!("Planning score: {}", awk_number(judged.score))
            }
            other => panic!("unknown kind {other}"),
        };
        assert_eq!(got, expected, "{candidate} against {reference_name}");
        rows += 1;
    }
    assert_eq!(rows, 28);
}

#[test]
fn the_account_says_what_is_wrong() {
    let golden = reference("C2.mapping.out");
    let perfect = judge_map(&golden, &golden);
    assert_eq!(perfect.score, perfect.perfect);
    assert!(perfect.wrong.is_empty() && perfect.missing.is_empty());
    let half = judge_map(&golden, &read("scoring/C2.half.map"));
    assert!(half.missing.len() > 100, "{}", half.report());
    assert!(half.report().starts_with("mapping score:270\n"));
    let shifted = judge_map(&golden, &read("scoring/C2.shift-c1.map"));
    assert_eq!(shifted.shift, (0, 1), "{}", shifted.report());

    let planning = reference("C3.planning.out");
    let wall = parse_path(&read("scoring/C3.through-wall.path")).unwrap();
    let judged = judge_path(&planning, &wall).unwrap();
    assert!(matches!(
        judged.fault,
        Some(PathFault::IllegalStep { from: 1, .. })
    ));
    let optimal = parse_path(&read("scoring/C3.optimal.path")).unwrap();
    let judged = judge_path(&planning, &optimal).unwrap();
    assert_eq!(
        (judged.score, judged.length, judged.best_length),
        (1.0, 80.0, 80.0)
    );
    assert_eq!(judged.best_tour, [0, 1, 2, 0]);
    assert_eq!(judged.visited, [0, 1, 2]);
    let open = parse_path(&read("scoring/C3.open-end.path")).unwrap();
    assert_eq!(
        judge_path(&planning, &open).unwrap().fault,
        Some(PathFault::NotClosed)
    );
}
