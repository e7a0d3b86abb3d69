//! What viewers do and see: their commands (Start, Stop, LabReq, GridReq, RemoveRobot, Reset;
//! spec §4.1 step 3) and the Robot view of every registered robot sent to them each step.

use super::SimState;
use super::engine::{Simulator, draw_gps_offset};
use crate::protocol::{RobotState, ScoreReport, SimMessage, ViewCommand, ViewRobot};

impl Simulator {
    /// Run the queued commands viewer by viewer, in registration order; commands of unknown
    /// viewers are ignored, and a Reset ends the step's commands.
    pub(super) fn run_view_commands(&mut self) {
        if self.view_commands.is_empty() {
            return;
        }
        let mut commands = std::mem::take(&mut self.view_commands);
        let viewers = self.viewers.clone();
        'viewers: for viewer in viewers {
            for (token, command) in commands.iter() {
                if *token != viewer {
                    continue;
                }
                match command {
                    ViewCommand::Start => self.start(),
                    ViewCommand::Stop => self.stop(),
                    ViewCommand::LabReq => self
                        .output
                        .view_answers
                        .push((viewer, SimMessage::Lab(Box::new(self.lab.clone())))),
                    ViewCommand::GridReq => self
                        .output
                        .view_answers
                        .push((viewer, SimMessage::Grid(self.grid.clone()))),
                    ViewCommand::RemoveRobot { id } => {
                        if let Some(robot) = self.robot_mut(*id) {
                            robot.remove_requested = true;
                        }
                    }
                    ViewCommand::Reset => {
                        self.reset();
                        break 'viewers;
                    }
                }
            }
        }
        commands.clear();
        self.view_commands = commands;
    }

    /// Back to INIT with no robots and no viewers (they are sent `<Restart/>`), and a new GPS
    /// offset.
    fn reset(&mut self) {
        self.output.restarted_viewers.append(&mut self.viewers);
        for slot in &mut self.slots {
            *slot = None;
        }
        self.time = 0;
        self.state = SimState::Init;
        self.next_state = SimState::Init;
        self.gps_offset = draw_gps_offset(&mut self.rng);
    }

    /// The Robot view of every registered robot, removed ones included, in slot order, into
    /// [`super::StepOutput::view_robots`].
    pub(super) fn update_views(&mut self) {
        let out = &mut self.output.view_robots;
        let mut count = 0;
        for robot in self.slots.iter().flatten() {
            if out.len() <= count {
                out.push(ViewRobot {
                    name: String::new(),
                    id: 0,
                    time: 0,
                    score: ScoreReport::default(),
                    state: RobotState::Stopped,
                    x: 0.0,
                    y: 0.0,
                    dir_deg: 0.0,
                });
            }
            let v = &mut out[count];
            count += 1;
            v.name.clone_from(&robot.name);
            v.id = robot.id;
            v.time = self.time;
            robot.write_score(&mut v.score);
            v.state = robot.state;
            v.x = robot.pos.x;
            v.y = robot.pos.y;
            v.dir_deg = robot.dir.to_degrees();
        }
        out.truncate(count);
    }
}
