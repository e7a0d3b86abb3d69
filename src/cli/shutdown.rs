//! The token that Ctrl-C cancels, so a run or a simulator stops cleanly.

use tokio_util::sync::CancellationToken;

/// A token cancelled on the first Ctrl-C.
pub fn ctrl_c_token() -> CancellationToken {
    let token = CancellationToken::new();
    let on_signal = token.clone();
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_ok() {
            on_signal.cancel();
        }
    });
    token
}
