//! An SVG picture of a run: the lab (walls shaded by height, line walls dashed, beacons, targets,
//! the numbered start grid with each start's heading) and every robot's true trajectory in its own
//! colour, one `<path>` per robot, with its collisions marked by red rings and its arrival cycle
//! labelled where it first had its disc fully inside a target.
//!
//! The lab's y axis points up and SVG's down, so y is flipped; one lab unit is [`SCALE`] pixels.

use std::fmt::Write as _;

use crate::protocol::{Grid, Lab};
use crate::sim::TrajectoryPoint;

/// Pixels per lab unit.
pub const SCALE: f64 = 40.0;
/// Space around the lab, in pixels (room for the legend under it).
const MARGIN: f64 = 20.0;
/// Height of one legend line, in pixels.
const LEGEND_LINE: f64 = 16.0;

/// Distinct colours, cycled when there are more robots.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#e377c2", "#8c564b",
];

/// One robot of the picture.
#[derive(Debug, Clone)]
pub struct RobotTrack {
    /// Shown in the legend, e.g. "pos 2".
    pub label: String,
    pub points: Vec<TrajectoryPoint>,
    /// The cycle it reached a target, labelled at the point of arrival.
    pub arrival_cycle: Option<u32>,
    /// Where the robot believed it was, cycle by cycle (lab coordinates): drawn dashed beside
    /// the true path. Empty: not drawn.
    pub estimate: Vec<(f64, f64)>,
}

/// The colour of robot `index`.
pub fn colour(index: usize) -> &'static str {
    PALETTE[index % PALETTE.len()]
}

/// Escape text for an attribute or element body.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A finite number for SVG (NaN and infinities become 0).
fn num(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

/// The lab's size and the mapping of lab coordinates to pixels (y flipped).
struct Frame {
    width: f64,
    height: f64,
}

impl Frame {
    fn x(&self, x: f64) -> f64 {
        MARGIN + num(x) * SCALE
    }
    fn y(&self, y: f64) -> f64 {
        MARGIN + (self.height - num(y)) * SCALE
    }
}

/// Grey level of a wall: the higher, the darker (heights above 4 are as dark as 4).
fn wall_fill(height: f64) -> String {
    let h = num(height).clamp(0.0, 4.0);
    let level = (200.0 - h * 40.0).round() as u8;
    format!("rgb({level},{level},{level})")
}

/// The SVG document of a lab, its grid and the robots' tracks.
pub fn render(lab: &Lab, grid: &Grid, robots: &[RobotTrack], title: &str) -> String {
    let frame = Frame {
        width: num(lab.width).max(1.0),
        height: num(lab.height).max(1.0),
    };
    let mut s = String::new();
    write_header(&mut s, &frame, 1 + robots.len(), title);
    write_walls(&mut s, &frame, lab);
    write_targets_and_beacons(&mut s, &frame, lab);
    write_grid(&mut s, &frame, grid);
    for (index, robot) in robots.iter().enumerate() {
        write_track(&mut s, &frame, index, robot);
    }
    write_legend(&mut s, &frame, robots, title);
    s.push_str("</svg>\n");
    s
}

/// The document's opening: its size (the lab and `legend_lines` under it), title, background
/// and the lab's border.
fn write_header(s: &mut String, frame: &Frame, legend_lines: usize, title: &str) {
    let (width, height) = (frame.width, frame.height);
    let px_w = 2.0 * MARGIN + width * SCALE;
    let px_h = 2.0 * MARGIN + height * SCALE + LEGEND_LINE * legend_lines as f64;
    let _ = writeln!(
        s,
        r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{px_w:.0}" height="{px_h:.0}" viewBox="0 0 {px_w:.0} {px_h:.0}" font-family="sans-serif" font-size="12">
<title>{}</title>
<rect x="0" y="0" width="{px_w:.0}" height="{px_h:.0}" fill="white"/>
<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#fbfbf4" stroke="black" stroke-width="2"/>"##,
        escape(title),
        frame.x(0.0),
        frame.y(height),
        width * SCALE,
        height * SCALE,
    );
}

/// The walls: shaded by height, line walls (height 0) dashed.
fn write_walls(s: &mut String, frame: &Frame, lab: &Lab) {
    s.push_str("<g id=\"walls\">\n");
    for wall in &lab.walls {
        let points: Vec<String> = wall
            .corners
            .iter()
            .map(|&(x, y)| format!("{:.1},{:.1}", frame.x(x), frame.y(y)))
            .collect();
        if wall.height > 0.0 {
            let _ = writeln!(
                s,
                r##"<polygon points="{}" fill="{}" stroke="black" stroke-width="0.5"><title>height {}</title></polygon>"##,
                points.join(" "),
                wall_fill(wall.height),
                num(wall.height)
            );
        } else {
            let _ = writeln!(
                s,
                r##"<polygon points="{}" fill="none" stroke="#555" stroke-width="1" stroke-dasharray="4 3"><title>line</title></polygon>"##,
                points.join(" ")
            );
        }
    }
    s.push_str("</g>\n");
}

/// The target discs, then the beacons with their heights.
fn write_targets_and_beacons(s: &mut String, frame: &Frame, lab: &Lab) {
    s.push_str("<g id=\"targets\">\n");
    for target in &lab.targets {
        let _ = writeln!(
            s,
            r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#b8f0b0" fill-opacity="0.7" stroke="#2a8a2a" stroke-width="1.5"/>"##,
            frame.x(target.x),
            frame.y(target.y),
            num(target.radius).max(0.0) * SCALE
        );
    }
    s.push_str("</g>\n<g id=\"beacons\">\n");
    for beacon in &lab.beacons {
        let (cx, cy) = (frame.x(beacon.x), frame.y(beacon.y));
        let _ = writeln!(
            s,
            r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="5" fill="#ffb000" stroke="black"/><text x="{:.1}" y="{:.1}">beacon h={}</text>"##,
            cx + 7.0,
            cy - 7.0,
            num(beacon.height)
        );
    }
    s.push_str("</g>\n");
}

/// The numbered start positions, each with a tick for its heading.
fn write_grid(s: &mut String, frame: &Frame, grid: &Grid) {
    s.push_str("<g id=\"grid\">\n");
    for (i, p) in grid.positions.iter().enumerate() {
        let (cx, cy) = (frame.x(p.x), frame.y(p.y));
        let dir = num(p.dir_deg).to_radians();
        // Heading tick: SVG y is down, so the y component flips sign.
        let (hx, hy) = (cx + dir.cos() * 0.5 * SCALE, cy - dir.sin() * 0.5 * SCALE);
        let _ = writeln!(
            s,
            r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="{:.1}" fill="none" stroke="#666" stroke-dasharray="3 2"/><line x1="{cx:.1}" y1="{cy:.1}" x2="{hx:.1}" y2="{hy:.1}" stroke="#666" stroke-width="1.5"/><text x="{cx:.1}" y="{:.1}" text-anchor="middle" fill="#444">{}</text>"##,
            0.5 * SCALE,
            cy + 4.0,
            i + 1
        );
    }
    s.push_str("</g>\n");
}

/// Robot `index`'s group: its path, a ring where each collision began, its arrival label.
fn write_track(s: &mut String, frame: &Frame, index: usize, robot: &RobotTrack) {
    let colour = colour(index);
    let mut d = String::new();
    for (k, p) in robot.points.iter().enumerate() {
        let _ = write!(
            d,
            "{}{:.1} {:.1}",
            if k == 0 { "M" } else { " L" },
            frame.x(p.x),
            frame.y(p.y)
        );
    }
    if d.is_empty() {
        // An empty path is still one path per robot (and valid SVG).
        d.push_str("M0 0");
    }
    let _ = writeln!(
        s,
        r##"<g id="robot{index}"><path d="{d}" fill="none" stroke="{colour}" stroke-width="2" stroke-linejoin="round" stroke-opacity="0.85"/>"##
    );
    write_estimate(s, frame, colour, &robot.estimate);
    // A collision lasting several cycles is marked once, where it began.
    let mut colliding = false;
    for p in &robot.points {
        if p.collision && !colliding {
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="4" fill="none" stroke="red" stroke-width="1.5"><title>collision at {}</title></circle>"##,
                frame.x(p.x),
                frame.y(p.y),
                p.time
            );
        }
        colliding = p.collision;
    }
    if let Some(cycle) = robot.arrival_cycle
        && let Some(p) = robot.points.iter().find(|p| p.time == cycle)
    {
        let (cx, cy) = (frame.x(p.x), frame.y(p.y));
        let _ = writeln!(
            s,
            r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="4" fill="{colour}" stroke="black"/><text x="{:.1}" y="{:.1}" fill="{colour}" font-weight="bold">t={cycle}</text>"##,
            cx + 6.0,
            cy + 14.0 + 12.0 * index as f64
        );
    }
    s.push_str("</g>\n");
}

