//! Typed messages of the CiberRato wire protocol, both directions (spec §1–§3, §8, §9).
//!
//! Every optional field of a Measures is an `Option`: `None` means the element or attribute was
//! absent (switched off, requestable and not requested, ...), never "zero".

/// Default reception port of the reference simulator.
pub const DEFAULT_PORT: u16 = 6000;
/// Number of IR obstacle sensors per robot.
pub const IR_SENSOR_COUNT: usize = 4;
/// Default IR sensor angles in degrees (centre, left, right, back).
pub const DEFAULT_IR_ANGLES_DEG: [f64; IR_SENSOR_COUNT] = [0.0, 60.0, -60.0, 180.0];
/// Maximum length of a Say text the simulator accepts.
pub const MAX_SAY_LEN: usize = 100;
/// Largest datagram the reference reads for registrations and actions.
pub const MAX_CLIENT_DATAGRAM: usize = 1023;
/// Largest datagram the reference reads for viewer commands.
pub const MAX_VIEW_COMMAND: usize = 63;
/// Buffer large enough for the biggest Measures.
pub const MAX_SIM_DATAGRAM: usize = 16 * 1024;

/// Where one IR sensor is mounted (`<IRSensor Id Angle/>` in a registration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrPlacement {
    pub id: u8,
    pub angle_deg: f64,
}

/// `<Robot Name Id>` registration.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotRegistration {
    pub name: String,
    /// 1-based grid position; 0 means "first free".
    pub id: u32,
    pub ir_sensors: Vec<IrPlacement>,
}

/// Anything a client sends to the reception port.
#[derive(Debug, Clone, PartialEq)]
pub enum Registration {
    Robot(RobotRegistration),
    /// `<RobotBeacon Name Id Height/>`: decoded so it can be refused; unsupported (spec §1.3).
    RobotBeacon {
        name: String,
        id: u32,
        height: f64,
    },
    View,
    Panel,
}

/// Simulation parameters, as in the Reply and in a parameter file (spec §1.5, §8.4).
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    pub sim_time: u32,
    pub cycle_time: u32,
    pub key_time: u32,
    pub compass_noise: f64,
    pub beacon_noise: f64,
    pub obstacle_noise: f64,
    pub motors_noise: f64,
    pub gps: bool,
    pub gps_lin_noise: f64,
    pub gps_dir_noise: f64,
    pub beacon_sensor: bool,
    pub compass_sensor: bool,
    pub score_sensor: bool,
    /// Reported as `ShowActions="True"`; not read from files.
    pub show_actions: bool,
    /// Number of beacons of the lab; reported, not read from files.
    pub n_beacons: u32,
    pub n_requests_per_cycle: u32,
    pub obstacle_requestable: bool,
    pub beacon_requestable: bool,
    pub ground_requestable: bool,
    pub compass_requestable: bool,
    pub collision_requestable: bool,
    pub obstacle_latency: u32,
    pub beacon_latency: u32,
    pub ground_latency: u32,
    pub compass_latency: u32,
    pub collision_latency: u32,
    /// Half-angle in radians.
    pub beacon_aperture: f64,
    pub return_time_penalty: f64,
    pub arrival_time_penalty: f64,
    pub collision_wall_penalty: f64,
    pub collision_robot_penalty: f64,
    pub target_reward: f64,
    pub home_reward: f64,
    /// Not reported in the Reply (spec §1.5); read from files.
    pub line_sensor_true_prob: f64,
    pub lab: Option<String>,
    pub grid: Option<String>,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            sim_time: 1800,
            cycle_time: 50,
            key_time: 1350,
            compass_noise: 2.0,
            beacon_noise: 2.0,
            obstacle_noise: 0.1,
            motors_noise: 1.5,
            gps: false,
            gps_lin_noise: 0.5,
            gps_dir_noise: 5.0,
            beacon_sensor: false,
            compass_sensor: true,
            score_sensor: false,
            show_actions: true,
            n_beacons: 1,
            n_requests_per_cycle: 0,
            obstacle_requestable: false,
            beacon_requestable: false,
            ground_requestable: false,
            compass_requestable: false,
            collision_requestable: false,
            obstacle_latency: 0,
            beacon_latency: 0,
            ground_latency: 0,
            compass_latency: 0,
            collision_latency: 0,
            beacon_aperture: std::f64::consts::PI,
            return_time_penalty: 25.0,
            arrival_time_penalty: 100.0,
            collision_wall_penalty: 2.0,
            collision_robot_penalty: 2.0,
            target_reward: 100.0,
            home_reward: 100.0,
            line_sensor_true_prob: 0.98,
            lab: None,
            grid: None,
        }
    }
}

/// The simulator's answer to a registration.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    Ok(Box<Parameters>),
    Refused,
}

/// One beacon sensor reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BeaconReading {
    /// Bearing in degrees relative to the heading, positive to the left.
    Visible(f64),
    NotVisible,
}

