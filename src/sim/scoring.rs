//! The scoring modes other than the competitive one (spec §7.3): which mode `--scoring N` means,
//! the CONTROL loop, the cells of the LINE CONTROL path and the ground-truth map files of the
//! MAPPING and PLANNING modes. The score updates themselves live in the engine; what we assumed
//! where the spec is thin is listed in the module docs of [`crate::sim`].

use super::SimError;
use super::geometry::{Point, WorldGeometry};

/// `--scoring N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScoringMode {
    /// 0: competitive (lower is better).
    Competitive,
    /// 1: follow the loop of 2×2 cells (higher is better).
    Control,
    /// 2: competitive score with P from 0; `mapping.out` written.
    Mapping,
    /// 3: competitive score with P from 0; `planning.out` written.
    Planning,
    /// 4 (1×1 cells, `diagonal` false) and 7 (0.5 cells, 45° allowed).
    LineControl { diagonal: bool },
    /// 5 (`planning` false) and 6: clearance reward; the line map written.
    LineMapping { planning: bool },
}

impl ScoringMode {
    pub fn from_number(n: u32) -> Result<ScoringMode, SimError> {
        Ok(match n {
            0 => ScoringMode::Competitive,
            1 => ScoringMode::Control,
            2 => ScoringMode::Mapping,
            3 => ScoringMode::Planning,
            4 => ScoringMode::LineControl { diagonal: false },
            5 => ScoringMode::LineMapping { planning: false },
            6 => ScoringMode::LineMapping { planning: true },
            7 => ScoringMode::LineControl { diagonal: true },
            other => return Err(SimError::UnsupportedScoring(other)),
        })
    }

    /// The side of the LINE CONTROL cells: 1 in mode 4, 0.5 in mode 7 (which allows 45° lines).
    pub fn line_cell_size(diagonal: bool) -> f64 {
        if diagonal { 0.5 } else { 1.0 }
    }

    /// The map file written at the first running step, if this mode writes one.
    pub fn map_file_name(self) -> Option<&'static str> {
        match self {
            ScoringMode::Mapping | ScoringMode::LineMapping { planning: false } => {
                Some("mapping.out")
            }
            ScoringMode::Planning | ScoringMode::LineMapping { planning: true } => {
                Some("planning.out")
            }
            _ => None,
        }
    }

    /// Whether P starts at 100 + 100·targets (only the competitive mode) rather than 0.
    pub fn competitive_start(self) -> bool {
        self == ScoringMode::Competitive
    }
}

/// A cell of a square grid of side `size` from the origin: (⌊x/size⌋, ⌊y/size⌋).
pub fn cell_of(p: Point, size: f64) -> (i64, i64) {
    ((p.x / size).floor() as i64, (p.y / size).floor() as i64)
}

fn centre(cell: (i64, i64), size: f64) -> Point {
    Point::new((cell.0 as f64 + 0.5) * size, (cell.1 as f64 + 0.5) * size)
}

/// Whether the segment between two points meets no solid wall other than the border.
fn free_between(geometry: &WorldGeometry, a: Point, b: Point) -> bool {
    geometry
        .solid_walls()
        .filter(|w| !w.is_border)
        .all(|w| !w.crosses_segment(a, b) && !w.contains(a) && !w.contains(b))
}

fn inside_lab(geometry: &WorldGeometry, cell: (i64, i64), size: f64) -> bool {
    let c = centre(cell, size);
    c.x > 0.0 && c.y > 0.0 && c.x < geometry.width && c.y < geometry.height
}

/// Whether `p` lies on a line (a wall of height ≤ 0).
fn on_line(geometry: &WorldGeometry, p: Point) -> bool {
    geometry
        .walls
        .iter()
        .any(|w| !w.is_border && !w.is_solid() && w.contains(p))
}

