//! The course judge (the course challenges: `tests/fixtures/challenges/README.md`): the map score
//! of `mapping_score.awk` and the path score of `planning_score.awk`, giving the same numbers as
//! the course's scripts, and an account of why: which cells and walls are wrong or missing,
//! which step of a path is illegal, the optimal tour beside the candidate's.
//!
//! Map files are 27 lines of 55 characters centred on the start cell: a cell dx cells east and
//! dy north of the start is at column 28 + 2·dx, line 14 − 2·dy (1-based). Path files are one
//! `x y` pair per line in units relative to the start (y north).

use std::fmt::Write as _;

/// Columns of a map line of the course labs.
pub const MAP_WIDTH: usize = 55;
/// The start cell's column and line (1-based).
const START_COLUMN: i64 = 28;
const START_LINE: i64 = 14;
/// Shifts tried in each direction by the map score.
const MAX_SHIFT: i64 = 2;
/// The map score's penalty per unit of shift.
const SHIFT_FACTOR: f64 = 0.85;

/// Why a file cannot be judged: the line (1-based) of the problem in its file, and what it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {problem}")]
pub struct JudgeError {
    pub line: usize,
    pub problem: JudgeProblem,
}

/// What is wrong with a line of a path file or of the reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JudgeProblem {
    /// A path line that is not `x y` in whole units.
    #[error("expected two numbers `x y` (whole units), found {0:?}")]
    NotTwoNumbers(String),
    /// The reference's last line (trimmed, at most 40 characters) is not the best tour's length:
    /// not a `planning.out` with targets.
    #[error("expected the best tour's length, found {0:?}: not a planning.out with targets")]
    NoTourLength(String),
}

/// A cell or wall character that differs at the best shift (1-based, in the reference).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MapDifference {
    pub line: usize,
    pub column: usize,
    pub expected: char,
    /// `None`: the candidate left it unknown (a space).
    pub found: Option<char>,
}

/// The map score and how it came about.
#[derive(Debug, Clone, PartialEq)]
pub struct MapJudgement {
    /// The course's figure: the best shift's points × 0.85^(|di| + |dj|).
    pub score: f64,
    /// The best shift: candidate line L is compared with reference line L + di, candidate
    /// column i + dj with reference column i.
    pub shift: (i64, i64),
    /// The reference against itself, the best a map can score.
    pub perfect: f64,
    /// At the best shift: characters that differ, and reference characters left unknown.
    pub wrong: Vec<MapDifference>,
    pub missing: Vec<MapDifference>,
    /// Candidate lines whose length is not 55, and whether there are 27 of them (the course's
    /// script only warns).
    pub bad_lengths: Vec<usize>,
    pub line_count: usize,
}

fn lines(text: &str) -> Vec<&str> {
    text.lines().collect()
}

/// The points of one shift (the awk's inner loops, 1-based as it is).
fn shift_points(reference: &[&str], candidate: &[&str], di: i64, dj: i64) -> i64 {
    let mut points = 0;
    for (l, cand) in candidate.iter().enumerate() {
        let Some(reference_line) = reference_line(reference, l as i64 + 1 + di) else {
            continue;
        };
        let cand: Vec<char> = cand.chars().collect();
        for (i, expected) in reference_line.chars().enumerate() {
            let j = i as i64 + 1 + dj;
            if j < 0 || j >= cand.len() as i64 {
                continue;
            }
            // Column 0 does not exist: it reads as empty, which is not a space.
            let found = usize::try_from(j - 1)
                .ok()
                .and_then(|k| cand.get(k).copied());
            if found == Some(' ') {
                continue;
            }
            points += if found == Some(expected) { 10 } else { -5 };
        }
    }
    points
}

/// Reference line `line` (1-based) when it exists and is exactly 55 characters long.
fn reference_line<'a>(reference: &[&'a str], line: i64) -> Option<&'a str> {
    let index = usize::try_from(line.checked_sub(1)?).ok()?;
    reference
        .get(index)
        .copied()
        .filter(|l| l.chars().count() == MAP_WIDTH)
}

fn best_shift(reference: &[&str], candidate: &[&str]) -> (f64, (i64, i64)) {
    let mut best = (f64::NEG_INFINITY, (0, 0));
    for di in -MAX_SHIFT..=MAX_SHIFT {
        for dj in -MAX_SHIFT..=MAX_SHIFT {
            let points = shift_points(reference, candidate, di, dj) as f64;
            let scaled = points * SHIFT_FACTOR.powi((di.abs() + dj.abs()) as i32);
            if scaled > best.0 {
                best = (scaled, (di, dj));
            }
        }
    }
    best
}

