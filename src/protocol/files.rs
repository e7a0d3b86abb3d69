//! Lab, Grid and Parameters XML files (spec §8.1–§8.5), and the LabReq/GridReq answers built
//! from them. Row patterns are expanded into wall polygons; polygons are stored counter-clockwise.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use super::error::DecodeError;
use super::number::{write_g, write_shortest, write_u64};
use super::types::{Beacon, Grid, GridPosition, Lab, Parameters, Target, Wall};
use super::xml::{self, Element, FILE_LIMITS, Node};

/// Lab defaults of spec §8.1.
const DEFAULT_LAB_NAME: &str = "NO NAMED LAB";
const DEFAULT_LAB_SIZE: f64 = 16.0;
const DEFAULT_WALL_HEIGHT: f64 = 4.0;
const DEFAULT_TARGET_RADIUS: f64 = 2.0;
/// Row pattern geometry (spec §8.2).
const ROW_WALL_HALF_WIDTH: f64 = 0.1;
const ROW_CELL: f64 = 2.0;
/// Column at which a `-` closes a horizontal run even without a following space.
const ROW_LAST_COLUMN: usize = 39;

/// An error of a file reader, with where it happened. The message already says what went wrong,
/// so the cause is a field, not an error `source` (a report of the chain would repeat it).
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}:{line}:{column}: {error}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        error: DecodeError,
    },
}

/// A decode error and the byte offset of the element it concerns, when known.
type Located = (DecodeError, Option<usize>);

fn at(offset: usize) -> impl Fn(DecodeError) -> Located {
    move |e| (e, Some(offset))
}

/// 1-based (line, column) of `byte_offset` in `text`; the column counts characters.
pub fn line_col(text: &str, byte_offset: usize) -> (usize, usize) {
    let mut end = byte_offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = text.get(..end).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

fn bad_value(element: &str, attribute: &str, value: &str) -> DecodeError {
    DecodeError::BadValue {
        element: element.to_string(),
        attribute: attribute.to_string(),
        value: value.to_string(),
    }
}

fn number(element: &str, attribute: &str, value: &str) -> Result<f64, DecodeError> {
    xml::parse_f64(value).ok_or_else(|| bad_value(element, attribute, value))
}

fn unsigned(element: &str, attribute: &str, value: &str) -> Result<u32, DecodeError> {
    xml::parse_i64(value)
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| bad_value(element, attribute, value))
}

fn signed(element: &str, attribute: &str, value: &str) -> Result<i64, DecodeError> {
    xml::parse_i64(value).ok_or_else(|| bad_value(element, attribute, value))
}

// ---------------------------------------------------------------------------------------------
// Lab

/// Normalise an angle into (−π, π].
fn wrap_angle(mut a: f64) -> f64 {
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Sum of the turning angles of a closed polygon: ±2π for a simple polygon.
fn total_turning(corners: &[(f64, f64)]) -> f64 {
    let n = corners.len();
    let heading = |i: usize| {
        let (x0, y0) = corners[i % n];
        let (x1, y1) = corners[(i + 1) % n];
        (y1 - y0).atan2(x1 - x0)
    };
    (0..n)
        .map(|i| wrap_angle(heading(i + 1) - heading(i)))
        .sum()
}

/// Re-order `corners` counter-clockwise, or `None` when the turning angles do not sum to ±2π
/// (fewer than 3 corners, self-intersecting, degenerate).
pub fn counter_clockwise(mut corners: Vec<(f64, f64)>) -> Option<Vec<(f64, f64)>> {
    const TOLERANCE: f64 = 1e-6;
    if corners.len() < 3 {
        return None;
    }
    let turning = total_turning(&corners);
    if (turning - 2.0 * PI).abs() < TOLERANCE {
        Some(corners)
    } else if (turning + 2.0 * PI).abs() < TOLERANCE {
        corners.reverse();
        Some(corners)
    } else {
        None
    }
}

fn push_wall(walls: &mut Vec<Wall>, height: f64, corners: Vec<(f64, f64)>, offset: usize) {
    match counter_clockwise(corners) {
        Some(corners) => walls.push(Wall { height, corners }),
        None => tracing::warn!(
            byte_offset = offset,
            "dropping a wall whose corners do not form a simple polygon"
        ),
    }
}

fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<(f64, f64)> {
    vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
}

/// A bar `2·ROW_WALL_HALF_WIDTH` thick around the segment a → b, counter-clockwise.
fn bar(a: (f64, f64), b: (f64, f64)) -> Vec<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let length = dx.hypot(dy);
    let (nx, ny) = (
        -dy / length * ROW_WALL_HALF_WIDTH,
        dx / length * ROW_WALL_HALF_WIDTH,
    );
    vec![
        (a.0 - nx, a.1 - ny),
        (b.0 - nx, b.1 - ny),
        (b.0 + nx, b.1 + ny),
        (a.0 + nx, a.1 + ny),
    ]
}

