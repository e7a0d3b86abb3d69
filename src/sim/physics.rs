//! Motion of one running step: the motors' inertia and noise, the pose each robot would reach,
//! collisions with walls and robots at that pose, and the commit (a colliding robot turns but
//! does not move).

use super::engine::Simulator;
use super::geometry::{Point, wrap_once};
use super::robot::{ROBOT_RADIUS, Robot};
use super::world::World;
use crate::protocol::RobotState;

impl Simulator {
    /// Motors, collisions and commit, in that order, for every robot.
    pub(super) fn move_robots(&mut self) {
        let motor_std = self.params.motors_noise / 100.0;
        drive_motors(&mut self.slots, motor_std);
        detect_wall_collisions(&mut self.slots, &self.world);
        detect_robot_collisions(&mut self.slots);
        commit_moves(&mut self.slots);
    }
}

/// Each robot's wheel outputs (the mean of the input and the previous output, times a noisy
/// gain) and the pose they would take it to; collision flags cleared.
fn drive_motors(slots: &mut [Option<Robot>], motor_std: f64) {
    for robot in slots.iter_mut().flatten() {
        if robot.state == RobotState::Removed {
            continue;
        }
        let gain_left = 1.0 + robot.noise.gaussian(motor_std);
        let gain_right = 1.0 + robot.noise.gaussian(motor_std);
        robot.out_left = (robot.in_left + robot.out_left) / 2.0 * gain_left;
        robot.out_right = (robot.in_right + robot.out_right) / 2.0 * gain_right;
        let v = (robot.out_left + robot.out_right) / 2.0;
        let omega = (robot.out_right - robot.out_left) / (2.0 * ROBOT_RADIUS);
        robot.next_pos = Point::new(
            robot.pos.x + v * robot.dir.cos(),
            robot.pos.y + v * robot.dir.sin(),
        );
        robot.next_dir = wrap_once(robot.dir + omega);
        robot.collision_wall = false;
        robot.collision_robot = false;
    }
}

fn detect_wall_collisions(slots: &mut [Option<Robot>], world: &World) {
    for robot in slots.iter_mut().flatten() {
        if robot.state == RobotState::Removed {
            continue;
        }
        robot.collision_wall = world.touches_wall(robot.next_pos);
    }
}

/// Two robots whose next poses overlap collide; each is flagged if it was moving towards the
/// other.
fn detect_robot_collisions(slots: &mut [Option<Robot>]) {
    let n = slots.len();
    for i in 0..n {
        for j in i + 1..n {
            let (left, right) = slots.split_at_mut(j);
            let (Some(a), Some(b)) = (left[i].as_mut(), right[0].as_mut()) else {
                continue;
            };
            if a.state == RobotState::Removed || b.state == RobotState::Removed {
                continue;
            }
            if a.next_pos.dist(b.next_pos) < 2.0 * ROBOT_RADIUS {
                if a.moving_towards(b.pos) {
                    a.collision_robot = true;
                }
                if b.moving_towards(a.pos) {
                    b.collision_robot = true;
                }
            }
        }
    }
}

/// Robots that move (not removed, stopped or finished) take their next heading, and their next
/// position unless they collided.
fn commit_moves(slots: &mut [Option<Robot>]) {
    for robot in slots.iter_mut().flatten() {
        match robot.state {
            RobotState::Removed | RobotState::Stopped | RobotState::Finished => continue,
            _ => {}
        }
        if !robot.collided() {
            robot.pos = robot.next_pos;
        }
        robot.dir = robot.next_dir;
    }
}
