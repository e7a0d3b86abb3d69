//! The token that SIGINT (Ctrl-C) and SIGTERM cancel, so a run, a stress test or a simulator
//! stops cleanly, and the exit code of a run they cut short.

use std::process::ExitCode;

use anyhow::{Context, Result};
use tokio_util::sync::CancellationToken;

/// The exit code of a run or stress test ended by SIGINT or SIGTERM (its report is written).
pub const INTERRUPTED: u8 = 3;

/// [`INTERRUPTED`] as an exit code.
pub fn interrupted() -> ExitCode {
    ExitCode::from(INTERRUPTED)
}

/// A token cancelled on the first SIGINT or SIGTERM. The handlers are in place when this
/// returns, so a signal that comes later never takes the default action (ending the process
/// without a report).
pub fn signal_token() -> Result<CancellationToken> {
    let token = CancellationToken::new();
    let on_signal = token.clone();
    let signals = Signals::install()?;
    tokio::spawn(async move {
        signals.first().await;
        on_signal.cancel();
    });
    Ok(token)
}

#[cfg(unix)]
struct Signals {
    interrupt: tokio::signal::unix::Signal,
    terminate: tokio::signal::unix::Signal,
}

#[cfg(unix)]
impl Signals {
    fn install() -> Result<Signals> {
        use tokio::signal::unix::{SignalKind, signal};
        Ok(Signals {
            interrupt: signal(SignalKind::interrupt()).context("cannot handle SIGINT")?,
            terminate: signal(SignalKind::terminate()).context("cannot handle SIGTERM")?,
        })
    }

    async fn first(mut self) {
        tokio::select! {
            _ = self.interrupt.recv() => {}
            _ = self.terminate.recv() => {}
        }
    }
}

#[cfg(not(unix))]
struct Signals;

#[cfg(not(unix))]
impl Signals {
    fn install() -> Result<Signals> {
        Ok(Signals)
    }

    async fn first(self) {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    }
}
