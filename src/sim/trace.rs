//! Golden traces (`tests/fixtures/traces/`): reading scripts and traces, turning Measures and
//! viewer Robot messages into the trace's JSON shape, comparing records with the README's
//! tolerances, and replaying a script on the engine. Reusable by a replay over UDP.

use super::engine::{RegistrationOutcome, Simulator};
use crate::protocol::{
    Actions, BeaconReading, IrPlacement, Measures, Registration, RobotRegistration, RobotState,
    ViewCommand, ViewRobot,
};
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

/// One scripted segment: the answer to Measures with `from ≤ Time ≤ to`.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub from: u32,
    pub to: u32,
    pub left: f64,
    pub right: f64,
    /// (attribute, on) pairs, e.g. ("VisitingLed", true).
    pub leds: Vec<(String, bool)>,
    pub say: Option<String>,
}

/// One scripted robot.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptRobot {
    pub id: u32,
    pub name: String,
    /// Per sensor 0..3: `None` keeps the default angle.
    pub ir: [Option<f64>; 4],
    pub segments: Vec<Segment>,
}

/// An open-loop script (traces README, "Script schema").
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    pub robots: Vec<ScriptRobot>,
}

/// Errors reading a script or trace.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("bad JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("bad script or trace: {0}")]
    Shape(String),
}

fn shape(what: &str) -> TraceError {
    TraceError::Shape(what.to_string())
}

fn as_u32(v: &Value, what: &str) -> Result<u32, TraceError> {
    v.as_u64()
        .and_then(|n| u32::try_from(n).ok())
        .ok_or_else(|| shape(what))
}

impl Script {
    pub fn from_value(v: &Value) -> Result<Script, TraceError> {
        let robots = v
            .get("robots")
            .and_then(Value::as_array)
            .ok_or_else(|| shape("robots"))?;
        let mut out = Vec::new();
        for r in robots {
            let id = as_u32(r.get("id").unwrap_or(&Value::Null), "robot id")?;
            let name = r
                .get("name")
                .and_then(Value::as_str)
                .map(str::to_string)
                .unwrap_or_else(|| format!("R{id}"));
            let mut ir = [None; 4];
            if let Some(angles) = r.get("ir").and_then(Value::as_array) {
                for (slot, a) in ir.iter_mut().zip(angles) {
                    *slot = a.as_f64();
                }
            }
            let mut segments = Vec::new();
            for s in r
                .get("segments")
                .and_then(Value::as_array)
                .ok_or_else(|| shape("segments"))?
            {
                let num = |k: &str| s.get(k).and_then(Value::as_f64).ok_or_else(|| shape(k));
                let mut leds = Vec::new();
                if let Some(map) = s.get("leds").and_then(Value::as_object) {
                    for (k, v) in map {
                        leds.push((k.clone(), v.as_str() == Some("On")));
                    }
                }
                segments.push(Segment {
                    from: as_u32(s.get("from").unwrap_or(&Value::Null), "from")?,
                    to: as_u32(s.get("to").unwrap_or(&Value::Null), "to")?,
                    left: num("left")?,
                    right: num("right")?,
                    leds,
                    say: s.get("say").and_then(Value::as_str).map(str::to_string),
                });
            }
            out.push(ScriptRobot {
                id,
                name,
                ir,
                segments,
            });
        }
        Ok(Script { robots: out })
    }

    pub fn from_json(text: &str) -> Result<Script, TraceError> {
        Script::from_value(&serde_json::from_str(text)?)
    }
}

impl ScriptRobot {
    pub fn registration(&self) -> Registration {
        Registration::Robot(RobotRegistration {
            name: self.name.clone(),
            id: self.id,
            ir_sensors: self
                .ir
                .iter()
                .enumerate()
                .filter_map(|(i, a)| {
                    a.map(|angle_deg| IrPlacement {
                        id: i as u8,
                        angle_deg,
                    })
                })
                .collect(),
        })
    }

