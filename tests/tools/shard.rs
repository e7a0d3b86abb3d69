//! `eval --shard K/N` and `eval --merge`: the parts of a sweep are disjoint, cover it, and merged
//! they are the whole sweep's report byte for byte, for eval (one robot, teams, groups) and for
//! eval --challenge; parts of different sweeps, missing or repeated parts are refused.

use std::path::{Path, PathBuf};
use std::process::Command;

use ciberrato::agent::{Challenge, default_behaviours};
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::load_parameters;
use ciberrato::tools::challenge::eval::{ChallengeEvalConfig, eval_challenge};
use ciberrato::tools::eval::{EvalConfig, LabCase, eval_parameters, load_cases, merge, run_eval};
use ciberrato::tools::shard::{MergeError, Shard};

use crate::support::fixtures::{fixtures_dir, map_dir};
use crate::support::scratch::temp_dir;

/// The first three competition labs of the fixtures, with notes to group them by.
fn three_labs() -> Vec<LabCase> {
    let mut labs = load_cases(&fixtures_dir().join("labs/INDEX.tsv"), None).expect("index");
    labs.truncate(3);
    for (case, kind) in labs.iter_mut().zip(["a", "b", "a"]) {
        case.notes.insert("kind".into(), kind.into());
    }
    labs
}

fn config(robots: u32, group_by: &[&str]) -> EvalConfig {
    EvalConfig {
        labs: three_labs(),
        params: eval_parameters(None, Some(400)).expect("params"),
        seeds: 2,
        robots,
        behaviours: default_behaviours(),
        base_seed: 7,
        jobs: 2,
        svg_dir: None,
        group_by: group_by.iter().map(|k| k.to_string()).collect(),
        shard: None,
    }
}

/// The JSON of every shard of `count`, as a merge reads them (named `sK.json`).
fn shard_files(config: &EvalConfig, count: u32) -> Vec<(PathBuf, serde_json::Value)> {
    (1..=count)
        .map(|index| {
            let part = EvalConfig {
                shard: Some(Shard { index, count }),
                ..config.clone()
            };
            let json = run_eval(&part, &|_, _| {}).expect("shard").to_json();
            (
                PathBuf::from(format!("s{index}.json")),
                serde_json::from_str(&json).expect("json"),
            )
        })
        .collect()
}

#[test]
fn merged_shards_are_the_whole_sweep_byte_for_byte() {
    for (robots, group_by) in [(1, &["kind"][..]), (3, &[][..])] {
        let config = config(robots, group_by);
        let whole = run_eval(&config, &|_, _| {}).expect("whole").to_json();
        // Three parts in another order; and more parts than runs (some parts are empty).
        let mut files = shard_files(&config, 3);
        files.reverse();
        assert_eq!(
            merge(files).expect("merge").to_json(),
            whole,
            "{robots} robots"
        );
        let sweep = serde_json::from_str::<serde_json::Value>(&whole).expect("json")["runs"]
            .as_array()
            .map_or(0, Vec::len);
        let many = shard_files(&config, sweep as u32 + 2);
        assert_eq!(merge(many).expect("merge").to_json(), whole);
    }
}

#[test]
fn the_shards_are_disjoint_and_take_turns() {
    let config = config(1, &[]);
    let files = shard_files(&config, 3);
    let whole: serde_json::Value =
        serde_json::from_str(&run_eval(&config, &|_, _| {}).expect("whole").to_json())
            .expect("json");
    let whole_runs = whole["runs"].as_array().expect("runs");
    for (k, (_, part)) in files.iter().enumerate() {
        let runs = part["runs"].as_array().expect("runs");
        let expected: Vec<&serde_json::Value> = whole_runs.iter().skip(k).step_by(3).collect();
        assert_eq!(runs.iter().collect::<Vec<_>>(), expected, "shard {}", k + 1);
        assert_eq!(part["shard"]["index"], k + 1);
        assert_eq!(part["shard"]["count"], 3);
        assert_eq!(part["shard"]["sweep_runs"], whole_runs.len());
        // A part's own summaries count its own runs.
        let robots: usize = runs
            .iter()
            .map(|r| r["robots"].as_array().map_or(0, Vec::len))
            .sum();
        assert_eq!(part["total"]["runs"], robots);
    }
    assert!(whole.get("shard").is_none());
}

