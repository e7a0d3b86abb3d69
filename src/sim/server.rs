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
//!
//! The hot path has no task hops: the server task polls the reception socket and every client
//! socket itself (readiness-based, one `recvfrom` per datagram) and sends with a plain
//! non-blocking `sendto` on a duplicate of the client's socket, reusing one output buffer.
//! A send that would block is dropped and counted (UDP, like the reference, never retries).
//!
//! With [`ServerConfig::log`] set, the `--log` file of spec §8.7 is written (see [`super::log`]).

use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tokio::time::{Instant, MissedTickBehavior};
use tokio_util::sync::CancellationToken;

use super::log::{LogError, SimLog};
use super::{
    ClientToken, RegistrationOutcome, RobotSnapshot, SimState, Simulator, TrajectoryPoint,
    TrajectoryRecorder,
};
use crate::protocol::{
    MAX_SIM_DATAGRAM, Reply, SimMessage, encode_measures, encode_sim, encode_view_robot,
};

mod inbound;

/// How the server keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepMode {
    RealTime,
    Lockstep,
}

/// The shortest cycle the server keeps.
pub const MIN_CYCLE: Duration = Duration::from_millis(1);

/// Server settings; the world and its parameters are in the [`Simulator`].
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// Reception address (default 127.0.0.1:6000). Client sockets bind to the same IP, port 0.
    pub bind: SocketAddr,
    pub mode: StepMode,
    /// The real-time period, and the longest a lockstep step waits for answers; at least
    /// [`MIN_CYCLE`] (a shorter one, zero included, runs at that).
    pub cycle: Duration,
    /// Start by itself once this many robots are registered.
    pub autostart: Option<usize>,
    /// Print the reference's `NAME has been registered` / `NAME has been refused` lines.
    pub announce: bool,
    /// Registrations handled per step at most; the rest wait (bounds sockets under a flood).
    pub max_registrations_per_step: usize,
    /// Write the reference's log file (spec §8.7) here; it is created when the server spawns.
    pub log: Option<PathBuf>,
    /// Keep every robot's true pose of every running step ([`SimHandle::trajectories`]).
    pub record_trajectories: bool,
    /// Where the MAPPING and PLANNING modes write their map file (`mapping.out`,
    /// `planning.out`) at the first running step; the working directory, like the reference.
    pub map_dir: PathBuf,
    /// Lockstep: a pending registration waits (up to `cycle`) for the registered robots'
    /// answers like any step. Stepping over a robot that has not answered yet leaves its answer
    /// queued for the step after, and the robot one step behind from then on, so a team run
    /// would depend on when its robots registered. Off, a registration steps at once (clients
    /// that register one after another without answering are not kept waiting).
    pub registrations_wait_for_answers: bool,
    /// Viewers and panels at most; further View/Panel registrations are dropped and counted
    /// (the reference keeps every viewer forever, so a flood would grow without bound).
    pub max_viewers: usize,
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
            log: None,
            record_trajectories: false,
            map_dir: PathBuf::from("."),
            registrations_wait_for_answers: true,
            max_viewers: 64,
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
    #[error(transparent)]
    Log(#[from] LogError),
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
    /// Registrations dropped because this step already had `max_registrations_per_step`.
    pub overflow_dropped: AtomicU64,
    /// View and Panel registrations dropped because `max_viewers` were registered.
    pub viewers_dropped: AtomicU64,
    /// Datagrams the server could not send (socket buffer full or a network error).
    pub send_errors: AtomicU64,
    /// Lockstep steps that ran on the CycleTime deadline because an answer was missing.
    pub lockstep_timeouts: AtomicU64,
    /// Repeated registrations of an accepted robot (same address, name and position) answered
    /// with its Reply again.
    pub repeated_registrations: AtomicU64,
    /// Clients the server holds after the latest step (robots, viewers); bounded by the grid
    /// and the viewers, whatever a registration flood sends.
    pub clients: AtomicU64,
    /// Actions that arrived after the step they were meant for, by robot id (see
    /// [`ServerCounters::late_actions_of`]).
    pub late_actions: std::sync::Mutex<HashMap<u32, u64>>,
}

