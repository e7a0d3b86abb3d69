//! `ciberrato stress`: the analysis on synthetic samples (exact numbers), then real runs against
//! the embedded simulator in-process on port 0 (real time at CycleTime 20 ms, and lockstep).

use std::time::{Duration, Instant};

use ciberrato::sim::SimConfig;
use ciberrato::sim::server::StepMode;
use ciberrato::sim::setup::WorldSpec;
use ciberrato::tools::stress::{
    AgentKind, Gap, Sample, StressConfig, StressReport, Summary, analyse_robot, run_embedded, skews,
};
use tokio_util::sync::CancellationToken;

use crate::support::fixtures::map_spec;

/// The real-time runs take turns: three simulators and fifteen robots at once on a small machine
/// would measure each other.
static EMBEDDED: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

fn default_world(cycle_ms: u32) -> SimConfig {
    WorldSpec {
        cycle_ms: Some(cycle_ms),
        seed: 1,
        ..map_spec("default")
    }
    .load()
    .expect("the default map loads")
}

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

fn sample(base: Instant, time: u32, received_ms: u64, reaction_us: Option<u64>) -> Sample {
    let received = base + ms(received_ms);
    Sample {
        time,
        received,
        sent: reaction_us.map(|us| received + Duration::from_micros(us)),
    }
}

#[test]
fn summary_is_nearest_rank() {
    let mut values: Vec<f64> = (1..=100).rev().map(f64::from).collect();
    let s = Summary::of(&mut values).expect("not empty");
    assert_eq!(s.count, 100);
    assert_eq!(s.mean, 50.5);
    assert_eq!(s.min, 1.0);
    assert_eq!(s.p50, 50.0);
    assert_eq!(s.p99, 99.0);
    assert_eq!(s.max, 100.0);
    assert!((s.std - (9999.0f64 / 12.0).sqrt()).abs() < 1e-9);
    let one = Summary::of(&mut [7.0]).expect("not empty");
    assert_eq!((one.p50, one.p99, one.max, one.std), (7.0, 7.0, 7.0, 0.0));
    assert_eq!(Summary::of(&mut []), None);
}

#[test]
fn gaps_repeats_stalls_reactions_and_missed_deadlines() {
    let base = Instant::now();
    let samples = [
        sample(base, 1, 0, Some(10)),
        sample(base, 2, 20, Some(30)),
        sample(base, 2, 21, Some(5)),       // a repeated Time
        sample(base, 5, 80, Some(20)),      // Times 3 and 4 never came
        sample(base, 6, 100, Some(25_000)), // answered after Measures 7 arrived
        sample(base, 7, 120, None),         // never answered
        sample(base, 8, 200, Some(40)),     // an 80 ms period: a stall at CycleTime 20 ms
        sample(base, 4, 201, Some(1)),      // out of order
    ];
    let t = analyse_robot(3, "r3", &samples, ms(20));
    assert_eq!(t.measures, 8);
    assert_eq!(t.cycles, 6);
    assert_eq!((t.first_time, t.last_time), (Some(1), Some(8)));
    assert_eq!(t.gaps, 2);
    assert_eq!(
        t.gap_list,
        vec![Gap {
            after: 2,
            missing: 2
        }]
    );
    assert_eq!(t.repeated, 1);
    assert_eq!(t.out_of_order, 1);
    let period = t.period_us.expect("periods");
    // 20, 60, 20, 20, 80 ms between first receipts of new Times.
    assert_eq!(period.count, 5);
    assert_eq!(period.p50, 20_000.0);
    assert_eq!(period.max, 80_000.0);
    assert_eq!(period.mean, 40_000.0);
    assert_eq!(t.stalls, 1);
    assert_eq!(t.stall_list.len(), 1);
    assert_eq!(t.stall_list[0].time, 8);
    assert_eq!(t.stall_list[0].period_us, 80_000.0);
    let reaction = t.reaction_us.expect("reactions");
    assert_eq!(reaction.count, 7);
    assert_eq!(reaction.p50, 20.0);
    assert_eq!(reaction.max, 25_000.0);
    assert_eq!(t.missed_deadlines, 1);
    // 7 cycles (1 → 8) in 200 ms.
    let rate = t.steps_per_s.expect("a rate");
    assert!((rate - 35.0).abs() < 1e-9, "{rate}");
}

