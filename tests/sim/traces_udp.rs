//! Fidelity over UDP: replay every golden trace against our server in lockstep mode, as the
//! reference recorder did (robots registered in script order from their own sockets, a view,
//! Start, every Measures answered at once with the scripted Actions in the README's text form),
//! and compare with the trace. Also: determinism of a noisy lockstep run over UDP.

use std::collections::BTreeMap;

use ciberrato::protocol::{Actions, SimMessage, ViewRobot};
use ciberrato::sim::server::SimHandle;
use ciberrato::sim::server::spawn;
use ciberrato::sim::setup::WorldSpec;
use ciberrato::sim::trace::{
    Script, ScriptRobot, Trace, first_mismatch, measures_to_json, view_to_json,
};
use ciberrato::sim::{SimConfig, Simulator};
use serde_json::{Value, json};
use std::sync::atomic::Ordering;

use crate::support::fixtures::{golden_trace, traces_dir};
use crate::support::udp::{Peer, drain, lockstep};

/// The recorder's text for an answer (traces README, "Script schema").
fn actions_text(actions: &Actions) -> String {
    let mut text = format!(
        "<Actions LeftMotor=\"{}\" RightMotor=\"{}\"",
        actions.left_motor.unwrap_or(0.0),
        actions.right_motor.unwrap_or(0.0)
    );
    for (name, value) in [
        ("EndLed", actions.end_led),
        ("ReturningLed", actions.returning_led),
        ("VisitingLed", actions.visiting_led),
    ] {
        if let Some(on) = value {
            text.push_str(&format!(" {name}=\"{}\"", if on { "On" } else { "Off" }));
        }
    }
    match &actions.say {
        Some(say) => text.push_str(&format!("><Say><![CDATA[{say}]]></Say></Actions>")),
        None => text.push_str("/>"),
    }
    text
}

fn registration_text(robot: &ScriptRobot) -> String {
    let mut text = format!("<Robot Name=\"{}\" Id=\"{}\">", robot.name, robot.id);
    for (i, angle) in robot.ir.iter().enumerate() {
        if let Some(a) = angle {
            text.push_str(&format!("<IRSensor Id=\"{i}\" Angle=\"{a}\"/>"));
        }
    }
    text.push_str("</Robot>");
    text
}

async fn register(handle: &SimHandle, robot: &ScriptRobot) -> Peer {
    let (mut peer, reply, _) = Peer::register(handle.addr(), &registration_text(robot)).await;
    assert!(matches!(reply, ciberrato::protocol::Reply::Ok(_)));
    peer.first_step = handle.counters().steps.load(Ordering::SeqCst);
    peer
}

/// Drive a lockstep server like the reference recorder; records keyed by (Time, Id).
async fn replay_udp(
    config: SimConfig,
    seed: u64,
    script: &Script,
    sim_time: u32,
) -> BTreeMap<(u32, u32), Value> {
    let simulator = Simulator::new(SimConfig { seed, ..config }).expect("simulator");
    let handle = spawn(simulator, lockstep(60_000)).await.expect("spawn");
    let mut robots = Vec::new();
    for robot in &script.robots {
        robots.push(register(&handle, robot).await);
    }
    let mut view = Peer::view(handle.addr()).await;
    let view_first_step = handle.counters().steps.load(Ordering::SeqCst);
    let mut view_received = 0u64;
    // Bring everybody to the latest step; from here on one answer per robot makes one step.
    let mut latest = {
        let mut refs: Vec<&mut Peer> = robots.iter_mut().collect();
        drain(&handle, &mut refs).await
    };
    view.send("<Start/>").await;
    let n = robots.len() as u64;
    let mut records = BTreeMap::new();
    loop {
        for ((peer, robot), m) in robots.iter().zip(&script.robots).zip(&latest) {
            peer.send(&actions_text(&robot.actions_for(m.time))).await;
        }
        latest.clear();
        for peer in robots.iter_mut() {
            latest.push(peer.measures().await);
        }
        let step = robots[0].first_step + robots[0].received - 1;
        let mut views: BTreeMap<u32, ViewRobot> = BTreeMap::new();
        while view_received < (step - view_first_step + 1) * n {
            if let SimMessage::ViewRobot(r) = view.recv().await {
                view_received += 1;
                views.insert(r.id, *r);
            }
        }
        for (robot, m) in script.robots.iter().zip(&latest) {
            let started = m.buttons.is_some_and(|b| b.start);
            let key = (m.time, robot.id);
            if (m.time == 0 && !started) || (m.time > 0 && records.contains_key(&key)) {
                continue;
            }
            let view = views.get(&robot.id).expect("view message of this step");
            assert_eq!(view.time, m.time);
            records.insert(
                key,
                json!({"Time": m.time, "Id": robot.id,
                    "Measures": measures_to_json(m), "View": view_to_json(view)}),
            );
        }
        if latest.iter().all(|m| m.time >= sim_time) {
            break;
        }
    }
    handle.shutdown().await.unwrap();
    records
}