    /// The scripted answer to Measures with this Time.
    pub fn actions_for(&self, time: u32) -> Actions {
        let Some(seg) = self
            .segments
            .iter()
            .find(|s| s.from <= time && time <= s.to)
        else {
            return Actions {
                left_motor: Some(0.0),
                right_motor: Some(0.0),
                ..Actions::default()
            };
        };
        let mut a = Actions {
            left_motor: Some(seg.left),
            right_motor: Some(seg.right),
            say: seg.say.clone(),
            ..Actions::default()
        };
        for (name, on) in &seg.leds {
            match name.as_str() {
                "EndLed" => a.end_led = Some(*on),
                "ReturningLed" => a.returning_led = Some(*on),
                "VisitingLed" => a.visiting_led = Some(*on),
                _ => {}
            }
        }
        a
    }
}

/// A trace file: header and robot records keyed by (Time, Id).
#[derive(Debug, Clone)]
pub struct Trace {
    pub header: Value,
    pub records: BTreeMap<(u32, u32), Value>,
}

impl Trace {
    pub fn from_jsonl(text: &str) -> Result<Trace, TraceError> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Value = serde_json::from_str(lines.next().ok_or_else(|| shape("empty"))?)?;
        let mut records = BTreeMap::new();
        for line in lines {
            let v: Value = serde_json::from_str(line)?;
            let t = as_u32(v.get("Time").unwrap_or(&Value::Null), "Time")?;
            let id = as_u32(v.get("Id").unwrap_or(&Value::Null), "Id")?;
            records.insert((t, id), v);
        }
        Ok(Trace { header, records })
    }
}

fn on_off(b: bool) -> &'static str {
    if b { "On" } else { "Off" }
}

/// A Measures in the trace's JSON shape.
pub fn measures_to_json(m: &Measures) -> Value {
    let mut o = Map::new();
    o.insert("Time".into(), json!(m.time));
    if let Some(c) = m.collision {
        o.insert("Collision".into(), json!(if c { "Yes" } else { "No" }));
    }
    if let Some(c) = m.compass {
        o.insert("Compass".into(), json!(c));
    }
    if let Some(g) = m.ground {
        o.insert("Ground".into(), json!(g));
    }
    if let Some(g) = m.gps {
        o.insert("GPS".into(), json!({"X": g.x, "Y": g.y}));
    }
    if let Some(line) = m.line_sensor {
        let s: String = line.iter().map(|&b| if b { '1' } else { '0' }).collect();
        o.insert("LineSensor".into(), json!(s));
    }
    if let Some(s) = &m.score {
        o.insert(
            "Score".into(),
            json!({"Score": s.score, "ArrivalTime": s.arrival_time,
                "ReturningTime": s.returning_time, "Collisions": s.collisions,
                "Collision": if s.collision { "True" } else { "False" },
                "VisitedMask": s.visited_mask}),
        );
    }
    if m.ir.iter().any(Option::is_some) {
        o.insert("IR".into(), json!(m.ir.to_vec()));
    }
    if !m.beacons.is_empty() {
        let b: Vec<Value> = m
            .beacons
            .iter()
            .map(|b| match b.reading {
                BeaconReading::Visible(d) => json!(d),
                BeaconReading::NotVisible => json!("NotVisible"),
            })
            .collect();
        o.insert("Beacon".into(), Value::Array(b));
    }
    let msgs: Vec<Value> = m
        .messages
        .iter()
        .map(|h| json!({"From": h.from, "Text": h.text}))
        .collect();
    o.insert("Messages".into(), Value::Array(msgs));
    if let Some(l) = m.leds {
        o.insert(
            "Leds".into(),
            json!({"EndLed": on_off(l.end), "ReturningLed": on_off(l.returning),
                "VisitingLed": on_off(l.visiting)}),
        );
    }
    if let Some(b) = m.buttons {
        o.insert(
            "Buttons".into(),
            json!({"Start": on_off(b.start), "Stop": on_off(b.stop)}),
        );
    }
    Value::Object(o)
}

