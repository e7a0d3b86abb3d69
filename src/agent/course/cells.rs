//! The course labs' cell map: 2 × 2 cells addressed relative to the start cell, and what the
//! robot has learnt of the walls between them, with the map file the judge reads.
//!
//! Each side between two neighbouring cells collects votes (wall or open) from the IR readings
//! taken near a cell centre; a side is known once its votes agree often enough.

use std::collections::{BTreeMap, HashMap};

/// Cell size of the course labs (walls on even coordinates).
pub const CELL: f64 = 2.0;
/// The map file: 55 columns × 27 lines, the start cell at column 28, line 14 (1-based).
pub const MAP_COLUMNS: usize = 55;
pub const MAP_LINES: usize = 27;
const START_COLUMN: i64 = 27;
const START_LINE: i64 = 13;

/// A cell, in cells east (`x`) and north (`y`) of the start cell.
pub type Cell = (i32, i32);

/// The four directions of the grid, counter-clockwise from east.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dir {
    East,
    North,
    West,
    South,
}

impl Dir {
    pub const ALL: [Dir; 4] = [Dir::East, Dir::North, Dir::West, Dir::South];

    /// The cell offset of one step.
    pub fn step(self) -> (i32, i32) {
        match self {
            Dir::East => (1, 0),
            Dir::North => (0, 1),
            Dir::West => (-1, 0),
            Dir::South => (0, -1),
        }
    }

    /// The heading in radians (east 0, counter-clockwise).
    pub fn angle(self) -> f64 {
        f64::from(self.index()) * std::f64::consts::FRAC_PI_2
    }

    pub fn index(self) -> u8 {
        match self {
            Dir::East => 0,
            Dir::North => 1,
            Dir::West => 2,
            Dir::South => 3,
        }
    }

    pub fn from_index(i: u8) -> Dir {
        Dir::ALL[usize::from(i % 4)]
    }

    /// Quarter turns counter-clockwise (negative: clockwise).
    pub fn turned(self, quarters: i32) -> Dir {
        Dir::from_index((i32::from(self.index()) + quarters).rem_euclid(4) as u8)
    }

    /// The direction nearest to `angle` (radians) and how far from it `angle` is.
    pub fn nearest(angle: f64) -> (Dir, f64) {
        let quarters = (angle / std::f64::consts::FRAC_PI_2).round();
        let dir = Dir::from_index(quarters.rem_euclid(4.0) as u8);
        let off = crate::agent::percept::wrap_angle(angle - dir.angle());
        (dir, off)
    }
}

/// The neighbour of `cell` across `dir`.
pub fn neighbour(cell: Cell, dir: Dir) -> Cell {
    let (dx, dy) = dir.step();
    (cell.0 + dx, cell.1 + dy)
}

/// The cell a position (units relative to the start cell's centre) lies in.
pub fn cell_at(x: f64, y: f64) -> Cell {
    ((x / CELL).round() as i32, (y / CELL).round() as i32)
}

/// The centre of a cell, in units relative to the start cell's centre.
pub fn centre(cell: Cell) -> (f64, f64) {
    (f64::from(cell.0) * CELL, f64::from(cell.1) * CELL)
}

/// One side between two cells, named by its cell to the west or south.
type Side = (Cell, bool);

fn side(cell: Cell, dir: Dir) -> Side {
    match dir {
        Dir::East => (cell, true),
        Dir::North => (cell, false),
        Dir::West => (neighbour(cell, Dir::West), true),
        Dir::South => (neighbour(cell, Dir::South), false),
    }
}

/// What is known of one side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Passage {
    Unknown,
    Open,
    Wall,
}

#[derive(Debug, Clone, Copy, Default)]
struct Votes {
    wall: u32,
    open: u32,
}

/// The map the robot builds.
#[derive(Debug, Clone, Default)]
pub struct CellMap {
    votes: HashMap<Side, Votes>,
    /// Target id → its cell, as the ground sensor showed it.
    targets: BTreeMap<usize, Cell>,
    /// Votes a side needs, with a clear majority, to be known.
    votes_needed: u32,
    /// Bumped at every change that alters the map file.
    revision: u64,
}

impl CellMap {
    pub fn new(votes_needed: u32) -> CellMap {
        CellMap {
            votes_needed: votes_needed.max(1),
            ..CellMap::default()
        }
    }

    /// One reading of the side of `cell` towards `dir`.
    pub fn vote(&mut self, cell: Cell, dir: Dir, wall: bool) {
        let before = self.passage(cell, dir);
        let v = self.votes.entry(side(cell, dir)).or_default();
        if wall {
            v.wall += 1;
        } else {
            v.open += 1;
        }
        if self.passage(cell, dir) != before {
            self.revision += 1;
        }
    }

    /// What is known of the side of `cell` towards `dir`: the majority once it has the votes
    /// needed and outnumbers the minority three to one.
    pub fn passage(&self, cell: Cell, dir: Dir) -> Passage {
        let Some(v) = self.votes.get(&side(cell, dir)) else {
            return Passage::Unknown;
        };
        if v.wall >= self.votes_needed && v.wall >= 3 * v.open {
            Passage::Wall
        } else if v.open >= self.votes_needed && v.open >= 3 * v.wall {
            Passage::Open
        } else {
            Passage::Unknown
        }
    }