fn load(name: &str) -> (Trace, Script, SimConfig) {
    let traces = traces_dir();
    let (trace, script) = golden_trace(name);
    let path = |key: &str| Some(traces.join(trace.header[key].as_str().unwrap()));
    let config = WorldSpec {
        lab: path("lab"),
        grid: path("grid"),
        param: path("param"),
        seed: 1,
        scoring: trace.header["script"]["scoring"].as_u64().unwrap_or(0) as u32,
        ..WorldSpec::default()
    }
    .load()
    .unwrap();
    (trace, script, config)
}

async fn check(name: &str) {
    let (trace, script, config) = load(name);
    let sim_time = trace.header["sim_time"].as_u64().unwrap() as u32;
    assert_eq!(config.params.sim_time, sim_time);
    let ours = replay_udp(config, 1, &script, sim_time).await;
    assert_eq!(ours.len(), trace.records.len());
    if let Some(((t, id), diffs)) = first_mismatch(&trace.records, &ours) {
        panic!(
            "{name}: first mismatch over UDP at Time {t} robot {id}:\n  {}\nexpected: {}\nactual:   {}",
            diffs.join("\n  "),
            trace
                .records
                .get(&(t, id))
                .map(|v| v.to_string())
                .unwrap_or_default(),
            ours.get(&(t, id))
                .map(|v| v.to_string())
                .unwrap_or_default()
        );
    }
}

#[tokio::test]
async fn udp_trace_01_kinematics() {
    check("01-kinematics").await;
}
#[tokio::test]
async fn udp_trace_02_walls() {
    check("02-walls").await;
}
#[tokio::test]
async fn udp_trace_03_robots_say() {
    check("03-robots-say").await;
}
#[tokio::test]
async fn udp_trace_04_beacons() {
    check("04-beacons").await;
}
#[tokio::test]
async fn udp_trace_05_targets_score() {
    check("05-targets-score").await;
}
#[tokio::test]
async fn udp_trace_06_ciber2005_final() {
    check("06-ciber2005-final").await;
}
#[tokio::test]
async fn udp_trace_08_c1_control() {
    check("08-c1-control").await;
}

#[tokio::test]
async fn udp_trace_07_ciber2003_final() {
    check("07-ciber2003-final").await;
}

/// The trajectories (view messages) of a noisy run of the 03 script.
async fn noisy_trajectory(seed: u64) -> Vec<Value> {
    let (_, script, mut config) = load("03-robots-say");
    config.params = ciberrato::protocol::Parameters {
        sim_time: 150,
        ..ciberrato::protocol::Parameters::default()
    };
    let records = replay_udp(config, seed, &script, 150).await;
    records.values().map(|r| r["View"].clone()).collect()
}

#[tokio::test]
async fn same_seed_same_trajectory_over_udp_and_another_seed_differs() {
    let a = noisy_trajectory(7).await;
    let b = noisy_trajectory(7).await;
    let c = noisy_trajectory(8).await;
    assert_eq!(a.len(), 151 * 4);
    assert_eq!(a, b);
    assert_ne!(a, c);
    // The noise really acted: the poses differ from the zero-noise trace's.
    let (trace, _, _) = load("03-robots-say");
    let quiet: Vec<&Value> = trace
        .records
        .values()
        .filter(|r| r["Time"].as_u64() <= Some(150))
        .map(|r| &r["View"])
        .collect();
    assert_ne!(a.iter().collect::<Vec<_>>(), quiet);
}
