//! A team on a bad network: the seeded lossy proxy (drop, duplicate, delay, reorder) between a
//! team and the embedded simulator, and stale or duplicated Measures end to end.
//!
//! The measurement for the README is an ignored test (release):
//!
//! ```text
//! LOSSY_SEEDS=20 cargo test --release --test reliability lossy:: -- --ignored --nocapture
//! ```

use std::time::Duration;

use ciberrato::agent::{Agent, AgentConfig};
use ciberrato::protocol::{Actions, SimMessage, decode_sim, encode_measures};
use ciberrato::sensors::{Freshness, SensorCache};
use ciberrato::sim::server::{self, ServerConfig, StepMode};
use ciberrato::sim::setup::WorldSpec;
use ciberrato::sim::{RegistrationOutcome, SimConfig, Simulator};
use ciberrato::team::{self, RobotStatus, ScoreSource, TeamConfig, TeamReport};
use tokio::net::UdpSocket;
use tokio_util::sync::CancellationToken;

mod proxy;

use proxy::{Fate, FateDraw, LossConfig};

use crate::support::fixtures::map_spec;
use crate::support::udp::recv_datagram;

fn map(name: &str, seed: u64) -> SimConfig {
    WorldSpec {
        seed,
        ..map_spec(name)
    }
    .load()
    .expect("our maps load")
}

/// The bad network of the acceptance criterion.
fn bad_network(seed: u64) -> LossConfig {
    LossConfig {
        drop: 0.10,
        duplicate: 0.02,
        reorder: 0.05,
        delay: Duration::ZERO,
        reorder_delay: Duration::from_millis(8),
        seed,
    }
}

// ---------------------------------------------------------------- the proxy itself

#[test]
fn fates_follow_the_probabilities_and_the_seed() {
    let mut draw = FateDraw::new(bad_network(11));
    let (mut dropped, mut doubled, mut late) = (0, 0, 0);
    let n = 100_000;
    for _ in 0..n {
        match draw.next_fate() {
            Fate::Dropped => dropped += 1,
            Fate::Sent {
                delay,
                copies,
                reordered,
            } => {
                doubled += usize::from(copies == 2);
                if reordered {
                    late += 1;
                    assert_eq!(delay, Duration::from_millis(8));
                } else {
                    assert_eq!(delay, Duration::ZERO);
                }
            }
        }
    }
    // Binomial standard deviations: about 95, 42 and 65.
    assert!((9_600..10_400).contains(&dropped), "{dropped}");
    assert!((1_600..2_000).contains(&doubled), "{doubled}");
    assert!((4_200..4_800).contains(&late), "{late}");
    let first: Vec<Fate> = {
        let mut d = FateDraw::new(bad_network(11));
        (0..50).map(|_| d.next_fate()).collect()
    };
    let again: Vec<Fate> = {
        let mut d = FateDraw::new(bad_network(11));
        (0..50).map(|_| d.next_fate()).collect()
    };
    assert_eq!(first, again);
}

#[tokio::test]
async fn the_proxy_duplicates_and_follows_the_answer_port() {
    // A fake simulator: a reception socket that answers from a second socket, like the real one.
    let reception = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let own = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let config = LossConfig {
        duplicate: 1.0,
        ..LossConfig::clean(1)
    };
    let proxy = proxy::spawn(reception.local_addr().unwrap(), config)
        .await
        .unwrap();
    let client = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let mut buf = vec![0u8; 2048];

    client.send_to(b"hello", proxy.addr()).await.unwrap();
    let (len, proxied_from) = reception.recv_from(&mut buf).await.unwrap();
    assert_eq!(&buf[..len], b"hello");
    assert_eq!(recv_datagram(&reception).await.0, b"hello", "copy");

    own.send_to(b"reply", proxied_from).await.unwrap();
    let (len, mirror) = client.recv_from(&mut buf).await.unwrap();
    assert_eq!(&buf[..len], b"reply");
    assert_ne!(
        mirror,
        proxy.addr(),
        "the answer comes from a port of its own"
    );
    assert_eq!(recv_datagram(&client).await.0, b"reply");

    // What goes to that port reaches the socket that answered; the proxy's port still leads to
    // the reception socket (a registration retry).
    client.send_to(b"actions", mirror).await.unwrap();
    assert_eq!(recv_datagram(&own).await.0, b"actions");
    assert_eq!(recv_datagram(&own).await.0, b"actions");
    client.send_to(b"again", proxy.addr()).await.unwrap();
    assert_eq!(recv_datagram(&reception).await.0, b"again");
    assert_eq!(recv_datagram(&reception).await.0, b"again");
    assert_eq!(proxy.counters().duplicated.load(Relaxed), 4);
    assert_eq!(proxy.counters().sessions.load(Relaxed), 1);
    proxy.shutdown().await;
}

