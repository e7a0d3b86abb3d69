//! UDP helpers of the server tests: an embedded server on 127.0.0.1 port 0, and minimal robot and
//! viewer clients that speak the wire protocol with real datagrams.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::time::Duration;

use ciberrato::protocol::{
    Grid, Lab, Measures, Parameters, Reply, SimMessage, ViewRobot, decode_sim,
};
use ciberrato::sim::server::{ServerConfig, SimHandle, StepMode, spawn};
use ciberrato::sim::{SimConfig, Simulator};
use tokio::net::UdpSocket;

/// A safety net against a hung test, not a way to wait for something.
const RECV_LIMIT: Duration = Duration::from_secs(20);

/// One datagram on `socket` (at most 4096 bytes) and where it came from.
pub async fn recv_datagram(socket: &UdpSocket) -> (Vec<u8>, SocketAddr) {
    let mut buf = vec![0u8; 4096];
    let (len, from) = tokio::time::timeout(RECV_LIMIT, socket.recv_from(&mut buf))
        .await
        .expect("no datagram within the safety limit")
        .expect("recv");
    buf.truncate(len);
    (buf, from)
}

pub fn lockstep(cycle_ms: u64) -> ServerConfig {
    ServerConfig {
        bind: SocketAddr::from(([127, 0, 0, 1], 0)),
        mode: StepMode::Lockstep,
        cycle: Duration::from_millis(cycle_ms),
        // The test peers register one after another before answering anything.
        registrations_wait_for_answers: false,
        ..ServerConfig::default()
    }
}

pub async fn serve(lab: Lab, grid: Grid, params: Parameters, config: ServerConfig) -> SimHandle {
    serve_seeded(lab, grid, params, config, 1).await
}

pub async fn serve_seeded(
    lab: Lab,
    grid: Grid,
    params: Parameters,
    config: ServerConfig,
    seed: u64,
) -> SimHandle {
    let sim = Simulator::new(SimConfig {
        lab,
        grid,
        params,
        seed,
        scoring: 0,
    })
    .expect("simulator");
    spawn(sim, config).await.expect("spawn")
}

/// One client socket, talking to the port its Reply came from.
pub struct Peer {
    pub socket: UdpSocket,
    /// Where to send: the Reply's source port after registration.
    pub server: SocketAddr,
    buf: Vec<u8>,
    /// The server step that registered this robot (its first Measures comes from it).
    pub first_step: u64,
    /// Measures read so far.
    pub received: u64,
}

impl Peer {
    pub async fn new(reception: SocketAddr) -> Peer {
        Peer {
            socket: UdpSocket::bind("127.0.0.1:0").await.expect("bind"),
            server: reception,
            buf: vec![0; 70_000],
            first_step: 0,
            received: 0,
        }
    }

    /// Send `xml` to the reception port and wait for the Reply; on Ok, talk to its port from now on.
    pub async fn register(reception: SocketAddr, xml: &str) -> (Peer, Reply, SocketAddr) {
        let mut peer = Peer::new(reception).await;
        peer.socket
            .send_to(xml.as_bytes(), reception)
            .await
            .expect("send");
        let (message, from) = peer.recv_from().await;
        let SimMessage::Reply(reply) = message else {
            panic!("expected a Reply, got {message:?}");
        };
        if matches!(reply, Reply::Ok(_)) {
            peer.server = from;
        }
        (peer, reply, from)
    }

    pub async fn robot(handle: &SimHandle, name: &str, id: u32) -> Peer {
        let xml = format!("<Robot Name=\"{name}\" Id=\"{id}\"/>");
        let (mut peer, reply, _) = Peer::register(handle.addr(), &xml).await;
        assert!(matches!(reply, Reply::Ok(_)), "{name} refused");
        // The step that sent the Reply is already counted when the Reply arrives.
        peer.first_step = handle.counters().steps.load(Ordering::SeqCst);
        peer
    }

    pub async fn view(reception: SocketAddr) -> Peer {
        let (peer, reply, _) = Peer::register(reception, "<View/>").await;
        assert!(matches!(reply, Reply::Ok(_)));
        peer
    }

    pub async fn recv_raw(&mut self) -> (Vec<u8>, SocketAddr) {
        let (len, from) = tokio::time::timeout(RECV_LIMIT, self.socket.recv_from(&mut self.buf))
            .await
            .expect("no datagram within the safety limit")
            .expect("recv");
        (self.buf[..len].to_vec(), from)
    }

    pub async fn recv_from(&mut self) -> (SimMessage, SocketAddr) {
        let (bytes, from) = self.recv_raw().await;
        let message = decode_sim(&bytes)
            .unwrap_or_else(|e| panic!("undecodable {:?}: {e}", String::from_utf8_lossy(&bytes)));
        (message, from)
    }

    pub async fn recv(&mut self) -> SimMessage {
        self.recv_from().await.0
    }

    /// Whatever is already queued on the socket, without waiting.
    pub fn try_recv(&mut self) -> Option<SimMessage> {
        let (len, _) = self.socket.try_recv_from(&mut self.buf).ok()?;
        decode_sim(&self.buf[..len]).ok()
    }

    pub async fn measures(&mut self) -> Measures {
        match self.recv().await {
            SimMessage::Measures(m) => {
                self.received += 1;
                *m
            }
            other => panic!("expected Measures, got {other:?}"),
        }
    }

    /// The next viewer Robot message (skipping other view traffic).
    pub async fn view_robot(&mut self) -> ViewRobot {
        loop {
            if let SimMessage::ViewRobot(r) = self.recv().await {
                return *r;
            }
        }
    }

    pub async fn send(&self, text: &str) {
        self.socket
            .send_to(text.as_bytes(), self.server)
            .await
            .expect("send");
    }

    pub async fn send_bytes(&self, bytes: &[u8], to: SocketAddr) {
        self.socket.send_to(bytes, to).await.expect("send");
    }

    /// Answer with no change (keeps a lockstep server stepping).
    pub async fn idle(&self) {
        self.send("<Actions/>").await;
    }
}

/// Read every Measures the robots were sent so far (one per step since each registered), so
/// that they are all at the latest step. Call it while no step can run (nobody has answered and
/// the lockstep deadline is far away). Returns each robot's latest Measures.
pub async fn drain(handle: &SimHandle, robots: &mut [&mut Peer]) -> Vec<Measures> {
    let steps = handle.counters().steps.load(Ordering::SeqCst);
    let mut latest = Vec::new();
    for robot in robots.iter_mut() {
        let due = steps + 1 - robot.first_step;
        assert!(robot.received < due, "robot has nothing left to read");
        let mut m = robot.measures().await;
        while robot.received < due {
            m = robot.measures().await;
        }
        latest.push(m);
    }
    latest
}