/// The CONTROL loop from the start cell of `start` (spec §7.3): 2×2 cells, first east, then at
/// each cell straight, right or left (the first whose centre-to-centre segment is free), until
/// the start cell comes round again. The cells in the order they are to be entered, the start
/// cell last.
pub fn control_loop(geometry: &WorldGeometry, start: Point) -> Option<Vec<(i64, i64)>> {
    const EAST: (i64, i64) = (1, 0);
    let first = cell_of(start, 2.0);
    let step_free = |from: (i64, i64), dir: (i64, i64)| {
        let to = (from.0 + dir.0, from.1 + dir.1);
        (inside_lab(geometry, to, 2.0)
            && free_between(geometry, centre(from, 2.0), centre(to, 2.0)))
        .then_some(to)
    };
    let mut cells = Vec::new();
    let mut at = step_free(first, EAST)?;
    let mut heading = EAST;
    cells.push(at);
    let limit = 4 * (geometry.width as usize / 2 + 1) * (geometry.height as usize / 2 + 1);
    while at != first {
        if cells.len() > limit {
            return None;
        }
        let right = (heading.1, -heading.0);
        let left = (-heading.1, heading.0);
        let (dir, next) = [heading, right, left]
            .into_iter()
            .find_map(|dir| step_free(at, dir).map(|next| (dir, next)))?;
        heading = dir;
        at = next;
        cells.push(at);
    }
    Some(cells)
}

/// The cells of the LINE CONTROL path: side 1 (mode 4) or 0.5 (mode 7), those whose centre lies
/// on a line.
pub fn line_cells(geometry: &WorldGeometry, size: f64) -> std::collections::HashSet<(i64, i64)> {
    let nx = (geometry.width / size).ceil() as i64;
    let ny = (geometry.height / size).ceil() as i64;
    let mut cells = std::collections::HashSet::new();
    for j in 0..ny.min(1 << 12) {
        for i in 0..nx.min(1 << 12) {
            if on_line(geometry, centre((i, j), size)) {
                cells.insert((i, j));
            }
        }
    }
    cells
}

/// The ground-truth map of a MAPPING or PLANNING mode (see the module docs of [`crate::sim`]
/// for the format).
pub fn ground_truth_map(
    geometry: &WorldGeometry,
    targets: &[Point],
    mode: ScoringMode,
) -> Option<String> {
    let (size, lines, planning) = match mode {
        ScoringMode::Mapping => (2.0, false, false),
        ScoringMode::Planning => (2.0, false, true),
        ScoringMode::LineMapping { planning } => (1.0, true, planning),
        _ => return None,
    };
    let cols = ((geometry.width / size).floor() as i64).clamp(1, 1 << 12);
    let rows = ((geometry.height / size).floor() as i64).clamp(1, 1 << 12);
    let open_cell = |cell: (i64, i64)| {
        let c = centre(cell, size);
        if lines {
            on_line(geometry, c)
        } else {
            !geometry
                .solid_walls()
                .any(|w| !w.is_border && w.contains(c))
        }
    };
    let open_link = |a: (i64, i64), b: (i64, i64)| {
        let (pa, pb) = (centre(a, size), centre(b, size));
        if lines {
            on_line(geometry, pa.plus(pb).scale(0.5)) && open_cell(a) && open_cell(b)
        } else {
            open_cell(a) && open_cell(b) && free_between(geometry, pa, pb)
        }
    };
    let target_cells: Vec<(i64, i64)> = targets.iter().map(|&t| cell_of(t, size)).collect();
    let mut text = String::new();
    for j in (0..rows).rev() {
        for i in 0..cols {
            let cell = (i, j);
            let mark = match target_cells.iter().position(|&t| t == cell) {
                Some(k) if planning => char::from_digit((k % 10) as u32, 10).unwrap_or('X'),
                _ if open_cell(cell) => 'X',
                _ => ' ',
            };
            text.push(mark);
            if i + 1 < cols {
                text.push(match (open_link(cell, (i + 1, j)), lines) {
                    (true, _) => 'X',
                    (false, false) => '|',
                    (false, true) => ' ',
                });
            }
        }
        text.push('\n');
        if j > 0 {
            for i in 0..cols {
                text.push(match (open_link((i, j), (i, j - 1)), lines) {
                    (true, _) => 'X',
                    (false, false) => '-',
                    (false, true) => ' ',
                });
                if i + 1 < cols {
                    text.push(' ');
                }
            }
            text.push('\n');
        }
    }
    if planning {
        let links = |a: (i64, i64), b: (i64, i64)| open_link(a, b);
        match best_tour(&target_cells, cols, rows, &links) {
            Some((tour, steps)) => {
                let names: Vec<String> = tour.iter().map(|k| k.to_string()).collect();
                text.push_str(&names.join(" "));
                text.push('\n');
                text.push_str(&format!("{}\n", steps as f64 * size));
            }
            None => text.push_str("no tour\n"),
        }
    }
    Some(text)
}

