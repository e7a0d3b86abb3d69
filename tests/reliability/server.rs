//! The embedded simulator's server under bad input, over real UDP on loopback: strangers on a
//! robot's socket, names that need escaping on the way to a viewer, malformed and oversized
//! actions (the rest of the queue still applies), a repeated registration whose Reply was lost,
//! and a registration flood far beyond the grid.

use std::net::SocketAddr;
use std::sync::atomic::Ordering::Relaxed;
use std::time::Duration;

use ciberrato::protocol::{
    ClientMessage, Grid, GridPosition, Lab, Registration, Reply, SimMessage, ViewCommand,
    decode_sim, decode_view_robot, encode_client,
};
use ciberrato::sim::server::{self, ServerConfig, SimHandle, StepMode};
use ciberrato::sim::{SimConfig, Simulator};
use tokio::net::UdpSocket;

use crate::support::sim::{self, quiet_params};
use crate::support::udp::recv_datagram;

fn world(positions: usize) -> SimConfig {
    SimConfig {
        lab: Lab {
            name: "open".into(),
            width: 28.0,
            height: 14.0,
            beacons: vec![],
            targets: vec![],
            walls: vec![],
        },
        grid: Grid {
            positions: (0..positions)
                .map(|k| GridPosition {
                    x: 3.0 + 3.0 * k as f64,
                    y: 7.0,
                    dir_deg: 0.0,
                })
                .collect(),
        },
        params: quiet_params(),
        seed: 1,
        scoring: 0,
    }
}

async fn serve(positions: usize, autostart: Option<usize>) -> SimHandle {
    server::spawn(
        Simulator::new(world(positions)).unwrap(),
        ServerConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            mode: StepMode::Lockstep,
            cycle: Duration::from_millis(20),
            autostart,
            ..ServerConfig::default()
        },
    )
    .await
    .unwrap()
}

fn bytes_of(message: &ClientMessage) -> Vec<u8> {
    let mut out = Vec::new();
    encode_client(message, &mut out);
    out
}

fn robot(name: &str, id: u32) -> Vec<u8> {
    bytes_of(&ClientMessage::Registration(sim::robot(name, id)))
}

fn motors(left: f64, right: f64) -> Vec<u8> {
    bytes_of(&ClientMessage::Actions(Box::new(sim::motors(left, right))))
}

/// Register a robot from a fresh socket; returns the socket and the robot's server port.
async fn register(handle: &SimHandle, name: &str, id: u32) -> (UdpSocket, SocketAddr) {
    let socket = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    socket
        .send_to(&robot(name, id), handle.addr())
        .await
        .unwrap();
    let (reply, from) = recv_datagram(&socket).await;
    assert!(
        matches!(decode_sim(&reply), Ok(SimMessage::Reply(Reply::Ok(_)))),
        "{}",
        String::from_utf8_lossy(&reply)
    );
    (socket, from)
}

/// The next Measures' Time on `socket`, skipping anything else.
async fn next_time(socket: &UdpSocket) -> u32 {
    loop {
        let (bytes, _) = recv_datagram(socket).await;
        if let Ok(SimMessage::Measures(m)) = decode_sim(&bytes) {
            return m.time;
        }
    }
}

async fn until_time(socket: &UdpSocket, time: u32) -> u32 {
    loop {
        let t = next_time(socket).await;
        if t >= time {
            return t;
        }
    }
}

fn robot_x(handle: &SimHandle, id: u32) -> f64 {
    handle
        .snapshot()
        .robots
        .iter()
        .find(|r| r.id == id)
        .map(|r| r.x)
        .unwrap()
}

