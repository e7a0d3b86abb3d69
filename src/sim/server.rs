//! The embedded simulator's UDP server: the reference's sockets and timing around the step engine.
//!
//! Like the reference, it has one reception socket (port 6000 unless told otherwise) and gives
//! every registering client a socket of its own, from which the Reply and everything after it is
//! sent. Unlike the reference, a client socket accepts datagrams only from the address that
//! registered it, and it binds to 127.0.0.1 unless configured otherwise.
//!
//! Two ways to keep time:
//! * [`StepMode::RealTime`]: one step every CycleTime, never waiting for robots; a late tick is
//!   not made up (like the reference's timer);
//! * [`StepMode::Lockstep`]: the next step runs as soon as every robot that was sent Measures has
//!   answered (or after CycleTime at the latest), so a run costs CPU time, not wall time.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use tokio::time::{Instant, MissedTickBehavior};
use tokio_util::sync::CancellationToken;

use super::{ClientToken, RegistrationOutcome, RobotSnapshot, SimState, Simulator};
use crate::protocol::{
    MAX_CLIENT_DATAGRAM, MAX_SIM_DATAGRAM, MAX_VIEW_COMMAND, Registration, Reply, SimMessage,
    decode_actions, decode_registration, decode_view_command, encode_measures, encode_sim,
    encode_view_robot,
};

/// How the server keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepMode {
    RealTime,
    Lockstep,
}

/// Server settings; the world and its parameters are in the [`Simulator`].
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// Reception address (default 127.0.0.1:6000). Client sockets bind to the same IP, port 0.
    pub bind: SocketAddr,
    pub mode: StepMode,
    /// The real-time period, and the longest a lockstep step waits for answers.
    pub cycle: Duration,
    /// Start by itself once this many robots are registered.
    pub autostart: Option<usize>,
    /// Print the reference's `NAME has been registered` / `NAME has been refused` lines.
    pub announce: bool,
    /// Registrations handled per step at most; the rest wait (bounds sockets under a flood).
    pub max_registrations_per_step: usize,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], crate::protocol::DEFAULT_PORT)),
            mode: StepMode::RealTime,
            cycle: Duration::from_millis(50),
            autostart: None,
            announce: false,
            max_registrations_per_step: 64,
        }
    }
}

/// Why the server could not run.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    #[error("cannot bind {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("network error: {0}")]
    Io(#[from] std::io::Error),
}

/// Counters of a server run.
#[derive(Debug, Default)]
pub struct ServerCounters {
    pub steps: AtomicU64,
    pub datagrams_in: AtomicU64,
    /// Datagrams that failed to decode (registrations, actions, viewer commands).
    pub bad_datagrams: AtomicU64,
    /// Datagrams to a client socket from an address other than the one that registered it.
    pub strangers_dropped: AtomicU64,
    /// Datagrams longer than the reference reads (1023 bytes, 63 for viewers).
    pub oversized: AtomicU64,
    /// Datagrams dropped because the server's inbound queue was full.
    pub overflow_dropped: AtomicU64,
    /// Lockstep steps that ran on the CycleTime deadline because an answer was missing.
    pub lockstep_timeouts: AtomicU64,
    /// Repeated registrations of an accepted robot (same address, name and position) answered
    /// with its Reply again.
    pub repeated_registrations: AtomicU64,
    /// Clients the server holds after the latest step (robots, viewers); bounded by the grid
    /// and the viewers, whatever a registration flood sends.
    pub clients: AtomicU64,
}

/// What the server knows after each step.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    pub time: u32,
    pub state: Option<SimState>,
    pub robots: Vec<RobotSnapshot>,
}

/// A running embedded simulator.
pub struct SimHandle {
    addr: SocketAddr,
    shutdown: CancellationToken,
    snapshot: watch::Receiver<Snapshot>,
    counters: Arc<ServerCounters>,
    task: JoinHandle<Result<(), ServerError>>,
}