/// Cell steps between every pair of target cells (breadth-first over open links).
fn cell_distances(
    cells: &[(i64, i64)],
    cols: i64,
    rows: i64,
    links: &dyn Fn((i64, i64), (i64, i64)) -> bool,
) -> Vec<Vec<Option<u32>>> {
    let index = |c: (i64, i64)| (c.1 * cols + c.0) as usize;
    cells
        .iter()
        .map(|&from| {
            let mut dist = vec![None; (cols * rows) as usize];
            let mut queue = std::collections::VecDeque::new();
            if from.0 >= 0 && from.1 >= 0 && from.0 < cols && from.1 < rows {
                dist[index(from)] = Some(0u32);
                queue.push_back(from);
            }
            while let Some(at) = queue.pop_front() {
                let d = dist[index(at)].unwrap_or(0);
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let next = (at.0 + dx, at.1 + dy);
                    if next.0 < 0 || next.1 < 0 || next.0 >= cols || next.1 >= rows {
                        continue;
                    }
                    if dist[index(next)].is_none() && links(at, next) {
                        dist[index(next)] = Some(d + 1);
                        queue.push_back(next);
                    }
                }
            }
            cells
                .iter()
                .map(|&to| {
                    (to.0 >= 0 && to.1 >= 0 && to.0 < cols && to.1 < rows)
                        .then(|| dist[index(to)])
                        .flatten()
                })
                .collect()
        })
        .collect()
}

/// The shortest closed tour from target 0 through every target and back (exhaustive up to 9
/// targets, nearest-neighbour beyond), in cell steps.
fn best_tour(
    cells: &[(i64, i64)],
    cols: i64,
    rows: i64,
    links: &dyn Fn((i64, i64), (i64, i64)) -> bool,
) -> Option<(Vec<usize>, u32)> {
    if cells.is_empty() {
        return None;
    }
    let dist = cell_distances(cells, cols, rows, links);
    let d = |a: usize, b: usize| dist.get(a).and_then(|row| row.get(b).copied().flatten());
    let length = |order: &[usize]| -> Option<u32> {
        let mut total = 0;
        let mut at = 0;
        for &k in order.iter().chain(std::iter::once(&0)) {
            total += d(at, k)?;
            at = k;
        }
        Some(total)
    };
    let mut rest: Vec<usize> = (1..cells.len()).collect();
    let mut best: Option<(Vec<usize>, u32)> = None;
    if rest.len() <= 8 {
        permutations(&mut rest, 0, &mut |order| {
            if let Some(total) = length(order)
                && best.as_ref().is_none_or(|(_, b)| total < *b)
            {
                best = Some((order.to_vec(), total));
            }
        });
    } else {
        let mut order = Vec::new();
        let mut at = 0;
        while !rest.is_empty() {
            let (i, _) = rest
                .iter()
                .enumerate()
                .filter_map(|(i, &k)| d(at, k).map(|dd| (i, dd)))
                .min_by_key(|&(_, dd)| dd)?;
            at = rest.remove(i);
            order.push(at);
        }
        best = length(&order).map(|total| (order, total));
    }
    best.map(|(order, total)| {
        let mut tour = vec![0];
        tour.extend(order);
        tour.push(0);
        (tour, total)
    })
}

fn permutations(items: &mut Vec<usize>, k: usize, visit: &mut dyn FnMut(&[usize])) {
    if k >= items.len() {
        visit(items);
        return;
    }
    for i in k..items.len() {
        items.swap(k, i);
        permutations(items, k + 1, visit);
        items.swap(k, i);
    }
}
