//! Closed loop on the real step engine through `tools::episode`, on small arenas: one beacon
//! over one target, walls between, lone robots and small teams (moved here from the agent's unit
//! tests, which know no simulator).

use ciberrato::agent::tuning::{FinishTuning, WanderTuning};
use ciberrato::agent::{AgentConfig, BehaviourKind, Tuning};
use ciberrato::protocol::{Beacon, Lab, Parameters, Target, Wall};
use ciberrato::sim::SimConfig;
use ciberrato::tools::episode::{Episode, EpisodeResult, run_episode};

use crate::support::sim::grid;

/// A rectangular arena with thin walls, one beacon over one target.
struct Arena {
    size: (f64, f64),
    /// Beacon and target centre, target radius.
    target: (f64, f64, f64),
    /// 2.0 is seen over the 1.0-high walls; 1.0 is hidden by them.
    beacon_height: f64,
    /// Axis-aligned segments, drawn 0.2 thick.
    walls: Vec<((f64, f64), (f64, f64))>,
    /// Start poses (x, y, degrees), one robot each.
    starts: Vec<(f64, f64, f64)>,
}

impl Arena {
    fn new(size: (f64, f64), start: (f64, f64, f64), target: (f64, f64)) -> Arena {
        Arena {
            size,
            target: (target.0, target.1, 1.5),
            beacon_height: 2.0,
            walls: Vec::new(),
            starts: vec![start],
        }
    }

    fn square(mut self, x0: f64, y0: f64, x1: f64, y1: f64) -> Arena {
        self.walls.extend([
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        ]);
        self
    }

    fn lab(&self) -> Lab {
        let half = 0.1;
        let walls = self
            .walls
            .iter()
            .map(|&((x0, y0), (x1, y1))| {
                let (lx, hx) = (x0.min(x1) - half, x0.max(x1) + half);
                let (ly, hy) = (y0.min(y1) - half, y0.max(y1) + half);
                Wall {
                    height: 1.0,
                    corners: vec![(lx, ly), (hx, ly), (hx, hy), (lx, hy)],
                }
            })
            .collect();
        let (x, y, radius) = self.target;
        Lab {
            name: "arena".into(),
            width: self.size.0,
            height: self.size.1,
            beacons: vec![Beacon {
                x,
                y,
                height: self.beacon_height,
            }],
            targets: vec![Target { x, y, radius }],
            walls,
        }
    }

    /// Run to `sim_time` (or until every robot reached the target, if `until_reached`).
    fn run(
        &self,
        params: &Parameters,
        tuning: &Tuning,
        seed: u64,
        until_reached: bool,
    ) -> EpisodeResult {
        let sim = SimConfig {
            lab: self.lab(),
            grid: grid(&self.starts),
            params: Parameters {
                n_beacons: 1,
                ..params.clone()
            },
            seed,
            scoring: 0,
        };
        run_episode(&Episode {
            sim,
            positions: (1..=self.starts.len() as u32).collect(),
            agent: AgentConfig {
                seed,
                tuning: tuning.clone(),
                ..AgentConfig::default()
            },
            record_trajectories: false,
            stop_when_all_reached: until_reached,
        })
        .unwrap_or_else(|e| panic!("episode: {e}"))
    }

    /// The cycle each seed's single robot reached the target.
    fn reached(&self, params: &Parameters, seeds: std::ops::Range<u64>) -> Vec<Option<u32>> {
        seeds
            .map(|seed| {
                let r = self.run(params, &Tuning::default(), seed, true);
                r.robots.first().and_then(|robot| robot.reached_cycle)
            })
            .collect()
    }
}

fn noiseless(sim_time: u32) -> Parameters {
    Parameters {
        beacon_sensor: true,
        compass_noise: 0.0,
        beacon_noise: 0.0,
        obstacle_noise: 0.0,
        motors_noise: 0.0,
        sim_time,
        ..Parameters::default()
    }
}

fn noisy(sim_time: u32) -> Parameters {
    Parameters {
        beacon_sensor: true,
        sim_time,
        ..Parameters::default()
    }
}

fn all_within(times: &[Option<u32>], limit: u32) -> bool {
    times.iter().all(|t| t.is_some_and(|t| t < limit))
}

