//! One robot's timing from its samples: periods, gaps, repeats, stalls, reactions and skews.

use std::time::{Duration, Instant};

use serde::Serialize;

use super::Sample;
use crate::link::LinkStats;
use crate::tools::stats::percentile;

/// Statistics of a set of values (microseconds unless said otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    pub count: usize,
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
    pub min: f64,
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
}

impl Summary {
    /// Sorts `values` in place; `None` when empty.
    pub fn of(values: &mut [f64]) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        Some(Summary {
            count: n,
            mean,
            std: variance.sqrt(),
            min: values[0],
            p50: percentile(values, 50.0)?,
            p99: percentile(values, 99.0)?,
            max: values[n - 1],
        })
    }
}

/// Cycles never received: `missing` Times right after `after`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Gap {
    pub after: u32,
    pub missing: u32,
}

/// A period over 3 × CycleTime, ending with the Measures of `time`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stall {
    pub time: u32,
    pub period_us: f64,
}

/// At most this many gaps and stalls are listed one by one (all are counted).
pub const LISTED_EVENTS: usize = 16;

/// The timing of one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotTiming {
    pub pos: u32,
    pub name: String,
    /// Measures datagrams recorded (repeats included).
    pub measures: usize,
    /// Distinct Times received.
    pub cycles: usize,
    pub first_time: Option<u32>,
    pub last_time: Option<u32>,
    /// Cycles never received between the first and the last Time.
    pub gaps: u32,
    pub gap_list: Vec<Gap>,
    /// Measures with the same Time as the one before.
    pub repeated: u32,
    /// Measures with a Time older than the one before.
    pub out_of_order: u32,
    /// Between first receipts of consecutive distinct Times (µs).
    pub period_us: Option<Summary>,
    /// Measures received → Actions sent (µs).
    pub reaction_us: Option<Summary>,
    /// This robot's receipt of Time t minus the first robot's (µs).
    pub skew_us: Option<Summary>,
    /// Answers sent after this robot's next Measures had already arrived.
    pub missed_deadlines: u32,
    /// Answers the embedded simulator saw arrive after the step they were meant for
    /// (over the whole run, Time 0 included); `None` against another simulator.
    pub late_reported: Option<u64>,
    /// Actions sent over the whole run (Time 0 included).
    pub actions_sent: u64,
    pub stalls: u32,
    pub stall_list: Vec<Stall>,
    /// Distinct cycles per second between the first and the last receipt.
    pub steps_per_s: Option<f64>,
    pub link: LinkCounters,
    pub error: Option<String>,
}

/// The link's counters, as reported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LinkCounters {
    pub sent: u64,
    pub received: u64,
    pub strangers_ignored: u64,
    pub bad_datagrams: u64,
}

impl From<LinkStats> for LinkCounters {
    fn from(s: LinkStats) -> Self {
        LinkCounters {
            sent: s.sent,
            received: s.received,
            strangers_ignored: s.strangers_ignored,
            bad_datagrams: s.bad_datagrams,
        }
    }
}

/// Microseconds of `d`.
fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// `later − earlier` in microseconds, negative when `later` is the earlier one.
pub(super) fn since(later: Instant, earlier: Instant) -> f64 {
    micros(later.saturating_duration_since(earlier))
        - micros(earlier.saturating_duration_since(later))
}

/// A period longer than this (3 × CycleTime) is a stall (µs).
pub(super) fn stall_threshold(cycle: Duration) -> f64 {
    3.0 * micros(cycle)
}

/// First receipt of each distinct Time, in Time order.
pub(super) fn first_receipts(samples: &[Sample]) -> Vec<(u32, Instant)> {
    let mut firsts: Vec<(u32, Instant)> = samples.iter().map(|s| (s.time, s.received)).collect();
    firsts.sort_by_key(|&(time, received)| (time, received));
    firsts.dedup_by_key(|&mut (time, _)| time);
    firsts
}

/// What one pass over a robot's samples, in arrival order, counts.
#[derive(Default)]
struct Sequence {
    gaps: u32,
    gap_list: Vec<Gap>,
    repeated: u32,
    out_of_order: u32,
    periods: Vec<f64>,
    stalls: u32,
    stall_list: Vec<Stall>,
    cycles: usize,
    /// The newest Time so far and its receipt.
    latest: Option<(u32, Instant)>,
}

