//! Check-in (spec §4.1 step 2): robots, viewers and panels that registered since the last step,
//! each answered with a [`RegistrationOutcome`]. Robots take the grid position of their id (or
//! the first free one), and only while the simulator is not running.

use super::SimState;
use super::engine::{RegistrationOutcome, Simulator};
use super::geometry::{Point, wrap_once};
use super::robot::{Placement, Robot};
use crate::protocol::{
    DEFAULT_IR_ANGLES_DEG, IR_SENSOR_COUNT, IrPlacement, Registration, Reply, RobotRegistration,
};

/// The IR sensor angles of a registration, in radians: the defaults, with the placements of
/// known sensors at finite angles applied.
fn ir_angles(placements: &[IrPlacement]) -> [f64; IR_SENSOR_COUNT] {
    let mut angles = DEFAULT_IR_ANGLES_DEG.map(f64::to_radians);
    for placement in placements {
        if let Some(angle) = angles.get_mut(usize::from(placement.id))
            && placement.angle_deg.is_finite()
        {
            *angle = placement.angle_deg.to_radians();
        }
    }
    angles
}

impl Simulator {
    /// Answer every queued registration, in order.
    pub(super) fn check_in(&mut self) {
        while let Some((token, registration)) = self.registrations.pop_front() {
            match registration {
                Registration::View => {
                    if self.state == SimState::Init {
                        self.next_state = SimState::Stopped;
                    }
                    if !self.viewers.contains(&token) {
                        self.viewers.push(token);
                    }
                    let reply = self.reply();
                    self.output
                        .replies
                        .push((token, RegistrationOutcome::AcceptedView { reply }));
                }
                Registration::Panel => {
                    let reply = self.reply();
                    self.output
                        .replies
                        .push((token, RegistrationOutcome::AcceptedView { reply }));
                }
                Registration::RobotBeacon { name, .. } => {
                    self.output
                        .replies
                        .push((token, RegistrationOutcome::Refused { name }));
                }
                Registration::Robot(robot) => {
                    let outcome = self.register_robot(robot);
                    self.output.replies.push((token, outcome));
                }
            }
        }
    }

    fn reply(&self) -> Reply {
        Reply::Ok(Box::new(self.params.clone()))
    }

    /// The slot a robot asking for `id` gets: that one if free (1-based), or the first free
    /// one for id 0.
    fn free_slot(&self, id: u32) -> Option<usize> {
        if id == 0 {
            self.slots.iter().position(|s| s.is_none())
        } else {
            usize::try_from(id - 1)
                .ok()
                .filter(|&i| i < self.slots.len())
                .filter(|&i| self.slots[i].is_none())
        }
    }

    fn register_robot(&mut self, reg: RobotRegistration) -> RegistrationOutcome {
        if self.state == SimState::Running {
            return RegistrationOutcome::Refused { name: reg.name };
        }
        if self.state == SimState::Init {
            self.next_state = SimState::Stopped;
        }
        let index = self.free_slot(reg.id);
        let (Some(index), Some(start)) = (index, index.and_then(|i| self.grid.positions.get(i)))
        else {
            return RegistrationOutcome::Refused { name: reg.name };
        };
        let n_targets = self.lab.targets.len();
        let pos = Point::new(start.x, start.y);
        let dir = wrap_once(start.dir_deg.to_radians());
        let id = u32::try_from(index + 1).unwrap_or(u32::MAX);
        let placement = Placement {
            id,
            ir_angles: ir_angles(&reg.ir_sensors),
            name: reg.name,
            pos,
            dir,
            penalty: if self.scoring.competitive_start() {
                100 + 100 * i64::try_from(n_targets).unwrap_or(0)
            } else {
                0
            },
        };
        let robot = Robot::new(placement, &self.params, &self.lab, self.seed, index);
        self.slots[index] = Some(robot);
        RegistrationOutcome::Accepted {
            robot_id: id,
            reply: self.reply(),
        }
    }
}
