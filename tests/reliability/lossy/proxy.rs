//! A lossy UDP proxy on loopback, for testing a team on a bad network: it sits between clients
//! and a simulator's reception port and drops, duplicates, delays and reorders datagrams in both
//! directions with seeded probabilities. Test support for the `lossy` tests of the reliability
//! suite, not part of the library.
//!
//! Clients register at [`LossyProxy::addr`] instead of the simulator. For each client address the
//! proxy opens an upstream socket of its own (which the simulator sees as the client) and
//! forwards what the client sends to the proxy's address to the simulator's reception port. Each
//! simulator socket that answers a client (its per-client socket, spec §1.2) gets a mirror socket
//! on the proxy: the client receives from the mirror, and what it sends to the mirror goes to that
//! simulator socket. So the port switch after the Reply looks to the client as it does without
//! the proxy, and a registration retry still goes to the reception port.
//!
//! Each datagram's fate is drawn from one ChaCha8 generator seeded with [`LossConfig::seed`], in
//! arrival order: dropped with probability `drop`; otherwise sent after `delay`, or after
//! `delay + reorder_delay` with probability `reorder` (so later datagrams overtake it); and with
//! probability `duplicate` a second copy follows. The arrival order itself depends on the
//! scheduler, so two runs with the same seed draw the same sequence of fates, not necessarily
//! for the same datagrams.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tokio::net::UdpSocket;
use tokio::sync::mpsc;
use tokio::task::JoinHandle;
use tokio::time::Instant;
use tokio_util::sync::CancellationToken;

use ciberrato::protocol::MAX_SIM_DATAGRAM;

/// How bad the network is. Probabilities are per datagram, in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct LossConfig {
    pub drop: f64,
    pub duplicate: f64,
    pub reorder: f64,
    /// Added to every datagram.
    pub delay: Duration,
    /// Added on top of `delay` to a reordered datagram.
    pub reorder_delay: Duration,
    pub seed: u64,
}

impl LossConfig {
    /// A perfect network: every datagram forwarded at once, exactly once.
    pub fn clean(seed: u64) -> LossConfig {
        LossConfig {
            drop: 0.0,
            duplicate: 0.0,
            reorder: 0.0,
            delay: Duration::ZERO,
            reorder_delay: Duration::ZERO,
            seed,
        }
    }
}

/// What happens to one datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    Dropped,
    /// Sent after `delay`; `copies` is 1 or 2.
    Sent {
        delay: Duration,
        copies: u8,
        reordered: bool,
    },
}

/// The seeded source of fates.
#[derive(Debug, Clone)]
pub struct FateDraw {
    config: LossConfig,
    rng: ChaCha8Rng,
}

impl FateDraw {
    pub fn new(config: LossConfig) -> FateDraw {
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        FateDraw { config, rng }
    }

    /// The fate of the next datagram. Always three draws, so fates stay aligned whatever the
    /// probabilities.
    pub fn next_fate(&mut self) -> Fate {
        let lost: f64 = self.rng.random();
        let twice: f64 = self.rng.random();
        let late: f64 = self.rng.random();
        if lost < self.config.drop {
            return Fate::Dropped;
        }
        let reordered = late < self.config.reorder;
        let delay = if reordered {
            self.config.delay + self.config.reorder_delay
        } else {
            self.config.delay
        };
        Fate::Sent {
            delay,
            copies: if twice < self.config.duplicate { 2 } else { 1 },
            reordered,
        }
    }
}

/// What the proxy did, both directions together.
#[derive(Debug, Default)]
pub struct ProxyCounters {
    pub received: AtomicU64,
    pub dropped: AtomicU64,
    pub duplicated: AtomicU64,
    pub reordered: AtomicU64,
    pub sent: AtomicU64,
    /// Client addresses seen (one upstream socket each).
    pub sessions: AtomicU64,
}

/// Why the proxy could not start.
#[derive(Debug, thiserror::Error)]
#[error("lossy proxy: {0}")]
pub struct ProxyError(#[from] std::io::Error);

/// A running proxy; dropping it does not stop it, [`LossyProxy::shutdown`] does.
pub struct LossyProxy {
    addr: SocketAddr,
    counters: Arc<ProxyCounters>,
    shutdown: CancellationToken,
    task: JoinHandle<()>,
}

impl LossyProxy {
    /// Where clients should register.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn counters(&self) -> &ProxyCounters {
        &self.counters
    }

    /// Stop the proxy and wait for its task; its sockets are closed when this returns.
    pub async fn shutdown(self) {
        self.shutdown.cancel();
        let _ = self.task.await;
    }
}

