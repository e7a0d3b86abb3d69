//! Running the `ciberrato` binary: a free port for it, a guard that ends it, and signals to it.

use std::process::Child;

/// A UDP port free right now on 127.0.0.1 (the OS hands out a fresh one each time).
pub fn free_udp_port() -> u16 {
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.local_addr().unwrap().port()
}

/// Kills the child when the test ends, whatever happens (an assertion failing included).
pub struct Reaped(pub Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Sends signal `name` (`TERM`, `INT`, ...) to `child` with kill(1).
pub fn send_signal(child: &Child, name: &str) {
    let status = std::process::Command::new("kill")
        .args(["-s", name, &child.id().to_string()])
        .status()
        .expect("kill(1) runs");
    assert!(status.success(), "kill -s {name} {}", child.id());
}
