//! The course localiser alone, on recorded inputs: what a robot sensed on the shipped C1 and C4
//! labs (`tests/fixtures/localisation/`, written by `examples/record_localisation.rs`), replayed
//! into a fresh [`Localiser`] and compared with the true positions recorded beside them.

use std::path::Path;

use ciberrato::agent::course::cells::Dir;
use ciberrato::agent::course::localise::{GridOnly, LocaliseTuning, Localiser, Measurements};
use ciberrato::agent::course::{CourseTuning, Ir};
use ciberrato::protocol::Parameters;
use ciberrato::protocol::files::load_parameters;

use crate::support::fixtures::fixtures_dir;

/// One recorded cycle: what the localiser is given, and the truth.
struct Row {
    measurements: Measurements,
    ir: Ir,
    truth: (f64, f64),
}

fn field(text: &str) -> Option<f64> {
    (text != "-").then(|| text.parse().expect("a number or -"))
}

fn rows(name: &str) -> Vec<Row> {
    let text = std::fs::read_to_string(fixtures_dir().join("localisation").join(name))
        .expect("recorded inputs");
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split('\t').collect();
            let time: u32 = f[0].parse().expect("time");
            let number = |i: usize| field(f[i]).expect("a number");
            Row {
                measurements: Measurements {
                    time,
                    wheels: (number(1), number(2)),
                    collided: f[3] == "1",
                    compass: field(f[4]).map(|deg| (deg, time)),
                    gps: None,
                },
                ir: [field(f[5]), field(f[6]), field(f[7]), field(f[8])],
                truth: (number(9), number(10)),
            }
        })
        .collect()
}

/// Replays the rows as the course agent does (the walls hold the pose while the heading is
/// near the grid) and returns the error of every cycle, sorted.
fn replay(rows: &[Row], config: &str) -> Vec<f64> {
    let mut params = Parameters::default();
    let config = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps/course")
        .join(config);
    load_parameters(&config, &mut params).expect("config");
    let tuning = CourseTuning::default();
    let mut localiser = Localiser::new(&params, LocaliseTuning::default());
    let mut errors: Vec<f64> = rows
        .iter()
        .map(|row| {
            localiser.predict(&row.measurements);
            let (dir, off) = Dir::nearest(localiser.pose().heading);
            if off.abs() < tuning.wall_fix_heading {
                localiser.hold_to_walls(&tuning, dir, &row.ir, &GridOnly);
            }
            let pose = localiser.pose();
            (pose.x - row.truth.0).hypot(pose.y - row.truth.1)
        })
        .collect();
    errors.sort_by(f64::total_cmp);
    errors
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

#[test]
fn c4_compass_motors_and_walls_hold_the_position_within_a_few_tenths() {
    let rows = rows("c4_shipped_seed7.tsv");
    assert!(rows.len() > 2900);
    let errors = replay(&rows, "C4-config.xml");
    let (p50, p99, max) = (
        quantile(&errors, 0.5),
        quantile(&errors, 0.99),
        errors[errors.len() - 1],
    );
    assert!(
        p50 < 0.08 && p99 < 0.2 && max < 0.25,
        "p50 {p50} p99 {p99} max {max}"
    );
}

#[test]
fn c1_walls_alone_hold_the_position_without_a_compass() {
    let rows = rows("c1_shipped_seed7.tsv");
    assert!(rows.iter().all(|r| r.measurements.compass.is_none()));
    let errors = replay(&rows, "C1-config.xml");
    let (p50, p99, max) = (
        quantile(&errors, 0.5),
        quantile(&errors, 0.99),
        errors[errors.len() - 1],
    );
    assert!(
        p50 < 0.08 && p99 < 0.25 && max < 0.3,
        "p50 {p50} p99 {p99} max {max}"
    );
}

#[test]
fn dead_reckoning_alone_drifts_more_than_twice_as_far() {
    // The same C4 inputs without the walls: what the motor noise does to the estimate.
    let recorded = rows("c4_shipped_seed7.tsv");
    let with_walls = quantile(&replay(&recorded, "C4-config.xml"), 0.99);
    let blind: Vec<Row> = recorded
        .into_iter()
        .map(|r| Row { ir: [None; 4], ..r })
        .collect();
    let p99 = quantile(&replay(&blind, "C4-config.xml"), 0.99);
    assert!(p99 > 2.0 * with_walls, "p99 {p99}, with walls {with_walls}");
}