#[tokio::test]
async fn a_robot_socket_takes_actions_only_from_the_registered_address() {
    let handle = serve(2, Some(1)).await;
    let (owner, port) = register(&handle, "owner", 1).await;
    until_time(&owner, 1).await;
    let stranger = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    stranger.send_to(&motors(0.15, 0.15), port).await.unwrap();
    // The owner's own answer comes after the stranger's on the same socket: once the step it
    // triggered is seen, the stranger's datagram has been read (and dropped).
    owner.send_to(&motors(0.0, 0.0), port).await.unwrap();
    let t = next_time(&owner).await;
    until_time(&owner, t + 3).await;
    assert_eq!(handle.counters().strangers_dropped.load(Relaxed), 1);
    assert_eq!(
        robot_x(&handle, 1),
        3.0,
        "the stranger's motors never applied"
    );
    // The owner can drive it.
    owner.send_to(&motors(0.1, 0.1), port).await.unwrap();
    let t = next_time(&owner).await;
    until_time(&owner, t + 2).await;
    assert!(robot_x(&handle, 1) > 3.04, "{}", robot_x(&handle, 1));
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn names_are_escaped_on_the_way_to_a_viewer() {
    let handle = serve(2, None).await;
    let name = "a\"b<c&d'e>f";
    let (_robot, _) = register(&handle, name, 1).await;
    let viewer = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    viewer
        .send_to(
            &bytes_of(&ClientMessage::Registration(Registration::View)),
            handle.addr(),
        )
        .await
        .unwrap();
    let view_robot = loop {
        let (bytes, _) = recv_datagram(&viewer).await;
        if bytes.starts_with(b"<Robot") {
            break bytes;
        }
    };
    let text = String::from_utf8_lossy(&view_robot);
    assert!(
        text.contains("Name=\"a&quot;b&lt;c&amp;d&apos;e&gt;f\""),
        "{text}"
    );
    assert_eq!(decode_view_robot(&view_robot).unwrap().name, name);
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn malformed_unknown_and_oversized_actions_are_dropped_and_the_rest_applies() {
    let handle = serve(1, Some(1)).await;
    let (owner, port) = register(&handle, "r", 1).await;
    until_time(&owner, 1).await;
    let mut oversized = b"<Actions LeftMotor=\"0.15\" RightMotor=\"0.15\">".to_vec();
    oversized.extend(std::iter::repeat_n(b' ', 1100));
    oversized.extend_from_slice(b"</Actions>");
    let bad: [&[u8]; 4] = [
        b"<Actions LeftMotor=\"0.15\"",
        b"<Actions><Bogus/></Actions>",
        b"<Nonsense/>",
        &oversized,
    ];
    // In one burst, so they land in one step's queue: the good datagram after the bad ones
    // still applies in that step.
    for datagram in bad {
        owner.send_to(datagram, port).await.unwrap();
    }
    owner.send_to(&motors(0.1, 0.1), port).await.unwrap();
    let t = next_time(&owner).await;
    until_time(&owner, t + 1).await;
    let counters = handle.counters();
    assert_eq!(counters.bad_datagrams.load(Relaxed), 4);
    assert_eq!(counters.oversized.load(Relaxed), 1);
    assert!(robot_x(&handle, 1) > 3.04, "{}", robot_x(&handle, 1));
    handle.shutdown().await.unwrap();
}

#[tokio::test]
async fn a_repeated_registration_gets_the_same_reply_again() {
    let handle = serve(2, None).await;
    let socket = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    socket.send_to(&robot("r", 1), handle.addr()).await.unwrap();
    let (first, port) = loop {
        let (bytes, from) = recv_datagram(&socket).await;
        if matches!(decode_sim(&bytes), Ok(SimMessage::Reply(_))) {
            break (bytes, from);
        }
    };
    // As if that Reply had been lost: the same registration again, from the same address.
    socket.send_to(&robot("r", 1), handle.addr()).await.unwrap();
    let (again, from) = loop {
        let (bytes, from) = recv_datagram(&socket).await;
        if matches!(decode_sim(&bytes), Ok(SimMessage::Reply(_))) {
            break (bytes, from);
        }
    };
    assert_eq!(again, first);
    assert_eq!(from, port, "from the robot's own socket");
    assert_eq!(handle.counters().repeated_registrations.load(Relaxed), 1);
    // Another address with the same position is still a duplicate.
    let other = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    other.send_to(&robot("r", 1), handle.addr()).await.unwrap();
    let (refusal, _) = recv_datagram(&other).await;
    assert!(matches!(
        decode_sim(&refusal),
        Ok(SimMessage::Reply(Reply::Refused))
    ));
    handle.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_registration_flood_beyond_the_grid_is_refused_and_the_table_stays_bounded() {
    let handle = serve(3, None).await;
    let flooder = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let batch = 50;
    let batches = 60;
    let (mut accepted, mut refused) = (0, 0);
    let mut most_clients = 0;
    for b in 0..batches {
        for k in 0..batch {
            let datagram = robot(&format!("flood{b}-{k}"), (b * batch + k) % 7);
            flooder.send_to(&datagram, handle.addr()).await.unwrap();
        }
        let mut answers = 0;
        while answers < batch {
            let (bytes, _) = recv_datagram(&flooder).await;
            match decode_sim(&bytes) {
                Ok(SimMessage::Reply(Reply::Ok(_))) => accepted += 1,
                Ok(SimMessage::Reply(_)) => refused += 1,
                _ => continue,
            }
            answers += 1;
        }
        most_clients = most_clients.max(handle.counters().clients.load(Relaxed));
    }
    assert_eq!(accepted, 3, "the grid has 3 positions");
    assert_eq!(refused, batch * batches - 3);
    assert!(most_clients <= 3, "clients held: {most_clients}");
    assert_eq!(handle.snapshot().robots.len(), 3);
    let _ = ViewCommand::Start;
    handle.shutdown().await.unwrap();
}