#[test]
fn closed_loop_open_field_reaches_visits_and_finishes() {
    let arena = Arena::new((20.0, 20.0), (3.0, 3.0, 90.0), (15.0, 12.0));
    for seed in 0..2 {
        let r = arena.run(&noiseless(400), &Tuning::default(), seed, false);
        let robot = &r.robots[0];
        let reached = robot.reached_cycle.expect("reached");
        // Straight-line distance 15: about 100 cycles at full speed.
        assert!(reached < 150, "seed {seed}: reached at {reached}");
        assert!(robot.finished, "seed {seed}: finished");
        assert_eq!(robot.collisions, 0);
    }
}

/// The case the planner is for: the robot starts in a box whose only opening faces away from
/// the beacon. A reactive seeker presses against the back of the box.
#[test]
fn closed_loop_start_box_opening_away_from_the_beacon() {
    let mut arena = Arena::new((20.0, 20.0), (5.0, 10.0, 0.0), (16.0, 10.0));
    arena.walls.extend([
        ((3.0, 8.0), (7.0, 8.0)),
        ((7.0, 8.0), (7.0, 12.0)),
        ((7.0, 12.0), (3.0, 12.0)),
    ]);
    let clean = arena.reached(&noiseless(900), 0..2);
    let noisy = arena.reached(&noisy(900), 0..2);
    assert!(all_within(&clean, 400), "{clean:?}");
    assert!(all_within(&noisy, 450), "{noisy:?}");
}

/// A deep box (9 × 8) opening away from the beacon, with a baffle inside it near the opening.
/// Measured: the planner gets out in 471–577 cycles over these seeds; the reactive behaviours
/// alone (the default list without `plan`) take 359, 943 and 1057.
#[test]
fn closed_loop_deep_start_box_with_a_baffle() {
    let mut arena = Arena::new((24.0, 20.0), (9.0, 10.0, 0.0), (19.0, 10.0));
    arena.walls.extend([
        ((2.0, 6.0), (11.0, 6.0)),
        ((11.0, 6.0), (11.0, 14.0)),
        ((11.0, 14.0), (2.0, 14.0)),
        ((4.5, 8.0), (4.5, 12.0)),
    ]);
    let times = arena.reached(&noisy(1800), 0..3);
    assert!(all_within(&times, 700), "{times:?}");
}

#[test]
fn closed_loop_long_wall_between_robot_and_visible_beacon() {
    let mut arena = Arena::new((20.0, 20.0), (3.0, 10.0, 0.0), (15.0, 10.0));
    arena.walls.push(((9.0, 2.5), (9.0, 17.5)));
    let times = arena.reached(&noisy(900), 0..2);
    assert!(all_within(&times, 500), "{times:?}");
}

#[test]
fn closed_loop_hidden_beacon_behind_a_wall_is_found() {
    let mut arena = Arena::new((20.0, 20.0), (3.0, 10.0, 0.0), (15.0, 10.0));
    arena.walls.push(((9.0, 2.5), (9.0, 17.5)));
    arena.beacon_height = 1.0;
    let times = arena.reached(&noisy(1200), 0..2);
    assert!(all_within(&times, 900), "{times:?}");
}

#[test]
fn closed_loop_pillar_between_robot_and_beacon() {
    let arena =
        Arena::new((20.0, 20.0), (3.0, 10.0, 0.0), (16.0, 10.0)).square(9.0, 9.0, 11.0, 11.0);
    let times = arena.reached(&noisy(900), 0..2);
    assert!(all_within(&times, 400), "{times:?}");
}

/// Beacon sensor off (the reference default): the planner explores frontiers until the ground
/// sensor shows the target. Not every run: once the IR cones have seen the whole room, frontier
/// exploration has nothing left to aim for and the wall followers may miss a target in the open
/// (seeds 2, 4 and 11 today), so the floor is 9 of 12. It was 10 until replanning every 6 cycles
/// instead of 10 lost one of these 12 runs while gaining on the competition labs with the beacon
/// off (73.9 → 75.8 % of 828 runs, `BEACON=0 SEEDS=12 measure_agent`).
#[test]
fn closed_loop_without_beacon_sensor_explores_until_the_ground_shows_the_target() {
    let mut arena = Arena::new((12.0, 12.0), (2.0, 2.0, 17.0), (8.0, 8.0));
    arena.walls.push(((6.0, 0.0), (6.0, 7.0)));
    let blind = Parameters {
        beacon_sensor: false,
        ..noisy(1800)
    };
    let times = arena.reached(&blind, 0..12);
    let reached = times.iter().filter(|t| t.is_some()).count();
    assert!(reached >= 9, "{times:?}");
}

