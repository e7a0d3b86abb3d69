//! The SVG of a run: well-formed XML (parsed with quick-xml), one `<path>` per robot, the lab's
//! walls, targets, beacons and grid, collisions and arrival labels; and the trajectory recorder.

use std::collections::HashMap;

use ciberrato::agent::{AgentConfig, Challenge};
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::protocol::{Beacon, Grid, GridPosition, Lab, Parameters, Target, Wall};
use ciberrato::sim::{SimConfig, TrajectoryPoint, TrajectoryRecorder};
use ciberrato::tools::episode::{Episode, first_arrival, run_episode};
use ciberrato::tools::svg::{RobotTrack, SCALE, render};
use quick_xml::Reader;
use quick_xml::events::Event;

use crate::support::fixtures::{challenges_dir, fixtures_dir};

/// Parse the whole document; count elements by name and keep every text.
struct Parsed {
    root: String,
    counts: HashMap<String, usize>,
    texts: Vec<String>,
    path_ds: Vec<String>,
}

fn parse(svg: &str) -> Parsed {
    let mut reader = Reader::from_str(svg);
    let mut parsed = Parsed {
        root: String::new(),
        counts: HashMap::new(),
        texts: Vec::new(),
        path_ds: Vec::new(),
    };
    let mut depth = 0usize;
    loop {
        let event = reader.read_event().expect("well-formed XML");
        match &event {
            Event::Start(e) | Event::Empty(e) => {
                let name = e.name().as_ref().to_string();
                if depth == 0 {
                    parsed.root = name.clone();
                }
                if name == "path" {
                    let d = e
                        .attributes()
                        .map(|a| a.expect("attribute"))
                        .find(|a| a.key.as_ref() == "d")
                        .map(|a| a.value.into_owned())
                        .expect("a path has d");
                    parsed.path_ds.push(d);
                }
                *parsed.counts.entry(name).or_default() += 1;
                if matches!(event, Event::Start(_)) {
                    depth += 1;
                }
            }
            Event::End(_) => depth -= 1,
            Event::Text(t) => {
                let text = t.xml10_content().into_owned();
                if !text.trim().is_empty() {
                    parsed.texts.push(text);
                }
            }
            Event::GeneralRef(r) => {
                // An entity inside text (&lt; ...): keep it visible to the assertions.
                parsed.texts.push(format!("&{};", r.as_ref() as &str));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(depth, 0, "every element closed");
    parsed
}

fn point(time: u32, x: f64, y: f64, collision: bool) -> TrajectoryPoint {
    TrajectoryPoint {
        time,
        x,
        y,
        collision,
    }
}

fn hand_lab() -> (Lab, Grid) {
    let lab = Lab {
        name: "A <small> & \"odd\" lab".into(),
        width: 10.0,
        height: 5.0,
        beacons: vec![Beacon {
            x: 8.0,
            y: 2.5,
            height: 2.0,
        }],
        targets: vec![Target {
            x: 8.0,
            y: 2.5,
            radius: 1.0,
        }],
        walls: vec![
            Wall {
                height: 1.0,
                corners: vec![(4.0, 1.0), (5.0, 1.0), (5.0, 4.0), (4.0, 4.0)],
            },
            Wall {
                height: 3.0,
                corners: vec![(6.0, 0.0), (6.5, 0.0), (6.5, 1.0)],
            },
            Wall {
                height: 0.0,
                corners: vec![(1.0, 4.5), (3.0, 4.5), (3.0, 4.6), (1.0, 4.6)],
            },
        ],
    };
    let grid = Grid {
        positions: vec![
            GridPosition {
                x: 1.0,
                y: 1.0,
                dir_deg: 0.0,
            },
            GridPosition {
                x: 1.0,
                y: 4.0,
                dir_deg: 90.0,
            },
        ],
    };
    (lab, grid)
}

#[test]
fn svg_is_well_formed_with_one_path_per_robot_and_every_lab_element() {
    let (lab, grid) = hand_lab();
    let robots = vec![
        RobotTrack {
            label: "pos 1".into(),
            points: vec![
                point(1, 1.0, 1.0, false),
                point(2, 2.0, 1.0, true),
                point(3, 3.0, 1.0, true),
                point(4, 3.5, 0.8, false),
                point(5, 8.0, 2.5, false),
            ],
            arrival_cycle: Some(5),
            estimate: Vec::new(),
        },
        RobotTrack {
            label: "pos 2".into(),
            points: vec![point(1, 1.0, 4.0, false), point(2, 1.0, 3.0, false)],
            arrival_cycle: None,
            estimate: Vec::new(),
        },
        RobotTrack {
            label: "pos 3 (refused)".into(),
            points: vec![],
            arrival_cycle: None,
            estimate: Vec::new(),
        },
    ];
    let svg = render(&lab, &grid, &robots, &lab.name);
    let parsed = parse(&svg);
    assert_eq!(parsed.root, "svg");
    assert_eq!(parsed.counts["path"], 3, "one path per robot");
    // Three walls (two solid, one line), one target, the grid's two starts.
    assert_eq!(parsed.counts["polygon"], 3);
    // Circles: 1 target + 1 beacon + 2 grid starts + 1 collision (the 2-cycle collision once)
    // + 1 arrival marker.
    assert_eq!(parsed.counts["circle"], 6);
    assert!(
        parsed.texts.iter().any(|t| t == "t=5"),
        "{:?}",
        parsed.texts
    );
    assert!(
        parsed.texts.iter().any(|t| t == "&lt;"),
        "the title is escaped"
    );
    // y is flipped: lab (1, 1) in a 5-high lab is pixel (20 + 40, 20 + 4 × 40).
    assert!(
        parsed.path_ds[0].starts_with(&format!("M{:.1} {:.1}", 20.0 + SCALE, 20.0 + 4.0 * SCALE)),
        "{}",
        parsed.path_ds[0]
    );
    assert_eq!(parsed.path_ds[0].matches(" L").count(), 4);
    assert_eq!(parsed.path_ds[2], "M0 0");
    assert!(svg.contains("rgb(160,160,160)"), "height 1 wall");
    assert!(svg.contains("rgb(80,80,80)"), "height 3 wall, darker");
    assert!(svg.contains("stroke-dasharray=\"4 3\""), "line wall dashed");
}

#[test]
fn svg_of_a_real_episode_has_one_path_per_robot() {
    let labs = fixtures_dir().join("labs").join("CiberRato2005");
    let lab = load_lab(&labs.join("Ciber2005_FinalLab.xml")).expect("lab");
    let grid = load_grid(&labs.join("Ciber2005_FinalGrid.xml")).expect("grid");
    let result = run_episode(&Episode {
        sim: SimConfig {
            lab: lab.clone(),
            grid: grid.clone(),
            params: Parameters {
                sim_time: 60,
                beacon_sensor: true,
                ..Parameters::default()
            },
            seed: 3,
            scoring: 0,
        },
        positions: vec![1, 2, 3],
        agent: AgentConfig::default(),
        record_trajectories: true,
        stop_when_all_reached: false,
    })
    .expect("episode");
    let tracks: Vec<RobotTrack> = result
        .robots
        .iter()
        .map(|r| RobotTrack {
            label: format!("pos {}", r.pos),
            points: r.trajectory.clone(),
            arrival_cycle: first_arrival(&lab, &r.trajectory),
            estimate: Vec::new(),
        })
        .collect();
    assert!(tracks.iter().all(|t| t.points.len() == 60));
    let parsed = parse(&render(&lab, &grid, &tracks, "2005 final"));
    assert_eq!(parsed.counts["path"], 3);
    assert_eq!(parsed.counts["polygon"], lab.walls.len());
    // Every path has one vertex per recorded cycle.
    for d in &parsed.path_ds {
        assert_eq!(d.matches(" L").count(), 59, "{d}");
    }
}

#[test]
fn recorder_keeps_one_point_per_cycle_per_robot() {
    let labs = fixtures_dir().join("labs").join("CiberRato2005");
    let lab = load_lab(&labs.join("Ciber2005_FinalLab.xml")).expect("lab");
    let grid = load_grid(&labs.join("Ciber2005_FinalGrid.xml")).expect("grid");
    let mut sim = ciberrato::sim::Simulator::new(SimConfig {
        lab: lab.clone(),
        grid,
        params: Parameters::default(),
        seed: 1,
        scoring: 0,
    })
    .expect("sim");
    for id in 1..=2u32 {
        sim.queue_registration(
            u64::from(id),
            ciberrato::protocol::Registration::Robot(ciberrato::protocol::RobotRegistration {
                name: format!("r{id}"),
                id,
                ir_sensors: vec![],
            }),
        );
    }
    sim.step();
    sim.start();
    let mut recorder = TrajectoryRecorder::default();
    for _ in 0..5 {
        sim.step();
        recorder.record(sim.time(), sim.robots());
        // The same cycle again is ignored.
        recorder.record(sim.time(), sim.robots());
    }
    let tracks = recorder.tracks();
    assert_eq!(tracks.len(), 2);
    assert_eq!(tracks[0].0, 1);
    assert_eq!(tracks[1].0, 2);
    let times: Vec<u32> = tracks[0].1.iter().map(|p| p.time).collect();
    // The first step after Start is cycle 0.
    assert_eq!(times, [0, 1, 2, 3, 4]);
    // Nobody moves without actions: every point is the grid start (2, 12.5) of robot 1.
    assert!(tracks[0].1.iter().all(|p| p.x == 2.0 && p.y == 12.5));
    assert_eq!(first_arrival(&lab, &tracks[0].1), None);
    assert_eq!(
        first_arrival(&lab, &[point(7, 14.2, 7.1, false)]),
        Some(7),
        "within radius - 0.5 of the 2005 target"
    );
}

#[test]
fn a_c4_run_draws_the_estimated_path_dashed_beside_the_true_one_in_lab_coordinates() {
    let dir = challenges_dir().join("rmi-2425");
    let lab = load_lab(&dir.join("C4-lab.xml")).expect("lab");
    let grid = load_grid(&dir.join("C4-grid.xml")).expect("grid");
    let mut params = Parameters::default();
    ciberrato::protocol::files::load_parameters(&dir.join("C4-config.xml"), &mut params)
        .expect("config");
    params.sim_time = 400;
    let result = run_episode(&Episode {
        sim: SimConfig {
            lab: lab.clone(),
            grid: grid.clone(),
            params,
            seed: 5,
            scoring: 0,
        },
        positions: vec![1],
        agent: AgentConfig {
            challenge: Some(Challenge::C4),
            ..AgentConfig::default()
        },
        record_trajectories: true,
        stop_when_all_reached: false,
    })
    .expect("episode");
    let robot = &result.robots[0];
    // One estimate per running cycle, each near the true position of that cycle.
    assert!(
        robot.estimate_path.len() > 390,
        "{}",
        robot.estimate_path.len()
    );
    let running = &robot.trajectory[robot.trajectory.len() - robot.estimate_path.len()..];
    for (&(x, y), truth) in robot.estimate_path.iter().zip(running) {
        assert!(
            (x - truth.x).hypot(y - truth.y) < 0.3,
            "({x}, {y}) vs {truth:?}"
        );
    }
    let track = RobotTrack {
        label: "pos 1".into(),
        points: robot.trajectory.clone(),
        arrival_cycle: None,
        estimate: robot.estimate_path.clone(),
    };
    let svg = render(&lab, &grid, &[track], "C4");
    let parsed = parse(&svg);
    assert_eq!(parsed.counts["path"], 2, "the true path and the estimate");
    assert_eq!(
        parsed.path_ds[1].matches(" L").count() + 1,
        robot.estimate_path.len()
    );
    assert!(svg.contains(r#"class="estimate""#) && svg.contains("stroke-dasharray=\"3 2\""));
    assert!(
        parsed
            .texts
            .iter()
            .any(|t| t.contains("dashed: its estimate"))
    );
}