/// Expand one `<Row Pos Height Pattern/>` into wall polygons, in the order the reference adds
/// them (spec §8.2).
pub fn expand_row(pos: i64, height: f64, pattern: &str) -> Vec<Wall> {
    let row = pos as f64;
    let mut walls = Vec::new();
    let mut open_run: Option<usize> = None;
    let wall = |corners| Wall { height, corners };
    for (column, ch) in pattern.chars().enumerate() {
        let col = column as f64;
        match ch {
            '|' => {
                let x = ROW_CELL * (col + 1.0) / 3.0;
                walls.push(wall(rectangle(
                    x - ROW_WALL_HALF_WIDTH,
                    row,
                    x + ROW_WALL_HALF_WIDTH,
                    row + ROW_CELL,
                )));
            }
            '/' => {
                let x = ROW_CELL * col / 3.0;
                walls.push(wall(bar((x, row), (x + ROW_CELL, row + ROW_CELL))));
            }
            '\\' => {
                let x = ROW_CELL * col / 3.0;
                walls.push(wall(bar((x, row + ROW_CELL), (x + ROW_CELL, row))));
            }
            _ if column % 3 == 0 => {
                if ch == '-' && open_run.is_none() {
                    open_run = Some(column);
                }
                let end = match (ch, open_run) {
                    ('-', Some(_)) if column == ROW_LAST_COLUMN => Some(column),
                    (' ', Some(_)) => Some(column.saturating_sub(3)),
                    _ => None,
                };
                if let (Some(end), Some(start)) = (end, open_run) {
                    open_run = None;
                    let y = row + 1.0;
                    let run_height = if pos.rem_euclid(2) == 1 { height } else { 0.0 };
                    walls.push(Wall {
                        height: run_height,
                        corners: rectangle(
                            ROW_CELL * start as f64 / 3.0,
                            y - ROW_WALL_HALF_WIDTH,
                            ROW_CELL * (end as f64 / 3.0 + 1.0),
                            y + ROW_WALL_HALF_WIDTH,
                        ),
                    });
                }
            }
            _ => {}
        }
    }
    walls
}

/// The wall being read: height, corners so far, and the byte offset of its `<Wall>`.
type OpenWall = (f64, Vec<(f64, f64)>, usize);

#[derive(Clone, Copy, PartialEq)]
enum LabElement {
    Lab,
    Wall,
    Other,
}

fn decode_lab_located(text: &str) -> Result<Lab, Located> {
    let mut lab = Lab {
        name: DEFAULT_LAB_NAME.to_string(),
        width: DEFAULT_LAB_SIZE,
        height: DEFAULT_LAB_SIZE,
        beacons: Vec::new(),
        targets: Vec::new(),
        walls: Vec::new(),
    };
    let mut stack: Vec<LabElement> = Vec::new();
    let mut wall: Option<OpenWall> = None;
    let mut failure: Option<Located> = None;
    let walk = xml::walk(text, FILE_LIMITS, |node, depth, offset| {
        let result = lab_node(&mut lab, &mut stack, &mut wall, node, depth, offset);
        result.map_err(|e| {
            failure = Some(e.clone());
            e.0
        })
    });
    if let Some(located) = failure {
        return Err(located);
    }
    walk.map_err(|e| {
        let offset = e.offset();
        (e, offset)
    })?;
    Ok(lab)
}

