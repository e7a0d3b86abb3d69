//! The binary under failure: a simulator killed mid-run, a simulator that never answers, and
//! missing or malformed lab, grid and parameter files for every subcommand that reads them.

use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use ciberrato::protocol::{ClientMessage, Registration, SimMessage, decode_sim, encode_client};

use crate::support::fixtures::map_dir;
use crate::support::process::{Reaped, free_udp_port};

pub(crate) fn binary() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_ciberrato"));
    command.env_remove("RUST_LOG");
    command
}

pub(crate) fn maps() -> PathBuf {
    map_dir("default")
}

/// Start `ciberrato sim` on `port` and wait for its first line (it has bound its socket then...
/// or is about to: the client's registration retries cover the rest).
pub(crate) fn start_sim(port: u16) -> (Reaped, BufReader<std::process::ChildStdout>) {
    let mut child = binary()
        .args(["sim", "--port", &port.to_string(), "--autostart", "1"])
        .arg("--lab")
        .arg(maps().join("lab.xml"))
        .arg("--grid")
        .arg(maps().join("grid.xml"))
        .arg("--param")
        .arg(maps().join("params.xml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("ciberrato sim starts");
    let stdout = BufReader::new(child.stdout.take().unwrap());
    (Reaped(child), stdout)
}

pub(crate) fn wait_for_line(stdout: &mut BufReader<std::process::ChildStdout>, needle: &str) {
    let mut line = String::new();
    loop {
        line.clear();
        let n = stdout.read_line(&mut line).unwrap();
        assert!(n > 0, "the simulator ended before printing {needle:?}");
        if line.contains(needle) {
            return;
        }
    }
}

/// Register a View (a raw socket) and wait until the viewer stream shows Time ≥ `time`.
pub(crate) fn watch_until(sim: SocketAddr, time: u32) {
    let viewer = UdpSocket::bind("127.0.0.1:0").unwrap();
    viewer
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut out = Vec::new();
    encode_client(&ClientMessage::Registration(Registration::View), &mut out);
    viewer.send_to(&out, sim).unwrap();
    let mut buf = vec![0u8; 4096];
    loop {
        let (len, _) = viewer.recv_from(&mut buf).expect("the viewer stream");
        if let Ok(SimMessage::ViewRobot(robot)) = decode_sim(&buf[..len])
            && robot.time >= time
        {
            return;
        }
    }
}

/// Wait for `child` (spawned with piped stdout and stderr) to end, at most `deadline`: both
/// pipes are read to their end on threads of their own, which happens when the child exits.
/// Returns the output and how long the wait took.
pub(crate) fn finish(mut child: Child, deadline: Duration) -> (Output, Duration) {
    let started = Instant::now();
    let (tx, rx) = std::sync::mpsc::channel();
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out_tx = tx.clone();
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = std::io::Read::read_to_end(&mut stdout, &mut bytes);
        let _ = out_tx.send((1, bytes));
    });
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = std::io::Read::read_to_end(&mut stderr, &mut bytes);
        let _ = tx.send((2, bytes));
    });
    let (mut out, mut err) = (Vec::new(), Vec::new());
    for _ in 0..2 {
        let left = deadline.saturating_sub(started.elapsed());
        match rx.recv_timeout(left) {
            Ok((1, bytes)) => out = bytes,
            Ok((_, bytes)) => err = bytes,
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("the process did not end within {deadline:?}");
            }
        }
    }
    let status = child.wait().unwrap();
    let elapsed = started.elapsed();
    (
        Output {
            status,
            stdout: out,
            stderr: err,
        },
        elapsed,
    )
}

#[test]
fn a_simulator_killed_mid_run_ends_the_client_with_a_report() {
    let port = free_udp_port();
    let (mut sim, mut sim_out) = start_sim(port);
    let json = std::env::temp_dir().join(format!("ciberrato-killed-{port}.json"));
    let client = binary()
        .args(["run", "--host", "127.0.0.1", "--port", &port.to_string()])
        .args(["--robots", "1", "--timeout-ms", "1000", "--json"])
        .arg(&json)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_line(&mut sim_out, "has been registered");
    watch_until(SocketAddr::from(([127, 0, 0, 1], port)), 20);
    sim.0.kill().unwrap();
    let _ = sim.0.wait();
    let (output, elapsed) = finish(client, Duration::from_secs(10));
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        elapsed <= Duration::from_millis(2000),
        "ended {elapsed:?} after the kill (time-out 1 s + 1 s)"
    );
    assert_eq!(output.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("ciberrato: the simulator vanished: every robot lost after cycle"),
        "{stderr}"
    );
    assert!(stdout.contains("lost"), "the table: {stdout}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let _ = std::fs::remove_file(&json);
    assert_eq!(report["end_reason"], "simulator_vanished");
    assert!(report["cycles"].as_u64().unwrap() >= 19, "{report}");
    assert_eq!(report["robots"][0]["status"], "lost");
    assert_eq!(report["sim_time"], 1800);
}

