//! One client's async UDP link to a simulator (spec §1.1–§1.2, §9).
//!
//! A link owns its socket for the whole run. It registers at the simulator's reception port
//! (default 6000) with a timeout and a bounded number of retries, then talks only to the source
//! address of the Reply: the simulator answers every client from a socket of its own. Datagrams
//! from any other source are ignored and counted, so a stranger cannot feed a robot fake Measures.
//!
//! A retry can only help when the registration datagram itself was lost: if the simulator did
//! register the robot and only its Reply was lost, the retry of a fixed position is refused as a
//! duplicate (the reference behaves this way; there is no way to ask for the lost Reply).

use std::net::SocketAddr;
use std::pin::Pin;
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::{Instant, Sleep, sleep_until, timeout_at};

use crate::protocol::{
    Actions, ClientMessage, DEFAULT_PORT, DecodeError, MAX_SIM_DATAGRAM, Measures, Parameters,
    Registration, Reply, SimMessage, ViewCommand, decode_sim, encode_actions, encode_client,
};

/// How a link registers and how long it waits.
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// How long to wait for the Reply to one registration datagram.
    pub reply_timeout: Duration,
    /// Registration datagrams sent in all before giving up (at least 1).
    pub attempts: u32,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            reply_timeout: Duration::from_millis(500),
            attempts: 4,
        }
    }
}

/// Counters of one link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub sent: u64,
    pub received: u64,
    /// Datagrams from an address other than the simulator's socket for this client.
    pub strangers_ignored: u64,
    /// Datagrams from the simulator that did not decode.
    pub bad_datagrams: u64,
}

