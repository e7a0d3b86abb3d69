//! True trajectories: every robot's pose at every running step, as the simulator knows it (not
//! as the robot estimates it), for pictures and evaluation.

use super::engine::RobotSnapshot;

/// One true pose of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPoint {
    pub time: u32,
    pub x: f64,
    pub y: f64,
    pub collision: bool,
}

/// The true poses of every robot, one point per running step, in order of first appearance.
/// The embedded UDP server keeps one when asked (`ServerConfig::record_trajectories`).
#[derive(Debug, Clone, Default)]
pub struct TrajectoryRecorder {
    tracks: Vec<(u32, Vec<TrajectoryPoint>)>,
}

impl TrajectoryRecorder {
    /// Add the poses of cycle `time` (a repeated time is ignored).
    pub fn record(&mut self, time: u32, robots: impl Iterator<Item = RobotSnapshot>) {
        for robot in robots {
            let index = match self.tracks.iter().position(|(id, _)| *id == robot.id) {
                Some(index) => index,
                None => {
                    self.tracks.push((robot.id, Vec::new()));
                    self.tracks.len() - 1
                }
            };
            let Some((_, track)) = self.tracks.get_mut(index) else {
                continue;
            };
            if track.last().is_none_or(|p| p.time < time) {
                track.push(TrajectoryPoint {
                    time,
                    x: robot.x,
                    y: robot.y,
                    collision: robot.collision_wall || robot.collision_robot,
                });
            }
        }
    }

    /// Every robot's trajectory, by robot id.
    pub fn tracks(&self) -> &[(u32, Vec<TrajectoryPoint>)] {
        &self.tracks
    }
}
