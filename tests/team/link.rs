//! The robot link against a small in-test UDP peer on loopback (port 0).

use std::net::SocketAddr;
use std::time::Duration;

use ciberrato::link::{Link, LinkConfig, LinkError};
use ciberrato::protocol::{Actions, Registration, decode_actions};
use tokio::net::UdpSocket;

use crate::support;
use crate::support::fixtures::wire;

fn robot(id: u32) -> Registration {
    support::sim::robot(&format!("r{id}"), id)
}

async fn loopback() -> UdpSocket {
    UdpSocket::bind("127.0.0.1:0").await.expect("bind")
}

fn config(attempts: u32) -> LinkConfig {
    LinkConfig {
        reply_timeout: Duration::from_millis(200),
        attempts,
    }
}

/// Receive one datagram; returns its bytes and source.
async fn recv(socket: &UdpSocket) -> (Vec<u8>, SocketAddr) {
    let mut buf = vec![0; 4096];
    let (len, from) = socket.recv_from(&mut buf).await.expect("recv");
    buf.truncate(len);
    (buf, from)
}

#[tokio::test(start_paused = true)]
async fn registers_then_talks_only_to_the_reply_port() {
    let reception = loopback().await;
    let robot_port = loopback().await;
    let reception_addr = reception.local_addr().unwrap();
    let peer = tokio::spawn(async move {
        let (registration, client) = recv(&reception).await;
        assert!(String::from_utf8_lossy(&registration).starts_with("<Robot"));
        robot_port
            .send_to(&wire("01-register-rx-reply.bin"), client)
            .await
            .unwrap();
        robot_port
            .send_to(&wire("02-run-rx-measures-t1.bin"), client)
            .await
            .unwrap();
        // The answer must come to the Reply's port, not to the reception port.
        let (actions, _) = recv(&robot_port).await;
        (
            decode_actions(&actions).expect("actions decode"),
            robot_port,
        )
    });
    let mut link = Link::register(reception_addr, &robot(1), &config(1))
        .await
        .expect("registered");
    assert_eq!(link.parameters().sim_time, 1800);
    assert_eq!(
        link.parameters().lab.as_deref(),
        Some("inputs/wire-lab.xml")
    );
    assert_ne!(link.peer(), reception_addr);
    let measures = link
        .recv_measures(Duration::from_secs(1))
        .await
        .expect("measures");
    assert_eq!(measures.time, 1);
    let sent = Actions {
        left_motor: Some(0.15),
        right_motor: Some(-0.05),
        ..Actions::default()
    };
    link.send_actions(&sent).await.unwrap();
    let (received, robot_port) = peer.await.unwrap();
    assert_eq!(received, sent);
    assert_eq!(link.peer(), robot_port.local_addr().unwrap());
    assert_eq!(link.stats().strangers_ignored, 0);
}

#[tokio::test(start_paused = true)]
async fn retries_after_a_lost_registration() {
    let reception = loopback().await;
    let reception_addr = reception.local_addr().unwrap();
    let peer = tokio::spawn(async move {
        let (first, _) = recv(&reception).await; // dropped, as if lost on the way
        let (second, client) = recv(&reception).await;
        assert_eq!(first, second, "the retry repeats the registration");
        let own = loopback().await;
        own.send_to(&wire("01-register-rx-reply.bin"), client)
            .await
            .unwrap();
    });
    let link = Link::register(reception_addr, &robot(2), &config(3))
        .await
        .expect("registered on the second attempt");
    assert_eq!(link.stats().sent, 2);
    peer.await.unwrap();
}

#[tokio::test(start_paused = true)]
async fn a_refusal_names_the_position() {
    let reception = loopback().await;
    let reception_addr = reception.local_addr().unwrap();
    tokio::spawn(async move {
        let (_, client) = recv(&reception).await;
        let own = loopback().await;
        own.send_to(&wire("01-register-rx-refused-id9.bin"), client)
            .await
            .unwrap();
    });
    let err = Link::register(reception_addr, &robot(7), &config(3))
        .await
        .expect_err("refused");
    assert!(matches!(err, LinkError::RobotRefused { position: 7 }));
    assert_eq!(
        err.to_string(),
        "position 7 refused: taken, or beyond the grid"
    );
}

#[tokio::test(start_paused = true)]
async fn a_silent_simulator_gives_no_answer_after_the_retries() {
    let reception = loopback().await;
    let reception_addr = reception.local_addr().unwrap();
    let err = Link::register(reception_addr, &robot(1), &config(3))
        .await
        .expect_err("no answer");
    assert!(matches!(err, LinkError::NoAnswer { attempts: 3, .. }));
    // All three registration datagrams did arrive.
    for _ in 0..3 {
        let (bytes, _) = recv(&reception).await;
        assert!(bytes.starts_with(b"<Robot"));
    }
}

#[tokio::test(start_paused = true)]
async fn strangers_are_ignored_and_silence_differs_from_garbage() {
    let reception = loopback().await;
    let reception_addr = reception.local_addr().unwrap();
    let robot_port = loopback().await;
    let (client_tx, client_rx) = tokio::sync::oneshot::channel();
    tokio::spawn(async move {
        let (_, client) = recv(&reception).await;
        robot_port
            .send_to(&wire("01-register-rx-reply.bin"), client)
            .await
            .unwrap();
        client_tx.send((client, robot_port)).unwrap();
    });
    let mut link = Link::register(reception_addr, &robot(1), &config(1))
        .await
        .unwrap();
    let (client, robot_port) = client_rx.await.unwrap();

    // Nothing arrives: silent.
    let silent = link.recv(Duration::from_millis(300)).await;
    assert!(matches!(silent, Err(LinkError::Silent(_))));

    // A stranger's Measures are ignored and counted; the real one gets through.
    let stranger = loopback().await;
    stranger
        .send_to(&wire("02-run-rx-measures-r2-collision.bin"), client)
        .await
        .unwrap();
    robot_port
        .send_to(&wire("02-run-rx-measures-t1.bin"), client)
        .await
        .unwrap();
    let measures = link.recv_measures(Duration::from_secs(1)).await.unwrap();
    assert_eq!(measures.time, 1);
    assert_eq!(link.stats().strangers_ignored, 1);

    // Garbage from the simulator's own port is a bad datagram, not silence.
    robot_port
        .send_to(b"<Measures Time=", client)
        .await
        .unwrap();
    let bad = link.recv(Duration::from_secs(1)).await;
    assert!(matches!(bad, Err(LinkError::BadDatagram(_))));
    assert_eq!(link.stats().bad_datagrams, 1);
}