/// Start a proxy on 127.0.0.1 (port 0) in front of the simulator reception port `simulator`.
pub async fn spawn(simulator: SocketAddr, config: LossConfig) -> Result<LossyProxy, ProxyError> {
    let front = Arc::new(UdpSocket::bind(SocketAddr::from(([127, 0, 0, 1], 0))).await?);
    let addr = front.local_addr()?;
    let counters = Arc::new(ProxyCounters::default());
    let shutdown = CancellationToken::new();
    let proxy = Proxy {
        front,
        simulator,
        sessions: HashMap::new(),
        mirrors: HashMap::new(),
        fates: FateDraw::new(config),
        due: BinaryHeap::new(),
        sequence: 0,
        counters: counters.clone(),
    };
    let task = tokio::spawn(proxy.run(shutdown.clone()));
    Ok(LossyProxy {
        addr,
        counters,
        shutdown,
        task,
    })
}

/// Upper bound of client addresses the proxy keeps sessions for, and of simulator sockets
/// mirrored for each.
const MAX_SESSIONS: usize = 1024;
const MAX_MIRRORS_PER_SESSION: usize = 8;

/// One client address: its upstream socket, which the simulator sees as the client.
struct Session {
    upstream: Arc<UdpSocket>,
    mirrors: usize,
    reader: JoinHandle<()>,
}

/// The proxy's stand-in, on the client's side, for one simulator socket of one client.
struct Mirror {
    socket: Arc<UdpSocket>,
    reader: JoinHandle<()>,
}

impl Drop for Session {
    fn drop(&mut self) {
        self.reader.abort();
    }
}

impl Drop for Mirror {
    fn drop(&mut self) {
        self.reader.abort();
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Direction {
    /// From a client to a simulator socket.
    Up {
        client: SocketAddr,
        simulator: SocketAddr,
    },
    /// From a simulator socket to a client, through that socket's mirror.
    Down {
        client: SocketAddr,
        simulator: SocketAddr,
    },
}

#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct Delayed {
    due: Instant,
    sequence: u64,
    direction: Direction,
    bytes: Vec<u8>,
}

/// A datagram read by a session or mirror task: (client, simulator socket, bytes).
type Relayed = (SocketAddr, SocketAddr, Vec<u8>);

struct Proxy {
    front: Arc<UdpSocket>,
    simulator: SocketAddr,
    sessions: HashMap<SocketAddr, Session>,
    mirrors: HashMap<(SocketAddr, SocketAddr), Mirror>,
    fates: FateDraw,
    due: BinaryHeap<Reverse<Delayed>>,
    sequence: u64,
    counters: Arc<ProxyCounters>,
}

fn spawn_reader(
    socket: Arc<UdpSocket>,
    accept: impl Fn(SocketAddr) -> Option<(SocketAddr, SocketAddr)> + Send + 'static,
    tx: mpsc::Sender<Relayed>,
) -> JoinHandle<()> {
    tokio::spawn(async move {
        let mut buf = vec![0u8; MAX_SIM_DATAGRAM + 1];
        loop {
            let Ok((len, from)) = socket.recv_from(&mut buf).await else {
                tokio::task::yield_now().await;
                continue;
            };
            let Some((client, simulator)) = accept(from) else {
                continue;
            };
            let bytes = buf.get(..len).unwrap_or_default().to_vec();
            if tx.send((client, simulator, bytes)).await.is_err() {
                break;
            }
        }
    })
}

impl Proxy {
    async fn run(mut self, shutdown: CancellationToken) {
        let (down_tx, mut down_rx) = mpsc::channel::<Relayed>(4096);
        let (up_tx, mut up_rx) = mpsc::channel::<Relayed>(4096);
        let mut buf = vec![0u8; MAX_SIM_DATAGRAM + 1];
        loop {
            let next_due = self.due.peek().map(|Reverse(d)| d.due);
            tokio::select! {
                biased;
                _ = shutdown.cancelled() => break,
                _ = async {
                    match next_due {
                        Some(at) => tokio::time::sleep_until(at).await,
                        None => std::future::pending().await,
                    }
                } => {
                    let now = Instant::now();
                    while self.due.peek().is_some_and(|Reverse(d)| d.due <= now) {
                        if let Some(Reverse(d)) = self.due.pop() {
                            self.deliver(d.direction, &d.bytes).await;
                        }
                    }
                }
                received = self.front.recv_from(&mut buf) => {
                    let Ok((len, client)) = received else {
                        // ICMP errors from a vanished client: keep serving the others.
                        tokio::task::yield_now().await;
                        continue;
                    };
                    let bytes = buf.get(..len).unwrap_or_default().to_vec();
                    if !self.sessions.contains_key(&client) {
                        if self.sessions.len() >= MAX_SESSIONS {
                            continue;
                        }
                        match self.open_session(client, down_tx.clone()).await {
                            Ok(session) => {
                                self.sessions.insert(client, session);
                                self.counters.sessions.fetch_add(1, Ordering::Relaxed);
                            }
                            Err(e) => {
                                tracing::warn!(error = %e, "lossy proxy: no upstream socket");
                                continue;
                            }
                        }
                    }
                    let simulator = self.simulator;
                    self.forward(Direction::Up { client, simulator }, bytes).await;
                }
                Some((client, simulator, bytes)) = up_rx.recv() => {
                    self.forward(Direction::Up { client, simulator }, bytes).await;
                }
                Some((client, simulator, bytes)) = down_rx.recv() => {
                    if !self.mirrors.contains_key(&(client, simulator))
                        && !self.open_mirror(client, simulator, up_tx.clone()).await
                    {
                        continue;
                    }
                    self.forward(Direction::Down { client, simulator }, bytes).await;
                }
            }
        }
    }