/// Judge a map file against `mapping.out` (or `planning.out`).
pub fn judge_map(reference: &str, candidate: &str) -> MapJudgement {
    let (reference, candidate) = (lines(reference), lines(candidate));
    let (score, shift) = best_shift(&reference, &candidate);
    let (perfect, _) = best_shift(&reference, &reference);
    let (mut wrong, mut missing) = (Vec::new(), Vec::new());
    for (l, reference_text) in reference.iter().enumerate() {
        if reference_text.chars().count() != MAP_WIDTH {
            continue;
        }
        let cand_line = usize::try_from(l as i64 - shift.0)
            .ok()
            .and_then(|k| candidate.get(k))
            .map(|c| c.chars().collect::<Vec<char>>())
            .unwrap_or_default();
        for (i, expected) in reference_text.chars().enumerate() {
            let found = usize::try_from(i as i64 + shift.1)
                .ok()
                .and_then(|k| cand_line.get(k).copied())
                .filter(|&c| c != ' ');
            let at = |found| MapDifference {
                line: l + 1,
                column: i + 1,
                expected,
                found,
            };
            match found {
                None if expected != ' ' => missing.push(at(None)),
                Some(c) if c != expected => wrong.push(at(Some(c))),
                _ => {}
            }
        }
    }
    MapJudgement {
        score,
        shift,
        perfect,
        wrong,
        missing,
        bad_lengths: candidate
            .iter()
            .enumerate()
            .filter(|(_, l)| l.chars().count() != MAP_WIDTH)
            .map(|(k, _)| k + 1)
            .collect(),
        line_count: candidate.len(),
    }
}

/// A position of a path, in units relative to the start (y north).
pub type PathPoint = (i64, i64);

/// Read a path file: one `x y` pair of integers per line (blank lines ignored).
pub fn parse_path(text: &str) -> Result<Vec<PathPoint>, JudgeError> {
    let mut points = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = || JudgeError {
            line: k + 1,
            problem: JudgeProblem::NotTwoNumbers(line.to_string()),
        };
        let mut fields = line.split_whitespace();
        let (Some(x), Some(y), None) = (fields.next(), fields.next(), fields.next()) else {
            return Err(bad());
        };
        let (Ok(x), Ok(y)) = (x.parse::<i64>(), y.parse::<i64>()) else {
            return Err(bad());
        };
        points.push((x, y));
    }
    Ok(points)
}

/// Why a path scores 0.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathFault {
    /// The first or the last point is not `0 0`.
    NotClosed,
    /// The step from point `from` (1-based, in the file's points) crosses a wall or is no
    /// step of 2 along x or y: its midpoint is not an open passage.
    IllegalStep { from: usize, at: PathPoint },
}

/// The path score and how it came about.
#[derive(Debug, Clone, PartialEq)]
pub struct PathJudgement {
    /// The course's figure.
    pub score: f64,
    pub fault: Option<PathFault>,
    /// The path's length (units) and the best closed tour's (from the reference).
    pub length: f64,
    pub best_length: f64,
    /// The best tour's order (target numbers, from the reference), empty if it has none.
    pub best_tour: Vec<usize>,
    /// The targets in the order the path first reaches them.
    pub visited: Vec<usize>,
    pub targets: usize,
}

/// The character of the reference map at a point (units relative to the start).
fn map_char(map: &[&str], (x, y): PathPoint) -> Option<char> {
    let line = usize::try_from(START_LINE - y - 1).ok()?;
    let column = usize::try_from(START_COLUMN + x - 1).ok()?;
    map.get(line)?.chars().nth(column)
}

/// Where each target digit sits in the reference map, by target number.
fn targets(map: &[&str]) -> Vec<(usize, PathPoint)> {
    let mut found = Vec::new();
    for (l, line) in map
        .iter()
        .enumerate()
        .filter(|(_, l)| l.chars().count() == MAP_WIDTH)
    {
        for (c, ch) in line.chars().enumerate() {
            if let Some(k) = ch.to_digit(10) {
                let point = (c as i64 + 1 - START_COLUMN, START_LINE - (l as i64 + 1));
                found.push((k as usize, point));
            }
        }
    }
    found.sort();
    found
}

