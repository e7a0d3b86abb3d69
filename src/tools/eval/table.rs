//! The evaluation report as JSON and as a fixed-width table.

use std::fmt::Write as _;

use super::EvalReport;
use super::summary::Summary;

/// `v` with `decimals` decimals, or `-` when there is none.
fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.decimals$}"))
}

impl EvalReport {
    /// The report as JSON (schema in the module docs).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }

    /// A fixed-width table: one line per lab, then one per group (if any), then the total, each
    /// part after a separator line.
    pub fn table(&self) -> String {
        let width = self
            .labs
            .iter()
            .chain(&self.groups)
            .map(|s| s.lab.chars().count())
            .max()
            .unwrap_or(5)
            .max(5);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:<width$}  {:>4}  {:>6}  {:>8}  {:>6}  {:>6}  {:>6}  {:>5}  {:>4} {:>4} {:>4} {:>4}  {:>6}  {:>5}",
            "lab",
            "runs",
            "reach%",
            "mission%",
            "score",
            "median",
            "p90",
            "coll",
            "tout",
            "stuk",
            "refu",
            "err",
            "LB",
            "ratio"
        );
        let line = |out: &mut String, s: &Summary| {
            let _ = writeln!(
                out,
                "{:<width$}  {:>4}  {:>6.1}  {:>8.1}  {:>6.1}  {:>6}  {:>6}  {:>5.2}  {:>4} {:>4} {:>4} {:>4}  {:>6}  {:>5}",
                s.lab,
                s.runs,
                s.reached_pct,
                s.mission_complete_pct,
                s.mean_score,
                opt(s.median_cycles, 0),
                opt(s.p90_cycles, 0),
                s.collisions_per_run,
                s.failures.timeout,
                s.failures.stuck,
                s.failures.refused,
                s.failures.error,
                opt(s.lower_bound_cycles, 0),
                opt(s.ratio, 2),
            );
        };
        let separator = "-".repeat(width + 92);
        for s in &self.labs {
            line(&mut out, s);
        }
        if !self.groups.is_empty() {
            let _ = writeln!(out, "{separator}");
            for s in &self.groups {
                line(&mut out, s);
            }
        }
        let _ = writeln!(out, "{separator}");
        line(&mut out, &self.total);
        out
    }
}