/// One node of a Lab file: the root's attributes, a beacon, target, wall (with its corners,
/// closed into a polygon at its end) or row pattern; other elements are ignored.
fn lab_node(
    lab: &mut Lab,
    stack: &mut Vec<LabElement>,
    wall: &mut Option<OpenWall>,
    node: Node<'_>,
    depth: usize,
    offset: usize,
) -> Result<(), Located> {
    let start = match node {
        Node::Text(_) => return Ok(()),
        Node::Close => {
            if stack.pop() == Some(LabElement::Wall)
                && let Some((height, corners, wall_offset)) = wall.take()
            {
                push_wall(&mut lab.walls, height, corners, wall_offset);
            }
            return Ok(());
        }
        Node::Open(start) => start,
    };
    let name = xml::name(start);
    if depth == 0 {
        if name != "Lab" {
            return Err((DecodeError::UnexpectedRoot(name.to_string()), Some(offset)));
        }
        lab_attributes(lab, start, offset).map_err(at(offset))?;
        stack.push(LabElement::Lab);
        return Ok(());
    }
    let mut kind = LabElement::Other;
    match name {
        "Beacon" => lab.beacons.push(beacon(start, offset).map_err(at(offset))?),
        "Target" => lab.targets.push(target(start, offset).map_err(at(offset))?),
        "Wall" if wall.is_none() => {
            let mut height = DEFAULT_WALL_HEIGHT;
            xml::for_each_attr(start, offset, |key, value| {
                if key == "Height" {
                    height = number(name, key, value)?;
                }
                Ok(())
            })
            .map_err(at(offset))?;
            *wall = Some((height, Vec::new(), offset));
            kind = LabElement::Wall;
        }
        "Corner" => {
            if let Some((_, corners, _)) = wall.as_mut() {
                corners.push(corner(start, offset).map_err(at(offset))?);
            }
        }
        "Row" => {
            for row_wall in row(start, offset).map_err(at(offset))? {
                push_wall(&mut lab.walls, row_wall.height, row_wall.corners, offset);
            }
        }
        _ => {}
    }
    stack.push(kind);
    Ok(())
}

/// The `<Lab Name Width Height>` attributes.
fn lab_attributes(lab: &mut Lab, start: &Element<'_>, offset: usize) -> Result<(), DecodeError> {
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "Name" => lab.name = value.to_string(),
            "Width" => lab.width = number("Lab", key, value)?,
            "Height" => lab.height = number("Lab", key, value)?,
            _ => {}
        }
        Ok(())
    })
}

/// A `<Beacon X Y Height>` (each 0 when absent).
fn beacon(start: &Element<'_>, offset: usize) -> Result<Beacon, DecodeError> {
    let name = xml::name(start);
    let mut beacon = Beacon {
        x: 0.0,
        y: 0.0,
        height: 0.0,
    };
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "X" => beacon.x = number(name, key, value)?,
            "Y" => beacon.y = number(name, key, value)?,
            "Height" => beacon.height = number(name, key, value)?,
            _ => {}
        }
        Ok(())
    })?;
    Ok(beacon)
}

/// A `<Target X Y Radius>` (the radius defaults to spec §8.1's).
fn target(start: &Element<'_>, offset: usize) -> Result<Target, DecodeError> {
    let name = xml::name(start);
    let mut target = Target {
        x: 0.0,
        y: 0.0,
        radius: DEFAULT_TARGET_RADIUS,
    };
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "X" => target.x = number(name, key, value)?,
            "Y" => target.y = number(name, key, value)?,
            "Radius" => target.radius = number(name, key, value)?,
            _ => {}
        }
        Ok(())
    })?;
    Ok(target)
}

/// A `<Corner X Y>` of the wall being read.
fn corner(start: &Element<'_>, offset: usize) -> Result<(f64, f64), DecodeError> {
    let name = xml::name(start);
    let (mut x, mut y) = (0.0, 0.0);
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "X" => x = number(name, key, value)?,
            "Y" => y = number(name, key, value)?,
            _ => {}
        }
        Ok(())
    })?;
    Ok((x, y))
}

/// The walls of a `<Row Pos Height Pattern>` ([`expand_row`]).
fn row(start: &Element<'_>, offset: usize) -> Result<Vec<Wall>, DecodeError> {
    let name = xml::name(start);
    let (mut pos, mut height, mut pattern) = (0i64, DEFAULT_WALL_HEIGHT, String::new());
    xml::for_each_attr(start, offset, |key, value| {
        match key {
            "Pos" => pos = signed(name, key, value)?,
            "Height" => height = number(name, key, value)?,
            "Pattern" => pattern = value.to_string(),
            _ => {}
        }
        Ok(())
    })?;
    Ok(expand_row(pos, height, &pattern))
}

/// Decode a Lab file or LabReq answer (spec §8.1, §8.2).
pub fn decode_lab(text: &str) -> Result<Lab, DecodeError> {
    decode_lab_located(text).map_err(|(e, _)| e)
}

// ---------------------------------------------------------------------------------------------
// Grid