/// Why a link operation failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("cannot resolve simulator address {0:?}")]
    Resolve(String),
    #[error("network error: {0}")]
    Io(#[from] std::io::Error),
    #[error("position {position} refused: taken, or beyond the grid")]
    RobotRefused { position: u32 },
    #[error("registration refused by the simulator")]
    Refused,
    #[error("no answer from the simulator at {addr} after {attempts} registration attempts")]
    NoAnswer { addr: SocketAddr, attempts: u32 },
    #[error("simulator silent for {0:?}")]
    Silent(Duration),
    #[error("bad datagram from the simulator: {0}")]
    BadDatagram(DecodeError),
    #[error("unexpected message from the simulator: {0}")]
    Unexpected(&'static str),
}

/// Resolve `host` or `host:port` (port defaulting to `default_port`).
pub async fn resolve(host: &str, default_port: u16) -> Result<SocketAddr, LinkError> {
    let with_port = if host.parse::<SocketAddr>().is_ok() || has_port(host) {
        host.to_string()
    } else {
        format!("{host}:{default_port}")
    };
    tokio::net::lookup_host(with_port.as_str())
        .await
        .map_err(|_| LinkError::Resolve(host.to_string()))?
        .next()
        .ok_or_else(|| LinkError::Resolve(host.to_string()))
}

fn has_port(host: &str) -> bool {
    // "name:6000" or "[::1]:6000"; a bare IPv6 address has several colons and no brackets.
    match host.rsplit_once(':') {
        Some((name, port)) => {
            port.parse::<u16>().is_ok() && (!name.contains(':') || name.ends_with(']'))
        }
        None => false,
    }
}

/// A registered client: a robot or a viewer.
#[derive(Debug)]
pub struct Link {
    socket: UdpSocket,
    peer: SocketAddr,
    parameters: Parameters,
    stats: LinkStats,
    buf: Vec<u8>,
    out: Vec<u8>,
    /// The silence timer of [`Link::recv`], kept registered from one receive to the next:
    /// moving a registered timer's deadline later is lock-free, registering a new one is not.
    silence: Pin<Box<Sleep>>,
}

impl Link {
    /// Register at `reception` and wait for an Ok Reply.
    pub async fn register(
        reception: SocketAddr,
        registration: &Registration,
        config: &LinkConfig,
    ) -> Result<Link, LinkError> {
        let bind: SocketAddr = if reception.is_ipv4() {
            ([0, 0, 0, 0], 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(bind).await?;
        let mut link = Link {
            socket,
            peer: reception,
            parameters: Parameters::default(),
            stats: LinkStats::default(),
            buf: vec![0; MAX_SIM_DATAGRAM],
            out: Vec::with_capacity(256),
            silence: Box::pin(sleep_until(Instant::now())),
        };
        link.out.clear();
        encode_client(
            &ClientMessage::Registration(registration.clone()),
            &mut link.out,
        );
        let attempts = config.attempts.max(1);
        for _ in 0..attempts {
            link.socket.send_to(&link.out, reception).await?;
            link.stats.sent += 1;
            let deadline = Instant::now() + config.reply_timeout;
            while let Ok(received) =
                timeout_at(deadline, link.socket.recv_from(&mut link.buf)).await
            {
                let (len, from) = received?;
                // The Reply comes from a fresh port of the simulator's host, not the reception port.
                if from.ip() != reception.ip() {
                    link.stats.strangers_ignored += 1;
                    continue;
                }
                match decode_sim(&link.buf[..len]) {
                    Ok(SimMessage::Reply(Reply::Ok(parameters))) => {
                        link.stats.received += 1;
                        link.peer = from;
                        link.parameters = *parameters;
                        return Ok(link);
                    }
                    Ok(SimMessage::Reply(Reply::Refused)) => {
                        return Err(match registration {
                            Registration::Robot(r) => LinkError::RobotRefused { position: r.id },
                            _ => LinkError::Refused,
                        });
                    }
                    Ok(_) => link.stats.strangers_ignored += 1,
                    Err(_) => link.stats.bad_datagrams += 1,
                }
            }
        }
        Err(LinkError::NoAnswer {
            addr: reception,
            attempts,
        })
    }

    /// The Parameters of the Reply.
    pub fn parameters(&self) -> &Parameters {
        &self.parameters
    }

    /// The simulator's socket for this client (the Reply's source).
    pub fn peer(&self) -> SocketAddr {
        self.peer
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The next message from the simulator, waiting at most `silence`.
    /// `Silent` means nothing arrived from the simulator; `BadDatagram` means something arrived
    /// but did not decode (counted; the caller may simply call again).
    pub async fn recv(&mut self, silence: Duration) -> Result<SimMessage, LinkError> {
        self.silence.as_mut().reset(Instant::now() + silence);
        loop {
            let (len, from) = tokio::select! {
                biased;
                received = self.socket.recv_from(&mut self.buf) => received?,
                () = self.silence.as_mut() => return Err(LinkError::Silent(silence)),
            };
            if from != self.peer {
                self.stats.strangers_ignored += 1;
                continue;
            }
            return match decode_sim(&self.buf[..len]) {
                Ok(message) => {
                    self.stats.received += 1;
                    Ok(message)
                }
                Err(e) => {
                    self.stats.bad_datagrams += 1;
                    Err(LinkError::BadDatagram(e))
                }
            };
        }
    }

    /// The next Measures, waiting at most `silence`; other messages are an error.
    pub async fn recv_measures(&mut self, silence: Duration) -> Result<Measures, LinkError> {
        match self.recv(silence).await? {
            SimMessage::Measures(m) => Ok(*m),
            _ => Err(LinkError::Unexpected("expected Measures")),
        }
    }

    /// Send one Actions datagram to the simulator.
    pub async fn send_actions(&mut self, actions: &Actions) -> Result<(), LinkError> {
        self.out.clear();
        encode_actions(actions, &mut self.out);
        self.send_out().await
    }

    /// Send one viewer command to the simulator.
    pub async fn send_view_command(&mut self, command: ViewCommand) -> Result<(), LinkError> {
        self.out.clear();
        encode_client(&ClientMessage::View(command), &mut self.out);
        self.send_out().await
    }

    /// Send the encoded datagram in `out`.
    async fn send_out(&mut self) -> Result<(), LinkError> {
        self.socket.send_to(&self.out, self.peer).await?;
        self.stats.sent += 1;
        Ok(())
    }
}

/// Resolve and register in one call, with the reference's default port.
pub async fn connect(
    host: &str,
    registration: &Registration,
    config: &LinkConfig,
) -> Result<Link, LinkError> {
    let addr = resolve(host, DEFAULT_PORT).await?;
    Link::register(addr, registration, config).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_port_forms() {
        assert!(has_port("localhost:6000"));
        assert!(has_port("[::1]:6000"));
        assert!(!has_port("localhost"));
        assert!(!has_port("::1"));
    }
}