impl ServerCounters {
    /// Actions of robot `id` that arrived after the step they were meant for. The k-th Actions
    /// of a robot is taken to answer the k-th Measures it was sent, and is late when Measures
    /// of a later step had already been sent when it arrived. Exact for a client that answers
    /// every Measures once (as `ciberrato stress` does).
    pub fn late_actions_of(&self, id: u32) -> u64 {
        let late = self.late_actions.lock().unwrap_or_else(|e| e.into_inner());
        late.get(&id).copied().unwrap_or(0)
    }
}

/// Per robot: Measures sent and Actions received, to tell late Actions.
#[derive(Debug, Default, Clone, Copy)]
struct AnswerCount {
    measures_sent: u64,
    actions_in: u64,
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
    recorder: Option<Arc<Mutex<TrajectoryRecorder>>>,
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

    /// Every robot's true trajectory so far, by robot id (empty unless
    /// `ServerConfig::record_trajectories`).
    pub fn trajectories(&self) -> Vec<(u32, Vec<TrajectoryPoint>)> {
        self.recorder
            .as_ref()
            .and_then(|r| r.lock().ok().map(|r| r.tracks().to_vec()))
            .unwrap_or_default()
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
    let log = match &config.log {
        Some(path) => Some(SimLog::create_now(
            path,
            sim.params(),
            sim.lab(),
            sim.grid(),
        )?),
        None => None,
    };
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
    let recorder = config
        .record_trajectories
        .then(|| Arc::new(Mutex::new(TrajectoryRecorder::default())));
    let task = tokio::spawn(run(
        sim,
        reception,
        config,
        Records {
            log,
            recorder: recorder.clone(),
        },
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
        recorder,
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Pending,
    Robot(u32),
    View,
    Panel,
}

struct Client {
    /// Registered with the runtime, for readiness and receiving.
    socket: UdpSocket,
    /// The same socket (a duplicate descriptor), for immediate non-blocking sends.
    sender: std::net::UdpSocket,
    addr: SocketAddr,
    name: String,
    role: Role,
    /// The encoded Reply this robot was accepted with, sent again if its registration repeats.
    reply: Option<Vec<u8>>,
}

fn bump(counter: &AtomicU64) {
    counter.fetch_add(1, Ordering::Relaxed);
}

struct Server {
    sim: Simulator,
    config: ServerConfig,
    reception: UdpSocket,
    clients: HashMap<ClientToken, Client>,
    next_token: ClientToken,
    /// Robots that were sent Measures in the latest step.
    awaited: Vec<u32>,
    robot_tokens: HashMap<u32, ClientToken>,
    counters: Arc<ServerCounters>,
    /// Receive buffer: one byte more than anyone may send, so oversize is detectable.
    inbuf: Vec<u8>,
    out: Vec<u8>,
    pending_registrations: usize,
    replies: Vec<(ClientToken, RegistrationOutcome)>,
    viewers: Vec<ClientToken>,
    poll_order: Vec<ClientToken>,
    log: Option<SimLog>,
    recorder: Option<Arc<Mutex<TrajectoryRecorder>>>,
    answers: HashMap<u32, AnswerCount>,
}

enum Event {
    Shutdown,
    Inbound,
    Tick,
}

/// What a run writes down besides its datagrams.
struct Records {
    log: Option<SimLog>,
    recorder: Option<Arc<Mutex<TrajectoryRecorder>>>,
}

/// Serve until `shutdown` is cancelled: step on the clock or in lockstep, and close the log.
async fn run(
    sim: Simulator,
    reception: UdpSocket,
    config: ServerConfig,
    Records { log, recorder }: Records,
    shutdown: CancellationToken,
    snapshot: watch::Sender<Snapshot>,
    counters: Arc<ServerCounters>,
) -> Result<(), ServerError> {
    let lockstep = config.mode == StepMode::Lockstep;
    let cycle = config.cycle.max(MIN_CYCLE);
    let mut server = Server {
        sim,
        config,
        reception,
        clients: HashMap::new(),
        next_token: 1,
        awaited: Vec::new(),
        robot_tokens: HashMap::new(),
        counters,
        inbuf: vec![0u8; MAX_SIM_DATAGRAM + 1],
        out: Vec::with_capacity(MAX_SIM_DATAGRAM),
        pending_registrations: 0,
        replies: Vec::new(),
        viewers: Vec::new(),
        poll_order: Vec::new(),
        log,
        recorder,
        answers: HashMap::new(),
    };
    let mut ticker = tokio::time::interval(cycle);
    ticker.set_missed_tick_behavior(MissedTickBehavior::Skip);
    let deadline = tokio::time::sleep(cycle);
    tokio::pin!(deadline);
    let cancelled = shutdown.cancelled();
    tokio::pin!(cancelled);
    loop {
        let event = tokio::select! {
            biased;
            _ = &mut cancelled => Event::Shutdown,
            _ = std::future::poll_fn(|cx| server.poll_inbound(cx)) => Event::Inbound,
            _ = ticker.tick(), if !lockstep => Event::Tick,
            _ = &mut deadline, if lockstep => Event::Tick,
        };
        match event {
            Event::Shutdown => break,
            Event::Inbound => {
                if lockstep && server.lockstep_ready() {
                    server.step(&snapshot);
                    deadline.as_mut().reset(Instant::now() + cycle);
                }
            }
            Event::Tick => {
                if lockstep {
                    if !server.awaited.is_empty() {
                        bump(&server.counters.lockstep_timeouts);
                    }
                    deadline.as_mut().reset(Instant::now() + cycle);
                }
                server.step(&snapshot);
            }
        }
    }
    server.close_log();
    Ok(())
}

impl Server {
    fn lockstep_ready(&self) -> bool {
        let answered =
            !self.awaited.is_empty() && self.awaited.iter().all(|id| self.sim.pending_actions(*id));
        if self.pending_registrations == 0 {
            return answered;
        }
        answered || self.awaited.is_empty() || !self.config.registrations_wait_for_answers
    }

    fn send_out(&self, token: ClientToken) {
        send_bytes(&self.clients, &self.counters, token, &self.out);
    }

    fn send_message(&mut self, token: ClientToken, message: &SimMessage) {
        self.out.clear();
        encode_sim(message, &mut self.out);
        self.send_out(token);
    }

    /// One step of the simulator and everything it sends: replies, Measures, views, viewer
    /// answers and restarts; then sockets of robots that are gone are closed, the run may
    /// start by itself, and the snapshot is published.
    fn step(&mut self, snapshot: &watch::Sender<Snapshot>) {
        self.pending_registrations = 0;
        self.log_step();
        self.sim.step();
        bump(&self.counters.steps);
        self.answer_registrations();
        self.write_map_file();
        self.send_measures();
        self.send_views();
        self.restart_viewers();
        self.forget_gone_robots();
        if let Some(n) = self.config.autostart
            && self.sim.state() == SimState::Stopped
            && self.robot_tokens.len() >= n
        {
            self.sim.start();
        }
        if self.sim.state() == SimState::Finished {
            // The reference closes its log when the run finishes.
            self.close_log();
        }
        self.publish(snapshot);
    }

    /// The log's record of a running step, written before the step runs.
    fn log_step(&mut self) {
        if self.sim.state() == SimState::Running
            && let Some(log) = &mut self.log
        {
            let output = self.sim.last_output();
            if let Err(e) = log.write_step(self.sim.time(), self.sim.robots(), &output.measures) {
                tracing::error!(error = %e, "log abandoned");
                self.log = None;
            }
        }
    }

    fn answer_registrations(&mut self) {
        // Registrations are rare: take them out of the output before borrowing the rest.
        let mut replies = std::mem::take(&mut self.replies);
        replies.clear();
        replies.extend(self.sim.last_output().replies.iter().cloned());
        for (token, outcome) in replies.drain(..) {
            self.answer_registration(token, outcome);
        }
        self.replies = replies;
    }

    fn write_map_file(&self) {
        if let Some((name, text)) = &self.sim.last_output().map_file {
            let path = self.config.map_dir.join(name);
            if let Err(e) = std::fs::write(&path, text) {
                tracing::error!(error = %e, path = %path.display(), "cannot write the map file");
            }
        }
    }

    /// Every robot's Measures from its socket; the robots sent one are awaited.
    fn send_measures(&mut self) {
        let output = self.sim.last_output();
        self.awaited.clear();
        for (robot_id, m) in &output.measures {
            let Some(&token) = self.robot_tokens.get(robot_id) else {
                continue;
            };
            self.awaited.push(*robot_id);
            self.answers.entry(*robot_id).or_default().measures_sent += 1;
            self.out.clear();
            encode_measures(m, &mut self.out);
            send_bytes(&self.clients, &self.counters, token, &self.out);
        }
    }

    /// Every robot's view to every viewer, then the Lab and Grid answers.
    fn send_views(&mut self) {
        let output = self.sim.last_output();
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
                    send_bytes(&self.clients, &self.counters, *viewer, &self.out);
                }
            }
        }
        for (token, answer) in &output.view_answers {
            self.out.clear();
            encode_sim(answer, &mut self.out);
            send_bytes(&self.clients, &self.counters, *token, &self.out);
        }
    }

