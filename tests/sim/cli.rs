//! `ciberrato sim` as a drop-in for the reference simulator's command line: the stdout lines of
//! registration and refusal, and a clear error for a missing file.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use ciberrato::protocol::{Reply, SimMessage, decode_sim};

use crate::support::fixtures::fixtures_dir;
use crate::support::process::{Reaped, free_udp_port};

fn register(port: u16, xml: &str) -> Reply {
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(std::time::Duration::from_secs(20)))
        .unwrap();
    socket.send_to(xml.as_bytes(), ("127.0.0.1", port)).unwrap();
    let mut buf = vec![0u8; 8192];
    let (len, from) = socket.recv_from(&mut buf).expect("a reply");
    assert_ne!(from.port(), port);
    match decode_sim(&buf[..len]).unwrap() {
        SimMessage::Reply(reply) => reply,
        other => panic!("expected a Reply, got {other:?}"),
    }
}

#[test]
fn sim_prints_the_reference_registration_lines() {
    let inputs = fixtures_dir().join("traces/inputs");
    let port = free_udp_port();
    let child = Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .arg("sim")
        .arg("--port")
        .arg(port.to_string())
        .arg("--lab")
        .arg(inputs.join("open-lab.xml"))
        .arg("--grid")
        .arg(inputs.join("open-grid.xml"))
        .arg("--param")
        .arg(inputs.join("zero-noise.xml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut child = Reaped(child);
    let mut lines = BufReader::new(child.0.stdout.take().unwrap()).lines();
    let mut next = || lines.next().expect("a line").expect("utf-8");
    // The banner comes once the reception socket is bound.
    assert!(next().contains("CiberRato"));
    assert!(matches!(
        register(port, "<Robot Name=\"R1\" Id=\"1\"/>"),
        Reply::Ok(_)
    ));
    assert_eq!(next(), "Robot is requesting registration");
    assert_eq!(next(), "R1 has been registered");
    assert_eq!(
        register(port, "<Robot Name=\"R9\" Id=\"9\"/>"),
        Reply::Refused
    );
    assert_eq!(next(), "Robot is requesting registration");
    assert_eq!(next(), "R9 has been refused");
    assert!(matches!(register(port, "<View/>"), Reply::Ok(_)));
    assert_eq!(next(), "Viewer is requesting registration");
    assert_eq!(next(), "Viewer has been registered");
}

#[test]
fn a_missing_lab_file_is_one_error_line_naming_it_and_exit_code_2() {
    let output = Command::new(env!("CARGO_BIN_EXE_ciberrato"))
        .arg("sim")
        .arg("--port")
        .arg(free_udp_port().to_string())
        .arg("--lab")
        .arg("/nonexistent/no-such-lab.xml")
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].contains("/nonexistent/no-such-lab.xml"),
        "{stderr}"
    );
    assert!(output.stdout.is_empty());
}
