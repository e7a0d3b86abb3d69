//! The live progress line of `run`: the cycle and every robot's behaviour, redrawn in place.

use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};
use tokio::task::JoinHandle;

use ciberrato::team::RobotProgress;

/// The team's progress sender and the task drawing it, when the line is wanted (not `quiet` and
/// stdout a terminal); `(None, None)` otherwise.
pub fn start(
    quiet: bool,
) -> (
    Option<UnboundedSender<RobotProgress>>,
    Option<JoinHandle<()>>,
) {
    if quiet || !std::io::stdout().is_terminal() {
        return (None, None);
    }
    let (tx, rx) = unbounded_channel();
    (Some(tx), Some(tokio::spawn(show_progress(rx))))
}

/// Redraws the line at most every 100 ms until the team drops its sender, then ends it.
async fn show_progress(mut rx: UnboundedReceiver<RobotProgress>) {
    let mut robots: BTreeMap<u32, RobotProgress> = BTreeMap::new();
    let mut last = Instant::now();
    while let Some(p) = rx.recv().await {
        robots.insert(p.pos, p);
        if last.elapsed() < Duration::from_millis(100) {
            continue;
        }
        last = Instant::now();
        let cycle = robots.values().map(|r| r.time).max().unwrap_or(0);
        let line: Vec<String> = robots
            .values()
            .map(|r| {
                format!(
                    "{}:{}",
                    r.pos,
                    r.behaviour.unwrap_or_else(|| r.status.label())
                )
            })
            .collect();
        print!("\rcycle {cycle:>5}  {}\x1b[K", line.join("  "));
        let _ = std::io::stdout().flush();
    }
    println!();
}
