//! Closed-loop runs of a whole team on the embedded lockstep simulator over real UDP are
//! reproducible bit for bit: same seed ⇒ same trajectories and report, another seed ⇒ another run
//! (the default noise is on, so every robot's own noise stream is exercised).

use std::time::Duration;

use ciberrato::sim::SimConfig;
use ciberrato::sim::TrajectoryPoint;
use ciberrato::sim::server::StepMode;
use ciberrato::sim::setup::WorldSpec;
use ciberrato::team::{self, TeamConfig};
use tokio_util::sync::CancellationToken;

use crate::support::fixtures::map_spec;

fn default_map(seed: u64, sim_time: u32) -> SimConfig {
    WorldSpec {
        sim_time: Some(sim_time),
        seed,
        ..map_spec("default")
    }
    .load()
    .expect("maps/default loads")
}

type Tracks = Vec<(u32, Vec<TrajectoryPoint>)>;

async fn run(seed: u64) -> (String, Tracks) {
    run_for(seed, 250).await
}

async fn run_for(seed: u64, sim_time: u32) -> (String, Tracks) {
    let config = TeamConfig {
        positions: (1..=5).collect(),
        seed: 11,
        // Generous: a lockstep step that times out would make the run depend on the machine.
        timeout: Duration::from_secs(20),
        ..TeamConfig::default()
    };
    let (report, tracks) = team::run_embedded_recorded(
        default_map(seed, sim_time),
        StepMode::Lockstep,
        config,
        CancellationToken::new(),
        None,
        true,
    )
    .await
    .expect("run");
    assert!(report.completed(), "{}", report.table());
    (report.to_json(), tracks)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn same_seed_same_run_other_seed_other_run() {
    let (report_a, tracks_a) = run(5).await;
    let (report_b, tracks_b) = run(5).await;
    assert_eq!(tracks_a.len(), 5);
    for (id, track) in &tracks_a {
        // Every running step of the 250 is recorded.
        assert_eq!(track.len(), 250, "robot {id}");
    }
    assert_eq!(tracks_a, tracks_b, "same seed, different trajectories");
    assert_eq!(report_a, report_b);

    let (_, tracks_c) = run(6).await;
    assert_eq!(tracks_c.len(), 5);
    let differing = tracks_a
        .iter()
        .zip(&tracks_c)
        .filter(|((_, a), (_, c))| a != c)
        .count();
    assert_eq!(differing, 5, "another seed must change every robot's run");
}

/// Robots that finish early keep answering until the whole team is done; how long that takes
/// depends on the machine, and must not show in the report.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_where_robots_finish_reports_the_same_twice() {
    let (report_a, tracks_a) = run_for(1, 1800).await;
    let (report_b, tracks_b) = run_for(1, 1800).await;
    assert!(
        report_a.matches("\"status\": \"finished\"").count() >= 2,
        "{report_a}"
    );
    assert_eq!(tracks_a, tracks_b, "same seed, different trajectories");
    assert_eq!(report_a, report_b);
}

mod engine {
    use ciberrato::protocol::{Parameters, encode_measures};
    use ciberrato::sim::{SimConfig, Simulator};

    use crate::support::sim::{grid, motors, open_lab, robot};

    fn simulator(seed: u64) -> Simulator {
        Simulator::new(SimConfig {
            lab: open_lab(20.0, 20.0),
            grid: grid(&[(3.0, 3.0, 0.0), (3.0, 17.0, 0.0), (17.0, 10.0, 180.0)]),
            // The default noise on every sensor and the motors, GPS on.
            params: Parameters {
                gps: true,
                ..Parameters::default()
            },
            seed,
            scoring: 0,
        })
        .expect("simulator")
    }

    fn drive(sim: &mut Simulator, robots: &[u32]) {
        for &id in robots {
            sim.queue_actions(id, motors(0.1, 0.12));
        }
    }

    /// Every robot's Measures (encoded) and pose of one step.
    fn step_recorded(sim: &mut Simulator) -> Vec<(u32, String, (u64, u64, u64))> {
        let measures: Vec<(u32, String)> = sim
            .step()
            .measures
            .iter()
            .map(|(id, m)| {
                let mut out = Vec::new();
                encode_measures(m, &mut out);
                (*id, String::from_utf8_lossy(&out).into_owned())
            })
            .collect();
        measures
            .into_iter()
            .map(|(id, text)| {
                let pose = sim
                    .robots()
                    .find(|r| r.id == id)
                    .map(|r| (r.x.to_bits(), r.y.to_bits(), r.dir.to_bits()))
                    .expect("robot");
                (id, text, pose)
            })
            .collect()
    }

    /// What every robot was sent in the last of `idle` steps before Start, then in the 40 steps
    /// from the one that shows Start on.
    fn run(seed: u64, robots: &[u32], idle: usize) -> Vec<(u32, String, (u64, u64, u64))> {
        let mut sim = simulator(seed);
        for &id in robots {
            sim.queue_registration(u64::from(id), robot(&format!("R{id}"), id));
        }
        sim.step();
        let mut seen = Vec::new();
        for _ in 0..idle {
            drive(&mut sim, robots);
            seen = step_recorded(&mut sim);
        }
        sim.start();
        for _ in 0..40 {
            drive(&mut sim, robots);
            seen.extend(step_recorded(&mut sim));
        }
        seen
    }

    #[test]
    fn the_steps_before_start_do_not_change_the_run() {
        let one = run(9, &[1, 2, 3], 1);
        assert_eq!(one.len(), 3 * 41);
        assert!(one[0].1.contains("Start=\"Off\""), "{}", one[0].1);
        assert!(one[3].1.contains("Start=\"On\""), "{}", one[3].1);
        // The last step before Start measures the same noise after 1 idle step as after 6.
        assert_eq!(one, run(9, &[1, 2, 3], 6));
        assert_ne!(one, run(10, &[1, 2, 3], 1));
    }

    /// A robot's noise is its own: robot 1 moves and measures its heading and position the same
    /// whether or not robot 2 is there.
    #[test]
    fn a_robot_noise_does_not_depend_on_the_others() {
        let field = |text: &str, name: &str| -> String {
            let at = text.find(name).expect(name);
            let rest = &text[at + name.len()..];
            rest[..rest.find('"').expect("closing quote")].to_string()
        };
        let robot_one = |seen: Vec<(u32, String, (u64, u64, u64))>| -> Vec<_> {
            seen.into_iter()
                .filter(|(id, _, _)| *id == 1)
                .map(|(_, text, pose)| {
                    (
                        pose,
                        field(&text, "Compass=\""),
                        field(&text, "<GPS X=\""),
                        field(&text, "\" Y=\""),
                    )
                })
                .collect()
        };
        let alone = robot_one(run(4, &[1, 3], 2));
        assert_eq!(alone.len(), 41);
        assert_eq!(alone, robot_one(run(4, &[1, 2, 3], 5)));
    }
}