/// Judge a path file (already parsed) against `planning.out`.
pub fn judge_path(reference: &str, path: &[PathPoint]) -> Result<PathJudgement, JudgeError> {
    let map = lines(reference);
    let last = map.last().copied().unwrap_or_default();
    let best_length: f64 = last.trim().parse().map_err(|_| JudgeError {
        line: map.len().max(1),
        problem: JudgeProblem::NoTourLength(last.trim().chars().take(40).collect()),
    })?;
    let best_tour = map
        .iter()
        .rev()
        .nth(1)
        .map(|l| {
            l.split_whitespace()
                .filter_map(|t| t.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    let targets = targets(&map);
    let length: f64 = path
        .windows(2)
        .map(|w| ((w[1].0 - w[0].0) as f64).hypot((w[1].1 - w[0].1) as f64))
        .sum();
    let mut visited: Vec<usize> = Vec::new();
    for p in path {
        for &(k, at) in &targets {
            if at == *p && !visited.contains(&k) {
                visited.push(k);
            }
        }
    }
    let mut judgement = PathJudgement {
        score: 0.0,
        fault: None,
        length,
        best_length,
        best_tour,
        visited,
        targets: targets.len(),
    };
    if path.first() != Some(&(0, 0)) || path.last() != Some(&(0, 0)) {
        judgement.fault = Some(PathFault::NotClosed);
        return Ok(judgement);
    }
    for (k, w) in path.windows(2).enumerate() {
        let twice = (w[0].0 + w[1].0, w[0].1 + w[1].1);
        let midpoint = (twice.0 / 2, twice.1 / 2);
        let whole = twice.0 % 2 == 0 && twice.1 % 2 == 0;
        if !whole || map_char(&map, midpoint) != Some('X') {
            judgement.fault = Some(PathFault::IllegalStep {
                from: k + 1,
                at: w[0],
            });
            return Ok(judgement);
        }
    }
    let n = judgement.targets.max(1) as f64;
    let seen = judgement.visited.len() as f64;
    let unseen = judgement.targets as f64 - seen;
    let ratio = if length > 0.0 {
        best_length / length
    } else {
        0.0
    };
    judgement.score = (ratio - unseen / n).min(seen / n);
    Ok(judgement)
}

/// A number as awk prints it: integers whole, others with 6 significant digits (`%.6g`).
pub fn awk_number(x: f64) -> String {
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    let digits = if x == 0.0 {
        0
    } else {
        x.abs().log10().floor() as i32
    };
    if !(-5..6).contains(&digits) {
        return format!("{x:.5e}");
    }
    let decimals = usize::try_from(5 - digits).unwrap_or(0);
    let text = format!("{x:.decimals$}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_string()
}

impl MapJudgement {
    /// The course script's line, then the account.
    pub fn report(&self) -> String {
        let mut out = format!("mapping score:{}\n", awk_number(self.score));
        let _ = writeln!(
            out,
            "{:.1} % of the perfect map's {} (best shift: {} lines, {} columns)",
            100.0 * self.score / self.perfect.max(1.0),
            awk_number(self.perfect),
            self.shift.0,
            self.shift.1
        );
        if self.line_count != 27 || !self.bad_lengths.is_empty() {
            let _ = writeln!(
                out,
                "shape: {} lines (27 expected), lines not 55 long: {:?}",
                self.line_count, self.bad_lengths
            );
        }
        let list = |out: &mut String, what: &str, items: &[MapDifference]| {
            let _ = writeln!(out, "{what}: {}", items.len());
            for d in items.iter().take(20) {
                let _ = writeln!(
                    out,
                    "  line {:>2} column {:>2}: expected {:?}, found {:?}",
                    d.line,
                    d.column,
                    d.expected,
                    d.found.unwrap_or(' ')
                );
            }
            if items.len() > 20 {
                let _ = writeln!(out, "  ... and {} more", items.len() - 20);
            }
        };
        list(&mut out, "wrong", &self.wrong);
        list(&mut out, "missing", &self.missing);
        out
    }
}

impl PathJudgement {
    /// The course script's line, then the account.
    pub fn report(&self) -> String {
        let mut out = format!("Planning score: {}\n", awk_number(self.score));
        match &self.fault {
            Some(PathFault::NotClosed) => {
                out.push_str("the path does not start and end at `0 0`\n");
            }
            Some(PathFault::IllegalStep { from, at }) => {
                let _ = writeln!(
                    out,
                    "the step after point {from} ({} {}) crosses a wall or is not a step of 2",
                    at.0, at.1
                );
            }
            None => {}
        }
        let numbers = |ks: &[usize]| -> String {
            let ks: Vec<String> = ks.iter().map(ToString::to_string).collect();
            ks.join(" ")
        };
        let mut order = self.visited.clone();
        if self.fault != Some(PathFault::NotClosed) && order.first() == Some(&0) {
            order.push(0);
        }
        let _ = writeln!(
            out,
            "best tour: {}, length {}",
            numbers(&self.best_tour),
            awk_number(self.best_length)
        );
        let _ = writeln!(
            out,
            "this path: {}, length {} (targets in the order first reached: {} of {})",
            numbers(&order),
            awk_number(self.length),
            self.visited.len(),
            self.targets
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_as_awk_prints_them() {
        assert_eq!(awk_number(3110.0), "3110");
        assert_eq!(awk_number(2643.5), "2643.5");
        assert_eq!(awk_number(2_246.968_75), "2246.97");
        assert_eq!(awk_number(2.0 / 3.0), "0.666667");
        assert_eq!(awk_number(0.75), "0.75");
        assert_eq!(awk_number(0.0), "0");
        assert_eq!(awk_number(-12.25), "-12.25");
    }

    #[test]
    fn bad_path_lines_are_errors_with_their_line() {
        assert_eq!(parse_path("0 0\n\n2 0\n"), Ok(vec![(0, 0), (2, 0)]));
        assert_eq!(
            parse_path("0 0\n\n2 x\n"),
            Err(JudgeError {
                line: 3,
                problem: JudgeProblem::NotTwoNumbers("2 x".into())
            })
        );
        assert!(parse_path("0 0 0\n").is_err());
        assert!(matches!(
            judge_path("map\nmore\n", &[(0, 0)]),
            Err(JudgeError {
                line: 2,
                problem: JudgeProblem::NoTourLength(_)
            })
        ));
    }
}
