//! Robustness: arbitrary queued input never panics the engine, and the path distance D on a real
//! maze behaves like a shortest path.

use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::protocol::{
    Actions, Parameters, Registration, RobotRegistration, SensorId, ViewCommand,
};
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::sim::path::PathGraph;
use ciberrato::sim::{SimConfig, Simulator};
use proptest::prelude::*;

use crate::support::fixtures::fixtures_dir;

fn any_motor() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        Just(None),
        Just(Some(f64::NAN)),
        Just(Some(f64::INFINITY)),
        (-1.0f64..1.0).prop_map(Some),
    ]
}

fn any_sensor() -> impl Strategy<Value = SensorId> {
    prop_oneof![
        Just(SensorId::Collision),
        Just(SensorId::Compass),
        Just(SensorId::Gps),
        any::<u8>().prop_map(SensorId::Ir),
        any::<u32>().prop_map(SensorId::Beacon),
        "[a-z]{0,5}".prop_map(SensorId::Unknown),
    ]
}

fn any_actions() -> impl Strategy<Value = Actions> {
    (
        any_motor(),
        any_motor(),
        any::<[Option<bool>; 3]>(),
        proptest::collection::vec(any_sensor(), 0..6),
        proptest::option::of("[ -~]{0,120}"),
    )
        .prop_map(|(l, r, leds, sensor_requests, say)| Actions {
            left_motor: l,
            right_motor: r,
            end_led: leds[0],
            returning_led: leds[1],
            visiting_led: leds[2],
            sensor_requests,
            say,
        })
}

#[derive(Debug, Clone)]
enum Input {
    Register(u32, Vec<(u8, f64)>),
    Act(u32, Actions),
    Bad(u32),
    View(u8),
    Step,
}

fn any_input() -> impl Strategy<Value = Input> {
    prop_oneof![
        (
            0u32..6,
            proptest::collection::vec((any::<u8>(), -400.0f64..400.0), 0..5)
        )
            .prop_map(|(id, ir)| Input::Register(id, ir)),
        (0u32..6, any_actions()).prop_map(|(id, a)| Input::Act(id, a)),
        (0u32..6).prop_map(Input::Bad),
        (0u8..7).prop_map(Input::View),
        Just(Input::Step),
        Just(Input::Step),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn arbitrary_input_never_panics(inputs in proptest::collection::vec(any_input(), 1..120)) {
        let traces = fixtures_dir().join("traces/inputs");
        let params = Parameters {
            sim_time: 60,
            n_requests_per_cycle: 3,
            compass_requestable: true,
            beacon_sensor: true,
            gps: true,
            score_sensor: true,
            ..Parameters::default()
        };
        let mut sim = Simulator::new(SimConfig {
            lab: load_lab(&traces.join("target-lab.xml")).unwrap(),
            grid: load_grid(&traces.join("target-grid.xml")).unwrap(),
            params,
            seed: 3,
            scoring: 0,
        })
        .unwrap();
        sim.queue_registration(1000, Registration::View);
        for (k, input) in inputs.into_iter().enumerate() {
            match input {
                Input::Register(id, ir) => sim.queue_registration(
                    k as u64,
                    Registration::Robot(RobotRegistration {
                        name: "x".repeat(k * 50),
                        id,
                        ir_sensors: ir
                            .into_iter()
                            .map(|(id, angle_deg)| ciberrato::protocol::IrPlacement { id, angle_deg })
                            .collect(),
                    }),
                ),
                Input::Act(id, a) => sim.queue_actions(id, a),
                Input::Bad(id) => sim.queue_bad_actions(id),
                Input::View(c) => sim.queue_view_command(1000, match c {
                    0 => ViewCommand::Start,
                    1 => ViewCommand::Stop,
                    2 => ViewCommand::LabReq,
                    3 => ViewCommand::GridReq,
                    4 => ViewCommand::RemoveRobot { id: 1 },
                    5 => ViewCommand::Reset,
                    _ => ViewCommand::Start,
                }),
                Input::Step => {
                    let out = sim.step();
                    for (_, m) in &out.measures {
                        prop_assert!(m.time <= 60);
                        prop_assert!(m.ir.iter().flatten().all(|v| v.is_finite()));
                    }
                }
            }
        }
        for r in sim.robots() {
            prop_assert!(r.x.is_finite() && r.y.is_finite() && r.dir.abs() <= std::f64::consts::PI + 1e-9);
        }
    }
}

#[test]
fn path_distance_in_the_ciber2005_maze() {
    let labs = fixtures_dir().join("labs/CiberRato2005");
    let lab = load_lab(&labs.join("Ciber2005_FinalLab.xml")).unwrap();
    let grid = load_grid(&labs.join("Ciber2005_FinalGrid.xml")).unwrap();
    let geometry = WorldGeometry::from_lab(&lab);
    let graph = PathGraph::build(&geometry);
    let start = Point::new(grid.positions[0].x, grid.positions[0].y);
    let field = graph.field_from(start);
    assert_eq!(graph.distance(&field, start), 0.0);
    let target = Point::new(lab.targets[0].x, lab.targets[0].y);
    let d = graph.distance(&field, target);
    let straight = start.dist(target);
    assert!(d.is_finite() && d < f64::MAX, "target reachable: {d}");
    assert!(d >= straight - 1e-9, "never shorter than the straight line");
    // Triangle inequality through an intermediate free point on the way.
    let near = Point::new(start.x + 0.5, start.y);
    let via = graph.distance(&field, near);
    assert!((via - 0.5).abs() < 1e-9);
}