    async fn open_session(
        &self,
        client: SocketAddr,
        down: mpsc::Sender<Relayed>,
    ) -> std::io::Result<Session> {
        let upstream = Arc::new(UdpSocket::bind(SocketAddr::new(self.simulator.ip(), 0)).await?);
        let simulator_ip = self.simulator.ip();
        let reader = spawn_reader(
            upstream.clone(),
            move |from| (from.ip() == simulator_ip).then_some((client, from)),
            down,
        );
        Ok(Session {
            upstream,
            mirrors: 0,
            reader,
        })
    }

    /// A socket standing for `simulator` to `client`; false when none can be opened.
    async fn open_mirror(
        &mut self,
        client: SocketAddr,
        simulator: SocketAddr,
        up: mpsc::Sender<Relayed>,
    ) -> bool {
        let Some(session) = self.sessions.get_mut(&client) else {
            return false;
        };
        if session.mirrors >= MAX_MIRRORS_PER_SESSION {
            return false;
        }
        let Ok(socket) = UdpSocket::bind(SocketAddr::from(([127, 0, 0, 1], 0))).await else {
            return false;
        };
        session.mirrors += 1;
        let socket = Arc::new(socket);
        let reader = spawn_reader(
            socket.clone(),
            move |from| (from == client).then_some((client, simulator)),
            up,
        );
        self.mirrors
            .insert((client, simulator), Mirror { socket, reader });
        true
    }

    async fn forward(&mut self, direction: Direction, bytes: Vec<u8>) {
        self.counters.received.fetch_add(1, Ordering::Relaxed);
        let (delay, copies, reordered) = match self.fates.next_fate() {
            Fate::Dropped => {
                self.counters.dropped.fetch_add(1, Ordering::Relaxed);
                return;
            }
            Fate::Sent {
                delay,
                copies,
                reordered,
            } => (delay, copies, reordered),
        };
        if copies > 1 {
            self.counters.duplicated.fetch_add(1, Ordering::Relaxed);
        }
        if reordered {
            self.counters.reordered.fetch_add(1, Ordering::Relaxed);
        }
        if delay.is_zero() {
            for _ in 0..copies {
                self.deliver(direction, &bytes).await;
            }
            return;
        }
        let due = Instant::now() + delay;
        for _ in 0..copies {
            self.sequence += 1;
            self.due.push(Reverse(Delayed {
                due,
                sequence: self.sequence,
                direction,
                bytes: bytes.clone(),
            }));
        }
    }

    async fn deliver(&self, direction: Direction, bytes: &[u8]) {
        let sent = match direction {
            Direction::Up { client, simulator } => match self.sessions.get(&client) {
                Some(session) => session.upstream.send_to(bytes, simulator).await,
                None => return,
            },
            Direction::Down { client, simulator } => match self.mirrors.get(&(client, simulator)) {
                Some(mirror) => mirror.socket.send_to(bytes, client).await,
                None => return,
            },
        };
        if sent.is_ok() {
            self.counters.sent.fetch_add(1, Ordering::Relaxed);
        }
    }
}