fn decode_grid_located(text: &str) -> Result<Grid, Located> {
    let mut grid = Grid::default();
    let mut failure: Option<Located> = None;
    let walk = xml::walk(text, FILE_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        let name = xml::name(start);
        let result = if depth == 0 {
            if name == "Grid" {
                Ok(())
            } else {
                Err(DecodeError::UnexpectedRoot(name.to_string()))
            }
        } else if name == "Position" {
            let mut position = GridPosition {
                x: 0.0,
                y: 0.0,
                dir_deg: 0.0,
            };
            let result = xml::for_each_attr(start, offset, |key, value| {
                match key {
                    "X" => position.x = number(name, key, value)?,
                    "Y" => position.y = number(name, key, value)?,
                    "Dir" => position.dir_deg = number(name, key, value)?,
                    _ => {}
                }
                Ok(())
            });
            grid.positions.push(position);
            result
        } else {
            Ok(())
        };
        result.inspect_err(|e| failure = Some((e.clone(), Some(offset))))
    });
    if let Some(located) = failure {
        return Err(located);
    }
    walk.map_err(|e| {
        let offset = e.offset();
        (e, offset)
    })?;
    Ok(grid)
}

/// Decode a Grid file or GridReq answer (spec §8.3). Stray text is ignored.
pub fn decode_grid(text: &str) -> Result<Grid, DecodeError> {
    decode_grid_located(text).map_err(|(e, _)| e)
}

// ---------------------------------------------------------------------------------------------
// Parameters

pub(crate) fn apply_parameter(
    params: &mut Parameters,
    key: &str,
    value: &str,
) -> Result<(), DecodeError> {
    const E: &str = "Parameters";
    let on = value == "On";
    match key {
        "SimTime" => params.sim_time = unsigned(E, key, value)?,
        "CycleTime" => params.cycle_time = unsigned(E, key, value)?,
        "KeyTime" => params.key_time = unsigned(E, key, value)?,
        "CompassNoise" => params.compass_noise = number(E, key, value)?,
        "BeaconNoise" => params.beacon_noise = number(E, key, value)?,
        "ObstacleNoise" => params.obstacle_noise = number(E, key, value)?,
        "MotorsNoise" => params.motors_noise = number(E, key, value)?,
        "GPS" => params.gps = on,
        "GPSLinNoise" => params.gps_lin_noise = number(E, key, value)?,
        "GPSDirNoise" => params.gps_dir_noise = number(E, key, value)?,
        "BeaconSensor" => params.beacon_sensor = on,
        "CompassSensor" => params.compass_sensor = on,
        "ScoreSensor" => params.score_sensor = on,
        "NRequestsPerCycle" => params.n_requests_per_cycle = unsigned(E, key, value)?,
        "ObstacleRequestable" => params.obstacle_requestable = on,
        "BeaconRequestable" => params.beacon_requestable = on,
        "GroundRequestable" => params.ground_requestable = on,
        "CompassRequestable" => params.compass_requestable = on,
        "CollisionRequestable" => params.collision_requestable = on,
        "ObstacleLatency" => params.obstacle_latency = unsigned(E, key, value)?,
        "BeaconLatency" => params.beacon_latency = unsigned(E, key, value)?,
        "GroundLatency" => params.ground_latency = unsigned(E, key, value)?,
        "CompassLatency" => params.compass_latency = unsigned(E, key, value)?,
        // The reference reads collision latency only under this misspelling (spec §2.3).
        "collisionLatency" => params.collision_latency = unsigned(E, key, value)?,
        "BeaconAperture" => params.beacon_aperture = number(E, key, value)?,
        "ReturnTimePenalty" => params.return_time_penalty = number(E, key, value)?,
        "ArrivalTimePenalty" => params.arrival_time_penalty = number(E, key, value)?,
        "CollisionWallPenalty" => params.collision_wall_penalty = number(E, key, value)?,
        "CollisionRobotPenalty" => params.collision_robot_penalty = number(E, key, value)?,
        "TargetReward" => params.target_reward = number(E, key, value)?,
        "HomeReward" => params.home_reward = number(E, key, value)?,
        "LineSensorTrueProb" => params.line_sensor_true_prob = number(E, key, value)?,
        "Lab" => params.lab = Some(value.to_string()),
        "Grid" => params.grid = Some(value.to_string()),
        // ShowActions, NBeacons and anything unknown are not read.
        _ => {}
    }
    Ok(())
}