use std::sync::atomic::Ordering::Relaxed;

#[tokio::test]
async fn a_delayed_datagram_is_overtaken() {
    let reception = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    // Find a seed whose first fate is "reordered" and second is "on time".
    let seed = (0..1000)
        .find(|&seed| {
            let mut d = FateDraw::new(LossConfig {
                reorder: 0.5,
                reorder_delay: Duration::from_millis(100),
                ..LossConfig::clean(seed)
            });
            matches!(
                d.next_fate(),
                Fate::Sent {
                    reordered: true,
                    ..
                }
            ) && matches!(
                d.next_fate(),
                Fate::Sent {
                    reordered: false,
                    ..
                }
            )
        })
        .unwrap();
    let proxy = proxy::spawn(
        reception.local_addr().unwrap(),
        LossConfig {
            reorder: 0.5,
            reorder_delay: Duration::from_millis(100),
            ..LossConfig::clean(seed)
        },
    )
    .await
    .unwrap();
    let client = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    client.send_to(b"first", proxy.addr()).await.unwrap();
    client.send_to(b"second", proxy.addr()).await.unwrap();
    assert_eq!(recv_datagram(&reception).await.0, b"second");
    assert_eq!(recv_datagram(&reception).await.0, b"first");
    assert_eq!(proxy.counters().reordered.load(Relaxed), 1);
    proxy.shutdown().await;
}

// ---------------------------------------------------------------- stale and duplicated Measures

/// The true poses, the agent, its cache and the freshness of every Measures it received.
type Played = (Vec<(f64, f64, f64)>, Agent, SensorCache, Vec<Freshness>);

/// A robot of the team loop (cache + agent, Measures as bytes through the codec) on the step
/// engine; `network` turns each step's Measures datagram into what the robot receives.
fn play(steps: u32, mut network: impl FnMut(u32, &[u8], &mut Vec<Vec<u8>>)) -> Played {
    let mut sim = Simulator::new(map("default", 5)).unwrap();
    let config = AgentConfig::default();
    sim.queue_registration(1, config.registration("r1", 1));
    let mut agent = Agent::new(config, sim.params());
    let replies = sim.step().replies.clone();
    assert!(matches!(
        replies[0].1,
        RegistrationOutcome::Accepted { robot_id: 1, .. }
    ));
    sim.start();
    let mut cache = SensorCache::new();
    let mut trajectory = Vec::new();
    let mut freshness_seen = Vec::new();
    let mut bytes = Vec::new();
    let mut delivered = Vec::new();
    for step in 0..steps {
        let output = sim.step();
        bytes.clear();
        encode_measures(&output.measures[0].1, &mut bytes);
        delivered.clear();
        network(step, &bytes, &mut delivered);
        let mut answers: Vec<Actions> = Vec::new();
        for datagram in &delivered {
            let Ok(SimMessage::Measures(m)) = decode_sim(datagram) else {
                panic!("a Measures datagram");
            };
            let freshness = cache.update(&m);
            freshness_seen.push(freshness);
            answers.push(agent.decide(&cache, freshness));
        }
        for actions in answers {
            sim.queue_actions(1, actions);
        }
        let robot = sim.robots().next().unwrap();
        trajectory.push((robot.x, robot.y, robot.dir));
    }
    (trajectory, agent, cache, freshness_seen)
}

