//! SIGTERM and SIGINT end a run as Ctrl-C does: motors to zero, the table and the JSON of the
//! run so far, and exit code 3; they end an `eval` with the report of the runs made and exit
//! code 3, and `ciberrato sim` with exit code 0.

use std::io::{BufRead, BufReader, Read};
use std::net::SocketAddr;
use std::process::Stdio;
use std::time::Duration;

use super::cli::{binary, finish, start_sim, wait_for_line, watch_until};
use crate::support::fixtures::fixtures_dir;
use crate::support::process::{Reaped, free_udp_port, send_signal};

/// A one-robot run against `ciberrato sim`, sent `signal` once the viewer stream shows Time 20:
/// it ends with exit code 3, an "interrupted" report and one line on stderr.
fn interrupted_run_writes_its_report(signal: &str) {
    let port = free_udp_port();
    let (_sim, mut sim_out) = start_sim(port);
    let json = std::env::temp_dir().join(format!("ciberrato-{signal}-{port}.json"));
    let client = binary()
        .args(["run", "--host", "127.0.0.1", "--port", &port.to_string()])
        .args(["--robots", "1", "--json"])
        .arg(&json)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_line(&mut sim_out, "has been registered");
    watch_until(SocketAddr::from(([127, 0, 0, 1], port)), 20);
    send_signal(&client, signal);
    let (output, _) = finish(client, Duration::from_secs(10));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "{stdout}\n{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with("ciberrato: interrupted at cycle "),
        "{stderr}"
    );
    assert!(
        stdout.contains("end: Interrupted at cycle"),
        "the table: {stdout}"
    );
    let text = std::fs::read_to_string(&json).unwrap();
    let _ = std::fs::remove_file(&json);
    let report: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(report["end_reason"], "interrupted");
    assert!(report["cycles"].as_u64().unwrap() >= 19, "{report}");
    assert_eq!(report["robots"][0]["status"], "running");
    assert_eq!(report["sim_time"], 1800);
}

#[test]
fn sigterm_ends_a_run_with_its_report_and_exit_code_3() {
    interrupted_run_writes_its_report("TERM");
}

#[test]
fn sigint_ends_a_run_with_its_report_and_exit_code_3() {
    interrupted_run_writes_its_report("INT");
}

#[test]
fn sigterm_ends_the_simulator_cleanly() {
    let port = free_udp_port();
    let (mut sim, mut sim_out) = start_sim(port);
    wait_for_line(&mut sim_out, "CiberRato embedded simulator");
    send_signal(&sim.0, "TERM");
    let status = sim.0.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{status:?}");
}

/// A long `eval` sent `signal` once it logs that its runs begin: it writes the report of the
/// runs made, says so in one line and ends with exit code 3.
fn interrupted_eval_writes_its_report(signal: &str) {
    let json =
        std::env::temp_dir().join(format!("ciberrato-eval-{signal}-{}.json", free_udp_port()));
    let mut child = binary()
        .env("RUST_LOG", "ciberrato=info")
        .arg("eval")
        .arg("--labs")
        .arg(fixtures_dir().join("labs/INDEX.tsv"))
        .args(["--seeds", "40", "--quiet", "--json"])
        .arg(&json)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let child = Reaped(child);
    let mut line = String::new();
    while !line.contains("eval: ") {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "eval ended first");
    }
    send_signal(&child.0, signal);
    let mut rest = String::new();
    stderr.read_to_string(&mut rest).unwrap();
    let mut child = child;
    let status = child.0.wait().unwrap();
    assert_eq!(status.code(), Some(3), "{rest}");
    assert!(rest.contains("ciberrato: interrupted after "), "{rest}");
    let text = std::fs::read_to_string(&json).unwrap();
    let _ = std::fs::remove_file(&json);
    let report: serde_json::Value = serde_json::from_str(&text).unwrap();
    let made = report["interrupted"]["runs"].as_u64().unwrap();
    // 69 starts over the 23 labs, 40 seeds each.
    assert_eq!(report["interrupted"]["of"], 69 * 40);
    assert!(made < 69 * 40, "{made}");
    assert_eq!(report["runs"].as_array().map(Vec::len), Some(made as usize));
}

#[test]
fn sigterm_ends_an_eval_with_the_report_of_the_runs_made() {
    interrupted_eval_writes_its_report("TERM");
}

#[test]
fn sigint_ends_an_eval_with_the_report_of_the_runs_made() {
    interrupted_eval_writes_its_report("INT");
}
