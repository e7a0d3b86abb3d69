//! Datagrams in: registrations on the reception socket (each given a client socket of its own),
//! and actions and viewer commands on the client sockets, only from the address that
//! registered. Oversized, undecodable and stranger datagrams are dropped and counted.

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::task::{Context, Poll};

use tokio::io::ReadBuf;
use tokio::net::UdpSocket;

use super::{Client, Role, Server, ServerCounters, bump};
use crate::protocol::{
    MAX_CLIENT_DATAGRAM, MAX_VIEW_COMMAND, Registration, decode_actions, decode_registration,
    decode_view_command,
};
use crate::sim::ClientToken;

/// Datagrams taken from one socket in one poll at most, so a flood cannot starve the others.
const PER_SOCKET_BUDGET: usize = 64;

/// The reference reads at most `limit` bytes of a datagram; the rest is lost.
fn truncated<'a>(bytes: &'a [u8], limit: usize, counters: &ServerCounters) -> &'a [u8] {
    if bytes.len() > limit {
        counters.oversized.fetch_add(1, Ordering::Relaxed);
        bytes.get(..limit).unwrap_or(bytes)
    } else {
        bytes
    }
}

impl Server {
    /// Take every datagram waiting on any socket; ready when at least one was taken.
    pub(super) fn poll_inbound(&mut self, cx: &mut Context<'_>) -> Poll<()> {
        let mut buf = std::mem::take(&mut self.inbuf);
        let mut got = false;
        for _ in 0..PER_SOCKET_BUDGET {
            let mut read = ReadBuf::new(&mut buf);
            match self.reception.poll_recv_from(cx, &mut read) {
                Poll::Ready(Ok(from)) => {
                    got = true;
                    bump(&self.counters.datagrams_in);
                    let len = read.filled().len();
                    self.on_registration(buf.get(..len).unwrap_or(&[]), from);
                }
                // An ICMP error surfacing on the socket; keep reading.
                Poll::Ready(Err(_)) => got = true,
                Poll::Pending => break,
            }
        }
        self.poll_order.clear();
        self.poll_order.extend(self.clients.keys().copied());
        for index in 0..self.poll_order.len() {
            let Some(&token) = self.poll_order.get(index) else {
                break;
            };
            for _ in 0..PER_SOCKET_BUDGET {
                let Some(client) = self.clients.get(&token) else {
                    break;
                };
                let mut read = ReadBuf::new(&mut buf);
                match client.socket.poll_recv_from(cx, &mut read) {
                    Poll::Ready(Ok(from)) => {
                        got = true;
                        bump(&self.counters.datagrams_in);
                        if from != client.addr {
                            bump(&self.counters.strangers_dropped);
                            continue;
                        }
                        let role = client.role;
                        let len = read.filled().len();
                        self.on_client(role, token, buf.get(..len).unwrap_or(&[]));
                    }
                    Poll::Ready(Err(_)) => got = true,
                    Poll::Pending => break,
                }
            }
        }
        self.inbuf = buf;
        if got { Poll::Ready(()) } else { Poll::Pending }
    }

    fn on_registration(&mut self, bytes: &[u8], from: SocketAddr) {
        if self.pending_registrations >= self.config.max_registrations_per_step {
            bump(&self.counters.overflow_dropped);
            return;
        }
        let bytes = truncated(bytes, MAX_CLIENT_DATAGRAM, &self.counters);
        let registration = match decode_registration(bytes) {
            Ok(r) => r,
            Err(e) => {
                bump(&self.counters.bad_datagrams);
                tracing::warn!(%from, error = %e, "registration dropped");
                return;
            }
        };
        if self.repeat_reply(&registration, from) {
            return;
        }
        if matches!(registration, Registration::View | Registration::Panel) {
            let viewers = self
                .clients
                .values()
                .filter(|c| matches!(c.role, Role::View | Role::Panel))
                .count();
            if viewers + self.pending_registrations >= self.config.max_viewers {
                bump(&self.counters.viewers_dropped);
                tracing::warn!(%from, viewers, "viewer registration dropped: too many viewers");
                return;
            }
        }
        let (socket, sender) = match self.client_socket() {
            Ok(pair) => pair,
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
                sender,
                addr: from,
                name,
                role: Role::Pending,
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

    fn client_socket(&self) -> std::io::Result<(UdpSocket, std::net::UdpSocket)> {
        let socket = std::net::UdpSocket::bind(SocketAddr::new(self.config.bind.ip(), 0))?;
        socket.set_nonblocking(true)?;
        let sender = socket.try_clone()?;
        Ok((UdpSocket::from_std(socket)?, sender))
    }

    fn on_client(&mut self, role: Role, token: ClientToken, bytes: &[u8]) {
        match role {
            Role::Robot(id) => {
                self.count_answer(id);
                let bytes = truncated(bytes, MAX_CLIENT_DATAGRAM, &self.counters);
                match decode_actions(bytes) {
                    Ok(actions) => self.sim.queue_actions(id, actions),
                    Err(e) => {
                        bump(&self.counters.bad_datagrams);
                        tracing::warn!(robot = id, error = %e, "actions dropped");
                        self.sim.queue_bad_actions(id);
                    }
                }
            }
            Role::View => {
                let bytes = truncated(bytes, MAX_VIEW_COMMAND, &self.counters);
                match decode_view_command(bytes) {
                    Ok(command) => self.sim.queue_view_command(token, command),
                    Err(e) => {
                        bump(&self.counters.bad_datagrams);
                        tracing::warn!(viewer = token, error = %e, "view command dropped");
                    }
                }
            }
            Role::Panel | Role::Pending => {}
        }
    }

    /// A robot whose Reply was lost registers again from the same address with the same name
    /// and position: it gets the same Reply again, from its socket (the reference refuses it as
    /// a duplicate, which loses the robot). Returns whether the registration was such a repeat.
    fn repeat_reply(&self, registration: &Registration, from: SocketAddr) -> bool {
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
            bump(&self.counters.repeated_registrations);
            if client.sender.send_to(reply, client.addr).is_err() {
                bump(&self.counters.send_errors);
            }
        }
        true
    }

    /// Count an Actions of robot `id`; it is late when Measures of a later step than the one
    /// it answers were already sent (see [`ServerCounters::late_actions_of`]).
    fn count_answer(&mut self, id: u32) {
        let count = self.answers.entry(id).or_default();
        let outstanding = count.measures_sent.saturating_sub(count.actions_in);
        count.actions_in += 1;
        if outstanding >= 2 {
            let mut late = self
                .counters
                .late_actions
                .lock()
                .unwrap_or_else(|e| e.into_inner());
            *late.entry(id).or_default() += 1;
        }
    }
}