impl SimHandle {
    /// The reception address clients register at.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The state after the latest step.
    pub fn snapshot(&self) -> Snapshot {
        self.snapshot.borrow().clone()
    }

    /// A receiver that sees every new snapshot.
    pub fn watch(&self) -> watch::Receiver<Snapshot> {
        self.snapshot.clone()
    }

    pub fn counters(&self) -> &ServerCounters {
        &self.counters
    }

    /// A token that stops the server when cancelled.
    pub fn shutdown_token(&self) -> CancellationToken {
        self.shutdown.clone()
    }

    /// Stop the server and wait for it; its sockets are closed when this returns.
    pub async fn shutdown(self) -> Result<(), ServerError> {
        self.shutdown.cancel();
        match self.task.await {
            Ok(result) => result,
            Err(join) => Err(ServerError::Io(std::io::Error::other(join.to_string()))),
        }
    }
}

/// Bind the reception socket and run the server in a task of its own.
pub async fn spawn(sim: Simulator, config: ServerConfig) -> Result<SimHandle, ServerError> {
    let reception = UdpSocket::bind(config.bind)
        .await
        .map_err(|source| ServerError::Bind {
            addr: config.bind,
            source,
        })?;
    let addr = reception.local_addr()?;
    let shutdown = CancellationToken::new();
    let (snapshot_tx, snapshot) = watch::channel(Snapshot::default());
    let counters = Arc::new(ServerCounters::default());
    let task = tokio::spawn(run(
        sim,
        reception,
        config,
        shutdown.clone(),
        snapshot_tx,
        counters.clone(),
    ));
    Ok(SimHandle {
        addr,
        shutdown,
        snapshot,
        counters,
        task,
    })
}

enum Inbound {
    Registration { bytes: Vec<u8>, from: SocketAddr },
    Client { token: ClientToken, bytes: Vec<u8> },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Pending,
    Robot(u32),
    View,
    Panel,
}

struct Client {
    socket: Arc<UdpSocket>,
    addr: SocketAddr,
    name: String,
    role: Role,
    reader: Option<JoinHandle<()>>,
    /// The encoded Reply this robot was accepted with, sent again if its registration repeats.
    reply: Option<Vec<u8>>,
}

impl Drop for Client {
    fn drop(&mut self) {
        if let Some(reader) = self.reader.take() {
            reader.abort();
        }
    }
}

const INBOUND_QUEUE: usize = 4096;