#[test]
fn parts_missing_repeated_or_of_another_sweep_are_refused() {
    let config = config(1, &[]);
    let files = shard_files(&config, 3);
    let missing = merge(files[..2].to_vec());
    assert!(
        matches!(missing, Err(MergeError::Missing { index: 3, count: 3 })),
        "{missing:?}"
    );
    let repeated = merge(vec![files[0].clone(), files[1].clone(), files[0].clone()]);
    assert!(
        matches!(repeated, Err(MergeError::Repeated { index: 1, .. })),
        "{repeated:?}"
    );
    let other = EvalConfig {
        base_seed: 8,
        ..config.clone()
    };
    let mut mixed = files.clone();
    mixed[2] = shard_files(&other, 3).remove(2);
    let refused = merge(mixed);
    assert!(
        matches!(
            refused,
            Err(MergeError::OtherSweep {
                what: "the sweep",
                ..
            })
        ),
        "{refused:?}"
    );
    let whole = run_eval(&config, &|_, _| {}).expect("whole").to_json();
    let not_shard = merge(vec![(
        PathBuf::from("whole.json"),
        serde_json::from_str(&whole).expect("json"),
    )]);
    assert!(
        matches!(not_shard, Err(MergeError::NotAShard { .. })),
        "{not_shard:?}"
    );
    // A part that lost a run.
    let mut short = files;
    if let Some(runs) = short[1].1["runs"].as_array_mut() {
        runs.pop();
    }
    assert!(matches!(
        merge(short),
        Err(MergeError::RunCount { index: 2, .. })
    ));
}

fn challenge_config(shard: Option<Shard>) -> ChallengeEvalConfig {
    let dir = map_dir("course");
    let labs = load_cases(&dir.join("C2-lab.xml"), Some(&dir.join("C2-grid.xml"))).expect("lab");
    let mut params = Parameters::default();
    load_parameters(&dir.join("C2-config.xml"), &mut params).expect("config");
    params.sim_time = 300;
    ChallengeEvalConfig {
        challenge: Challenge::C2,
        labs,
        params,
        seeds: 5,
        base_seed: 3,
        jobs: 2,
        shard,
    }
}

#[test]
fn merged_challenge_shards_are_the_whole_sweep_byte_for_byte() {
    let json = |report| serde_json::to_string_pretty(&report).expect("json");
    let whole = json(eval_challenge(&challenge_config(None), |_| {}));
    let files: Vec<(PathBuf, serde_json::Value)> = (1..=2)
        .map(|index| {
            let shard = Some(Shard { index, count: 2 });
            let part = json(eval_challenge(&challenge_config(shard), |_| {}));
            (
                PathBuf::from(format!("c{index}.json")),
                serde_json::from_str(&part).expect("json"),
            )
        })
        .collect();
    assert_eq!(files[0].1["runs"].as_array().map(Vec::len), Some(3));
    let merged = ciberrato::tools::challenge::merge::merge(files).expect("merge");
    assert_eq!(json(merged), whole);
}

fn eval_cli(dir: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .current_dir(dir)
        .arg("eval")
        .args(extra)
        .output()
        .expect("run ciberrato")
}

#[test]
fn cli_shards_merge_into_the_file_one_machine_writes() {
    let dir = temp_dir("shard-cli");
    std::fs::create_dir_all(&dir).expect("dir");
    let lab = map_dir("default").join("lab.xml");
    let lab = lab.to_str().expect("path");
    let sweep = [
        "--labs",
        lab,
        "--seeds",
        "3",
        "--sim-time",
        "200",
        "--quiet",
    ];
    let whole = eval_cli(&dir, &[&sweep[..], &["--json", "whole.json"]].concat());
    assert!(whole.status.success(), "{whole:?}");
    for k in ["2/2", "1/2"] {
        let name = format!("part{}.json", &k[..1]);
        let part = eval_cli(
            &dir,
            &[&sweep[..], &["--shard", k, "--json", &name]].concat(),
        );
        assert!(part.status.success(), "{part:?}");
    }
    let merged = eval_cli(
        &dir,
        &[
            "--merge",
            "part2.json",
            "part1.json",
            "--json",
            "merged.json",
            "--quiet",
        ],
    );
    assert!(merged.status.success(), "{merged:?}");
    assert!(
        merged.stdout.is_empty() && merged.stderr.is_empty(),
        "{merged:?}"
    );
    let read = |name: &str| std::fs::read(dir.join(name)).expect("file");
    assert_eq!(read("merged.json"), read("whole.json"));
    // One part alone is one error line and exit code 2.
    let alone = eval_cli(&dir, &["--merge", "part1.json", "--quiet"]);
    assert_eq!(alone.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&alone.stderr),
        "ciberrato: shard 2/2 is missing\n"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
