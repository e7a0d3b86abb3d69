//! A stop (what SIGINT and SIGTERM set in `eval`) ends a sweep early: no run starts after it,
//! and the report is that of the runs made, which are the sweep's first ones.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use ciberrato::agent::{Challenge, default_behaviours};
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::load_parameters;
use ciberrato::tools::challenge::eval::{
    ChallengeEvalConfig, eval_challenge, eval_challenge_until,
};
use ciberrato::tools::eval::{
    EvalConfig, Interrupted, eval_parameters, load_cases, merge, run_eval, run_eval_until,
};
use ciberrato::tools::shard::{MergeError, Shard};

use crate::support::fixtures::{fixtures_dir, map_dir};

fn config() -> EvalConfig {
    let mut labs = load_cases(&fixtures_dir().join("labs/INDEX.tsv"), None).expect("index");
    labs.truncate(2);
    EvalConfig {
        labs,
        params: eval_parameters(None, Some(300)).expect("params"),
        seeds: 2,
        robots: 1,
        behaviours: default_behaviours(),
        base_seed: 11,
        jobs: 2,
        svg_dir: None,
        group_by: Vec::new(),
        shard: None,
    }
}

/// A progress callback that sets `stop` once `after` runs are done.
fn stop_after(stop: &AtomicBool, after: usize) -> impl Fn(usize, usize) + Sync + '_ {
    move |done, _| {
        if done >= after {
            stop.store(true, Ordering::Relaxed);
        }
    }
}

fn json_of<T: serde::Serialize + ?Sized>(value: &T) -> String {
    serde_json::to_string(value).expect("json")
}

#[test]
fn a_stop_ends_the_sweep_with_the_report_of_its_first_runs() {
    let config = config();
    let whole = run_eval(&config, &|_, _| {}).expect("whole sweep");
    let stop = AtomicBool::new(false);
    let part = run_eval_until(&config, &stop_after(&stop, 3), &stop).expect("stopped sweep");
    let made = part.runs.len();
    // The threads finish the runs they had claimed: at most one more each.
    assert!((3..=3 + config.jobs).contains(&made), "{made} runs");
    assert!(made < whole.runs.len());
    assert_eq!(
        part.interrupted,
        Some(Interrupted {
            runs: made,
            of: whole.runs.len()
        })
    );
    assert_eq!(json_of(&part.runs), json_of(&whole.runs[..made]));
    let robot_runs: usize = part.runs.iter().map(|r| r.robots.len()).sum();
    assert_eq!(part.total.runs, robot_runs);
    assert_eq!(whole.interrupted, None);
    assert!(!whole.to_json().contains("interrupted"));
}

#[test]
fn an_interrupted_shard_is_refused_by_the_merge() {
    let config = config();
    let shard = |index| EvalConfig {
        shard: Some(Shard { index, count: 2 }),
        ..config.clone()
    };
    let stop = AtomicBool::new(false);
    let cut = run_eval_until(&shard(1), &stop_after(&stop, 2), &stop).expect("stopped shard");
    assert!(cut.interrupted.is_some());
    let whole_part = run_eval(&shard(2), &|_, _| {}).expect("shard 2");
    let files = [cut, whole_part]
        .iter()
        .enumerate()
        .map(|(i, report)| {
            let json = serde_json::from_str(&report.to_json()).expect("json");
            (PathBuf::from(format!("s{}.json", i + 1)), json)
        })
        .collect();
    let merged = merge(files);
    assert!(
        matches!(merged, Err(MergeError::RunCount { index: 1, .. })),
        "{merged:?}"
    );
}

#[test]
fn a_stop_ends_a_challenge_sweep_with_its_first_runs() {
    let dir = map_dir("course");
    let labs = load_cases(&dir.join("C2-lab.xml"), Some(&dir.join("C2-grid.xml"))).expect("lab");
    let mut params = Parameters::default();
    load_parameters(&dir.join("C2-config.xml"), &mut params).expect("config");
    params.sim_time = 200;
    let config = ChallengeEvalConfig {
        challenge: Challenge::C2,
        labs,
        params,
        seeds: 6,
        base_seed: 3,
        jobs: 2,
        shard: None,
    };
    let whole = eval_challenge(&config, |_| {});
    let stop = AtomicBool::new(false);
    let part = eval_challenge_until(
        &config,
        |done| {
            if done >= 1 {
                stop.store(true, Ordering::Relaxed);
            }
        },
        &stop,
    );
    let made = part.runs.len();
    assert!((1..6).contains(&made), "{made} runs");
    assert_eq!(part.interrupted, Some(Interrupted { runs: made, of: 6 }));
    assert_eq!(json_of(&part.runs), json_of(&whole.runs[..made]));
    assert_eq!(whole.interrupted, None);
}