pub fn state_name(s: RobotState) -> &'static str {
    match s {
        RobotState::Stopped => "Stopped",
        RobotState::Running => "Running",
        RobotState::Waiting => "Waiting",
        RobotState::Returning => "Returning",
        RobotState::Finished => "Finished",
        RobotState::Removed => "Removed",
    }
}

/// A viewer Robot message in the trace's JSON shape.
pub fn view_to_json(v: &ViewRobot) -> Value {
    json!({"Name": v.name, "Id": v.id, "Time": v.time, "Score": v.score.score,
        "ArrivalTime": v.score.arrival_time, "ReturningTime": v.score.returning_time,
        "Collisions": v.score.collisions,
        "Collision": if v.score.collision { "True" } else { "False" },
        "VisitedMask": v.score.visited_mask, "State": state_name(v.state),
        "X": v.x, "Y": v.y, "Dir": v.dir_deg})
}

/// First GPS readings of one robot: (expected, actual).
pub type GpsPair = ((f64, f64), (f64, f64));

/// Tolerances of the traces README.
pub const POSITION_TOLERANCE: f64 = 0.002;
pub const HEADING_TOLERANCE_DEG: f64 = 0.2;
pub const IR_TOLERANCE: f64 = 0.1;

fn num(v: Option<&Value>) -> Option<f64> {
    v.and_then(Value::as_f64)
}

fn deg_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Everything that differs between an expected (reference) and an actual record. `first_gps`
/// are the two records' first GPS readings of that robot (for the displacement comparison).
pub fn compare_records(
    expected: &Value,
    actual: &Value,
    first_gps: Option<GpsPair>,
) -> Vec<String> {
    let mut diffs = Vec::new();
    let (Some(em), Some(am)) = (expected.get("Measures"), actual.get("Measures")) else {
        return vec!["Measures missing".into()];
    };
    let (Some(eo), Some(ao)) = (em.as_object(), am.as_object()) else {
        return vec!["Measures not an object".into()];
    };
    let ev = expected.get("View");
    let av = actual.get("View");
    let true_heading = ev.and_then(|v| num(v.get("Dir")));
    compare_field_names(eo, ao, &mut diffs);
    compare_exact_fields(eo, ao, &mut diffs);
    compare_compass(eo, ao, true_heading, &mut diffs);
    compare_arrays("IR", eo, ao, &mut diffs, |x, y| {
        (x - y).abs() <= IR_TOLERANCE + 1e-9
    });
    compare_arrays("Beacon", eo, ao, &mut diffs, |x, y| deg_diff(x, y) <= 1.0);
    compare_gps(eo, ao, first_gps, &mut diffs);
    compare_views(ev, av, &mut diffs);
    diffs
}

/// The two Measures carry the same fields.
fn compare_field_names(eo: &Map<String, Value>, ao: &Map<String, Value>, diffs: &mut Vec<String>) {
    let mut eks: Vec<&String> = eo.keys().collect();
    let mut aks: Vec<&String> = ao.keys().collect();
    eks.sort();
    aks.sort();
    if eks != aks {
        diffs.push(format!("Measures fields: expected {eks:?}, got {aks:?}"));
    }
}

/// Fields that must be equal (numbers compared as numbers).
fn compare_exact_fields(eo: &Map<String, Value>, ao: &Map<String, Value>, diffs: &mut Vec<String>) {
    for key in [
        "Time",
        "Collision",
        "Ground",
        "LineSensor",
        "Score",
        "Messages",
        "Leds",
        "Buttons",
    ] {
        let (e, a) = (eo.get(key), ao.get(key));
        let equal = match (e, a) {
            (Some(e), Some(a)) => match (e.as_f64(), a.as_f64()) {
                (Some(x), Some(y)) => x == y,
                _ => e == a,
            },
            (None, None) => true,
            _ => false,
        };
        if !equal {
            diffs.push(format!("{key}: expected {e:?}, got {a:?}"));
        }
    }
}