/// Five robots, one target of radius 2: all five fit (discs fully inside) and finish.
#[test]
fn closed_loop_team_of_five_on_a_target() {
    let mut arena = Arena::new((20.0, 20.0), (3.0, 6.0, 0.0), (15.0, 10.0));
    arena.target.2 = 2.0;
    arena.starts = (0..5)
        .map(|k| (3.0, 6.0 + 2.0 * f64::from(k), 0.0))
        .collect();
    let r = arena.run(&noisy(1200), &Tuning::default(), 0, false);
    let done: Vec<_> = r
        .robots
        .iter()
        .map(|robot| (robot.reached_cycle, robot.finished))
        .collect();
    let finished = done
        .iter()
        .filter(|(reached, f)| reached.is_some() && *f)
        .count();
    assert!(finished >= 4, "{done:?}");
}

/// A target of radius 1 holds one robot, and a FINISHED robot never moves again: the team gets
/// in only because each robot leaves before it ends (`FinishTuning::vacate_target`,
/// `FinishTuning::return_home`).
#[test]
fn closed_loop_team_of_three_shares_a_small_target() {
    let mut arena = Arena::new((20.0, 20.0), (3.0, 6.0, 0.0), (15.0, 10.0));
    arena.target.2 = 1.0;
    arena.starts = (0..3)
        .map(|k| (3.0, 6.0 + 4.0 * f64::from(k), 0.0))
        .collect();
    let run = |tuning: &Tuning| {
        let r = arena.run(&noisy(1500), tuning, 0, false);
        let reached = r
            .robots
            .iter()
            .filter(|robot| robot.reached_cycle.is_some() && robot.finished)
            .count();
        let scores: Vec<i64> = r.robots.iter().map(|robot| robot.score).collect();
        (reached, scores)
    };
    // By default each drives home after its visit and ends there.
    let (home, home_scores) = run(&Tuning::default());
    assert_eq!(home, 3);
    // Backing out and ending by the target leaves room too...
    let mut backing = Tuning::default();
    backing.finish.return_home = false;
    let (backed, backed_scores) = run(&backing);
    assert_eq!(backed, 3);
    // ...but the competitive score's return term (100 at the target, 0 at the start, spec
    // §7.1) is what the way home earns: lower is better.
    for (home, backed) in home_scores.iter().zip(&backed_scores) {
        assert!(home + 50 < *backed, "{home_scores:?} {backed_scores:?}");
    }
    // Parked on the target, the first robot keeps the others out.
    let mut parking = Tuning::default();
    parking.finish.vacate_target = false;
    assert_eq!(run(&parking).0, 1);
}

/// Driving straight across the target (Finish over a straight-only Wander) with the ground sensor
/// 0–14 cycles late: it goes back to where the late reading was taken and finishes there.
#[test]
fn closed_loop_ground_latency_backs_onto_the_target() {
    let arena = Arena::new((20.0, 20.0), (12.0, 10.0, 0.0), (15.0, 10.0));
    for latency in [0u32, 6, 14] {
        let params = Parameters {
            ground_latency: latency,
            beacon_sensor: false,
            ..noiseless(200)
        };
        let config = AgentConfig {
            behaviours: vec![BehaviourKind::Finish, BehaviourKind::Wander],
            seed: 0,
            // Parked where it visited, so the end pose shows where the visit happened.
            tuning: Tuning {
                wander: WanderTuning {
                    straight_fraction: 1.0,
                    ..WanderTuning::default()
                },
                finish: FinishTuning {
                    vacate_target: false,
                    ..FinishTuning::default()
                },
                ..Tuning::default()
            },
            id: None,
            challenge: None,
            ..AgentConfig::default()
        };
        let sim = SimConfig {
            lab: arena.lab(),
            grid: grid(&[(12.0, 10.0, 0.0)]),
            params: Parameters {
                n_beacons: 1,
                ..params
            },
            seed: 0,
            scoring: 0,
        };
        let r = run_episode(&Episode {
            sim,
            positions: vec![1],
            agent: config,
            record_trajectories: true,
            stop_when_all_reached: false,
        })
        .unwrap_or_else(|e| panic!("episode: {e}"));
        let robot = &r.robots[0];
        assert!(robot.finished, "latency {latency}");
        let last = robot.trajectory.last().expect("moved");
        assert!(
            (last.x - 15.0).hypot(last.y - 10.0) <= 1.0,
            "latency {latency}: parked on the target at ({}, {})",
            last.x,
            last.y
        );
    }
}