    /// Viewers of a Reset get `<Restart/>` and are forgotten.
    fn restart_viewers(&mut self) {
        let output = self.sim.last_output();
        if !output.restarted_viewers.is_empty() {
            let restarted = output.restarted_viewers.clone();
            for token in restarted {
                self.send_message(token, &SimMessage::Restart);
                self.clients.remove(&token);
            }
        }
    }

    /// Robots the simulator no longer has (after a Reset) lose their sockets.
    fn forget_gone_robots(&mut self) {
        if self.robot_tokens.len() != self.sim.robot_count() {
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
    }

    /// The counters, the trajectories and the snapshot after the step.
    fn publish(&self, snapshot: &watch::Sender<Snapshot>) {
        self.counters
            .clients
            .store(self.clients.len() as u64, Ordering::Relaxed);
        let time = self.sim.time();
        let state = self.sim.state();
        let sim = &self.sim;
        if state == SimState::Running
            && let Some(mut recorder) = self.recorder.as_ref().and_then(|r| r.lock().ok())
        {
            recorder.record(time, sim.robots());
        }
        snapshot.send_modify(|s| {
            s.time = time;
            s.state = Some(state);
            sim.write_robots(&mut s.robots);
        });
    }

    fn answer_registration(&mut self, token: ClientToken, outcome: RegistrationOutcome) {
        match outcome {
            RegistrationOutcome::Accepted { robot_id, reply } => {
                self.enrol(token, Role::Robot(robot_id));
                self.robot_tokens.insert(robot_id, token);
                self.answers.insert(robot_id, AnswerCount::default());
                if self.config.announce
                    && let Some(client) = self.clients.get(&token)
                {
                    println!("{} has been registered", client.name);
                }
                self.send_message(token, &SimMessage::Reply(reply));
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
                self.send_message(token, &SimMessage::Reply(reply));
            }
            RegistrationOutcome::Refused { name } => {
                if self.config.announce {
                    println!("{name} has been refused");
                }
                self.send_message(token, &SimMessage::Reply(Reply::Refused));
                self.clients.remove(&token);
            }
        }
    }

    fn enrol(&mut self, token: ClientToken, role: Role) {
        if let Some(client) = self.clients.get_mut(&token) {
            client.role = role;
        }
    }

    fn close_log(&mut self) {
        if let Some(log) = self.log.take() {
            let path = log.path().display().to_string();
            if let Err(e) = log.close() {
                tracing::error!(error = %e, path, "cannot close the log");
            }
        }
    }
}

fn send_bytes(
    clients: &HashMap<ClientToken, Client>,
    counters: &ServerCounters,
    token: ClientToken,
    bytes: &[u8],
) {
    if let Some(client) = clients.get(&token)
        && client.sender.send_to(bytes, client.addr).is_err()
    {
        // A vanished client is not an error of the server; the reference never drops clients.
        bump(&counters.send_errors);
    }
}