fn read_datagrams(
    socket: Arc<UdpSocket>,
    expected: Option<SocketAddr>,
    token: ClientToken,
    tx: mpsc::Sender<Inbound>,
    counters: Arc<ServerCounters>,
) -> JoinHandle<()> {
    tokio::spawn(async move {
        // One byte more than the largest datagram anyone sends, so oversize is detectable.
        let mut buf = vec![0u8; MAX_SIM_DATAGRAM + 1];
        loop {
            let Ok((len, from)) = socket.recv_from(&mut buf).await else {
                // ICMP "port unreachable" from a vanished client surfaces as an error; keep going.
                tokio::task::yield_now().await;
                continue;
            };
            counters.datagrams_in.fetch_add(1, Ordering::Relaxed);
            let message = match expected {
                Some(addr) if from != addr => {
                    counters.strangers_dropped.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                Some(_) => Inbound::Client {
                    token,
                    bytes: buf[..len].to_vec(),
                },
                None => Inbound::Registration {
                    bytes: buf[..len].to_vec(),
                    from,
                },
            };
            if tx.try_send(message).is_err() {
                counters.overflow_dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    })
}

async fn send_bytes(clients: &HashMap<ClientToken, Client>, token: ClientToken, bytes: &[u8]) {
    if let Some(client) = clients.get(&token) {
        // A vanished client is not an error of the server; the reference never drops clients.
        let _ = client.socket.send_to(bytes, client.addr).await;
    }
}

/// The reference reads at most `limit` bytes of a datagram; the rest is lost.
fn truncated<'a>(bytes: &'a [u8], limit: usize, counters: &ServerCounters) -> &'a [u8] {
    if bytes.len() > limit {
        counters.oversized.fetch_add(1, Ordering::Relaxed);
        &bytes[..limit]
    } else {
        bytes
    }
}

struct Server {
    sim: Simulator,
    config: ServerConfig,
    clients: HashMap<ClientToken, Client>,
    next_token: ClientToken,
    /// Robots that were sent Measures in the latest step, by id → token.
    awaited: Vec<u32>,
    robot_tokens: HashMap<u32, ClientToken>,
    tx: mpsc::Sender<Inbound>,
    counters: Arc<ServerCounters>,
    out: Vec<u8>,
    pending_registrations: usize,
    replies: Vec<(ClientToken, RegistrationOutcome)>,
    viewers: Vec<ClientToken>,
}

/// Run the server on an already bound reception socket until `shutdown` is cancelled.
pub async fn run(
    sim: Simulator,
    reception: UdpSocket,
    config: ServerConfig,
    shutdown: CancellationToken,
    snapshot: watch::Sender<Snapshot>,
    counters: Arc<ServerCounters>,
) -> Result<(), ServerError> {
    let (tx, mut rx) = mpsc::channel(INBOUND_QUEUE);
    let reception = Arc::new(reception);
    let reception_reader = read_datagrams(reception, None, 0, tx.clone(), counters.clone());
    let mut server = Server {
        sim,
        config,
        clients: HashMap::new(),
        next_token: 1,
        awaited: Vec::new(),
        robot_tokens: HashMap::new(),
        tx,
        counters,
        out: Vec::with_capacity(MAX_SIM_DATAGRAM),
        pending_registrations: 0,
        replies: Vec::new(),
        viewers: Vec::new(),
    };
    let mut ticker = tokio::time::interval(server.config.cycle);
    ticker.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let mut deadline = Instant::now() + server.config.cycle;
    let result = loop {
        let lockstep = server.config.mode == StepMode::Lockstep;
        tokio::select! {
            biased;
            _ = shutdown.cancelled() => break Ok(()),
            inbound = rx.recv() => {
                let Some(inbound) = inbound else { break Ok(()) };
                server.accept(inbound).await;
                // Take everything already queued before deciding to step.
                while let Ok(more) = rx.try_recv() {
                    server.accept(more).await;
                }
                if lockstep && server.lockstep_ready() {
                    server.step(&snapshot).await;
                    deadline = Instant::now() + server.config.cycle;
                }
            }
            _ = ticker.tick(), if !lockstep => server.step(&snapshot).await,
            _ = tokio::time::sleep_until(deadline), if lockstep => {
                if !server.awaited.is_empty() {
                    server.counters.lockstep_timeouts.fetch_add(1, Ordering::Relaxed);
                }
                server.step(&snapshot).await;
                deadline = Instant::now() + server.config.cycle;
            }
        }
    };
    reception_reader.abort();
    result
}

impl Server {
    fn lockstep_ready(&self) -> bool {
        if self.pending_registrations > 0 {
            return true;
        }
        !self.awaited.is_empty() && self.awaited.iter().all(|id| self.sim.pending_actions(*id))
    }

    async fn accept(&mut self, inbound: Inbound) {
        match inbound {
            Inbound::Registration { bytes, from } => {
                if self.pending_registrations >= self.config.max_registrations_per_step {
                    self.counters
                        .overflow_dropped
                        .fetch_add(1, Ordering::Relaxed);
                    return;
                }
                let bytes = truncated(&bytes, MAX_CLIENT_DATAGRAM, &self.counters);
                let registration = match decode_registration(bytes) {
                    Ok(r) => r,
                    Err(e) => {
                        self.counters.bad_datagrams.fetch_add(1, Ordering::Relaxed);
                        tracing::warn!(%from, error = %e, "registration dropped");
                        return;
                    }
                };
                if self.repeat_reply(&registration, from).await {
                    return;
                }
                let bind = SocketAddr::new(self.config.bind.ip(), 0);
                let socket = match UdpSocket::bind(bind).await {
                    Ok(s) => Arc::new(s),
                    Err(e) => {
                        tracing::error!(error = %e, "cannot open a client socket");
                        return;
                    }
                };
                let token = self.next_token;
                self.next_token += 1;
                let name = match &registration {
                    Registration::Robot(r) => r.name.clone(),
                    Registration::RobotBeacon { name, .. } => name.clone(),
                    Registration::View => "Viewer".into(),
                    Registration::Panel => "Panel".into(),
                };
                self.clients.insert(
                    token,
                    Client {
                        socket,
                        addr: from,
                        name,
                        role: Role::Pending,
                        reader: None,
                        reply: None,
                    },
                );
                if self.config.announce {
                    match &registration {
                        Registration::View => println!("Viewer is requesting registration"),
                        Registration::Panel => println!("Panel is requesting registration"),
                        _ => println!("Robot is requesting registration"),
                    }
                }
                self.pending_registrations += 1;
                self.sim.queue_registration(token, registration);
            }
            Inbound::Client { token, bytes } => {
                let Some(client) = self.clients.get(&token) else {
                    return;
                };
                match client.role {
                    Role::Robot(id) => {
                        let bytes = truncated(&bytes, MAX_CLIENT_DATAGRAM, &self.counters);
                        match decode_actions(bytes) {
                            Ok(actions) => self.sim.queue_actions(id, actions),
                            Err(e) => {
                                self.counters.bad_datagrams.fetch_add(1, Ordering::Relaxed);
                                tracing::warn!(robot = id, error = %e, "actions dropped");
                                self.sim.queue_bad_actions(id);
                            }
                        }
                    }
                    Role::View => {
                        let bytes = truncated(&bytes, MAX_VIEW_COMMAND, &self.counters);
                        match decode_view_command(bytes) {
                            Ok(command) => self.sim.queue_view_command(token, command),
                            Err(e) => {
                                self.counters.bad_datagrams.fetch_add(1, Ordering::Relaxed);
                                tracing::warn!(viewer = token, error = %e, "view command dropped");
                            }
                        }
                    }
                    Role::Panel | Role::Pending => {}
                }
            }
        }
    }

    async fn send_to(&mut self, token: ClientToken, message: &SimMessage) {
        self.out.clear();
        encode_sim(message, &mut self.out);
        send_bytes(&self.clients, token, &self.out).await;
    }

    async fn step(&mut self, snapshot: &watch::Sender<Snapshot>) {
        self.pending_registrations = 0;
        self.sim.step();
        self.counters.steps.fetch_add(1, Ordering::Relaxed);

        // Registrations are rare: take them out of the output before borrowing the rest.
        let replies = std::mem::take(&mut self.replies);
        let mut replies = replies;
        replies.clear();
        replies.extend(self.sim.last_output().replies.iter().cloned());
        for (token, outcome) in replies.drain(..) {
            match outcome {
                RegistrationOutcome::Accepted { robot_id, reply } => {
                    self.enrol(token, Role::Robot(robot_id));
                    self.robot_tokens.insert(robot_id, token);
                    if self.config.announce
                        && let Some(client) = self.clients.get(&token)
                    {
                        println!("{} has been registered", client.name);
                    }
                    self.send_to(token, &SimMessage::Reply(reply)).await;
                    if let Some(client) = self.clients.get_mut(&token) {
                        client.reply = Some(self.out.clone());
                    }
                }
                RegistrationOutcome::AcceptedView { reply } => {
                    // Panels get the Reply and nothing else (spec §1.3).
                    let panel = self.clients.get(&token).is_some_and(|c| c.name == "Panel");
                    self.enrol(token, if panel { Role::Panel } else { Role::View });
                    if self.config.announce {
                        println!(
                            "{} has been registered",
                            if panel { "Panel" } else { "Viewer" }
                        );
                    }
                    self.send_to(token, &SimMessage::Reply(reply)).await;
                }
                RegistrationOutcome::Refused { name } => {
                    if self.config.announce {
                        println!("{name} has been refused");
                    }
                    self.send_to(token, &SimMessage::Reply(Reply::Refused))
                        .await;
                    self.clients.remove(&token);
                }
            }
        }
        self.replies = replies;

        let output = self.sim.last_output();
        self.awaited.clear();
        for (robot_id, m) in &output.measures {
            let Some(&token) = self.robot_tokens.get(robot_id) else {
                continue;
            };
            self.awaited.push(*robot_id);
            self.out.clear();
            encode_measures(m, &mut self.out);
            send_bytes(&self.clients, token, &self.out).await;
        }
        self.viewers.clear();
        self.viewers.extend(
            self.clients
                .iter()
                .filter(|(_, c)| c.role == Role::View)
                .map(|(t, _)| *t),
        );
        if !self.viewers.is_empty() {
            for robot in &output.view_robots {
                self.out.clear();
                encode_view_robot(robot, &mut self.out);
                for viewer in &self.viewers {
                    send_bytes(&self.clients, *viewer, &self.out).await;
                }
            }
        }
        for (token, answer) in &output.view_answers {
            self.out.clear();
            encode_sim(answer, &mut self.out);
            send_bytes(&self.clients, *token, &self.out).await;
        }
        let restarted = output.restarted_viewers.clone();
        for token in restarted {
            self.send_to(token, &SimMessage::Restart).await;
            self.clients.remove(&token);
        }

        // Robots the simulator no longer has (after a Reset) lose their sockets.
        if self.robot_tokens.len() != self.sim.robots().count() {
            let live: Vec<u32> = self.sim.robots().map(|r| r.id).collect();
            let gone: Vec<u32> = self
                .robot_tokens
                .keys()
                .copied()
                .filter(|id| !live.contains(id))
                .collect();
            for id in gone {
                if let Some(token) = self.robot_tokens.remove(&id) {
                    self.clients.remove(&token);
                }
            }
        }

        if let Some(n) = self.config.autostart
            && self.sim.state() == SimState::Stopped
            && self.robot_tokens.len() >= n
        {
            self.sim.start();
        }

        self.counters
            .clients
            .store(self.client_count() as u64, Ordering::Relaxed);
        let time = self.sim.time();
        let state = self.sim.state();
        let sim = &self.sim;
        snapshot.send_modify(|s| {
            s.time = time;
            s.state = Some(state);
            s.robots.clear();
            s.robots.extend(sim.robots());
        });
    }

    /// A robot whose Reply was lost registers again from the same address with the same name
    /// and position: it gets the same Reply again, from its socket (the reference refuses it as
    /// a duplicate, which loses the robot). Returns whether the registration was such a repeat.
    async fn repeat_reply(&mut self, registration: &Registration, from: SocketAddr) -> bool {
        let Registration::Robot(robot) = registration else {
            return false;
        };
        let Some(client) = self.clients.values().find(|c| {
            c.addr == from
                && c.name == robot.name
                && matches!(c.role, Role::Robot(id) if robot.id == 0 || robot.id == id)
        }) else {
            return false;
        };
        if let Some(reply) = &client.reply {
            self.counters
                .repeated_registrations
                .fetch_add(1, Ordering::Relaxed);
            let _ = client.socket.send_to(reply, client.addr).await;
        }
        true
    }

    /// Clients (robots, viewers, registrations waiting for their step) the server holds.
    fn client_count(&self) -> usize {
        self.clients.len()
    }

    fn enrol(&mut self, token: ClientToken, role: Role) {
        let tx = self.tx.clone();
        let counters = self.counters.clone();
        if let Some(client) = self.clients.get_mut(&token) {
            client.role = role;
            client.reader = Some(read_datagrams(
                client.socket.clone(),
                Some(client.addr),
                token,
                tx,
                counters,
            ));
        }
    }
}