fn apply_parameters_located(text: &str, params: &mut Parameters) -> Result<(), Located> {
    // Apply to a copy so that a bad file leaves `params` untouched.
    let mut updated = params.clone();
    let mut failure: Option<Located> = None;
    let walk = xml::walk(text, FILE_LIMITS, |node, depth, offset| {
        let Node::Open(start) = node else {
            return Ok(());
        };
        if depth != 0 {
            return Ok(());
        }
        let name = xml::name(start);
        let result = if name == "Parameters" {
            xml::for_each_attr(start, offset, |key, value| {
                apply_parameter(&mut updated, key, value)
            })
        } else {
            Err(DecodeError::UnexpectedRoot(name.to_string()))
        };
        result.inspect_err(|e| failure = Some((e.clone(), Some(offset))))
    });
    if let Some(located) = failure {
        return Err(located);
    }
    walk.map_err(|e| {
        let offset = e.offset();
        (e, offset)
    })?;
    *params = updated;
    Ok(())
}

/// Apply a parameter file to `params` (spec §8.4): missing attributes keep their current values,
/// booleans are true only for exactly `On`, `ShowActions` and `NBeacons` are not read, collision
/// latency is read as `collisionLatency`. On error `params` is unchanged.
pub fn apply_parameters(text: &str, params: &mut Parameters) -> Result<(), DecodeError> {
    apply_parameters_located(text, params).map_err(|(e, _)| e)
}

// ---------------------------------------------------------------------------------------------
// Encoding

/// Append `text` with `&`, `<`, `>`, `"` and `'` escaped.
pub(crate) fn write_escaped(out: &mut Vec<u8>, text: &str) {
    for &b in text.as_bytes() {
        match b {
            b'&' => out.extend_from_slice(b"&amp;"),
            b'<' => out.extend_from_slice(b"&lt;"),
            b'>' => out.extend_from_slice(b"&gt;"),
            b'"' => out.extend_from_slice(b"&quot;"),
            b'\'' => out.extend_from_slice(b"&apos;"),
            _ => out.push(b),
        }
    }
}

fn attr_g(out: &mut Vec<u8>, name: &str, value: f64) {
    out.push(b' ');
    out.extend_from_slice(name.as_bytes());
    out.extend_from_slice(b"=\"");
    write_g(out, value);
    out.push(b'"');
}

/// Append the Lab in the layout of the reference's LabReq answer (without the NUL).
pub fn encode_lab(lab: &Lab, out: &mut Vec<u8>) {
    out.extend_from_slice(b"<Lab Name=\"");
    write_escaped(out, &lab.name);
    out.push(b'"');
    attr_g(out, "Height", lab.height);
    attr_g(out, "Width", lab.width);
    out.extend_from_slice(b">\n");
    for beacon in &lab.beacons {
        out.extend_from_slice(b"\t<Beacon");
        attr_g(out, "X", beacon.x);
        attr_g(out, "Y", beacon.y);
        attr_g(out, "Height", beacon.height);
        out.extend_from_slice(b"/>\n");
    }
    for target in &lab.targets {
        out.extend_from_slice(b"\t<Target");
        attr_g(out, "X", target.x);
        attr_g(out, "Y", target.y);
        attr_g(out, "Radius", target.radius);
        out.extend_from_slice(b"/>\n");
    }
    for wall in &lab.walls {
        out.extend_from_slice(b"\t<Wall");
        attr_g(out, "Height", wall.height);
        out.extend_from_slice(b">\n");
        for &(x, y) in &wall.corners {
            out.extend_from_slice(b"\t\t<Corner");
            attr_g(out, "X", x);
            attr_g(out, "Y", y);
            out.extend_from_slice(b"/>\n");
        }
        out.extend_from_slice(b"\t</Wall>\n");
    }
    out.extend_from_slice(b"</Lab>\n");
}

/// Append the Grid in the layout of the reference's GridReq answer (without the NUL).
pub fn encode_grid(grid: &Grid, out: &mut Vec<u8>) {
    out.extend_from_slice(b"<Grid>\n");
    for position in &grid.positions {
        out.extend_from_slice(b"\t<Position");
        attr_g(out, "X", position.x);
        attr_g(out, "Y", position.y);
        attr_g(out, "Dir", position.dir_deg);
        out.extend_from_slice(b"/>\n");
    }
    out.extend_from_slice(b"</Grid>\n");
}