/// The estimated path, dashed and thinner in the robot's colour.
fn write_estimate(s: &mut String, frame: &Frame, colour: &str, estimate: &[(f64, f64)]) {
    if estimate.is_empty() {
        return;
    }
    let mut d = String::new();
    for (k, &(x, y)) in estimate.iter().enumerate() {
        let _ = write!(
            d,
            "{}{:.1} {:.1}",
            if k == 0 { "M" } else { " L" },
            frame.x(x),
            frame.y(y)
        );
    }
    let _ = writeln!(
        s,
        r##"<path class="estimate" d="{d}" fill="none" stroke="{colour}" stroke-width="1" stroke-dasharray="3 2" stroke-opacity="0.9"><title>estimated path</title></path>"##
    );
}

/// Under the lab: the title and size, then one line per robot with its colour, arrival and
/// collisions.
fn write_legend(s: &mut String, frame: &Frame, robots: &[RobotTrack], title: &str) {
    let legend_y = MARGIN + frame.height * SCALE + LEGEND_LINE;
    let _ = writeln!(
        s,
        r##"<text x="{MARGIN}" y="{:.1}">{} ({}x{})</text>"##,
        legend_y - 2.0,
        escape(title),
        frame.width,
        frame.height
    );
    for (index, robot) in robots.iter().enumerate() {
        let y = legend_y + LEGEND_LINE * (index as f64 + 1.0) - 2.0;
        let arrival = match robot.arrival_cycle {
            Some(c) => format!("reached at {c}"),
            None => "did not reach".to_string(),
        };
        let collisions = robot
            .points
            .windows(2)
            .filter(|w| w[1].collision && !w[0].collision)
            .count()
            + usize::from(robot.points.first().is_some_and(|p| p.collision));
        let estimate = if robot.estimate.is_empty() {
            ""
        } else {
            " (dashed: its estimate)"
        };
        let _ = writeln!(
            s,
            r##"<rect x="{MARGIN}" y="{:.1}" width="18" height="4" fill="{}"/><text x="{:.1}" y="{y:.1}">{}: {arrival}, {collisions} collision(s){estimate}</text>"##,
            y - 6.0,
            colour(index),
            MARGIN + 24.0,
            escape(&robot.label)
        );
    }
}