/// The compass must be equal, or one degree off where the true heading sits on a rounding tie.
fn compare_compass(
    eo: &Map<String, Value>,
    ao: &Map<String, Value>,
    true_heading: Option<f64>,
    diffs: &mut Vec<String>,
) {
    match (num(eo.get("Compass")), num(ao.get("Compass"))) {
        (Some(e), Some(a)) => {
            let d = deg_diff(e, a);
            let tie = d <= 1.0
                && true_heading.is_some_and(|h| deg_diff(a, h) <= 0.5 + HEADING_TOLERANCE_DEG);
            if d != 0.0 && !tie {
                diffs.push(format!(
                    "Compass: expected {e}, got {a} (true heading {true_heading:?})"
                ));
            }
        }
        (None, None) => {}
        (e, a) => diffs.push(format!("Compass: expected {e:?}, got {a:?}")),
    }
}

/// An array field present in both: same length, numbers `close`, anything else equal.
fn compare_arrays(
    key: &str,
    eo: &Map<String, Value>,
    ao: &Map<String, Value>,
    diffs: &mut Vec<String>,
    close: impl Fn(f64, f64) -> bool,
) {
    let (Some(e), Some(a)) = (eo.get(key), ao.get(key)) else {
        return;
    };
    let (ea, aa) = (e.as_array(), a.as_array());
    let same_len = ea.map(Vec::len) == aa.map(Vec::len);
    let ok = same_len
        && ea
            .into_iter()
            .flatten()
            .zip(aa.into_iter().flatten())
            .all(|(x, y)| match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) => close(x, y),
                _ => x == y,
            });
    if !ok {
        diffs.push(format!("{key}: expected {e}, got {a}"));
    }
}

/// GPS readings are compared as displacements from each run's first reading (the offsets
/// differ), within one rounding step and the position tolerance at both ends.
fn compare_gps(
    eo: &Map<String, Value>,
    ao: &Map<String, Value>,
    first_gps: Option<GpsPair>,
    diffs: &mut Vec<String>,
) {
    let (Some(e), Some(a), Some(((e0x, e0y), (a0x, a0y)))) =
        (eo.get("GPS"), ao.get("GPS"), first_gps)
    else {
        return;
    };
    let get = |v: &Value, k: &str| num(v.get(k)).unwrap_or(f64::NAN);
    let dex = get(e, "X") - e0x;
    let dey = get(e, "Y") - e0y;
    let dax = get(a, "X") - a0x;
    let day = get(a, "Y") - a0y;
    let tol = 0.1 + 2.0 * POSITION_TOLERANCE + 1e-9;
    if !((dex - dax).abs() <= tol && (dey - day).abs() <= tol) {
        diffs.push(format!(
            "GPS displacement: expected ({dex:.3},{dey:.3}), got ({dax:.3},{day:.3})"
        ));
    }
}

/// The viewer records: identity, score and state equal, the pose within the tolerances.
fn compare_views(ev: Option<&Value>, av: Option<&Value>, diffs: &mut Vec<String>) {
    let (e, a) = match (ev, av) {
        (Some(e), Some(a)) => (e, a),
        (None, None) => return,
        _ => {
            diffs.push("View present in one record only".into());
            return;
        }
    };
    for key in [
        "Name",
        "Id",
        "Time",
        "Score",
        "ArrivalTime",
        "ReturningTime",
        "Collisions",
        "Collision",
        "VisitedMask",
        "State",
    ] {
        let (x, y) = (e.get(key), a.get(key));
        let equal = match (x.and_then(Value::as_f64), y.and_then(Value::as_f64)) {
            (Some(p), Some(q)) => p == q,
            _ => x == y,
        };
        if !equal {
            diffs.push(format!("View.{key}: expected {x:?}, got {y:?}"));
        }
    }
    let get = |v: &Value, k: &str| num(v.get(k)).unwrap_or(f64::NAN);
    let dx = get(e, "X") - get(a, "X");
    let dy = get(e, "Y") - get(a, "Y");
    let position_ok = dx.hypot(dy) <= POSITION_TOLERANCE;
    if !position_ok {
        diffs.push(format!(
            "View position: expected ({}, {}), got ({}, {})",
            get(e, "X"),
            get(e, "Y"),
            get(a, "X"),
            get(a, "Y")
        ));
    }
    let heading_ok = deg_diff(get(e, "Dir"), get(a, "Dir")) <= HEADING_TOLERANCE_DEG;
    if !heading_ok {
        diffs.push(format!(
            "View Dir: expected {}, got {}",
            get(e, "Dir"),
            get(a, "Dir")
        ));
    }
}

