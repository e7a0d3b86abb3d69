//! Small worlds and messages for the simulator tests: no noise, open labs, grids, a generated
//! home-area lab, robots and their motor commands.

use ciberrato::protocol::{
    Actions, Grid, GridPosition, Lab, Parameters, Registration, RobotRegistration,
};
use ciberrato::tools::labgen::{LabGenConfig, generate};

/// Parameters without any noise (every ground reading true).
pub fn quiet_params() -> Parameters {
    Parameters {
        compass_noise: 0.0,
        beacon_noise: 0.0,
        obstacle_noise: 0.0,
        motors_noise: 0.0,
        gps_lin_noise: 0.0,
        gps_dir_noise: 0.0,
        line_sensor_true_prob: 1.0,
        ..Parameters::default()
    }
}

/// A lab with nothing in it but its border.
pub fn open_lab(width: f64, height: f64) -> Lab {
    Lab {
        name: "test".into(),
        width,
        height,
        beacons: vec![],
        targets: vec![],
        walls: vec![],
    }
}

/// A grid of (x, y, degrees) start poses.
pub fn grid(positions: &[(f64, f64, f64)]) -> Grid {
    Grid {
        positions: positions
            .iter()
            .map(|&(x, y, dir_deg)| GridPosition { x, y, dir_deg })
            .collect(),
    }
}

/// A generated home-area lab: target 0 at the beacon, target 1 (radius 2.5) centred on start 1,
/// the other starts 1.6–5.5 from it.
pub fn home_area_lab() -> (Lab, Grid) {
    let config = LabGenConfig {
        home_area_probability: 1.0,
        ..LabGenConfig::default()
    };
    generate(7_873_903_700_171_320_322, &config).expect("lab")
}

/// A robot's registration with the default IR placement.
pub fn robot(name: &str, id: u32) -> Registration {
    Registration::Robot(RobotRegistration {
        name: name.into(),
        id,
        ir_sensors: vec![],
    })
}

/// Actions setting both motors and nothing else.
pub fn motors(left: f64, right: f64) -> Actions {
    Actions {
        left_motor: Some(left),
        right_motor: Some(right),
        ..Actions::default()
    }
}
