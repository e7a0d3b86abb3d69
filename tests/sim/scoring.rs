//! The scoring modes other than the competitive one (spec §7.3), with exact numbers on small
//! synthetic labs: map files, P from 0, the CONTROL loop, LINE CONTROL cells and the LINE
//! MAPPING clearance reward.

use std::time::Duration;

use ciberrato::protocol::{Actions, Lab, Parameters, RobotState, Target, Wall};
use ciberrato::sim::server::{ServerConfig, StepMode, spawn};
use ciberrato::sim::{SimConfig, SimError, Simulator};

use crate::support::sim::{grid, motors, quiet_params, robot};

fn quiet() -> Parameters {
    Parameters {
        sim_time: 0,
        ..quiet_params()
    }
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64, height: f64) -> Wall {
    Wall {
        height,
        corners: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
    }
}

fn lab(width: f64, height: f64, walls: Vec<Wall>, targets: Vec<(f64, f64)>) -> Lab {
    Lab {
        name: "scoring".into(),
        width,
        height,
        beacons: vec![],
        targets: targets
            .into_iter()
            .map(|(x, y)| Target { x, y, radius: 1.0 })
            .collect(),
        walls,
    }
}

fn config(lab: Lab, positions: &[(f64, f64, f64)], scoring: u32) -> SimConfig {
    SimConfig {
        lab,
        grid: grid(positions),
        params: quiet(),
        seed: 1,
        scoring,
    }
}

/// Register robots 1..=n, start, and return the simulator right before the first running step.
fn started(config: SimConfig, n: u32) -> Simulator {
    let mut sim = Simulator::new(config).expect("simulator");
    for id in 1..=n {
        sim.queue_registration(u64::from(id), robot(&format!("R{id}"), id));
    }
    sim.step();
    sim.start();
    sim.step();
    sim
}

fn drive(sim: &mut Simulator, id: u32, left: f64, right: f64) {
    sim.queue_actions(id, motors(left, right));
}

fn score(sim: &Simulator, id: u32) -> i64 {
    sim.robots()
        .find(|r| r.id == id)
        .map(|r| r.score.score)
        .expect("robot")
}

/// 6 × 4: three 2×2 cells a row, two rows; a wall between cells (0,0) and (1,0); targets in
/// cells (0,1) and (2,0).
fn mapping_lab() -> Lab {
    lab(
        6.0,
        4.0,
        vec![rect(1.9, 0.0, 2.1, 2.0, 1.0)],
        vec![(1.0, 3.0), (5.0, 1.0)],
    )
}

/// `mapping.out` of the mapping lab from cell (1,0): 11 × 7 characters centred on the start
/// cell (`I`), the lab's border and the wall west of the start drawn where reachable cells
/// touch them.
const MAPPING_OUT: &str =
    "   - - -   \n  |XXXXX|  \n   X X X   \n  |X|IXX|  \n   - - -   \n           \n           \n";

#[test]
fn mapping_writes_the_map_once_and_p_starts_at_zero() {
    let mut sim = started(config(mapping_lab(), &[(3.0, 1.0, 0.0)], 2), 1);
    assert_eq!(
        sim.last_output().map_file,
        None,
        "not before the first running step"
    );
    let first = sim.step().map_file.clone();
    assert_eq!(first, Some(("mapping.out", MAPPING_OUT.to_string())));
    assert_eq!(sim.step().map_file, None);
    // Mode 0 would start P at 100 + 100·2.
    assert_eq!(score(&sim, 1), 0);
    let mut competitive = started(config(mapping_lab(), &[(3.0, 1.0, 0.0)], 0), 1);
    assert_eq!(competitive.step().map_file, None);
    assert_eq!(score(&competitive, 1), 300);
}

#[test]
fn mapping_scores_with_the_competitive_function_from_zero() {
    // On target 1 (cell (2,0)) with VisitingLed: P −= 100, score = 100 + P.
    let mut sim = started(config(mapping_lab(), &[(5.0, 1.0, 0.0)], 2), 1);
    sim.queue_actions(
        1,
        Actions {
            visiting_led: Some(true),
            ..Actions::default()
        },
    );
    sim.step();
    assert_eq!(score(&sim, 1), 0);
    // Off target with the LED still on: P += 5 a step.
    let mut off = started(config(mapping_lab(), &[(3.0, 3.0, 0.0)], 2), 1);
    off.queue_actions(
        1,
        Actions {
            visiting_led: Some(true),
            ..Actions::default()
        },
    );
    off.step();
    off.step();
    assert_eq!(score(&off, 1), 110);
}

#[test]
fn planning_adds_target_digits_and_the_best_tour() {
    let mut sim = started(config(mapping_lab(), &[(3.0, 1.0, 0.0)], 3), 1);
    let (name, text) = sim.step().map_file.clone().expect("map");
    assert_eq!(name, "planning.out");
    // From target 0 in cell (0,1) to target 1 in cell (2,0): 3 cell steps round the wall,
    // 3 back: 6 steps of 2 units.
    assert_eq!(
        text,
        "   - - -   \n  |0XXXX|  \n   X X X   \n  |X|XX1|  \n   - - -   \n           \n           \n 0 1 0\n12.000000\n"
    );
}