/// The first difference between two traces: (Time, Id) and everything that differs there.
pub fn first_mismatch(
    expected: &BTreeMap<(u32, u32), Value>,
    actual: &BTreeMap<(u32, u32), Value>,
) -> Option<((u32, u32), Vec<String>)> {
    let gps_of = |v: &Value| {
        let g = v.get("Measures")?.get("GPS")?;
        Some((num(g.get("X"))?, num(g.get("Y"))?))
    };
    let mut first_gps: BTreeMap<u32, GpsPair> = BTreeMap::new();
    let keys: std::collections::BTreeSet<(u32, u32)> =
        expected.keys().chain(actual.keys()).copied().collect();
    for key in keys {
        let (Some(e), Some(a)) = (expected.get(&key), actual.get(&key)) else {
            let which = if expected.contains_key(&key) {
                "missing in actual"
            } else {
                "extra in actual"
            };
            return Some((key, vec![which.to_string()]));
        };
        if let (Some(ge), Some(ga)) = (gps_of(e), gps_of(a)) {
            first_gps.entry(key.1).or_insert((ge, ga));
        }
        let diffs = compare_records(e, a, first_gps.get(&key.1).copied());
        if !diffs.is_empty() {
            return Some((key, diffs));
        }
    }
    None
}

/// Drive `sim` as the trace recorder drove the reference: register the script's robots in order
/// and a viewer in the first step, send Start in the second, then answer every Measures with the
/// scripted Actions until Time reaches `sim_time`. Returns the records keyed by (Time, Id).
pub fn replay_on_engine(
    sim: &mut Simulator,
    script: &Script,
    sim_time: u32,
) -> Result<BTreeMap<(u32, u32), Value>, TraceError> {
    const VIEWER: u64 = u64::MAX;
    for (k, robot) in script.robots.iter().enumerate() {
        sim.queue_registration(k as u64, robot.registration());
    }
    sim.queue_registration(VIEWER, Registration::View);
    let mut records = BTreeMap::new();
    let mut ids = Vec::new();
    let mut started = false;
    let max_steps = u64::from(sim_time) + 10;
    for step in 0..max_steps {
        if step == 1 {
            sim.queue_view_command(VIEWER, ViewCommand::Start);
            started = true;
        }
        let out = sim.step();
        for (_, outcome) in &out.replies {
            match outcome {
                RegistrationOutcome::Accepted { robot_id, .. } => ids.push(*robot_id),
                RegistrationOutcome::Refused { name } => {
                    return Err(TraceError::Shape(format!("robot {name} refused")));
                }
                RegistrationOutcome::AcceptedView { .. } => {}
            }
        }
        let mut answers = Vec::new();
        for (id, m) in &out.measures {
            let Some(view) = out.view_robots.iter().find(|v| v.id == *id) else {
                continue;
            };
            let key = (m.time, *id);
            if started && (m.time == 0 || !records.contains_key(&key)) {
                let record = json!({"Time": m.time, "Id": id,
                    "Measures": measures_to_json(m), "View": view_to_json(view)});
                records.insert(key, record);
            }
            if let Some(robot) = script.robots.iter().find(|r| r.id == *id) {
                answers.push((*id, robot.actions_for(m.time)));
            }
        }
        let done = sim.time() >= sim_time;
        for (id, a) in answers {
            sim.queue_actions(id, a);
        }
        if done {
            break;
        }
    }
    Ok(records)
}