impl Sequence {
    /// Each sample against the newest Time before it: a repeat, older, or newer (then the
    /// cycles skipped and the period since, a stall when over 3 × `cycle`).
    fn of(samples: &[Sample], cycle: Duration) -> Sequence {
        let mut seq = Sequence {
            periods: Vec::with_capacity(samples.len()),
            ..Sequence::default()
        };
        for s in samples {
            match seq.latest {
                Some((time, _)) if s.time == time => seq.repeated += 1,
                Some((time, _)) if s.time < time => seq.out_of_order += 1,
                Some((time, at)) => {
                    seq.newer(time, at, s, cycle);
                    seq.cycles += 1;
                    seq.latest = Some((s.time, s.received));
                }
                None => {
                    seq.cycles += 1;
                    seq.latest = Some((s.time, s.received));
                }
            }
        }
        seq
    }

    /// Sample `s` follows Time `time`, received at `at`: the gap between and the period.
    fn newer(&mut self, time: u32, at: Instant, s: &Sample, cycle: Duration) {
        if s.time > time + 1 {
            let missing = s.time - time - 1;
            self.gaps += missing;
            if self.gap_list.len() < LISTED_EVENTS {
                self.gap_list.push(Gap {
                    after: time,
                    missing,
                });
            }
        }
        let period = since(s.received, at);
        if period > stall_threshold(cycle) {
            self.stalls += 1;
            if self.stall_list.len() < LISTED_EVENTS {
                self.stall_list.push(Stall {
                    time: s.time,
                    period_us: period,
                });
            }
        }
        self.periods.push(period);
    }
}

/// Measures received → Actions sent of every answered sample (µs).
pub(super) fn reactions(samples: &[Sample]) -> Vec<f64> {
    samples
        .iter()
        .filter_map(|s| s.sent.map(|sent| since(sent, s.received)))
        .collect()
}

/// Distinct cycles per second between the first and the last first receipt.
fn steps_per_s(samples: &[Sample]) -> Option<f64> {
    let firsts = first_receipts(samples);
    match (firsts.first(), firsts.last()) {
        (Some(&(t0, a)), Some(&(t1, b))) if t1 > t0 && b > a => {
            Some(f64::from(t1 - t0) / b.duration_since(a).as_secs_f64())
        }
        _ => None,
    }
}

/// One robot's timing from its samples alone (no skew, no simulator report).
pub fn analyse_robot(pos: u32, name: &str, samples: &[Sample], cycle: Duration) -> RobotTiming {
    let mut seq = Sequence::of(samples, cycle);
    let mut reactions = reactions(samples);
    let missed_deadlines = samples
        .windows(2)
        .filter(|w| w[0].sent.is_some_and(|sent| sent > w[1].received))
        .count() as u32;
    RobotTiming {
        pos,
        name: name.to_string(),
        measures: samples.len(),
        cycles: seq.cycles,
        first_time: samples.first().map(|s| s.time),
        last_time: seq.latest.map(|(t, _)| t),
        gaps: seq.gaps,
        gap_list: seq.gap_list,
        repeated: seq.repeated,
        out_of_order: seq.out_of_order,
        period_us: Summary::of(&mut seq.periods),
        reaction_us: Summary::of(&mut reactions),
        skew_us: None,
        missed_deadlines,
        late_reported: None,
        actions_sent: 0,
        stalls: seq.stalls,
        stall_list: seq.stall_list,
        steps_per_s: steps_per_s(samples),
        link: LinkCounters::default(),
        error: None,
    }
}

/// `other`'s first receipt of each Time minus `reference`'s, for the Times both received (µs).
pub fn skews(reference: &[Sample], other: &[Sample]) -> Vec<f64> {
    let a = first_receipts(reference);
    let b = first_receipts(other);
    let mut out = Vec::with_capacity(a.len().min(b.len()));
    let (mut i, mut j) = (0, 0);
    while let (Some(&(ta, ra)), Some(&(tb, rb))) = (a.get(i), b.get(j)) {
        match ta.cmp(&tb) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                out.push(since(rb, ra));
                i += 1;
                j += 1;
            }
        }
    }
    out
}
