//! What the team and the tools drive: any controller that turns the sensor cache into Actions.
//! The classic [`Agent`] is one; the course challenges' [`CourseAgent`] is another.

use crate::protocol::{Actions, Parameters, Registration};
use crate::sensors::{Freshness, SensorCache};

use super::course::CourseAgent;
use super::{Agent, AgentConfig};

/// A file a controller wants written (the course's map and path files): `BASE.<extension>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFile {
    pub extension: &'static str,
    pub text: String,
}

/// One robot's controller, as the team task and the evaluation see it.
pub trait Pilot: Send {
    /// One cycle: the cache was just updated with `freshness`; the Actions to send.
    fn decide(&mut self, cache: &SensorCache, freshness: Freshness) -> Actions;
    /// Whether it has ended its run (EndLed on).
    fn finished(&self) -> bool;
    /// The cycle it first stood on target 0, when it knows.
    fn reached_beacon(&self) -> Option<u32>;
    /// The targets it believes it visited, as the simulator's VisitedMask.
    fn visited_mask(&self) -> String;
    /// The behaviour in control (for the live display).
    fn active_behaviour(&self) -> Option<&'static str>;
    /// Cycles each behaviour was in control.
    fn behaviour_cycles(&self) -> Vec<(&'static str, u64)>;
    /// Where it believes it is, relative to its start, in the lab's axes when it started facing
    /// east (course agents); `None` when it does not say.
    fn position_estimate(&self) -> Option<(f64, f64)> {
        None
    }
    /// Texts heard that were no team-mate's word (other teams, other clients, garbage).
    fn words_ignored(&self) -> u64 {
        0
    }
    /// A number that changes whenever the text of [`Pilot::files`] does (asked every cycle,
    /// so that the files are made only when there is something new to write).
    fn files_revision(&self) -> u64 {
        0
    }
    /// The files to write now.
    fn files(&self) -> Vec<OutputFile> {
        Vec::new()
    }
}

/// The controller `config` asks for, for a simulator that replied `params`.
pub fn build(config: AgentConfig, params: &Parameters) -> Box<dyn Pilot> {
    match config.challenge {
        Some(challenge) => Box::new(CourseAgent::new(challenge, config.seed, params)),
        None => Box::new(Agent::new(config, params)),
    }
}

/// The registration `config` needs (course agents place their IR sensors their own way).
pub fn registration(config: &AgentConfig, name: impl Into<String>, pos: u32) -> Registration {
    match config.challenge {
        Some(_) => CourseAgent::registration(name, pos),
        None => config.registration(name, pos),
    }
}

impl Pilot for Agent {
    fn decide(&mut self, cache: &SensorCache, freshness: Freshness) -> Actions {
        Agent::decide(self, cache, freshness)
    }
    fn finished(&self) -> bool {
        Agent::finished(self)
    }
    fn reached_beacon(&self) -> Option<u32> {
        Agent::reached_beacon(self)
    }
    fn visited_mask(&self) -> String {
        Agent::visited_mask(self)
    }
    fn active_behaviour(&self) -> Option<&'static str> {
        Agent::active_behaviour(self)
    }
    fn behaviour_cycles(&self) -> Vec<(&'static str, u64)> {
        Agent::behaviour_cycles(self)
    }

    fn words_ignored(&self) -> u64 {
        Agent::words_ignored(self)
    }
}