#[test]
fn a_simulator_that_never_answers_is_one_clear_error_after_the_retries() {
    // A socket that reads and never answers.
    let silent = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = silent.local_addr().unwrap().port();
    let client = binary()
        .args(["run", "--host", "127.0.0.1", "--port", &port.to_string()])
        .args(["--robots", "2", "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (output, elapsed) = finish(client, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1));
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines,
        vec![format!(
            "ciberrato: the simulator never answered: no answer from the simulator at \
             127.0.0.1:{port} after 4 registration attempts"
        )],
    );
    // Four attempts of 500 ms, both robots in parallel.
    assert!(elapsed >= Duration::from_millis(2000), "{elapsed:?}");
    assert!(elapsed < Duration::from_secs(8), "{elapsed:?}");
    // Every attempt reached the socket: 2 robots x 4.
    silent.set_nonblocking(true).unwrap();
    let mut buf = [0u8; 1024];
    let mut datagrams = 0;
    while silent.recv_from(&mut buf).is_ok() {
        datagrams += 1;
    }
    assert_eq!(datagrams, 8);
}

// ---------------------------------------------------------------- bad files

struct BadFiles {
    dir: PathBuf,
}

impl BadFiles {
    fn new(tag: &str) -> BadFiles {
        let dir =
            std::env::temp_dir().join(format!("ciberrato-badfiles-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        BadFiles { dir }
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }
}

impl Drop for BadFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// (switch, file, the exact message after "ciberrato: <path>")
fn bad_cases(files: &BadFiles) -> Vec<(&'static str, PathBuf, String)> {
    let lab = files.write(
        "lab.xml",
        b"<Lab Name=\"x\" Width=\"10\" Height=\"5\">\r\n  <Wall Height=\"1\">\r\n <Corner X=\"1\" Y=2/>\r\n</Lab>\r\n",
    );
    let lab_bad_value = files.write(
        "lab-bad-value.xml",
        b"<Lab Name=\"x\" Width=\"10\" Height=\"5\">\n  <Beacon X=\"one\" Y=\"2\" Height=\"1\"/>\n</Lab>\n",
    );
    let grid = files.write(
        "grid.xml",
        b"<Grid>\n  <Position X=\"1\" Y=\"abc\" Dir=\"0\"/>\n</Grid>\n",
    );
    let param = files.write("param.xml", b"\n\n   <Parameters SimTime=\"-5\"/>\n");
    let truncated = files.write("truncated.xml", b"<Grid>\n  <Position X=\"1\" Y=\"2\"");
    let missing = files.dir.join("missing.xml");
    vec![
        ("--lab", lab, ":3:2: malformed XML".into()),
        (
            "--lab",
            lab_bad_value,
            ":2:3: <Beacon> X=\"one\" is not a valid value".into(),
        ),
        (
            "--grid",
            grid,
            ":2:3: <Position> Y=\"abc\" is not a valid value".into(),
        ),
        (
            "--param",
            param,
            ":3:4: <Parameters> SimTime=\"-5\" is not a valid value".into(),
        ),
        ("--grid", truncated, ":2:".into()),
        (
            "--lab",
            missing.clone(),
            ": No such file or directory".into(),
        ),
        (
            "--grid",
            missing.clone(),
            ": No such file or directory".into(),
        ),
        ("--param", missing, ": No such file or directory".into()),
    ]
}

fn assert_one_error_line(subcommand: &str, switch: &str, path: &Path, expected: &str) {
    let port = free_udp_port().to_string();
    let mut command = binary();
    if subcommand == "eval" {
        // eval takes its labs with --labs, and a good lab beside a bad grid or parameter file.
        let switch = if switch == "--lab" { "--labs" } else { switch };
        if switch != "--labs" {
            command
                .arg("eval")
                .arg("--labs")
                .arg(maps().join("lab.xml"));
        } else {
            command.arg("eval");
        }
        command.args(["--quiet", "--seeds", "1", switch]);
    } else {
        command.args([subcommand, "--port", &port, switch]);
    }
    let child = command
        .arg(path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (output, _) = finish(child, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&output.stderr);
    let context = format!("{subcommand} {switch} {}: {stderr}", path.display());
    assert_eq!(output.status.code(), Some(2), "{context}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{context}");
    let prefix = format!("ciberrato: {}", path.display());
    assert!(lines[0].starts_with(&prefix), "{context}");
    assert!(lines[0][prefix.len()..].starts_with(expected), "{context}");
    // Each cause once.
    let first_cause = lines[0][prefix.len()..].split(": ").nth(1).unwrap_or("");
    assert_eq!(lines[0].matches(first_cause).count(), 1, "{context}");
    assert!(!stderr.contains("panicked"), "{context}");
}

#[test]
fn bad_files_for_run_are_one_error_line_and_exit_2() {
    let files = BadFiles::new("run");
    for (switch, path, expected) in bad_cases(&files) {
        assert_one_error_line("run", switch, &path, &expected);
    }
}

#[test]
fn bad_files_for_sim_are_one_error_line_and_exit_2() {
    let files = BadFiles::new("sim");
    for (switch, path, expected) in bad_cases(&files) {
        assert_one_error_line("sim", switch, &path, &expected);
    }
}

#[test]
fn bad_files_for_eval_are_one_error_line_and_exit_2() {
    let files = BadFiles::new("eval");
    for (switch, path, expected) in bad_cases(&files) {
        assert_one_error_line("eval", switch, &path, &expected);
    }
}

#[test]
fn bad_files_for_stress_are_one_error_line_and_exit_2() {
    let files = BadFiles::new("stress");
    for (switch, path, expected) in bad_cases(&files) {
        assert_one_error_line("stress", switch, &path, &expected);
    }
}
