//! Lockstep throughput of the embedded simulator over UDP loopback: N trivial robots (default 5)
//! on the CiberRato 2005 final lab, each answering every Measures at once from its own socket.
//!
//! `cargo run --release --example lockstep_throughput -- [STEPS] [ROBOTS] [current|multi|engine]
//! [MAP_DIR]` (the lab is `tests/fixtures/labs/CiberRato2005/Ciber2005_FinalLab.xml`; a
//! `MAP_DIR` such as `maps/default` replaces the lab and grid with its `lab.xml` and
//! `grid.xml`). `engine` steps the simulator without any network.

use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use ciberrato::protocol::{Grid, GridPosition, Parameters, Reply, SimMessage, decode_sim};
use ciberrato::sim::server::{ServerConfig, StepMode, spawn};
use ciberrato::sim::setup::WorldSpec;
use ciberrato::sim::{SimConfig, Simulator};

/// The project's test fixtures (`tests/fixtures/README.md`): real datagrams and labs.
fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn world(robots: usize, steps: u32, map: Option<&str>) -> anyhow::Result<SimConfig> {
    if let Some(dir) = map {
        let dir = PathBuf::from(dir);
        let mut config = WorldSpec {
            lab: Some(dir.join("lab.xml")),
            grid: Some(dir.join("grid.xml")),
            seed: 1,
            ..WorldSpec::default()
        }
        .load()?;
        config.params.sim_time = steps + 10;
        anyhow::ensure!(config.grid.positions.len() >= robots, "grid too small");
        return Ok(config);
    }
    let labs = fixtures_dir().join("labs/CiberRato2005");
    let mut config = WorldSpec {
        lab: Some(labs.join("Ciber2005_FinalLab.xml")),
        grid: Some(labs.join("Ciber2005_FinalGrid.xml")),
        seed: 1,
        ..WorldSpec::default()
    }
    .load()?;
    config.params = Parameters {
        sim_time: steps + 10,
        ..config.params
    };
    // The lab's own grid has 3 places; these 5 are free corridor spots (as in benches/sim_step.rs).
    config.grid = Grid {
        positions: [
            (2.0, 12.5, -15.0),
            (1.75, 1.5, 15.0),
            (26.25, 12.5, -165.0),
            (2.0, 7.0, 0.0),
            (26.0, 1.5, 165.0),
        ]
        .iter()
        .map(|&(x, y, dir_deg)| GridPosition { x, y, dir_deg })
        .collect(),
    };
    anyhow::ensure!(config.grid.positions.len() >= robots, "grid too small");
    Ok(config)
}

/// The robots, all on one thread with blocking sockets: register, then answer every Measures.
fn drive(addr: SocketAddr, robots: usize, steps: u32) -> anyhow::Result<(Duration, u32)> {
    let mut sockets = Vec::new();
    let mut buf = vec![0u8; 16 * 1024];
    for id in 1..=robots {
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        socket.set_read_timeout(Some(Duration::from_secs(10)))?;
        socket.send_to(
            format!("<Robot Name=\"B{id}\" Id=\"{id}\"/>").as_bytes(),
            addr,
        )?;
        let (len, from) = socket.recv_from(&mut buf)?;
        let reply = decode_sim(buf.get(..len).unwrap_or(&[]))?;
        anyhow::ensure!(matches!(reply, SimMessage::Reply(Reply::Ok(_))), "refused");
        socket.connect(from)?;
        sockets.push(socket);
    }
    let answer = b"<Actions LeftMotor=\"0.1\" RightMotor=\"0.09\"/>";
    let mut started: Option<Instant> = None;
    let mut first_time = 0;
    // Robot k has received one Measures per step since it registered; answer the latest.
    loop {
        let mut time = 0;
        for socket in &sockets {
            let len = socket.recv(&mut buf)?;
            // Parse only the Time attribute: a trivial robot.
            let text = buf.get(..len).unwrap_or(&[]);
            time = parse_time(text);
        }
        if time > 0 && started.is_none() {
            started = Some(Instant::now());
            first_time = time;
        }
        if time >= first_time + steps && started.is_some() {
            let elapsed = started.map(|s| s.elapsed()).unwrap_or_default();
            return Ok((elapsed, time - first_time));
        }
        for socket in &sockets {
            socket.send(answer)?;
        }
    }
}

fn parse_time(text: &[u8]) -> u32 {
    let prefix = b"<Measures Time=\"";
    let Some(rest) = text.strip_prefix(prefix) else {
        return 0;
    };
    rest.iter()
        .take_while(|b| b.is_ascii_digit())
        .fold(0u32, |n, b| n * 10 + u32::from(b - b'0'))
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let steps: u32 = args
        .next()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(20_000);
    let robots: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(5);
    let flavour = args.next().unwrap_or_else(|| "multi".into());
    let map = args.next();
    let map = map.as_deref();
    let runtime = match flavour.as_str() {
        "current" => tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?,
        _ => tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()?,
    };
    if flavour == "engine" {
        return engine_only(robots, steps, map);
    }
    let mut sim = Simulator::new(world(robots, steps, map)?)?;
    sim.prepare_path_distances();
    let handle = runtime.block_on(spawn(
        sim,
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            mode: StepMode::Lockstep,
            cycle: Duration::from_millis(1000),
            autostart: Some(robots),
            // These robots register one after another before answering anything.
            registrations_wait_for_answers: false,
            ..ServerConfig::default()
        },
    ))?;
    let addr = handle.addr();
    // The robots run on a blocking thread; awaiting them drives the runtime (and the server).
    let (elapsed, done) = runtime
        .block_on(
            async move { tokio::task::spawn_blocking(move || drive(addr, robots, steps)).await },
        )
        .map_err(|_| anyhow::anyhow!("driver panicked"))??;
    let timeouts = handle
        .counters()
        .lockstep_timeouts
        .load(std::sync::atomic::Ordering::Relaxed);
    runtime.block_on(handle.shutdown())?;
    let rate = f64::from(done) / elapsed.as_secs_f64();
    println!(
        "{done} lockstep steps with {robots} robots in {:.3} s: {rate:.0} steps/s ({flavour}-thread runtime, {timeouts} timeouts)",
        elapsed.as_secs_f64()
    );
    Ok(())
}

/// The same world without any network: the step engine's share of the cost.
fn engine_only(robots: usize, steps: u32, map: Option<&str>) -> anyhow::Result<()> {
    use ciberrato::protocol::{Actions, Registration, RobotRegistration, encode_measures};
    let mut sim = Simulator::new(world(robots, steps, map)?)?;
    sim.prepare_path_distances();
    for id in 1..=robots {
        sim.queue_registration(
            id as u64,
            Registration::Robot(RobotRegistration {
                name: format!("B{id}"),
                id: id as u32,
                ir_sensors: vec![],
            }),
        );
    }
    sim.step();
    sim.step();
    sim.start();
    let mut out = Vec::with_capacity(16 * 1024);
    let started = Instant::now();
    for _ in 0..steps {
        for id in 1..=robots {
            sim.queue_actions(
                id as u32,
                Actions {
                    left_motor: Some(0.1),
                    right_motor: Some(0.09),
                    ..Actions::default()
                },
            );
        }
        let output = sim.step();
        for (_, m) in &output.measures {
            out.clear();
            encode_measures(m, &mut out);
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    println!(
        "engine only: {steps} steps with {robots} robots in {elapsed:.3} s: {:.0} steps/s",
        f64::from(steps) / elapsed
    );
    Ok(())
}
