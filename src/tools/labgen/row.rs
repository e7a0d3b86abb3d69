//! The course labs' file layout (spec §8.2): `<Row Pos Pattern>` lines of 2 × 2 cells, as the
//! course's 2024/25 labs are written, and their one-position grid.

use std::fmt::Write as _;

use super::maze::{Edge, Edges};

/// Characters of a Row pattern per cell: the horizontal segment (2) and the post or vertical
/// wall at the cell's east side (1).
const PER_CELL: usize = 3;

/// A beacon and its target at the centre of a cell of the course grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourseTarget {
    /// The cell (column from the west, row from the south).
    pub cell: (usize, usize),
    pub beacon_height: f64,
    pub radius: f64,
}

impl CourseTarget {
    /// The centre of the cell, where the beacon and the target are.
    pub fn centre(&self) -> (f64, f64) {
        cell_centre(self.cell)
    }
}

/// The centre of a course cell (side 2).
pub fn cell_centre((i, j): (usize, usize)) -> (f64, f64) {
    (2.0 * i as f64 + 1.0, 2.0 * j as f64 + 1.0)
}

/// The lab file: the `<Lab>` header, every beacon and target (columns aligned, target k on
/// beacon k), then one `<Row>` per line of cells and of horizontal walls, top first. Even rows
/// hold the `|` walls between cells and `HH` on the start cell; odd rows the `--` walls under
/// the cells above and a `+` post at every joint. The border is left to the simulator.
pub fn lab_text(
    name: &str,
    edges: &Edges,
    start: (usize, usize),
    targets: &[CourseTarget],
) -> String {
    let (cols, rows) = edges.size();
    let mut text = format!(
        "<Lab Name=\"{name}\" Height=\"{}\" Width=\"{}\">\n",
        2 * rows,
        2 * cols
    );
    let xs: Vec<String> = targets
        .iter()
        .map(|t| format!("X=\"{}\"", t.centre().0))
        .collect();
    let ys: Vec<String> = targets
        .iter()
        .map(|t| format!("Y=\"{:.1}\"", t.centre().1))
        .collect();
    let x_width = xs.iter().map(String::len).max().unwrap_or(0);
    let y_width = ys.iter().map(String::len).max().unwrap_or(0);
    for ((target, x), y) in targets.iter().zip(&xs).zip(&ys) {
        let _ = writeln!(
            text,
            "\t\t<Beacon {x:<x_width$} {y:<y_width$} Height=\"{:.1}\"/>",
            target.beacon_height
        );
        let _ = writeln!(
            text,
            "\t\t<Target {x:<x_width$} {y:<y_width$} Radius=\"{:.1}\"/>",
            target.radius
        );
    }
    for pos in (0..2 * rows - 1).rev() {
        let pattern = if pos % 2 == 0 {
            cell_row(edges, pos / 2, start)
        } else {
            wall_row(edges, pos / 2 + 1)
        };
        let pos_attr = format!("Pos=\"{pos}\"");
        let _ = writeln!(text, "\t\t<Row  {pos_attr:<8} Pattern=\"{pattern}\"  />");
    }
    text.push_str("</Lab>\n\n");
    text
}

/// The pattern of cell row `j`: `|` where a wall stands between two cells, `HH` on the start.
fn cell_row(edges: &Edges, j: usize, start: (usize, usize)) -> String {
    let (cols, _) = edges.size();
    let mut pattern = vec![' '; PER_CELL * cols - 1];
    for i in 0..cols {
        if (i, j) == start {
            pattern[PER_CELL * i] = 'H';
            pattern[PER_CELL * i + 1] = 'H';
        }
        if i + 1 < cols && edges.present(Edge::Vertical(i + 1, j)) {
            pattern[PER_CELL * i + 2] = '|';
        }
    }
    pattern.into_iter().collect()
}

/// The pattern of the horizontal wall line `j` (y = 2j): `--` under every cell with a wall on
/// that side, `+` at every joint.
fn wall_row(edges: &Edges, j: usize) -> String {
    let (cols, _) = edges.size();
    let mut pattern = vec![' '; PER_CELL * cols - 1];
    for i in 0..cols {
        if edges.present(Edge::Horizontal(j, i)) {
            pattern[PER_CELL * i] = '-';
            pattern[PER_CELL * i + 1] = '-';
        }
        if i + 1 < cols {
            pattern[PER_CELL * i + 2] = '+';
        }
    }
    pattern.into_iter().collect()
}

/// The grid file: one position at the centre of `start`, facing east.
pub fn grid_text(start: (usize, usize)) -> String {
    let (x, y) = cell_centre(start);
    format!("<Grid>\n   <Position X=\"{x:.1}\" Y=\"{y:.1}\"  Dir=\"0.0\"/>\n</Grid>\n\n")
}