/// 6 × 6 open: the loop from cell (0,0) runs east along the bottom, up the east side, back
/// west along the top and down: 8 cells.
#[test]
fn control_counts_loop_cells_in_order_and_subtracts_collisions() {
    let open = lab(6.0, 6.0, vec![], vec![]);
    let mut sim = started(config(open, &[(1.0, 1.0, 0.0)], 1), 1);
    // East at full speed: cell (1,0) at x ≥ 2 (+10), cell (2,0) at x ≥ 4 (+10), then the border
    // at x = 5.5 (one collision, −2 however long it pushes).
    let mut scores = Vec::new();
    for _ in 0..60 {
        drive(&mut sim, 1, 0.15, 0.15);
        sim.step();
        scores.push(score(&sim, 1));
    }
    let snapshot = sim.robots().next().expect("robot");
    assert!(snapshot.collision_wall);
    assert_eq!(snapshot.score.collisions, 1);
    assert_eq!(scores.last(), Some(&18));
    assert!(scores.contains(&10) && scores.contains(&20));
    // Up the east side: cell (2,1) is next in the loop.
    for _ in 0..10 {
        drive(&mut sim, 1, -0.15, 0.15);
        sim.step();
    }
    let turned = score(&sim, 1);
    assert_eq!(turned, 18, "turning in place enters no cell");
    // EndLed: score = P, the penalties alone (−2): the loop points are dropped, and the robot
    // finishes (traces/08-c1-control).
    sim.queue_actions(
        1,
        Actions {
            end_led: Some(true),
            ..Actions::default()
        },
    );
    sim.step();
    sim.step();
    let snapshot = sim.robots().next().expect("robot");
    assert_eq!(snapshot.score.score, -2);
    assert_eq!(snapshot.state, RobotState::Finished);
}

#[test]
fn control_without_a_loop_is_a_clear_error() {
    // A wall right east of the start cell: the loop cannot even begin.
    let blocked = lab(6.0, 6.0, vec![rect(1.9, 0.0, 2.1, 2.0, 1.0)], vec![]);
    let err = Simulator::new(config(blocked, &[(1.0, 1.0, 0.0)], 1)).unwrap_err();
    assert_eq!(err, SimError::NoControlLoop { position: 1 });
    assert_eq!(
        err.to_string(),
        "scoring mode 1 (CONTROL): no closed loop of cells from grid position 1"
    );
}

/// A line (height 0) along y = 0.5 from x = 0 to 3: path cells (0,0), (1,0), (2,0) of side 1.
#[test]
fn line_control_rewards_new_path_cells_and_fines_steps_off_it() {
    let line = lab(6.0, 2.0, vec![rect(0.0, 0.4, 3.0, 0.6, 0.0)], vec![]);
    let mut sim = started(config(line, &[(0.5, 0.5, 0.0)], 4), 1);
    let mut expected = 0;
    let mut entered = std::collections::HashSet::new();
    for _ in 0..40 {
        drive(&mut sim, 1, 0.1, 0.1);
        sim.step();
        let x = sim.robots().next().expect("robot").x;
        let cell = x.floor() as i64;
        if cell >= 3 {
            expected -= 10;
        } else if entered.insert(cell) {
            expected += 10;
        }
        assert_eq!(score(&sim, 1), expected, "at x = {x}");
    }
    // Three path cells entered, then every step beyond x = 3 costs 10.
    let x = sim.robots().next().expect("robot").x;
    assert!(x > 3.5, "x = {x}");
    assert!(expected < 30);
}

#[test]
fn line_mapping_rewards_clearance_from_walls_lines_and_border() {
    // A line down x = 3; robot 1 sits on it, robot 2 is clear of everything.
    let line = lab(6.0, 6.0, vec![rect(2.9, 0.0, 3.1, 6.0, 0.0)], vec![]);
    let mut sim = started(config(line, &[(3.0, 1.5, 0.0), (1.0, 4.5, 0.0)], 5), 2);
    let (name, _) = sim.step().map_file.clone().expect("map");
    assert_eq!(name, "mapping.out");
    for _ in 0..4 {
        sim.step();
    }
    assert_eq!(score(&sim, 1), 0);
    assert_eq!(score(&sim, 2), 50);
}

#[test]
fn line_map_marks_the_cells_and_links_on_lines() {
    let line = lab(3.0, 2.0, vec![rect(0.0, 0.4, 3.0, 0.6, 0.0)], vec![]);
    let mut sim = started(config(line, &[(1.5, 1.5, 0.0)], 5), 1);
    let (_, text) = sim.step().map_file.clone().expect("map");
    assert_eq!(text, "     \n     \nXXXXX\n");
}

#[tokio::test]
async fn the_server_writes_the_map_file_at_the_first_running_step() {
    let dir = std::env::temp_dir().join(format!("ciberrato-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let sim = Simulator::new(config(mapping_lab(), &[(3.0, 1.0, 0.0)], 2)).expect("simulator");
    let handle = spawn(
        sim,
        ServerConfig {
            bind: "127.0.0.1:0".parse().expect("addr"),
            mode: StepMode::Lockstep,
            cycle: Duration::from_millis(20),
            autostart: Some(1),
            map_dir: dir.clone(),
            ..ServerConfig::default()
        },
    )
    .await
    .expect("server");
    let socket = tokio::net::UdpSocket::bind("127.0.0.1:0")
        .await
        .expect("bind");
    socket
        .send_to(b"<Robot Name=\"M\" Id=\"1\"/>", handle.addr())
        .await
        .expect("send");
    let mut watch = handle.watch();
    tokio::time::timeout(Duration::from_secs(20), async {
        while watch.borrow_and_update().time < 2 {
            watch.changed().await.expect("server alive");
        }
    })
    .await
    .expect("the run starts");
    let text = std::fs::read_to_string(dir.join("mapping.out")).expect("map file");
    assert_eq!(text, MAPPING_OUT);
    handle.shutdown().await.expect("shutdown");
    let _ = std::fs::remove_dir_all(&dir);
}