/// Append a parameter file that [`apply_parameters`] reads back to the same values (every field
/// that files can set; numbers in shortest round-trip form).
pub fn encode_parameters(p: &Parameters, out: &mut Vec<u8>) {
    use super::encode::write_attribute;
    fn num(out: &mut Vec<u8>, name: &str, value: f64) {
        write_attribute(out, b"\n\t", name, |out| write_shortest(out, value));
    }
    fn int(out: &mut Vec<u8>, name: &str, value: u32) {
        write_attribute(out, b"\n\t", name, |out| write_u64(out, u64::from(value)));
    }
    fn switch(out: &mut Vec<u8>, name: &str, value: bool) {
        out.extend_from_slice(b"\n\t");
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(if value { b"=\"On\"" } else { b"=\"Off\"" });
    }
    out.extend_from_slice(b"<Parameters");
    int(out, "SimTime", p.sim_time);
    int(out, "CycleTime", p.cycle_time);
    int(out, "KeyTime", p.key_time);
    num(out, "CompassNoise", p.compass_noise);
    num(out, "BeaconNoise", p.beacon_noise);
    num(out, "ObstacleNoise", p.obstacle_noise);
    num(out, "MotorsNoise", p.motors_noise);
    switch(out, "GPS", p.gps);
    num(out, "GPSLinNoise", p.gps_lin_noise);
    num(out, "GPSDirNoise", p.gps_dir_noise);
    switch(out, "BeaconSensor", p.beacon_sensor);
    switch(out, "CompassSensor", p.compass_sensor);
    switch(out, "ScoreSensor", p.score_sensor);
    int(out, "NRequestsPerCycle", p.n_requests_per_cycle);
    switch(out, "ObstacleRequestable", p.obstacle_requestable);
    switch(out, "BeaconRequestable", p.beacon_requestable);
    switch(out, "GroundRequestable", p.ground_requestable);
    switch(out, "CompassRequestable", p.compass_requestable);
    switch(out, "CollisionRequestable", p.collision_requestable);
    int(out, "ObstacleLatency", p.obstacle_latency);
    int(out, "BeaconLatency", p.beacon_latency);
    int(out, "GroundLatency", p.ground_latency);
    int(out, "CompassLatency", p.compass_latency);
    int(out, "collisionLatency", p.collision_latency);
    num(out, "BeaconAperture", p.beacon_aperture);
    num(out, "ReturnTimePenalty", p.return_time_penalty);
    num(out, "ArrivalTimePenalty", p.arrival_time_penalty);
    num(out, "CollisionWallPenalty", p.collision_wall_penalty);
    num(out, "CollisionRobotPenalty", p.collision_robot_penalty);
    num(out, "TargetReward", p.target_reward);
    num(out, "HomeReward", p.home_reward);
    num(out, "LineSensorTrueProb", p.line_sensor_true_prob);
    for (name, path) in [("Lab", &p.lab), ("Grid", &p.grid)] {
        if let Some(path) = path {
            out.extend_from_slice(b"\n\t");
            out.extend_from_slice(name.as_bytes());
            out.extend_from_slice(b"=\"");
            write_escaped(out, path);
            out.push(b'"');
        }
    }
    out.extend_from_slice(b"/>\n");
}

// ---------------------------------------------------------------------------------------------
// Loading from disk

fn read_text(path: &Path) -> Result<String, FileError> {
    let bytes = std::fs::read(path).map_err(|error| FileError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(match String::from_utf8(bytes) {
        Ok(text) => text,
        // Old files may be Latin-1; names are the only non-ASCII text they could hold.
        Err(e) => e.into_bytes().iter().map(|&b| char::from(b)).collect(),
    })
}

fn parse_error(path: &Path, text: &str, (error, offset): Located) -> FileError {
    let (line, column) = offset.map_or((1, 1), |o| line_col(text, o));
    FileError::Parse {
        path: path.to_path_buf(),
        line,
        column,
        error,
    }
}

/// Read and decode a Lab file.
pub fn load_lab(path: &Path) -> Result<Lab, FileError> {
    let text = read_text(path)?;
    decode_lab_located(&text).map_err(|e| parse_error(path, &text, e))
}

/// Read and decode a Grid file.
pub fn load_grid(path: &Path) -> Result<Grid, FileError> {
    let text = read_text(path)?;
    decode_grid_located(&text).map_err(|e| parse_error(path, &text, e))
}

/// Read a parameter file and apply it to `params` (unchanged on error).
pub fn load_parameters(path: &Path, params: &mut Parameters) -> Result<(), FileError> {
    let text = read_text(path)?;
    apply_parameters_located(&text, params).map_err(|e| parse_error(path, &text, e))
}