/// `<BeaconSensor Id Value/>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeaconMeasure {
    pub id: u32,
    pub reading: BeaconReading,
}

/// `<GPS X Y [Dir]/>`, in the simulator's offset frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gps {
    pub x: f64,
    pub y: f64,
    pub dir: Option<f64>,
}

/// `<Message From="k"><![CDATA[text]]></Message>`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeardMessage {
    pub from: u32,
    pub text: String,
}

/// `<Score .../>` (score sensor) and the score fields of a viewer Robot message.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScoreReport {
    /// Signed; the wire may carry it `%u`-wrapped (2³² − x), which decoding undoes.
    pub score: i64,
    pub arrival_time: u32,
    pub returning_time: u32,
    pub collisions: u32,
    pub collision: bool,
    /// One `'0'`/`'1'` per target, target 0 first.
    pub visited_mask: String,
}

/// LED states (echo in Measures, commands in Actions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Leds {
    pub end: bool,
    pub returning: bool,
    pub visiting: bool,
}

/// `<Buttons Start Stop/>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Buttons {
    pub start: bool,
    pub stop: bool,
}

/// One `<Measures>` datagram, simulator → robot (spec §2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measures {
    pub time: u32,
    pub collision: Option<bool>,
    /// Integer degrees on the wire.
    pub compass: Option<f64>,
    /// Target index, or −1 for none.
    pub ground: Option<i32>,
    /// IR sensor values by id 0..3.
    pub ir: [Option<f64>; IR_SENSOR_COUNT],
    pub beacons: Vec<BeaconMeasure>,
    pub gps: Option<Gps>,
    /// Element 0 (leftmost) first.
    pub line_sensor: Option<[bool; 7]>,
    pub messages: Vec<HeardMessage>,
    pub score: Option<ScoreReport>,
    pub leds: Option<Leds>,
    pub buttons: Option<Buttons>,
}

/// A sensor id as used in `<SensorRequests>` (spec §2.3).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum SensorId {
    Collision,
    Ground,
    Compass,
    Ir(u8),
    Beacon(u32),
    Gps,
    LineSensor,
    /// An id the simulator does not know; it does not count against the limit.
    Unknown(String),
}

/// One `<Actions>` datagram, robot → simulator (spec §3). Absent fields keep their previous value
/// in the simulator.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Actions {
    pub left_motor: Option<f64>,
    pub right_motor: Option<f64>,
    pub end_led: Option<bool>,
    pub returning_led: Option<bool>,
    pub visiting_led: Option<bool>,
    /// In attribute order: the simulator grants them in this order up to its limit.
    pub sensor_requests: Vec<SensorId>,
    pub say: Option<String>,
}

/// A command from a viewer to its Reply port (spec §9).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ViewCommand {
    Start,
    Stop,
    LabReq,
    GridReq,
    RemoveRobot { id: u32 },
    Reset,
}

/// A robot's state as shown to viewers (spec §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotState {
    Stopped,
    Running,
    Waiting,
    Returning,
    Finished,
    Removed,
}

/// The per-cycle `<Robot>` message sent to every viewer (spec §9).
#[derive(Debug, Clone, PartialEq)]
pub struct ViewRobot {
    pub name: String,
    pub id: u32,
    pub time: u32,
    pub score: ScoreReport,
    pub state: RobotState,
    pub x: f64,
    pub y: f64,
    /// Degrees, not rounded.
    pub dir_deg: f64,
}

/// A beacon of a lab (spec §8.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beacon {
    pub x: f64,
    pub y: f64,
    pub height: f64,
}

/// A target area of a lab.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
}

/// A polygonal wall. Height ≤ 0 makes it a line, seen only by the line sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    pub height: f64,
    pub corners: Vec<(f64, f64)>,
}

/// A lab description (the Lab file, and the answer to `<LabReq/>`). Row walls are expanded into
/// polygons when decoded; the implicit border is not in `walls`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lab {
    pub name: String,
    pub width: f64,
    pub height: f64,
    pub beacons: Vec<Beacon>,
    pub targets: Vec<Target>,
    pub walls: Vec<Wall>,
}

/// A start pose of the grid (`<Position X Y Dir/>`, Dir in degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPosition {
    pub x: f64,
    pub y: f64,
    pub dir_deg: f64,
}

/// The start grid: position i (1-based) is robot Id i's start pose.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Grid {
    pub positions: Vec<GridPosition>,
}

/// Anything the simulator sends to a client.
#[derive(Debug, Clone, PartialEq)]
pub enum SimMessage {
    Reply(Reply),
    Measures(Box<Measures>),
    ViewRobot(Box<ViewRobot>),
    Lab(Box<Lab>),
    Grid(Grid),
    Restart,
}

/// Anything a client sends to the simulator.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientMessage {
    Registration(Registration),
    Actions(Box<Actions>),
    View(ViewCommand),
}