#[test]
fn skews_pair_first_receipts_of_the_same_time() {
    let base = Instant::now();
    let robot1 = [
        sample(base, 1, 0, None),
        sample(base, 2, 20, None),
        sample(base, 3, 40, None),
    ];
    let robot2 = [
        sample(base, 2, 21, None),
        sample(base, 2, 30, None), // a repeat: only the first receipt counts
        sample(base, 3, 39, None),
        sample(base, 4, 60, None), // robot 1 never saw Time 4
    ];
    assert_eq!(skews(&robot1, &robot2), vec![1000.0, -1000.0]);
}

fn config(cycles: u32, reply_delay: Duration) -> StressConfig {
    StressConfig {
        positions: (1..=5).collect(),
        cycles,
        agent: AgentKind::Trivial,
        reply_delay,
        ..StressConfig::default()
    }
}

async fn realtime(cycles: u32, reply_delay: Duration) -> StressReport {
    let _turn = EMBEDDED.lock().await;
    run_embedded(
        default_world(20),
        StepMode::RealTime,
        &config(cycles, reply_delay),
        CancellationToken::new(),
    )
    .await
    .expect("the embedded simulator runs")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn realtime_20ms_five_trivial_robots_keep_every_cycle_and_deadline() {
    let report = realtime(200, Duration::ZERO).await;
    assert_eq!(report.cycle_time_ms, Some(20));
    assert_eq!(report.robots.len(), 5);
    for (robot, pos) in report.robots.iter().zip(1..) {
        assert_eq!(robot.pos, pos);
        assert_eq!(robot.error, None);
        assert_eq!(robot.cycles, 200, "robot {pos}");
        assert_eq!(robot.measures, 200, "robot {pos}");
        let first = robot.first_time.expect("a first Time");
        assert_eq!(robot.last_time, Some(first + 199));
        assert_eq!(robot.gaps, 0, "robot {pos}");
        assert_eq!(robot.repeated, 0, "robot {pos}");
        assert_eq!(robot.out_of_order, 0, "robot {pos}");
        assert_eq!(robot.missed_deadlines, 0, "robot {pos}");
        // The simulator's own count: zero on an idle machine; under heavy load (this machine
        // runs at a load average of ~10 on 2 cores) its reader task can be descheduled past a
        // tick, so an answer sent in time may still be read after the next step.
        let late = robot.late_reported.expect("the embedded simulator reports");
        assert!(late * 10 <= robot.actions_sent, "robot {pos}: {late} late");
        assert_eq!(robot.period_us.map(|p| p.count), Some(199));
        assert_eq!(robot.reaction_us.map(|r| r.count), Some(200));
        // Every robot answered everything it was sent, Time 0 included.
        assert!(robot.actions_sent >= 200);
        assert!(robot.link.sent > robot.actions_sent);
    }
    assert_eq!(report.robots[0].skew_us.map(|s| s.max), Some(0.0));
    for robot in &report.robots[1..] {
        assert_eq!(robot.skew_us.map(|s| s.count), Some(200));
    }
    let team = &report.team;
    assert_eq!((team.gaps, team.repeated, team.missed_deadlines), (0, 0, 0));
    assert!(
        team.late_reported
            .is_some_and(|l| l * 10 <= team.actions_sent)
    );
    assert_eq!(team.period_us.map(|p| p.count), Some(5 * 199));
    assert_eq!(team.skew_us.map(|s| s.count), Some(4 * 200));
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).expect("valid JSON");
    assert_eq!(json["simulator"], "realtime");
    assert_eq!(json["robots"][4]["cycles"], 200);
    assert_eq!(json["team"]["missed_deadlines"], 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_reply_delay_over_the_cycle_time_makes_every_action_late() {
    // 70 ms > 20 ms: every answer arrives after the next step. An answer could only be in time
    // if that step came more than 70 ms after the robot's Measures, which the robot sees as a
    // period over 3 × CycleTime, a stall: so on a loaded machine each stall may excuse one.
    let report = realtime(100, ms(70)).await;
    for robot in &report.robots {
        assert_eq!(robot.error, None);
        assert_eq!(robot.cycles, 100);
        assert_eq!(robot.gaps, 0);
        assert!(robot.actions_sent > 90, "{}", robot.actions_sent);
        let late = robot.late_reported.expect("the embedded simulator reports");
        let answered = robot.reaction_us.expect("answers").count as u32;
        assert!(late <= robot.actions_sent);
        assert!(
            late + u64::from(robot.stalls) >= u64::from(answered),
            "robot {}: {late} late of {answered}, {} stalls",
            robot.pos,
            robot.stalls
        );
        if robot.stalls == 0 {
            assert_eq!(late, robot.actions_sent, "robot {}", robot.pos);
        }
        assert!(
            robot.missed_deadlines + robot.stalls >= answered,
            "robot {}",
            robot.pos
        );
        assert!(robot.reaction_us.expect("answers").min >= 70_000.0);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_reports_a_throughput_and_keeps_every_cycle() {
    let _turn = EMBEDDED.lock().await;
    let report = run_embedded(
        default_world(20),
        StepMode::Lockstep,
        &config(300, Duration::ZERO),
        CancellationToken::new(),
    )
    .await
    .expect("the embedded simulator runs");
    for robot in &report.robots {
        assert_eq!(robot.error, None);
        assert_eq!(robot.cycles, 300);
        assert_eq!(robot.gaps, 0);
        assert_eq!(robot.repeated, 0);
        // Registration steps, and steps that waited CycleTime in vain (a robot descheduled on a
        // loaded machine), run without every answer: some answers may be late, so only reported.
        assert!(robot.late_reported.is_some());
        assert!(robot.steps_per_s.is_some_and(|s| s > 0.0));
    }
    assert!(report.server_steps.is_some_and(|s| s >= 300));
    assert!(report.table().contains("throughput (steps/s)"));
}

#[test]
fn team_counts_stalls_seen_by_every_measuring_robot_and_skews_against_robot_1() {
    use ciberrato::link::LinkStats;
    use ciberrato::tools::stress::{RobotRecord, SimulatorKind, assemble};
    let base = Instant::now();
    let record = |pos: u32, offset_ms: u64, times_ms: &[(u32, u64)]| RobotRecord {
        pos,
        name: format!("r{pos}"),
        samples: times_ms
            .iter()
            .map(|&(t, at)| sample(base, t, at + offset_ms, Some(10)))
            .collect(),
        actions_sent: times_ms.len() as u64,
        cycle_time_ms: Some(20),
        link: LinkStats::default(),
        error: None,
    };
    // Both stall before Time 3 (100 ms > 60 ms); only robot 2 before Time 4.
    let records = [
        record(1, 0, &[(1, 0), (2, 20), (3, 120), (4, 140)]),
        record(2, 2, &[(1, 0), (2, 20), (3, 120), (4, 240)]),
        RobotRecord {
            error: Some("refused".into()),
            ..record(3, 0, &[])
        },
    ];
    let report = assemble(
        &records,
        SimulatorKind::Remote,
        &config(4, Duration::ZERO),
        |_| None,
        ms(1),
    );
    let team = &report.team;
    assert_eq!(team.stalls, 3);
    assert_eq!(team.stalled_cycles, 2);
    assert_eq!(team.stalled_cycles_all, 1);
    assert_eq!(team.late_reported, None);
    assert_eq!(team.actions_sent, 8);
    let skew = report.robots[1].skew_us.expect("robot 2 has skews");
    assert_eq!((skew.count, skew.p50, skew.max), (4, 2000.0, 102_000.0));
    assert_eq!(team.skew_us.map(|s| s.count), Some(4));
    assert_eq!(report.robots[2].cycles, 0);
    assert_eq!(report.robots[2].error.as_deref(), Some("refused"));
    assert!(report.table().contains("robot 3: refused"));
}