#[test]
fn duplicated_and_older_measures_are_never_acted_on_as_new() {
    let steps = 400;
    let (clean_path, clean_agent, _, _) = play(steps, |_, bytes, out| out.push(bytes.to_vec()));
    // Every Measures twice, and after it the one of two steps before (a reordered old copy).
    let mut history: Vec<Vec<u8>> = Vec::new();
    let (path, agent, cache, freshness) = play(steps, |step, bytes, out| {
        out.push(bytes.to_vec());
        out.push(bytes.to_vec());
        if step >= 2 {
            out.push(history[step as usize - 2].clone());
        }
        history.push(bytes.to_vec());
    });
    assert_eq!(path, clean_path, "the same trajectory, bit for bit");
    assert_eq!(
        agent.memory(),
        clean_agent.memory(),
        "dead reckoning included"
    );
    assert_eq!(agent.behaviour_cycles(), clean_agent.behaviour_cycles());
    let count = |f: Freshness| freshness.iter().filter(|&&x| x == f).count();
    assert_eq!(count(Freshness::NewCycle), 400);
    assert_eq!(count(Freshness::SameCycle), 400);
    assert_eq!(count(Freshness::Stale), 398);
    assert_eq!(cache.stale_dropped, 398);
    // The robot really moved (the comparison is not between two robots standing still).
    let (x0, y0, _) = clean_path[0];
    let (x1, y1, _) = clean_path[clean_path.len() - 1];
    assert!((x1 - x0).hypot(y1 - y0) > 2.0, "{:?}", (x0, y0, x1, y1));
}

// ---------------------------------------------------------------- a team on a bad network

/// One run of `robots` robots on `maps/default`, through a proxy with `network` (or directly).
async fn team_run(seed: u64, robots: u32, network: Option<LossConfig>) -> (TeamReport, u64) {
    let handle = server::spawn(
        Simulator::new(map("default", seed)).unwrap(),
        ServerConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            mode: StepMode::Lockstep,
            // A lost datagram costs a lockstep step this long.
            cycle: Duration::from_millis(10),
            autostart: Some(robots as usize),
            ..ServerConfig::default()
        },
    )
    .await
    .unwrap();
    let proxy = match network {
        Some(config) => Some(proxy::spawn(handle.addr(), config).await.unwrap()),
        None => None,
    };
    let target = proxy.as_ref().map_or(handle.addr(), |p| p.addr());
    let config = TeamConfig {
        positions: (1..=robots).collect(),
        seed,
        timeout: Duration::from_millis(2000),
        ..TeamConfig::default()
    };
    let report = team::run_team(
        target,
        config,
        ScoreSource::Embedded(handle.watch()),
        CancellationToken::new(),
        None,
    )
    .await;
    let dropped = proxy
        .as_ref()
        .map_or(0, |p| p.counters().dropped.load(Relaxed));
    if let Some(proxy) = proxy {
        proxy.shutdown().await;
    }
    handle.shutdown().await.unwrap();
    (report, dropped)
}

fn reached(report: &TeamReport) -> usize {
    report.robots.iter().filter(|r| r.reached_target).count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_team_on_a_bad_network_still_plays_its_run() {
    let (report, dropped) = team_run(1, 3, Some(bad_network(1))).await;
    assert!(dropped > 100, "the network did drop ({dropped})");
    assert_eq!(report.robots.len(), 3);
    for robot in &report.robots {
        assert!(
            !matches!(robot.status, RobotStatus::Lost | RobotStatus::Refused),
            "{robot:?}"
        );
    }
    assert!(reached(&report) >= 2, "{}", report.table());
}

/// The measurement: the share of robots reaching the beacon's target, clean vs bad network.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "long: run in release with --ignored"]
async fn reach_rate_on_a_bad_network() {
    let seeds: u64 = std::env::var("LOSSY_SEEDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let robots = 5;
    let (mut clean, mut lossy, mut lost) = (0, 0, 0);
    for seed in 1..=seeds {
        let (a, _) = team_run(seed, robots, None).await;
        let (b, dropped) = team_run(seed, robots, Some(bad_network(seed))).await;
        lost += b
            .robots
            .iter()
            .filter(|r| matches!(r.status, RobotStatus::Lost | RobotStatus::Refused))
            .count();
        println!(
            "seed {seed}: clean {} / {robots}, bad network {} / {robots} ({dropped} datagrams dropped)",
            reached(&a),
            reached(&b)
        );
        clean += reached(&a);
        lossy += reached(&b);
    }
    let ratio = lossy as f64 / clean.max(1) as f64;
    println!(
        "reached: clean {clean}, bad network {lossy} of {} robot runs; ratio {ratio:.3}; lost or refused {lost}",
        seeds * u64::from(robots)
    );
    assert!(ratio >= 0.95, "ratio {ratio}");
    assert_eq!(lost, 0);
}