    /// Decides the unknown sides of `cell` by the plain majority of their votes (a wall on a
    /// tie or without votes): a robot that cannot make up its mind must still move on.
    pub fn settle(&mut self, cell: Cell) {
        for dir in Dir::ALL {
            if self.passage(cell, dir) != Passage::Unknown {
                continue;
            }
            let v = self.votes.entry(side(cell, dir)).or_default();
            let wall = v.wall >= v.open;
            let needed = self.votes_needed.max(3 * v.wall.max(v.open) + 1);
            if wall {
                v.wall = needed;
            } else {
                v.open = needed;
            }
            self.revision += 1;
        }
    }

    /// Whether every side of `cell` is known.
    pub fn complete(&self, cell: Cell) -> bool {
        Dir::ALL
            .iter()
            .all(|&d| self.passage(cell, d) != Passage::Unknown)
    }

    pub fn set_target(&mut self, id: usize, cell: Cell) {
        if self.targets.insert(id, cell) != Some(cell) {
            self.revision += 1;
        }
    }

    pub fn targets(&self) -> &BTreeMap<usize, Cell> {
        &self.targets
    }

    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The cells known reachable: the start cell and every cell joined to it by open sides.
    pub fn reachable(&self) -> Vec<Cell> {
        let mut seen = vec![(0, 0)];
        let mut i = 0;
        while i < seen.len() {
            let cell = seen[i];
            i += 1;
            for dir in Dir::ALL {
                let next = neighbour(cell, dir);
                if self.passage(cell, dir) == Passage::Open && !seen.contains(&next) {
                    seen.push(next);
                }
            }
        }
        seen
    }

    /// The map file: 27 lines of 55 characters, `start` at the start cell (`I` in C2, `0` when
    /// the target digits are drawn), `X` for reachable cells and open sides, `|` / `-` for walls
    /// beside them, spaces for the unknown.
    pub fn map_text(&self, start: char, digits: bool) -> String {
        let mut grid = vec![vec![' '; MAP_COLUMNS]; MAP_LINES];
        let mut put = |col: i64, line: i64, c: char| {
            if (0..MAP_COLUMNS as i64).contains(&col) && (0..MAP_LINES as i64).contains(&line) {
                grid[line as usize][col as usize] = c;
            }
        };
        for cell in self.reachable() {
            let col = START_COLUMN + 2 * i64::from(cell.0);
            let line = START_LINE - 2 * i64::from(cell.1);
            put(col, line, 'X');
            for dir in Dir::ALL {
                let (dx, dy) = dir.step();
                let mark = match (self.passage(cell, dir), dir) {
                    (Passage::Unknown, _) => continue,
                    (Passage::Open, _) => 'X',
                    (Passage::Wall, Dir::East | Dir::West) => '|',
                    (Passage::Wall, Dir::North | Dir::South) => '-',
                };
                put(col + i64::from(dx), line - i64::from(dy), mark);
            }
        }
        put(START_COLUMN, START_LINE, start);
        if digits {
            for (&id, &cell) in &self.targets {
                if let Some(digit) = char::from_digit(id as u32, 10) {
                    put(
                        START_COLUMN + 2 * i64::from(cell.0),
                        START_LINE - 2 * i64::from(cell.1),
                        digit,
                    );
                }
            }
        }
        let mut text = String::with_capacity(MAP_LINES * (MAP_COLUMNS + 1));
        for line in grid {
            text.extend(line);
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_side_is_shared_by_its_two_cells_and_needs_agreeing_votes() {
        let mut map = CellMap::new(2);
        map.vote((0, 0), Dir::East, true);
        assert_eq!(map.passage((1, 0), Dir::West), Passage::Unknown);
        map.vote((1, 0), Dir::West, true);
        assert_eq!(map.passage((0, 0), Dir::East), Passage::Wall);
        // One dissenting vote in four keeps it; two in four make it unknown again.
        map.vote((0, 0), Dir::East, true);
        map.vote((0, 0), Dir::East, false);
        assert_eq!(map.passage((0, 0), Dir::East), Passage::Wall);
        map.vote((0, 0), Dir::East, false);
        assert_eq!(map.passage((0, 0), Dir::East), Passage::Unknown);
    }

    #[test]
    fn the_map_file_is_centred_on_the_start_cell() {
        let mut map = CellMap::new(1);
        for dir in [Dir::North, Dir::West, Dir::South] {
            map.vote((0, 0), dir, true);
        }
        map.vote((0, 0), Dir::East, false);
        for dir in [Dir::North, Dir::East, Dir::South] {
            map.vote((1, 0), dir, true);
        }
        map.set_target(1, (1, 0));
        let text = map.map_text('0', true);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), MAP_LINES);
        assert!(lines.iter().all(|l| l.chars().count() == MAP_COLUMNS));
        assert_eq!(&lines[12][26..31], " - - ");
        assert_eq!(&lines[13][25..32], " |0X1| ");
        assert_eq!(&lines[14][26..31], " - - ");
        assert_eq!(
            map.map_text('I', false).lines().nth(13).map(|l| &l[26..31]),
            Some("|IXX|")
        );
    }

    #[test]
    fn nearest_direction_and_offset() {
        let (dir, off) = Dir::nearest(3.0);
        assert_eq!(dir, Dir::West);
        assert!((off - (3.0 - std::f64::consts::PI)).abs() < 1e-12);
        assert_eq!(Dir::nearest(-1.6).0, Dir::South);
        assert_eq!(Dir::East.turned(-1), Dir::South);
        assert_eq!(cell_at(-2.9, 3.1), (-1, 2));
    }
}
